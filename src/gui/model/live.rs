//! The model's live lidars: applying [`LiveCommand`]s to the core's
//! `device::rig::LiveRig` (the CLI's `record` drives the same type), and
//! each frame copying its snapshot into the state. The rig runs on its own
//! threads; nothing here waits on a device.

use std::path::PathBuf;
use std::sync::Arc;

use super::Model;
use crate::device::rig::{LiveRig, RigConfig, RigSnapshot};
use crate::device::url::DeviceUrl;
use crate::gui::command::LiveCommand;
use crate::io::session::CaptureSource;

/// What the live panel shows.
#[derive(Debug, Clone, Default)]
pub struct LiveState {
    /// The URLs connected (positioning, acquisition); `None` per role when not asked for.
    pub connected: Option<(Option<String>, Option<String>)>,
    /// The rig's latest snapshot (status, newest frames with segments, capture progress), shared with the rig.
    pub snapshot: Arc<RigSnapshot>,
    /// Serial ports found on this machine (for the Hokuyo list).
    pub serial_ports: Vec<String>,
    /// The last connection or capture error, in words.
    pub error: Option<String>,
    /// The last capture recorded (its directory is loaded as a capture).
    pub last_capture: Option<PathBuf>,
    /// Counts captures, for the next directory's name.
    pub captures_done: usize,
}

impl LiveState {
    pub fn is_connected(&self) -> bool {
        self.connected.is_some()
    }

    pub fn capturing(&self) -> bool {
        self.snapshot.capture.is_some()
    }
}

/// The parts of the model that hold the rig (not cloneable, so not in the state).
#[derive(Default)]
pub struct LiveHandle {
    pub(super) rig: Option<LiveRig>,
}

impl Model {
    pub(super) fn apply_live(&mut self, command: LiveCommand) {
        let live = &mut self.state.live;
        match command {
            LiveCommand::Connect {
                positioning,
                acquisition,
            } => {
                self.live.rig = None; // its threads stop on their own
                live.error = None;
                let parse = |text: &Option<String>| -> Result<Option<DeviceUrl>, String> {
                    match text.as_deref().map(str::trim).filter(|t| !t.is_empty()) {
                        Some(t) => DeviceUrl::parse(t).map(Some).map_err(|e| e.to_string()),
                        None => Ok(None),
                    }
                };
                let urls = parse(&positioning).and_then(|p| Ok((p, parse(&acquisition)?)));
                let (p, a) = match urls {
                    Ok((None, None)) => {
                        live.error = Some("give at least one lidar's address".into());
                        return;
                    }
                    Ok(urls) => urls,
                    Err(e) => {
                        live.error = Some(e);
                        return;
                    }
                };
                if p.is_some() && p == a {
                    live.error = Some("both roles name the same device".into());
                    return;
                }
                let names = (
                    p.as_ref().map(|u| u.to_string()),
                    a.as_ref().map(|u| u.to_string()),
                );
                match LiveRig::start(RigConfig::new(p, a)) {
                    Ok(rig) => {
                        self.live.rig = Some(rig);
                        live.connected = Some(names);
                        live.snapshot = Arc::default();
                    }
                    Err(e) => live.error = Some(format!("cannot start the device threads: {e}")),
                }
            }
            LiveCommand::Disconnect => {
                self.live.rig = None;
                live.connected = None;
                live.snapshot = Arc::default();
            }
            LiveCommand::Capture { frames, dir } => match &self.live.rig {
                Some(rig) => {
                    live.error = None;
                    rig.capture(dir, frames);
                }
                None => live.error = Some("connect the lidars first".into()),
            },
            LiveCommand::CancelCapture => {
                if let Some(rig) = &self.live.rig {
                    rig.cancel_capture();
                }
            }
            LiveCommand::ListSerialPorts => {
                live.serial_ports = crate::device::link::serial_ports();
            }
        }
    }

    /// Copies the rig's snapshot and takes a finished capture, which is
    /// then loaded like any capture directory. Whether a capture ended (the
    /// app repaints at the live rate anyway while connected).
    pub(super) fn poll_live(&mut self) -> bool {
        let Some(rig) = &self.live.rig else {
            return false;
        };
        self.state.live.snapshot = rig.snapshot();
        let Some(outcome) = rig.take_finished() else {
            return false;
        };
        match outcome {
            Ok(recorded) => {
                let live = &mut self.state.live;
                live.captures_done += 1;
                live.last_capture = Some(recorded.dir.clone());
                let verdict = if recorded.is_static() {
                    "static"
                } else {
                    "NOT static: the target or the rig moved"
                };
                let text = format!(
                    "recorded {} ({} + {} frames, {verdict})",
                    recorded.dir.display(),
                    recorded.frames.0,
                    recorded.frames.1
                );
                if recorded.is_static() {
                    self.state.info(text);
                } else {
                    self.state.error(text);
                }
                self.load_capture(CaptureSource::Dir { dir: recorded.dir }, None, None);
            }
            Err(e) => {
                self.state.live.error = Some(e.clone());
                self.state.error(e);
            }
        }
        true
    }
}
