//! What a drive hands out besides the scans: the written trajectory's
//! error, the files and their truth read back, refusals.

use nalgebra::Isometry3;

use super::tests::{exact, iso_close, short};
use super::*;
use crate::scan::json::to_json_string;

#[test]
fn drive_files_round_trip() {
    let config = DriveConfig {
        trajectory_noise: Some(TrajectoryNoise::typical()),
        acquisition_clock_offset_s: 0.25,
        ..short(DriveConfig::cube_room(), 4.0)
    };
    let drive = simulate_drive(&config).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("new/drive");
    write_drive_dir(&out, &drive).unwrap();
    let truth = read_drive_truth(&out.join(DRIVE_TRUTH_FILE)).unwrap();
    let t = &drive.truth;
    assert!(iso_close(
        &truth.positioning_from_acquisition,
        &t.positioning_from_acquisition,
        1e-12
    ));
    assert!(iso_close(&truth.rough, &t.rough, 1e-12));
    assert!(iso_close(
        &truth.cube.unwrap().world_from_cube,
        &t.cube.unwrap().world_from_cube,
        1e-12
    ));
    assert_eq!(truth.planes, t.planes);
    assert_eq!(truth.world, t.world);
    assert_eq!(truth.corridor, t.corridor);
    assert_eq!(truth.acquisition_clock_offset_s, 0.25);
    for (file, scan) in [
        (POSITIONING_FILE, &drive.positioning),
        (ACQUISITION_FILE, &drive.acquisition),
    ] {
        let read = crate::io::read_scan_file(&out.join(file)).unwrap();
        assert_eq!(to_json_string(&read), to_json_string(scan));
        assert_eq!(read.sensor, scan.sensor);
        assert_eq!(read.model, scan.model);
        assert_eq!(
            read.frames[3].time_increment_s,
            scan.frames[3].time_increment_s
        );
    }
    for (file, trajectory) in [
        (TRAJECTORY_FILE, &drive.trajectory),
        (TRAJECTORY_TRUTH_FILE, &drive.trajectory_truth),
    ] {
        let read = crate::trajectory::tum::read_tum(&out.join(file)).unwrap();
        assert_eq!(read.stamps_s(), trajectory.stamps_s());
        for (a, b) in read.poses().iter().zip(trajectory.poses()) {
            assert!(iso_close(a, b, 1e-12));
        }
    }
    let rough = crate::io::read_rough_pose(&out.join(ROUGH_FILE)).unwrap();
    assert!(iso_close(&rough, &t.rough, 1e-12));
    let text = std::fs::read_to_string(out.join(DRIVE_TRUTH_FILE)).unwrap();
    assert!(text.contains("time_offset_s = -acquisition_clock_offset_s"));
    // Errors name the file.
    let bad = out.join("bad.json");
    std::fs::write(&bad, "{\"planes\": 3}").unwrap();
    let e = read_drive_truth(&bad).unwrap_err().to_string();
    assert!(e.contains("bad.json"), "{e}");
}

/// The written trajectory's drift grows as configured per √s and its
/// jitter has the configured spread; height, roll and pitch stay exact.
#[test]
fn noisy_trajectory_differs_from_truth_by_the_configured_order() {
    let base = exact(short(DriveConfig::cube_room(), 40.0));
    let errors = |noise: TrajectoryNoise| {
        let drive = simulate_drive(&DriveConfig {
            trajectory_noise: Some(noise),
            ..base.clone()
        })
        .unwrap();
        assert_eq!(
            drive.trajectory.stamps_s(),
            drive.trajectory_truth.stamps_s()
        );
        drive
            .trajectory
            .poses()
            .iter()
            .zip(drive.trajectory_truth.poses())
            .map(|(w, t)| {
                let d = w.translation.vector - t.translation.vector;
                let turn = w.rotation * t.rotation.inverse();
                assert!(d.z.abs() < 1e-12);
                let (roll, pitch, yaw) = turn.euler_angles();
                assert!(roll.abs() < 1e-12 && pitch.abs() < 1e-12);
                [d.x, d.y, yaw]
            })
            .collect::<Vec<_>>()
    };
    let rms = |v: &mut dyn Iterator<Item = f64>| {
        let (s, n) = v.fold((0.0, 0usize), |(s, n), x| (s + x * x, n + 1));
        (s / n as f64).sqrt()
    };
    let jitter = errors(TrajectoryNoise {
        drift_m_per_sqrt_s: 0.0,
        yaw_drift_rad_per_sqrt_s: 0.0,
        jitter_m: 0.004,
        jitter_yaw_rad: 0.002,
    });
    let r = rms(&mut jitter.iter().flat_map(|e| [e[0], e[1]]));
    assert!((r / 0.004 - 1.0).abs() < 0.05, "{r}");
    let r = rms(&mut jitter.iter().map(|e| e[2]));
    assert!((r / 0.002 - 1.0).abs() < 0.05, "{r}");
    let drift = errors(TrajectoryNoise {
        drift_m_per_sqrt_s: 0.01,
        yaw_drift_rad_per_sqrt_s: 0.001,
        jitter_m: 0.0,
        jitter_yaw_rad: 0.0,
    });
    // Steps of a random walk: σ·√dt each.
    let root_dt = 0.02_f64.sqrt();
    let steps = |k: usize| drift.windows(2).map(move |w| w[1][k] - w[0][k]);
    let r = rms(&mut steps(0).chain(steps(1)));
    assert!((r / (0.01 * root_dt) - 1.0).abs() < 0.05, "{r}");
    let r = rms(&mut steps(2));
    assert!((r / (0.001 * root_dt) - 1.0).abs() < 0.05, "{r}");
    // After 40 s the drift is centimetres (σ = 63 mm per axis), not metres.
    let last = drift.last().unwrap();
    assert!(last[0].hypot(last[1]) < 0.4, "{last:?}");
    let bad = TrajectoryNoise {
        jitter_m: -1.0,
        ..TrajectoryNoise::typical()
    };
    assert!(simulate_drive(&DriveConfig {
        trajectory_noise: Some(bad),
        ..base
    })
    .is_err());
}

#[test]
fn unusable_configs_are_refused_in_words() {
    let base = short(DriveConfig::cube_room(), 2.0);
    let slow = DriveConfig {
        speed_mps: 0.0,
        ..base.clone()
    };
    assert!(simulate_drive(&slow)
        .unwrap_err()
        .to_string()
        .contains("speed"));
    let high = DriveConfig {
        positioning_from_acquisition: Isometry3::translation(0.0, 0.0, 3.0),
        ..base.clone()
    };
    let e = simulate_drive(&high).unwrap_err().to_string();
    assert!(e.contains("acquisition lidar"), "{e}");
    let clock = DriveConfig {
        acquisition_clock_offset_s: f64::NAN,
        ..base
    };
    assert!(simulate_drive(&clock).is_err());
}
