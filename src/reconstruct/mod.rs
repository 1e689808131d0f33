//! 3D reconstruction on the move (issue 11, begun): every acquisition scan
//! placed with the positioning lidar's pose interpolated at its stamp and
//! an extrinsic, `world_from_positioning(t) · positioning_from_acquisition`,
//! into voxels that keep only their first and second moments. Memory is
//! bounded by the voxels touched, not by the scans, and the crispness
//! measures come straight from the moments (`quality.rs`).

pub mod quality;

use std::collections::HashMap;

use nalgebra::{Isometry3, Matrix3, Point3, Vector3};

use crate::scan::ScanFrame;
use crate::trajectory::Trajectory;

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
}

/// A reconstruction under way.
#[derive(Debug, Clone)]
pub struct Reconstruction {
    voxel_m: f64,
    voxels: HashMap<[i64; 3], VoxelMoments>,
    /// Scans placed, and scans left out because the trajectory does not cover their stamp.
    pub scans_placed: u64,
    pub scans_outside: u64,
    pub points: u64,
}

impl Reconstruction {
    /// An empty cloud of voxels `voxel_m` wide (clamped to at least 1 mm).
    pub fn new(voxel_m: f64) -> Reconstruction {
        Reconstruction {
            voxel_m: if voxel_m.is_finite() {
                voxel_m.max(1e-3)
            } else {
                0.05
            },
            voxels: HashMap::new(),
            scans_placed: 0,
            scans_outside: 0,
            points: 0,
        }
    }

    pub fn voxel_m(&self) -> f64 {
        self.voxel_m
    }

    fn key(&self, p: &Point3<f64>) -> [i64; 3] {
        let k = |v: f64| (v / self.voxel_m).floor() as i64;
        [k(p.x), k(p.y), k(p.z)]
    }

    /// Adds one point (world frame).
    pub fn add_point(&mut self, p: &Point3<f64>) {
        if !(p.x.is_finite() && p.y.is_finite() && p.z.is_finite()) {
            return;
        }
        let key = self.key(p);
        self.voxels.entry(key).or_default().add(p);
        self.points += 1;
    }

    /// Places one acquisition scan: its stamp plus `time_offset_s` (the
    /// acquisition clock's offset against the trajectory's) picks the pose.
    /// Returns whether the trajectory covered it.
    pub fn add_scan(
        &mut self,
        frame: &ScanFrame,
        trajectory: &Trajectory,
        positioning_from_acquisition: &Isometry3<f64>,
        time_offset_s: f64,
    ) -> bool {
        let pose = frame
            .stamp_s
            .and_then(|t| trajectory.world_from_positioning_at(t + time_offset_s));
        let Some(world_from_positioning) = pose else {
            self.scans_outside += 1;
            return false;
        };
        let world_from_acquisition = world_from_positioning * positioning_from_acquisition;
        for i in 0..frame.ranges_m.len() {
            if let Some(r) = frame.valid_range_m(i) {
                let b = frame.bearing_rad(i);
                let p = world_from_acquisition * Point3::new(r * b.cos(), r * b.sin(), 0.0);
                self.add_point(&p);
            }
        }
        self.scans_placed += 1;
        true
    }

    /// Every voxel's moments.
    pub fn voxels(&self) -> impl Iterator<Item = (&[i64; 3], &VoxelMoments)> {
        self.voxels.iter()
    }

    /// The downsampled cloud: one point (the mean) per voxel, for display and export.
    pub fn centroids(&self) -> Vec<Point3<f64>> {
        self.voxels
            .values()
            .filter_map(VoxelMoments::mean)
            .collect()
    }
}

#[cfg(test)]
mod tests;
