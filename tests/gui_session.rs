//! The GUI driven headlessly with egui_kittest: session save and restore,
//! reopening the last session, quitting with an unsaved result, typed rough pose.
#![cfg(feature = "gui")]

mod gui_common;

use dual_lidar_calib::assign::Role;
use dual_lidar_calib::gui::model::CaptureStatus;
use dual_lidar_calib::gui::{AppOptions, ModelCommand as Command};
use dual_lidar_calib::io::session::CaptureSource;
use dual_lidar_calib::scan::SensorRole;
use egui_kittest::kittest::Queryable;
use gui_common::*;

#[test]
fn a_session_saves_and_restores_the_whole_state() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("session.json");
    let mut h = loaded_sample();
    push(
        &mut h,
        Command::LoadCapture(CaptureSource::Dir {
            dir: sample().join("placement_2"),
        }),
    );
    settle(&mut h);
    let lc = first_auto(&h).acquisition_segments[2];
    push(
        &mut h,
        Command::SelectSegment(Some((SensorRole::Acquisition, lc))),
    );
    push(&mut h, Command::AssignRole(Role::LA));
    push(&mut h, Command::ClearRole(Role::LC));
    let mut z = app(&h).state().settings.z;
    z.policy = dual_lidar_calib::io::session::ZChoice::Measured;
    z.measured_m = Some(0.9512);
    push(&mut h, Command::SetZ(z));
    h.step();
    h.get_by_label("Session file").focus();
    h.step();
    h.get_by_label("Session file")
        .type_text(&path.display().to_string());
    h.step();
    click(&mut h, "Save session");
    settle(&mut h);
    let saved = app(&h).to_session();
    assert!(path.exists());
    assert_eq!(saved.captures.len(), 2);
    assert!(
        saved.captures[0].assignment.is_some(),
        "the hand edit is kept"
    );
    assert!(saved.captures[1].assignment.is_none(), "auto stays auto");

    let mut fresh = harness(AppOptions {
        rough: None,
        ..options(vec![])
    });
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
    assert_eq!(
        caps[0].source,
        CaptureSource::Dir {
            dir: sample().join("placement_3")
        }
    );
    assert_eq!(
        app(&again).state().status(&caps[0]),
        CaptureStatus::Assigned,
        "rough pose restored too"
    );
    let mut not = harness(AppOptions {
        restore: false,
        ..restore
    });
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
    request_close(&mut h);
    h.step();
    let cancelled = h
        .output()
        .viewport_output
        .get(&egui::ViewportId::ROOT)
        .is_some_and(|v| v.commands.contains(&egui::ViewportCommand::CancelClose));
    assert!(cancelled, "close is cancelled while the result is unsaved");
    h.step();
    assert!(app(&h).state().unsaved_result);
    h.step();
    assert!(
        h.query_by_label("Quit without exporting?").is_some(),
        "the question is asked"
    );
    h.state_mut()
        .as_mut()
        .unwrap()
        .push(Command::ExportResult(out.clone()));
    h.get_by_label("Cancel").click_accesskit();
    h.step();
    h.step();
    settle(&mut h);
    assert!(!app(&h).state().unsaved_result);
    let file = dual_lidar_calib::io::result_file::read_result(&out).unwrap();
    // One placement is refined too: the file carries the refined pose and its sigma.
    assert!(file.sigma.is_some());
    let got = app(&h)
        .state()
        .current_joint()
        .expect("joint refinement of the one placement")
        .refinement
        .positioning_from_acquisition;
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
    let mut h = harness(AppOptions {
        rough: None,
        ..options(vec![])
    });
    settle(&mut h);
    let fields = [
        "x (mm)",
        "y (mm)",
        "z (mm)",
        "roll (°)",
        "pitch (°)",
        "yaw (°)",
    ];
    let values = ["-310", "-15", "960", "1", "28.5", "1x"];
    for (f, v) in fields.iter().zip(values) {
        h.get_by_label(f).focus();
        h.step();
        h.get_by_label(f).type_text(v);
        h.step();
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
