//! The robust segmenter: region growing against the line fitted so far.
//!
//! 1. **Runs.** The scan is cut wherever neighbouring points are a range jump
//!    apart, more than `max_beam_gap` beams are missing, or a point has
//!    non-finite coordinates.
//! 2. **Growing.** Within a run, a piece starts from a seed of `SEED` points
//!    that must be collinear on their own (every residual of their fit below
//!    `h0_m`; otherwise the first point is skipped and the seed retried). A
//!    point joins when its distance to the line fitted so far (O(1) per point
//!    with `LineAccumulator`) is below
//!    `clamp(rms_factor * rms, h0_m, 2 h0_m) * sqrt(1 + 6 / n)` — a noise
//!    floor `h0_m`, adapted to the measured scatter once the piece has
//!    `RMS_MIN_POINTS` points, widened while the line of `n` points still
//!    extrapolates poorly (roughly the prediction interval of a line fit).
//!    A single outlier is kept (noise); `lookahead` consecutive outliers end
//!    the piece at the first of them. Leading points the grown line rejects
//!    are trimmed off.
//! 3. Pieces below `min_points` are dropped, collinear neighbours merged,
//!    pieces extended into neighbouring free points that fit their line, and
//!    the boundaries between touching pieces refined (`refine.rs`).

use nalgebra::Point2;

use super::refine::{extend_into_free, merge_collinear, refine_boundaries};
use super::{build_segments, is_beam_gap, is_finite_point, is_range_jump, Segment, SegmentParams};
use crate::geometry::{LineAccumulator, LineFit};
use crate::scan::ScanPoint;

/// Points a piece starts from.
const SEED: usize = 4;

/// While growing, the line is refitted once the piece has grown by this
/// fraction (1/8) since the last fit, at least every point, and always
/// before a point is judged an outlier: O(1) per point either way, with
/// fewer trigonometric evaluations.
const REFIT_FRACTION: usize = 8;

/// The measured scatter widens the threshold only for pieces of at least
/// this many points: a few points estimate it poorly, and a short piece
/// bending round a small object's corner would widen its own threshold.
const RMS_MIN_POINTS: usize = 16;

/// A piece under construction: inclusive point range and its running sums.
#[derive(Debug, Clone, Copy)]
pub(super) struct Piece {
    pub first: usize,
    pub last: usize,
    pub acc: LineAccumulator,
}

impl Piece {
    /// Number of points.
    pub fn len(&self) -> usize {
        self.last + 1 - self.first
    }
}

/// The inlier threshold (m) for the line `fit`.
pub(super) fn inlier_threshold(fit: &LineFit, params: &SegmentParams) -> f64 {
    let adaptive = if fit.n_points >= RMS_MIN_POINTS {
        params.rms_factor * fit.rms_m
    } else {
        0.0
    };
    let base = adaptive.min(2.0 * params.h0_m).max(params.h0_m);
    base * (1.0 + 6.0 / fit.n_points as f64).sqrt()
}

/// `p` is within the inlier threshold of `fit`'s line.
fn is_inlier(fit: &LineFit, threshold: f64, p: &Point2<f64>) -> bool {
    fit.line.signed_distance_m(p).abs() <= threshold
}

/// Neighbouring points `a`, `b` belong to different runs.
pub(super) fn breaks_run(a: &ScanPoint, b: &ScanPoint, params: &SegmentParams) -> bool {
    !is_finite_point(b) || is_range_jump(a, b, params) || is_beam_gap(a, b, params.max_beam_gap)
}

/// The seed `points[s..s + len]` is collinear within `h0_m`; returns its sums.
fn seed(points: &[ScanPoint], s: usize, len: usize, h0_m: f64) -> Option<LineAccumulator> {
    let mut acc = LineAccumulator::new();
    let seed_points = &points[s..s + len];
    seed_points.iter().for_each(|p| acc.add(&p.xy));
    let fit = acc.fit()?;
    seed_points
        .iter()
        .all(|p| fit.line.signed_distance_m(&p.xy).abs() <= h0_m)
        .then_some(acc)
}

/// Grows pieces over the run `points[start..=end]` and appends them.
fn grow_run(
    points: &[ScanPoint],
    start: usize,
    end: usize,
    params: &SegmentParams,
    pieces: &mut Vec<Piece>,
) {
    let lookahead = params.lookahead.max(1);
    let mut s = start;
    while s <= end {
        let remaining = end + 1 - s;
        if remaining < SEED {
            // a short tail: kept as a piece only if `min_points` allows it
            let mut acc = LineAccumulator::new();
            points[s..=end].iter().for_each(|p| acc.add(&p.xy));
            pieces.push(Piece {
                first: s,
                last: end,
                acc,
            });
            return;
        }
        let Some(mut acc) = seed(points, s, SEED, params.h0_m) else {
            s += 1;
            continue;
        };
        let mut last = s + SEED - 1;
        let Some(mut fit) = acc.fit() else {
            s += 1;
            continue;
        };
        let mut threshold = inlier_threshold(&fit, params);
        while last < end {
            let j = last + 1;
            if !is_inlier(&fit, threshold, &points[j].xy) {
                if fit.n_points != acc.len() {
                    // judge outliers against the current line, not a cached one
                    let Some(fresh) = acc.fit() else { break };
                    fit = fresh;
                    threshold = inlier_threshold(&fit, params);
                }
                if !is_inlier(&fit, threshold, &points[j].xy) {
                    let look_end = (j + lookahead - 1).min(end);
                    let confirmed =
                        (j + 1..=look_end).all(|q| !is_inlier(&fit, threshold, &points[q].xy));
                    if confirmed {
                        break;
                    }
                }
            }
            acc.add(&points[j].xy);
            last = j;
            // refit when the piece has grown by 1/REFIT_FRACTION since the last fit
            if acc.len() >= fit.n_points + (fit.n_points / REFIT_FRACTION).max(1) {
                let Some(fresh) = acc.fit() else { break };
                fit = fresh;
                threshold = inlier_threshold(&fit, params);
            }
        }
        // drop leading (seed) points that the grown line rejects
        let mut first = s;
        if let Some(fit) = acc.fit() {
            let threshold = inlier_threshold(&fit, params);
            while last + 1 - first > SEED && !is_inlier(&fit, threshold, &points[first].xy) {
                acc.remove(&points[first].xy);
                first += 1;
            }
        }
        pieces.push(Piece { first, last, acc });
        s = last + 1;
    }
}

/// Segments `points` with the robust rule.
pub(super) fn segment_robust(points: &[ScanPoint], params: &SegmentParams) -> Vec<Segment> {
    let min_points = params.min_points.max(2);
    let mut pieces: Vec<Piece> = Vec::new();
    let mut i = 0;
    while i < points.len() {
        if !is_finite_point(&points[i]) {
            i += 1;
            continue;
        }
        let start = i;
        while i + 1 < points.len() && !breaks_run(&points[i], &points[i + 1], params) {
            i += 1;
        }
        grow_run(points, start, i, params, &mut pieces);
        i += 1;
    }
    pieces.retain(|p| p.len() >= min_points);
    merge_collinear(points, &mut pieces, params);
    extend_into_free(points, &mut pieces, params);
    refine_boundaries(points, &mut pieces, params);
    build_segments(points, pieces.iter().map(|p| (p.first, p.last)))
}

#[cfg(test)]
mod tests {
    use super::super::testscan::{corner_scene, label_runs, scan, Scene};
    use super::*;
    use crate::geometry::Line2;
    use nalgebra::{Unit, Vector2};

    fn fit_with(rms_m: f64, n_points: usize) -> LineFit {
        LineFit {
            line: Line2 {
                point: Point2::origin(),
                direction: Unit::new_normalize(Vector2::x()),
            },
            rms_m,
            n_points,
        }
    }

    #[test]
    fn threshold_floor_cap_and_startup_widening() {
        let p = SegmentParams::default();
        let t = |rms, n| inlier_threshold(&fit_with(rms, n), &p);
        assert!((t(0.0, 600) - 0.03 * 1.01f64.sqrt()).abs() < 1e-12);
        assert!((t(0.012, 600) - 0.036 * 1.01f64.sqrt()).abs() < 1e-12);
        assert!((t(0.5, 600) - 0.06 * 1.01f64.sqrt()).abs() < 1e-12);
        assert!((t(0.0, 4) - 0.03 * 2.5f64.sqrt()).abs() < 1e-12);
        // short pieces ignore their scatter
        assert!((t(0.5, 12) - 0.03 * 1.5f64.sqrt()).abs() < 1e-12);
    }

    #[test]
    fn seed_must_be_collinear() {
        let scene = corner_scene(2.0, 0.0);
        let (pts, labels) = scan(&scene, 0.5, 0.0, 0);
        let corner = label_runs(&labels)[2].1;
        assert!(seed(&pts, corner - 10, SEED, 0.03).is_some());
        // two points on each face: 1.7 cm spacing, right angle
        assert!(seed(&pts, corner - 2, SEED, 0.005).is_none());
        // coincident points define no line
        let same = vec![pts[0]; SEED];
        assert!(seed(&same, 0, SEED, 0.03).is_none());
    }

    #[test]
    fn run_breaks() {
        let scene = Scene::single_wall(Point2::new(2.0, -1.0), Point2::new(2.0, 1.0));
        let (pts, _) = scan(&scene, 0.5, 0.0, 0);
        let p = SegmentParams::default();
        assert!(!breaks_run(&pts[0], &pts[1], &p));
        let mut far = pts[1];
        far.xy.x += 0.3;
        far.range_m += 0.3;
        assert!(breaks_run(&pts[0], &far, &p));
        let mut gap = pts[1];
        gap.beam = pts[0].beam + 4;
        assert!(!breaks_run(&pts[0], &gap, &p), "3 missing beams");
        gap.beam += 1;
        assert!(breaks_run(&pts[0], &gap, &p), "4 missing beams");
        let mut nan = pts[1];
        nan.xy.y = f64::NAN;
        assert!(breaks_run(&pts[0], &nan, &p));
    }

    /// Growing alone, noise-free: the first face's piece runs a little past
    /// the corner (the first points after it are within the threshold), ends
    /// at the first of `lookahead` outliers, and the next piece starts right
    /// there, so the two touch and refinement can settle the boundary.
    #[test]
    fn growing_overshoots_a_corner_slightly_and_touches() {
        let scene = corner_scene(2.0, 0.0);
        let (pts, labels) = scan(&scene, 0.5, 0.0, 0);
        let runs = label_runs(&labels);
        let (face_start, corner, face_end) = (runs[1].1, runs[2].1, runs[2].2);
        let mut pieces = Vec::new();
        grow_run(
            &pts,
            face_start,
            face_end,
            &SegmentParams::default(),
            &mut pieces,
        );
        assert_eq!(pieces.len(), 2);
        assert_eq!(pieces[0].first, face_start);
        assert!(
            (corner..corner + 3).contains(&pieces[0].last),
            "{}",
            pieces[0].last
        );
        assert_eq!(pieces[1].first, pieces[0].last + 1);
        assert_eq!(pieces[1].last, face_end);
    }
}
