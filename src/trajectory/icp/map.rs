//! The local reference a scan is matched against: the points of the last
//! few keyframes in the world frame, merged and voxel-downsampled, each with
//! the line through its neighbourhood (centroid and normal by PCA); a grid
//! finds the nearest usable one.

use std::collections::VecDeque;

use super::grid::{Grid, Voxels};

/// One point of the map with the line its neighbours fit.
#[derive(Debug, Clone, Copy)]
pub struct MapPoint {
    /// The neighbourhood's centroid (m, world): the line passes through it.
    pub point: [f64; 2],
    /// Unit normal of the local line.
    pub normal: [f64; 2],
}

/// How the map's lines are made.
#[derive(Debug, Clone, Copy)]
pub struct MapParams {
    pub voxel_m: f64,
    pub normal_radius_m: f64,
    pub min_neighbours: usize,
    /// Largest ratio of the smaller to the larger PCA eigenvalue for a
    /// neighbourhood to count as a line (corners and clutter are left out).
    pub max_flatness: f64,
    pub keyframes: usize,
    pub max_correspondence_m: f64,
}

/// The sliding local map.
#[derive(Default)]
pub struct LocalMap {
    keyframes: VecDeque<Vec<[f64; 2]>>,
    points: Vec<MapPoint>,
    grid: Grid,
    voxels: Voxels,
}

impl LocalMap {
    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }

    /// Adds a keyframe's points (world frame), drops the oldest beyond
    /// `params.keyframes`, and rebuilds the lines and the grid.
    pub fn add_keyframe(&mut self, world_points: Vec<[f64; 2]>, params: &MapParams) {
        self.keyframes.push_back(world_points);
        while self.keyframes.len() > params.keyframes.max(1) {
            self.keyframes.pop_front();
        }
        let all: Vec<[f64; 2]> = self.keyframes.iter().flatten().copied().collect();
        let mut merged = Vec::with_capacity(all.len());
        self.voxels.downsample(&all, params.voxel_m, &mut merged);

        let grid = Grid::build(&merged, params.normal_radius_m);
        let r2 = params.normal_radius_m * params.normal_radius_m;
        self.points.clear();
        for p in &merged {
            let (mut n, mut sx, mut sy) = (0usize, 0.0, 0.0);
            let (mut sxx, mut sxy, mut syy) = (0.0, 0.0, 0.0);
            grid.for_each_near(p, params.normal_radius_m, |j| {
                let q = merged[j];
                let (dx, dy) = (q[0] - p[0], q[1] - p[1]);
                if dx * dx + dy * dy <= r2 {
                    n += 1;
                    sx += dx;
                    sy += dy;
                    sxx += dx * dx;
                    sxy += dx * dy;
                    syy += dy * dy;
                }
            });
            if n < params.min_neighbours.max(3) {
                continue;
            }
            let nf = n as f64;
            let (mx, my) = (sx / nf, sy / nf);
            let (cxx, cxy, cyy) = (sxx / nf - mx * mx, sxy / nf - mx * my, syy / nf - my * my);
            // Eigen-decomposition of the 2×2 covariance.
            let half_trace = 0.5 * (cxx + cyy);
            let disc = (0.25 * (cxx - cyy) * (cxx - cyy) + cxy * cxy).sqrt();
            let (big, small) = (half_trace + disc, half_trace - disc);
            if !(big > 0.0) || small > params.max_flatness * big {
                continue;
            }
            // Normal: the eigenvector of the smaller eigenvalue.
            let (nx, ny) = if cxy.abs() > 1e-300 {
                (cxy, small - cxx)
            } else if cxx <= cyy {
                (1.0, 0.0)
            } else {
                (0.0, 1.0)
            };
            let len = (nx * nx + ny * ny).sqrt();
            self.points.push(MapPoint {
                point: [p[0] + mx, p[1] + my],
                normal: [nx / len, ny / len],
            });
        }
        let centres: Vec<[f64; 2]> = self.points.iter().map(|m| m.point).collect();
        self.grid = Grid::build(&centres, params.max_correspondence_m);
    }

    /// The usable map point nearest to `p` within `radius_m`.
    #[inline]
    pub fn nearest(&self, p: &[f64; 2], radius_m: f64) -> Option<&MapPoint> {
        let mut best = radius_m * radius_m;
        let mut found = None;
        self.grid.for_each_near(p, radius_m, |j| {
            let q = self.points[j].point;
            let (dx, dy) = (q[0] - p[0], q[1] - p[1]);
            let d2 = dx * dx + dy * dy;
            if d2 < best {
                best = d2;
                found = Some(j);
            }
        });
        found.map(|j| &self.points[j])
    }
}
