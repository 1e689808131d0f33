//! The GUI's joint refinement: after "Solve all" it equals the core's
//! `refine` run the same way, shows its 1-sigma, re-runs when a capture is
//! left out, and the export carries the refined result with the exclusion.
#![cfg(feature = "gui")]

mod gui_common;

use dual_lidar_calib::gui::{final_pose, Command};
use dual_lidar_calib::io::session::read_session;
use dual_lidar_calib::io::{load_capture_dir, read_rough_pose};
use dual_lidar_calib::pipeline::{combine, solve_capture, PipelineSettings, PlacementOutcome};
use dual_lidar_calib::refine::{refine, RefineSettings, Refinement};
use egui_kittest::kittest::Queryable;
use gui_common::*;

/// Closed form per capture, the mean, then the refinement seeded by it.
fn direct(numbers: &[usize]) -> Refinement {
    let rough = read_rough_pose(&sample().join("rough.json")).unwrap();
    let settings = PipelineSettings::default();
    let outcomes: Vec<PlacementOutcome> = numbers
        .iter()
        .map(|n| {
            let loaded = load_capture_dir(&sample().join(format!("placement_{n}"))).unwrap();
            let (analysis, solution) = solve_capture(
                &loaded.capture,
                loaded.assignment.as_ref(),
                &rough,
                &settings,
            )
            .unwrap();
            PlacementOutcome {
                source: Some(loaded.dir),
                analysis,
                solution,
            }
        })
        .collect();
    let calibration = combine(outcomes).unwrap();
    let analyses: Vec<_> = calibration.placements.iter().map(|p| &p.analysis).collect();
    let solutions: Vec<_> = calibration.placements.iter().map(|p| &p.solution).collect();
    refine(
        &analyses,
        &solutions,
        &calibration.combined.positioning_from_acquisition,
        &rough,
        &RefineSettings {
            z: settings.solve.z,
            ..RefineSettings::default()
        },
    )
    .unwrap()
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
    let pose = final_pose(app(&h).state()).unwrap();
    assert!(pose_diff(&pose, &want.positioning_from_acquisition) < 1e-12);
    assert!(h.query_by_label("Joint refinement").is_some());
    assert!(h.query_by_label("1-sigma").is_some());
    assert!(h.query_by_label("held").is_some());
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
