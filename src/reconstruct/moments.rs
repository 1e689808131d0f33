//! A set of points kept as moments (count, sum, sum of outer products):
//! enough for its mean, covariance and fitted plane, merged in O(1).

use nalgebra::{Matrix3, Point3, SymmetricEigen, Vector3};

/// The points that fell in one voxel, as moments: count, sum, sum of outer products.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VoxelMoments {
    pub n: u64,
    pub sum: Vector3<f64>,
    pub sum_outer: Matrix3<f64>,
}

impl Default for VoxelMoments {
    fn default() -> Self {
        VoxelMoments {
            n: 0,
            sum: Vector3::zeros(),
            sum_outer: Matrix3::zeros(),
        }
    }
}

impl VoxelMoments {
    pub fn add(&mut self, p: &Point3<f64>) {
        self.n += 1;
        self.sum += p.coords;
        self.sum_outer += p.coords * p.coords.transpose();
    }

    /// The moments of both sets together.
    pub fn merged(&self, other: &VoxelMoments) -> VoxelMoments {
        VoxelMoments {
            n: self.n + other.n,
            sum: self.sum + other.sum,
            sum_outer: self.sum_outer + other.sum_outer,
        }
    }

    pub fn mean(&self) -> Option<Point3<f64>> {
        (self.n > 0).then(|| Point3::from(self.sum / self.n as f64))
    }

    /// The (population) covariance of the points.
    pub fn covariance(&self) -> Option<Matrix3<f64>> {
        let mean = self.mean()?.coords;
        Some(self.sum_outer / self.n as f64 - mean * mean.transpose())
    }

    /// The covariance's eigenvalues, smallest first, with the eigenvector
    /// of the smallest (the fitted plane's normal); `None` below 3 points.
    pub fn spread(&self) -> Option<Spread> {
        if self.n < 3 {
            return None;
        }
        let cov = self.covariance()?;
        if !cov.iter().all(|v| v.is_finite()) {
            return None;
        }
        let eig = SymmetricEigen::new(cov);
        let mut order = [0usize, 1, 2];
        order.sort_by(|&a, &b| eig.eigenvalues[a].total_cmp(&eig.eigenvalues[b]));
        let lambda = order.map(|k| eig.eigenvalues[k].max(0.0));
        Some(Spread {
            lambda_m2: lambda,
            normal: eig.eigenvectors.column(order[0]).into_owned(),
        })
    }
}

/// The eigen-decomposition of a set's covariance.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Spread {
    /// Eigenvalues (m²), smallest first: `lambda_m2[0]` is the plane variance.
    pub lambda_m2: [f64; 3],
    /// Unit eigenvector of the smallest eigenvalue.
    pub normal: Vector3<f64>,
}

impl Spread {
    /// The RMS distance of the points to their fitted plane (m).
    pub fn thickness_m(&self) -> f64 {
        self.lambda_m2[0].sqrt()
    }

    /// Whether the points spread over at least `extent_m` (1σ) in both
    /// in-plane directions: a patch of surface, not one scan line. Thickness
    /// is not asked, so a doubled or smeared surface still counts (and
    /// shows as thick); edges and corners count too, and are thick.
    pub fn is_patch(&self, extent_m: f64) -> bool {
        self.lambda_m2[1] >= extent_m * extent_m
    }
}
