//! Merging collinear neighbours and refining the boundaries between pieces.
//!
//! Growing ends a piece only after several points have left its line, and
//! on noise-free data the first point past a corner is still within the
//! threshold of the previous face; so the pieces overlap their neighbours'
//! faces by a point or two. Refinement moves each boundary point to the
//! line it is closer to and refits, until nothing moves.

use nalgebra::Point2;

use super::robust::{breaks_run, inlier_threshold, Piece};
use super::{is_finite_point, is_range_jump, SegmentParams};
use crate::geometry::{LineAccumulator, LineFit};
use crate::scan::ScanPoint;

/// Merges neighbouring pieces that lie on one line. Either test suffices:
/// directions within `merge_angle_rad` and the two lines less than `h0_m / 2`
/// apart at the join; or the joint fit's squared residuals exceed the two
/// separate fits' by less than `MERGE_CHI2` residual variances. Always
/// required: no range jump at the join, and every point between the pieces
/// (of dropped fragments) within the inlier threshold of the joint fit.
/// Beam gaps may be bridged.
pub(super) fn merge_collinear(
    points: &[ScanPoint],
    pieces: &mut Vec<Piece>,
    params: &SegmentParams,
) {
    let mut out: Vec<Piece> = Vec::with_capacity(pieces.len());
    for piece in pieces.drain(..) {
        if let Some(prev) = out.last_mut() {
            if let Some(merged) = try_merge(points, prev, &piece, params) {
                *prev = merged;
                continue;
            }
        }
        out.push(piece);
    }
    *pieces = out;
}

/// Chi-square (2 degrees of freedom, p ≈ 1e-4: a face split by noise is
/// merged back, lines a few sigma apart are not) bound on the increase of the
/// squared residual sum, in units of the pieces' own residual variance, for
/// two pieces to count as one line.
const MERGE_CHI2: f64 = 18.4;

/// The merge of `a` and the following `b`, if they lie on one line.
fn try_merge(points: &[ScanPoint], a: &Piece, b: &Piece, params: &SegmentParams) -> Option<Piece> {
    let fa = a.acc.fit()?;
    let fb = b.acc.fit()?;
    if is_range_jump(&points[a.last], &points[b.first], params) {
        return None;
    }
    let gap = &points[a.last + 1..b.first];
    if !gap.iter().all(is_finite_point) {
        return None;
    }
    let mut acc = a.acc;
    acc.merge(&b.acc);
    gap.iter().for_each(|p| acc.add(&p.xy));
    let fm = acc.fit()?;

    // the geometric test: small angle, the lines meet at the join
    let (da, db) = (fa.line.direction, fb.line.direction);
    let sin_angle = (da.x * db.y - da.y * db.x).abs();
    let join = Point2::from((points[a.last].xy.coords + points[b.first].xy.coords) * 0.5);
    let on = |f: &LineFit| f.line.point + f.line.direction.into_inner() * f.line.along_m(&join);
    let by_angle = params.merge_angle_rad > 0.0
        && sin_angle <= params.merge_angle_rad.sin()
        && (on(&fa) - on(&fb)).norm() <= 0.5 * params.h0_m;
    // the statistical test: one line explains both pieces about as well as
    // two (short noisy pieces have unreliable directions; this ignores them)
    let ssr = |f: &LineFit| f.rms_m * f.rms_m * f.n_points as f64;
    let dof = (fa.n_points + fb.n_points).saturating_sub(4).max(1) as f64;
    let variance = ((ssr(&fa) + ssr(&fb)) / dof).max(1e-10);
    let gap_ssr: f64 = gap
        .iter()
        .map(|p| fm.line.signed_distance_m(&p.xy).powi(2))
        .sum();
    let by_residuals = ssr(&fm) - gap_ssr - ssr(&fa) - ssr(&fb) <= MERGE_CHI2 * variance;
    if !(by_angle || by_residuals) {
        return None;
    }
    let threshold = inlier_threshold(&fm, params);
    if !gap
        .iter()
        .all(|p| fm.line.signed_distance_m(&p.xy).abs() <= threshold)
    {
        return None;
    }
    Some(Piece {
        first: a.first,
        last: b.last,
        acc,
    })
}

/// Extends every piece into the free points next to it (points of no piece,
/// e.g. a failed seed or a dropped fragment) in the same run, with the
/// growing rule: a point joins when it is within the inlier threshold of the
/// piece's line, or when one of the next `lookahead - 1` free points is.
pub(super) fn extend_into_free(points: &[ScanPoint], pieces: &mut [Piece], params: &SegmentParams) {
    let lookahead = params.lookahead.max(1);
    for i in 0..pieces.len() {
        let left_limit = if i > 0 { pieces[i - 1].last + 1 } else { 0 };
        let right_limit = pieces.get(i + 1).map_or(points.len(), |p| p.first);
        let piece = &mut pieces[i];
        let Some(fit) = piece.acc.fit() else {
            continue;
        };
        let threshold = inlier_threshold(&fit, params);
        let fits = |j: usize| fit.line.signed_distance_m(&points[j].xy).abs() <= threshold;
        // free points reachable without a run break, nearest first
        let mut left_reach = 0;
        while piece.first - left_reach > left_limit {
            let j = piece.first - left_reach;
            if !is_finite_point(&points[j - 1]) || breaks_run(&points[j - 1], &points[j], params) {
                break;
            }
            left_reach += 1;
        }
        let mut right_reach = 0;
        while piece.last + right_reach + 1 < right_limit {
            let j = piece.last + right_reach;
            if breaks_run(&points[j], &points[j + 1], params) {
                break;
            }
            right_reach += 1;
        }
        let left = joining(left_reach, lookahead, |k| fits(piece.first - 1 - k));
        let right = joining(right_reach, lookahead, |k| fits(piece.last + 1 + k));
        points[piece.first - left..piece.first]
            .iter()
            .chain(&points[piece.last + 1..=piece.last + right])
            .for_each(|q| piece.acc.add(&q.xy));
        piece.first -= left;
        piece.last += right;
    }
}

/// How many of `reach` candidates (nearest first; `fits(k)` for the k-th)
/// join: each one that fits, or that is followed within `lookahead - 1`
/// candidates by one that fits.
fn joining(reach: usize, lookahead: usize, fits: impl Fn(usize) -> bool) -> usize {
    let mut taken = 0;
    while taken < reach {
        let window_end = (taken + lookahead).min(reach);
        if !(taken..window_end).any(&fits) {
            break;
        }
        taken += 1;
    }
    taken
}

/// Refines the boundaries between touching neighbouring pieces of the same
/// run, in at most `refine_passes` passes over all boundaries (stops early
/// when stable).
pub(super) fn refine_boundaries(
    points: &[ScanPoint],
    pieces: &mut [Piece],
    params: &SegmentParams,
) {
    for _ in 0..params.refine_passes {
        let mut changed = false;
        for i in 1..pieces.len() {
            let (left, right) = pieces.split_at_mut(i);
            let (a, b) = (&mut left[i - 1], &mut right[0]);
            if b.first != a.last + 1 || breaks_run(&points[a.last], &points[b.first], params) {
                continue;
            }
            changed |= refine_pair(points, a, b, params);
        }
        if !changed {
            break;
        }
    }
}

/// Moves `p` from the sums `from` to the sums `to`.
fn transfer(p: &ScanPoint, from: &mut LineAccumulator, to: &mut LineAccumulator) {
    from.remove(&p.xy);
    to.add(&p.xy);
}

/// One refinement step on the boundary between `a` and the touching `b`:
/// boundary points move to the nearer line (ties to `a`). Each piece keeps
/// at least `min_points` points. Returns whether anything moved.
fn refine_pair(points: &[ScanPoint], a: &mut Piece, b: &mut Piece, params: &SegmentParams) -> bool {
    let (Some(fa), Some(fb)) = (a.acc.fit(), b.acc.fit()) else {
        return false;
    };
    let keep = params.min_points.max(2);
    let da = |j: usize| fa.line.signed_distance_m(&points[j].xy).abs();
    let db = |j: usize| fb.line.signed_distance_m(&points[j].xy).abs();
    let closer_to_a = |j: usize| da(j) <= db(j);
    let mut changed = false;
    // touching: walk the boundary towards the line each point is closer to
    let mut moved_right = false;
    while b.len() > keep && closer_to_a(b.first) {
        transfer(&points[b.first], &mut b.acc, &mut a.acc);
        b.first += 1;
        a.last += 1;
        moved_right = true;
        changed = true;
    }
    if !moved_right {
        while a.len() > keep && !closer_to_a(a.last) {
            transfer(&points[a.last], &mut a.acc, &mut b.acc);
            a.last -= 1;
            b.first -= 1;
            changed = true;
        }
    }
    changed
}

#[cfg(test)]
mod tests {
    use super::super::testscan::{corner_scene, label_runs, scan, Scene};
    use super::*;

    fn piece(points: &[ScanPoint], first: usize, last: usize) -> Piece {
        let mut acc = LineAccumulator::new();
        points[first..=last].iter().for_each(|p| acc.add(&p.xy));
        Piece { first, last, acc }
    }

    #[test]
    fn refinement_moves_the_boundary_to_the_corner() {
        let scene = corner_scene(2.0, 0.2);
        let (pts, labels) = scan(&scene, 0.35, 0.0, 0);
        let runs = label_runs(&labels);
        let (start, corner, end) = (runs[1].1, runs[2].1, runs[2].2);
        for offset in [-4isize, -1, 1, 4] {
            let split = corner.checked_add_signed(offset).unwrap();
            let mut pieces = [piece(&pts, start, split - 1), piece(&pts, split, end)];
            refine_boundaries(&pts, &mut pieces, &SegmentParams::default());
            assert_eq!(pieces[1].first, corner, "offset {offset}");
            assert_eq!(pieces[0].last + 1, corner);
        }
        // without passes nothing moves
        let mut pieces = [piece(&pts, start, corner + 2), piece(&pts, corner + 3, end)];
        let none = SegmentParams {
            refine_passes: 0,
            ..SegmentParams::default()
        };
        refine_boundaries(&pts, &mut pieces, &none);
        assert_eq!(pieces[1].first, corner + 3);
    }

    #[test]
    fn merge_joins_a_split_wall_only() {
        let params = SegmentParams::default();
        let wall = Scene::single_wall(Point2::new(2.0, -1.0), Point2::new(2.5, 1.0));
        let (pts, _) = scan(&wall, 0.5, 0.0, 0);
        let n = pts.len();
        // touching, and with a gap of points that fit
        for (a_last, b_first) in [(30, 31), (30, 36)] {
            let mut pieces = vec![piece(&pts, 0, a_last), piece(&pts, b_first, n - 1)];
            merge_collinear(&pts, &mut pieces, &params);
            assert_eq!(pieces.len(), 1);
            assert_eq!((pieces[0].first, pieces[0].last), (0, n - 1));
            assert_eq!(pieces[0].acc.len(), n);
        }
        // a corner is not merged
        let scene = corner_scene(2.0, 0.0);
        let (pts, labels) = scan(&scene, 0.5, 0.0, 0);
        let runs = label_runs(&labels);
        let mut pieces = vec![
            piece(&pts, runs[1].1, runs[1].2),
            piece(&pts, runs[2].1, runs[2].2),
        ];
        merge_collinear(&pts, &mut pieces, &params);
        assert_eq!(pieces.len(), 2);
        // gap points that do not fit block the merge
        let (mut pts, _) = scan(&wall, 0.5, 0.0, 0);
        pts[33].xy.x -= 0.1;
        let mut pieces = vec![piece(&pts, 0, 30), piece(&pts, 36, n - 1)];
        merge_collinear(&pts, &mut pieces, &params);
        assert_eq!(pieces.len(), 2);
    }

    /// Short noisy pieces have unreliable directions; the residual test
    /// merges them back although the angle test alone would not.
    #[test]
    fn merge_of_a_short_noisy_piece_by_residuals() {
        let wall = Scene::single_wall(Point2::new(2.0, -1.0), Point2::new(2.0, 1.0));
        let strict = SegmentParams {
            merge_angle_rad: 1e-6,
            ..SegmentParams::default()
        };
        let mut merged = 0;
        for seed in 0..20 {
            let (pts, _) = scan(&wall, 0.5, 0.01, seed);
            let mut pieces = vec![piece(&pts, 0, 9), piece(&pts, 10, pts.len() - 1)];
            merge_collinear(&pts, &mut pieces, &strict);
            merged += usize::from(pieces.len() == 1);
        }
        assert!(merged >= 19, "{merged}/20");
    }

    #[test]
    fn extension_takes_free_points_that_fit() {
        let wall = Scene::single_wall(Point2::new(2.0, -1.0), Point2::new(2.0, 1.0));
        let (mut pts, _) = scan(&wall, 0.5, 0.0, 0);
        let n = pts.len();
        let params = SegmentParams::default();
        let mut pieces = [piece(&pts, 12, n - 13)];
        extend_into_free(&pts, &mut pieces, &params);
        assert_eq!((pieces[0].first, pieces[0].last), (0, n - 1));
        // an isolated outlier is taken, `lookahead` consecutive ones stop it
        pts[8].xy.x -= 0.1;
        for q in &mut pts[n - 8..n - 5] {
            q.xy.x -= 0.1;
        }
        let mut pieces = [piece(&pts, 12, n - 13)];
        extend_into_free(&pts, &mut pieces, &params);
        assert_eq!((pieces[0].first, pieces[0].last), (0, n - 9));
        assert_eq!(pieces[0].acc.len(), n - 8);
    }

    #[test]
    fn joining_rule() {
        let pattern = |s: &'static str| move |k: usize| s.as_bytes()[k] == b'o';
        assert_eq!(joining(5, 3, pattern("ooooo")), 5);
        assert_eq!(joining(5, 3, pattern("ooxoo")), 5);
        assert_eq!(joining(5, 3, pattern("oxxoo")), 5);
        assert_eq!(joining(6, 3, pattern("oxxxoo")), 1);
        assert_eq!(joining(3, 3, pattern("oox")), 2);
        assert_eq!(joining(0, 3, pattern("")), 0);
        assert_eq!(joining(3, 1, pattern("oxo")), 1);
    }
}
