//! Both lidars live: a `lidar-rig` thread drains each device's queue,
//! keeps its newest frame with the live segmentation (the core's
//! `SensorView`, as for any capture) and, on request, records N frames of
//! both into a capture directory. The CLI's `record` and the GUI's
//! connection panel both drive this one type; front ends only read
//! snapshots and send commands, so none of them ever waits on a device.

use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{channel, Receiver, Sender};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use super::live::{LiveDevice, LiveOptions, LiveStatus};
use super::record::{CaptureRecorder, RecordedCapture, RecordedLidar};
use super::url::DeviceUrl;
use super::LiveFrame;
use crate::pipeline::SensorView;
use crate::scan::{Scan, SensorRole};
use crate::segment::SegmentParams;

/// What to run.
#[derive(Debug, Clone)]
pub struct RigConfig {
    pub positioning: Option<DeviceUrl>,
    pub acquisition: Option<DeviceUrl>,
    pub options: LiveOptions,
    pub segment: SegmentParams,
    /// How often each lidar's newest frame is segmented for display (0: never).
    pub view_hz: f64,
    /// A capture with no new frame from a lidar for this long is abandoned.
    pub capture_stall: Duration,
}

impl RigConfig {
    pub fn new(positioning: Option<DeviceUrl>, acquisition: Option<DeviceUrl>) -> Self {
        RigConfig {
            positioning,
            acquisition,
            options: LiveOptions::default(),
            segment: SegmentParams::default(),
            view_hz: 10.0,
            capture_stall: Duration::from_secs(10),
        }
    }
}

/// A lidar's newest frame and its segmentation.
#[derive(Debug, Clone)]
pub struct LiveView {
    pub frame: LiveFrame,
    pub view: SensorView,
}

/// A capture under way.
#[derive(Debug, Clone, PartialEq)]
pub struct CaptureProgress {
    pub dir: PathBuf,
    pub frames_wanted: usize,
    /// Frames written: (positioning, acquisition).
    pub counts: (usize, usize),
}

impl CaptureProgress {
    pub fn fraction(&self) -> f64 {
        self.counts.0.min(self.counts.1) as f64 / self.frames_wanted.max(1) as f64
    }
}

/// What a front end reads: cheap to clone (views are shared).
#[derive(Debug, Clone, Default)]
pub struct RigSnapshot {
    pub status: [Option<LiveStatus>; 2],
    pub views: [Option<Arc<LiveView>>; 2],
    pub capture: Option<CaptureProgress>,
}

impl RigSnapshot {
    pub fn status(&self, role: SensorRole) -> Option<&LiveStatus> {
        self.status[role.index()].as_ref()
    }
    pub fn view(&self, role: SensorRole) -> Option<&Arc<LiveView>> {
        self.views[role.index()].as_ref()
    }
}

const ROLES: [SensorRole; 2] = [SensorRole::Positioning, SensorRole::Acquisition];

enum RigCommand {
    Capture { dir: PathBuf, frames: usize },
    CancelCapture,
}

/// How often the devices' status is copied into the published snapshot
/// (capture progress rides along; new views are published as they come).
const STATUS_PERIOD: Duration = Duration::from_millis(100);

#[derive(Default)]
struct Shared {
    /// Replaced, never edited: a front end's copy is one `Arc` clone.
    snapshot: Arc<RigSnapshot>,
    finished: Vec<Result<RecordedCapture, String>>,
}

/// The running rig.
pub struct LiveRig {
    configured: usize,
    shared: Arc<Mutex<Shared>>,
    commands: Sender<RigCommand>,
    stop: Arc<AtomicBool>,
    thread: Option<JoinHandle<()>>,
}

impl LiveRig {
    /// Starts a thread per configured lidar and the rig's own thread.
    pub fn start(config: RigConfig) -> std::io::Result<LiveRig> {
        let mut devices: [Option<LiveDevice>; 2] = [None, None];
        for (role, url) in [
            (SensorRole::Positioning, &config.positioning),
            (SensorRole::Acquisition, &config.acquisition),
        ] {
            if let Some(url) = url {
                devices[role.index()] = Some(LiveDevice::start(url.clone(), role, config.options)?);
            }
        }
        let devices_configured = devices.iter().flatten().count();
        let shared = Arc::new(Mutex::new(Shared::default()));
        let stop = Arc::new(AtomicBool::new(false));
        let (tx, rx) = channel();
        let thread = {
            let shared = Arc::clone(&shared);
            let stop = Arc::clone(&stop);
            std::thread::Builder::new()
                .name("lidar-rig".into())
                .spawn(move || run(devices, &config, &shared, &stop, &rx))?
        };
        Ok(LiveRig {
            configured: devices_configured,
            shared,
            commands: tx,
            stop,
            thread: Some(thread),
        })
    }

    /// The latest published state (status about every 0.1 s, views as segmented).
    pub fn snapshot(&self) -> Arc<RigSnapshot> {
        self.shared
            .lock()
            .map(|s| Arc::clone(&s.snapshot))
            .unwrap_or_default()
    }

    /// Waits until every configured lidar streams; the error names the one
    /// that does not, with its state and last error.
    pub fn wait_streaming(&self, timeout: Duration) -> Result<(), String> {
        let deadline = Instant::now() + timeout;
        loop {
            let snapshot = self.snapshot();
            let waiting: Vec<&LiveStatus> = snapshot
                .status
                .iter()
                .flatten()
                .filter(|s| s.state != super::live::LinkState::Streaming)
                .collect();
            let configured = self.configured;
            let seen = snapshot.status.iter().flatten().count();
            if waiting.is_empty() && seen == configured {
                return Ok(());
            }
            if Instant::now() >= deadline {
                let words: Vec<String> = waiting
                    .iter()
                    .map(|s| {
                        format!(
                            "{} lidar {}: {}{}",
                            s.role.map(|r| r.name()).unwrap_or("a"),
                            s.url,
                            s.state.words(),
                            s.last_error
                                .as_ref()
                                .map(|e| format!(" (last error: {e})"))
                                .unwrap_or_default()
                        )
                    })
                    .collect();
                return Err(format!(
                    "not streaming after {:.0} s: {}",
                    timeout.as_secs_f64(),
                    if words.is_empty() {
                        "starting".into()
                    } else {
                        words.join("; ")
                    }
                ));
            }
            std::thread::sleep(Duration::from_millis(20));
        }
    }

    /// Starts recording `frames` frames of each lidar into `dir`.
    pub fn capture(&self, dir: PathBuf, frames: usize) {
        let _ = self.commands.send(RigCommand::Capture { dir, frames });
    }

    pub fn cancel_capture(&self) {
        let _ = self.commands.send(RigCommand::CancelCapture);
    }

    /// The outcome of a finished (or failed) capture, once.
    pub fn take_finished(&self) -> Option<Result<RecordedCapture, String>> {
        self.shared.lock().ok().and_then(|mut s| {
            if s.finished.is_empty() {
                None
            } else {
                Some(s.finished.remove(0))
            }
        })
    }

    /// Stops every thread and waits for the rig's (device threads end within their timeouts).
    pub fn stop(mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

impl Drop for LiveRig {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
    }
}

struct Capturing {
    recorder: CaptureRecorder,
    /// When each lidar last added a frame it still needed.
    last_progress: [Instant; 2],
    counts: (usize, usize),
}

fn run(
    devices: [Option<LiveDevice>; 2],
    config: &RigConfig,
    shared: &Mutex<Shared>,
    stop: &AtomicBool,
    commands: &Receiver<RigCommand>,
) {
    let mut capturing: Option<Capturing> = None;
    let mut finishing: Vec<JoinHandle<Result<RecordedCapture, String>>> = Vec::new();
    let mut newest: [Option<LiveFrame>; 2] = [None, None];
    let mut last_view: [Option<Instant>; 2] = [None, None];
    let view_period = (config.view_hz > 0.0).then(|| Duration::from_secs_f64(1.0 / config.view_hz));
    // What is published, kept here and copied out when it changes.
    let mut current = RigSnapshot::default();
    let mut last_status: Option<Instant> = None;
    while !stop.load(Ordering::Relaxed) {
        let mut outcomes: Vec<Result<RecordedCapture, String>> = Vec::new();
        let mut finish = |result| outcomes.push(result);
        while let Ok(command) = commands.try_recv() {
            match command {
                RigCommand::Capture { dir, frames } => {
                    if capturing.is_some() {
                        finish(Err("a capture is already running".into()));
                        continue;
                    }
                    match start_capture(&devices, dir, frames) {
                        Ok(recorder) => {
                            capturing = Some(Capturing {
                                recorder,
                                last_progress: [Instant::now(); 2],
                                counts: (0, 0),
                            })
                        }
                        Err(e) => finish(Err(e)),
                    }
                }
                RigCommand::CancelCapture => {
                    if let Some(c) = capturing.take() {
                        finish(Err(format!(
                            "capture cancelled; {} holds the {} + {} frames recorded",
                            c.recorder.dir().display(),
                            c.counts.0,
                            c.counts.1
                        )));
                    }
                }
            }
        }
        let mut any = false;
        let mut failed: Option<String> = None;
        for role in ROLES {
            let Some(device) = &devices[role.index()] else {
                continue;
            };
            while let Some(frame) = device.try_recv() {
                any = true;
                if let Some(c) = &mut capturing {
                    let before = c.counts;
                    match c.recorder.append(role, &frame) {
                        Ok(_) => {
                            c.counts = c.recorder.counts();
                            if c.counts != before {
                                c.last_progress[role.index()] = Instant::now();
                            }
                        }
                        Err(e) => failed = Some(e.to_string()),
                    }
                }
                newest[role.index()] = Some(frame);
            }
        }
        if let Some(c) = &capturing {
            let wanted = c.recorder.frames_wanted();
            let short = [c.counts.0 < wanted, c.counts.1 < wanted];
            if let Some(role) = ROLES.into_iter().find(|&r| {
                short[r.index()] && c.last_progress[r.index()].elapsed() > config.capture_stall
            }) {
                failed = Some(format!(
                    "capture stalled: the {role} lidar sent no frame for {:.0} s; {} holds the {} + {} frames recorded",
                    config.capture_stall.as_secs_f64(),
                    c.recorder.dir().display(),
                    c.counts.0,
                    c.counts.1
                ));
            }
        }
        if let Some(message) = failed {
            capturing = None;
            finish(Err(message));
        }
        if capturing.as_ref().is_some_and(|c| c.recorder.is_done()) {
            if let Some(c) = capturing.take() {
                // Reading the capture back and checking it takes a while
                // for long captures: not on this thread, which feeds the views.
                finishing.push(std::thread::spawn(move || {
                    c.recorder.finish().map_err(|e| e.to_string())
                }));
            }
        }
        let (ended, running): (Vec<_>, Vec<_>) = std::mem::take(&mut finishing)
            .into_iter()
            .partition(|h| h.is_finished());
        finishing = running;
        for handle in ended {
            finish(
                handle
                    .join()
                    .unwrap_or_else(|_| Err("the capture could not be completed".into())),
            );
        }
        let mut views: [Option<Arc<LiveView>>; 2] = [None, None];
        if let Some(period) = view_period {
            for role in ROLES {
                let k = role.index();
                if last_view[k].is_some_and(|t| t.elapsed() < period) {
                    continue;
                }
                if let Some(frame) = newest[k].take() {
                    last_view[k] = Some(Instant::now());
                    let scan = Scan {
                        sensor: Some(role),
                        model: None,
                        frames: vec![frame.frame.clone()],
                    };
                    views[k] = Some(Arc::new(LiveView {
                        view: SensorView::new(&scan, &config.segment),
                        frame,
                    }));
                }
            }
        }
        let capture_shown = capturing.is_some() || !finishing.is_empty();
        let status_due = last_status.is_none_or(|t| t.elapsed() >= STATUS_PERIOD);
        let changed = status_due
            || views.iter().any(Option::is_some)
            || capture_shown != current.capture.is_some()
            || !outcomes.is_empty();
        if status_due {
            last_status = Some(Instant::now());
            for role in ROLES {
                let k = role.index();
                current.status[k] = devices[k].as_ref().map(LiveDevice::status);
            }
        }
        if changed {
            for (k, view) in views.into_iter().enumerate() {
                if view.is_some() {
                    current.views[k] = view;
                }
            }
            // While a finished capture is checked, its last progress stays shown.
            current.capture = match &capturing {
                Some(c) => Some(CaptureProgress {
                    dir: c.recorder.dir().to_path_buf(),
                    frames_wanted: c.recorder.frames_wanted(),
                    counts: c.counts,
                }),
                None if capture_shown => current.capture.take(),
                None => None,
            };
            if let Ok(mut s) = shared.lock() {
                s.snapshot = Arc::new(current.clone());
                s.finished.extend(outcomes);
            }
        }
        if !any {
            std::thread::sleep(Duration::from_millis(5));
        }
    }
    for handle in finishing {
        if let (Ok(done), Ok(mut s)) = (handle.join(), shared.lock()) {
            s.finished.push(done);
        }
    }
    // Joined here, off every front end's thread, so the ports are free once the rig has ended.
    for device in devices.into_iter().flatten() {
        device.stop();
    }
}

fn start_capture(
    devices: &[Option<LiveDevice>; 2],
    dir: PathBuf,
    frames: usize,
) -> Result<CaptureRecorder, String> {
    if frames == 0 {
        return Err("a capture needs at least 1 frame".into());
    }
    let mut lidars = Vec::with_capacity(2);
    for role in ROLES {
        let device = devices[role.index()]
            .as_ref()
            .ok_or_else(|| format!("no {role} lidar is connected"))?;
        let status = device.status();
        match (status.info, status.settings) {
            (Some(info), Some(settings)) if status.state == super::live::LinkState::Streaming => {
                lidars.push(RecordedLidar {
                    url: status.url,
                    info,
                    settings,
                })
            }
            _ => {
                return Err(format!(
                    "the {role} lidar ({}) is not streaming yet: {}{}",
                    status.url,
                    status.state.words(),
                    status
                        .last_error
                        .map(|e| format!(" (last error: {e})"))
                        .unwrap_or_default()
                ))
            }
        }
    }
    let acquisition = lidars.pop().ok_or("no acquisition lidar")?;
    let positioning = lidars.pop().ok_or("no positioning lidar")?;
    CaptureRecorder::create(&dir, positioning, acquisition, frames).map_err(|e| e.to_string())
}
