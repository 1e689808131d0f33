//! The JSON scan file, shaped like ROS `sensor_msgs/LaserScan`:
//! `{"sensor": "positioning", "model": "SICK LMS111", "frames": [{"stamp": 0.0,
//! "angle_min": -2.356, "angle_increment": 0.008727, "range_min": 0.5,
//! "range_max": 20.0, "ranges": [...], "intensities": [...]}]}`.
//! A range that is 0, null, non-finite or outside [range_min, range_max] is no return.
//! A clockwise driver's negative `angle_increment` is normalised on reading
//! (beams reversed, see [`Scan::normalised`]).

use std::path::Path;

use serde::{Deserialize, Serialize};

use super::{Scan, ScanFrame, SensorRole};
use crate::{Error, Result};

#[derive(Serialize, Deserialize)]
struct ScanFile {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    sensor: Option<SensorRole>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    model: Option<String>,
    frames: Vec<FrameFile>,
}

/// One frame as the file has it (also one line of a `.jsonl` scan file).
#[derive(Serialize, Deserialize)]
pub(crate) struct FrameFile {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    stamp: Option<f64>,
    angle_min: f64,
    angle_increment: f64,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    range_min: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    range_max: Option<f64>,
    ranges: Vec<Option<f64>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    intensities: Option<Vec<Option<f64>>>,
    /// Seconds between neighbouring beams in index order (ROS
    /// `time_increment`); negative when the last beam was measured first.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    time_increment: Option<f64>,
}

impl FrameFile {
    /// The frame, checked; `k` names it in the error.
    pub(crate) fn into_frame(self, k: usize) -> std::result::Result<ScanFrame, String> {
        let f = self;
        if !f.angle_min.is_finite() || !f.angle_increment.is_finite() {
            return Err(format!(
                "frame {k}: angle_min and angle_increment must be finite"
            ));
        }
        let range_min_m = f.range_min.unwrap_or(0.0);
        let range_max_m = f.range_max.unwrap_or(f64::INFINITY);
        if range_min_m.is_nan() || range_max_m.is_nan() || range_min_m > range_max_m {
            return Err(format!(
                "frame {k}: range_min {range_min_m} and range_max {range_max_m} do not form a range"
            ));
        }
        Ok(ScanFrame {
            stamp_s: f.stamp,
            angle_min_rad: f.angle_min,
            angle_increment_rad: f.angle_increment,
            range_min_m,
            range_max_m,
            ranges_m: f
                .ranges
                .into_iter()
                .map(|r| r.unwrap_or(f64::NAN))
                .collect(),
            intensities: f
                .intensities
                .map(|v| v.into_iter().map(|i| i.unwrap_or(f64::NAN)).collect()),
            time_increment_s: f.time_increment.filter(|dt| dt.is_finite()),
        })
    }

    /// The file form of `f` (no returns as `null`).
    pub(crate) fn from_frame(f: &ScanFrame) -> FrameFile {
        let finite = |v: f64| v.is_finite().then_some(v);
        FrameFile {
            stamp: f.stamp_s,
            angle_min: f.angle_min_rad,
            angle_increment: f.angle_increment_rad,
            range_min: finite(f.range_min_m),
            range_max: finite(f.range_max_m),
            ranges: f.ranges_m.iter().map(|&r| finite(r)).collect(),
            intensities: f
                .intensities
                .as_ref()
                .map(|v| v.iter().map(|&i| finite(i)).collect()),
            time_increment: f.time_increment_s.and_then(finite),
        }
    }
}

/// Parses a scan file's text; the error names what is wrong (not the file).
pub fn parse_scan_json(text: &str) -> std::result::Result<Scan, String> {
    let file: ScanFile =
        serde_json::from_str(text).map_err(|e| format!("invalid scan JSON: {e}"))?;
    let frames = file
        .frames
        .into_iter()
        .enumerate()
        .map(|(k, f)| f.into_frame(k))
        .collect::<std::result::Result<Vec<_>, _>>()?;
    let scan = Scan {
        sensor: file.sensor,
        model: file.model,
        frames,
    }
    .normalised();
    scan.validate().map_err(|e| e.to_string())?;
    Ok(scan)
}

/// Reads and validates a scan file; errors name the file.
pub fn read_scan_json(path: &Path) -> Result<Scan> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    parse_scan_json(&text).map_err(|message| Error::format(path, message))
}

/// The scan as JSON text (no returns written as `null`).
pub fn to_json_string(scan: &Scan) -> String {
    let file = ScanFile {
        sensor: scan.sensor,
        model: scan.model.clone(),
        frames: scan.frames.iter().map(FrameFile::from_frame).collect(),
    };
    // Serialising plain numbers and strings cannot fail.
    serde_json::to_string(&file).unwrap_or_default()
}

/// Writes a scan file atomically.
pub fn write_scan_json(path: &Path, scan: &Scan) -> Result<()> {
    crate::io::write_atomic(path, to_json_string(scan).as_bytes())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_the_documented_example() {
        let text = r#"{"sensor": "positioning", "model": "SICK LMS111", "frames": [{"stamp": 0.0,
            "angle_min": -2.356, "angle_increment": 0.008727, "range_min": 0.5, "range_max": 20.0,
            "ranges": [1.0, null, 0, 25.0, 2.0], "intensities": [1, 2, 3, 4, 5]}]}"#;
        let scan = parse_scan_json(text).unwrap();
        assert_eq!(scan.sensor, Some(SensorRole::Positioning));
        let f = &scan.frames[0];
        assert_eq!(f.valid_range_m(0), Some(1.0));
        assert_eq!(f.valid_range_m(1), None);
        assert_eq!(f.valid_range_m(2), None);
        assert_eq!(f.valid_range_m(3), None);
        assert_eq!(f.valid_count(), 2);
    }

    #[test]
    fn optional_fields_may_be_left_out_and_round_trip() {
        let text =
            r#"{"frames": [{"angle_min": 0.0, "angle_increment": 0.01, "ranges": [1.0, 2.0]}]}"#;
        let scan = parse_scan_json(text).unwrap();
        let again = parse_scan_json(&to_json_string(&scan)).unwrap();
        assert_eq!(again.frames[0].ranges_m, scan.frames[0].ranges_m);
    }

    #[test]
    fn mismatched_lengths_are_refused() {
        let text = r#"{"frames": [{"angle_min": 0.0, "angle_increment": 0.01, "ranges": [1.0, 2.0]},
                                   {"angle_min": 0.0, "angle_increment": 0.01, "ranges": [1.0]}]}"#;
        let err = parse_scan_json(text).unwrap_err();
        assert!(err.contains("frame 1"), "{err}");
    }
}
