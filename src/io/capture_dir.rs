//! A capture directory: one placement of the target, as files.
//!
//! ```text
//! placement_1/
//!   positioning.json   (or positioning.csv, or positioning.jsonl as recorded live)
//!   acquisition.json   (or acquisition.csv, or acquisition.jsonl)
//!   assignment.json    (optional: the five face windows)
//! ```
//!
//! Every error's text starts with the path of the offending file (or of the
//! directory, when the directory itself is the problem).

use std::path::{Path, PathBuf};

use crate::assign::Assignment;
use crate::scan::{json, Capture, Scan, SensorRole};
use crate::{Error, Result};

/// A capture read from its directory.
#[derive(Debug, Clone, PartialEq)]
pub struct LoadedCapture {
    pub dir: PathBuf,
    pub capture: Capture,
    /// The windows from `assignment.json`, if the directory has one.
    pub assignment: Option<Assignment>,
}

/// Name of the optional assignment file in a capture directory.
pub const ASSIGNMENT_FILE: &str = "assignment.json";

/// Reads both scans (JSON or CSV) and the optional assignment of a capture
/// directory, and checks that the scans are not swapped.
pub fn load_capture_dir(dir: &Path) -> Result<LoadedCapture> {
    load_capture_dir_reporting(dir, &mut |_| {})
}

/// [`load_capture_dir`], calling `reading` with each file before it is read
/// (for progress in a front end).
pub fn load_capture_dir_reporting(
    dir: &Path,
    reading: &mut dyn FnMut(&Path),
) -> Result<LoadedCapture> {
    match std::fs::metadata(dir) {
        Ok(meta) if meta.is_dir() => {}
        Ok(_) => {
            return Err(Error::format(
                dir,
                "is not a directory (expected a capture directory)",
            ))
        }
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            return Err(Error::format(dir, "capture directory not found"))
        }
        Err(e) => return Err(Error::io(dir, e)),
    }
    let positioning = load_role(dir, SensorRole::Positioning, reading)?;
    let acquisition = load_role(dir, SensorRole::Acquisition, reading)?;
    let assignment_path = dir.join(ASSIGNMENT_FILE);
    let assignment = if assignment_path.exists() {
        reading(&assignment_path);
        Some(super::assignment_file::read_assignment(&assignment_path)?)
    } else {
        None
    };
    Ok(LoadedCapture {
        dir: dir.to_path_buf(),
        capture: Capture {
            positioning,
            acquisition,
        },
        assignment,
    })
}

/// Finds `<role>.json` or `<role>.csv` in `dir` and reads it.
fn load_role(dir: &Path, role: SensorRole, reading: &mut dyn FnMut(&Path)) -> Result<Scan> {
    let candidates: Vec<PathBuf> = ["json", "csv", "jsonl"]
        .iter()
        .map(|ext| dir.join(format!("{role}.{ext}")))
        .filter(|p| p.exists())
        .collect();
    let path = match candidates.as_slice() {
        [one] => one.clone(),
        [] => {
            return Err(Error::format(
                dir.join(format!("{role}.json")),
                format!(
                    "file not found (a capture directory needs {role}.json, {role}.csv or a recorded {role}.jsonl)"
                ),
            ))
        }
        [first, ..] => {
            let names: Vec<String> = candidates
                .iter()
                .filter_map(|p| p.file_name().map(|n| n.to_string_lossy().into_owned()))
                .collect();
            return Err(Error::format(
                first,
                format!(
                    "{} {} exist; keep one of them",
                    names.join(" and "),
                    if names.len() == 2 { "both" } else { "all" }
                ),
            ));
        }
    };
    reading(&path);
    let scan = read_scan_file(&path)?;
    if let Some(sensor) = scan.sensor {
        if sensor != role {
            return Err(Error::format(
                &path,
                format!(
                    "says \"sensor\": \"{sensor}\" but is the {role} file; \
                     {role} and {sensor} files look swapped"
                ),
            ));
        }
    }
    Ok(scan)
}

/// Reads a scan file, JSON or CSV by its extension. Both parsers normalise
/// a clockwise driver's scan (negative `angle_increment`: beams reversed so
/// the step is positive, [`Scan::normalised`]); it is done once more here,
/// a no-op then, so that no scan leaves this loader un-normalised.
pub fn read_scan_file(path: &Path) -> Result<Scan> {
    let extension = path
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase());
    match extension.as_deref() {
        Some("json") => {
            let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
            let text = text.strip_prefix('\u{feff}').unwrap_or(&text);
            json::parse_scan_json(text)
                .map(Scan::normalised)
                .map_err(|message| Error::format(path, with_json_hint(text, message)))
        }
        Some("csv") => crate::scan::csv::read_scan_csv(path).map(Scan::normalised),
        Some("jsonl") => crate::scan::jsonl::read_scan_jsonl(path),
        _ => Err(Error::format(
            path,
            "unknown scan file type (expected a .json, .jsonl or .csv file)",
        )),
    }
}

/// Explains two common syntax errors: a file that ends early (an
/// interrupted copy), and `NaN`/`Infinity` tokens, which JSON does not have
/// but lidar drivers often write.
fn with_json_hint(text: &str, message: String) -> String {
    let Err(err) = serde_json::from_str::<serde::de::IgnoredAny>(text) else {
        return message;
    };
    // Only when the reported error is this syntax error.
    if !message.contains(&format!("line {} column {}", err.line(), err.column())) {
        return message;
    }
    if err.classify() == serde_json::error::Category::Eof {
        return format!("{message} (the file ends early: truncated?)");
    }
    let Some(line) = err.line().checked_sub(1).and_then(|i| text.lines().nth(i)) else {
        return message;
    };
    let bytes = line.as_bytes();
    let is_token = |b: u8| b.is_ascii_alphanumeric() || matches!(b, b'-' | b'+' | b'.');
    let mut start = err.column().saturating_sub(1).min(bytes.len());
    while start > 0 && is_token(bytes[start - 1]) {
        start -= 1;
    }
    let mut end = start;
    while end < bytes.len() && is_token(bytes[end]) {
        end += 1;
    }
    let Some(token) = line.get(start..end) else {
        return message;
    };
    let word = token.trim_start_matches(['-', '+']).to_ascii_lowercase();
    if matches!(word.as_str(), "nan" | "inf" | "infinity") {
        format!("{message} (`{token}` is not JSON; write null for no return)")
    } else {
        message
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const POS: &str = r#"{"sensor": "positioning", "frames": [{"angle_min": 0.0,
        "angle_increment": 0.1, "ranges": [1.0, 1.1, 1.2]}]}"#;
    const ACQ: &str = r#"{"sensor": "acquisition", "frames": [{"angle_min": -0.1,
        "angle_increment": 0.05, "ranges": [2.0, 2.1]}]}"#;
    const ACQ_CSV: &str = "# sensor: acquisition\n0,-0.1,0.05,,,2.0,2.1\n";

    fn dir_with(files: &[(&str, &str)]) -> tempfile::TempDir {
        let dir = tempfile::tempdir().unwrap();
        for (name, text) in files {
            std::fs::write(dir.path().join(name), text).unwrap();
        }
        dir
    }

    fn error(files: &[(&str, &str)]) -> (tempfile::TempDir, String) {
        let dir = dir_with(files);
        let err = load_capture_dir(dir.path()).unwrap_err().to_string();
        (dir, err)
    }

    #[test]
    fn loads_json_and_csv_scans_and_the_assignment() {
        let assignment = r#"{"H_A": [0.15, 0.3], "H_B": [-0.1, 0.1], "L_A": [0.0, 0.1],
            "L_B": [-0.2, -0.1], "L_C": [0.2, 0.3]}"#;
        let dir = dir_with(&[
            ("positioning.json", POS),
            ("acquisition.csv", ACQ_CSV),
            ("assignment.json", assignment),
        ]);
        let loaded = load_capture_dir(dir.path()).unwrap();
        assert_eq!(loaded.dir, dir.path());
        assert_eq!(
            loaded.capture.positioning.frames[0].ranges_m,
            vec![1.0, 1.1, 1.2]
        );
        assert_eq!(
            loaded.capture.acquisition.frames[0].ranges_m,
            vec![2.0, 2.1]
        );
        assert_eq!(
            loaded.assignment.map(|a| a.h_a.max_rad),
            Some(0.3),
            "assignment read"
        );
        let dir = dir_with(&[("positioning.json", POS), ("acquisition.json", ACQ)]);
        assert_eq!(load_capture_dir(dir.path()).unwrap().assignment, None);
    }

    #[test]
    fn a_missing_directory_or_file_is_named() {
        let dir = tempfile::tempdir().unwrap();
        let missing = dir.path().join("placement_9");
        let err = load_capture_dir(&missing).unwrap_err().to_string();
        assert_eq!(
            err,
            format!("{}: capture directory not found", missing.display())
        );
        let (dir, err) = error(&[("positioning.json", POS)]);
        let expected = dir.path().join("acquisition.json").display().to_string();
        assert!(
            err.starts_with(&format!("{expected}: file not found")),
            "{err}"
        );
        assert!(err.contains("acquisition.csv"), "{err}");
    }

    #[test]
    fn a_file_instead_of_a_directory_is_refused() {
        let dir = dir_with(&[("positioning.json", POS)]);
        let path = dir.path().join("positioning.json");
        let err = load_capture_dir(&path).unwrap_err().to_string();
        assert!(err.starts_with(&path.display().to_string()), "{err}");
        assert!(err.contains("not a directory"), "{err}");
    }

    #[test]
    fn json_and_csv_together_are_refused() {
        let (dir, err) = error(&[
            ("positioning.json", POS),
            ("acquisition.json", ACQ),
            ("acquisition.csv", ACQ_CSV),
        ]);
        let path = dir.path().join("acquisition.json").display().to_string();
        assert!(err.starts_with(&path), "{err}");
        assert!(err.contains("both exist"), "{err}");
    }

    #[test]
    fn swapped_files_are_detected() {
        let (dir, err) = error(&[("positioning.json", ACQ), ("acquisition.json", POS)]);
        let path = dir.path().join("positioning.json").display().to_string();
        assert_eq!(
            err,
            format!(
                "{path}: says \"sensor\": \"acquisition\" but is the positioning file; \
                 positioning and acquisition files look swapped"
            )
        );
        let (_dir, err) = error(&[
            ("positioning.json", POS),
            ("acquisition.csv", "# sensor: positioning\n0,0,0.1,,,1\n"),
        ]);
        assert!(
            err.contains("acquisition.csv: says \"sensor\": \"positioning\""),
            "{err}"
        );
    }

    #[test]
    fn scan_and_assignment_errors_name_their_file() {
        let (dir, err) = error(&[
            ("positioning.json", "{\"frames\": ["),
            ("acquisition.json", ACQ),
        ]);
        let path = dir.path().join("positioning.json").display().to_string();
        assert!(
            err.starts_with(&format!("{path}: invalid scan JSON")),
            "{err}"
        );
        let (dir, err) = error(&[
            ("positioning.json", POS),
            ("acquisition.json", ACQ),
            ("assignment.json", "{\"H_A\": [0, 1]}"),
        ]);
        let path = dir.path().join("assignment.json").display().to_string();
        assert!(err.starts_with(&path), "{err}");
        assert!(err.contains("missing roles H_B, L_A"), "{err}");
    }

    #[test]
    fn nan_and_infinity_get_a_hint() {
        for token in ["NaN", "nan", "Infinity", "-Infinity", "inf"] {
            let text = format!(
                "{{\"frames\": [{{\"angle_min\": 0.0, \"angle_increment\": 0.1,\n \"ranges\": [1.0, {token}, 2.0]}}]}}"
            );
            let err = json::parse_scan_json(&text).unwrap_err();
            let hinted = with_json_hint(&text, err.clone());
            assert!(hinted.starts_with(&err), "{hinted}");
            assert!(
                hinted.contains(&format!("`{token}` is not JSON")),
                "{token}: {hinted}"
            );
            assert!(hinted.contains("null"), "{hinted}");
        }
        let text =
            "{\"frames\": [{\"angle_min\": 0.0, \"angle_increment\": 0.1, \"ranges\": [x]}]}";
        let err = json::parse_scan_json(text).unwrap_err();
        assert_eq!(
            with_json_hint(text, err.clone()),
            err,
            "no hint for other errors"
        );
        let text = "{\"frames\": [";
        let err = json::parse_scan_json(text).unwrap_err();
        assert_eq!(
            with_json_hint(text, err.clone()),
            format!("{err} (the file ends early: truncated?)")
        );
    }

    #[test]
    fn clockwise_scans_load_normalised() {
        // The POS and ACQ beams as a clockwise driver writes them.
        let pos_cw = r#"{"sensor": "positioning", "frames": [{"angle_min": 0.2,
            "angle_increment": -0.1, "ranges": [1.2, 1.1, 1.0], "intensities": [3, 2, 1]}]}"#;
        let acq_cw = "# sensor: acquisition\n0,-0.05,-0.05,,,2.1,2.0\n";
        let dir = dir_with(&[("positioning.json", pos_cw), ("acquisition.csv", acq_cw)]);
        let loaded = load_capture_dir(dir.path()).unwrap().capture;
        let p = &loaded.positioning.frames[0];
        assert!(p.angle_min_rad.abs() < 1e-12);
        assert!((p.angle_increment_rad - 0.1).abs() < 1e-15);
        assert_eq!(p.ranges_m, vec![1.0, 1.1, 1.2]);
        assert_eq!(p.intensities, Some(vec![1.0, 2.0, 3.0]));
        let a = &loaded.acquisition.frames[0];
        assert!((a.angle_min_rad + 0.1).abs() < 1e-12);
        assert_eq!(a.ranges_m, vec![2.0, 2.1]);
    }

    #[test]
    fn scan_files_are_chosen_by_extension() {
        let bom = format!("\u{feff}{POS}");
        let dir = dir_with(&[("a.JSON", &bom), ("b.csv", ACQ_CSV), ("c.txt", POS)]);
        assert_eq!(
            read_scan_file(&dir.path().join("a.JSON"))
                .unwrap()
                .frames
                .len(),
            1
        );
        assert_eq!(
            read_scan_file(&dir.path().join("b.csv")).unwrap().sensor,
            Some(SensorRole::Acquisition)
        );
        let path = dir.path().join("c.txt");
        let err = read_scan_file(&path).unwrap_err().to_string();
        assert!(err.starts_with(&path.display().to_string()), "{err}");
        assert!(err.contains("unknown scan file type"), "{err}");
    }
}
