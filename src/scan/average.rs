//! Per-beam averaging of a static capture.
//!
//! Range noise runs along the beam, so pooling the raw points of all frames
//! into one line fit is biased (the bias does not shrink with more frames).
//! Averaging each beam's range over the frames first, then fitting, is not.
//!
//! What real scans add, and what is done about it:
//! - a beam grazing an edge flips between two surfaces from frame to frame:
//!   its returns are clustered ([`super::modes`]); the dominant surface is
//!   kept only when it holds a clear majority, otherwise the beam is dropped
//!   (its mean would be a phantom between the surfaces);
//! - a phase-shift lidar returns one consistent range between two surfaces
//!   (a mixed pixel), and any beam whose footprint straddles an edge is
//!   biased: beams strictly between their neighbours across two jumps, and
//!   the far side of a range jump within the beam footprint, are dropped
//!   ([`super::edges`]).
//!
//! Every beam's [`BeamStatus`] says which of these happened; dropped beams
//! have a `NAN` mean and no samples and never reach [`AveragedScan::points`].

use nalgebra::Point2;

use super::noise::{NoiseModel, NoiseSample};
use super::{edges, modes, Scan};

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

/// What the averaging made of one beam.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum BeamStatus {
    /// One surface, returns in at least half of the frames: used.
    Ok,
    /// Returned in fewer than half of the frames: not used.
    NoReturn,
    /// Returns on two or more surfaces, none with a clear majority: not used.
    BimodalDropped,
    /// Returns on two or more surfaces, the dominant one with a clear
    /// majority: its returns alone are averaged, used.
    BimodalMajority,
    /// A range strictly between both neighbours' with a jump on each side
    /// (a mixed pixel between two surfaces): not used.
    MixedPixel,
    /// On the far side of a range jump, within a beam footprint of the edge
    /// (part of its footprint is on the nearer surface): not used.
    EdgeFootprint,
}

impl BeamStatus {
    /// Whether the beam is in [`AveragedScan::points`].
    pub fn is_used(self) -> bool {
        matches!(self, BeamStatus::Ok | BeamStatus::BimodalMajority)
    }

    pub fn name(self) -> &'static str {
        match self {
            BeamStatus::Ok => "ok",
            BeamStatus::NoReturn => "no return",
            BeamStatus::BimodalDropped => "bimodal (dropped)",
            BeamStatus::BimodalMajority => "bimodal (majority kept)",
            BeamStatus::MixedPixel => "mixed pixel",
            BeamStatus::EdgeFootprint => "edge footprint",
        }
    }
}

/// How many beams of a scan ended in each [`BeamStatus`].
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct BeamCounts {
    pub ok: usize,
    pub no_return: usize,
    pub bimodal_dropped: usize,
    pub bimodal_majority: usize,
    pub mixed_pixel: usize,
    pub edge_footprint: usize,
}

impl BeamCounts {
    pub fn of(status: &[BeamStatus]) -> BeamCounts {
        let mut c = BeamCounts::default();
        for s in status {
            match s {
                BeamStatus::Ok => c.ok += 1,
                BeamStatus::NoReturn => c.no_return += 1,
                BeamStatus::BimodalDropped => c.bimodal_dropped += 1,
                BeamStatus::BimodalMajority => c.bimodal_majority += 1,
                BeamStatus::MixedPixel => c.mixed_pixel += 1,
                BeamStatus::EdgeFootprint => c.edge_footprint += 1,
            }
        }
        c
    }

    /// Beams that returned but were dropped (bimodal, mixed pixel, edge footprint).
    pub fn dropped(&self) -> usize {
        self.bimodal_dropped + self.mixed_pixel + self.edge_footprint
    }

    /// One line for reports, e.g. `"11 beams dropped (3 bimodal, 2 mixed
    /// pixels, 6 in edge footprints); 1 bimodal beam kept its majority"`, or
    /// `None` when every beam that returned is used as it was.
    pub fn summary(&self) -> Option<String> {
        let mut parts = Vec::new();
        for (n, one, many) in [
            (self.bimodal_dropped, "bimodal", "bimodal"),
            (self.mixed_pixel, "mixed pixel", "mixed pixels"),
            (
                self.edge_footprint,
                "in an edge footprint",
                "in edge footprints",
            ),
        ] {
            if n > 0 {
                parts.push(format!("{n} {}", if n == 1 { one } else { many }));
            }
        }
        let total = self.dropped();
        let mut line = if total > 0 {
            format!(
                "{total} beam{} dropped ({})",
                plural(total),
                parts.join(", ")
            )
        } else {
            String::new()
        };
        if self.bimodal_majority > 0 {
            if !line.is_empty() {
                line.push_str("; ");
            }
            let n = self.bimodal_majority;
            line.push_str(&format!(
                "{n} bimodal beam{} kept {} majority",
                plural(n),
                if n == 1 { "its" } else { "their" }
            ));
        }
        (!line.is_empty()).then_some(line)
    }
}

fn plural(n: usize) -> &'static str {
    if n == 1 {
        ""
    } else {
        "s"
    }
}

/// Settings of the averaging. `Default` is what every caller of
/// [`AveragedScan::from_scan`] gets.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AverageParams {
    /// Full divergence of a beam (rad): its footprint covers
    /// `ceil(divergence / bearing step)` neighbouring beams. Default 0.75°.
    pub beam_divergence_rad: f64,
    /// Two returns of a beam lie on different surfaces when sorted
    /// neighbours are more than this many per-frame sigmas apart (default 5) ...
    pub bimodal_gap_sigmas: f64,
    /// ... and more than this (m, default 0.03).
    pub bimodal_min_gap_m: f64,
    /// The dominant surface of a bimodal beam is kept when it holds at
    /// least this share of the beam's returns (default 0.75) and at least
    /// half of the frames.
    pub majority_fraction: f64,
    /// Neighbouring ranges differing more than a plane at this incidence
    /// would give (`r·Δβ·tan θ`, rad, default 80°) are a range jump ...
    pub jump_incidence_rad: f64,
    /// ... if the difference is also at least this (m, default 0.05) ...
    pub jump_min_m: f64,
    /// ... and this many sigmas of the difference of the two averaged
    /// ranges (default 5).
    pub jump_noise_sigmas: f64,
    /// Per-frame range sigma (m) assumed where the scan cannot tell (one
    /// frame, or too few beams to fit a noise model). Default 0.015.
    pub fallback_sigma_m: f64,
    /// Drop mixed pixels and edge footprints (default true).
    pub edge_filter: bool,
    /// Weight (in frames) of the scan's noise model against a beam's own
    /// frames in [`AveragedScan::beam_sigma_m`] (default 8).
    pub noise_prior_frames: f64,
}

impl Default for AverageParams {
    fn default() -> Self {
        AverageParams {
            beam_divergence_rad: 0.75f64.to_radians(),
            bimodal_gap_sigmas: 5.0,
            bimodal_min_gap_m: 0.03,
            majority_fraction: 0.75,
            jump_incidence_rad: 80f64.to_radians(),
            jump_min_m: 0.05,
            jump_noise_sigmas: 5.0,
            fallback_sigma_m: 0.015,
            edge_filter: true,
            noise_prior_frames: 8.0,
        }
    }
}

impl AverageParams {
    /// Beams covered by one footprint at this bearing step (≥ 1).
    pub fn footprint_beams(&self, step_rad: f64) -> usize {
        let beams = (self.beam_divergence_rad / step_rad.abs()).ceil();
        if beams.is_finite() && beams >= 1.0 {
            (beams as usize).min(64)
        } else {
            1
        }
    }
}

/// The mean range of every beam over the frames of a static capture.
#[derive(Debug, Clone, PartialEq)]
pub struct AveragedScan {
    pub angle_min_rad: f64,
    pub angle_increment_rad: f64,
    /// Mean range per beam (m), `NAN` where the beam is not used.
    pub mean_ranges_m: Vec<f64>,
    /// Frames that contributed to each beam's mean (0 where not used).
    pub samples: Vec<u32>,
    /// Sample variance (m²) of the contributing ranges, `NAN` below two samples.
    pub variances_m2: Vec<f64>,
    pub n_frames: usize,
    /// What became of each beam.
    pub status: Vec<BeamStatus>,
    /// How many beams ended in each status.
    pub counts: BeamCounts,
    /// The lidar's per-frame noise against range, fitted on the used beams'
    /// own spreads (`None` with fewer than two frames).
    pub noise: Option<NoiseModel>,
    /// The settings it was made with.
    pub params: AverageParams,
}

impl AveragedScan {
    /// Averages a validated scan with the default settings.
    pub fn from_scan(scan: &Scan) -> AveragedScan {
        AveragedScan::from_scan_with(scan, &AverageParams::default())
    }

    /// Averages a validated scan. A beam is used when it returned in at
    /// least half of the frames on one surface (or on a dominant one, see
    /// [`BeamStatus`]) and is not a mixed pixel or in an edge footprint.
    pub fn from_scan_with(scan: &Scan, params: &AverageParams) -> AveragedScan {
        let Some(first) = scan.frames.first() else {
            return AveragedScan {
                angle_min_rad: 0.0,
                angle_increment_rad: 0.0,
                mean_ranges_m: Vec::new(),
                samples: Vec::new(),
                variances_m2: Vec::new(),
                n_frames: 0,
                status: Vec::new(),
                counts: BeamCounts::default(),
                noise: None,
                params: *params,
            };
        };
        let n_beams = first.ranges_m.len();
        let n_frames = scan.frames.len();
        let needed = n_frames.div_ceil(2).max(1);
        // Every beam's valid returns, gathered once (frame by frame, the
        // order they lie in memory): beam b's are all[start[b]..start[b + 1]].
        let mut counts = vec![0usize; n_beams + 1];
        for f in &scan.frames {
            for beam in 0..n_beams {
                counts[beam + 1] += usize::from(f.valid_range_m(beam).is_some());
            }
        }
        let mut start = counts;
        for beam in 0..n_beams {
            start[beam + 1] += start[beam];
        }
        let mut all = vec![0.0; start[n_beams]];
        let mut fill = start.clone();
        for f in &scan.frames {
            for beam in 0..n_beams {
                if let Some(r) = f.valid_range_m(beam) {
                    all[fill[beam]] = r;
                    fill[beam] += 1;
                }
            }
        }
        // First pass: the scan's own noise against range, from every beam's
        // spread (beams with a second surface are outliers of the robust
        // fit), as the prior of the surface clustering.
        let mut spreads = Vec::new();
        if n_frames >= 2 {
            for beam in 0..n_beams {
                let values = &all[start[beam]..start[beam + 1]];
                if values.len() < needed {
                    continue;
                }
                if let Some((range_m, sigma_m)) = modes::spread(values) {
                    spreads.push(NoiseSample {
                        range_m,
                        sigma_m,
                        frames: values.len() as u32,
                    });
                }
            }
        }
        let prior = NoiseModel::fit(&spreads);
        // Too few beams to fit (tiny scans): the median robust spread of
        // the beams there are, at least the fallback.
        let fallback = if prior.is_some() || n_frames < 2 {
            params.fallback_sigma_m
        } else {
            let mut robust: Vec<f64> = (0..n_beams)
                .filter(|&b| start[b + 1] - start[b] >= needed)
                .filter_map(|b| modes::robust_spread(&mut all[start[b]..start[b + 1]].to_vec()))
                .collect();
            if robust.is_empty() {
                params.fallback_sigma_m
            } else {
                let mid = robust.len() / 2;
                let (_, m, _) = robust.select_nth_unstable_by(mid, f64::total_cmp);
                m.max(params.fallback_sigma_m)
            }
        };
        let prior_sigma = |r: f64| prior.map_or(fallback, |m| m.sigma_at(r));
        let mut mean_ranges_m = vec![f64::NAN; n_beams];
        let mut samples = vec![0u32; n_beams];
        let mut variances_m2 = vec![f64::NAN; n_beams];
        let mut status = vec![BeamStatus::NoReturn; n_beams];
        for beam in 0..n_beams {
            let values = &mut all[start[beam]..start[beam + 1]];
            if values.is_empty() {
                continue;
            }
            let mid = values.iter().sum::<f64>() / values.len() as f64;
            let m = modes::beam_mean(values, needed, prior_sigma(mid), params);
            status[beam] = m.status;
            if m.status.is_used() {
                mean_ranges_m[beam] = m.mean_m;
                samples[beam] = m.count as u32;
                variances_m2[beam] = m.variance_m2;
            }
        }
        if params.edge_filter && n_beams >= 2 {
            let mean_sigma = |beam: usize| {
                let r = mean_ranges_m[beam];
                let per_frame = if n_frames >= 2 {
                    prior_sigma(r)
                } else {
                    params.fallback_sigma_m
                };
                per_frame / f64::from(samples[beam].max(1)).sqrt()
            };
            let dropped = edges::edge_beams(
                &mean_ranges_m,
                first.angle_increment_rad,
                mean_sigma,
                params,
            );
            for (beam, why) in dropped {
                status[beam] = why;
                mean_ranges_m[beam] = f64::NAN;
                samples[beam] = 0;
                variances_m2[beam] = f64::NAN;
            }
        }
        let mut averaged = AveragedScan {
            angle_min_rad: first.angle_min_rad,
            angle_increment_rad: first.angle_increment_rad,
            mean_ranges_m,
            samples,
            variances_m2,
            n_frames,
            counts: BeamCounts::of(&status),
            status,
            noise: None,
            params: *params,
        };
        averaged.noise = NoiseModel::from_averaged(&averaged);
        averaged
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

    /// The per-frame range sigma of one beam (m), for weighting: its own
    /// frames' sample variance `s²` (with `n − 1` degrees of freedom)
    /// shrunk toward the scan's noise model `σ_m(r)²` worth
    /// `params.noise_prior_frames` frames, `σ² = (ν0 σ_m² + (n−1) s²) / (ν0 + n − 1)`,
    /// then at least `floor_m`. So a beam with few frames is not trusted on
    /// its own luck, and one with many frames speaks for itself. Either part
    /// alone when the other is missing; `None` for an unused beam (or one
    /// frame and no model). The sigma of the beam's *mean* is this over
    /// `√samples` ([`AveragedScan::mean_sigma_m`]).
    pub fn beam_sigma_m(&self, beam: usize, floor_m: f64) -> Option<f64> {
        let r = *self.mean_ranges_m.get(beam)?;
        if !r.is_finite() {
            return None;
        }
        let n = f64::from(*self.samples.get(beam)?);
        let own = self
            .variances_m2
            .get(beam)
            .copied()
            .filter(|v| v.is_finite() && n >= 2.0);
        let model = self.noise.map(|m| m.sigma_at(r).powi(2));
        let nu0 = self.params.noise_prior_frames.max(0.0);
        let variance = match (own, model) {
            (Some(s2), Some(m2)) => (nu0 * m2 + (n - 1.0) * s2) / (nu0 + n - 1.0),
            (Some(s2), None) => s2,
            (None, Some(m2)) => m2,
            (None, None) => return None,
        };
        Some(variance.sqrt().max(floor_m))
    }

    /// Sigma of one beam's mean range (m): [`AveragedScan::beam_sigma_m`] over `√samples`.
    pub fn mean_sigma_m(&self, beam: usize, floor_m: f64) -> Option<f64> {
        let n = f64::from(*self.samples.get(beam)?).max(1.0);
        Some(self.beam_sigma_m(beam, floor_m)? / n.sqrt())
    }

    pub fn bearing_rad(&self, beam: usize) -> f64 {
        self.angle_min_rad + beam as f64 * self.angle_increment_rad
    }

    /// Beams one footprint covers in this scan, `ceil(divergence / step)`
    /// (≥ 1): what the edge filter drops on the far side of a jump. Half of
    /// it, rounded up, is how many beams at a face's end a concave crease
    /// (where no range jump shows) mixes with the neighbouring face.
    pub fn footprint_beams(&self) -> usize {
        self.params.footprint_beams(self.angle_increment_rad)
    }

    /// The used averaged beams as points, in beam order.
    pub fn points(&self) -> Vec<ScanPoint> {
        self.mean_ranges_m
            .iter()
            .enumerate()
            .filter(|&(beam, r)| r.is_finite() && self.status[beam].is_used())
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

#[cfg(test)]
#[path = "average_tests.rs"]
mod tests;
