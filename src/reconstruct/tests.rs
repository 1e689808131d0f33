//! A drive past a floor and a wall, scanned by a pitched lidar on a
//! turning platform: with the true extrinsic the surfaces are as thin as
//! the range noise makes them, with a wrong one they thicken.

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::quality::{crispness, plane_fit};
use super::{ReconstructSettings, Reconstruction};
use crate::geometry::Pose;
use crate::scan::ScanFrame;
use crate::trajectory::Trajectory;

fn paper_extrinsic() -> Isometry3<f64> {
    Pose::new([-0.33, 0.0, 0.95], [0.0, 30f64.to_radians(), 0.0]).to_isometry()
}

/// 4 s at 25 Hz: along y while turning ±0.4 rad.
fn drive() -> Trajectory {
    let stamps: Vec<f64> = (0..=100).map(|k| k as f64 * 0.04).collect();
    let poses = stamps
        .iter()
        .map(|&t| {
            Isometry3::from_parts(
                Translation3::new(0.0, -1.0 + 0.5 * t, 0.3),
                UnitQuaternion::from_euler_angles(0.0, 0.0, 0.4 * (t * 1.5).sin()),
            )
        })
        .collect();
    Trajectory::new(stamps, poses).unwrap()
}

/// The range of the ray from `o` along `d` to the floor (z = 0) or the wall (x = 3).
fn cast(o: &Point3<f64>, d: &Vector3<f64>) -> Option<f64> {
    let floor = (d.z < -1e-9).then(|| -o.z / d.z);
    let wall = (d.x > 1e-9).then(|| (3.0 - o.x) / d.x);
    [floor, wall]
        .into_iter()
        .flatten()
        .filter(|&s| s > 0.02 && s < 5.6)
        .min_by(f64::total_cmp)
}

/// URG-like scans (682 beams, 10 Hz) of the scene along the drive.
fn scans(truth: &Isometry3<f64>, sigma_m: f64) -> Vec<ScanFrame> {
    let trajectory = drive();
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let step = std::f64::consts::TAU / 1024.0;
    (0..40)
        .map(|k| {
            let t = 0.05 + k as f64 * 0.1;
            let world_from_acquisition = trajectory.world_from_positioning_at(t).unwrap() * truth;
            let o = Point3::from(world_from_acquisition.translation.vector);
            let ranges_m = (0..682)
                .map(|i| {
                    let b = (44.0 + i as f64 - 384.0) * step;
                    let d = world_from_acquisition.rotation * Vector3::new(b.cos(), b.sin(), 0.0);
                    cast(&o, &d).map_or(f64::NAN, |r| {
                        // A normal deviate from two uniforms (Box–Muller).
                        let (u1, u2): (f64, f64) = (rng.random::<f64>().max(1e-12), rng.random());
                        r + sigma_m * (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
                    })
                })
                .collect();
            ScanFrame {
                stamp_s: Some(t),
                angle_min_rad: (44.0 - 384.0) * step,
                angle_increment_rad: step,
                range_min_m: 0.02,
                range_max_m: 5.6,
                ranges_m,
                intensities: None,
                time_increment_s: None,
            }
        })
        .collect()
}

fn settings() -> ReconstructSettings {
    ReconstructSettings {
        voxel_m: 0.1,
        ..ReconstructSettings::default()
    }
}

fn reconstruct(frames: &[ScanFrame], extrinsic: &Isometry3<f64>) -> Reconstruction {
    let trajectory = drive();
    let mut r = Reconstruction::new(settings());
    for f in frames {
        assert!(r.add_scan(f, &trajectory, extrinsic));
    }
    r
}

#[test]
fn the_true_extrinsic_gives_thin_surfaces_and_a_wrong_one_thick() {
    let truth = paper_extrinsic();
    let exact = crispness(&reconstruct(&scans(&truth, 0.0), &truth), 10).unwrap();
    assert!(exact.median_thickness_m < 1e-6, "noise-free: {exact:?}");
    let sigma = 0.005;
    let frames = scans(&truth, sigma);
    let good = crispness(&reconstruct(&frames, &truth), 10).unwrap();
    assert!(good.voxels > 100, "{good:?}");
    assert!(good.median_thickness_m < sigma, "{good:?}");
    assert!(
        good.median_thickness_m > 0.1 * sigma,
        "the noise shows: {good:?}"
    );
    let mut wrong = Pose::from_isometry(&truth);
    wrong.rpy_rad[1] += 1f64.to_radians();
    let bad = crispness(&reconstruct(&frames, &wrong.to_isometry()), 10).unwrap();
    eprintln!(
        "thickness, median: true extrinsic {:.2} mm, 1° of pitch off {:.2} mm",
        good.median_thickness_m * 1e3,
        bad.median_thickness_m * 1e3
    );
    assert!(
        bad.median_thickness_m > 1.5 * good.median_thickness_m
            && bad.mean_thickness_m > good.mean_thickness_m,
        "1° of pitch must show: good {good:?}, bad {bad:?}"
    );
}

#[test]
fn the_floor_is_found_where_it_is_and_scans_outside_the_trajectory_are_counted() {
    let truth = paper_extrinsic();
    let frames = scans(&truth, 0.0);
    let r = reconstruct(&frames, &truth);
    // Every floor voxel's points together: the plane z = 0.
    let floor = r
        .voxels()
        .filter(|(_, m)| m.mean().is_some_and(|p| p.z.abs() < 0.05 && p.x < 2.8))
        .fold(super::VoxelMoments::default(), |acc, (_, m)| acc.merged(m));
    let (plane, rms) = plane_fit(&floor).unwrap();
    assert!(rms < 1e-6, "{rms}");
    assert!(plane.normal.z.abs() > 1.0 - 1e-9, "{:?}", plane.normal);
    assert!(plane.signed_distance_m(&Point3::origin()).abs() < 1e-6);
    let mut late = frames[0].clone();
    late.stamp_s = Some(99.0);
    let mut r = Reconstruction::new(settings());
    assert!(!r.add_scan(&late, &drive(), &truth));
    assert_eq!((r.scans_placed, r.scans_outside, r.points), (0, 1, 0));
    assert!(r.cloud().is_empty());
}
