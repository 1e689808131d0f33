//! Scans in SI units: frames as a lidar reports them, a static capture of two
//! sensors, and the per-beam average that the fitting starts from.

mod average;
pub mod csv;
mod edges;
pub mod json;
pub mod jsonl;
mod modes;
pub mod noise;
pub mod static_check;

pub use average::{AverageParams, AveragedScan, BeamCounts, BeamStatus, ScanPoint};
pub use noise::NoiseModel;
pub use static_check::{check_static, StaticParams, StaticReport};

use serde::{Deserialize, Serialize};

/// Which lidar of the rig a scan comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SensorRole {
    /// The level lidar that drives 2D SLAM (SICK LMS111 class).
    Positioning,
    /// The pitched lidar that sweeps 3D profiles (Hokuyo URG-04LX class).
    Acquisition,
}

impl SensorRole {
    /// Index of the lidar in `[positioning, acquisition]` arrays.
    pub fn index(self) -> usize {
        match self {
            SensorRole::Positioning => 0,
            SensorRole::Acquisition => 1,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            SensorRole::Positioning => "positioning",
            SensorRole::Acquisition => "acquisition",
        }
    }
}

impl std::fmt::Display for SensorRole {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// One revolution of a 2D lidar, shaped like ROS `sensor_msgs/LaserScan`.
/// Beam `i` points at `angle_min_rad + i * angle_increment_rad`, counter-clockwise.
#[derive(Debug, Clone, PartialEq)]
pub struct ScanFrame {
    pub stamp_s: Option<f64>,
    pub angle_min_rad: f64,
    pub angle_increment_rad: f64,
    pub range_min_m: f64,
    pub range_max_m: f64,
    /// Ranges (m); `f64::NAN` where the file had no return (null, 0, non-finite).
    pub ranges_m: Vec<f64>,
    pub intensities: Option<Vec<f64>>,
    /// Time between neighbouring beams (s), as the driver reported it (ROS
    /// `time_increment`): beam `i` was measured `beam_time_offset_s(i)` after
    /// `stamp_s`. Negative once `normalise` reversed a clockwise driver's
    /// beams. `None` when the source did not say.
    pub time_increment_s: Option<f64>,
}

impl ScanFrame {
    /// Bearing (rad) of beam `i`.
    pub fn bearing_rad(&self, i: usize) -> f64 {
        self.angle_min_rad + i as f64 * self.angle_increment_rad
    }

    /// The range of beam `i` if it is a valid return.
    pub fn valid_range_m(&self, i: usize) -> Option<f64> {
        let r = *self.ranges_m.get(i)?;
        (r.is_finite() && r > 0.0 && r >= self.range_min_m && r <= self.range_max_m).then_some(r)
    }

    /// When beam `i` was measured, after `stamp_s` (s); 0 without a
    /// `time_increment_s`. The stamp is the first beam measured (ROS), which
    /// after `normalise` of a clockwise driver is the last index.
    pub fn beam_time_offset_s(&self, i: usize) -> f64 {
        match self.time_increment_s {
            Some(dt) if dt.is_finite() && dt >= 0.0 => i as f64 * dt,
            Some(dt) if dt.is_finite() => {
                (i as f64 - self.ranges_m.len().saturating_sub(1) as f64) * dt
            }
            _ => 0.0,
        }
    }

    /// Number of valid returns.
    pub fn valid_count(&self) -> usize {
        (0..self.ranges_m.len())
            .filter(|&i| self.valid_range_m(i).is_some())
            .count()
    }

    /// Puts a frame from a clockwise driver (negative `angle_increment`)
    /// into this crate's convention: beams (and intensities) reversed so
    /// that the increment is positive and `angle_min_rad` is the smallest
    /// bearing. Every beam keeps its bearing and range; only its index
    /// changes (`i` becomes `n - 1 - i`). A frame with a positive (or
    /// non-finite, or zero) increment is left as it is, for `Scan::validate`
    /// to judge.
    pub fn normalise(&mut self) {
        let n = self.ranges_m.len();
        if !(self.angle_increment_rad < 0.0) || n == 0 {
            return;
        }
        self.angle_min_rad += (n - 1) as f64 * self.angle_increment_rad;
        self.angle_increment_rad = -self.angle_increment_rad;
        self.ranges_m.reverse();
        if let Some(dt) = &mut self.time_increment_s {
            *dt = -dt.abs();
        }
        if let Some(intensities) = &mut self.intensities {
            intensities.reverse();
        }
    }
}

/// All frames one lidar recorded during a static capture.
#[derive(Debug, Clone, PartialEq)]
pub struct Scan {
    pub sensor: Option<SensorRole>,
    pub model: Option<String>,
    pub frames: Vec<ScanFrame>,
}

impl Scan {
    /// A scan of `role` with no frames yet (for readers that add frames as they come).
    pub fn empty(role: SensorRole) -> Scan {
        Scan {
            sensor: Some(role),
            model: None,
            frames: Vec::new(),
        }
    }

    /// The scan with every frame in this crate's convention (positive
    /// bearing step, beam 0 at the smallest bearing; see
    /// [`ScanFrame::normalise`]). The file readers call it before
    /// validating, so clockwise drivers' scans load like any other.
    pub fn normalised(mut self) -> Scan {
        self.normalise();
        self
    }

    /// In-place form of [`Scan::normalised`].
    pub fn normalise(&mut self) {
        for frame in &mut self.frames {
            frame.normalise();
        }
    }

    /// Time between the first and the last frame stamp (s), when at least
    /// two frames carry a finite stamp.
    pub fn duration_s(&self) -> Option<f64> {
        let stamps: Vec<f64> = self
            .frames
            .iter()
            .filter_map(|f| f.stamp_s)
            .filter(|s| s.is_finite())
            .collect();
        if stamps.len() < 2 {
            return None;
        }
        let lo = stamps.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = stamps.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        Some(hi - lo)
    }

    /// Checks what averaging needs: at least one frame, every frame with the
    /// same beams (count, first angle, increment) and at least one valid return.
    pub fn validate(&self) -> crate::Result<()> {
        let first = self
            .frames
            .first()
            .ok_or_else(|| crate::Error::InvalidInput("scan has no frames".into()))?;
        if first.ranges_m.is_empty() {
            return Err(crate::Error::InvalidInput("frame 0 has no ranges".into()));
        }
        if !(first.angle_increment_rad.is_finite() && first.angle_increment_rad > 0.0) {
            // Readers normalise clockwise scans first, so only a zero or
            // non-finite step (or an un-normalised scan) gets here.
            return Err(crate::Error::InvalidInput(format!(
                "frame 0: angle_increment must be non-zero and finite (positive once normalised), got {}",
                first.angle_increment_rad
            )));
        }
        for (k, frame) in self.frames.iter().enumerate() {
            if frame.ranges_m.len() != first.ranges_m.len() {
                return Err(crate::Error::InvalidInput(format!(
                    "frame {k} has {} ranges, frame 0 has {} (all frames of a static capture must have the same beams)",
                    frame.ranges_m.len(),
                    first.ranges_m.len()
                )));
            }
            if (frame.angle_min_rad - first.angle_min_rad).abs() > 1e-9
                || (frame.angle_increment_rad - first.angle_increment_rad).abs() > 1e-12
            {
                return Err(crate::Error::InvalidInput(format!(
                    "frame {k} has other beam angles than frame 0"
                )));
            }
            if let Some(intensities) = &frame.intensities {
                if intensities.len() != frame.ranges_m.len() {
                    return Err(crate::Error::InvalidInput(format!(
                        "frame {k} has {} intensities for {} ranges",
                        intensities.len(),
                        frame.ranges_m.len()
                    )));
                }
            }
        }
        if self.frames.iter().all(|f| f.valid_count() == 0) {
            return Err(crate::Error::InvalidInput(
                "scan has no valid returns (every range is null, 0, non-finite or outside [range_min, range_max])".into(),
            ));
        }
        Ok(())
    }
}

/// One placement of the target: both lidars' static scans.
#[derive(Debug, Clone, PartialEq)]
pub struct Capture {
    pub positioning: Scan,
    pub acquisition: Scan,
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frame(angle_min_rad: f64, angle_increment_rad: f64, ranges: Vec<f64>) -> ScanFrame {
        ScanFrame {
            stamp_s: Some(0.0),
            angle_min_rad,
            angle_increment_rad,
            range_min_m: 0.0,
            range_max_m: f64::INFINITY,
            intensities: Some(ranges.iter().map(|r| r * 100.0).collect()),
            ranges_m: ranges,
            time_increment_s: None,
        }
    }

    #[test]
    fn a_clockwise_frame_is_reversed_keeping_each_beams_bearing() {
        let cw = frame(0.2, -0.1, vec![2.0, 2.1, f64::NAN, 2.3]);
        let mut ccw = cw.clone();
        ccw.normalise();
        assert!((ccw.angle_min_rad - -0.1).abs() < 1e-15);
        assert_eq!(ccw.angle_increment_rad, 0.1);
        for i in 0..4 {
            let j = 3 - i;
            assert!((ccw.bearing_rad(j) - cw.bearing_rad(i)).abs() < 1e-15);
            assert_eq!(ccw.valid_range_m(j), cw.valid_range_m(i));
            let (a, b) = (
                &ccw.intensities.as_ref().unwrap()[j],
                &cw.intensities.as_ref().unwrap()[i],
            );
            assert!(a == b || (a.is_nan() && b.is_nan()));
        }
        let again = ccw.clone();
        ccw.normalise();
        assert_eq!(ccw.ranges_m.len(), again.ranges_m.len());
        assert_eq!(ccw.angle_min_rad, again.angle_min_rad, "idempotent");
        let scan = Scan {
            sensor: None,
            model: None,
            frames: vec![cw.clone(), cw],
        }
        .normalised();
        assert!(scan.validate().is_ok());
        assert!(scan.frames.iter().all(|f| f.angle_increment_rad > 0.0));
    }

    #[test]
    fn each_beam_keeps_its_measurement_time_through_normalising() {
        let mut cw = frame(0.2, -0.1, vec![2.0, 2.1, 2.2, 2.3]);
        cw.time_increment_s = Some(0.001);
        let before: Vec<f64> = (0..4).map(|i| cw.beam_time_offset_s(i)).collect();
        assert_eq!(before, vec![0.0, 0.001, 0.002, 0.003]);
        let mut ccw = cw.clone();
        ccw.normalise();
        for (i, t) in before.iter().enumerate() {
            // Beam i of the clockwise frame is beam 3 - i now, measured at the same time.
            assert!((ccw.beam_time_offset_s(3 - i) - t).abs() < 1e-15);
        }
        assert_eq!(frame(0.0, 0.1, vec![1.0; 3]).beam_time_offset_s(2), 0.0);
    }

    #[test]
    fn a_zero_step_is_still_refused() {
        let scan = Scan {
            sensor: None,
            model: None,
            frames: vec![frame(0.0, 0.0, vec![1.0])],
        }
        .normalised();
        let err = scan.validate().unwrap_err().to_string();
        assert!(err.contains("angle_increment must be non-zero"), "{err}");
    }

    #[test]
    fn duration_spans_the_stamps() {
        let mut frames = vec![frame(0.0, 0.1, vec![1.0]); 3];
        frames[1].stamp_s = Some(0.5);
        frames[2].stamp_s = Some(0.25);
        let scan = Scan {
            sensor: None,
            model: None,
            frames,
        };
        assert_eq!(scan.duration_s(), Some(0.5));
    }
}
