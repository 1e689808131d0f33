//! A lidar's per-frame range noise as a function of range, measured from
//! the spread of its own beams over the frames of a static capture.
//!
//! Model: `σ(r) = max(a + b·r, floor)` (a in m, b in m per m of range).
//! Each beam with `n ≥ 2` frames gives a sample standard deviation `s` with
//! `n − 1` degrees of freedom; `s / c4(n)` is an unbiased estimate of σ at
//! the beam's range with a relative standard deviation of about
//! `1/√(2(n−1))`. The line is fitted to those estimates by iteratively
//! reweighted least squares with Tukey's biweight on the residuals in units
//! of their own expected spread (scaled by their robust spread across beams,
//! so beams that are noisier for other reasons, grazing incidence, edges,
//! do not drag the fit). Without a useful spread of ranges the slope is 0.

use serde::{Deserialize, Serialize};

use super::AveragedScan;

/// Smallest per-frame sigma the model reports (m): below the 1 mm range
/// resolution of both lidars nothing is resolved.
pub const NOISE_FLOOR_M: f64 = 0.001;

/// One beam's measured noise, the input of [`NoiseModel::fit`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NoiseSample {
    /// Mean range of the beam (m).
    pub range_m: f64,
    /// Sample standard deviation of its ranges over the frames (m).
    pub sigma_m: f64,
    /// Frames behind `sigma_m` (≥ 2).
    pub frames: u32,
}

/// Per-frame range sigma of one lidar as a function of range.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct NoiseModel {
    /// Offset `a` of `σ(r) = a + b·r` (m).
    pub a_m: f64,
    /// Slope `b` of `σ(r) = a + b·r` (m of sigma per m of range).
    pub b: f64,
    /// The model never reports less than this (m).
    pub floor_m: f64,
    /// `σ(1 m)` (m).
    pub sigma_1m: f64,
    /// `σ(3 m)` (m).
    pub sigma_3m: f64,
    /// Beams that entered the fit (after the robust weights, those with
    /// non-zero weight).
    pub beams_used: usize,
    /// Range span of the beams used (m): outside it the line is extrapolated.
    pub range_min_m: f64,
    pub range_max_m: f64,
}

/// `c4(n)`: `E[s] = c4(n)·σ` for the sample standard deviation of `n` normal values.
fn c4(n: u32) -> f64 {
    let n = f64::from(n.max(2));
    1.0 - 1.0 / (4.0 * n) - 7.0 / (32.0 * n * n)
}

/// Median (upper middle for an even count; enough for scales and starts).
fn median(values: &mut [f64]) -> f64 {
    if values.is_empty() {
        return f64::NAN;
    }
    let mid = values.len() / 2;
    *values.select_nth_unstable_by(mid, f64::total_cmp).1
}

/// Tukey's biweight with tuning constant 4.685 (95 % efficiency).
fn tukey(u: f64) -> f64 {
    let t = u / 4.685;
    if t.abs() >= 1.0 {
        0.0
    } else {
        (1.0 - t * t).powi(2)
    }
}

impl NoiseModel {
    /// Per-frame range sigma (m) at `range_m`.
    pub fn sigma_at(&self, range_m: f64) -> f64 {
        (self.a_m + self.b * range_m).max(self.floor_m)
    }

    /// Fits the model to per-beam measurements (samples with fewer than two
    /// frames, or non-finite values, are ignored). `None` with fewer than
    /// three usable beams.
    pub fn fit(samples: &[NoiseSample]) -> Option<NoiseModel> {
        let data: Vec<(f64, f64, f64)> = samples
            .iter()
            .filter(|s| {
                s.frames >= 2 && s.range_m.is_finite() && s.sigma_m.is_finite() && s.sigma_m >= 0.0
            })
            .map(|s| (s.range_m, s.sigma_m / c4(s.frames), f64::from(s.frames - 1)))
            .collect();
        if data.len() < 3 {
            return None;
        }
        let floor = NOISE_FLOOR_M;
        let mut sigmas: Vec<f64> = data.iter().map(|d| d.1).collect();
        let mut a = median(&mut sigmas).max(floor);
        let mut b = 0.0;
        let mut ranges: Vec<f64> = data.iter().map(|d| d.0).collect();
        let r_mid = median(&mut ranges);
        let mut weights = vec![1.0; data.len()];
        for _ in 0..30 {
            let model = |r: f64| (a + b * r).max(floor);
            // Residuals in units of their expected spread.
            let u: Vec<f64> = data
                .iter()
                .map(|&(r, s, dof)| (s - model(r)) / (model(r) / (2.0 * dof).sqrt()))
                .collect();
            let mut abs_u: Vec<f64> = u.iter().map(|v| v.abs()).collect();
            let scale = (1.4826 * median(&mut abs_u)).max(1.0);
            for (k, &(r, _, dof)) in data.iter().enumerate() {
                weights[k] = tukey(u[k] / scale) * 2.0 * dof / model(r).powi(2);
            }
            // Weighted least squares of s = a + b·(r − r_mid) + b·r_mid.
            let (mut sw, mut sx, mut sy, mut sxx, mut sxy) = (0.0, 0.0, 0.0, 0.0, 0.0);
            for (k, &(r, s, _)) in data.iter().enumerate() {
                let w = weights[k];
                let x = r - r_mid;
                sw += w;
                sx += w * x;
                sy += w * s;
                sxx += w * x * x;
                sxy += w * x * s;
            }
            if sw <= 0.0 {
                return None;
            }
            let var_x = sxx / sw - (sx / sw).powi(2);
            let (new_a, new_b) = if var_x > 0.2f64.powi(2) {
                let slope = (sxy / sw - sx / sw * sy / sw) / var_x;
                let at_mid = sy / sw - slope * sx / sw;
                (at_mid - slope * r_mid, slope)
            } else {
                (sy / sw, 0.0)
            };
            let done = (new_a - a).abs() < 1e-7 && (new_b - b).abs() < 1e-8;
            a = new_a;
            b = new_b;
            if done {
                break;
            }
        }
        let used: Vec<f64> = data
            .iter()
            .zip(&weights)
            .filter(|(_, w)| **w > 0.0)
            .map(|(d, _)| d.0)
            .collect();
        let range_min_m = used.iter().copied().fold(f64::INFINITY, f64::min);
        let range_max_m = used.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let mut model = NoiseModel {
            a_m: a,
            b,
            floor_m: floor,
            sigma_1m: 0.0,
            sigma_3m: 0.0,
            beams_used: used.len(),
            range_min_m,
            range_max_m,
        };
        model.sigma_1m = model.sigma_at(1.0);
        model.sigma_3m = model.sigma_at(3.0);
        (model.a_m.is_finite() && model.b.is_finite()).then_some(model)
    }

    /// The model of an averaged scan from every used beam with two or more
    /// frames (its own frames' sample variance).
    pub fn from_averaged(scan: &AveragedScan) -> Option<NoiseModel> {
        NoiseModel::from_averaged_beams(scan, 0..scan.mean_ranges_m.len())
    }

    /// The model from the beams listed only (e.g. the target's beams).
    pub fn from_averaged_beams(
        scan: &AveragedScan,
        beams: impl IntoIterator<Item = usize>,
    ) -> Option<NoiseModel> {
        let samples: Vec<NoiseSample> = beams
            .into_iter()
            .filter_map(|b| {
                let range_m = *scan.mean_ranges_m.get(b)?;
                let variance = *scan.variances_m2.get(b)?;
                let frames = *scan.samples.get(b)?;
                (range_m.is_finite() && variance.is_finite() && frames >= 2).then(|| NoiseSample {
                    range_m,
                    sigma_m: variance.sqrt(),
                    frames,
                })
            })
            .collect();
        NoiseModel::fit(&samples)
    }

    /// One line for reports, e.g. `"12.0 mm at 1 m, 12.4 mm at 3 m (σ = 11.8 mm
    /// + 0.20 mm/m · r, 812 beams, 0.6–9.8 m)"`.
    pub fn summary(&self) -> String {
        format!(
            "{:.1} mm at 1 m, {:.1} mm at 3 m (σ = {:.1} mm {:+.2} mm/m · r, {} beams, {:.1}–{:.1} m)",
            self.sigma_1m * 1e3,
            self.sigma_3m * 1e3,
            self.a_m * 1e3,
            self.b * 1e3,
            self.beams_used,
            self.range_min_m,
            self.range_max_m
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;
    use rand_distr::{Distribution, Normal};

    fn sample(rng: &mut ChaCha8Rng, range_m: f64, sigma_m: f64, frames: u32) -> NoiseSample {
        let normal = Normal::new(0.0, sigma_m).unwrap();
        let values: Vec<f64> = (0..frames).map(|_| range_m + normal.sample(rng)).collect();
        let (_, var) = crate::scan::modes::mean_variance(&values);
        NoiseSample {
            range_m,
            sigma_m: var.sqrt(),
            frames,
        }
    }

    #[test]
    fn sigma_growing_with_range_is_fitted_within_15_percent() {
        for seed in 0..20 {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            // σ = 5 mm + 4 mm per metre, 400 beams from 0.5 to 6 m, 20 frames.
            let truth = |r: f64| 0.005 + 0.004 * r;
            let mut samples: Vec<NoiseSample> = (0..400)
                .map(|k| {
                    let r = 0.5 + 5.5 * k as f64 / 399.0;
                    sample(&mut rng, r, truth(r), 20)
                })
                .collect();
            // A few beams far noisier (edges, grazing) must not drag it.
            for k in 0..20 {
                samples[k * 19].sigma_m *= 6.0;
            }
            let model = NoiseModel::fit(&samples).unwrap();
            for r in [1.0, 3.0, 5.0] {
                let rel = model.sigma_at(r) / truth(r) - 1.0;
                assert!(
                    rel.abs() < 0.15,
                    "seed {seed}, r {r}: {rel:+.3} ({model:?})"
                );
            }
            assert!((model.sigma_1m - model.sigma_at(1.0)).abs() < 1e-15);
            assert!(model.beams_used >= 370, "{}", model.beams_used);
        }
    }

    #[test]
    fn constant_noise_at_one_range_gives_no_slope_and_the_floor_holds() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let samples: Vec<NoiseSample> =
            (0..50).map(|_| sample(&mut rng, 2.0, 0.012, 100)).collect();
        let model = NoiseModel::fit(&samples).unwrap();
        assert_eq!(model.b, 0.0);
        assert!(
            (model.sigma_at(2.0) / 0.012 - 1.0).abs() < 0.05,
            "{model:?}"
        );
        let quiet: Vec<NoiseSample> = (0..10)
            .map(|k| NoiseSample {
                range_m: 1.0 + k as f64,
                sigma_m: 0.0,
                frames: 20,
            })
            .collect();
        let model = NoiseModel::fit(&quiet).unwrap();
        assert_eq!(model.sigma_at(5.0), NOISE_FLOOR_M);
        assert!(NoiseModel::fit(&quiet[..2]).is_none(), "too few beams");
        assert!(model.summary().contains("mm at 1 m"));
    }
}
