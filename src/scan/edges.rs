//! Beams next to range jumps in an averaged scan.
//!
//! A beam is a cone of `divergence` (0.5–1°), not a ray. Where its footprint
//! straddles an edge, a phase-shift lidar returns one consistent range
//! between the two surfaces (a mixed pixel: not bimodal, so averaging does
//! not see it), a pulsed one a range biased toward the nearer surface. Two
//! kinds of beams are dropped:
//! - **mixed pixels**: a range strictly between both neighbours' ranges with
//!   a jump on each side;
//! - **edge footprints**: the `ceil(divergence / step)` beams on the far side
//!   of a jump, counted from the first far beam.
//!
//! A *jump* between two used beams `g` beams apart (`g ≤ footprint + 1`, so
//! a dropped or missing beam in between does not hide an edge) is a range
//! difference larger than each of: what a plane at `jump_incidence_rad` would
//! give, `r·g·Δβ·tan θ` (with the larger range); `jump_min_m`; and
//! `jump_noise_sigmas` sigmas of the difference of the two means. A smooth
//! surface seen at less than that incidence never has a jump.

use super::average::{AverageParams, BeamStatus};

/// Beams to drop, with the reason; `ranges` are the averaged ranges (`NAN`
/// for unused beams), `mean_sigma(beam)` the sigma of a used beam's mean (m).
pub(super) fn edge_beams(
    ranges: &[f64],
    step_rad: f64,
    mean_sigma: impl Fn(usize) -> f64,
    params: &AverageParams,
) -> Vec<(usize, BeamStatus)> {
    let footprint = params.footprint_beams(step_rad);
    let max_gap = footprint + 1;
    let tan = params.jump_incidence_rad.tan().abs();
    let is_jump = |a: usize, b: usize| -> bool {
        let (ra, rb) = (ranges[a], ranges[b]);
        let gap = b.abs_diff(a) as f64;
        let smooth = ra.max(rb) * gap * step_rad.abs() * tan;
        let noise = params.jump_noise_sigmas * mean_sigma(a).hypot(mean_sigma(b));
        (rb - ra).abs() > smooth.max(params.jump_min_m).max(noise)
    };
    let used: Vec<usize> = (0..ranges.len())
        .filter(|&b| ranges[b].is_finite())
        .collect();
    let mut out = Vec::new();
    let mut mixed = vec![false; ranges.len()];
    for w in used.windows(3) {
        let (p, i, q) = (w[0], w[1], w[2]);
        if i - p > max_gap || q - i > max_gap {
            continue;
        }
        let (rp, ri, rq) = (ranges[p], ranges[i], ranges[q]);
        let between = rp.min(rq) < ri && ri < rp.max(rq);
        if between && is_jump(p, i) && is_jump(i, q) {
            mixed[i] = true;
            out.push((i, BeamStatus::MixedPixel));
        }
    }
    let kept: Vec<usize> = used.into_iter().filter(|&b| !mixed[b]).collect();
    let mut footprint_of = vec![false; ranges.len()];
    for w in kept.windows(2) {
        let (a, b) = (w[0], w[1]);
        if b - a > max_gap || !is_jump(a, b) {
            continue;
        }
        let far: Vec<usize> = if ranges[b] > ranges[a] {
            (b..(b + footprint).min(ranges.len())).collect()
        } else {
            ((a + 1).saturating_sub(footprint)..=a).collect()
        };
        for beam in far {
            footprint_of[beam] = true;
        }
    }
    for (beam, &drop) in footprint_of.iter().enumerate() {
        if drop && ranges[beam].is_finite() && !mixed[beam] {
            out.push((beam, BeamStatus::EdgeFootprint));
        }
    }
    out
}
