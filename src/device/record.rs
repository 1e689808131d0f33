//! A live capture written to its directory frame by frame:
//!
//! ```text
//! capture/
//!   recording.json     which lidar is which device (model, serial, firmware),
//!                      its URL and scan settings, when, how many frames; at the
//!                      end: complete, counts, the static check of each lidar
//!   positioning.jsonl  one frame per line, appended as it arrives
//!   acquisition.jsonl
//! ```
//!
//! The directory loads like any capture (`io::load_capture_dir` reads
//! `.jsonl`), before `finish` too: each line is handed to the operating
//! system as it is written, so a crash of the program loses at most the
//! frame being written; `finish` makes the files durable (fsync) against a
//! power loss.

use std::path::{Path, PathBuf};

use serde::Serialize;

use super::{DeviceInfo, LiveFrame, ScanSettings};
use crate::scan::jsonl::ScanLineWriter;
use crate::scan::{check_static, Capture, Scan, SensorRole, StaticReport};
use crate::{Error, Result};

/// Name of the recording's provenance file.
pub const RECORDING_FILE: &str = "recording.json";

/// One lidar of a recording: where it was and what it said it is.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RecordedLidar {
    pub url: String,
    pub info: DeviceInfo,
    pub settings: ScanSettings,
}

/// What `finish` gives: the directory, its capture and each lidar's static check.
#[derive(Debug, Clone)]
pub struct RecordedCapture {
    pub dir: PathBuf,
    pub capture: Capture,
    pub frames: (usize, usize),
    pub static_reports: (StaticReport, StaticReport),
}

impl RecordedCapture {
    /// One line per lidar: frames and the static verdict.
    pub fn summary(&self) -> String {
        format!(
            "{}: positioning {} frames ({}), acquisition {} frames ({})",
            self.dir.display(),
            self.frames.0,
            self.static_reports.0.summary(),
            self.frames.1,
            self.static_reports.1.summary()
        )
    }

    pub fn is_static(&self) -> bool {
        self.static_reports.0.is_static && self.static_reports.1.is_static
    }
}

#[derive(Serialize)]
struct Recording<'a> {
    software: String,
    started_unix_s: f64,
    ended_unix_s: Option<f64>,
    frames_wanted: usize,
    complete: bool,
    frames: serde_json::Value,
    positioning: &'a RecordedLidar,
    acquisition: &'a RecordedLidar,
    static_check: serde_json::Value,
    note: &'static str,
}

/// Writes a capture directory as frames arrive.
pub struct CaptureRecorder {
    dir: PathBuf,
    lidars: [RecordedLidar; 2],
    writers: [ScanLineWriter; 2],
    frames_wanted: usize,
    started_unix_s: f64,
}

impl CaptureRecorder {
    /// Creates `dir` (or uses it when empty of scans) and writes `recording.json`.
    pub fn create(
        dir: &Path,
        positioning: RecordedLidar,
        acquisition: RecordedLidar,
        frames_wanted: usize,
    ) -> Result<Self> {
        std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
        for role in ["positioning", "acquisition"] {
            for ext in ["json", "csv", "jsonl"] {
                let p = dir.join(format!("{role}.{ext}"));
                if p.exists() {
                    return Err(Error::format(
                        &p,
                        "already exists: the directory holds a capture; record into a new directory",
                    ));
                }
            }
        }
        let model = |l: &RecordedLidar| l.info.model.clone();
        let writers = [
            ScanLineWriter::create(
                &dir.join("positioning.jsonl"),
                SensorRole::Positioning,
                model(&positioning),
            )?,
            ScanLineWriter::create(
                &dir.join("acquisition.jsonl"),
                SensorRole::Acquisition,
                model(&acquisition),
            )?,
        ];
        let recorder = CaptureRecorder {
            dir: dir.to_path_buf(),
            lidars: [positioning, acquisition],
            writers,
            frames_wanted,
            started_unix_s: super::host_time_s(),
        };
        recorder.write_recording(None, None)?;
        Ok(recorder)
    }

    pub fn dir(&self) -> &Path {
        &self.dir
    }

    pub fn frames_wanted(&self) -> usize {
        self.frames_wanted
    }

    /// Appends one frame of `role`; returns that lidar's count. Frames
    /// beyond `frames_wanted` are not written.
    pub fn append(&mut self, role: SensorRole, frame: &LiveFrame) -> Result<usize> {
        let writer = &mut self.writers[role.index()];
        if writer.frames() < self.frames_wanted {
            writer.append(&frame.frame, frame.device_time_s, frame.device_counter)?;
        }
        Ok(writer.frames())
    }

    /// Frames written: (positioning, acquisition).
    pub fn counts(&self) -> (usize, usize) {
        (self.writers[0].frames(), self.writers[1].frames())
    }

    /// Have both lidars their frames?
    pub fn is_done(&self) -> bool {
        let (p, a) = self.counts();
        p >= self.frames_wanted && a >= self.frames_wanted
    }

    /// Progress in 0..=1 (the slower lidar's share).
    pub fn progress(&self) -> f64 {
        let (p, a) = self.counts();
        p.min(a) as f64 / self.frames_wanted.max(1) as f64
    }

    fn write_recording(
        &self,
        ended: Option<f64>,
        reports: Option<&(StaticReport, StaticReport)>,
    ) -> Result<()> {
        let (p, a) = self.counts();
        let recording = Recording {
            software: format!("{} {}", env!("CARGO_PKG_NAME"), env!("CARGO_PKG_VERSION")),
            started_unix_s: self.started_unix_s,
            ended_unix_s: ended,
            frames_wanted: self.frames_wanted,
            complete: ended.is_some() && p >= self.frames_wanted && a >= self.frames_wanted,
            frames: serde_json::json!({"positioning": p, "acquisition": a}),
            positioning: &self.lidars[0],
            acquisition: &self.lidars[1],
            static_check: match reports {
                Some((rp, ra)) => serde_json::json!({
                    "positioning": rp.summary(), "acquisition": ra.summary(),
                    "static": rp.is_static && ra.is_static,
                }),
                None => serde_json::Value::Null,
            },
            note: "frame stamps are the host's receive times (s since the Unix epoch); \
                   device_time is each lidar's own clock (s since its start-up)",
        };
        let text = serde_json::to_string_pretty(&recording)
            .map_err(|e| Error::InvalidInput(format!("recording.json: {e}")))?;
        crate::io::write_atomic(&self.dir.join(RECORDING_FILE), text.as_bytes())
    }

    /// Syncs the files, reads the capture back as any loader would, checks
    /// each lidar for staticness and completes `recording.json`.
    pub fn finish(self) -> Result<RecordedCapture> {
        for w in &self.writers {
            w.sync()?;
        }
        let loaded = crate::io::load_capture_dir(&self.dir)?;
        let all =
            |s: &Scan| (0..s.frames.first().map_or(0, |f| f.ranges_m.len())).collect::<Vec<_>>();
        let capture = loaded.capture;
        let reports = (
            check_static(&capture.positioning, &all(&capture.positioning)),
            check_static(&capture.acquisition, &all(&capture.acquisition)),
        );
        self.write_recording(Some(super::host_time_s()), Some(&reports))?;
        Ok(RecordedCapture {
            dir: self.dir.clone(),
            frames: self.counts(),
            capture,
            static_reports: reports,
        })
    }
}
