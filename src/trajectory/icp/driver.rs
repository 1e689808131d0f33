//! The scan-by-scan driver: stamps checked, each scan's points downsampled,
//! its pose predicted by constant velocity, matched, keyframes added, and
//! the warnings summarised.

use nalgebra::{Matrix2, SymmetricEigen};

use super::grid::Voxels;
use super::map::{LocalMap, MapParams};
use super::matcher::{match_scan, MatchParams};
use super::se2::{extrapolate, wrap_angle, Se2};
use super::{IcpSettings, IcpTrajectory, MatchReport};
use crate::scan::ScanFrame;
use crate::trajectory::Trajectory;
use crate::{Error, Result};

/// How often (in scans) `progress` is asked whether to go on.
const PROGRESS_EVERY: usize = 64;
/// Skipped-stamp warnings listed one by one before they are only counted.
const LISTED_SKIPS: usize = 5;

/// The positioning lidar's trajectory from its scans: `world` is the first
/// scan's pose. `progress(done, total)` is called every few scans and at the
/// end; returning `false` cancels (`Error::Cancelled`).
pub fn trajectory_from_scans(
    frames: &[ScanFrame],
    settings: &IcpSettings,
    progress: &mut dyn FnMut(usize, usize) -> bool,
) -> Result<IcpTrajectory> {
    check_settings(settings)?;
    if frames.is_empty() {
        return Err(Error::InvalidInput(
            "the scan matcher needs at least one scan, got none".into(),
        ));
    }
    for (k, frame) in frames.iter().enumerate() {
        match frame.stamp_s {
            Some(t) if t.is_finite() => {}
            Some(t) => {
                return Err(Error::InvalidInput(format!(
                    "frame {k}: stamp {t} is not a finite number; the scan matcher needs a time on every scan"
                )))
            }
            None => {
                return Err(Error::InvalidInput(format!(
                    "frame {k} has no stamp; the scan matcher needs a time on every scan (for its motion model)"
                )))
            }
        }
    }
    let map_params = MapParams {
        voxel_m: settings.downsample_m,
        normal_radius_m: settings.normal_radius_m,
        min_neighbours: 3,
        max_flatness: 0.1,
        keyframes: settings.local_map_keyframes,
        max_correspondence_m: settings.max_correspondence_m,
    };
    let match_params = MatchParams {
        max_iterations: settings.max_iterations,
        max_correspondence_m: settings.max_correspondence_m,
        robust_kernel_m: settings.robust_kernel_m,
        range_sigma_m: settings.range_sigma_m,
        prior_sigma_m: settings.prior_sigma_m,
        prior_sigma_rad: settings.prior_sigma_rad,
        degeneracy_ratio: settings.degeneracy_ratio,
    };

    let total = frames.len();
    let mut stamps: Vec<f64> = Vec::with_capacity(total);
    let mut poses: Vec<Se2> = Vec::with_capacity(total);
    let mut per_scan = Vec::with_capacity(total);
    let mut warnings = Vec::new();
    let mut skipped = 0usize;
    let mut map = LocalMap::default();
    let mut keyframe_pose: Option<Se2> = None;
    let mut beams = BeamTable::default();
    let mut voxels = Voxels::default();
    let (mut raw, mut points) = (Vec::new(), Vec::new());
    let mut weak_outer = Matrix2::zeros();
    let (mut weak_translation, mut weak_rotation, mut prior_only) = (0usize, 0usize, 0usize);

    for (k, frame) in frames.iter().enumerate() {
        if k % PROGRESS_EVERY == 0 && !progress(k, total) {
            return Err(Error::Cancelled);
        }
        let t = frame.stamp_s.unwrap_or(f64::NAN);
        if let Some(&last) = stamps.last() {
            if !(t > last) {
                skipped += 1;
                if skipped <= LISTED_SKIPS {
                    warnings.push(format!(
                        "frame {k}: stamp {t} s is not after the one before ({last} s); skipped"
                    ));
                }
                continue;
            }
        }
        beams.points(frame, &mut raw);
        voxels.downsample(&raw, settings.downsample_m, &mut points);
        let predicted = predict(&stamps, &poses, t, settings.velocity_window_s);
        let mut report = MatchReport {
            stamp_s: t,
            iterations: 0,
            inliers: 0,
            rms_m: f64::NAN,
            degenerate: false,
            weak_translation_world: None,
            prior_only: false,
        };
        let enough = points.len() >= settings.min_points;
        let pose = if poses.is_empty() {
            Se2::IDENTITY
        } else if !enough || map.is_empty() {
            report.prior_only = true;
            predicted
        } else {
            let radius = settings.max_correspondence_m;
            let outcome = match_scan(&points, &predicted, &predicted, &match_params, |_, w| {
                map.nearest(w, radius).copied()
            });
            report.iterations = outcome.iterations;
            report.inliers = outcome.inliers;
            report.rms_m = outcome.rms_m;
            if outcome.correspondences < settings.min_points {
                report.prior_only = true;
                predicted
            } else {
                report.weak_translation_world = outcome.weak_translation;
                report.degenerate = outcome.weak_translation.is_some() || outcome.weak_rotation;
                if let Some(d) = outcome.weak_translation {
                    weak_translation += 1;
                    weak_outer +=
                        nalgebra::Vector2::from(d) * nalgebra::Vector2::from(d).transpose();
                }
                weak_rotation += outcome.weak_rotation as usize;
                outcome.pose
            }
        };
        if report.prior_only {
            report.degenerate = true;
            prior_only += 1;
        }
        let far_from_keyframe = keyframe_pose.is_none_or(|kf| {
            (pose.translation() - kf.translation()).norm() >= settings.keyframe_distance_m
                || wrap_angle(pose.theta - kf.theta).abs() >= settings.keyframe_angle_rad
        });
        // The map starts with the first scan that has enough points (at its
        // predicted pose if earlier ones had too few) and grows with the
        // matched scans that have moved far enough.
        if enough && (map.is_empty() || (!report.prior_only && far_from_keyframe)) {
            map.add_keyframe(points.iter().map(|p| pose.apply(*p)).collect(), &map_params);
            keyframe_pose = Some(pose);
        }
        stamps.push(t);
        poses.push(pose);
        per_scan.push(report);
    }
    if !progress(total, total) {
        return Err(Error::Cancelled);
    }

    let used = poses.len();
    if skipped > LISTED_SKIPS {
        warnings.push(format!(
            "{skipped} frames in all skipped for stamps not after the one before"
        ));
    }
    if weak_translation > 0 {
        let eigen = SymmetricEigen::new(weak_outer);
        let k = eigen.eigenvalues.imax();
        let d = eigen.eigenvectors.column(k);
        let bearing = d.y.atan2(d.x).to_degrees().rem_euclid(180.0);
        warnings.push(format!(
            "translation along world bearing {bearing:.0}° poorly constrained in {weak_translation} of {used} scans (a corridor?): a SLAM trajectory or odometry would be better"
        ));
    }
    if weak_rotation > 0 {
        warnings.push(format!(
            "heading poorly constrained in {weak_rotation} of {used} scans (a round room?): a SLAM trajectory or odometry would be better"
        ));
    }
    if prior_only > 0 {
        warnings.push(format!(
            "{prior_only} of {used} scans had fewer than {} points or partners: their poses are the motion model's prediction alone",
            settings.min_points
        ));
    }
    let trajectory = Trajectory::new(stamps, poses.iter().map(Se2::to_isometry3).collect())
        .map_err(Error::InvalidInput)?;
    Ok(IcpTrajectory {
        trajectory,
        per_scan,
        warnings,
    })
}

/// Constant velocity from the newest pose and one at least `window_s`
/// before it (the one before the newest if the history is shorter).
fn predict(stamps: &[f64], poses: &[Se2], t: f64, window_s: f64) -> Se2 {
    let n = poses.len();
    match n {
        0 => Se2::IDENTITY,
        1 => poses[0],
        _ => {
            let t_b = stamps[n - 1];
            let a = stamps[..n - 1]
                .iter()
                .rposition(|&s| s <= t_b - window_s)
                .unwrap_or(0);
            extrapolate(stamps[a], &poses[a], t_b, &poses[n - 1], t)
        }
    }
}

fn check_settings(s: &IcpSettings) -> Result<()> {
    let positive = [
        ("max_correspondence_m", s.max_correspondence_m),
        ("normal_radius_m", s.normal_radius_m),
        ("robust_kernel_m", s.robust_kernel_m),
        ("range_sigma_m", s.range_sigma_m),
        ("prior_sigma_m", s.prior_sigma_m),
        ("prior_sigma_rad", s.prior_sigma_rad),
    ];
    for (name, v) in positive {
        if !(v > 0.0) {
            return Err(Error::InvalidInput(format!(
                "scan matcher setting {name} must be positive, got {v}"
            )));
        }
    }
    let non_negative = [
        ("keyframe_distance_m", s.keyframe_distance_m),
        ("keyframe_angle_rad", s.keyframe_angle_rad),
        ("downsample_m", s.downsample_m),
        ("velocity_window_s", s.velocity_window_s),
        ("degeneracy_ratio", s.degeneracy_ratio),
    ];
    for (name, v) in non_negative {
        if !(v >= 0.0 && v.is_finite()) {
            return Err(Error::InvalidInput(format!(
                "scan matcher setting {name} must be a finite number ≥ 0, got {v}"
            )));
        }
    }
    if s.max_iterations == 0 {
        return Err(Error::InvalidInput(
            "scan matcher setting max_iterations must be at least 1".into(),
        ));
    }
    Ok(())
}

/// The bearings' cosines and sines, kept while the frames' beams stay the same.
#[derive(Default)]
struct BeamTable {
    key: (f64, f64, usize),
    cos_sin: Vec<(f64, f64)>,
}

impl BeamTable {
    /// The frame's valid returns as points in the sensor frame.
    fn points(&mut self, frame: &ScanFrame, out: &mut Vec<[f64; 2]>) {
        let key = (
            frame.angle_min_rad,
            frame.angle_increment_rad,
            frame.ranges_m.len(),
        );
        if key != self.key || self.cos_sin.len() != key.2 {
            self.key = key;
            self.cos_sin = (0..key.2)
                .map(|i| {
                    let (s, c) = frame.bearing_rad(i).sin_cos();
                    (c, s)
                })
                .collect();
        }
        out.clear();
        for (i, &(c, s)) in self.cos_sin.iter().enumerate() {
            if let Some(r) = frame.valid_range_m(i) {
                out.push([r * c, r * s]);
            }
        }
    }
}
