//! The SICK LMS1xx / TiM driver (CoLa-A or CoLa-B) over any [`Link`]:
//! reads `DeviceIdent`, `SerialNumber`, `FirmwareVersion` and `LMPscancfg`,
//! starts the scan stream with `sEN LMDscandata 1` (logging in with
//! `sMN SetAccessMode 03 F4724744` when the device asks for it), polls single
//! scans with `sRN LMDscandata`, stops with `sEN LMDscandata 0`. The
//! deframer skips garbage and rejects bad telegrams (counted); the bearing
//! mapping lives in one place, `cola::ros_bearing_rad_from_device`.

use std::collections::BTreeMap;
use std::time::{Duration, Instant};

use super::cola::{self, ColaProtocol, Command, Deframer, LmdScan, Reply};
use super::link::{read_until, Link, Timeouts};
use super::{
    host_time_s, DeviceError, DeviceInfo, LidarDriver, LiveFrame, ScanSettings, Unwrapper,
};

/// A connected SICK lidar.
pub struct SickDriver {
    link: Box<dyn Link>,
    url: String,
    protocol: ColaProtocol,
    info: DeviceInfo,
    settings: ScanSettings,
    deframer: Deframer,
    chunk: Vec<u8>,
    timeouts: Timeouts,
    bad_replies: u64,
    clock: Unwrapper,
    counter: Unwrapper,
    logged_in: bool,
}

const HINT: &str = "is it a SICK LMS1xx/TiM? CoLa-A listens on port 2111, CoLa-B on 2112";

/// SICK's error code for "access denied" (`sFA 1`): log in first.
const ACCESS_DENIED: u16 = 1;

/// Measuring range by model (data sheets): LMS14x 0.5–40 m, LMS15x
/// 0.5–50 m, other LMS1xx 0.5–20 m, TiM 0.05–25 m, LMS5xx 0.7–80 m.
pub fn range_limits_m(model: &str) -> (f64, f64) {
    let m = model.to_ascii_uppercase();
    if m.contains("TIM") {
        (0.05, 25.0)
    } else if m.contains("LMS5") {
        (0.7, 80.0)
    } else if m.contains("LMS15") {
        (0.5, 50.0)
    } else if m.contains("LMS14") {
        (0.5, 40.0)
    } else {
        (0.5, 20.0)
    }
}

impl SickDriver {
    /// Identifies the device on `link` and reads its scan configuration.
    pub fn open(
        link: Box<dyn Link>,
        url: String,
        protocol: ColaProtocol,
        timeouts: &Timeouts,
    ) -> Result<Self, DeviceError> {
        let mut driver = SickDriver {
            link,
            url,
            protocol,
            info: DeviceInfo::default(),
            settings: ScanSettings {
                frequency_hz: 0.0,
                angle_min_rad: 0.0,
                angle_increment_rad: 0.0,
                beams: 0,
                range_min_m: 0.5,
                range_max_m: 20.0,
            },
            deframer: Deframer::new(protocol),
            chunk: vec![0; 16 * 1024],
            timeouts: *timeouts,
            bad_replies: 0,
            clock: Unwrapper::new(32),
            counter: Unwrapper::new(16),
            logged_in: false,
        };
        // A stream left on by an earlier session is stopped first; its scans are skipped below.
        driver.send(&Command::stop_stream())?;
        // Its acknowledgement (or a refusal, from a device that wants a login
        // for it) is awaited briefly and forgotten.
        let _ = driver.await_reply("sEN LMDscandata 0", Duration::from_millis(300), &mut |r| {
            matches!(r, Reply::EventAck { .. }).then_some(Ok(()))
        });
        let ident = driver.request(&Command::device_ident(), "sRN DeviceIdent", |r| match r {
            Reply::DeviceIdent(id) => Some(Ok(id)),
            _ => None,
        })?;
        let mut extra = BTreeMap::new();
        extra.insert("DeviceIdent.version".to_string(), ident.version.clone());
        let serial = driver.optional(&Command::serial_number(), "sRN SerialNumber", |r| match r {
            Reply::SerialNumber(s) => Some(s),
            _ => None,
        });
        let firmware =
            driver.optional(
                &Command::firmware_version(),
                "sRN FirmwareVersion",
                |r| match r {
                    Reply::FirmwareVersion(s) => Some(s),
                    _ => None,
                },
            );
        let config = driver.optional(&Command::scan_config(), "sRN LMPscancfg", |r| match r {
            Reply::ScanConfig(c) => Some(c),
            _ => None,
        });
        let (range_min_m, range_max_m) = range_limits_m(&ident.name);
        driver.settings.range_min_m = range_min_m;
        driver.settings.range_max_m = range_max_m;
        if let Some(config) = &config {
            driver.settings.frequency_hz = config.frequency_hz;
            if let Some(sector) = config.sectors.first() {
                let start = cola::ros_bearing_rad_from_device(sector.start_rad_device);
                let stop = cola::ros_bearing_rad_from_device(sector.stop_rad_device);
                driver.settings.angle_min_rad = start.min(stop);
                driver.settings.angle_increment_rad = sector.resolution_rad;
                if sector.resolution_rad > 0.0 {
                    driver.settings.beams =
                        ((stop - start).abs() / sector.resolution_rad).round() as usize + 1;
                }
                extra.insert(
                    "LMPscancfg".into(),
                    format!(
                        "{} Hz, {} sector(s), {:.4}° from {:.4}° to {:.4}° (device angles)",
                        config.frequency_hz,
                        config.sectors.len(),
                        sector.resolution_rad.to_degrees(),
                        sector.start_rad_device.to_degrees(),
                        sector.stop_rad_device.to_degrees()
                    ),
                );
            }
        }
        driver.info = DeviceInfo {
            url: driver.url.clone(),
            protocol: match protocol {
                ColaProtocol::A => "cola-a".into(),
                ColaProtocol::B => "cola-b".into(),
            },
            vendor: Some("SICK".into()),
            model: Some(ident.name.trim().to_string()),
            serial,
            firmware: firmware.or_else(|| Some(ident.version.trim().to_string())),
            extra,
        };
        Ok(driver)
    }

    pub fn protocol(&self) -> ColaProtocol {
        self.protocol
    }

    fn send(&mut self, command: &Command) -> Result<(), DeviceError> {
        let bytes = cola::frame(self.protocol, &command.encode(self.protocol));
        self.link
            .write_all(&bytes)
            .and_then(|_| self.link.flush())
            .map_err(|e| DeviceError::Lost {
                url: self.url.clone(),
                message: format!("{e} while sending a command"),
            })
    }

    /// Waits up to `timeout` for a reply that `pick` accepts; a device
    /// error (`sFA`) ends the wait. Bad telegrams are counted and skipped.
    fn await_reply<T>(
        &mut self,
        what: &str,
        timeout: Duration,
        pick: &mut dyn FnMut(Reply) -> Option<Result<T, DeviceError>>,
    ) -> Result<T, DeviceError> {
        let deadline = Instant::now() + timeout;
        loop {
            while let Some(telegram) = self.deframer.next_telegram() {
                let Ok(payload) = telegram else {
                    continue; // counted by the deframer
                };
                match cola::parse_reply(self.protocol, &payload) {
                    Ok(Reply::DeviceError { code }) => {
                        return Err(DeviceError::Refused {
                            url: self.url.clone(),
                            what: what.to_string(),
                            message: format!("sFA {code:X}: {}", cola::sfa_meaning(code)),
                        })
                    }
                    Ok(reply) => {
                        if let Some(result) = pick(reply) {
                            return result;
                        }
                    }
                    Err(_) => self.bad_replies += 1,
                }
            }
            match read_until(self.link.as_mut(), &mut self.chunk, deadline) {
                Ok(n) => {
                    let bytes = self.chunk.get(..n).unwrap_or_default();
                    self.deframer.push(bytes);
                }
                Err(end) => return Err(end.into_error(&self.url, what, timeout, HINT)),
            }
        }
    }

    fn request<T>(
        &mut self,
        command: &Command,
        what: &str,
        mut pick: impl FnMut(Reply) -> Option<Result<T, DeviceError>>,
    ) -> Result<T, DeviceError> {
        self.send(command)?;
        self.await_reply(what, self.timeouts.reply, &mut pick)
    }

    /// A variable some firmware lacks: `None` when refused or unanswered.
    fn optional<T>(
        &mut self,
        command: &Command,
        what: &str,
        mut pick: impl FnMut(Reply) -> Option<T>,
    ) -> Option<T> {
        // Refused, unanswered or lost: the caller goes on without it.
        self.request(command, what, |r| pick(r).map(Ok)).ok()
    }

    fn login(&mut self) -> Result<(), DeviceError> {
        let granted = self.request(&Command::login(), "sMN SetAccessMode", |r| match r {
            Reply::AccessMode { granted } => Some(Ok(granted)),
            _ => None,
        })?;
        if !granted {
            return Err(DeviceError::Refused {
                url: self.url.clone(),
                what: "the login (SetAccessMode 03)".into(),
                message: "the password of the authorised client was not accepted".into(),
            });
        }
        self.logged_in = true;
        Ok(())
    }

    fn enable_stream(&mut self, on: bool) -> Result<(), DeviceError> {
        let command = if on {
            Command::start_stream()
        } else {
            Command::stop_stream()
        };
        self.request(&command, "sEN LMDscandata", |r| match r {
            Reply::EventAck { name, .. } if name == "LMDscandata" => Some(Ok(())),
            _ => None,
        })
    }

    fn live_frame(&mut self, scan: &LmdScan) -> Result<LiveFrame, DeviceError> {
        let host = host_time_s();
        let frame = scan
            .to_frame(
                Some(host),
                self.settings.range_min_m,
                self.settings.range_max_m,
            )
            .map_err(|e| DeviceError::Protocol {
                url: self.url.clone(),
                message: e.to_string(),
            })?;
        // The frames are what the device sends (LMPoutputRange may narrow
        // the measured sector that LMPscancfg gives): they set the geometry.
        self.settings.beams = frame.ranges_m.len();
        self.settings.angle_min_rad = frame.angle_min_rad;
        self.settings.angle_increment_rad = frame.angle_increment_rad;
        if scan.scan_frequency_hz > 0.0 {
            self.settings.frequency_hz = scan.scan_frequency_hz;
        }
        let device_us = self.clock.unwrap(u64::from(scan.time_since_startup_us));
        Ok(LiveFrame {
            frame,
            host_time_s: host,
            device_time_s: Some(device_us as f64 * 1e-6),
            device_counter: Some(self.counter.unwrap(u64::from(scan.scan_counter))),
        })
    }
}

impl LidarDriver for SickDriver {
    fn info(&self) -> &DeviceInfo {
        &self.info
    }

    fn settings(&self) -> &ScanSettings {
        &self.settings
    }

    fn start_stream(&mut self) -> Result<(), DeviceError> {
        // As sick_scan_xd does: log in, start measuring, run; a device that
        // refuses any of these may still stream, so only the stream's own
        // acknowledgement decides.
        if self.login().is_ok() {
            for method in [Command::start_measurement(), Command::run()] {
                let _ = self.request(&method, "sMN", |r| match r {
                    Reply::MethodAck { .. } => Some(Ok(())),
                    _ => None,
                });
            }
        }
        match self.enable_stream(true) {
            Err(DeviceError::Refused { message, .. })
                if !self.logged_in && message.starts_with(&format!("sFA {ACCESS_DENIED:X}:")) =>
            {
                self.login()?;
                self.enable_stream(true)
            }
            other => other,
        }
    }

    fn next_frame(&mut self) -> Result<LiveFrame, DeviceError> {
        let timeout = self.timeouts.stream;
        let scan = self.await_reply(
            "the next scan (sSN LMDscandata)",
            timeout,
            &mut |r| match r {
                Reply::ScanData(scan) => Some(Ok(scan)),
                _ => None,
            },
        )?;
        self.live_frame(&scan)
    }

    fn poll_frame(&mut self) -> Result<LiveFrame, DeviceError> {
        let scan = self.request(&Command::poll_scan(), "sRN LMDscandata", |r| match r {
            Reply::ScanData(scan) => Some(Ok(scan)),
            _ => None,
        })?;
        self.live_frame(&scan)
    }

    fn stop_stream(&mut self) -> Result<(), DeviceError> {
        self.send(&Command::stop_stream())?;
        let _ = self.await_reply("sEN LMDscandata 0", Duration::from_millis(500), &mut |r| {
            matches!(r, Reply::EventAck { .. }).then_some(Ok(()))
        });
        Ok(())
    }

    fn decode_errors(&self) -> u64 {
        let s = self.deframer.stats();
        s.bad_checksums + s.truncated + s.oversize + self.bad_replies
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn range_limits_follow_the_model() {
        assert_eq!(super::range_limits_m("LMS10x_8"), (0.5, 20.0));
        assert_eq!(super::range_limits_m("TiM561"), (0.05, 25.0));
        assert_eq!(super::range_limits_m("LMS511"), (0.7, 80.0));
        assert_eq!(super::range_limits_m("LMS151"), (0.5, 50.0));
    }
}
