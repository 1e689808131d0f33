//! Boundaries of the chosen cuts. A chosen cut may be a part of its face
//! (the segmenter split the face, or bent it into a neighbour's segment):
//! it is first grown over the neighbouring beams that lie on its line and
//! belong to no other chosen cut. Where two chosen faces of one scan meet,
//! the beams near the meeting point are then dropped from both: those that
//! lie nearer the other face's line than their own, and those closer to the
//! lines' intersection than the noise lets the two lines be told apart.

use super::cuts::Cut;
use crate::geometry::LineAccumulator;
use crate::scan::ScanPoint;
use crate::segment::Segment;

/// Most beams apart (by index) two cuts may be to count as neighbours.
const NEIGHBOUR_GAP: usize = 3;
/// A beam is on a cut's line within this many times the scan's noise.
const GROW_NOISE_FACTOR: f64 = 3.5;
/// Two lines are told apart where they are this many times the noise apart.
const APART_NOISE_FACTOR: f64 = 2.5;
/// Largest step (m) between neighbouring beams a cut grows over.
const GROW_MAX_STEP_M: f64 = 0.15;

/// Whether point `i` lies in any of `taken`.
fn taken_by(taken: &[&Cut], i: usize) -> bool {
    taken.iter().any(|c| c.first <= i && i <= c.last)
}

/// `cut` grown at both ends, its line refitted beam by beam, over beams
/// within `GROW_NOISE_FACTOR · noise_m` of its line and nearer it than any
/// of `others`' lines, up to the first beam that is not, that steps more
/// than `GROW_MAX_STEP_M` from its neighbour, or that belongs to one of `others`.
fn grow(
    points: &[ScanPoint],
    segments: &[Segment],
    cut: &Cut,
    others: &[&Cut],
    noise_m: f64,
) -> Cut {
    let limit = GROW_NOISE_FACTOR * noise_m;
    let mut acc = LineAccumulator::new();
    for p in &points[cut.first..=cut.last] {
        acc.add(&p.xy);
    }
    let fits = |i: usize, prev: usize, acc: &mut LineAccumulator| {
        let p = &points[i];
        let Some(fit) = acc.fit() else { return false };
        let d = fit.line.signed_distance_m(&p.xy).abs();
        let ok = d <= limit
            && (p.xy - points[prev].xy).norm() <= GROW_MAX_STEP_M
            && !taken_by(others, i)
            && others
                .iter()
                .all(|o| o.fit.line.signed_distance_m(&p.xy).abs() > d);
        if ok {
            acc.add(&p.xy);
        }
        ok
    };
    let mut last = cut.last;
    while last + 1 < points.len() && fits(last + 1, last, &mut acc) {
        last += 1;
    }
    let mut first = cut.first;
    while first > 0 && fits(first - 1, first, &mut acc) {
        first -= 1;
    }
    if (first, last) == (cut.first, cut.last) {
        return cut.clone();
    }
    Cut::over(points, segments, first, last).unwrap_or_else(|| cut.clone())
}

/// `cut` without the beams at its end next to `other` that are nearer
/// `other`'s line than its own or within the zone around the lines'
/// intersection where the two lines are closer than `APART_NOISE_FACTOR`
/// times the scan's noise `noise_m` (looked for
/// among the outer third of its points); unchanged when `other` is not its
/// neighbour or fewer than `min_points` would be left.
fn trim_against(
    points: &[ScanPoint],
    segments: &[Segment],
    cut: &Cut,
    other: &Cut,
    min_points: usize,
    noise_m: f64,
) -> Cut {
    let n = cut.last + 1 - cut.first;
    let reach = n / 3;
    let sin = cut
        .fit
        .line
        .direction
        .perp(&other.fit.line.direction)
        .abs()
        .max(1e-3);
    let zone_m = APART_NOISE_FACTOR * noise_m / sin;
    let meet = cut.fit.line.intersect(&other.fit.line);
    let drop = |i: usize| {
        points.get(i).is_some_and(|p| {
            let nearer_other = other.fit.line.signed_distance_m(&p.xy).abs()
                < cut.fit.line.signed_distance_m(&p.xy).abs();
            let in_zone = meet.is_some_and(|m| (p.xy - m).norm() < zone_m);
            nearer_other || in_zone
        })
    };
    let (first, last) = if cut.last < other.first && other.first - cut.last <= NEIGHBOUR_GAP {
        // `other` follows: trim the high end.
        match (cut.last + 1 - reach..=cut.last).find(|&i| drop(i)) {
            Some(i) if i > cut.first => (cut.first, i - 1),
            _ => return cut.clone(),
        }
    } else if other.last < cut.first && cut.first - other.last <= NEIGHBOUR_GAP {
        // `other` comes before: trim the low end.
        match (cut.first..cut.first + reach).rev().find(|&i| drop(i)) {
            Some(i) if i < cut.last => (i + 1, cut.last),
            _ => return cut.clone(),
        }
    } else {
        return cut.clone();
    };
    match Cut::over(points, segments, first, last) {
        Some(t) if t.n_points() >= min_points => t,
        _ => cut.clone(),
    }
}

/// The chosen cuts of one scan, each grown over its face's remaining beams
/// (one after the other, each bounded by the others as they stand), then
/// trimmed against every other at their meeting points (against the
/// grown, untrimmed lines, so the order does not matter).
pub(super) fn settle_boundaries(
    points: &[ScanPoint],
    segments: &[Segment],
    cuts: &[&Cut],
    min_points: usize,
    noise_m: f64,
) -> Vec<Cut> {
    let mut grown: Vec<Cut> = cuts.iter().map(|c| (*c).clone()).collect();
    for i in 0..grown.len() {
        let others: Vec<&Cut> = grown
            .iter()
            .enumerate()
            .filter(|(j, _)| *j != i)
            .map(|(_, c)| c)
            .collect();
        let g = grow(points, segments, &grown[i], &others, noise_m);
        grown[i] = g;
    }
    grown
        .iter()
        .enumerate()
        .map(|(i, c)| {
            let mut t = c.clone();
            for (j, o) in grown.iter().enumerate() {
                if i != j {
                    t = trim_against(points, segments, &t, o, min_points, noise_m);
                }
            }
            t
        })
        .collect()
}
