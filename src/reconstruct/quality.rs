//! How crisp a reconstruction is, as the mapping literature measures it:
//! the thickness of a plane (RMS distance of its points to the fitted
//! plane, the square root of the smallest eigenvalue of their covariance)
//! and the mean plane variance (the mean smallest eigenvalue of the local
//! covariances, as in the MOM / mean-map-entropy metrics). Both read only
//! the voxels' moments.

use nalgebra::{Matrix3, SymmetricEigen, Unit, Vector3};

use super::{Reconstruction, VoxelMoments};
use crate::geometry::Plane;

/// The smallest eigenvalue of a covariance (m²) and its eigenvector.
fn smallest(cov: &Matrix3<f64>) -> (f64, Vector3<f64>) {
    let eig = SymmetricEigen::new(*cov);
    let k = (0..3)
        .min_by(|&a, &b| eig.eigenvalues[a].total_cmp(&eig.eigenvalues[b]))
        .unwrap_or(0);
    (
        eig.eigenvalues[k].max(0.0),
        eig.eigenvectors.column(k).into_owned(),
    )
}

/// A plane fitted to the points behind `moments`, and their RMS distance to it (m).
pub fn plane_fit(moments: &VoxelMoments) -> Option<(Plane, f64)> {
    if moments.n < 3 {
        return None;
    }
    let cov = moments.covariance()?;
    let (lambda, normal) = smallest(&cov);
    let plane = Plane::through(Unit::new_normalize(normal), &moments.mean()?);
    Some((plane, lambda.sqrt()))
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
    /// Voxels that had enough points to count.
    pub voxels: usize,
}

/// The mean plane variance over voxels with at least `min_points` points
/// (`None` when no voxel has that many).
pub fn crispness(reconstruction: &Reconstruction, min_points: u64) -> Option<Crispness> {
    let mut lambdas: Vec<f64> = reconstruction
        .voxels()
        .filter(|(_, m)| m.n >= min_points.max(3))
        .filter_map(|(_, m)| m.covariance())
        .map(|c| smallest(&c).0)
        .collect();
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
        voxels: lambdas.len(),
    })
}
