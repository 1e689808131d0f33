//! One live lidar on its own named thread: connect, identify, stream, and
//! on any failure reconnect with exponential back-off. Frames go into a
//! bounded queue with `try_send`: when the consumer is slow the frame is
//! dropped and counted, so a slow UI never stalls the driver; the driver's
//! reads time out, so a stalled device never blocks anyone else.

use std::collections::VecDeque;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{sync_channel, Receiver, TrySendError};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use super::link::Timeouts;
use super::url::DeviceUrl;
use super::{open_driver, DeviceInfo, LidarDriver, LiveFrame, ScanSettings};
use crate::scan::SensorRole;

/// How a live device runs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LiveOptions {
    pub timeouts: Timeouts,
    /// Frames held for a slow consumer before new ones are dropped.
    pub queue: usize,
    /// First and longest wait before a reconnect.
    pub backoff_min: Duration,
    pub backoff_max: Duration,
    /// Reconnect after a failure (else the thread ends with the error).
    pub reconnect: bool,
}

impl Default for LiveOptions {
    fn default() -> Self {
        LiveOptions {
            timeouts: Timeouts::default(),
            queue: 256,
            backoff_min: Duration::from_millis(250),
            backoff_max: Duration::from_secs(5),
            reconnect: true,
        }
    }
}

/// What the device's thread is doing.
#[derive(Debug, Clone, PartialEq, Default)]
pub enum LinkState {
    #[default]
    Connecting,
    Streaming,
    /// Waiting before the next connection attempt.
    Retrying {
        in_s: f64,
    },
    /// Ended (stopped, or failed with `reconnect` off).
    Stopped,
}

impl LinkState {
    pub fn words(&self) -> String {
        match self {
            LinkState::Connecting => "connecting".into(),
            LinkState::Streaming => "streaming".into(),
            LinkState::Retrying { in_s } => format!("reconnecting in {in_s:.1} s"),
            LinkState::Stopped => "stopped".into(),
        }
    }
}

/// A live device's state, counters and last error, for a status line.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct LiveStatus {
    pub url: String,
    pub role: Option<SensorRole>,
    pub state: LinkState,
    pub info: Option<DeviceInfo>,
    pub settings: Option<ScanSettings>,
    /// Frames received from the device.
    pub frames: u64,
    /// Frames dropped because the consumer's queue was full.
    pub dropped: u64,
    /// Scans the device counted that never arrived (gaps in its scan counter).
    pub missed: u64,
    /// Telegrams or replies rejected (bad checksum, truncated, garbage), over all connections.
    pub decode_errors: u64,
    /// Connections made after the first.
    pub reconnects: u64,
    /// Frames per second over the last second or so.
    pub rate_hz: f64,
    /// The last error, in words (kept after a successful reconnect, with `errors` counting them).
    pub last_error: Option<String>,
    pub errors: u64,
}

impl LiveStatus {
    /// One line: state, rate, counters, error.
    pub fn line(&self) -> String {
        let mut text = self.state.words();
        if self.state == LinkState::Streaming {
            text += &format!(" at {:.1} Hz", self.rate_hz);
        }
        text += &format!(", {} frames", self.frames);
        if self.dropped > 0 {
            text += &format!(", {} dropped", self.dropped);
        }
        if self.missed > 0 {
            text += &format!(", {} missed by the device", self.missed);
        }
        if self.decode_errors > 0 {
            text += &format!(", {} bad telegrams", self.decode_errors);
        }
        if self.reconnects > 0 {
            text += &format!(", {} reconnects", self.reconnects);
        }
        text
    }
}

/// A live lidar: its thread, its queue and its status.
pub struct LiveDevice {
    status: Arc<Mutex<LiveStatus>>,
    frames: Receiver<LiveFrame>,
    stop: Arc<AtomicBool>,
    thread: Option<JoinHandle<()>>,
}

impl LiveDevice {
    /// Starts the thread `lidar-<role>` for the device at `url`.
    pub fn start(url: DeviceUrl, role: SensorRole, options: LiveOptions) -> std::io::Result<Self> {
        let status = Arc::new(Mutex::new(LiveStatus {
            url: url.to_string(),
            role: Some(role),
            ..LiveStatus::default()
        }));
        let stop = Arc::new(AtomicBool::new(false));
        let (tx, rx) = sync_channel(options.queue.max(1));
        let thread = {
            let status = Arc::clone(&status);
            let stop = Arc::clone(&stop);
            std::thread::Builder::new()
                .name(format!("lidar-{role}"))
                .spawn(move || run(url, options, &status, &stop, tx))?
        };
        Ok(LiveDevice {
            status,
            frames: rx,
            stop,
            thread: Some(thread),
        })
    }

    pub fn status(&self) -> LiveStatus {
        self.status.lock().map(|s| s.clone()).unwrap_or_default()
    }

    /// A frame if one is waiting.
    pub fn try_recv(&self) -> Option<LiveFrame> {
        self.frames.try_recv().ok()
    }

    /// The next frame, waiting at most `timeout`.
    pub fn recv_timeout(&self, timeout: Duration) -> Option<LiveFrame> {
        self.frames.recv_timeout(timeout).ok()
    }

    /// Has the thread ended (stopped, or failed without reconnecting)?
    pub fn finished(&self) -> bool {
        self.thread.as_ref().is_none_or(|t| t.is_finished())
    }

    /// Asks the thread to stop (it ends within the link's timeouts) without waiting.
    pub fn request_stop(&self) {
        self.stop.store(true, Ordering::Relaxed);
    }

    /// Stops the thread and waits for it.
    pub fn stop(mut self) -> LiveStatus {
        self.request_stop();
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
        self.status()
    }
}

impl Drop for LiveDevice {
    fn drop(&mut self) {
        // The thread notices within its read timeout and ends on its own.
        self.request_stop();
    }
}

fn update(status: &Mutex<LiveStatus>, f: impl FnOnce(&mut LiveStatus)) {
    if let Ok(mut s) = status.lock() {
        f(&mut s);
    }
}

/// The thread: connect → stream → on error, back off and reconnect.
fn run(
    url: DeviceUrl,
    options: LiveOptions,
    status: &Mutex<LiveStatus>,
    stop: &AtomicBool,
    tx: std::sync::mpsc::SyncSender<LiveFrame>,
) {
    let mut backoff = options.backoff_min;
    let mut connections = 0u64;
    let mut errors_before = 0u64;
    while !stop.load(Ordering::Relaxed) {
        update(status, |s| s.state = LinkState::Connecting);
        let outcome = open_driver(&url, &options.timeouts).and_then(|mut driver| {
            connections += 1;
            update(status, |s| {
                s.info = Some(driver.info().clone());
                s.settings = Some(driver.settings().clone());
                s.reconnects = connections.saturating_sub(1);
            });
            driver.start_stream()?;
            update(status, |s| s.state = LinkState::Streaming);
            backoff = options.backoff_min;
            let result = stream(driver.as_mut(), status, stop, &tx, errors_before);
            errors_before += driver.decode_errors();
            if stop.load(Ordering::Relaxed) {
                let _ = driver.stop_stream();
            }
            result
        });
        if stop.load(Ordering::Relaxed) {
            break;
        }
        if let Err(e) = outcome {
            update(status, |s| {
                s.last_error = Some(e.to_string());
                s.errors += 1;
                s.rate_hz = 0.0;
            });
        }
        if !options.reconnect {
            break;
        }
        let until = Instant::now()
            .checked_add(backoff)
            .unwrap_or_else(Instant::now);
        while !stop.load(Ordering::Relaxed) {
            let left = until.saturating_duration_since(Instant::now());
            if left.is_zero() {
                break;
            }
            update(status, |s| {
                s.state = LinkState::Retrying {
                    in_s: left.as_secs_f64(),
                }
            });
            std::thread::sleep(left.min(Duration::from_millis(50)));
        }
        backoff = backoff.saturating_mul(2).min(options.backoff_max);
    }
    update(status, |s| {
        s.state = LinkState::Stopped;
        s.rate_hz = 0.0;
    });
}

/// Streams until an error or a stop; `Ok` only when stopped.
fn stream(
    driver: &mut dyn LidarDriver,
    status: &Mutex<LiveStatus>,
    stop: &AtomicBool,
    tx: &std::sync::mpsc::SyncSender<LiveFrame>,
    errors_before: u64,
) -> Result<(), super::DeviceError> {
    let mut arrivals: VecDeque<Instant> = VecDeque::with_capacity(128);
    let mut last_counter: Option<u64> = None;
    let mut previous_rate = 0.0;
    let mut settings = driver.settings().clone();
    while !stop.load(Ordering::Relaxed) {
        let frame = driver.next_frame();
        let decode_errors = errors_before + driver.decode_errors();
        let frame = match frame {
            Ok(f) => f,
            Err(e) => {
                update(status, |s| s.decode_errors = decode_errors);
                return Err(e);
            }
        };
        let now = Instant::now();
        arrivals.push_back(now);
        while arrivals
            .front()
            .is_some_and(|&t| now.duration_since(t) > Duration::from_millis(1500))
        {
            arrivals.pop_front();
        }
        // Two frames from one read share an instant: no rate until the
        // frames span 20 ms.
        let rate = match (arrivals.front(), arrivals.len()) {
            (Some(&first), n)
                if n >= 2 && now.duration_since(first) >= Duration::from_millis(20) =>
            {
                (n - 1) as f64 / now.duration_since(first).as_secs_f64()
            }
            (_, _) if arrivals.len() >= 2 => previous_rate,
            _ => 0.0,
        };
        previous_rate = rate;
        let gap = match (last_counter, frame.device_counter) {
            (Some(a), Some(b)) if b > a + 1 => b - a - 1,
            _ => 0,
        };
        last_counter = frame.device_counter.or(last_counter);
        let dropped = match tx.try_send(frame) {
            Ok(()) => 0,
            Err(TrySendError::Full(_)) => 1,
            // Nobody listens any more: stop.
            Err(TrySendError::Disconnected(_)) => return Ok(()),
        };
        // A driver may learn its geometry from the first scan.
        let changed = (driver.settings() != &settings).then(|| driver.settings().clone());
        if let Some(new) = &changed {
            settings = new.clone();
        }
        update(status, |s| {
            if let Some(new) = changed {
                s.settings = Some(new);
            }
            s.frames += 1;
            s.dropped += dropped;
            s.missed += gap;
            s.rate_hz = rate;
            s.decode_errors = decode_errors;
        });
    }
    Ok(())
}
