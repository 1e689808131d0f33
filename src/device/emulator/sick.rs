//! An emulated SICK LMS111 on a TCP port, speaking CoLa-A or CoLa-B:
//! `DeviceIdent`, `SerialNumber`, `FirmwareVersion`, `LMPscancfg`,
//! `SetAccessMode`, `sEN LMDscandata 1/0` (the stream at the configured
//! rate) and `sRN LMDscandata` (one scan).

use std::io::{Read, Write};
use std::net::{TcpListener, TcpStream};
use std::sync::atomic::{AtomicBool, Ordering};

use std::time::{Duration, Instant};

use super::{
    serve_connections, EmulatorConfig, EmulatorHandle, EmulatorStats, Faults, GARBAGE, TICK,
};
use crate::device::cola::{
    self, ColaProtocol, Command, Deframer, DeviceIdent, LmdCounters, LmdScan, Reply, ScanConfig,
    Sector,
};

/// The password of the "authorised client" level (SICK's documented default).
const CLIENT_PASSWORD: u32 = 0xF472_4744;
/// `sFA` code: access denied.
const ACCESS_DENIED: u16 = 1;
/// `sFA` code: unknown variable or method.
const UNKNOWN_INDEX: u16 = 2;

struct Lms {
    config: EmulatorConfig,
    protocol: ColaProtocol,
    started: Instant,
    telegrams: u16,
    scans: u16,
    frame: usize,
}

impl Lms {
    fn scan(&mut self) -> LmdScan {
        let frames = &self.config.frames;
        let frame = frames
            .get(self.frame % frames.len().max(1))
            .cloned()
            .unwrap_or_else(|| crate::scan::ScanFrame {
                stamp_s: None,
                angle_min_rad: -135f64.to_radians(),
                angle_increment_rad: 0.5f64.to_radians(),
                range_min_m: 0.5,
                range_max_m: 20.0,
                ranges_m: vec![f64::NAN; 541],
                intensities: None,
                time_increment_s: None,
            });
        self.frame += 1;
        self.telegrams = self.telegrams.wrapping_add(1);
        self.scans = self.scans.wrapping_add(1);
        let micros = self.started.elapsed().as_micros() as u64;
        LmdScan::from_frame(
            &frame,
            LmdCounters {
                serial_number: self.config.serial.parse().unwrap_or(1),
                telegram_counter: self.telegrams,
                scan_counter: self.scans,
                time_since_startup_us: micros as u32,
                time_of_transmission_us: micros.wrapping_add(300) as u32,
                scan_frequency_hz: self.config.rate_hz,
                ..LmdCounters::default()
            },
        )
    }

    /// The next recorded telegram payload, if the emulator replays a recording.
    fn recorded_scan(&mut self) -> Option<Vec<u8>> {
        let recorded = &self.config.recorded;
        let payload = recorded.get(self.frame % recorded.len().max(1))?.clone();
        self.frame += 1;
        Some(payload)
    }

    /// The next streamed scan, framed: recorded bytes as they are, or a scan of the next frame.
    fn next_scan_telegram(&mut self) -> Vec<u8> {
        match self.recorded_scan() {
            Some(payload) => cola::frame(self.protocol, &payload),
            None => {
                let scan = self.scan();
                self.framed(&Reply::ScanData(Box::new(scan)))
            }
        }
    }

    fn reply(&mut self, command: Command, logged_in: &mut bool, streaming: &mut bool) -> Reply {
        match command {
            Command::SetAccessMode { level, password } => {
                let granted = level == 3 && password == CLIENT_PASSWORD;
                *logged_in |= granted;
                Reply::AccessMode { granted }
            }
            Command::EnableEvent { name, on } if name == "LMDscandata" => {
                if self.config.login_required && !*logged_in {
                    return Reply::DeviceError {
                        code: ACCESS_DENIED,
                    };
                }
                *streaming = on;
                Reply::EventAck { name, on }
            }
            Command::ReadVariable(name) => match name.as_str() {
                "DeviceIdent" => Reply::DeviceIdent(DeviceIdent {
                    name: "LMS10x_8 (emulated LMS111)".into(),
                    version: "V1.80".into(),
                }),
                "SerialNumber" => Reply::SerialNumber(self.config.serial.clone()),
                "FirmwareVersion" => Reply::FirmwareVersion("V1.80".into()),
                "LMPscancfg" => Reply::ScanConfig(ScanConfig {
                    frequency_hz: self.config.rate_hz,
                    active_sectors: 1,
                    sectors: vec![Sector {
                        resolution_rad: 0.5f64.to_radians(),
                        start_rad_device: (-45f64).to_radians(),
                        stop_rad_device: 225f64.to_radians(),
                    }],
                }),
                "LMDscandata" => match self.recorded_scan() {
                    // A poll answers with `sRA`; a recording holds `sSN` telegrams.
                    Some(payload) => match cola::parse_reply(self.protocol, &payload) {
                        Ok(reply) => reply,
                        Err(_) => Reply::DeviceError {
                            code: UNKNOWN_INDEX,
                        },
                    },
                    None => Reply::ScanData(Box::new(self.scan())),
                },
                _ => Reply::DeviceError {
                    code: UNKNOWN_INDEX,
                },
            },
            Command::Method(name) => Reply::MethodAck {
                name,
                body: Vec::new(),
            },
            _ => Reply::DeviceError {
                code: UNKNOWN_INDEX,
            },
        }
    }

    fn framed(&self, reply: &Reply) -> Vec<u8> {
        cola::frame(self.protocol, &reply.encode(self.protocol))
    }
}

/// Serves one connection until it closes, `stop`, or a `drop_after` fault.
fn serve(
    stream: &mut TcpStream,
    lms: &mut Lms,
    stats: &EmulatorStats,
    stop: &AtomicBool,
    first: bool,
) {
    let mut deframer = Deframer::new(lms.protocol);
    let (mut logged_in, mut streaming) = (false, false);
    let mut buf = [0u8; 4096];
    let mut sent = 0u64;
    let period = Duration::from_secs_f64(1.0 / lms.config.rate_hz.max(0.1));
    let mut next_due = Instant::now();
    let faults = lms.config.faults;
    if stream.set_read_timeout(Some(TICK)).is_err() {
        return;
    }
    while !stop.load(Ordering::Relaxed) {
        match stream.read(&mut buf) {
            Ok(0) => return,
            Ok(n) => deframer.push(buf.get(..n).unwrap_or_default()),
            Err(e) if crate::device::link::is_timeout(&e) => {}
            Err(_) => return,
        }
        while let Some(telegram) = deframer.next_telegram() {
            let Ok(payload) = telegram else { continue };
            stats.command(String::from_utf8_lossy(&payload).into_owned());
            if faults.mute {
                continue;
            }
            let reply = match cola::parse_command(lms.protocol, &payload) {
                Ok(command) => lms.reply(command, &mut logged_in, &mut streaming),
                Err(_) => Reply::DeviceError {
                    code: UNKNOWN_INDEX,
                },
            };
            if stream.write_all(&lms.framed(&reply)).is_err() {
                return;
            }
            next_due = next_due.max(Instant::now());
        }
        if !streaming || faults.mute || Instant::now() < next_due {
            continue;
        }
        next_due += period;
        let mut bytes = lms.next_scan_telegram();
        sent += 1;
        stats.scans_sent.fetch_add(1, Ordering::Relaxed);
        if Faults::hits(faults.corrupt_every, sent) {
            let mid = bytes.len() / 2;
            if let Some(b) = bytes.get_mut(mid) {
                // CoLa-B: the XOR no longer matches; CoLa-A: not printable ASCII.
                *b = if lms.protocol == ColaProtocol::A {
                    0x01
                } else {
                    *b ^ 0x5A
                };
            }
        }
        if Faults::hits(faults.truncate_every, sent) {
            bytes.truncate(bytes.len() / 2);
        }
        if Faults::hits(faults.garbage_every, sent) && stream.write_all(GARBAGE).is_err() {
            return;
        }
        if stream.write_all(&bytes).is_err() {
            return;
        }
        if first && faults.drop_after > 0 && sent >= faults.drop_after {
            // Cut mid-telegram, as a pulled cable would.
            let _ = stream.write_all(bytes.get(..bytes.len() / 3).unwrap_or_default());
            return;
        }
    }
}

/// Serves an LMS111 on a TCP port of `bind` (e.g. `127.0.0.1:0`); the URL
/// is `sick://ADDR?protocol=cola-a|cola-b`.
pub fn serve_tcp(
    config: EmulatorConfig,
    protocol: ColaProtocol,
    bind: &str,
) -> std::io::Result<EmulatorHandle> {
    let listener = TcpListener::bind(bind)?;
    let p = match protocol {
        ColaProtocol::A => "cola-a",
        ColaProtocol::B => "cola-b",
    };
    let url = format!("sick://{}?protocol={p}", listener.local_addr()?);
    let mut lms = Lms {
        config,
        protocol,
        started: Instant::now(),
        telegrams: 0,
        scans: 0,
        frame: 0,
    };
    serve_connections(
        "emulated-lms",
        url,
        listener,
        move |stream, stats, stop, first| serve(stream, &mut lms, stats, stop, first),
    )
}
