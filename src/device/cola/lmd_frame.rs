//! `LMDscandata` to and from the core's [`ScanFrame`]. The device angle of
//! the LMS1xx / TiM is 0° at the device's right, 90° straight ahead,
//! counter-clockwise seen from above (the LMS111's 270° field runs −45° to
//! 225°); REP-103 (x ahead, counter-clockwise) is that minus 90°. sick_scan_xd
//! does the same for the LMS1xx (`setScanAngleShift(-M_PI/2)`, not
//! mirrored): ROS `angle_min` = start angle − 90°, increment = +step.

use std::f64::consts::FRAC_PI_2;

use super::lmd::{Channel, LmdScan, LmdTime};
use super::ColaError;
use crate::scan::ScanFrame;

/// REP-103 bearing (rad; 0 ahead, counter-clockwise) of a device angle
/// (rad; 0 right, 90° ahead, counter-clockwise): `device − 90°`.
pub fn ros_bearing_rad_from_device(device_rad: f64) -> f64 {
    device_rad - FRAC_PI_2
}

/// The inverse of [`ros_bearing_rad_from_device`]: `ros + 90°`.
pub fn device_rad_from_ros_bearing(ros_rad: f64) -> f64 {
    ros_rad + FRAC_PI_2
}

/// The header values [`LmdScan::from_frame`] cannot take from a frame.
#[derive(Debug, Clone, PartialEq)]
pub struct LmdCounters {
    pub serial_number: u32,
    pub telegram_counter: u16,
    pub scan_counter: u16,
    /// µs since start-up at the scan's first beam.
    pub time_since_startup_us: u32,
    /// µs since start-up when the telegram was sent.
    pub time_of_transmission_us: u32,
    /// Scan frequency (Hz).
    pub scan_frequency_hz: f64,
    /// Beam frequency (Hz).
    pub measurement_frequency_hz: f64,
    /// The time block, if the scan carries one.
    pub time: Option<LmdTime>,
}

impl Default for LmdCounters {
    /// An LMS111 at 50 Hz and 0.5° (36 kHz beams), counters at zero.
    fn default() -> Self {
        LmdCounters {
            serial_number: 0,
            telegram_counter: 0,
            scan_counter: 0,
            time_since_startup_us: 0,
            time_of_transmission_us: 0,
            scan_frequency_hz: 50.0,
            measurement_frequency_hz: 36_000.0,
            time: None,
        }
    }
}

/// A raw value rounded into u16 (saturating; NaN or negative gives 0).
fn to_u16(v: f64) -> u16 {
    if v.is_finite() && v > 0.0 {
        v.round().min(65_535.0) as u16
    } else {
        0
    }
}

/// Degrees · 10⁴ of `rad`, rounded into i32 (saturating).
fn raw_angle(rad: f64) -> i32 {
    let v = (rad.to_degrees() * 10_000.0).round();
    if v.is_finite() {
        v.clamp(f64::from(i32::MIN), f64::from(i32::MAX)) as i32
    } else {
        0
    }
}

impl LmdScan {
    /// The scan as the core's frame: DIST1 in metres (`value · scale +
    /// offset`, mm → m; a raw 0 is no return → NaN), RSSI1 as intensities
    /// (when present with as many values), bearings REP-103 (see
    /// [`ros_bearing_rad_from_device`]), beam 0 at the smallest bearing.
    pub fn to_frame(
        &self,
        stamp_s: Option<f64>,
        range_min_m: f64,
        range_max_m: f64,
    ) -> Result<ScanFrame, ColaError> {
        let invalid = |problem: &str| ColaError::Invalid {
            context: "LMDscandata".into(),
            problem: problem.into(),
        };
        let dist = self
            .channel("DIST1")
            .ok_or_else(|| invalid("no DIST1 channel"))?;
        if dist.values.is_empty() {
            return Err(invalid("DIST1 has no values"));
        }
        if dist.step_raw == 0 {
            return Err(invalid("DIST1 has a zero angular step"));
        }
        let ranges_m = (0..dist.values.len())
            .map(|i| match dist.values.get(i) {
                Some(0) | None => f64::NAN,
                Some(_) => dist.value(i) / 1000.0,
            })
            .collect();
        let intensities = self
            .channel("RSSI1")
            .filter(|c| c.values.len() == dist.values.len())
            .map(|c| (0..c.values.len()).map(|i| c.value(i)).collect());
        let mut frame = ScanFrame {
            stamp_s,
            angle_min_rad: ros_bearing_rad_from_device(dist.start_angle_rad_device()),
            angle_increment_rad: dist.step_rad(),
            range_min_m,
            range_max_m,
            ranges_m,
            intensities,
            // The mirror turns once per scan: a step takes step / 2π of a period.
            time_increment_s: (self.scan_frequency_hz > 0.0)
                .then(|| dist.step_rad().abs() / (std::f64::consts::TAU * self.scan_frequency_hz)),
        };
        frame.normalise();
        Ok(frame)
    }

    /// An LMS1xx-like scan of `frame` for an emulator: DIST1 in mm (scale 1,
    /// offset 0; NaN or ≤ 0 → 0, no return), RSSI1 from the intensities if
    /// any, start angle and step from the frame (device convention: a ±135°
    /// frame starts at −45°), no optional blocks but the counters' time.
    pub fn from_frame(frame: &ScanFrame, counters: LmdCounters) -> LmdScan {
        let mut frame = frame.clone();
        frame.normalise();
        let start_angle_raw = raw_angle(device_rad_from_ros_bearing(frame.angle_min_rad));
        let step_raw = raw_angle(frame.angle_increment_rad).clamp(0, 65_535) as u16;
        let channel = |name: &str, values: Vec<u16>| Channel {
            name: name.into(),
            scale: 1.0,
            offset: 0.0,
            start_angle_raw,
            step_raw,
            values,
        };
        let mut channels16 = vec![channel(
            "DIST1",
            frame.ranges_m.iter().map(|&r| to_u16(r * 1000.0)).collect(),
        )];
        if let Some(intensities) = &frame.intensities {
            channels16.push(channel(
                "RSSI1",
                intensities.iter().map(|&v| to_u16(v)).collect(),
            ));
        }
        LmdScan {
            version: 1,
            device_number: 1,
            serial_number: counters.serial_number,
            device_status: [0, 0],
            telegram_counter: counters.telegram_counter,
            scan_counter: counters.scan_counter,
            time_since_startup_us: counters.time_since_startup_us,
            time_of_transmission_us: counters.time_of_transmission_us,
            inputs: [0, 0],
            outputs: [0, 0],
            reserved: 0,
            scan_frequency_hz: counters.scan_frequency_hz,
            measurement_frequency_hz: counters.measurement_frequency_hz,
            encoders: Vec::new(),
            channels16,
            channels8: Vec::new(),
            position: None,
            name: None,
            comment: None,
            time: counters.time,
            event: None,
        }
    }
}
