//! The GUI driven headlessly with egui_kittest: load, assign, solve, pick
//! the other root, bad files, session round trip, quit with unsaved results.
#![cfg(feature = "gui")]

use std::path::{Path, PathBuf};

use dual_lidar_calib::assign::{window_for_segment, Role};
use dual_lidar_calib::gui::state::{AssignmentOrigin, CaptureStatus};
use dual_lidar_calib::gui::{AppOptions, CalibApp, Command};
use dual_lidar_calib::io::session::CaptureSource;
use dual_lidar_calib::io::{load_capture_dir, read_rough_pose};
use dual_lidar_calib::pipeline::{solve_capture, PipelineSettings};
use dual_lidar_calib::scan::SensorRole;
use egui_kittest::kittest::Queryable;
use egui_kittest::Harness;

fn sample() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("sample_scans/paper")
}

fn options(captures: Vec<PathBuf>) -> AppOptions {
    AppOptions {
        captures,
        rough: Some(sample().join("rough.json")),
        solve: false,
        restore: false,
        config_dir: None,
    }
}

type App = Option<CalibApp>;

fn harness(options: AppOptions) -> Harness<'static, App> {
    let mut h = Harness::builder().with_size([1280.0, 800.0]).build_ui_state(
        move |ui, app: &mut App| {
            let app = app.get_or_insert_with(|| CalibApp::new(ui.ctx(), options.clone()));
            app.frame_ui(ui);
        },
        None,
    );
    h.step();
    h
}

fn app<'a>(h: &'a Harness<'static, App>) -> &'a CalibApp {
    h.state().as_ref().expect("app created on the first frame")
}

fn push(h: &mut Harness<'static, App>, command: Command) {
    h.state_mut().as_mut().expect("app").push(command);
}

/// Steps until every background job has answered (bounded).
fn settle(h: &mut Harness<'static, App>) {
    for _ in 0..2000 {
        h.step();
        if app(h).is_idle() {
            h.step();
            if app(h).is_idle() {
                return;
            }
        }
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    panic!("background jobs did not finish in time");
}

fn loaded_sample() -> Harness<'static, App> {
    let mut h = harness(options(vec![sample().join("placement_1")]));
    settle(&mut h);
    h
}

fn pose_diff(a: &nalgebra::Isometry3<f64>, b: &nalgebra::Isometry3<f64>) -> f64 {
    (a.to_homogeneous() - b.to_homogeneous()).norm()
}

fn click(h: &mut Harness<'static, App>, label: &str) {
    h.get_by_label(label).scroll_to_me();
    h.step();
    h.get_by_label(label).click();
    h.step();
    h.step();
}

#[test]
fn loading_auto_assigns_and_solve_matches_the_pipeline() {
    let mut h = loaded_sample();
    let c = &app(&h).state().captures[0];
    assert_eq!(c.status(), CaptureStatus::Assigned, "{:?}", c.load_error);
    assert_eq!(c.origin, AssignmentOrigin::Auto);
    assert!(c.issues.is_empty(), "{:?}", c.issues);
    click(&mut h, "Solve");
    settle(&mut h);
    let c = &app(&h).state().captures[0];
    assert_eq!(c.status(), CaptureStatus::Solved, "{:?}", c.solved.as_ref().map(|r| r.as_ref().err()));
    let got = &c.solution().expect("solved").solution;
    let loaded = load_capture_dir(&sample().join("placement_1")).unwrap();
    let rough = read_rough_pose(&sample().join("rough.json")).unwrap();
    let (_, want) = solve_capture(&loaded.capture, None, &rough, &PipelineSettings::default()).unwrap();
    let d = pose_diff(&got.positioning_from_acquisition, &want.positioning_from_acquisition);
    assert!(d < 1e-9, "GUI and pipeline differ by {d:e}");
    assert!((got.f_cop_after.all - want.f_cop_after.all).abs() < 1e-9);
    assert_eq!(got.chosen_root, want.chosen_root);
    assert!(app(&h).state().unsaved_result);
    // The result panel shows the calibrated column and the judge tab draws.
    assert!(h.query_by_label("calibrated").is_some());
    click(&mut h, "Before / after");
    assert!(h.query_by_label_contains("Coplanarity f_cop").is_some());
}

#[test]
fn clicking_a_segment_and_a_role_button_reassigns_it() {
    let mut h = loaded_sample();
    let c = &app(&h).state().captures[0];
    let auto = c.auto.clone().unwrap().unwrap();
    let [_, lb, _] = auto.acquisition_segments;
    let old_la = c.draft.get(Role::LA).unwrap();
    // Click the L_B segment where it is drawn.
    let pos = app(&h).segment_screen_pos(SensorRole::Acquisition, lb).expect("drawn");
    h.hover_at(pos);
    h.step();
    h.event(egui::Event::PointerButton {
        pos,
        button: egui::PointerButton::Primary,
        pressed: true,
        modifiers: Default::default(),
    });
    h.event(egui::Event::PointerButton {
        pos,
        button: egui::PointerButton::Primary,
        pressed: false,
        modifiers: Default::default(),
    });
    h.step();
    h.step();
    let c = &app(&h).state().captures[0];
    assert_eq!(c.selected_segment, Some((SensorRole::Acquisition, lb)), "the click selects the segment");
    click(&mut h, "Set L_A");
    let c = &app(&h).state().captures[0];
    let view = c.views.as_ref().unwrap().acquisition.clone();
    let seg = *view.segments.iter().find(|s| s.id == lb).unwrap();
    let new_la = c.draft.get(Role::LA).unwrap();
    assert_ne!(new_la, old_la);
    assert_eq!(new_la.window, window_for_segment(&seg, &view.points));
    assert_eq!(c.origin, AssignmentOrigin::Manual);
    // L_A and L_B now share a segment: flagged in words, and Solve is refused.
    let text = format!("blocking: L_A and L_B are on the same acquisition segment #{lb}");
    let issues: Vec<String> = app(&h).state().captures[0].issues.iter().map(|i| i.to_string()).collect();
    let tree = format!("{:?}", h.root());
    let at = tree.find("same acquisition").map(|i| &tree[i.saturating_sub(300)..(i + 100).min(tree.len())]);
    assert!(h.query_by_label(&text).is_some(), "issue shown: {text} / {issues:?} / {at:?}");
    assert!(!app(&h).state().captures[0].can_solve());
    // Key 4 gives the selected segment L_B (it already has it); key 3 on
    // another segment would move L_A. Clear L_B's extra role with "Clear role"
    // and put L_A back with the automatic suggestion.
    click(&mut h, "Use automatic suggestion");
    let c = &app(&h).state().captures[0];
    assert_eq!(c.draft.get(Role::LA), Some(old_la));
    assert!(c.issues.is_empty());
    // Keys: 5 makes the selected segment L_C.
    h.key_press(egui::Key::Num5);
    h.step();
    let c = &app(&h).state().captures[0];
    assert_eq!(c.draft.get(Role::LC).unwrap().window, window_for_segment(&seg, &view.points));
}

fn truncated_capture() -> (tempfile::TempDir, PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    let capture = dir.path().join("bad_placement");
    std::fs::create_dir(&capture).unwrap();
    let text = std::fs::read_to_string(sample().join("placement_1/positioning.json")).unwrap();
    std::fs::write(capture.join("positioning.json"), &text[..text.len() / 2]).unwrap();
    std::fs::copy(sample().join("placement_1/acquisition.json"), capture.join("acquisition.json")).unwrap();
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
    h.get_by_label("Capture directory").type_text(&capture.display().to_string());
    h.step();
    click(&mut h, "Open capture");
    settle(&mut h);
    let c = &app(&h).state().captures[0];
    assert_eq!(c.status(), CaptureStatus::Error);
    assert_eq!(c.load_error.as_deref(), Some(expected.as_str()));
    assert!(expected.contains("positioning.json"), "{expected}");
    assert!(!h.query_all_by_label(&expected).collect::<Vec<_>>().is_empty(), "error text shown");
    // The app goes on: the good capture still loads.
    push(&mut h, Command::LoadCapture(CaptureSource::Dir { dir: sample().join("placement_2") }));
    settle(&mut h);
    assert_eq!(app(&h).state().captures[1].status(), CaptureStatus::Assigned);
}

#[test]
fn picking_the_other_root_changes_the_pose_or_shows_the_reason() {
    let mut h = loaded_sample();
    click(&mut h, "Solve");
    settle(&mut h);
    let first = app(&h).state().captures[0].solution().unwrap().solution.clone();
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
            let got = &c.solution().expect("solved with the other root").solution;
            assert_eq!(got.chosen_root, other);
            assert!(pose_diff(&got.positioning_from_acquisition, &want.positioning_from_acquisition) < 1e-9);
            assert!(pose_diff(&got.positioning_from_acquisition, &first.positioning_from_acquisition) > 1e-6);
        }
        Err(e) => {
            let shown = format!("refused: {e}");
            assert!(matches!(&c.solved, Some(Err(m)) if *m == e.to_string()));
            assert!(h.query_by_label(&shown).is_some(), "reason shown: {shown}");
        }
    }
    click(&mut h, "Let the solver choose the root");
    settle(&mut h);
    let c = &app(&h).state().captures[0];
    assert_eq!(c.forced_root, None);
    assert_eq!(c.solution().unwrap().solution.chosen_root, first.chosen_root);
}

#[test]
fn a_session_saves_and_restores_the_whole_state() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("session.json");
    let mut h = loaded_sample();
    push(&mut h, Command::LoadCapture(CaptureSource::Dir { dir: sample().join("placement_2") }));
    settle(&mut h);
    let lc = app(&h).state().captures[0].auto.clone().unwrap().unwrap().acquisition_segments[2];
    push(&mut h, Command::SelectSegment(Some((SensorRole::Acquisition, lc))));
    push(&mut h, Command::AssignRole(Role::LA));
    push(&mut h, Command::ClearRole(Role::LC));
    let mut z = app(&h).state().settings.z;
    z.policy = dual_lidar_calib::io::session::ZChoice::Measured;
    z.measured_m = Some(0.9512);
    push(&mut h, Command::SetZ(z));
    h.step();
    h.get_by_label("Session file").focus();
    h.step();
    h.get_by_label("Session file").type_text(&path.display().to_string());
    h.step();
    click(&mut h, "Save session");
    settle(&mut h);
    let saved = app(&h).to_session();
    assert!(path.exists());
    assert_eq!(saved.captures.len(), 2);
    assert!(saved.captures[0].assignment.is_some(), "the hand edit is kept");
    assert!(saved.captures[1].assignment.is_none(), "auto stays auto");

    let mut fresh = harness(AppOptions { rough: None, ..options(vec![]) });
    push(&mut fresh, Command::LoadSession(path.clone()));
    settle(&mut fresh);
    let restored = app(&fresh).to_session();
    assert_eq!(restored, saved);
    let c = &app(&fresh).state().captures[0];
    assert_eq!(c.draft, app(&h).state().captures[0].draft);
    assert_eq!(c.draft.get(Role::LC), None);
    assert_eq!(app(&fresh).state().settings.z.measured_m, Some(0.9512));
}

#[test]
fn the_last_session_reopens_on_start_unless_told_not_to() {
    let config = tempfile::tempdir().unwrap();
    let with_config = AppOptions {
        config_dir: Some(config.path().to_path_buf()),
        ..options(vec![sample().join("placement_3")])
    };
    let mut h = harness(with_config.clone());
    settle(&mut h);
    h.state_mut().as_mut().unwrap().autosave();
    let restore = AppOptions {
        captures: vec![],
        rough: None,
        restore: true,
        ..with_config.clone()
    };
    let mut again = harness(restore.clone());
    settle(&mut again);
    let caps = &app(&again).state().captures;
    assert_eq!(caps.len(), 1);
    assert_eq!(caps[0].source, CaptureSource::Dir { dir: sample().join("placement_3") });
    assert_eq!(caps[0].status(), CaptureStatus::Assigned, "rough pose restored too");
    let mut not = harness(AppOptions { restore: false, ..restore });
    settle(&mut not);
    assert!(app(&not).state().captures.is_empty());
}

#[test]
fn quitting_with_an_unsaved_result_asks_first() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("calibration.json");
    let mut h = loaded_sample();
    click(&mut h, "Solve");
    settle(&mut h);
    assert!(app(&h).state().unsaved_result);
    h.input_mut()
        .viewports
        .entry(egui::ViewportId::ROOT)
        .or_default()
        .events
        .push(egui::ViewportEvent::Close);
    h.step();
    let cancelled = h.output().viewport_output.get(&egui::ViewportId::ROOT).is_some_and(|v| {
        v.commands.contains(&egui::ViewportCommand::CancelClose)
    });
    assert!(cancelled, "close is cancelled while the result is unsaved");
    if let Some(v) = h.input_mut().viewports.get_mut(&egui::ViewportId::ROOT) {
        v.events.clear();
    }
    h.step();
    assert!(app(&h).state().unsaved_result);
    let tree = format!("{:?}", h.root());
    h.step();
    let tree = format!("{tree:?} {:?}", h.root());
    let at = tree.find("Quit").map(|i| &tree[i.saturating_sub(300)..(i + 100).min(tree.len())]);
    assert!(h.query_by_label("Quit without exporting?").is_some(), "{at:?}");
    h.state_mut().as_mut().unwrap().push(Command::ExportResult(out.clone()));
    click(&mut h, "Cancel");
    eprintln!("after cancel: {}", h.query_by_label("Quit without exporting?").is_some());
    settle(&mut h);
    eprintln!("after settle: {} {:?}", h.query_by_label("Quit without exporting?").is_some(), app(&h).state().messages);
    assert!(!app(&h).state().unsaved_result);
    let file = dual_lidar_calib::io::result_file::read_result(&out).unwrap();
    let got = app(&h).state().captures[0].solution().unwrap().solution.positioning_from_acquisition;
    let m = got.to_homogeneous();
    for (r, row) in file.positioning_from_acquisition.iter().enumerate() {
        for (c, v) in row.iter().enumerate() {
            assert!((v - m[(r, c)]).abs() < 1e-12);
        }
    }
    assert!(h.query_by_label("Quit without exporting?").is_none());
}

#[test]
fn typed_rough_fields_are_checked_as_typed() {
    let mut h = harness(AppOptions { rough: None, ..options(vec![]) });
    settle(&mut h);
    let fields = ["x (mm)", "y (mm)", "z (mm)", "roll (°)", "pitch (°)", "yaw (°)"];
    let values = ["-310", "-15", "960", "1", "28.5", "1x"];
    for (f, v) in fields.iter().zip(values) {
        h.get_by_label(f).focus();
        h.step();
        h.get_by_label(f).type_text(v);
        h.step();
        eprintln!("{f}: {:?} {:?}", h.get_by_label(f).value(), app(&h).state().rough);
    }
    assert!(h.query_by_label("fields in red are not numbers").is_some());
    assert!(app(&h).state().rough.is_none());
    h.get_by_label("yaw (°)").focus();
    h.step();
    h.key_press(egui::Key::Backspace);
    h.step();
    assert!(h.query_by_label("fields in red are not numbers").is_none());
    click(&mut h, "Use typed pose");
    let rough = app(&h).state().rough.expect("typed pose applied");
    let pose = dual_lidar_calib::geometry::Pose::from_isometry(&rough);
    assert!((pose.xyz_m[0] + 0.31).abs() < 1e-12);
    assert!((pose.rpy_rad[1] - 28.5f64.to_radians()).abs() < 1e-12);
}
