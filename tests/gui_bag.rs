//! The GUI's ROS bag window and robot-stack exports, driven headlessly:
//! open a bag by typing its path, the still windows found are the bag's
//! placements, edit and untick windows, import them as captures that solve
//! like the originals; cancel a scan; export URDF / the report with the
//! frame names typed, kept in the session.
#![cfg(feature = "gui")]

mod gui_common;

use std::path::{Path, PathBuf};

use dual_lidar_calib::bag::write::{write_drive, BagKind, DriveSpec, McapCompression};
use dual_lidar_calib::gui::command::BagCommand;
use dual_lidar_calib::gui::{ModelCommand, EXPORT_AS_LABEL, IMPORT_LABEL, REPORT_LABEL};
use dual_lidar_calib::io::load_capture_dir;
use egui_kittest::kittest::Queryable;
use gui_common::*;

/// The sample's three placements.
fn sample_captures() -> Vec<dual_lidar_calib::scan::Capture> {
    (1..=3)
        .map(|k| {
            load_capture_dir(&sample().join(format!("placement_{k}")))
                .unwrap()
                .capture
        })
        .collect()
}

/// A drive past the sample's three placements at 10 Hz per lidar.
fn drive_bag(dir: &Path) -> PathBuf {
    let captures = sample_captures();
    let path = dir.join("drive.mcap");
    let spec = DriveSpec {
        rate_hz: (10.0, 10.0),
        ..DriveSpec::default()
    };
    write_drive(
        &path,
        BagKind::Mcap(McapCompression::Zstd),
        &captures,
        &spec,
    )
    .unwrap();
    path
}

fn type_into(h: &mut egui_kittest::Harness<'static, App>, label: &str, text: &str) {
    h.get_by_label(label).focus();
    h.step();
    h.get_by_label(label).type_text(text);
    h.step();
}

#[test]
fn a_bag_opened_by_path_gives_its_placements_and_they_solve() {
    let dir = tempfile::tempdir().unwrap();
    let bag = drive_bag(dir.path());
    let mut h = harness(options(vec![]));
    settle(&mut h);
    click(&mut h, "From a ROS bag…");
    for _ in 0..3 {
        h.step();
    }
    type_into(&mut h, "Bag", &bag.display().to_string());
    click(&mut h, "Open bag");
    settle(&mut h);
    {
        let state = &app(&h).state().bag;
        assert!(state.error.is_none(), "{:?}", state.error);
        let topics = state
            .topics
            .as_ref()
            .expect("topics guessed from their names");
        assert_eq!(topics.positioning, "/positioning/scan");
        assert_eq!(topics.acquisition, "/acquisition/scan");
        assert_eq!(state.windows.len(), 3, "{:?}", state.windows);
        assert!(state.timeline.is_some());
    }
    // Every window is listed with its tick box; the import button counts them.
    for k in 1..=3 {
        h.get_by_label(&format!("window {k}"));
    }
    h.get_by_label(&format!("{IMPORT_LABEL} (3)"));
    // Untick the third, then import the other two.
    click(&mut h, "window 3");
    h.get_by_label(&format!("{IMPORT_LABEL} (2)"));
    let out = dir.path().join("captures");
    push(
        &mut h,
        ModelCommand::Bag(BagCommand::Import { out: out.clone() }),
    );
    settle(&mut h);
    let state = app(&h).state();
    assert_eq!(state.bag.imported.len(), 2, "{:?}", state.bag.imported);
    assert_eq!(state.captures.len(), 2);
    for k in 1..=2 {
        let loaded = load_capture_dir(&out.join(format!("window_{k}"))).unwrap();
        let original = load_capture_dir(&sample().join(format!("placement_{k}"))).unwrap();
        assert_eq!(
            loaded.capture.acquisition.frames.len(),
            original.capture.acquisition.frames.len()
        );
        assert!(out.join(format!("window_{k}/source.json")).is_file());
    }
    // The imported captures solve; the result is close to the sample's own.
    // The window stepped aside after the import: the button is reachable.
    assert!(
        !app(&h).panels_bag_open(),
        "the bag window stays open over the captures"
    );
    click(&mut h, "Solve all (2)");
    settle(&mut h);
    let joint = app(&h)
        .state()
        .current_joint()
        .unwrap_or_else(|| panic!("no joint result: {:?}", app(&h).state().messages));
    let core = core_calibrate(
        &[sample().join("placement_1"), sample().join("placement_2")],
        &sample().join("rough.json"),
        dual_lidar_calib::refine::RefineMode::Level,
        vec![],
    );
    let diff = pose_diff(
        &joint.refinement.positioning_from_acquisition,
        &core.positioning_from_acquisition,
    );
    // The bag holds the ranges as f32 (sub-micrometre rounding).
    assert!(diff < 1e-4, "the pose from the bag differs by {diff}");
}

#[test]
fn a_scan_can_be_cancelled_and_bad_bags_are_shown() {
    let dir = tempfile::tempdir().unwrap();
    // A long drive (thousands of scans), so the read is still running when
    // Cancel arrives, on any machine.
    let captures = sample_captures();
    let bag = dir.path().join("long.mcap");
    let spec = DriveSpec {
        still_s: 40.0,
        ..DriveSpec::default()
    };
    write_drive(&bag, BagKind::Mcap(McapCompression::None), &captures, &spec).unwrap();
    let mut h = harness(options(vec![]));
    settle(&mut h);
    push(&mut h, ModelCommand::Bag(BagCommand::Open(bag.clone())));
    push(&mut h, ModelCommand::Bag(BagCommand::Cancel));
    settle(&mut h);
    let state = &app(&h).state().bag;
    assert!(state.job.is_none());
    assert_eq!(
        state.error.as_deref(),
        Some("cancelled"),
        "{:?}",
        state.error
    );
    // A file that is not a bag: the core's error, no panic.
    let junk = dir.path().join("junk.bag");
    std::fs::write(&junk, b"not a bag at all").unwrap();
    push(&mut h, ModelCommand::Bag(BagCommand::Open(junk.clone())));
    settle(&mut h);
    let e = app(&h).state().bag.error.clone().unwrap();
    assert!(e.contains("junk.bag") && e.contains("not a"), "{e}");
}

#[test]
fn ros_exports_use_the_typed_frames_and_the_session_keeps_them() {
    let dir = tempfile::tempdir().unwrap();
    let mut h = harness(options(
        (1..=3)
            .map(|k| sample().join(format!("placement_{k}")))
            .collect(),
    ));
    settle(&mut h);
    click(&mut h, "Solve all (3)");
    settle(&mut h);
    // Type frame names (select all, then type).
    for (label, name) in [
        ("parent frame", "base_laser"),
        ("child frame", "tilted_laser"),
    ] {
        h.get_by_label(label).focus();
        h.step();
        h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::A);
        h.step();
        h.get_by_label(label).type_text(name);
        h.step();
    }
    h.step();
    assert_eq!(app(&h).state().export_frames.parent, "base_laser");
    assert_eq!(app(&h).state().export_frames.child, "tilted_laser");
    let urdf = dir.path().join("rig.urdf");
    h.get_by_label("Export file").focus();
    h.step();
    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::A);
    h.get_by_label("Export file")
        .type_text(&urdf.display().to_string());
    h.step();
    click(&mut h, EXPORT_AS_LABEL);
    settle(&mut h);
    let text = std::fs::read_to_string(&urdf).unwrap();
    assert!(text.contains(r#"<parent link="base_laser"/>"#), "{text}");
    assert!(text.contains(r#"<child link="tilted_laser"/>"#), "{text}");
    // The exported origin is the result's pose.
    let joint = app(&h).state().current_joint().unwrap();
    let x = joint.result.xyz[0];
    assert!(
        text.contains(&format!("{x}")),
        "x {x} not at full precision in {text}"
    );
    // One click: the report beside the result file.
    click(&mut h, REPORT_LABEL);
    settle(&mut h);
    let (format, report) = app(&h).state().last_exports.last().unwrap().clone();
    assert_eq!(format.name(), "report");
    let html = std::fs::read_to_string(&report).unwrap();
    assert!(html.contains("<svg") && html.contains("tilted_laser"));
    let _ = std::fs::remove_file(&report);
    // The session keeps the frames.
    let session = dir.path().join("session.json");
    push(&mut h, ModelCommand::SaveSession(session.clone()));
    settle(&mut h);
    let mut fresh = harness(options(vec![]));
    settle(&mut fresh);
    push(&mut fresh, ModelCommand::LoadSession(session));
    settle(&mut fresh);
    assert_eq!(app(&fresh).state().export_frames.parent, "base_laser");
    assert_eq!(app(&fresh).state().export_frames.child, "tilted_laser");
}
