//! Cutting an ordered scan into straight pieces, each with its TLS fit.
//!
//! Two segmenters: the paper's breakpoint rule (`breakpoint.rs`) and a robust
//! variant that holds at centimetre range noise (`robust.rs`). Both return
//! contiguous runs of the input points in beam order.

use serde::{Deserialize, Serialize};

use crate::geometry::LineFit;
use crate::scan::ScanPoint;

/// Which rule cuts the scan.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum SegmentMethod {
    /// Chen et al.: a point starts a new piece when its distance to the line
    /// through the last breakpoint and the previous point exceeds `h0_m`.
    Paper,
    /// Distance to the line fitted so far, range-jump breaks, minimum point
    /// count, collinear merging and boundary refinement.
    #[default]
    Robust,
}

/// Segmentation settings (SI units).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SegmentParams {
    pub method: SegmentMethod,
    /// Distance threshold (m): the paper's h0, or the robust rule's
    /// point-to-fitted-line threshold.
    pub h0_m: f64,
    /// Pieces with fewer points are dropped.
    pub min_points: usize,
    /// A gap between neighbouring points larger than
    /// `jump_abs_m + jump_rel * range` breaks the piece.
    pub jump_abs_m: f64,
    pub jump_rel: f64,
    /// Neighbouring pieces whose lines differ by less than this angle (rad)
    /// and whose offset is below `h0_m` are merged.
    pub merge_angle_rad: f64,
}

impl Default for SegmentParams {
    fn default() -> Self {
        SegmentParams {
            method: SegmentMethod::Robust,
            h0_m: 0.03,
            min_points: 8,
            jump_abs_m: 0.10,
            jump_rel: 0.05,
            merge_angle_rad: 3f64.to_radians(),
        }
    }
}

/// One straight piece of a scan.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Segment {
    /// 0-based, in beam order.
    pub id: usize,
    /// Index of the first point (into the slice given to `segment_scan`).
    pub first: usize,
    /// Index of the last point, inclusive.
    pub last: usize,
    /// TLS fit over the piece's points.
    pub fit: LineFit,
    pub bearing_min_rad: f64,
    pub bearing_max_rad: f64,
    /// Distance between the projections of the end points on the line (m).
    pub length_m: f64,
}

impl Segment {
    pub fn n_points(&self) -> usize {
        self.last + 1 - self.first
    }

    /// The segment's points from the slice it was cut from.
    pub fn points<'a>(&self, points: &'a [ScanPoint]) -> &'a [ScanPoint] {
        &points[self.first..=self.last]
    }
}

/// Cuts `points` (one scan, in beam order) into straight segments.
pub fn segment_scan(points: &[ScanPoint], params: &SegmentParams) -> Vec<Segment> {
    let _ = (points, params);
    Vec::new()
}
