//! Per-beam averaging of a static capture.
//!
//! Range noise runs along the beam, so pooling the raw points of all frames
//! into one line fit is biased (the bias does not shrink with more frames).
//! Averaging each beam's range over the frames first, then fitting, is not.

use nalgebra::Point2;

use super::Scan;

/// One averaged beam with a valid mean range, in the sensor's own frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ScanPoint {
    /// Beam index in the scan.
    pub beam: usize,
    pub bearing_rad: f64,
    pub range_m: f64,
    /// `(r cos φ, r sin φ)` in the sensor frame (m).
    pub xy: Point2<f64>,
    /// How many frames contributed to the mean.
    pub samples: u32,
}

/// The mean range of every beam over the frames of a static capture.
#[derive(Debug, Clone, PartialEq)]
pub struct AveragedScan {
    pub angle_min_rad: f64,
    pub angle_increment_rad: f64,
    /// Mean range per beam (m), `NAN` where the beam has no usable return.
    pub mean_ranges_m: Vec<f64>,
    /// Frames that contributed to each beam's mean.
    pub samples: Vec<u32>,
    /// Sample variance (m²) of the contributing ranges, `NAN` below two samples.
    pub variances_m2: Vec<f64>,
    pub n_frames: usize,
}

impl AveragedScan {
    /// Averages a validated scan. A beam is used when it returned in at
    /// least half of the frames; returns far from the beam's median (a
    /// beam grazing an edge flips between surfaces) are left out of its mean.
    pub fn from_scan(scan: &Scan) -> AveragedScan {
        let Some(first) = scan.frames.first() else {
            return AveragedScan {
                angle_min_rad: 0.0,
                angle_increment_rad: 0.0,
                mean_ranges_m: Vec::new(),
                samples: Vec::new(),
                variances_m2: Vec::new(),
                n_frames: 0,
            };
        };
        let n_beams = first.ranges_m.len();
        let n_frames = scan.frames.len();
        let needed = n_frames.div_ceil(2).max(1);
        let mut mean_ranges_m = vec![f64::NAN; n_beams];
        let mut samples = vec![0u32; n_beams];
        let mut variances_m2 = vec![f64::NAN; n_beams];
        let mut values: Vec<f64> = Vec::with_capacity(n_frames);
        for beam in 0..n_beams {
            values.clear();
            values.extend(scan.frames.iter().filter_map(|f| f.valid_range_m(beam)));
            if values.len() < needed {
                continue;
            }
            if let Some((mean, count, variance)) = robust_mean(&mut values) {
                if count >= needed {
                    mean_ranges_m[beam] = mean;
                    samples[beam] = count as u32;
                    variances_m2[beam] = variance;
                }
            }
        }
        AveragedScan {
            angle_min_rad: first.angle_min_rad,
            angle_increment_rad: first.angle_increment_rad,
            mean_ranges_m,
            samples,
            variances_m2,
            n_frames,
        }
    }

    /// The range noise of one frame (m), estimated from the spread of the
    /// beams listed (robust: from the median per-beam sample variance), or
    /// `None` with fewer than two frames.
    pub fn range_sigma_m(&self, beams: impl IntoIterator<Item = usize>) -> Option<f64> {
        let mut variances: Vec<(f64, u32)> = beams
            .into_iter()
            .filter_map(|b| Some((*self.variances_m2.get(b)?, *self.samples.get(b)?)))
            .filter(|(v, n)| v.is_finite() && *n >= 2)
            .collect();
        if variances.is_empty() {
            return None;
        }
        variances.sort_unstable_by(|a, b| a.0.total_cmp(&b.0));
        let (median, n) = variances[variances.len() / 2];
        // Median of a chi-square with k degrees of freedom ≈ k (1 − 2/(9k))³.
        let k = f64::from(n - 1);
        let factor = (1.0 - 2.0 / (9.0 * k)).powi(3);
        Some((median / factor).sqrt())
    }

    pub fn bearing_rad(&self, beam: usize) -> f64 {
        self.angle_min_rad + beam as f64 * self.angle_increment_rad
    }

    /// The valid averaged beams as points, in beam order.
    pub fn points(&self) -> Vec<ScanPoint> {
        self.mean_ranges_m
            .iter()
            .enumerate()
            .filter(|(_, r)| r.is_finite())
            .map(|(beam, &range_m)| {
                let bearing_rad = self.bearing_rad(beam);
                ScanPoint {
                    beam,
                    bearing_rad,
                    range_m,
                    xy: Point2::new(range_m * bearing_rad.cos(), range_m * bearing_rad.sin()),
                    samples: self.samples[beam],
                }
            })
            .collect()
    }
}

/// Mean, count and sample variance of the values within a gate around
/// their median; `None` if empty.
fn robust_mean(values: &mut [f64]) -> Option<(f64, usize, f64)> {
    if values.is_empty() {
        return None;
    }
    let variance = |vals: &mut dyn Iterator<Item = f64>, mean: f64, n: usize| {
        if n < 2 {
            f64::NAN
        } else {
            vals.map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1) as f64
        }
    };
    if values.len() <= 2 {
        let mean = values.iter().sum::<f64>() / values.len() as f64;
        let var = variance(&mut values.iter().copied(), mean, values.len());
        return Some((mean, values.len(), var));
    }
    values.sort_unstable_by(f64::total_cmp);
    let median = values[values.len() / 2];
    let mut deviations: Vec<f64> = values.iter().map(|v| (v - median).abs()).collect();
    deviations.sort_unstable_by(f64::total_cmp);
    let mad = deviations[deviations.len() / 2];
    // Generous: Gaussian noise is essentially never cut, a second surface is.
    let gate = (6.0 * 1.4826 * mad).max(0.05 + 0.05 * median);
    let (sum, count) = values
        .iter()
        .filter(|v| (**v - median).abs() <= gate)
        .fold((0.0, 0usize), |(s, c), v| (s + v, c + 1));
    if count == 0 {
        return None;
    }
    let mean = sum / count as f64;
    let var = variance(
        &mut values
            .iter()
            .copied()
            .filter(|v| (*v - median).abs() <= gate),
        mean,
        count,
    );
    Some((mean, count, var))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scan::ScanFrame;

    fn frame(ranges: Vec<f64>) -> ScanFrame {
        ScanFrame {
            stamp_s: None,
            angle_min_rad: -0.1,
            angle_increment_rad: 0.1,
            range_min_m: 0.1,
            range_max_m: 10.0,
            ranges_m: ranges,
            intensities: None,
        }
    }

    #[test]
    fn averages_each_beam_ignoring_no_returns() {
        let scan = Scan {
            sensor: None,
            model: None,
            frames: vec![
                frame(vec![1.0, f64::NAN, 3.0]),
                frame(vec![1.2, 0.0, 3.2]),
                frame(vec![1.1, 2.0, f64::NAN]),
            ],
        };
        let avg = AveragedScan::from_scan(&scan);
        assert!((avg.mean_ranges_m[0] - 1.1).abs() < 1e-12);
        // beam 1 returned in 1 of 3 frames: fewer than half, unused
        assert!(avg.mean_ranges_m[1].is_nan());
        assert!((avg.mean_ranges_m[2] - 3.1).abs() < 1e-12);
        let pts = avg.points();
        assert_eq!(pts.len(), 2);
        assert_eq!(pts[1].beam, 2);
        assert!((pts[1].bearing_rad - 0.1).abs() < 1e-12);
    }

    #[test]
    fn a_second_surface_is_left_out_of_the_mean() {
        let mut frames: Vec<_> = (0..9).map(|_| frame(vec![2.0])).collect();
        frames.push(frame(vec![6.0]));
        let scan = Scan {
            sensor: None,
            model: None,
            frames,
        };
        let avg = AveragedScan::from_scan(&scan);
        assert!((avg.mean_ranges_m[0] - 2.0).abs() < 1e-12);
        assert_eq!(avg.samples[0], 9);
    }
}
