//! The GUI's 6-DoF mode: on simulated tilted placements (with their
//! `assignment.json`) the refinement chosen by its label equals the core's
//! `refine` run as `dual-lidar-calib solve --mode 6dof` does it, z is
//! estimated, and the export is the full result.
#![cfg(feature = "gui")]

mod gui_common;

use std::path::{Path, PathBuf};

use dual_lidar_calib::gui::AppOptions;
use dual_lidar_calib::io::result_file::read_result;
use dual_lidar_calib::io::session::read_session;
use dual_lidar_calib::refine::{RefineMode, Refinement};
use dual_lidar_calib::sim::{simulate, write_simulation_with, SimConfig, WriteOptions};
use egui_kittest::kittest::Queryable;
use gui_common::*;

/// Writes three tilted placements (with their truth assignments) into `dir`.
fn tilted_captures(dir: &Path) -> Vec<PathBuf> {
    let sim = simulate(&SimConfig {
        tilted: true,
        placements: 3,
        frames: 20,
        seed: 3,
        ..SimConfig::paper()
    })
    .unwrap();
    write_simulation_with(dir, &sim, &WriteOptions { assignments: true }).unwrap();
    sim.captures.iter().map(|c| dir.join(&c.name)).collect()
}

/// The core's entry point in 6-DoF mode, as `solve --mode 6dof` runs it.
fn direct(dirs: &[PathBuf], rough_file: &Path) -> Refinement {
    core_calibrate(dirs, rough_file, RefineMode::Full6Dof, Vec::new())
}

#[test]
fn six_dof_mode_matches_the_core_and_exports_the_full_result() {
    let dir = tempfile::tempdir().unwrap();
    let dirs = tilted_captures(dir.path());
    let rough_file = dir.path().join("rough.json");
    let mut h = harness(AppOptions {
        rough: Some(rough_file.clone()),
        ..options(dirs.clone())
    });
    settle(&mut h);
    assert_eq!(app(&h).state().settings.mode, RefineMode::Level);
    assert!(app(&h).state().current_joint().is_none());

    click(&mut h, "6-DoF (tilted target)");
    settle(&mut h);
    assert_eq!(app(&h).state().settings.mode, RefineMode::Full6Dof);
    let joint = app(&h)
        .state()
        .current_joint()
        .expect("a current 6-DoF refinement")
        .clone();
    let got = &joint.refinement;
    assert_eq!(got.mode, RefineMode::Full6Dof);
    assert_eq!(got.placements.len(), 3);
    let want = direct(&dirs, &rough_file);
    let d = pose_diff(
        &got.positioning_from_acquisition,
        &want.positioning_from_acquisition,
    );
    assert!(d < 1e-9, "GUI and core 6-DoF refinement differ by {d:e}");
    assert!(got.sigma[2].is_some(), "z is estimated in 6-DoF mode");
    assert!(got.sigma.iter().all(|s| s.is_some()), "{:?}", got.sigma);
    // Every axis shows a sigma: nothing is "held".
    assert!(h.query_by_label_contains("held").is_none());
    let pose = app(&h).state().final_pose().unwrap();
    assert!(pose_diff(&pose, &want.positioning_from_acquisition) < 1e-12);

    // The export is the full 6-DoF result.
    let out = dir.path().join("calibration.json");
    push(
        &mut h,
        dual_lidar_calib::gui::ModelCommand::ExportResult(out.clone()),
    );
    settle(&mut h);
    let file = read_result(&out).expect("result written");
    assert_eq!(file.z_source, "estimated");
    assert!(file.sigma.is_some());

    // The mode is kept in the session.
    let session = dir.path().join("session.json");
    push(
        &mut h,
        dual_lidar_calib::gui::ModelCommand::SaveSession(session.clone()),
    );
    settle(&mut h);
    assert_eq!(
        read_session(&session).unwrap().settings.mode,
        RefineMode::Full6Dof
    );

    // Back to level: no closed-form solve, so nothing to export or copy.
    click(&mut h, "level (paper)");
    settle(&mut h);
    assert!(app(&h).state().current_joint().is_none());
}

/// Tilted captures without assignment files: in 6-DoF mode the GUI assigns
/// them automatically without the level assumption, like the CLI, and the
/// joint solve equals the core's.
#[test]
fn six_dof_mode_assigns_tilted_captures_without_files() {
    let dir = tempfile::tempdir().unwrap();
    let sim = simulate(&SimConfig {
        tilted: true,
        placements: 4,
        frames: 20,
        seed: 5,
        ..SimConfig::paper()
    })
    .unwrap();
    write_simulation_with(dir.path(), &sim, &WriteOptions { assignments: false }).unwrap();
    let dirs: Vec<PathBuf> = sim
        .captures
        .iter()
        .map(|c| dir.path().join(&c.name))
        .collect();
    assert!(dirs.iter().all(|d| !d.join("assignment.json").exists()));
    let rough_file = dir.path().join("rough.json");
    let mut h = harness(AppOptions {
        rough: Some(rough_file.clone()),
        ..options(dirs.clone())
    });
    settle(&mut h);
    click(&mut h, "6-DoF (tilted target)");
    settle(&mut h);
    let joint = app(&h)
        .state()
        .current_joint()
        .expect("a 6-DoF refinement on automatically assigned tilted captures")
        .clone();
    assert_eq!(joint.refinement.placements.len(), 4);
    let want = direct(&dirs, &rough_file);
    let d = pose_diff(
        &joint.refinement.positioning_from_acquisition,
        &want.positioning_from_acquisition,
    );
    assert!(d < 1e-9, "GUI and core 6-DoF refinement differ by {d:e}");
}
