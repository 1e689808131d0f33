//! Tests of tilted placements (the 6-DoF mode).

use super::*;

fn tilted(seed: u64, placements: usize) -> SimConfig {
    SimConfig {
        tilted: true,
        ..config(seed, true, false, 1, placements)
    }
}

#[test]
fn tilted_placements_have_no_level_face_and_enough_beams() {
    let (lo, hi) = TILT_RANGE_RAD;
    for seed in 0..12 {
        let sim = simulate(&tilted(seed, 2)).unwrap();
        assert_every_role_has_25(&sim, &format!("tilted seed {seed}"));
        for cap in &sim.captures {
            let p = cap.placement;
            for a in [p.tilt_roll_rad, p.tilt_pitch_rad] {
                assert!(a.abs() >= lo - 1e-12 && a.abs() <= hi + 1e-12, "{p:?}");
            }
            p.validate().unwrap();
            assert!(p.lowest_z_m() >= -POSITIONING_HEIGHT_M - 1e-9, "{p:?}");
            // No face horizontal or vertical: every normal at least 5° from both.
            let r = cap.world_from_target.rotation;
            for axis in [Vector3::x(), Vector3::y(), Vector3::z()] {
                let up = (r * axis).z.abs();
                assert!(
                    up > 5f64.to_radians().sin() && up < 85f64.to_radians().sin(),
                    "{p:?}"
                );
            }
            // The pose is [x, y, board top + height, roll, pitch, yaw].
            let pose = Pose::from_isometry(&cap.world_from_target);
            assert!((pose.rpy_rad[0] - p.tilt_roll_rad).abs() < 1e-9);
            assert!((pose.rpy_rad[1] - p.tilt_pitch_rad).abs() < 1e-9);
            assert!((pose.xyz_m[2] - board_top_z_m() - p.height_m).abs() < 1e-12);
            let back = TargetPlacement::from_world_from_target(&cap.world_from_target);
            let d =
                back.world_from_target().to_homogeneous() - cap.world_from_target.to_homogeneous();
            assert!(d.norm() < 1e-9, "{back:?} vs {p:?}");
        }
    }
}

#[test]
fn tilted_noise_free_points_lie_on_their_faces() {
    let sim = simulate(&tilted(5, 3)).unwrap();
    for cap in &sim.captures {
        let target_from_world = cap.world_from_target.inverse();
        for (scan, faces, pose) in [
            (
                &cap.capture.positioning,
                &cap.positioning_faces,
                Isometry3::identity(),
            ),
            (
                &cap.capture.acquisition,
                &cap.acquisition_faces,
                sim.positioning_from_acquisition,
            ),
        ] {
            for (i, face) in faces.iter().enumerate() {
                let Some(role) = face else { continue };
                let p = target_from_world * world_point(&scan.frames[0], i, &pose).unwrap();
                let off = match role {
                    Role::HA | Role::LA => p.y,
                    Role::HB | Role::LB => p.x,
                    Role::LC => p.z,
                };
                assert!(off.abs() < 1e-9, "{role} beam {i}: {off:e}");
            }
        }
    }
}

#[test]
fn level_placements_ignore_the_tilt_fields_defaults() {
    // Files written before the tilt existed still read.
    let old: TargetPlacement =
        serde_json::from_str(r#"{"distance_m": 2.2, "bearing_rad": 0.1, "yaw_offset_rad": -0.05}"#)
            .unwrap();
    assert_eq!(old, TargetPlacement::level(2.2, 0.1, -0.05));
    assert!(!old.is_tilted());
    assert_eq!(old.world_from_target(), world_from_target(2.2, 0.1, -0.05));
    // A level target through the floor, or propped below its board top, is refused.
    let sunk = TargetPlacement {
        tilt_pitch_rad: 0.3,
        ..old
    };
    assert!(sunk.validate().is_err());
    assert!(propped(sunk).validate().is_ok());
    assert!(TargetPlacement {
        height_m: -0.1,
        ..old
    }
    .validate()
    .is_err());
}

#[test]
fn truth_assignment_selects_exactly_the_labelled_beams() {
    for cfg in [tilted(2, 2), config(2, true, true, 5, 2)] {
        let sim = simulate(&cfg).unwrap();
        for cap in &sim.captures {
            let assignment = truth_assignment(cap).unwrap();
            assignment.validate().unwrap();
            for (scan, labels) in [
                (&cap.capture.positioning, &cap.positioning_faces),
                (&cap.capture.acquisition, &cap.acquisition_faces),
            ] {
                let points = crate::scan::AveragedScan::from_scan(scan).points();
                for role in Role::ALL
                    .into_iter()
                    .filter(|r| Some(r.sensor()) == scan.sensor)
                {
                    let selected: Vec<usize> = assignment
                        .window(role)
                        .select(&points)
                        .iter()
                        .map(|p| p.beam)
                        .collect();
                    let labelled: Vec<usize> = points
                        .iter()
                        .filter(|p| labels[p.beam] == Some(role))
                        .map(|p| p.beam)
                        .collect();
                    assert_eq!(selected, labelled, "{role}");
                }
            }
        }
    }
}

#[test]
fn written_tilted_simulation_carries_its_assignments() {
    let sim = simulate(&tilted(3, 2)).unwrap();
    let dir = tempfile::tempdir().unwrap();
    write_simulation_with(dir.path(), &sim, &WriteOptions { assignments: true }).unwrap();
    let truth = read_truth(&dir.path().join("truth.json")).unwrap();
    for (cap, t) in sim.captures.iter().zip(&truth.placements) {
        assert_eq!(t.placement, cap.placement);
        let loaded = crate::io::load_capture_dir(&dir.path().join(&cap.name)).unwrap();
        assert_eq!(loaded.assignment, Some(truth_assignment(cap).unwrap()));
    }
    // Without the option no assignment is written.
    let plain = tempfile::tempdir().unwrap();
    write_simulation(plain.path(), &sim).unwrap();
    assert!(!plain
        .path()
        .join("placement_1")
        .join("assignment.json")
        .exists());
}
