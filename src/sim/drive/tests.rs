use nalgebra::{Isometry3, Point3};

use super::*;
use crate::scan::json::to_json_string;
use crate::scan::ScanFrame;

/// The world point of beam `i` of a frame of the lidar at
/// `positioning_from_lidar`, placed with the true trajectory at `t`.
fn place(
    drive: &SimDrive,
    positioning_from_lidar: &Isometry3<f64>,
    frame: &ScanFrame,
    i: usize,
    t: f64,
) -> Option<Point3<f64>> {
    let r = frame.valid_range_m(i)?;
    let phi = frame.bearing_rad(i);
    let pose = drive.trajectory_truth.world_from_positioning_at(t)?;
    Some(pose * positioning_from_lidar * Point3::new(r * phi.cos(), r * phi.sin(), 0.0))
}

pub(super) fn exact(config: DriveConfig) -> DriveConfig {
    DriveConfig {
        noise: false,
        ..config
    }
}

pub(super) fn short(config: DriveConfig, duration_s: f64) -> DriveConfig {
    DriveConfig {
        duration_s: Some(duration_s),
        ..config
    }
}

fn yaw_at(drive: &SimDrive, t: f64) -> f64 {
    let pose = drive.trajectory_truth.world_from_positioning_at(t).unwrap();
    pose.rotation.euler_angles().2
}

pub(super) fn iso_close(a: &Isometry3<f64>, b: &Isometry3<f64>, tol: f64) -> bool {
    (a.to_homogeneous() - b.to_homogeneous()).norm() < tol
}

#[test]
fn drives_are_deterministic_in_the_seed() {
    let config = DriveConfig {
        trajectory_noise: Some(TrajectoryNoise::typical()),
        ..short(DriveConfig::cube_room(), 6.0)
    };
    // Scans compared as text: no return is NaN, which is not equal to itself.
    let text = |d: &SimDrive| {
        [
            to_json_string(&d.positioning),
            to_json_string(&d.acquisition),
        ]
    };
    let a = simulate_drive(&config).unwrap();
    let again = simulate_drive(&config).unwrap();
    assert!(text(&a) == text(&again));
    assert!(a.trajectory == again.trajectory && a.truth == again.truth);
    let b = simulate_drive(&DriveConfig {
        seed: 2,
        ..config.clone()
    })
    .unwrap();
    let (ta, tb) = (text(&a), text(&b));
    assert!(ta[0] != tb[0] && ta[1] != tb[1]);
    assert!(a.trajectory != b.trajectory);
    // The truth does not depend on the seed or on the noise.
    assert_eq!(a.trajectory_truth, b.trajectory_truth);
    assert_eq!(a.truth, b.truth);
    let quiet = simulate_drive(&exact(config)).unwrap();
    assert_eq!(a.truth, quiet.truth);
    assert_eq!(a.acquisition.frames.len(), quiet.acquisition.frames.len());
}

/// Every noise-free point placed with the pose at its beam's own time (A's
/// stamp minus the clock offset plus `beam_time_offset_s`) lies on a truth
/// plane, and the planes' hit counts are those points.
#[test]
fn noise_free_points_placed_per_beam_lie_on_the_truth_planes() {
    for config in [
        DriveConfig::cube_room(),
        short(DriveConfig::corridor(), 15.0),
    ] {
        let config = DriveConfig {
            acquisition_clock_offset_s: -0.0371,
            ..exact(config)
        };
        let drive = simulate_drive(&config).unwrap();
        let truth = &drive.truth;
        let offset = truth.acquisition_clock_offset_s;
        let mut hits = vec![0usize; truth.planes.len()];
        for frame in &drive.acquisition.frames {
            let stamp = frame.stamp_s.unwrap();
            assert_eq!(frame.time_increment_s, Some(0.1 / 1024.0));
            for i in 0..frame.ranges_m.len() {
                let t = stamp - offset + frame.beam_time_offset_s(i);
                let pfa = truth.positioning_from_acquisition;
                if let Some(p) = place(&drive, &pfa, frame, i, t) {
                    let k = truth.plane_of(&p, 1e-6);
                    assert!(
                        k.is_some(),
                        "{:?}: beam {i} at t = {t}: {p} on no plane",
                        config.world
                    );
                    hits[k.unwrap_or_default()] += 1;
                }
            }
        }
        for (plane, n) in truth.planes.iter().zip(&hits) {
            // A point on an edge may count for the neighbour.
            let slack = plane.hits / 100 + 5;
            assert!(
                plane.hits.abs_diff(*n) <= slack,
                "{}: {} vs {n}",
                plane.name,
                plane.hits
            );
            assert_eq!(plane.pass_hits.iter().sum::<usize>(), plane.hits);
        }
        // P too, on the true clock.
        for frame in drive.positioning.frames.iter().step_by(7) {
            assert_eq!(frame.time_increment_s, Some(0.02 / 720.0));
            for i in 0..frame.ranges_m.len() {
                let t = frame.stamp_s.unwrap() + frame.beam_time_offset_s(i);
                if let Some(p) = place(&drive, &Isometry3::identity(), frame, i, t) {
                    assert!(truth.plane_of(&p, 1e-6).is_some(), "P beam {i} at {t}: {p}");
                    assert!((p.z - crate::sim::POSITIONING_HEIGHT_M).abs() < 1e-9);
                }
            }
        }
    }
}

/// Placing every beam of a frame with the pose at the frame's stamp
/// (ignoring the time between beams, 66 ms over a URG sweep) moves the
/// points by centimetres at 0.5 m/s: why per-beam timing matters.
#[test]
fn ignoring_the_per_beam_time_is_off_by_centimetres() {
    let drive = simulate_drive(&exact(short(DriveConfig::cube_room(), 20.0))).unwrap();
    let pfa = drive.truth.positioning_from_acquisition;
    let (mut worst_m, mut worst_plane_m) = (0.0_f64, 0.0_f64);
    for frame in &drive.acquisition.frames {
        let stamp = frame.stamp_s.unwrap();
        for i in 0..frame.ranges_m.len() {
            let t = stamp + frame.beam_time_offset_s(i);
            let (Some(p), Some(q)) = (
                place(&drive, &pfa, frame, i, t),
                place(&drive, &pfa, frame, i, stamp),
            ) else {
                continue;
            };
            worst_m = worst_m.max((p - q).norm());
            if let Some(k) = drive.truth.plane_of(&p, 1e-6) {
                let plane = &drive.truth.planes[k];
                let off = (plane.normal.dot(&q.coords) - plane.offset_m).abs();
                worst_plane_m = worst_plane_m.max(off);
            }
        }
    }
    // 0.5 m/s × 66.5 ms = 33 mm of travel, more on the turns (the yaw swings the beam).
    assert!(worst_m > 0.03 && worst_m < 0.3, "{worst_m}");
    assert!(worst_plane_m > 0.01, "{worst_plane_m}");
}

/// Each vertical cube face and the top are swept in at least two passes of
/// at least 200 hits, from headings at least 45° apart.
#[test]
fn each_cube_face_is_swept_twice_from_different_headings() {
    let drive = simulate_drive(&exact(DriveConfig::cube_room())).unwrap();
    let truth = &drive.truth;
    let cube = truth.cube.unwrap();
    assert_eq!(cube.side_m, 1.0);
    let (lo, hi) = (10.0_f64.to_radians(), 30.0_f64.to_radians());
    let yaw = cube.world_from_cube.rotation.euler_angles().2;
    assert!(yaw > lo && yaw < hi, "cube yaw {yaw}");
    for name in ["cube +x", "cube -x", "cube +y", "cube -y", "cube top"] {
        let plane = &truth.planes[truth.plane_named(name).unwrap()];
        let good: Vec<f64> = plane
            .passes
            .iter()
            .zip(&plane.pass_hits)
            .filter(|(_, n)| **n >= 200)
            .map(|((a, b), _)| yaw_at(&drive, 0.5 * (a + b)))
            .collect();
        let apart = good.iter().enumerate().any(|(k, a)| {
            good[k + 1..].iter().any(|b| {
                let d = (a - b).rem_euclid(std::f64::consts::TAU);
                d.min(std::f64::consts::TAU - d) > 45.0_f64.to_radians()
            })
        });
        assert!(
            apart,
            "{name}: passes {:?} hits {:?}",
            plane.passes, plane.pass_hits
        );
        // Range noise alone: below σ = 10 mm, thinner at grazing incidence.
        assert!(
            plane.noise_rms_m > 0.0 && plane.noise_rms_m < 0.01,
            "{name}"
        );
    }
    // Passes are split by gaps over a second and lie inside the drive.
    for plane in &truth.planes {
        for w in plane.passes.windows(2) {
            assert!(w[1].0 - w[0].1 > PASS_GAP_S, "{}", plane.name);
        }
    }
    let floor = &truth.planes[truth.plane_named("floor").unwrap()];
    assert!(floor.hits > 10_000);
    assert!(drive.acquisition.frames.len().abs_diff(600) <= 5);
    assert!(drive.positioning.frames.len().abs_diff(3000) <= 10);
}

/// The noise thickness of the truth (RMS of σ·cos incidence) is what the
/// noisy points show along the normal.
#[test]
fn noise_thickness_is_what_the_noisy_points_show() {
    let config = short(DriveConfig::cube_room(), 15.0);
    let noisy = simulate_drive(&config).unwrap();
    let quiet = simulate_drive(&exact(config)).unwrap();
    let truth = &quiet.truth;
    let pfa = truth.positioning_from_acquisition;
    let mut sums = vec![(0.0_f64, 0usize); truth.planes.len()];
    for (fq, fnz) in quiet
        .acquisition
        .frames
        .iter()
        .zip(&noisy.acquisition.frames)
    {
        let stamp = fq.stamp_s.unwrap();
        for i in 0..fq.ranges_m.len() {
            let t = stamp + fq.beam_time_offset_s(i);
            let Some(k) = place(&quiet, &pfa, fq, i, t).and_then(|p| truth.plane_of(&p, 1e-6))
            else {
                continue;
            };
            if let Some(q) = place(&noisy, &pfa, fnz, i, t) {
                let plane = &truth.planes[k];
                let d = plane.normal.dot(&q.coords) - plane.offset_m;
                sums[k].0 += d * d;
                sums[k].1 += 1;
            }
        }
    }
    let mut checked = 0;
    for (plane, (sum, n)) in truth.planes.iter().zip(&sums) {
        if *n >= 2000 {
            let rms = (sum / *n as f64).sqrt();
            let ratio = rms / plane.noise_rms_m;
            assert!(
                (0.93..1.07).contains(&ratio),
                "{}: {rms} vs {}",
                plane.name,
                plane.noise_rms_m
            );
            checked += 1;
        }
    }
    assert!(checked >= 4, "{checked}");
}

#[test]
fn corridor_truth_has_the_configured_width() {
    let config = DriveConfig {
        world: DriveWorld::Corridor { width_m: 1.8 },
        ..exact(short(DriveConfig::corridor(), 5.0))
    };
    let drive = simulate_drive(&config).unwrap();
    let corridor = drive.truth.corridor.unwrap();
    assert_eq!(corridor.width_m, 1.8);
    assert!(drive.truth.cube.is_none());
    let axis = nalgebra::Vector3::from(corridor.axis);
    assert!((axis.norm() - 1.0).abs() < 1e-12);
    // The side walls stand width/2 either side of the axis, facing it.
    let origin = Point3::from(corridor.origin);
    let walls: Vec<&TruthPlane> = drive
        .truth
        .planes
        .iter()
        .filter(|p| p.name.starts_with("wall "))
        .collect();
    assert!(walls.len() >= 4);
    for wall in walls {
        assert!(wall.normal.dot(&axis).abs() < 1e-12);
        let distance = wall.offset_m - wall.normal.dot(&origin.coords);
        assert!((distance + 0.9).abs() < 1e-12, "{}: {distance}", wall.name);
    }
    // The default corridor: 0.8 m/s end to end, 2.2 m wide.
    let default = DriveConfig::corridor();
    assert_eq!(default.world, DriveWorld::Corridor { width_m: 2.2 });
    assert_eq!(default.speed_mps, 0.8);
    let narrow = DriveConfig {
        world: DriveWorld::Corridor { width_m: 0.5 },
        ..config
    };
    let e = simulate_drive(&narrow).unwrap_err().to_string();
    assert!(e.contains("corridor width"), "{e}");
}
