//! A whole working session in one JSON file: where the captures come from,
//! the rough pose, the settings, and per capture the hand-edited assignment
//! and the chosen closed-form root. The GUI saves and restores it; nothing
//! here knows about the GUI.
//!
//! ```json
//! {"version": 1,
//!  "captures": [{"source": {"dir": "placement_1"}, "assignment": null, "forced_root": null}],
//!  "rough": {"pose": {"xyz_m": [-0.31, -0.015, 0.96], "rpy_rad": [0.017, 0.497, 0.017]},
//!            "file": "rough.json"},
//!  "settings": {"segment": {...}, "z": {"policy": "rough", "measured_m": 0.95},
//!               "min_points_per_face": 10}}
//! ```

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::assign::DraftAssignment;
use crate::geometry::Pose;
use crate::io::capture_dir::{read_scan_file, LoadedCapture};
use crate::refine::RefineMode;
use crate::scan::{Capture, Scan, SensorRole};
use crate::segment::SegmentParams;
use crate::solve::ZPolicy;
use crate::{Error, Result};

/// The session file version this build writes and reads.
pub const SESSION_VERSION: u32 = 1;

/// Where a capture's scans come from.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum CaptureSource {
    /// A capture directory (`positioning.json|csv`, `acquisition.json|csv`, `assignment.json`).
    Dir { dir: PathBuf },
    /// Two scan files.
    Files {
        positioning: PathBuf,
        acquisition: PathBuf,
    },
}

impl CaptureSource {
    /// A short name: the directory's (or the positioning file's parent's) last component.
    pub fn name(&self) -> String {
        let path = match self {
            CaptureSource::Dir { dir } => dir.as_path(),
            CaptureSource::Files { positioning, .. } => positioning.parent().unwrap_or(positioning),
        };
        path.file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_else(|| path.display().to_string())
    }

    /// The path(s) it is read from, for messages.
    pub fn describe(&self) -> String {
        match self {
            CaptureSource::Dir { dir } => dir.display().to_string(),
            CaptureSource::Files {
                positioning,
                acquisition,
            } => {
                format!("{} + {}", positioning.display(), acquisition.display())
            }
        }
    }
}

/// Loads a capture from its source with the core's loaders. Two scan files
/// are refused as swapped when a file's `sensor` field names the other
/// lidar; they have no assignment file.
pub fn load_capture_source(source: &CaptureSource) -> Result<LoadedCapture> {
    load_capture_source_reporting(source, &mut |_| {})
}

/// [`load_capture_source`], calling `reading` with each file before it is
/// read: the one loader of the CLI and the GUI (which shows the progress).
pub fn load_capture_source_reporting(
    source: &CaptureSource,
    reading: &mut dyn FnMut(&Path),
) -> Result<LoadedCapture> {
    match source {
        CaptureSource::Dir { dir } => super::capture_dir::load_capture_dir_reporting(dir, reading),
        CaptureSource::Files {
            positioning,
            acquisition,
        } => {
            reading(positioning);
            let p = read_role_file(positioning, SensorRole::Positioning)?;
            reading(acquisition);
            let a = read_role_file(acquisition, SensorRole::Acquisition)?;
            Ok(LoadedCapture {
                dir: positioning
                    .parent()
                    .map(Path::to_path_buf)
                    .unwrap_or_default(),
                capture: Capture {
                    positioning: p,
                    acquisition: a,
                },
                assignment: None,
            })
        }
    }
}

/// Reads one scan file meant as `role`'s.
pub fn read_role_file(path: &Path, role: SensorRole) -> Result<Scan> {
    let scan = read_scan_file(path)?;
    match scan.sensor {
        Some(sensor) if sensor != role => Err(Error::format(
            path,
            format!("says \"sensor\": \"{sensor}\" but was given as the {role} file; the files look swapped"),
        )),
        _ => Ok(scan),
    }
}

/// One capture of the session.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SessionCapture {
    pub source: CaptureSource,
    /// The hand-edited assignment; `None` uses the capture's
    /// `assignment.json` or the automatic suggestion.
    #[serde(default)]
    pub assignment: Option<DraftAssignment>,
    /// The closed-form root chosen by hand (0-based); `None` lets the solver choose.
    #[serde(default)]
    pub forced_root: Option<usize>,
    /// Left out of the joint solve and the export ("use in solve" off).
    #[serde(default)]
    pub excluded: bool,
    /// The operator had solved it: solved again on restore.
    #[serde(default)]
    pub solved: bool,
}

/// The rough pose (`positioning_from_acquisition`, m and rad).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SessionRough {
    pub pose: Pose,
}

/// How z is fixed, with the measured value kept even while unused.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SessionZ {
    /// `"rough"` or `"measured"`.
    pub policy: ZChoice,
    /// The measured z (m), if one was typed.
    #[serde(default)]
    pub measured_m: Option<f64>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum ZChoice {
    #[default]
    Rough,
    Measured,
}

impl SessionZ {
    /// The solver's policy; `None` when "measured" is chosen without a value.
    pub fn policy(&self) -> Option<ZPolicy> {
        match (self.policy, self.measured_m) {
            (ZChoice::Rough, _) => Some(ZPolicy::Rough),
            (ZChoice::Measured, Some(z)) => Some(ZPolicy::Measured(z)),
            (ZChoice::Measured, None) => None,
        }
    }
}

impl Default for SessionZ {
    fn default() -> Self {
        SessionZ {
            policy: ZChoice::Rough,
            measured_m: None,
        }
    }
}

/// Settings shared by every capture.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct SessionSettings {
    pub segment: SegmentParams,
    pub z: SessionZ,
    pub min_points_per_face: usize,
    /// The joint refinement's mode: level (the paper's) or 6-DoF (tilted target).
    #[serde(default)]
    pub mode: RefineMode,
    /// Estimate each lidar's range offset in the joint refinement.
    #[serde(default)]
    pub estimate_range_offsets: bool,
}

impl Default for SessionSettings {
    fn default() -> Self {
        SessionSettings {
            segment: SegmentParams::default(),
            z: SessionZ::default(),
            min_points_per_face: crate::solve::SolveSettings::default().min_points_per_face,
            mode: RefineMode::default(),
            estimate_range_offsets: false,
        }
    }
}

/// A whole session.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Session {
    pub version: u32,
    pub captures: Vec<SessionCapture>,
    /// `None` until a rough pose is given.
    #[serde(default)]
    pub rough: Option<SessionRough>,
    /// The rough pose file, if the pose came from one.
    #[serde(default)]
    pub rough_file: Option<PathBuf>,
    #[serde(default)]
    pub settings: SessionSettings,
    /// Index of the capture shown.
    #[serde(default)]
    pub selected: Option<usize>,
    /// TF frame names for the ROS exports (parent, child); `None`: the defaults.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub export_frames: Option<SessionFrames>,
}

/// The parent and child frame names of the exported transform.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct SessionFrames {
    pub parent: String,
    pub child: String,
}

impl Default for Session {
    fn default() -> Self {
        Session {
            version: SESSION_VERSION,
            captures: Vec::new(),
            rough: None,
            rough_file: None,
            export_frames: None,
            settings: SessionSettings::default(),
            selected: None,
        }
    }
}

fn check_session(s: &Session) -> std::result::Result<(), String> {
    if s.version != SESSION_VERSION {
        return Err(format!(
            "session version {} is not supported (this build reads version {SESSION_VERSION})",
            s.version
        ));
    }
    if let Some(rough) = &s.rough {
        let p = rough.pose;
        if p.xyz_m
            .iter()
            .chain(p.rpy_rad.iter())
            .any(|v| !v.is_finite())
        {
            return Err("rough pose must be finite numbers".into());
        }
    }
    if let Some(z) = s.settings.z.measured_m {
        if !z.is_finite() {
            return Err("measured z must be a finite number".into());
        }
    }
    let seg = &s.settings.segment;
    if !(seg.h0_m.is_finite() && seg.h0_m > 0.0) {
        return Err(format!(
            "segment.h0_m must be a positive number of metres, got {}",
            seg.h0_m
        ));
    }
    if let Some(i) = s.selected {
        if i >= s.captures.len() {
            return Err(format!(
                "selected capture {i} does not exist ({} captures)",
                s.captures.len()
            ));
        }
    }
    Ok(())
}

/// Parses a session file's text.
pub fn parse_session(text: &str) -> std::result::Result<Session, String> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let session: Session =
        serde_json::from_str(text).map_err(|e| format!("invalid session JSON: {e}"))?;
    check_session(&session)?;
    Ok(session)
}

/// The session as pretty JSON.
pub fn session_to_json(session: &Session) -> std::result::Result<String, String> {
    check_session(session)?;
    serde_json::to_string_pretty(session).map_err(|e| format!("cannot encode session: {e}"))
}

/// Reads a session file; errors name the file.
pub fn read_session(path: &Path) -> Result<Session> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    parse_session(&text).map_err(|m| Error::format(path, m))
}

/// Writes a session file atomically.
pub fn write_session(path: &Path, session: &Session) -> Result<()> {
    let text = session_to_json(session)
        .map_err(|m| Error::format(path, format!("refusing to write: {m}")))?;
    crate::io::write_atomic(path, text.as_bytes())
}

#[cfg(test)]
#[path = "session_tests.rs"]
mod tests;
