//! How crisp a reconstruction is, as the mapping literature measures it:
//! the mean plane variance (the mean smallest eigenvalue of the local
//! covariances, as in the MOM / mean-map-entropy metrics) over the quality
//! voxels that hold a patch of surface, and the thickness of fitted planes
//! (RMS distance of the points to the plane, the square root of the
//! smallest eigenvalue). Both read only the voxels' moments.

use nalgebra::Unit;

use super::{Reconstruction, VoxelMoments};
use crate::geometry::Plane;

/// Fewest points a quality voxel needs to count.
pub const MIN_VOXEL_POINTS: u64 = 10;

/// A voxel counts when its points spread this fraction of its width (1σ)
/// in both in-plane directions (a uniform patch spreads 0.29 of it).
pub const PATCH_EXTENT: f64 = 0.15;

/// A plane fitted to the points behind `moments`, and their RMS distance to it (m).
pub fn plane_fit(moments: &VoxelMoments) -> Option<(Plane, f64)> {
    let spread = moments.spread()?;
    let plane = Plane::through(Unit::new_normalize(spread.normal), &moments.mean()?);
    Some((plane, spread.thickness_m()))
}

/// The local crispness of a reconstruction.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Crispness {
    /// Mean over voxels of the smallest eigenvalue of their covariance (m²).
    pub mean_plane_variance_m2: f64,
    /// Its square root: a typical local surface thickness (m).
    pub mean_thickness_m: f64,
    /// The median voxel's thickness (m): edges and corners, where two
    /// surfaces share a voxel, do not move it.
    pub median_thickness_m: f64,
    /// The squared distance of a point to its voxel's plane, averaged over
    /// every point in voxels of 3 or more (m²), patch or not: the cost the
    /// sweeps minimise. Unlike the means above it is taken over the same
    /// points whatever the extrinsic, so its minimum is not moved by voxels
    /// passing in and out of the patch test.
    pub residual_per_point_m2: f64,
    /// Voxels that held a patch of surface (the means and the median), and
    /// the points behind `residual_per_point_m2`.
    pub voxels: usize,
    pub points: u64,
}

/// The crispness over the quality voxels with at least `min_points` points
/// that hold a patch of surface (`None` when none does).
pub fn crispness(reconstruction: &Reconstruction, min_points: u64) -> Option<Crispness> {
    let extent = PATCH_EXTENT * reconstruction.settings().voxel_m;
    let mut lambdas = Vec::new();
    let (mut weighted, mut points) = (0.0, 0u64);
    for (_, m) in reconstruction.voxels() {
        let Some(spread) = m.spread() else {
            continue;
        };
        weighted += spread.lambda_m2[0] * m.n as f64;
        points += m.n;
        if m.n >= min_points.max(3) && spread.is_patch(extent) {
            lambdas.push(spread.lambda_m2[0]);
        }
    }
    if lambdas.is_empty() {
        return None;
    }
    let mean = lambdas.iter().sum::<f64>() / lambdas.len() as f64;
    lambdas.sort_by(f64::total_cmp);
    let median = lambdas[lambdas.len() / 2];
    Some(Crispness {
        mean_plane_variance_m2: mean,
        mean_thickness_m: mean.sqrt(),
        median_thickness_m: median.sqrt(),
        residual_per_point_m2: weighted / points as f64,
        voxels: lambdas.len(),
        points,
    })
}
