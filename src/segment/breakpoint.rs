//! The paper's breakpoint rule (Chen et al. 2017).
//!
//! The first point is a breakpoint `B`. Point `P_i` starts a new piece (becomes
//! the next breakpoint) when its distance to the line through `B` and
//! `P_{i-1}` exceeds `h0_m`; the point right after a breakpoint always joins
//! (the line is not yet defined). Pieces with fewer than `min_points` points
//! are dropped.
//!
//! The one addition to the paper: a range jump between neighbouring points
//! (`jump_abs_m + jump_rel * range`) also starts a new piece, as the rule alone
//! would join the edge of the target to the wall behind it when the jump
//! happens to lie along the line. (Points with non-finite coordinates cannot be
//! in any piece; they end the current one.)
//!
//! The rule judges each point against a line through two single measurements.
//! Past a corner that chord is only about one point spacing off, so `h0_m`
//! must be below the spacing to cut corners at all — and then centimetre
//! range noise fragments the faces. See `robust.rs`.

use nalgebra::Point2;

use super::{build_segments, is_finite_point, is_range_jump, Segment, SegmentParams};
use crate::scan::ScanPoint;

/// Distance of `p` from the line through `a` and `b`; 0 when `a == b`.
fn distance_to_chord(a: &Point2<f64>, b: &Point2<f64>, p: &Point2<f64>) -> f64 {
    let d = b - a;
    let len = d.norm();
    if !(len > 0.0) {
        return 0.0;
    }
    let v = p - a;
    (d.x * v.y - d.y * v.x).abs() / len
}

/// The inclusive index ranges of the paper's pieces, before the size filter.
fn paper_pieces(points: &[ScanPoint], params: &SegmentParams) -> Vec<(usize, usize)> {
    let mut pieces = Vec::new();
    // (breakpoint, last point) of the open piece
    let mut open: Option<(usize, usize)> = None;
    for (i, p) in points.iter().enumerate() {
        if !is_finite_point(p) {
            if let Some(piece) = open.take() {
                pieces.push(piece);
            }
            continue;
        }
        open = Some(match open {
            None => (i, i),
            Some((b, prev)) => {
                let q = &points[prev];
                let breaks = is_range_jump(q, p, params)
                    || (prev != b
                        && !(distance_to_chord(&points[b].xy, &q.xy, &p.xy) <= params.h0_m));
                if breaks {
                    pieces.push((b, prev));
                    (i, i)
                } else {
                    (b, i)
                }
            }
        });
    }
    if let Some(piece) = open {
        pieces.push(piece);
    }
    pieces
}

/// Segments `points` with the paper's rule.
pub(super) fn segment_paper(points: &[ScanPoint], params: &SegmentParams) -> Vec<Segment> {
    let min_points = params.min_points.max(2);
    let pieces = paper_pieces(points, params);
    build_segments(
        points,
        pieces
            .into_iter()
            .filter(|&(first, last)| last + 1 - first >= min_points),
    )
}

#[cfg(test)]
mod tests {
    use super::super::tests::assert_exact;
    use super::super::testscan::{corner_scene, label_runs, scan, Scene};
    use super::super::{segment_scan, SegmentMethod};
    use super::*;

    fn paper() -> SegmentParams {
        SegmentParams {
            method: SegmentMethod::Paper,
            ..SegmentParams::default()
        }
    }

    #[test]
    fn chord_distance() {
        let a = Point2::new(0.0, 0.0);
        let b = Point2::new(2.0, 0.0);
        assert!((distance_to_chord(&a, &b, &Point2::new(5.0, -0.5)) - 0.5).abs() < 1e-15);
        assert_eq!(distance_to_chord(&a, &a, &Point2::new(5.0, 1.0)), 0.0);
    }

    /// Noise-free, with `h0_m` below the point spacing (5 mm), the rule cuts
    /// exactly at the corners and its fits are exact.
    #[test]
    fn paper_rule_exact_noise_free() {
        for (range, bearing, spacing) in [(1.5, 0.0, 0.5), (2.0, -0.2, 0.35), (2.5, 0.3, 0.5)] {
            let scene = corner_scene(range, bearing);
            let (pts, labels) = scan(&scene, spacing, 0.0, 0);
            let params = SegmentParams {
                h0_m: 0.005,
                ..paper()
            };
            assert_exact(&scene, &pts, &labels, &segment_scan(&pts, &params));
        }
    }

    /// The rule's flaw: a point past a corner is judged against the chord
    /// from the breakpoint to the previous point, so it is only about one
    /// point spacing off. With `h0_m` (3 cm) above the spacing (~1 cm here)
    /// a right-angle corner is never cut.
    #[test]
    fn paper_rule_misses_corner_when_h0_exceeds_spacing() {
        let scene = corner_scene(1.5, 0.0);
        let (pts, labels) = scan(&scene, 0.35, 0.0, 0);
        assert_eq!(label_runs(&labels).len(), 4);
        let segs = segment_scan(&pts, &paper());
        assert_eq!(segs.len(), 3, "both faces in one piece");
        assert!(segs[1].fit.rms_m > 0.05);
    }

    /// A wall with a hole (no returns) in it: the points on both sides are
    /// collinear, so only the range-jump addition breaks there.
    #[test]
    fn paper_rule_breaks_on_range_jump() {
        let scene = Scene::new(vec![
            (Point2::new(2.0, -1.5), Point2::new(2.0, -0.3)),
            (Point2::new(2.0, 0.3), Point2::new(2.0, 1.5)),
        ]);
        let (pts, labels) = scan(&scene, 0.5, 0.0, 0);
        assert_exact(&scene, &pts, &labels, &segment_scan(&pts, &paper()));
    }

    #[test]
    fn paper_rule_breaks_on_nan() {
        let scene = Scene::single_wall(Point2::new(2.0, -1.5), Point2::new(2.0, 1.5));
        let (mut pts, _) = scan(&scene, 0.5, 0.0, 0);
        let n = pts.len();
        pts[n / 2].xy = Point2::new(f64::NAN, 0.0);
        let segs = segment_scan(&pts, &paper());
        assert_eq!(segs.len(), 2);
        assert_eq!(segs[0].last, n / 2 - 1);
        assert_eq!(segs[1].first, n / 2 + 1);
    }

    #[test]
    fn paper_rule_drops_short_pieces() {
        let scene = Scene::single_wall(Point2::new(2.0, -0.05), Point2::new(2.0, 0.05));
        let (pts, _) = scan(&scene, 0.5, 0.0, 0);
        assert!(pts.len() < 8 && pts.len() >= 2);
        assert!(segment_scan(&pts, &paper()).is_empty());
        let params = SegmentParams {
            min_points: 2,
            ..paper()
        };
        assert_eq!(segment_scan(&pts, &params).len(), 1);
    }
}
