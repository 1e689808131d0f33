//! The Hokuyo URG driver (SCIP 2.0) over any [`Link`]: stops a running
//! stream (`QT`), switches to SCIP 2.0, reads `VV`/`PP`/`II`, turns the
//! laser on (`BM`, `02` = already on), then streams `MD` scans or polls `GD`.
//! Every reply's checksums are verified; a bad reply is counted and skipped.
//! Values below DMIN are error codes (no return). Bearings: step `s` is at
//! `(s − AFRT)·2π/ARES`, counter-clockwise (REP-103), as `urg_library` has it.

use std::collections::BTreeMap;
use std::time::{Duration, Instant};

use super::link::{read_until, Link, Timeouts};
use super::scip::{self, parse_info, parse_reply, parse_scan, Reply, ReplySplitter, ScipScan};
use super::scip_cmd::{status_meaning, ScipCommand};
use super::{
    host_time_s, DeviceError, DeviceInfo, LidarDriver, LiveFrame, ScanSettings, Unwrapper,
};
use crate::scan::ScanFrame;

/// The `PP` parameters the driver needs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UrgParams {
    pub dmin_mm: u32,
    pub dmax_mm: u32,
    pub ares: u32,
    pub amin: u32,
    pub amax: u32,
    pub afrt: u32,
    pub scan_rpm: u32,
}

impl UrgParams {
    /// The URG-04LX(-UG01)'s parameters (its `PP` reply).
    pub const URG_04LX: UrgParams = UrgParams {
        dmin_mm: 20,
        dmax_mm: 5600,
        ares: 1024,
        amin: 44,
        amax: 725,
        afrt: 384,
        scan_rpm: 600,
    };

    /// Reads them from a `PP` reply's pairs.
    pub fn from_pairs(pairs: &BTreeMap<String, String>) -> Result<UrgParams, String> {
        let get = |key: &str| -> Result<u32, String> {
            let text = pairs
                .get(key)
                .ok_or_else(|| format!("PP reply has no {key}"))?;
            // "DMIN:20" or, on some firmware, "DMIN:20 mm".
            text.split_whitespace()
                .next()
                .and_then(|t| t.parse().ok())
                .ok_or_else(|| format!("PP {key}:{text} is not a number"))
        };
        let p = UrgParams {
            dmin_mm: get("DMIN")?,
            dmax_mm: get("DMAX")?,
            ares: get("ARES")?,
            amin: get("AMIN")?,
            amax: get("AMAX")?,
            afrt: get("AFRT")?,
            scan_rpm: get("SCAN")?,
        };
        if p.ares == 0 || p.amin > p.amax || p.amax >= 10_000 || p.dmax_mm <= p.dmin_mm {
            return Err(format!("PP parameters do not describe a scanner: {p:?}"));
        }
        Ok(p)
    }

    /// The stream's settings (cluster 1, steps AMIN..AMAX).
    pub fn settings(&self) -> ScanSettings {
        ScanSettings {
            frequency_hz: f64::from(self.scan_rpm) / 60.0,
            angle_min_rad: scip::step_bearing_rad(self.amin, self.afrt, self.ares),
            angle_increment_rad: std::f64::consts::TAU / f64::from(self.ares),
            beams: (self.amax - self.amin + 1) as usize,
            range_min_m: f64::from(self.dmin_mm) * 1e-3,
            range_max_m: f64::from(self.dmax_mm) * 1e-3,
        }
    }

    /// A decoded scan as the core's frame: mm → m, values below DMIN (error codes) → no return.
    pub fn frame(&self, scan: &ScipScan, stamp_s: Option<f64>) -> ScanFrame {
        let cluster = scan.cluster.max(1);
        // A cluster's value stands for its middle step.
        let centre = f64::from(cluster - 1) / 2.0;
        let step_rad = std::f64::consts::TAU / f64::from(self.ares);
        ScanFrame {
            stamp_s,
            angle_min_rad: (f64::from(scan.first_step) + centre - f64::from(self.afrt)) * step_rad,
            angle_increment_rad: f64::from(cluster) * step_rad,
            range_min_m: f64::from(self.dmin_mm) * 1e-3,
            range_max_m: f64::from(self.dmax_mm) * 1e-3,
            ranges_m: scan
                .values
                .iter()
                .map(|&v| {
                    if v < self.dmin_mm.max(20) {
                        f64::NAN
                    } else {
                        f64::from(v) * 1e-3
                    }
                })
                .collect(),
            intensities: None,
            // One step of `ares` per turn at `scan_rpm`.
            time_increment_s: (self.scan_rpm > 0).then(|| {
                f64::from(cluster) * 60.0 / f64::from(self.scan_rpm) / f64::from(self.ares)
            }),
        }
    }
}

/// A connected URG.
pub struct HokuyoDriver {
    link: Box<dyn Link>,
    url: String,
    info: DeviceInfo,
    settings: ScanSettings,
    params: UrgParams,
    splitter: ReplySplitter,
    chunk: Vec<u8>,
    timeouts: Timeouts,
    bad_replies: u64,
    clock: Unwrapper,
}

const HINT: &str = "is it a Hokuyo URG speaking SCIP 2.0 on this port?";

impl HokuyoDriver {
    /// Identifies the URG on `link` and turns its laser on.
    pub fn open(
        link: Box<dyn Link>,
        url: String,
        timeouts: &Timeouts,
    ) -> Result<Self, DeviceError> {
        let mut driver = HokuyoDriver {
            link,
            url,
            info: DeviceInfo::default(),
            settings: UrgParams::URG_04LX.settings(),
            params: UrgParams::URG_04LX,
            splitter: ReplySplitter::default(),
            chunk: vec![0; 8192],
            timeouts: *timeouts,
            bad_replies: 0,
            clock: Unwrapper::new(24),
        };
        // A stream left running by an earlier session would bury the replies.
        driver.send(&ScipCommand::Quit)?;
        driver.drain(Duration::from_millis(150));
        driver.send(&ScipCommand::Scip20)?;
        driver.await_raw("SCIP2.0")?;
        let vv = driver.command(&ScipCommand::Version, "VV")?;
        let pp = driver.command(&ScipCommand::Parameters, "PP")?;
        let vv = parse_info(&vv).map_err(|e| driver.protocol(format!("VV: {e}")))?;
        let pp_pairs = parse_info(&pp).map_err(|e| driver.protocol(format!("PP: {e}")))?;
        driver.params = UrgParams::from_pairs(&pp_pairs).map_err(|m| driver.protocol(m))?;
        driver.settings = driver.params.settings();
        let mut extra: BTreeMap<String, String> = pp_pairs.clone();
        if let Ok(ii) = driver.command(&ScipCommand::State, "II") {
            if let Ok(pairs) = parse_info(&ii) {
                extra.extend(pairs.into_iter().map(|(k, v)| (format!("II.{k}"), v)));
            }
        }
        extra.extend(vv.iter().map(|(k, v)| (format!("VV.{k}"), v.clone())));
        driver.info = DeviceInfo {
            url: driver.url.clone(),
            protocol: "scip-2.0".into(),
            vendor: vv.get("VEND").cloned(),
            model: pp_pairs
                .get("MODL")
                .cloned()
                .or_else(|| vv.get("PROD").cloned()),
            serial: vv.get("SERI").cloned(),
            firmware: vv.get("FIRM").cloned(),
            extra,
        };
        driver.laser_on()?;
        Ok(driver)
    }

    pub fn params(&self) -> &UrgParams {
        &self.params
    }

    fn protocol(&self, message: String) -> DeviceError {
        DeviceError::Protocol {
            url: self.url.clone(),
            message,
        }
    }

    fn send(&mut self, command: &ScipCommand) -> Result<(), DeviceError> {
        let bytes = command.encode();
        self.link
            .write_all(&bytes)
            .and_then(|_| self.link.flush())
            .map_err(|e| DeviceError::Lost {
                url: self.url.clone(),
                message: format!(
                    "{e} while sending {}",
                    String::from_utf8_lossy(&bytes).trim()
                ),
            })
    }

    /// Reads and forgets whatever arrives until the line is quiet for
    /// `quiet`, for at most the reply timeout (a device that never stops
    /// talking is not waited for).
    fn drain(&mut self, quiet: Duration) {
        let end = Instant::now() + self.timeouts.reply;
        while Instant::now() < end
            && read_until(
                self.link.as_mut(),
                &mut self.chunk,
                (Instant::now() + quiet).min(end),
            )
            .is_ok()
        {}
        self.splitter.clear();
    }

    /// The next reply's bytes, by `deadline`; a timeout reports `timeout`.
    fn next_raw(
        &mut self,
        what: &str,
        deadline: Instant,
        timeout: Duration,
    ) -> Result<Vec<u8>, DeviceError> {
        loop {
            if let Some(reply) = self.splitter.next_reply() {
                return Ok(reply);
            }
            match read_until(self.link.as_mut(), &mut self.chunk, deadline) {
                Ok(n) => {
                    let bytes = self.chunk.get(..n).unwrap_or_default().to_vec();
                    self.splitter.push(&bytes);
                }
                Err(end) => return Err(end.into_error(&self.url, what, timeout, HINT)),
            }
        }
    }

    /// Waits for the reply whose echo starts with `echo`, not checksummed
    /// (the `SCIP2.0` reply of a SCIP 1.1 sensor has none).
    fn await_raw(&mut self, echo: &str) -> Result<(), DeviceError> {
        let timeout = self.timeouts.reply;
        let deadline = Instant::now() + timeout;
        loop {
            let raw = self.next_raw(echo, deadline, timeout)?;
            if raw.starts_with(echo.as_bytes()) {
                return Ok(());
            }
        }
    }

    /// Sends `command` and waits for its checksummed reply (echo starting with `echo`).
    fn command(&mut self, command: &ScipCommand, echo: &str) -> Result<Reply, DeviceError> {
        self.send(command)?;
        let timeout = self.timeouts.reply;
        self.await_reply(echo, Instant::now() + timeout, timeout)
    }

    /// The next reply to `echo` by `deadline`. Replies to other commands
    /// are skipped; a reply with garbage before it, or run into by a reply
    /// cut off, is found again at its echo, and the damage is counted.
    fn await_reply(
        &mut self,
        echo: &str,
        deadline: Instant,
        timeout: Duration,
    ) -> Result<Reply, DeviceError> {
        loop {
            let raw = self.next_raw(echo, deadline, timeout)?;
            let damaged = match parse_reply(&raw) {
                Ok(reply) if reply.echo.starts_with(echo) => return Ok(reply),
                Ok(_) => false,
                Err(_) => true,
            };
            let key = echo.as_bytes();
            let found = (1..raw.len())
                .filter(|&at| raw.get(at..).is_some_and(|rest| rest.starts_with(key)))
                .find_map(|at| {
                    parse_reply(raw.get(at..).unwrap_or_default())
                        .ok()
                        .filter(|r| r.echo.starts_with(echo))
                });
            if damaged || found.is_some() {
                self.bad_replies += 1;
            }
            if let Some(reply) = found {
                return Ok(reply);
            }
            // Otherwise a whole reply to another command (a scan still
            // streaming while QT is awaited): skipped.
        }
    }

    fn laser_on(&mut self) -> Result<(), DeviceError> {
        let reply = self.command(&ScipCommand::LaserOn, "BM")?;
        match reply.status.as_str() {
            "00" | "02" => Ok(()),
            status => Err(DeviceError::Refused {
                url: self.url.clone(),
                what: "laser on (BM)".into(),
                message: format!("status {status} ({})", status_meaning("BM", status)),
            }),
        }
    }

    fn live_frame(&mut self, scan: &ScipScan) -> LiveFrame {
        let host = host_time_s();
        let device_ms = self.clock.unwrap(u64::from(scan.timestamp_ms));
        LiveFrame {
            frame: self.params.frame(scan, Some(host)),
            host_time_s: host,
            device_time_s: Some(device_ms as f64 * 1e-3),
            // The URG has no scan counter; its clock in scan periods stands in
            // for one, so that scans lost on the way are counted.
            device_counter: Some(
                (device_ms as f64 * f64::from(self.params.scan_rpm.max(1)) / 60_000.0).round()
                    as u64,
            ),
        }
    }

    fn scan_command(&self, stream: bool) -> ScipCommand {
        let (first, last) = (self.params.amin, self.params.amax);
        if stream {
            ScipCommand::Stream {
                first,
                last,
                cluster: 1,
                interval: 0,
                count: 0,
                three_chars: true,
            }
        } else {
            ScipCommand::Get {
                first,
                last,
                cluster: 1,
                three_chars: true,
            }
        }
    }
}

impl LidarDriver for HokuyoDriver {
    fn info(&self) -> &DeviceInfo {
        &self.info
    }

    fn settings(&self) -> &ScanSettings {
        &self.settings
    }

    fn start_stream(&mut self) -> Result<(), DeviceError> {
        let command = self.scan_command(true);
        let reply = self.command(&command, "MD")?;
        match reply.status.as_str() {
            "00" | "99" => Ok(()),
            status => Err(DeviceError::Refused {
                url: self.url.clone(),
                what: "the scan stream (MD)".into(),
                message: format!("status {status} ({})", status_meaning("MD", status)),
            }),
        }
    }

    fn next_frame(&mut self) -> Result<LiveFrame, DeviceError> {
        let timeout = self.timeouts.stream;
        let deadline = Instant::now() + timeout;
        loop {
            let reply = self
                .await_reply("MD", deadline, timeout)
                .map_err(|e| match e {
                    DeviceError::Timeout { url, timeout, .. } => DeviceError::Timeout {
                        url,
                        what: "the next scan".into(),
                        timeout,
                        hint: "the URG stopped streaming".into(),
                    },
                    other => other,
                })?;
            if reply.status == "00" {
                continue; // the stream's own acknowledgement
            }
            match parse_scan(&reply) {
                Ok(scan) => return Ok(self.live_frame(&scan)),
                Err(_) => self.bad_replies += 1,
            }
        }
    }

    fn poll_frame(&mut self) -> Result<LiveFrame, DeviceError> {
        let command = self.scan_command(false);
        let reply = self.command(&command, "GD")?;
        let scan = parse_scan(&reply).map_err(|e| self.protocol(format!("GD: {e}")))?;
        Ok(self.live_frame(&scan))
    }

    fn stop_stream(&mut self) -> Result<(), DeviceError> {
        self.send(&ScipCommand::Quit)?;
        let wait = Duration::from_millis(500);
        let _ = self.await_reply("QT", Instant::now() + wait, wait);
        Ok(())
    }

    fn decode_errors(&self) -> u64 {
        self.bad_replies + self.splitter.drops
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ug01() -> UrgParams {
        UrgParams::URG_04LX
    }

    #[test]
    fn the_ug01_parameters_give_its_field_of_view() {
        let s = ug01().settings();
        assert_eq!(s.beams, 682);
        assert!((s.frequency_hz - 10.0).abs() < 1e-12);
        assert!((s.angle_min_rad.to_degrees() + 119.53125).abs() < 1e-9);
        let max = s.angle_min_rad + (s.beams - 1) as f64 * s.angle_increment_rad;
        assert!((max.to_degrees() - 119.8828125).abs() < 1e-9);
    }

    #[test]
    fn error_codes_are_no_returns_and_clusters_are_centred() {
        let scan = ScipScan {
            first_step: 44,
            last_step: 47,
            cluster: 2,
            timestamp_ms: 5,
            values: vec![7, 1500],
        };
        let f = ug01().frame(&scan, None);
        assert!(f.ranges_m[0].is_nan(), "7 is an error code");
        assert!((f.ranges_m[1] - 1.5).abs() < 1e-12);
        let step = std::f64::consts::TAU / 1024.0;
        assert!((f.angle_min_rad - (44.5 - 384.0) * step).abs() < 1e-12);
        assert!((f.angle_increment_rad - 2.0 * step).abs() < 1e-12);
    }

    #[test]
    fn pp_pairs_are_checked() {
        let mut pairs: BTreeMap<String, String> = [
            ("DMIN", "20"),
            ("DMAX", "5600"),
            ("ARES", "1024"),
            ("AMIN", "44"),
            ("AMAX", "725"),
            ("AFRT", "384"),
            ("SCAN", "600"),
        ]
        .into_iter()
        .map(|(k, v)| (k.to_string(), v.to_string()))
        .collect();
        assert_eq!(UrgParams::from_pairs(&pairs).unwrap(), ug01());
        pairs.insert("ARES".into(), "0".into());
        assert!(UrgParams::from_pairs(&pairs).is_err());
        pairs.remove("AFRT");
        assert!(UrgParams::from_pairs(&pairs).unwrap_err().contains("AFRT"));
    }
}
