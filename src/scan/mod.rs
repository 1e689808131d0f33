//! Scans in SI units: frames as a lidar reports them, a static capture of two
//! sensors, and the per-beam average that the fitting starts from.

mod average;
pub mod csv;
pub mod json;

pub use average::{AveragedScan, ScanPoint};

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

    /// Number of valid returns.
    pub fn valid_count(&self) -> usize {
        (0..self.ranges_m.len())
            .filter(|&i| self.valid_range_m(i).is_some())
            .count()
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
            return Err(crate::Error::InvalidInput(format!(
                "frame 0: angle_increment must be positive, got {}",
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
