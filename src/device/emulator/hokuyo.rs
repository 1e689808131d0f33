//! An emulated URG-04LX-UG01 speaking SCIP 2.0 (`SCIP2.0`, `VV`, `PP`,
//! `II`, `BM`, `QT`, `RS`, `GD`/`GS`, `MD`/`MS`), on a pty or a TCP port.

use std::io::{Read, Write};
use std::net::{TcpListener, TcpStream};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use super::{
    range_at, serve_connections, EmulatorConfig, EmulatorHandle, EmulatorStats, Faults, GARBAGE,
    TICK,
};
use crate::device::hokuyo::UrgParams;
use crate::device::scip_cmd::{encode_info, encode_scan, encode_status, ScipCommand};

struct Stream {
    echo: String,
    first: u32,
    last: u32,
    cluster: u32,
    three_chars: bool,
    /// Scans left (`None`: endless).
    left: Option<u32>,
    next_due: Instant,
}

/// The device's state (kept across connections, as a real URG keeps it).
struct Urg {
    config: EmulatorConfig,
    params: UrgParams,
    laser_on: bool,
    stream: Option<Stream>,
    frame: usize,
    started: Instant,
    sent_here: u64,
}

impl Urg {
    fn new(config: EmulatorConfig) -> Urg {
        Urg {
            config,
            params: UrgParams::URG_04LX,
            laser_on: false,
            stream: None,
            frame: 0,
            started: Instant::now(),
            sent_here: 0,
        }
    }

    fn period(&self) -> Duration {
        Duration::from_secs_f64(1.0 / self.config.rate_hz.max(0.1))
    }

    fn timestamp_ms(&self) -> u32 {
        (self.started.elapsed().as_millis() as u64 & 0xFF_FFFF) as u32
    }

    /// The next frame's values for steps `first..=last` in clusters (mm; 0 = no return).
    fn values(&mut self, first: u32, last: u32, cluster: u32) -> Vec<u32> {
        let frames = &self.config.frames;
        let Some(frame) = frames.get(self.frame % frames.len().max(1)) else {
            return Vec::new();
        };
        self.frame += 1;
        let p = self.params;
        let cluster = cluster.max(1);
        (first..=last)
            .step_by(cluster as usize)
            .map(|s| {
                let centre = f64::from(s) + f64::from(cluster - 1) / 2.0;
                let bearing =
                    (centre - f64::from(p.afrt)) * std::f64::consts::TAU / f64::from(p.ares);
                range_at(frame, bearing)
                    .map(|r| ((r * 1000.0).round() as u32).clamp(p.dmin_mm, p.dmax_mm))
                    .unwrap_or(0)
            })
            .collect()
    }

    fn scan_reply(
        &mut self,
        echo: &str,
        status: &str,
        first: u32,
        last: u32,
        cluster: u32,
        three: bool,
    ) -> Vec<u8> {
        let values = self.values(first, last, cluster);
        let stamp = self.timestamp_ms();
        encode_scan(echo, status, stamp, &values, if three { 3 } else { 2 })
    }

    fn reply(&mut self, line: &[u8]) -> Vec<u8> {
        let echo = String::from_utf8_lossy(line).into_owned();
        let p = self.params;
        let Some(command) = ScipCommand::parse(line) else {
            return encode_status(&echo, "0E");
        };
        match command {
            ScipCommand::Scip20 => encode_status(&echo, "0E"),
            ScipCommand::Version => encode_info(
                &echo,
                &[
                    ("VEND", "Hokuyo Automatic Co., Ltd.".into()),
                    ("PROD", "SOKUIKI Sensor URG-04LX-UG01 (emulated)".into()),
                    ("FIRM", "3.4.03(17/Dec./2012)".into()),
                    ("PROT", "SCIP 2.0".into()),
                    ("SERI", self.config.serial.clone()),
                ],
            ),
            ScipCommand::Parameters => encode_info(
                &echo,
                &[
                    ("MODL", "URG-04LX-UG01(Hokuyo Automatic Co.,Ltd.)".into()),
                    ("DMIN", p.dmin_mm.to_string()),
                    ("DMAX", p.dmax_mm.to_string()),
                    ("ARES", p.ares.to_string()),
                    ("AMIN", p.amin.to_string()),
                    ("AMAX", p.amax.to_string()),
                    ("AFRT", p.afrt.to_string()),
                    ("SCAN", p.scan_rpm.to_string()),
                ],
            ),
            ScipCommand::State => encode_info(
                &echo,
                &[
                    ("MODL", "URG-04LX-UG01".into()),
                    ("LASR", if self.laser_on { "ON" } else { "OFF" }.into()),
                    ("SCSP", "Initial(600[rpm])".into()),
                    ("MESM", "Measuring by Normal Mode".into()),
                    ("SBPS", "USB only".into()),
                    ("TIME", format!("{:06X}", self.timestamp_ms())),
                    ("STAT", "sensor is working normally".into()),
                ],
            ),
            ScipCommand::LaserOn => {
                let status = if self.laser_on { "02" } else { "00" };
                self.laser_on = true;
                encode_status(&echo, status)
            }
            ScipCommand::Quit => {
                self.laser_on = false;
                self.stream = None;
                encode_status(&echo, "00")
            }
            ScipCommand::Reset => {
                self.laser_on = false;
                self.stream = None;
                encode_status(&echo, "00")
            }
            ScipCommand::Get {
                first,
                last,
                cluster,
                three_chars,
            } => {
                if let Some(status) = self.check_range(first, last) {
                    return encode_status(&echo, status);
                }
                if !self.laser_on {
                    return encode_status(&echo, "10");
                }
                let recorded = &self.config.recorded;
                if let Some(reply) = recorded.get(self.frame % recorded.len().max(1)) {
                    if reply.starts_with(line) {
                        let reply = reply.clone();
                        self.frame += 1;
                        return reply;
                    }
                }
                self.scan_reply(&echo, "00", first, last, cluster, three_chars)
            }
            ScipCommand::Stream {
                first,
                last,
                cluster,
                count,
                three_chars,
                ..
            } => {
                if let Some(status) = self.check_range(first, last) {
                    return encode_status(&echo, status);
                }
                // MD turns the laser on by itself.
                self.laser_on = true;
                self.stream = Some(Stream {
                    echo: echo.clone(),
                    first,
                    last,
                    cluster,
                    three_chars,
                    left: (count > 0).then_some(count),
                    next_due: Instant::now(),
                });
                encode_status(&echo, "00")
            }
        }
    }

    fn check_range(&self, first: u32, last: u32) -> Option<&'static str> {
        if last > self.params.amax {
            Some("04")
        } else if last < first {
            Some("05")
        } else {
            None
        }
    }

    /// A streamed scan, when one is due; with the configured faults.
    fn due_scan(&mut self, now: Instant, stats: &EmulatorStats) -> Option<Vec<u8>> {
        let period = self.period();
        let stream = self.stream.as_mut()?;
        if now < stream.next_due {
            return None;
        }
        stream.next_due += period;
        if stream.next_due < now {
            stream.next_due = now + period;
        }
        let (echo, first, last, cluster, three) = (
            stream.echo.clone(),
            stream.first,
            stream.last,
            stream.cluster,
            stream.three_chars,
        );
        if let Some(left) = &mut stream.left {
            *left = left.saturating_sub(1);
            if *left == 0 {
                self.stream = None;
            }
        }
        let mut bytes = self.scan_reply(&echo, "99", first, last, cluster, three);
        self.sent_here += 1;
        stats.scans_sent.fetch_add(1, Ordering::Relaxed);
        let f = self.config.faults;
        let k = self.sent_here;
        if Faults::hits(f.corrupt_every, k) {
            // A data character changed: that line's checksum no longer matches.
            if let Some(b) = bytes.get_mut(40) {
                *b = if *b == b'0' { b'1' } else { b'0' };
            }
        }
        if Faults::hits(f.truncate_every, k) {
            bytes.truncate(bytes.len() / 2);
        }
        if Faults::hits(f.garbage_every, k) {
            let mut with = GARBAGE.to_vec();
            with.extend_from_slice(&bytes);
            bytes = with;
        }
        Some(bytes)
    }
}

/// A byte port an emulator serves on.
trait Port {
    /// Bytes read, `Ok(0)` when none came within `timeout`, `Err` when closed.
    fn read_for(&mut self, buf: &mut [u8], timeout: Duration) -> std::io::Result<usize>;
    fn send(&mut self, bytes: &[u8]) -> std::io::Result<()>;
}

impl Port for TcpStream {
    fn read_for(&mut self, buf: &mut [u8], timeout: Duration) -> std::io::Result<usize> {
        self.set_read_timeout(Some(timeout))?;
        match self.read(buf) {
            Ok(0) => Err(std::io::ErrorKind::UnexpectedEof.into()),
            Ok(n) => Ok(n),
            Err(e) if crate::device::link::is_timeout(&e) => Ok(0),
            Err(e) => Err(e),
        }
    }
    fn send(&mut self, bytes: &[u8]) -> std::io::Result<()> {
        self.write_all(bytes)
    }
}

#[cfg(unix)]
impl Port for super::pty::PtyMaster {
    fn read_for(&mut self, buf: &mut [u8], timeout: Duration) -> std::io::Result<usize> {
        self.read_timeout(buf, timeout)
    }
    fn send(&mut self, bytes: &[u8]) -> std::io::Result<()> {
        self.write_all(bytes)
    }
}

/// Serves one connection until it closes, `stop`, or a `drop_after` fault.
fn serve(
    port: &mut dyn Port,
    urg: &mut Urg,
    stats: &EmulatorStats,
    stop: &AtomicBool,
    first_connection: bool,
) {
    urg.sent_here = 0;
    let mut line = Vec::new();
    let mut buf = [0u8; 512];
    while !stop.load(Ordering::Relaxed) {
        let n = match port.read_for(&mut buf, TICK) {
            Ok(n) => n,
            Err(_) => return,
        };
        for &b in buf.get(..n).unwrap_or_default() {
            if b == b'\n' || b == b'\r' {
                if line.is_empty() {
                    continue;
                }
                stats.command(String::from_utf8_lossy(&line).into_owned());
                if !urg.config.faults.mute {
                    let reply = urg.reply(&line);
                    if port.send(&reply).is_err() {
                        return;
                    }
                }
                line.clear();
            } else if line.len() < 64 {
                line.push(b);
            }
        }
        if urg.config.faults.mute {
            continue;
        }
        if let Some(bytes) = urg.due_scan(Instant::now(), stats) {
            if port.send(&bytes).is_err() {
                return;
            }
            let drop_after = urg.config.faults.drop_after;
            if first_connection && drop_after > 0 && urg.sent_here >= drop_after {
                return;
            }
        }
    }
}

/// Serves a URG on a new pseudo-terminal; the handle's URL is `hokuyo:///dev/pts/N`.
#[cfg(unix)]
pub fn serve_pty(config: EmulatorConfig) -> std::io::Result<EmulatorHandle> {
    let mut master = super::pty::PtyMaster::open()?;
    let url = format!("hokuyo://{}", master.slave_path);
    let stats = Arc::new(EmulatorStats::default());
    let stop = Arc::new(AtomicBool::new(false));
    let thread = {
        let (stats, stop) = (Arc::clone(&stats), Arc::clone(&stop));
        std::thread::Builder::new()
            .name("emulated-urg".into())
            .spawn(move || {
                let mut urg = Urg::new(config);
                stats.connections.fetch_add(1, Ordering::Relaxed);
                serve(&mut master, &mut urg, &stats, &stop, false);
            })?
    };
    Ok(EmulatorHandle::new(url, stats, stop, thread))
}

/// Serves a URG on a TCP port of `bind` (e.g. `127.0.0.1:0`); the URL is `hokuyo+tcp://ADDR`.
pub fn serve_tcp(config: EmulatorConfig, bind: &str) -> std::io::Result<EmulatorHandle> {
    let listener = TcpListener::bind(bind)?;
    let url = format!("hokuyo+tcp://{}", listener.local_addr()?);
    let mut urg = Urg::new(config);
    serve_connections(
        "emulated-urg",
        url,
        listener,
        move |stream, stats, stop, first| {
            serve(stream, &mut urg, stats, stop, first);
            urg.stream = None;
        },
    )
}
