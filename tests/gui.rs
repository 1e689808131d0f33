//! The GUI driven headlessly with egui_kittest: load and auto-assign, solve
//! (same answer as the pipeline), reassign by clicking, a bad file, the other root.
#![cfg(feature = "gui")]

mod gui_common;

use std::path::PathBuf;

use dual_lidar_calib::assign::{window_for_segment, Role};
use dual_lidar_calib::gui::model::{AssignmentOrigin, CaptureStatus};
use dual_lidar_calib::gui::ModelCommand as Command;
use dual_lidar_calib::io::session::CaptureSource;
use dual_lidar_calib::io::{load_capture_dir, read_rough_pose};
use dual_lidar_calib::pipeline::{solve_capture, PipelineSettings};
use dual_lidar_calib::scan::SensorRole;
use egui_kittest::kittest::Queryable;
use gui_common::*;

#[test]
fn loading_auto_assigns_and_solve_matches_the_pipeline() {
    let mut h = loaded_sample();
    let c = &app(&h).state().captures[0];
    assert_eq!(
        app(&h).state().status(c),
        CaptureStatus::Assigned,
        "{:?}",
        c.load_error()
    );
    assert_eq!(c.origin, AssignmentOrigin::Auto);
    assert!(c.issues.is_empty(), "{:?}", c.issues);
    click(&mut h, "Solve");
    settle(&mut h);
    let c = &app(&h).state().captures[0];
    assert_eq!(
        app(&h).state().status(c),
        CaptureStatus::Solved,
        "{:?}",
        app(&h).state().refusal(c)
    );
    let got = &app(&h).state().solution(c).expect("solved").solution;
    let loaded = load_capture_dir(&sample().join("placement_1")).unwrap();
    let rough = read_rough_pose(&sample().join("rough.json")).unwrap();
    let (_, want) =
        solve_capture(&loaded.capture, None, &rough, &PipelineSettings::default()).unwrap();
    let d = pose_diff(
        &got.positioning_from_acquisition,
        &want.positioning_from_acquisition,
    );
    assert!(d < 1e-9, "GUI and pipeline differ by {d:e}");
    assert!((got.f_cop_after.all - want.f_cop_after.all).abs() < 1e-9);
    assert_eq!(got.chosen_root, want.chosen_root);
    assert!(app(&h).state().unsaved_result);
    // The placement's own closed form is labelled as such; the result
    // (the joint solve) has its own column; the judge tab draws.
    assert!(h.query_by_label("closed form").is_some());
    assert!(h.query_by_label("result").is_some());
    click(&mut h, "Before / after");
    assert!(h.query_by_label_contains("Coplanarity f_cop").is_some());
}

#[test]
fn clicking_a_segment_and_a_role_button_reassigns_it() {
    let mut h = loaded_sample();
    let c = &app(&h).state().captures[0];
    let auto = c.auto().cloned().unwrap().unwrap();
    let [_, lb, _] = auto.acquisition_segments;
    let old_la = c.draft.get(Role::LA).unwrap();
    // Click the L_B segment where it is drawn.
    let pos = app(&h)
        .segment_screen_pos(SensorRole::Acquisition, lb)
        .expect("drawn");
    h.hover_at(pos);
    h.step();
    click_at(&mut h, pos);
    h.step();
    h.step();
    let c = &app(&h).state().captures[0];
    assert_eq!(
        c.selected_segment,
        Some((SensorRole::Acquisition, lb)),
        "the click selects the segment"
    );
    click(&mut h, "Set L_A");
    let c = &app(&h).state().captures[0];
    let view = c.views().unwrap().acquisition.clone();
    let seg = *view.segments.iter().find(|s| s.id == lb).unwrap();
    let new_la = c.draft.get(Role::LA).unwrap();
    assert_ne!(new_la, old_la);
    assert_eq!(new_la.window, window_for_segment(&seg, &view.points));
    assert_eq!(c.origin, AssignmentOrigin::Manual);
    // L_A and L_B now share a segment: flagged in words, and Solve is refused.
    let text = format!("blocking: L_A and L_B are on the same acquisition segment #{lb}");
    let issues: Vec<String> = app(&h).state().captures[0]
        .issues
        .iter()
        .map(|i| i.to_string())
        .collect();
    assert!(
        h.query_by_label(&text).is_some(),
        "issue shown: {text} / {issues:?}"
    );
    assert!(!app(&h).state().can_solve(&app(&h).state().captures[0]));
    // Back to the automatic suggestion.
    click(&mut h, "Use automatic suggestion");
    let c = &app(&h).state().captures[0];
    assert_eq!(c.draft.get(Role::LA), Some(old_la));
    assert!(c.issues.is_empty());
    // Keys: 5 makes the selected segment L_C.
    h.key_press(egui::Key::Num5);
    h.step();
    let c = &app(&h).state().captures[0];
    assert_eq!(
        c.draft.get(Role::LC).unwrap().window,
        window_for_segment(&seg, &view.points)
    );
}

fn truncated_capture() -> (tempfile::TempDir, PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    let capture = dir.path().join("bad_placement");
    std::fs::create_dir(&capture).unwrap();
    let text = std::fs::read_to_string(sample().join("placement_1/positioning.json")).unwrap();
    std::fs::write(capture.join("positioning.json"), &text[..text.len() / 2]).unwrap();
    std::fs::copy(
        sample().join("placement_1/acquisition.json"),
        capture.join("acquisition.json"),
    )
    .unwrap();
    (dir, capture)
}

#[test]
fn a_bad_file_shows_the_core_error_without_crashing() {
    let (_dir, capture) = truncated_capture();
    let expected = load_capture_dir(&capture).unwrap_err().to_string();
    let mut h = harness(options(vec![]));
    settle(&mut h);
    h.get_by_label("Capture directory").focus();
    h.step();
    h.get_by_label("Capture directory")
        .type_text(&capture.display().to_string());
    h.step();
    click(&mut h, "Open capture");
    settle(&mut h);
    let c = &app(&h).state().captures[0];
    assert_eq!(app(&h).state().status(c), CaptureStatus::Error);
    assert_eq!(c.load_error(), Some(expected.as_str()));
    assert!(expected.contains("positioning.json"), "{expected}");
    assert!(
        !h.query_all_by_label(&expected)
            .collect::<Vec<_>>()
            .is_empty(),
        "error text shown"
    );
    // The app goes on: the good capture still loads.
    push(
        &mut h,
        Command::LoadCapture(CaptureSource::Dir {
            dir: sample().join("placement_2"),
        }),
    );
    settle(&mut h);
    assert_eq!(
        app(&h).state().status(&app(&h).state().captures[1]),
        CaptureStatus::Assigned
    );
}

#[test]
fn picking_the_other_root_changes_the_pose_or_shows_the_reason() {
    let mut h = loaded_sample();
    click(&mut h, "Solve");
    settle(&mut h);
    let first = app(&h)
        .state()
        .solution(&app(&h).state().captures[0])
        .unwrap()
        .solution
        .clone();
    assert_eq!(first.roots.len(), 2, "two closed-form roots");
    let other = 1 - first.chosen_root;
    click(&mut h, &format!("Use root {}", other + 1));
    settle(&mut h);
    let c = &app(&h).state().captures[0];
    assert_eq!(c.forced_root, Some(other));
    let loaded = load_capture_dir(&sample().join("placement_1")).unwrap();
    let rough = read_rough_pose(&sample().join("rough.json")).unwrap();
    let mut settings = PipelineSettings::default();
    settings.solve.forced_root = Some(other);
    match solve_capture(&loaded.capture, None, &rough, &settings) {
        Ok((_, want)) => {
            let got = &app(&h)
                .state()
                .solution(c)
                .expect("solved with the other root")
                .solution;
            assert_eq!(got.chosen_root, other);
            assert!(
                pose_diff(
                    &got.positioning_from_acquisition,
                    &want.positioning_from_acquisition
                ) < 1e-9
            );
            assert!(
                pose_diff(
                    &got.positioning_from_acquisition,
                    &first.positioning_from_acquisition
                ) > 1e-6
            );
        }
        Err(e) => {
            let shown = format!("solve refused: {e}");
            assert_eq!(app(&h).state().refusal(c), Some(e.to_string().as_str()));
            assert!(
                h.query_all_by_label(&shown).next().is_some(),
                "reason shown: {shown}"
            );
        }
    }
    click(&mut h, "Let the solver choose the root");
    settle(&mut h);
    let c = &app(&h).state().captures[0];
    assert_eq!(c.forced_root, None);
    assert_eq!(
        app(&h).state().solution(c).unwrap().solution.chosen_root,
        first.chosen_root
    );
}

#[test]
fn three_captures_of_100_frames_load_solve_and_stay_responsive() {
    let dir = tempfile::tempdir().unwrap();
    let config = dual_lidar_calib::sim::SimConfig {
        frames: 100,
        placements: 3,
        seed: 2,
        ..dual_lidar_calib::sim::SimConfig::paper()
    };
    let sim = dual_lidar_calib::sim::simulate(&config).unwrap();
    dual_lidar_calib::sim::write_simulation(dir.path(), &sim).unwrap();
    let captures: Vec<PathBuf> = sim
        .captures
        .iter()
        .map(|c| dir.path().join(&c.name))
        .collect();
    let mut opts = options(captures);
    opts.rough = Some(dir.path().join("rough.json"));
    opts.solve = true;
    let mut h = harness(opts);
    settle(&mut h);
    let caps = &app(&h).state().captures;
    assert_eq!(caps.len(), 3);
    for c in caps {
        assert_eq!(
            app(&h).state().status(c),
            CaptureStatus::Solved,
            "{}: {:?}",
            c.name,
            app(&h).state().refusal(c)
        );
    }
    // Frames while the pointer moves over the scan views (no job running).
    let mut times = Vec::new();
    for k in 0..30 {
        h.hover_at(egui::pos2(400.0 + 8.0 * k as f32, 400.0));
        let start = std::time::Instant::now();
        h.step();
        times.push(start.elapsed().as_secs_f64() * 1e3);
    }
    times.sort_by(f64::total_cmp);
    eprintln!(
        "frame (harness step) median {:.1} ms, max {:.1} ms",
        times[15], times[29]
    );
    assert!(times[15] < 100.0, "median frame {:.1} ms", times[15]);
}
