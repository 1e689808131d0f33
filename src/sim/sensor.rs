//! Sensor models: beam layout, range limits, range noise and beam footprint
//! of the two lidars.

use rand::RngExt;
use rand_distr::StandardNormal;

use super::realism::MixedPixel;

/// Range quantisation of both simulated sensors (m): they report whole
/// millimetres (`round_to_resolution`).
pub const RANGE_RESOLUTION_M: f64 = 0.001;

/// Largest beam divergence a sensor model may have (rad, about 5.7°).
pub const MAX_BEAM_DIVERGENCE_RAD: f64 = 0.1;

/// A 2D lidar as the simulator sees it: where its beams point, which ranges
/// it reports, and how noisy they are.
#[derive(Debug, Clone, PartialEq)]
pub struct SensorModel {
    /// Model name written into the scan files (`"model"`).
    pub model: String,
    /// Bearing of beam 0 (rad, counter-clockwise about the sensor's z).
    pub angle_min_rad: f64,
    /// Bearing step between neighbouring beams (rad).
    pub angle_increment_rad: f64,
    /// Number of beams per frame.
    pub n_beams: usize,
    /// Shortest range the sensor reports (m); nearer hits are no return.
    pub range_min_m: f64,
    /// Longest range the sensor reports (m); farther hits are no return.
    pub range_max_m: f64,
    /// Standard deviation of the Gaussian range noise along the beam (m).
    pub sigma_m: f64,
    /// Time between frames (s), for the frame stamps.
    pub frame_period_s: f64,
    /// Full divergence of the beam (rad): the cone's full angle at the
    /// 1/e² intensity edge. Used only with `Realism::footprint`; a thin ray otherwise.
    pub beam_divergence_rad: f64,
    /// What the lidar returns when its footprint covers several surfaces
    /// (with `Realism::footprint`).
    pub mixed_pixel: MixedPixel,
}

impl SensorModel {
    /// SICK LMS111: 270° in 0.5° steps (541 beams), 0.5–20 m, σ = 12 mm, 50 Hz.
    /// Beam divergence 15 mrad (0.86°): the LMS1xx operating instructions
    /// (SICK 8012471, §3.6.2) give the spot diameter as the distance times
    /// 0.015 rad plus 8 mm; the 8 mm exit diameter is not modelled (the cone
    /// starts at the optical centre). A pulsed time-of-flight lidar: mixed
    /// pixels flip (`MixedPixel::Flip`).
    pub fn lms111() -> Self {
        let step = 0.5_f64.to_radians();
        SensorModel {
            model: "SICK LMS111".into(),
            angle_min_rad: -0.75 * std::f64::consts::PI,
            angle_increment_rad: step,
            n_beams: 541,
            range_min_m: 0.5,
            range_max_m: 20.0,
            sigma_m: 0.012,
            frame_period_s: 0.02,
            beam_divergence_rad: 0.015,
            mixed_pixel: MixedPixel::Flip,
        }
    }

    /// Hokuyo URG-04LX-UG01: steps 44..=725 of 1024 per turn, step 384 straight
    /// ahead (682 beams, about 240°), 0.02–5.6 m, σ = 10 mm, 10 Hz.
    /// Beam divergence 10 mrad (0.57°): Hokuyo's specification gives a beam
    /// diameter under 20 mm at 2 m and at most 40 mm at 4 m. An
    /// amplitude-modulated phase-shift lidar: mixed pixels average
    /// (`MixedPixel::Average`).
    pub fn urg04lx_ug01() -> Self {
        let step = 2.0 * std::f64::consts::PI / 1024.0;
        SensorModel {
            model: "Hokuyo URG-04LX-UG01".into(),
            angle_min_rad: (44.0 - 384.0) * step,
            angle_increment_rad: step,
            n_beams: 725 - 44 + 1,
            range_min_m: 0.02,
            range_max_m: 5.6,
            sigma_m: 0.010,
            frame_period_s: 0.1,
            beam_divergence_rad: 0.010,
            mixed_pixel: MixedPixel::Average,
        }
    }

    /// Bearing of beam `i` (rad), computed as `ScanFrame::bearing_rad` does.
    pub fn bearing_rad(&self, i: usize) -> f64 {
        self.angle_min_rad + i as f64 * self.angle_increment_rad
    }

    /// Whether a range lies within the reported limits.
    pub fn in_limits(&self, range_m: f64) -> bool {
        range_m.is_finite() && range_m >= self.range_min_m && range_m <= self.range_max_m
    }

    /// Checks that the model can describe a scan.
    pub fn validate(&self) -> crate::Result<()> {
        let ok = self.n_beams > 0
            && self.angle_min_rad.is_finite()
            && self.angle_increment_rad.is_finite()
            && self.angle_increment_rad > 0.0
            && self.range_min_m.is_finite()
            && self.range_min_m >= 0.0
            && self.range_max_m > self.range_min_m
            && self.sigma_m.is_finite()
            && self.sigma_m >= 0.0
            && self.frame_period_s.is_finite()
            && self.frame_period_s >= 0.0
            && self.beam_divergence_rad.is_finite()
            && (0.0..=MAX_BEAM_DIVERGENCE_RAD).contains(&self.beam_divergence_rad);
        if ok {
            Ok(())
        } else {
            Err(crate::Error::InvalidInput(format!(
                "sensor model {:?} is not usable (needs beams, a positive angle step, \
                 0 <= range_min < range_max, sigma >= 0, beam divergence within 0..0.1 rad)",
                self.model
            )))
        }
    }

    /// One frame's reported ranges from the exact ones: exact ranges outside
    /// the limits (or NaN) stay no return; with `noise`, Gaussian noise of
    /// `sigma_m` is added along the beam, the result rounded to 1 mm, and a
    /// noisy range that leaves the limits becomes no return for that frame.
    pub fn measure<R: rand::Rng + ?Sized>(
        &self,
        exact_m: &[f64],
        noise: bool,
        rng: &mut R,
    ) -> Vec<f64> {
        exact_m
            .iter()
            .map(|&r| {
                if !self.in_limits(r) {
                    return f64::NAN;
                }
                if !noise {
                    return r;
                }
                let e: f64 = rng.sample(StandardNormal);
                let noisy = round_to_resolution(r + self.sigma_m * e);
                if self.in_limits(noisy) {
                    noisy
                } else {
                    f64::NAN
                }
            })
            .collect()
    }
}

/// Rounds a range to the sensors' 1 mm resolution. The result is the double
/// nearest to a whole number of millimetres, so it prints as e.g. `2.808`
/// and parses back to the same value.
pub fn round_to_resolution(range_m: f64) -> f64 {
    (range_m * 1000.0).round() / 1000.0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn beam_layouts_match_the_data_sheets() {
        let lms = SensorModel::lms111();
        assert_eq!(lms.n_beams, 541);
        assert!((lms.bearing_rad(540) - 0.75 * std::f64::consts::PI).abs() < 1e-12);
        assert!(lms.bearing_rad(270).abs() < 1e-12);
        let urg = SensorModel::urg04lx_ug01();
        assert_eq!(urg.n_beams, 682);
        // Step 384 is straight ahead.
        assert!(urg.bearing_rad(384 - 44).abs() < 1e-12);
        let span = urg.bearing_rad(681) - urg.bearing_rad(0);
        assert!((span.to_degrees() - 681.0 * 360.0 / 1024.0).abs() < 1e-9);
    }

    #[test]
    fn exact_mode_keeps_ranges_and_drops_out_of_limits() {
        let lms = SensorModel::lms111();
        let mut rng = <rand_chacha::ChaCha8Rng as rand::SeedableRng>::seed_from_u64(0);
        let out = lms.measure(&[0.4, 1.234_567_89, 25.0, f64::NAN], false, &mut rng);
        assert!(out[0].is_nan());
        assert_eq!(out[1], 1.234_567_89);
        assert!(out[2].is_nan());
        assert!(out[3].is_nan());
        let noisy = lms.measure(&[1.234_567_89], true, &mut rng);
        let text = format!("{}", noisy[0]);
        assert!(text.len() <= 6, "{text}");
        assert_eq!(text.parse::<f64>().unwrap(), noisy[0]);
        assert_eq!(round_to_resolution(2.8080000000000003).to_string(), "2.808");
    }
}
