//! The JSON Lines scan file that live recording appends to, one frame per
//! line as it arrives, so a crash loses nothing already written:
//!
//! ```text
//! {"format":"dual-lidar-calib scan lines 1","sensor":"positioning","model":"LMS10x_8"}
//! {"stamp":1765929600.02,"device_time":12.5,"counter":7,"angle_min":-2.356,"angle_increment":0.008727,"range_min":0.5,"range_max":20.0,"ranges":[...]}
//! ```
//!
//! Each frame line has the JSON scan file's frame fields (`stamp` is the
//! host's receive time) plus the device's own clock (`device_time`, s) and
//! scan counter. A last line cut off mid-write (no final newline) is the
//! mark of a crash: it is left out; any other bad line is an error naming it.

use std::io::Write;
use std::path::Path;

use serde::{Deserialize, Serialize};

use super::json::FrameFile;
use super::{Scan, ScanFrame, SensorRole};
use crate::{Error, Result};

/// The first line's `format` value.
pub const FORMAT: &str = "dual-lidar-calib scan lines 1";

#[derive(Serialize, Deserialize)]
struct Header {
    format: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    sensor: Option<SensorRole>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    model: Option<String>,
}

#[derive(Serialize, Deserialize)]
struct Line {
    #[serde(flatten)]
    frame: FrameFile,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    device_time: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    counter: Option<u64>,
}

/// Parses the file's text; the error names the line.
pub fn parse_scan_jsonl(text: &str) -> std::result::Result<Scan, String> {
    let torn_tail = !text.is_empty() && !text.ends_with('\n');
    let lines: Vec<&str> = text.lines().collect();
    let first = lines.first().ok_or("empty file (no header line)")?;
    let header: Header =
        serde_json::from_str(first).map_err(|e| format!("line 1: not a scan-lines header: {e}"))?;
    if header.format != FORMAT {
        return Err(format!(
            "line 1: format {:?}, expected {FORMAT:?}",
            header.format
        ));
    }
    let mut frames = Vec::with_capacity(lines.len().saturating_sub(1));
    for (k, line) in lines.iter().enumerate().skip(1) {
        if line.trim().is_empty() {
            continue;
        }
        let last = k + 1 == lines.len();
        match serde_json::from_str::<Line>(line) {
            Ok(l) => frames.push(
                l.frame
                    .into_frame(frames.len())
                    .map_err(|e| format!("line {}: {e}", k + 1))?,
            ),
            Err(_) if last && torn_tail => break, // written when the recorder stopped
            Err(e) => return Err(format!("line {}: {e}", k + 1)),
        }
    }
    let scan = Scan {
        sensor: header.sensor,
        model: header.model,
        frames,
    }
    .normalised();
    scan.validate().map_err(|e| e.to_string())?;
    Ok(scan)
}

/// Reads and validates a `.jsonl` scan file; errors name the file.
pub fn read_scan_jsonl(path: &Path) -> Result<Scan> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    parse_scan_jsonl(&text).map_err(|message| Error::format(path, message))
}

/// Appends frames to a `.jsonl` scan file, each flushed to the OS as it is written.
pub struct ScanLineWriter {
    path: std::path::PathBuf,
    file: std::fs::File,
    frames: usize,
}

impl ScanLineWriter {
    /// Creates the file (refusing to overwrite one) and writes its header.
    pub fn create(path: &Path, sensor: SensorRole, model: Option<String>) -> Result<Self> {
        let file = std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(path)
            .map_err(|e| Error::io(path, e))?;
        let mut writer = ScanLineWriter {
            path: path.to_path_buf(),
            file,
            frames: 0,
        };
        let header = Header {
            format: FORMAT.into(),
            sensor: Some(sensor),
            model,
        };
        writer.write_line(&serde_json::to_string(&header).unwrap_or_default())?;
        Ok(writer)
    }

    /// Appends one frame with the device's clock and counter.
    pub fn append(
        &mut self,
        frame: &ScanFrame,
        device_time_s: Option<f64>,
        counter: Option<u64>,
    ) -> Result<()> {
        let line = Line {
            frame: FrameFile::from_frame(frame),
            device_time: device_time_s,
            counter,
        };
        self.write_line(&serde_json::to_string(&line).unwrap_or_default())?;
        self.frames += 1;
        Ok(())
    }

    fn write_line(&mut self, text: &str) -> Result<()> {
        let mut bytes = Vec::with_capacity(text.len() + 1);
        bytes.extend_from_slice(text.as_bytes());
        bytes.push(b'\n');
        // One write per line: a crash leaves at most the last line torn.
        self.file
            .write_all(&bytes)
            .and_then(|_| self.file.flush())
            .map_err(|e| Error::io(&self.path, e))
    }

    pub fn frames(&self) -> usize {
        self.frames
    }

    /// Makes the file durable (fsync).
    pub fn sync(&self) -> Result<()> {
        self.file.sync_all().map_err(|e| Error::io(&self.path, e))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frame(stamp: f64) -> ScanFrame {
        ScanFrame {
            stamp_s: Some(stamp),
            angle_min_rad: -1.0,
            angle_increment_rad: 0.5,
            range_min_m: 0.1,
            range_max_m: 10.0,
            ranges_m: vec![1.0, f64::NAN, 2.0, 3.0, 4.0],
            intensities: None,
            time_increment_s: None,
        }
    }

    #[test]
    fn frames_written_line_by_line_read_back_and_a_torn_tail_is_dropped() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("positioning.jsonl");
        let mut w =
            ScanLineWriter::create(&path, SensorRole::Positioning, Some("LMS".into())).unwrap();
        for k in 0..3 {
            w.append(&frame(k as f64), Some(0.1 * k as f64), Some(k))
                .unwrap();
        }
        assert!(
            ScanLineWriter::create(&path, SensorRole::Positioning, None).is_err(),
            "never overwrites"
        );
        let scan = read_scan_jsonl(&path).unwrap();
        assert_eq!(scan.frames.len(), 3);
        assert_eq!(scan.sensor, Some(SensorRole::Positioning));
        assert!(scan.frames[0].ranges_m[1].is_nan());
        assert_eq!(scan.frames[2].stamp_s, Some(2.0));
        // A crash mid-line: the torn line is left out.
        let mut text = std::fs::read_to_string(&path).unwrap();
        text.push_str("{\"stamp\":3.0,\"angle_min\":-1.0,\"ran");
        assert_eq!(parse_scan_jsonl(&text).unwrap().frames.len(), 3);
        // A bad line in the middle is an error naming it.
        let bad = text.replacen("\"stamp\":1.0", "\"stamp\":\"x\"", 1) + "\n";
        let e = parse_scan_jsonl(&bad).unwrap_err();
        assert!(e.starts_with("line 3:"), "{e}");
        assert!(parse_scan_jsonl("{\"format\":\"other\"}\n")
            .unwrap_err()
            .contains("format"));
        assert!(parse_scan_jsonl("").is_err());
    }
}
