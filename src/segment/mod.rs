//! Cutting an ordered scan into straight pieces, each with its TLS fit.
//!
//! Two segmenters: the paper's breakpoint rule (`breakpoint.rs`) and a robust
//! variant that holds at centimetre range noise (`robust.rs`, with merging
//! and boundary refinement in `refine.rs`). Both return contiguous runs of
//! the input points in beam order.

mod breakpoint;
#[cfg(test)]
mod proptests;
mod refine;
mod robust;
#[cfg(test)]
mod tests;
#[cfg(test)]
mod testscan;

use nalgebra::Point2;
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

/// Segmentation settings (SI units). Fields missing from a serialized form
/// take their `Default` values.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct SegmentParams {
    /// Which rule cuts the scan.
    pub method: SegmentMethod,
    /// Distance threshold (m): the paper's h0, or the robust rule's floor of
    /// the point-to-fitted-line threshold.
    pub h0_m: f64,
    /// Pieces with fewer points are dropped.
    pub min_points: usize,
    /// A gap between neighbouring points larger than
    /// `jump_abs_m + jump_rel * range` breaks the piece.
    pub jump_abs_m: f64,
    /// Relative part of the range-jump threshold (per metre of range).
    pub jump_rel: f64,
    /// Neighbouring pieces whose lines differ by less than this angle (rad)
    /// and are less than `h0_m / 2` apart where they join are merged (robust
    /// rule; see `refine.rs` for the statistical alternative).
    pub merge_angle_rad: f64,
    /// Robust rule: a point is an inlier when its distance to the line fitted
    /// so far is below `clamp(rms_factor * rms, h0_m, 2 h0_m)` (the `rms`
    /// term only once the piece has 16 points), widened by `sqrt(1 + 6 / n)`
    /// while the piece has only `n` points.
    pub rms_factor: f64,
    /// Robust rule: this many consecutive outliers end a piece (at the first
    /// of them); fewer are kept as noise.
    pub lookahead: usize,
    /// Robust rule: more missing beams than this between neighbouring points
    /// break the piece (collinear pieces may be merged again afterwards).
    pub max_beam_gap: usize,
    /// Robust rule: upper bound on boundary-refinement passes.
    pub refine_passes: usize,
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
            rms_factor: 3.0,
            lookahead: 3,
            max_beam_gap: 3,
            refine_passes: 6,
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
    /// Smallest bearing of the piece's points (rad).
    pub bearing_min_rad: f64,
    /// Largest bearing of the piece's points (rad).
    pub bearing_max_rad: f64,
    /// Distance between the projections of the end points on the line (m).
    pub length_m: f64,
}

impl Segment {
    /// Number of points in the piece.
    pub fn n_points(&self) -> usize {
        self.last + 1 - self.first
    }

    /// The segment's points from the slice it was cut from.
    pub fn points<'a>(&self, points: &'a [ScanPoint]) -> &'a [ScanPoint] {
        &points[self.first..=self.last]
    }
}

/// Cuts `points` (one scan, in beam order) into straight segments.
///
/// Points with non-finite coordinates are never part of a segment (they
/// break the piece they fall in). Never panics.
pub fn segment_scan(points: &[ScanPoint], params: &SegmentParams) -> Vec<Segment> {
    match params.method {
        SegmentMethod::Paper => breakpoint::segment_paper(points, params),
        SegmentMethod::Robust => robust::segment_robust(points, params),
    }
}

/// Both coordinates finite.
fn is_finite_point(p: &ScanPoint) -> bool {
    p.xy.x.is_finite() && p.xy.y.is_finite()
}

/// The spatial gap between neighbouring points `a`, `b` exceeds
/// `jump_abs_m + jump_rel * range` (or cannot be evaluated).
fn is_range_jump(a: &ScanPoint, b: &ScanPoint, params: &SegmentParams) -> bool {
    let gap = (b.xy - a.xy).norm();
    let mut range = a.range_m.max(b.range_m);
    if !range.is_finite() {
        range = a.xy.coords.norm().max(b.xy.coords.norm());
    }
    !(gap <= params.jump_abs_m + params.jump_rel * range)
}

/// More than `max_missing` beams are missing between `a` and `b`.
fn is_beam_gap(a: &ScanPoint, b: &ScanPoint, max_missing: usize) -> bool {
    b.beam > a.beam && b.beam - a.beam - 1 > max_missing
}

/// Segments shorter than this (m) have no defined direction and are left out.
const MIN_LENGTH_M: f64 = 1e-9;

/// Builds the public segments from inclusive index ranges: exact two-pass
/// fits, bearings, lengths, ids in order. Ranges whose fit is undefined
/// (coincident points, length below `MIN_LENGTH_M`) are left out.
fn build_segments<I>(points: &[ScanPoint], ranges: I) -> Vec<Segment>
where
    I: IntoIterator<Item = (usize, usize)>,
{
    let mut out = Vec::new();
    let mut scratch: Vec<Point2<f64>> = Vec::new();
    for (first, last) in ranges {
        if first > last || last >= points.len() {
            continue;
        }
        let piece = &points[first..=last];
        scratch.clear();
        scratch.extend(piece.iter().map(|p| p.xy));
        let Some(fit) = LineFit::fit(&scratch) else {
            continue;
        };
        let (bearing_min_rad, bearing_max_rad) = piece
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
                (lo.min(p.bearing_rad), hi.max(p.bearing_rad))
            });
        let length_m =
            (fit.line.along_m(&points[last].xy) - fit.line.along_m(&points[first].xy)).abs();
        if !(length_m > MIN_LENGTH_M) {
            // all points (nearly) at one spot: no line is defined
            continue;
        }
        out.push(Segment {
            id: out.len(),
            first,
            last,
            fit,
            bearing_min_rad,
            bearing_max_rad,
            length_m,
        });
    }
    out
}
