//! A built-in 2D scan matcher (issue 11): the level positioning lidar's
//! scans in, its `world_from_positioning` trajectory out, for users without
//! a SLAM trajectory. Each scan is matched point-to-line against a small
//! sliding map of recent keyframes (`map.rs`), starting from a
//! constant-velocity prediction that also acts as a weak prior
//! (`matcher.rs`): directions the scene does not constrain (along a
//! corridor) follow the prediction and are reported. Good enough for a
//! short indoor drive; a real SLAM trajectory (with loop closure) is better.
//!
//! World = the first scan's pose; z = 0, roll = pitch = 0.

mod driver;
mod grid;
mod map;
mod matcher;
pub mod se2;
#[cfg(test)]
mod test_sim;
#[cfg(test)]
mod tests;

pub use driver::trajectory_from_scans;
pub use map::MapPoint;
pub use matcher::{match_scan, MatchOutcome, MatchParams};
pub use se2::Se2;

use crate::trajectory::Trajectory;

/// How scans are matched. The default suits a SICK LMS111 (σ ≈ 12 mm,
/// 0.5°, 50 Hz) on a platform driving indoors at walking speed.
#[derive(Debug, Clone, PartialEq)]
pub struct IcpSettings {
    /// Gauss–Newton iterations per scan at most.
    pub max_iterations: usize,
    /// A scan point further than this from every map point has no partner (m).
    pub max_correspondence_m: f64,
    /// A new keyframe once the platform has moved this far (m) ...
    pub keyframe_distance_m: f64,
    /// ... or turned this much (rad) since the last one.
    pub keyframe_angle_rad: f64,
    /// Keyframes in the sliding local map.
    pub local_map_keyframes: usize,
    /// Fewer points (after downsampling) or partners than this: the scan's
    /// pose is the prediction alone, flagged.
    pub min_points: usize,
    /// Voxel edge for downsampling the scan and the map (m); 0 keeps all points.
    pub downsample_m: f64,
    /// Radius of the neighbourhood a map point's line is fitted over (m).
    pub normal_radius_m: f64,
    /// Huber threshold on point-to-line residuals (m).
    pub robust_kernel_m: f64,
    /// The lidar's range noise, 1σ (m): weighs the scan against the prior.
    pub range_sigma_m: f64,
    /// The prior toward the constant-velocity prediction, 1σ per scan (m, rad).
    pub prior_sigma_m: f64,
    pub prior_sigma_rad: f64,
    /// The velocity is measured over (at least) this span of past poses (s).
    pub velocity_window_s: f64,
    /// A direction whose information is below this fraction of the best
    /// constrained one is left to the prior and reported as degenerate.
    pub degeneracy_ratio: f64,
}

impl Default for IcpSettings {
    fn default() -> Self {
        IcpSettings {
            max_iterations: 25,
            max_correspondence_m: 0.3,
            keyframe_distance_m: 0.3,
            keyframe_angle_rad: 10f64.to_radians(),
            local_map_keyframes: 4,
            min_points: 30,
            downsample_m: 0.05,
            normal_radius_m: 0.15,
            robust_kernel_m: 0.03,
            range_sigma_m: 0.012,
            prior_sigma_m: 0.05,
            prior_sigma_rad: 1f64.to_radians(),
            velocity_window_s: 0.2,
            degeneracy_ratio: 0.02,
        }
    }
}

/// How one scan's match went. The first scan defines the world and is not
/// matched: 0 iterations, 0 inliers, RMS NaN.
#[derive(Debug, Clone, PartialEq)]
pub struct MatchReport {
    pub stamp_s: f64,
    pub iterations: usize,
    /// Scan points whose point-to-line residual is within the robust kernel.
    pub inliers: usize,
    /// RMS of those residuals (m); NaN without any.
    pub rms_m: f64,
    /// Some direction was not constrained by the scan and followed the prior.
    pub degenerate: bool,
    /// The unit world direction of translation left to the prior, if any.
    pub weak_translation_world: Option<[f64; 2]>,
    /// Too few points or partners: the pose is the prediction alone.
    pub prior_only: bool,
}

/// The matched trajectory with a report per pose (same order) and warnings.
#[derive(Debug, Clone)]
pub struct IcpTrajectory {
    pub trajectory: Trajectory,
    pub per_scan: Vec<MatchReport>,
    pub warnings: Vec<String>,
}
