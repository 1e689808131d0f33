//! One beam's returns over the frames of a static capture: one surface, or
//! several (a beam grazing an edge flips between the two surfaces from frame
//! to frame)?
//!
//! The sorted returns are cut into clusters wherever two neighbouring values
//! are further apart than `max(k·σ, min_gap)` (k larger for two or three
//! returns), σ being the larger of the
//! scan's per-frame noise at that range (the prior) and the pooled spread
//! within the clusters found. Gaussian noise essentially never has a gap of
//! 5σ between neighbouring order statistics (for 100 frames the chance is
//! about 1e-6 per beam), a second surface a few centimetres away always has.

use super::average::{AverageParams, BeamStatus};

/// A beam's mean over the returns kept, and why.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct BeamMean {
    /// Mean range of the returns kept (m), `NAN` when the beam is not used.
    pub mean_m: f64,
    /// Returns kept.
    pub count: usize,
    /// Sample variance of the returns kept (m²), `NAN` below two.
    pub variance_m2: f64,
    pub status: BeamStatus,
}

impl BeamMean {
    fn unused(status: BeamStatus) -> BeamMean {
        BeamMean {
            mean_m: f64::NAN,
            count: 0,
            variance_m2: f64::NAN,
            status,
        }
    }
}

/// Mean and sample variance of `values`; variance `NAN` below two values.
pub(super) fn mean_variance(values: &[f64]) -> (f64, f64) {
    let n = values.len();
    if n == 0 {
        return (f64::NAN, f64::NAN);
    }
    let mean = values.iter().sum::<f64>() / n as f64;
    let variance = if n < 2 {
        f64::NAN
    } else {
        values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1) as f64
    };
    (mean, variance)
}

/// Index ranges `[start, end)` of the clusters of sorted `values` cut at
/// gaps larger than `gap_m`.
fn clusters(values: &[f64], gap_m: f64) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    let mut start = 0;
    for i in 1..values.len() {
        if values[i] - values[i - 1] > gap_m {
            out.push((start, i));
            start = i;
        }
    }
    if !values.is_empty() {
        out.push((start, values.len()));
    }
    out
}

/// Pooled within-cluster standard deviation (m), 0 without degrees of freedom.
fn pooled_sigma(values: &[f64], parts: &[(usize, usize)]) -> f64 {
    let dof = values.len().saturating_sub(parts.len());
    if dof == 0 {
        return 0.0;
    }
    let ss: f64 = parts
        .iter()
        .map(|&(s, e)| {
            let (mean, _) = mean_variance(&values[s..e]);
            values[s..e].iter().map(|v| (v - mean).powi(2)).sum::<f64>()
        })
        .sum();
    (ss / dof as f64).sqrt()
}

/// The mean of one beam's valid returns (`values`, any order; sorted in
/// place). `needed` is the fewest returns a used beam must keep (half the
/// frames), `prior_sigma_m` the scan's per-frame noise at this range.
pub(super) fn beam_mean(
    values: &mut [f64],
    needed: usize,
    prior_sigma_m: f64,
    params: &AverageParams,
) -> BeamMean {
    if values.is_empty() || values.len() < needed {
        return BeamMean::unused(BeamStatus::NoReturn);
    }
    values.sort_unstable_by(f64::total_cmp);
    let prior = if prior_sigma_m.is_finite() {
        prior_sigma_m.max(0.0)
    } else {
        0.0
    };
    // With two or three returns one gap decides alone: ask for more sigmas
    // (≈ 1e-6 false splits per beam at any count).
    let sigmas = params.bimodal_gap_sigmas * (6.0 / (values.len() + 1) as f64).sqrt().max(1.0);
    let gap_for = |sigma: f64| (sigmas * sigma).max(params.bimodal_min_gap_m);
    let mut gap = gap_for(prior);
    let mut parts = clusters(values, gap);
    // Widening the gap only merges clusters, so this settles in a few rounds.
    for _ in 0..8 {
        if parts.len() < 2 {
            break;
        }
        let wider = gap_for(prior.max(pooled_sigma(values, &parts)));
        if wider <= gap {
            break;
        }
        gap = wider;
        parts = clusters(values, gap);
    }
    if parts.len() < 2 {
        let (mean_m, variance_m2) = mean_variance(values);
        return BeamMean {
            mean_m,
            count: values.len(),
            variance_m2,
            status: BeamStatus::Ok,
        };
    }
    let &(s, e) = parts
        .iter()
        .max_by_key(|&&(s, e)| e - s)
        .unwrap_or(&(0, values.len()));
    let dominant = e - s;
    let share = dominant as f64 / values.len() as f64;
    if share + 1e-12 < params.majority_fraction || dominant < needed {
        return BeamMean::unused(BeamStatus::BimodalDropped);
    }
    let (mean_m, variance_m2) = mean_variance(&values[s..e]);
    BeamMean {
        mean_m,
        count: dominant,
        variance_m2,
        status: BeamStatus::BimodalMajority,
    }
}

/// One beam's mean range and sample standard deviation (m) for the noise
/// prior, `None` below two values. Not robust on its own: a beam with a
/// second surface has a large spread, and the fit across beams
/// ([`super::noise::NoiseModel::fit`], Tukey weights) leaves it out.
pub(super) fn spread(values: &[f64]) -> Option<(f64, f64)> {
    (values.len() >= 2).then(|| {
        let (mean, variance) = mean_variance(values);
        (mean, variance.sqrt())
    })
}

/// A robust per-frame spread of one beam's returns (m): 1.4826·MAD about
/// the median for three or more values, `|a − b|/√2` for two, `None` for
/// fewer. `values` is sorted in place.
pub(super) fn robust_spread(values: &mut [f64]) -> Option<f64> {
    let n = values.len();
    if n < 2 {
        return None;
    }
    values.sort_unstable_by(f64::total_cmp);
    if n == 2 {
        return Some((values[1] - values[0]).abs() / std::f64::consts::SQRT_2);
    }
    let median = values[n / 2];
    let mut deviations: Vec<f64> = values.iter().map(|v| (v - median).abs()).collect();
    deviations.sort_unstable_by(f64::total_cmp);
    Some(1.4826 * deviations[n / 2])
}
