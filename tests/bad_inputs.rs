//! The bad-input corpus (`tests/bad_inputs/`): every case must be refused with
//! one line that names the offending file and the problem, by the loader and
//! by `dual-lidar-calib solve`, without a panic and without an output file.

use std::path::{Path, PathBuf};
use std::process::Command;

use dual_lidar_calib::io::capture_dir::load_capture_dir;
use dual_lidar_calib::io::read_rough_pose;

/// Which reader must refuse the case.
#[derive(Clone, Copy, PartialEq)]
enum Reader {
    /// `load_capture_dir` on the capture directory.
    Capture,
    /// `read_rough_pose` on the rough pose file (the capture itself is fine).
    Rough,
}

struct Case {
    /// Capture directory under `tests/bad_inputs` (may not exist).
    capture: &'static str,
    /// Rough pose file under `tests/bad_inputs` (may not exist).
    rough: &'static str,
    /// The file (or directory) the message must start with, under `tests/bad_inputs`.
    names: &'static str,
    /// Words the message must contain (case-insensitive).
    words: &'static [&'static str],
    reader: Reader,
}

const fn case(capture: &'static str, names: &'static str, words: &'static [&'static str]) -> Case {
    Case {
        capture,
        rough: "rough.json",
        names,
        words,
        reader: Reader::Capture,
    }
}

/// A case whose rough pose file is bad; the capture itself loads.
const fn rough_case(
    capture: &'static str,
    rough: &'static str,
    words: &'static [&'static str],
) -> Case {
    Case {
        capture,
        rough,
        names: rough,
        words,
        reader: Reader::Rough,
    }
}

const CASES: &[Case] = &[
    case(
        "truncated_json",
        "truncated_json/positioning.json",
        &["invalid scan JSON", "EOF", "truncated"],
    ),
    case(
        "nan_range",
        "nan_range/acquisition.json",
        &["invalid scan JSON", "line 2", "`NaN` is not JSON", "null"],
    ),
    case(
        "empty_frames",
        "empty_frames/positioning.json",
        &["no frames"],
    ),
    case(
        "empty_ranges",
        "empty_ranges/acquisition.json",
        &["frame 0", "no ranges"],
    ),
    case(
        "mismatched_lengths",
        "mismatched_lengths/positioning.json",
        &["frame 1 has 4 ranges", "frame 0 has 5"],
    ),
    case(
        "intensities_length",
        "intensities_length/acquisition.json",
        &["3 intensities", "5 ranges"],
    ),
    case(
        "no_valid_returns",
        "no_valid_returns/positioning.json",
        &["no valid returns"],
    ),
    case(
        "string_range",
        "string_range/acquisition.json",
        &["invalid scan JSON", "string", "\"2.1\""],
    ),
    case(
        "missing_angle_increment",
        "missing_angle_increment/positioning.json",
        &["missing field", "angle_increment"],
    ),
    case(
        "zero_increment",
        "zero_increment/acquisition.json",
        &["angle_increment must be non-zero", "got 0"],
    ),
    case(
        "swapped_files",
        "swapped_files/positioning.json",
        &["\"acquisition\"", "swapped"],
    ),
    case(
        "missing_acquisition",
        "missing_acquisition/acquisition.json",
        &["not found", "acquisition.csv"],
    ),
    case(
        "no_such_capture",
        "no_such_capture",
        &["capture directory not found"],
    ),
    case(
        "both_json_and_csv",
        "both_json_and_csv/positioning.json",
        &["positioning.csv", "both exist"],
    ),
    case(
        "csv_bad_number",
        "csv_bad_number/positioning.csv",
        &["line 5", "column 8", "\"1..2\" is not a number"],
    ),
    rough_case(
        "rough_missing",
        "rough_missing/rough.json",
        &["no such file"],
    ),
    rough_case(
        "rough_malformed",
        "rough_malformed/rough.json",
        &["invalid rough pose JSON", "length 2"],
    ),
    rough_case(
        "rough_non_rigid",
        "rough_non_rigid/rough.json",
        &["not a rotation"],
    ),
    case(
        "assignment_unknown_role",
        "assignment_unknown_role/assignment.json",
        &["unknown role", "L_D"],
    ),
    case(
        "assignment_overlap",
        "assignment_overlap/assignment.json",
        &["H_A and H_B overlap"],
    ),
    case(
        "assignment_missing_role",
        "assignment_missing_role/assignment.json",
        &["missing role", "L_C"],
    ),
    case(
        "assignment_empty_window",
        "assignment_empty_window/assignment.json",
        &["H_A", "[0.1, 0]", "empty"],
    ),
];

fn corpus() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/bad_inputs")
}

/// Problems with `line` for `case`, or `None` when it says what it must.
fn check_line(case: &Case, line: &str, starts_with_path: bool) -> Option<String> {
    let path = corpus().join(case.names);
    let lower = line.to_lowercase();
    let mut problems = Vec::new();
    if starts_with_path {
        if !line.starts_with(&path.display().to_string()) {
            problems.push(format!("does not start with {}", path.display()));
        }
    } else if !line.contains(case.names) {
        problems.push(format!("does not name {}", case.names));
    }
    for word in case.words {
        if !lower.contains(&word.to_lowercase()) {
            problems.push(format!("lacks \"{word}\""));
        }
    }
    (!problems.is_empty())
        .then(|| format!("{}: {}\n    got: {line}", case.capture, problems.join(", ")))
}

#[test]
fn the_loader_refuses_every_case_naming_file_and_problem() {
    let mut failures = Vec::new();
    for case in CASES {
        let dir = corpus().join(case.capture);
        let loaded = load_capture_dir(&dir);
        let message = match case.reader {
            Reader::Capture => match loaded {
                Ok(_) => {
                    failures.push(format!("{}: the capture loaded", case.capture));
                    continue;
                }
                Err(e) => e.to_string(),
            },
            Reader::Rough => {
                if let Err(e) = loaded {
                    failures.push(format!("{}: the capture should load: {e}", case.capture));
                    continue;
                }
                match read_rough_pose(&corpus().join(case.rough)) {
                    Ok(_) => {
                        failures.push(format!("{}: the rough pose loaded", case.capture));
                        continue;
                    }
                    Err(e) => e.to_string(),
                }
            }
        };
        eprintln!("{:<26} {message}", case.capture);
        if message.contains('\n') {
            failures.push(format!(
                "{}: message has several lines: {message}",
                case.capture
            ));
        }
        failures.extend(check_line(case, &message, true));
    }
    assert!(failures.is_empty(), "\n{}", failures.join("\n"));
}

/// Runs `solve CAPTURE --rough ROUGH --out TMP/result.json`; returns the
/// stderr lines, or a description of what went wrong besides the message.
fn run_solve(capture: &Path, rough: &Path) -> Result<Vec<String>, String> {
    let out_dir = tempfile::tempdir().map_err(|e| e.to_string())?;
    let out = out_dir.path().join("result.json");
    let output = Command::new(env!("CARGO_BIN_EXE_dual-lidar-calib"))
        .arg("solve")
        .arg(capture)
        .arg("--rough")
        .arg(rough)
        .arg("--out")
        .arg(&out)
        .output()
        .map_err(|e| format!("could not run the binary: {e}"))?;
    let stderr = String::from_utf8_lossy(&output.stderr).into_owned();
    let lines: Vec<String> = stderr
        .lines()
        .filter(|l| !l.trim().is_empty())
        .map(str::to_string)
        .collect();
    let mut problems = Vec::new();
    if output.status.success() {
        problems.push("exit status 0".to_string());
    }
    if stderr.contains("panicked") {
        problems.push("panicked".to_string());
    }
    if lines.len() != 1 {
        problems.push(format!("{} stderr lines", lines.len()));
    }
    let left: Vec<String> = std::fs::read_dir(out_dir.path())
        .map_err(|e| e.to_string())?
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    if !left.is_empty() {
        problems.push(format!("left files in the output directory: {left:?}"));
    }
    if problems.is_empty() {
        Ok(lines)
    } else {
        Err(format!("{}; stderr: {stderr:?}", problems.join(", ")))
    }
}

#[test]
fn the_cli_refuses_every_case_with_one_line_and_no_output() {
    let mut failures = Vec::new();
    for case in CASES {
        let capture = corpus().join(case.capture);
        let rough = corpus().join(case.rough);
        match run_solve(&capture, &rough) {
            Err(problem) => failures.push(format!("{}: {problem}", case.capture)),
            Ok(lines) => failures.extend(check_line(case, &lines[0], false)),
        }
    }
    assert!(failures.is_empty(), "\n{}", failures.join("\n"));
}

/// Windows beyond the last beam of each lidar: valid, but they select no point.
fn empty_assignment(positioning_max: f64, acquisition_max: f64) -> String {
    let w = |base: f64, k: f64| [base + 0.01 + 0.02 * k, base + 0.02 + 0.02 * k];
    serde_json::json!({
        "H_A": w(positioning_max, 0.0),
        "H_B": w(positioning_max, 1.0),
        "L_A": w(acquisition_max, 0.0),
        "L_B": w(acquisition_max, 1.0),
        "L_C": w(acquisition_max, 2.0),
    })
    .to_string()
}

#[test]
fn the_cli_refuses_an_assignment_that_selects_no_points() {
    // A valid capture to spoil; `BAD_INPUTS_SAMPLE` may point at another one.
    let sample = std::env::var_os("BAD_INPUTS_SAMPLE")
        .map(PathBuf::from)
        .unwrap_or_else(|| {
            Path::new(env!("CARGO_MANIFEST_DIR")).join("sample_scans/paper/placement_1")
        });
    if !sample.is_dir() {
        eprintln!(
            "SKIPPED wrong-assignment case: {} does not exist (generate the sample scans first)",
            sample.display()
        );
        return;
    }
    let work = tempfile::tempdir().unwrap();
    let capture = work.path().join("placement_1");
    std::fs::create_dir(&capture).unwrap();
    for entry in std::fs::read_dir(&sample).unwrap() {
        let entry = entry.unwrap();
        if entry.file_type().unwrap().is_file() {
            std::fs::copy(entry.path(), capture.join(entry.file_name())).unwrap();
        }
    }
    std::fs::remove_file(capture.join("assignment.json")).ok();
    let loaded = load_capture_dir(&capture).unwrap();
    let last_bearing = |scan: &dual_lidar_calib::scan::Scan| {
        let f = &scan.frames[0];
        f.bearing_rad(f.ranges_m.len() - 1)
    };
    let text = empty_assignment(
        last_bearing(&loaded.capture.positioning),
        last_bearing(&loaded.capture.acquisition),
    );
    std::fs::write(capture.join("assignment.json"), text).unwrap();
    // The loader accepts it: only the solver can see that the windows are empty.
    assert!(load_capture_dir(&capture).unwrap().assignment.is_some());
    let rough = [
        sample.join("rough.json"),
        sample.join("../rough.json"),
        corpus().join("rough.json"),
    ]
    .into_iter()
    .find(|p| p.is_file())
    .unwrap();
    let lines = run_solve(&capture, &rough).unwrap_or_else(|problem| panic!("{problem}"));
    let line = &lines[0];
    let names_role = ["H_A", "H_B", "L_A", "L_B", "L_C"]
        .iter()
        .any(|r| line.contains(r));
    let lower = line.to_lowercase();
    assert!(
        names_role || lower.contains("too few") || lower.contains("points"),
        "the message should name the role or too few points: {line}"
    );
}
