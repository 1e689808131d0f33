//! Live lidars: protocol codecs kept apart from any transport (tested on
//! recorded bytes), drivers over a [`link::Link`] (TCP or serial), the
//! device URLs, the live threads and the recorder. No egui here.
//!
//! | file | holds |
//! |---|---|
//! | `scip.rs`, `scip_cmd.rs` | Hokuyo SCIP 2.0 replies and commands |
//! | `cola/` | SICK CoLa-A / CoLa-B framing, commands, replies, `LMDscandata` |
//! | `link.rs` | byte links with timeouts: TCP, serial (`serialport`) |
//! | `url.rs` | `sick://HOST[:PORT]`, `hokuyo:///dev/ttyACM0`, `hokuyo+tcp://HOST:PORT` |
//! | `hokuyo.rs`, `sick.rs` | the drivers: identify, stream, poll, stop |
//! | `live.rs` | one named thread per device: reconnect with back-off, bounded queue, counted drops |
//! | `rig.rs` | both lidars live: latest frames with live segments, captures to a directory |
//! | `record.rs` | a capture directory written frame by frame |
//! | `emulator/` | loopback SICK (TCP) and Hokuyo (pty or TCP) devices for tests and demos |

pub mod cola;
pub mod emulator;
pub mod hokuyo;
pub mod link;
pub mod live;
pub mod record;
pub mod rig;
pub mod scip;
pub mod scip_cmd;
pub mod sick;
pub mod url;

use std::collections::BTreeMap;
use std::time::Duration;

use serde::{Deserialize, Serialize};

use crate::scan::ScanFrame;

/// What went wrong with a device, in words; every message names the device URL.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DeviceError {
    #[error("{url}: cannot connect: {message}")]
    Connect { url: String, message: String },
    #[error("{url}: no reply to {what} within {:.1} s ({hint})", timeout.as_secs_f64())]
    Timeout {
        url: String,
        what: String,
        timeout: Duration,
        hint: String,
    },
    #[error("{url}: connection lost: {message}")]
    Lost { url: String, message: String },
    #[error("{url}: {message}")]
    Protocol { url: String, message: String },
    #[error("{url}: the device refused {what}: {message}")]
    Refused {
        url: String,
        what: String,
        message: String,
    },
    #[error("{0}")]
    BadUrl(String),
}

/// Which protocol family a device speaks.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum DeviceKind {
    /// SICK LMS1xx / TiM over CoLa-A or CoLa-B.
    Sick,
    /// Hokuyo URG over SCIP 2.0.
    Hokuyo,
}

/// Who a device says it is.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct DeviceInfo {
    /// The URL it was opened with.
    pub url: String,
    /// `"cola-a"`, `"cola-b"` or `"scip-2.0"`.
    pub protocol: String,
    pub vendor: Option<String>,
    pub model: Option<String>,
    pub serial: Option<String>,
    pub firmware: Option<String>,
    /// Everything else the device reported (SCIP `PP`/`II` keys, SICK variables).
    pub extra: BTreeMap<String, String>,
}

impl DeviceInfo {
    /// `model serial firmware` for a status line.
    pub fn summary(&self) -> String {
        let part = |label: &str, v: &Option<String>| {
            v.as_ref()
                .map(|v| format!("{label}{v}"))
                .unwrap_or_default()
        };
        let text = [
            part("", &self.model),
            part("serial ", &self.serial),
            part("firmware ", &self.firmware),
        ]
        .into_iter()
        .filter(|s| !s.is_empty())
        .collect::<Vec<_>>()
        .join(", ");
        if text.is_empty() {
            "unidentified device".into()
        } else {
            text
        }
    }
}

/// How the device scans, in SI units and REP-103 bearings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ScanSettings {
    pub frequency_hz: f64,
    pub angle_min_rad: f64,
    pub angle_increment_rad: f64,
    pub beams: usize,
    pub range_min_m: f64,
    pub range_max_m: f64,
}

/// One scan as received: the frame (its `stamp_s` is the host's receive
/// time, seconds since the Unix epoch, so both lidars share one clock),
/// the device's own time and counter.
#[derive(Debug, Clone, PartialEq)]
pub struct LiveFrame {
    pub frame: ScanFrame,
    /// Host receive time (s since the Unix epoch).
    pub host_time_s: f64,
    /// The device's clock (s since its start-up; a URG's wraps after 2²⁴ ms, unwrapped here).
    pub device_time_s: Option<f64>,
    /// The device's scan counter, when it has one.
    pub device_counter: Option<u64>,
}

/// A connected device that gives scans. Implemented by the SICK and the
/// Hokuyo drivers over any [`link::Link`].
pub trait LidarDriver: Send {
    fn info(&self) -> &DeviceInfo;
    fn settings(&self) -> &ScanSettings;
    /// Starts the continuous stream.
    fn start_stream(&mut self) -> Result<(), DeviceError>;
    /// The next streamed scan (blocks up to the link's timeout).
    fn next_frame(&mut self) -> Result<LiveFrame, DeviceError>;
    /// One scan on request, outside a stream.
    fn poll_frame(&mut self) -> Result<LiveFrame, DeviceError>;
    /// Stops the stream (best effort: the link may be gone).
    fn stop_stream(&mut self) -> Result<(), DeviceError>;
    /// Telegrams or replies rejected so far (bad checksum, truncated, garbage).
    fn decode_errors(&self) -> u64;
}

/// Seconds since the Unix epoch, now.
pub fn host_time_s() -> f64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_secs_f64())
        .unwrap_or(0.0)
}

/// Opens the device at `url` (a [`url::DeviceUrl`]) and identifies it.
pub fn open_driver(
    url: &url::DeviceUrl,
    timeouts: &link::Timeouts,
) -> Result<Box<dyn LidarDriver>, DeviceError> {
    let link = link::open(url, timeouts)?;
    match url.kind() {
        DeviceKind::Sick => Ok(Box::new(sick::SickDriver::open(
            link,
            url.to_string(),
            url.cola_protocol(),
            timeouts,
        )?)),
        DeviceKind::Hokuyo => Ok(Box::new(hokuyo::HokuyoDriver::open(
            link,
            url.to_string(),
            timeouts,
        )?)),
    }
}

/// Unwraps a device counter that wraps at `2^bits` (the URG's 24-bit
/// millisecond clock, the SICK's 32-bit microsecond clock) into a
/// monotonic count, assuming fewer than one wrap between two readings.
#[derive(Debug, Clone, Copy)]
pub struct Unwrapper {
    bits: u32,
    last: Option<u64>,
    wraps: u64,
}

impl Unwrapper {
    pub fn new(bits: u32) -> Self {
        Unwrapper {
            bits,
            last: None,
            wraps: 0,
        }
    }

    pub fn unwrap(&mut self, raw: u64) -> u64 {
        let modulus = 1u64 << self.bits;
        let raw = raw & (modulus - 1);
        if let Some(last) = self.last {
            // A step back of more than half the range is a wrap.
            if raw < last && last - raw > modulus / 2 {
                self.wraps += 1;
            }
        }
        self.last = Some(raw);
        self.wraps * modulus + raw
    }
}

#[cfg(test)]
mod unwrap_tests {
    #[test]
    fn a_wrapping_clock_unwraps() {
        let mut u = super::Unwrapper::new(24);
        assert_eq!(u.unwrap(0xFF_FFF0), 0xFF_FFF0);
        assert_eq!(u.unwrap(0x10), 0x100_0010);
        assert_eq!(
            u.unwrap(0x05),
            0x100_0005,
            "a small step back is jitter, not a wrap"
        );
    }
}
