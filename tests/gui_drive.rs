//! The GUI's drive check, driven headlessly: a simulated drive round the
//! cube room and a result file from `solve` on the sample placements; type
//! the files, Reconstruct (the UI keeps drawing while the job runs), see
//! both reconstructions from above with their crispness and a section,
//! switch views, export the calibrated cloud; a missing file is an error
//! in words.
#![cfg(feature = "gui")]

mod gui_common;

use std::process::Command;
use std::time::{Duration, Instant};

use dual_lidar_calib::gui::{
    DRIVE_BUTTON_LABEL, DRIVE_WINDOW_TITLE, EXPORT_CLOUD_LABEL, RECONSTRUCT_LABEL,
};
use dual_lidar_calib::sim::drive::{simulate_drive, write_drive_dir, DriveConfig};
use egui_kittest::kittest::Queryable;
use gui_common::*;

const BIN: &str = env!("CARGO_BIN_EXE_dual-lidar-calib");

fn step_until(
    h: &mut egui_kittest::Harness<'static, App>,
    what: &str,
    done: impl Fn(&dual_lidar_calib::gui::CalibApp) -> bool,
) -> usize {
    let start = Instant::now();
    let mut steps = 0;
    while !done(app(h)) {
        assert!(
            start.elapsed() < Duration::from_secs(120),
            "timed out waiting for {what}"
        );
        h.step();
        steps += 1;
        std::thread::sleep(Duration::from_millis(5));
    }
    steps
}

#[test]
fn reconstruct_a_drive_compare_rough_and_calibrated_and_export_the_cloud() {
    let dir = tempfile::tempdir().unwrap();
    let drive = simulate_drive(&DriveConfig {
        duration_s: Some(25.0),
        ..DriveConfig::cube_room()
    })
    .unwrap();
    write_drive_dir(dir.path(), &drive).unwrap();
    let calibration = dir.path().join("calibration.json");
    let s = sample();
    let solved = Command::new(BIN)
        .arg("solve")
        .args((1..=3).map(|k| s.join(format!("placement_{k}"))))
        .arg("--rough")
        .arg(s.join("rough.json"))
        .arg("--out")
        .arg(&calibration)
        .output()
        .unwrap();
    assert!(solved.status.success());

    let mut h = harness_sized(options(vec![]), [1400.0, 1000.0]);
    settle(&mut h);
    click(&mut h, DRIVE_BUTTON_LABEL);
    h.step();
    h.get_by_label_contains(DRIVE_WINDOW_TITLE);
    // Without files, Reconstruct says what is missing and starts nothing.
    click(&mut h, RECONSTRUCT_LABEL);
    h.step();
    h.get_by_label("give the acquisition scans");
    assert!(!app(&h).state().drive.running());

    let path = |name: &str| dir.path().join(name).display().to_string();
    replace_text(&mut h, "Acquisition scans", &path("acquisition.json"));
    replace_text(&mut h, "Trajectory (TUM)", &path("trajectory.tum"));
    replace_text(
        &mut h,
        "Calibration result",
        &calibration.display().to_string(),
    );
    click(&mut h, RECONSTRUCT_LABEL);
    h.step();
    assert!(
        app(&h).state().drive.running(),
        "the job runs off the UI thread"
    );
    let steps = step_until(&mut h, "the drive to be reconstructed", |a| {
        a.state().drive.outcome.is_some()
    });
    assert!(steps > 0, "the UI drew frames while the job ran");
    {
        let drive = &app(&h).state().drive;
        assert!(drive.error.is_none(), "{:?}", drive.error);
        let report = &drive.outcome.as_ref().unwrap().report;
        assert_eq!(report.candidates.len(), 2);
        let (r, c) = (
            report.candidates[0].crispness.unwrap(),
            report.candidates[1].crispness.unwrap(),
        );
        assert!(c.median_thickness_m < r.median_thickness_m);
        assert!(report
            .notes
            .iter()
            .any(|n| n.contains("clock offset estimated")));
    }
    h.step();
    h.get_by_label_contains("rough extrinsic: from above");
    h.get_by_label_contains("calibrated extrinsic: from above");
    h.get_by_label_contains("median local thickness (mm)");
    // The section at 5 m: a width, or in words why there is none (a room cut diagonally).
    let section = app(&h)
        .state()
        .drive
        .outcome
        .as_ref()
        .unwrap()
        .report
        .candidates[1]
        .section
        .clone()
        .unwrap();
    match &section.width {
        Ok(w) => h.get_by_label_contains(&format!("calibrated: width {:.1}", w.width_m * 1e3)),
        Err(e) => h.get_by_label(&format!("calibrated: {e}")),
    };
    h.get_by_label_contains("note: the calibrated extrinsic is crisper");

    // One view at a time.
    click(&mut h, "Calibrated");
    h.step();
    assert_eq!(
        h.query_all_by_label_contains("rough extrinsic: from above")
            .count(),
        0
    );
    h.get_by_label_contains("calibrated extrinsic: from above");

    // Export the calibrated cloud.
    let cloud = dir.path().join("cloud.ply");
    replace_text(&mut h, "Cloud file", &cloud.display().to_string());
    click(&mut h, EXPORT_CLOUD_LABEL);
    step_until(&mut h, "the cloud to be written", |a| {
        a.state().drive.message.is_some() || a.state().drive.error.is_some()
    });
    assert!(app(&h).state().drive.error.is_none());
    let text = std::fs::read_to_string(&cloud).unwrap();
    assert!(text.starts_with("ply\n") && text.contains("property float thickness"));
    h.step();
    h.get_by_label_contains("wrote");

    // A missing trajectory is an error naming it.
    replace_text(&mut h, "Trajectory (TUM)", &path("missing.tum"));
    click(&mut h, RECONSTRUCT_LABEL);
    step_until(&mut h, "the error", |a| a.state().drive.error.is_some());
    let e = app(&h).state().drive.error.clone().unwrap();
    assert!(e.contains("missing.tum"), "{e}");
}
