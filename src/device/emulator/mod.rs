//! Loopback devices that speak the real protocols, for the tests, the
//! benchmarks and `dual-lidar-calib emulate` (practise without a rig): a
//! SICK LMS1xx on a TCP port (CoLa-A or CoLa-B) and a Hokuyo URG on a
//! pseudo-terminal (as its USB CDC-ACM port would appear) or a TCP port.
//! They replay given frames (e.g. a simulated placement) at the device's
//! rate and can inject faults: garbage between telegrams, truncated and
//! corrupted telegrams, a dropped connection, silence.

pub mod hokuyo;
#[cfg(unix)]
pub mod pty;
pub mod sick;

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::Duration;

use crate::scan::ScanFrame;

/// Faults to inject (each `every` counts scans sent on a connection; 0 = never).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Faults {
    /// Garbage bytes before every k-th scan.
    pub garbage_every: u64,
    /// Every k-th scan cut off half-way (the next one follows directly).
    pub truncate_every: u64,
    /// Every k-th scan with a wrong checksum.
    pub corrupt_every: u64,
    /// Close the connection after this many scans, on the first connection only.
    pub drop_after: u64,
    /// Accept connections but never answer.
    pub mute: bool,
}

impl Faults {
    pub(crate) fn hits(every: u64, k: u64) -> bool {
        every > 0 && k > 0 && k.is_multiple_of(every)
    }
}

/// What an emulator replays and how fast.
#[derive(Debug, Clone)]
pub struct EmulatorConfig {
    /// Frames in the core's convention, replayed in a loop.
    pub frames: Vec<ScanFrame>,
    /// Scans per second while streaming (the device's own rate, or faster for tests).
    pub rate_hz: f64,
    pub faults: Faults,
    pub serial: String,
    /// A SICK that refuses `sEN LMDscandata` until `SetAccessMode` (to test the login path).
    pub login_required: bool,
    /// Recorded device bytes replayed instead of scans made from `frames`:
    /// a SICK's `LMDscandata` telegram payloads (in the emulator's dialect,
    /// sent as they are), a URG's whole `GD`/`MD` replies (sent as they
    /// are to a `GD` of the same steps).
    pub recorded: Vec<Vec<u8>>,
}

impl EmulatorConfig {
    /// Replays `frames` at `rate_hz` with no faults.
    pub fn new(frames: Vec<ScanFrame>, rate_hz: f64) -> Self {
        EmulatorConfig {
            frames,
            rate_hz,
            faults: Faults::default(),
            serial: "00000001".into(),
            login_required: false,
            recorded: Vec::new(),
        }
    }
}

/// Counters an emulator keeps, for tests.
#[derive(Debug, Default)]
pub struct EmulatorStats {
    pub connections: AtomicU64,
    pub scans_sent: AtomicU64,
    pub commands: Mutex<Vec<String>>,
}

impl EmulatorStats {
    pub fn connections(&self) -> u64 {
        self.connections.load(Ordering::Relaxed)
    }
    pub fn scans_sent(&self) -> u64 {
        self.scans_sent.load(Ordering::Relaxed)
    }
    /// The commands received, as text, in order.
    pub fn commands(&self) -> Vec<String> {
        self.commands.lock().map(|c| c.clone()).unwrap_or_default()
    }
    pub(crate) fn command(&self, text: String) {
        if let Ok(mut c) = self.commands.lock() {
            c.push(text);
        }
    }
}

/// A running emulator: where to reach it, its counters; stops on drop.
pub struct EmulatorHandle {
    /// The URL a driver opens (`sick://127.0.0.1:PORT?protocol=...`, `hokuyo:///dev/pts/N`).
    pub url: String,
    pub stats: Arc<EmulatorStats>,
    stop: Arc<AtomicBool>,
    thread: Option<JoinHandle<()>>,
}

impl EmulatorHandle {
    pub(crate) fn new(
        url: String,
        stats: Arc<EmulatorStats>,
        stop: Arc<AtomicBool>,
        thread: JoinHandle<()>,
    ) -> Self {
        EmulatorHandle {
            url,
            stats,
            stop,
            thread: Some(thread),
        }
    }

    /// Stops and waits.
    pub fn stop(mut self) {
        self.shutdown();
    }

    fn shutdown(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

impl Drop for EmulatorHandle {
    fn drop(&mut self) {
        self.shutdown();
    }
}

/// Runs `serve` for each connection to `listener`, one at a time, on a
/// thread named `name`, until the handle stops it; `serve` is told whether
/// it is the first connection (faults like `drop_after` act on that one).
pub(crate) fn serve_connections(
    name: &str,
    url: String,
    listener: std::net::TcpListener,
    mut serve: impl FnMut(&mut std::net::TcpStream, &EmulatorStats, &AtomicBool, bool) + Send + 'static,
) -> std::io::Result<EmulatorHandle> {
    listener.set_nonblocking(true)?;
    let stats = Arc::new(EmulatorStats::default());
    let stop = Arc::new(AtomicBool::new(false));
    let thread = {
        let (stats, stop) = (Arc::clone(&stats), Arc::clone(&stop));
        std::thread::Builder::new()
            .name(name.into())
            .spawn(move || {
                while !stop.load(Ordering::Relaxed) {
                    match listener.accept() {
                        Ok((mut stream, _)) => {
                            let first = stats.connections.fetch_add(1, Ordering::Relaxed) == 0;
                            let _ = stream.set_nonblocking(false);
                            let _ = stream.set_nodelay(true);
                            serve(&mut stream, &stats, &stop, first);
                        }
                        Err(_) => std::thread::sleep(TICK),
                    }
                }
            })?
    };
    Ok(EmulatorHandle::new(url, stats, stop, thread))
}

/// How long an emulator's reads block before it looks at its clock.
pub(crate) const TICK: Duration = Duration::from_millis(2);

/// The nearest beam of `frame` to `bearing` within half a step, as a range (m).
pub(crate) fn range_at(frame: &ScanFrame, bearing_rad: f64) -> Option<f64> {
    let step = frame.angle_increment_rad;
    if !(step > 0.0) {
        return None;
    }
    let k = ((bearing_rad - frame.angle_min_rad) / step).round();
    if k < 0.0 || (bearing_rad - frame.bearing_rad(k as usize)).abs() > 0.5 * step + 1e-9 {
        return None;
    }
    frame.valid_range_m(k as usize)
}

/// Garbage bytes for a fault (no STX, no magic, no LF LF).
pub(crate) const GARBAGE: &[u8] = b"\xff\xfe garbage \x7f\x01 ";

/// Where the emulated URG listens.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum UrgPort {
    /// A new pseudo-terminal (`hokuyo:///dev/pts/N`), as a USB URG appears.
    #[cfg(unix)]
    Pty,
    /// A TCP address, e.g. `127.0.0.1:0` (`hokuyo+tcp://...`).
    Tcp(String),
}

/// Both lidars of a capture as emulated devices: its positioning frames
/// from an LMS111 on `sick_bind` (at 50 Hz × `speed`), its acquisition
/// frames from a URG-04LX-UG01 on `urg` (10 Hz × `speed`).
pub fn serve_capture(
    capture: &crate::scan::Capture,
    sick_protocol: crate::device::cola::ColaProtocol,
    sick_bind: &str,
    urg: &UrgPort,
    speed: f64,
) -> std::io::Result<(EmulatorHandle, EmulatorHandle)> {
    let mut sick_config = EmulatorConfig::new(capture.positioning.frames.clone(), 50.0 * speed);
    sick_config.serial = "18090362".into();
    let mut urg_config = EmulatorConfig::new(capture.acquisition.frames.clone(), 10.0 * speed);
    urg_config.serial = "H1510998".into();
    let sick = sick::serve_tcp(sick_config, sick_protocol, sick_bind)?;
    let urg = match urg {
        #[cfg(unix)]
        UrgPort::Pty => hokuyo::serve_pty(urg_config)?,
        UrgPort::Tcp(bind) => hokuyo::serve_tcp(urg_config, bind)?,
    };
    Ok((sick, urg))
}
