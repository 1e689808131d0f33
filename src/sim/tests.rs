//! Tests of the simulator as a whole.

use nalgebra::{Isometry3, Point3, Vector3};

use super::*;
use crate::geometry::Pose;
use crate::scan::json::to_json_string;
use crate::scan::ScanFrame;

fn config(seed: u64, paper: bool, noise: bool, frames: usize, placements: usize) -> SimConfig {
    SimConfig {
        seed,
        frames,
        placements,
        paper,
        noise,
        ..SimConfig::paper()
    }
}

/// World points of beam `i` of `frame` for a sensor at `world_from_sensor`.
fn world_point(
    frame: &ScanFrame,
    i: usize,
    world_from_sensor: &Isometry3<f64>,
) -> Option<Point3<f64>> {
    let r = frame.valid_range_m(i)?;
    let phi = frame.bearing_rad(i);
    Some(world_from_sensor * Point3::new(r * phi.cos(), r * phi.sin(), 0.0))
}

fn scan_fingerprint(sim: &Simulation) -> Vec<String> {
    sim.captures
        .iter()
        .flat_map(|c| {
            [
                to_json_string(&c.capture.positioning),
                to_json_string(&c.capture.acquisition),
            ]
        })
        .collect()
}

#[test]
fn same_seed_gives_identical_scans_and_another_seed_differs() {
    for paper in [true, false] {
        let a = simulate(&config(7, paper, true, 3, 2)).unwrap();
        let b = simulate(&config(7, paper, true, 3, 2)).unwrap();
        let c = simulate(&config(8, paper, true, 3, 2)).unwrap();
        assert_eq!(scan_fingerprint(&a), scan_fingerprint(&b));
        assert_eq!(
            a.positioning_from_acquisition,
            b.positioning_from_acquisition
        );
        assert_ne!(scan_fingerprint(&a), scan_fingerprint(&c));
    }
}

#[test]
fn noise_free_points_lie_exactly_on_their_faces() {
    let mut configs = vec![config(3, true, false, 1, 3)];
    configs.extend((0..5).map(|s| config(100 + s, false, false, 1, 2)));
    for cfg in configs {
        let sim = simulate(&cfg).unwrap();
        let truth = sim.positioning_from_acquisition;
        for cap in &sim.captures {
            let target_from_world = cap.world_from_target.inverse();
            let sensors = [
                (
                    &cap.capture.positioning,
                    &cap.positioning_faces,
                    Isometry3::identity(),
                ),
                (&cap.capture.acquisition, &cap.acquisition_faces, truth),
            ];
            let mut checked = 0;
            for (scan, faces, pose) in sensors {
                let frame = &scan.frames[0];
                for (i, face) in faces.iter().enumerate() {
                    let Some(role) = face else { continue };
                    let p = target_from_world * world_point(frame, i, &pose).unwrap();
                    let off = match role {
                        Role::HA | Role::LA => p.y,
                        Role::HB | Role::LB => p.x,
                        Role::LC => p.z,
                    };
                    assert!(off.abs() < 1e-9, "{role} beam {i}: {off:e} off its face");
                    checked += 1;
                }
            }
            assert!(checked > 200);
        }
    }
}

fn assert_every_role_has_25(sim: &Simulation, what: &str) {
    for cap in &sim.captures {
        assert!(
            labels_in_order(&cap.positioning_faces, &[Role::HB, Role::HA]),
            "{what}"
        );
        assert!(
            labels_in_order(&cap.acquisition_faces, &[Role::LB, Role::LC, Role::LA]),
            "{what}"
        );
        for (role, n) in cap.role_counts() {
            assert!(n >= 25, "{what} {}: {role} has only {n} beams", cap.name);
        }
    }
}

#[test]
fn every_role_gets_25_beams_on_the_paper_rig() {
    let sim = simulate(&config(1, true, false, 1, 5)).unwrap();
    assert_every_role_has_25(&sim, "paper rig");
    let fixed = SimConfig {
        target_placements: Some(paper_placements()),
        ..config(1, true, false, 1, 0)
    };
    let sim = simulate(&fixed).unwrap();
    assert_eq!(sim.captures.len(), 3);
    for cap in &sim.captures {
        for (role, n) in cap.role_counts() {
            assert!(
                n >= 40,
                "paper placement {}: {role} has only {n} beams",
                cap.name
            );
        }
    }
}

#[test]
fn every_role_gets_25_beams_on_50_random_rigs() {
    for seed in 0..50 {
        let sim = simulate(&config(seed, false, false, 1, 2)).unwrap();
        assert_every_role_has_25(&sim, &format!("random rig seed {seed}"));
        let p = Pose::from_isometry(&sim.positioning_from_acquisition);
        assert!((-0.5..=-0.15).contains(&p.xyz_m[0]) && (0.7..=1.1).contains(&p.xyz_m[2]));
        let pitch = p.rpy_rad[1].to_degrees();
        assert!((20.0..=40.0).contains(&pitch), "{pitch}");
    }
}

#[test]
fn range_noise_has_the_models_sigma() {
    let exact = simulate(&config(5, true, false, 1, 1)).unwrap();
    let noisy = simulate(&config(5, true, true, 60, 1)).unwrap();
    let (e, n) = (&exact.captures[0].capture, &noisy.captures[0].capture);
    for (exact_scan, noisy_scan, sigma) in [
        (
            &e.positioning,
            &n.positioning,
            SensorModel::lms111().sigma_m,
        ),
        (
            &e.acquisition,
            &n.acquisition,
            SensorModel::urg04lx_ug01().sigma_m,
        ),
    ] {
        let truth = &exact_scan.frames[0].ranges_m;
        let (mut sum, mut sum2, mut count) = (0.0, 0.0, 0usize);
        for frame in &noisy_scan.frames {
            for (i, &r) in frame.ranges_m.iter().enumerate() {
                if r.is_finite() && truth[i].is_finite() {
                    let err = r - truth[i];
                    sum += err;
                    sum2 += err * err;
                    count += 1;
                }
            }
        }
        assert!(count > 10_000);
        let mean = sum / count as f64;
        let std = (sum2 / count as f64 - mean * mean).sqrt();
        assert!(
            (std / sigma - 1.0).abs() < 0.1,
            "std {std} vs sigma {sigma}"
        );
        assert!(mean.abs() < 0.1 * sigma, "mean {mean}");
        // Rounded to whole millimetres.
        let r = noisy_scan.frames[0]
            .ranges_m
            .iter()
            .find(|r| r.is_finite())
            .unwrap();
        assert!((r * 1000.0 - (r * 1000.0).round()).abs() < 1e-6);
    }
}

#[test]
fn no_return_lies_outside_the_range_limits() {
    // A short-sighted positioning lidar: the far ends of the walls fall out of range.
    let mut short = SensorModel::lms111();
    short.range_max_m = 2.0;
    for (clutter, positioning) in [(true, SensorModel::lms111()), (false, short)] {
        let cfg = SimConfig {
            clutter,
            target_placements: Some(paper_placements()),
            positioning,
            ..config(6, true, true, 5, 0)
        };
        let sim = simulate(&cfg).unwrap();
        let exact = simulate(&SimConfig {
            noise: false,
            frames: 1,
            ..cfg.clone()
        })
        .unwrap();
        let mut no_returns = 0;
        for (cap, ex) in sim.captures.iter().zip(&exact.captures) {
            let sensors = [
                (
                    &cap.capture.positioning,
                    &ex.capture.positioning,
                    &cap.positioning_faces,
                ),
                (
                    &cap.capture.acquisition,
                    &ex.capture.acquisition,
                    &cap.acquisition_faces,
                ),
            ];
            for (scan, exact_scan, faces) in sensors {
                for (i, &r) in exact_scan.frames[0].ranges_m.iter().enumerate() {
                    // Labels only where the exact range is a return.
                    assert!(!(faces[i].is_some() && r.is_nan()), "beam {i}");
                }
                for frame in &scan.frames {
                    for &r in &frame.ranges_m {
                        if r.is_finite() {
                            assert!(r >= frame.range_min_m && r <= frame.range_max_m, "{r}");
                        } else {
                            no_returns += 1;
                        }
                    }
                }
            }
        }
        assert_eq!(
            no_returns > 0,
            !clutter,
            "the room encloses the rig: every beam returns"
        );
        if !clutter {
            assert!(sim.captures.iter().all(|c| c.role_counts()[0].1 > 0));
        }
    }
}

#[test]
fn acquisition_sees_face_c_at_the_board_height() {
    let sim = simulate(&config(2, true, true, 20, 3)).unwrap();
    for cap in &sim.captures {
        let (mut sum, mut count) = (0.0, 0usize);
        for frame in &cap.capture.acquisition.frames {
            for (i, face) in cap.acquisition_faces.iter().enumerate() {
                if *face == Some(Role::LC) {
                    if let Some(p) = world_point(frame, i, &sim.positioning_from_acquisition) {
                        sum += p.z;
                        count += 1;
                    }
                }
            }
        }
        let mean_z = sum / count as f64;
        assert!((mean_z - board_top_z_m()).abs() < 0.003, "{mean_z}");
        assert!((board_top_z_m() - (-0.33)).abs() < 1e-12);
    }
}

#[test]
fn clutter_is_seen_and_can_be_switched_off() {
    let sim = simulate(&config(4, true, false, 1, 1)).unwrap();
    let cap = &sim.captures[0];
    let frame = &cap.capture.positioning.frames[0];
    // The platform body behind P returns within a metre at the rear bearings.
    let body = (0..frame.ranges_m.len())
        .filter(|&i| frame.bearing_rad(i).abs() > 2.0)
        .filter_map(|i| frame.valid_range_m(i))
        .any(|r| r < 1.0);
    assert!(body, "the LMS111 should see the platform body");
    // The acquisition lidar sees the rack behind it with its rear side beams.
    let a = &cap.capture.acquisition.frames[0];
    let rack = (0..a.ranges_m.len())
        .filter(|&i| a.bearing_rad(i).abs() > 1.7)
        .filter_map(|i| a.valid_range_m(i))
        .any(|r| r < 1.0);
    assert!(rack, "the URG should see the mast rack");

    let bare = simulate(&SimConfig {
        clutter: false,
        ..config(4, true, false, 1, 1)
    })
    .unwrap();
    let cap = &bare.captures[0];
    let target_from_world = cap.world_from_target.inverse();
    for (scan, pose) in [
        (&cap.capture.positioning, Isometry3::identity()),
        (&cap.capture.acquisition, bare.positioning_from_acquisition),
    ] {
        let frame = &scan.frames[0];
        for i in 0..frame.ranges_m.len() {
            if let Some(p) = world_point(frame, i, &pose) {
                let q = target_from_world * p;
                let eps = 1e-9;
                assert!(
                    q.x > -eps && q.y > -eps && q.x < 1.2 + eps && q.y < 1.2 + eps,
                    "{q}"
                );
            }
        }
    }
}

#[test]
fn rough_pose_differs_from_truth_within_the_bounds() {
    for seed in 0..20 {
        let sim = simulate(&config(seed, false, false, 1, 1)).unwrap();
        let t = Pose::from_isometry(&sim.positioning_from_acquisition);
        let r = Pose::from_isometry(&sim.rough);
        for k in 0..3 {
            let dt = (r.xyz_m[k] - t.xyz_m[k]).abs();
            let dr = (r.rpy_rad[k] - t.rpy_rad[k]).abs();
            assert!(
                dt <= ROUGH_TRANSLATION_ERROR_M + 1e-12 && dr <= ROUGH_ROTATION_ERROR_RAD + 1e-9
            );
        }
        assert_ne!(sim.rough, sim.positioning_from_acquisition);
    }
}

#[test]
fn impossible_setups_are_errors() {
    // Scan plane tilted up: it never reaches the floor ahead.
    let up = SimConfig {
        truth: Some(Pose::new([-0.33, 0.0, 0.95], [0.0, -0.5, 0.0]).to_isometry()),
        ..config(1, true, false, 1, 1)
    };
    let err = simulate(&up).unwrap_err().to_string();
    assert!(err.contains("placement"), "{err}");
    // Acquisition lidar inside the platform body.
    let inside = SimConfig {
        truth: Some(Pose::new([-0.8, 0.0, 0.0], [0.0, 0.5, 0.0]).to_isometry()),
        ..config(1, true, false, 1, 1)
    };
    assert!(simulate(&inside).is_err());
    assert!(simulate(&config(1, true, false, 0, 1)).is_err());
}

#[test]
fn captures_are_valid_scans_with_sensor_and_stamps() {
    let sim = simulate(&config(1, true, true, 4, 1)).unwrap();
    let cap = &sim.captures[0];
    assert_eq!(cap.name, "placement_1");
    let p = &cap.capture.positioning;
    let a = &cap.capture.acquisition;
    p.validate().unwrap();
    a.validate().unwrap();
    assert_eq!(p.sensor, Some(SensorRole::Positioning));
    assert_eq!(a.sensor, Some(SensorRole::Acquisition));
    assert_eq!(p.frames.len(), 4);
    assert_eq!(p.frames[0].ranges_m.len(), 541);
    assert_eq!(a.frames[0].ranges_m.len(), 682);
    assert_eq!(cap.positioning_faces.len(), 541);
    assert_eq!(cap.acquisition_faces.len(), 682);
    assert!((p.frames[1].stamp_s.unwrap() - 0.02).abs() < 1e-12);
    assert!((a.frames[1].stamp_s.unwrap() - 0.1).abs() < 1e-12);
}

#[test]
fn label_order_check_refuses_gaps_and_swaps() {
    use Role::*;
    let ok = [None, Some(HB), Some(HB), Some(HA), None];
    assert!(labels_in_order(&ok, &[HB, HA]));
    assert!(!labels_in_order(&ok, &[HA, HB]));
    assert!(!labels_in_order(&[Some(HB), None, Some(HA)], &[HB, HA]));
    assert!(!labels_in_order(&[Some(HB), Some(HA), Some(HB)], &[HB, HA]));
}

mod tilted;
