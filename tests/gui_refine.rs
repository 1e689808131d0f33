//! The GUI's joint refinement: after "Solve all" it equals the core's
//! `refine` run the same way, shows its 1-sigma, re-runs when a capture is
//! left out, and the export carries the refined result with the exclusion.
#![cfg(feature = "gui")]

mod gui_common;

use dual_lidar_calib::gui::ModelCommand as Command;
use dual_lidar_calib::io::session::read_session;
use dual_lidar_calib::refine::Refinement;
use egui_kittest::kittest::Queryable;
use gui_common::*;

/// The core's entry point on placements `numbers` (1-based), as `solve` runs it.
fn direct(numbers: &[usize]) -> Refinement {
    let dirs: Vec<_> = numbers
        .iter()
        .map(|n| sample().join(format!("placement_{n}")))
        .collect();
    let excluded = (1..=3).filter(|n| !numbers.contains(n)).collect();
    core_calibrate(
        &dirs,
        &sample().join("rough.json"),
        dual_lidar_calib::refine::RefineMode::Level,
        excluded,
    )
}

fn refined(h: &Harness) -> Refinement {
    app(h)
        .state()
        .current_joint()
        .expect("a current joint refinement")
        .refinement
        .clone()
}

type Harness = egui_kittest::Harness<'static, App>;

#[test]
fn joint_refinement_matches_the_core_and_follows_the_use_in_solve_toggle() {
    let dirs = (1..=3)
        .map(|n| sample().join(format!("placement_{n}")))
        .collect();
    let mut h = harness(options(dirs));
    settle(&mut h);
    push(&mut h, Command::SolveAll);
    settle(&mut h);
    let all = refined(&h);
    assert_eq!(all.placements.len(), 3);
    let want = direct(&[1, 2, 3]);
    let d = pose_diff(
        &all.positioning_from_acquisition,
        &want.positioning_from_acquisition,
    );
    assert!(d < 1e-9, "GUI and core refinement differ by {d:e}");
    assert_eq!(all.sigma, want.sigma);
    assert!(all.sigma[2].is_none(), "z is held in level mode");
    // The copied / exported pose is the refined one.
    let pose = app(&h).state().final_pose().unwrap();
    assert!(pose_diff(&pose, &want.positioning_from_acquisition) < 1e-12);
    assert!(h.query_by_label("Result").is_some());
    assert!(h.query_by_label("statistical 1σ").is_some());
    assert!(h.query_all_by_label("total 1σ").count() >= 1);
    assert!(h.query_by_label("Uncertainty budget").is_some());
    assert!(h.query_by_label_contains("measured noise").is_some());
    assert!(h.query_by_label_contains("assumed level").is_some());
    // z is held in level mode: said in the result and in the details.
    assert!(h.query_by_label_contains("held ±").is_some());
    assert!(h.query_by_label_contains("strongest correlation").is_some());

    // Leave placement 2 out: the refinement runs again over 1 and 3.
    click(&mut h, "use placement_2");
    settle(&mut h);
    assert!(!app(&h).state().captures[1].use_in_solve);
    let two = refined(&h);
    assert_eq!(two.placements.len(), 2);
    assert!(
        pose_diff(
            &two.positioning_from_acquisition,
            &all.positioning_from_acquisition
        ) > 1e-9
    );
    let want = direct(&[1, 3]);
    let d = pose_diff(
        &two.positioning_from_acquisition,
        &want.positioning_from_acquisition,
    );
    assert!(d < 1e-9, "GUI and core refinement (1, 3) differ by {d:e}");
    assert!(h.query_by_label("excluded").is_some());

    // The export carries the refined pose, its sigma and the exclusion.
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("calibration.json");
    push(&mut h, Command::ExportResult(out.clone()));
    settle(&mut h);
    let text = std::fs::read_to_string(&out).expect("result written");
    let file: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert!(file["sigma"].is_object(), "{}", file["sigma"]);
    assert!(file["sigma"]["x"].as_f64().unwrap() > 0.0);
    assert!(file["sigma"]["z"].is_null());
    assert_eq!(file["refinement"]["excluded"], serde_json::json!([2]));
    assert_eq!(
        file["refinement"]["placements"].as_array().unwrap().len(),
        2
    );
    let x = file["xyz"][0].as_f64().unwrap();
    assert!((x - two.positioning_from_acquisition.translation.vector.x).abs() < 1e-9);

    // The toggle is kept in the session.
    let session = dir.path().join("session.json");
    push(&mut h, Command::SaveSession(session.clone()));
    settle(&mut h);
    let s = read_session(&session).unwrap();
    let excluded: Vec<bool> = s.captures.iter().map(|c| c.excluded).collect();
    assert_eq!(excluded, [false, true, false]);
}

/// The result file without its creation time.
fn without_created(path: &std::path::Path) -> serde_json::Value {
    let text = std::fs::read_to_string(path).expect("result written");
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    v.as_object_mut().unwrap().remove("created");
    v
}

#[test]
fn cli_and_gui_write_the_same_result_file() {
    let dirs: Vec<_> = (1..=3)
        .map(|n| sample().join(format!("placement_{n}")))
        .collect();
    let tmp = tempfile::tempdir().unwrap();
    let cli_out = tmp.path().join("cli.json");
    let status = std::process::Command::new(env!("CARGO_BIN_EXE_dual-lidar-calib"))
        .arg("solve")
        .args(&dirs)
        .arg("--rough")
        .arg(sample().join("rough.json"))
        .arg("--out")
        .arg(&cli_out)
        .output()
        .expect("run the CLI");
    assert!(
        status.status.success(),
        "{}",
        String::from_utf8_lossy(&status.stderr)
    );

    let mut h = harness(options(dirs));
    settle(&mut h);
    push(&mut h, Command::SolveAll);
    settle(&mut h);
    let gui_out = tmp.path().join("gui.json");
    push(&mut h, Command::ExportResult(gui_out.clone()));
    settle(&mut h);
    let (cli, gui) = (without_created(&cli_out), without_created(&gui_out));
    assert!(cli["uncertainty_budget"].is_object());
    assert!(cli["refinement"]["notes"]
        .as_array()
        .is_some_and(|n| !n.is_empty()));
    assert_eq!(cli, gui, "the CLI and the GUI wrote different result files");
}
