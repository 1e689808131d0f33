//! The plain CSV scan file: one frame per line.
//!
//! ```text
//! # sensor: positioning
//! # model: SICK LMS111
//! stamp,angle_min,angle_increment,range_min,range_max,ranges...
//! 0.0,-2.356,0.008727,0.5,20.0,1.02,1.03,,0,nan,1.05
//! ```
//!
//! Lines starting with `#` are comments; `# sensor: ...` and `# model: ...`
//! set those fields. The header line is optional. SI units (s, rad, m). A
//! range that is empty, `0`, `nan`, `inf` or outside [range_min, range_max]
//! is no return; an empty stamp is no stamp, an empty range_min is 0 and an
//! empty range_max is unbounded. Intensities are not part of this format.
//! A clockwise driver's negative `angle_increment` is normalised on reading
//! (beams reversed, see [`Scan::normalised`]).

use std::path::Path;

use super::{Scan, ScanFrame, SensorRole};
use crate::{Error, Result};

/// The fixed columns before the ranges.
const FIXED: [&str; 5] = [
    "stamp",
    "angle_min",
    "angle_increment",
    "range_min",
    "range_max",
];

/// Parses a CSV scan file's text; the error names the line and column.
pub fn parse_scan_csv(text: &str) -> std::result::Result<Scan, String> {
    let mut sensor = None;
    let mut model = None;
    let mut frames: Vec<ScanFrame> = Vec::new();
    // Line number of frame 0, for messages about later frames.
    let mut first_line = 0;
    // A byte-order mark (spreadsheet exports) is not data.
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    for (index, raw) in text.lines().enumerate() {
        let n = index + 1;
        let line = raw.trim();
        if line.is_empty() {
            continue;
        }
        if let Some(comment) = line.strip_prefix('#') {
            parse_comment(comment, n, &mut sensor, &mut model)?;
            continue;
        }
        let fields: Vec<&str> = line.split(',').map(str::trim).collect();
        if fields[0].eq_ignore_ascii_case("stamp") {
            check_header(&fields, n, !frames.is_empty())?;
            continue;
        }
        let frame = parse_frame(&fields, n)?;
        if let Some(first) = frames.first() {
            if frame.ranges_m.len() != first.ranges_m.len() {
                return Err(format!(
                    "line {n}: {} ranges, but line {first_line} has {} (all frames of a static capture must have the same beams)",
                    frame.ranges_m.len(),
                    first.ranges_m.len()
                ));
            }
        } else {
            first_line = n;
        }
        frames.push(frame);
    }
    if frames.is_empty() {
        return Err("no data lines (scan has no frames)".into());
    }
    let scan = Scan {
        sensor,
        model,
        frames,
    }
    .normalised();
    scan.validate().map_err(|e| e.to_string())?;
    Ok(scan)
}

/// `# sensor: positioning` and `# model: ...`; any other comment is ignored.
fn parse_comment(
    comment: &str,
    n: usize,
    sensor: &mut Option<SensorRole>,
    model: &mut Option<String>,
) -> std::result::Result<(), String> {
    let Some((key, value)) = comment.split_once(':') else {
        return Ok(());
    };
    let value = value.trim();
    match key.trim().to_ascii_lowercase().as_str() {
        "sensor" => {
            *sensor = Some(match value.to_ascii_lowercase().as_str() {
                "positioning" => SensorRole::Positioning,
                "acquisition" => SensorRole::Acquisition,
                _ => {
                    return Err(format!(
                        "line {n}: unknown sensor \"{value}\" (expected positioning or acquisition)"
                    ))
                }
            })
        }
        "model" if !value.is_empty() => *model = Some(value.to_string()),
        _ => {}
    }
    Ok(())
}

fn check_header(fields: &[&str], n: usize, after_data: bool) -> std::result::Result<(), String> {
    if after_data {
        return Err(format!("line {n}: header line after data lines"));
    }
    for (column, name) in FIXED.iter().enumerate() {
        match fields.get(column) {
            Some(f) if f.eq_ignore_ascii_case(name) => {}
            found => {
                return Err(format!(
                    "line {n}, column {}: header must start with {}, found \"{}\"",
                    column + 1,
                    FIXED.join(","),
                    found.copied().unwrap_or("")
                ))
            }
        }
    }
    Ok(())
}

fn parse_frame(fields: &[&str], n: usize) -> std::result::Result<ScanFrame, String> {
    if fields.len() <= FIXED.len() {
        return Err(format!(
            "line {n}: {} fields, expected {} then at least one range",
            fields.len(),
            FIXED.join(",")
        ));
    }
    let number = |column: usize| -> std::result::Result<Option<f64>, String> {
        let field = fields[column];
        if field.is_empty() {
            return Ok(None);
        }
        field.parse::<f64>().map(Some).map_err(|_| {
            let name = match FIXED.get(column) {
                Some(name) => (*name).to_string(),
                None => format!("r{}", column - FIXED.len()),
            };
            format!(
                "line {n}, column {} ({name}): \"{field}\" is not a number",
                column + 1
            )
        })
    };
    let finite = |column: usize, value: Option<f64>| -> std::result::Result<f64, String> {
        match value {
            Some(v) if v.is_finite() => Ok(v),
            _ => Err(format!(
                "line {n}, column {} ({}): must be a finite number, got \"{}\"",
                column + 1,
                FIXED[column],
                fields[column]
            )),
        }
    };
    let stamp_s = number(0)?;
    if stamp_s.is_some_and(|s| !s.is_finite()) {
        return Err(format!(
            "line {n}, column 1 (stamp): must be finite or empty, got \"{}\"",
            fields[0]
        ));
    }
    let angle_min_rad = finite(1, number(1)?)?;
    let angle_increment_rad = finite(2, number(2)?)?;
    let range_min_m = number(3)?.unwrap_or(0.0);
    let range_max_m = number(4)?.unwrap_or(f64::INFINITY);
    if range_min_m.is_nan() || range_max_m.is_nan() || range_min_m > range_max_m {
        return Err(format!(
            "line {n}: range_min {range_min_m} and range_max {range_max_m} do not form a range"
        ));
    }
    let ranges_m = (FIXED.len()..fields.len())
        .map(|column| Ok(number(column)?.unwrap_or(f64::NAN)))
        .collect::<std::result::Result<Vec<f64>, String>>()?;
    Ok(ScanFrame {
        stamp_s,
        angle_min_rad,
        angle_increment_rad,
        range_min_m,
        range_max_m,
        ranges_m,
        intensities: None,
        time_increment_s: None,
    })
}

/// Reads and validates a CSV scan file; errors name the file.
pub fn read_scan_csv(path: &Path) -> Result<Scan> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    parse_scan_csv(&text).map_err(|message| Error::format(path, message))
}

/// The scan as CSV text: comments for sensor and model, a header, one line
/// per frame; no return is an empty field. Intensities are dropped.
pub fn to_csv_string(scan: &Scan) -> String {
    let mut out = String::new();
    if let Some(sensor) = scan.sensor {
        out.push_str(&format!("# sensor: {sensor}\n"));
    }
    if let Some(model) = &scan.model {
        let model: String = model
            .chars()
            .map(|c| if c.is_control() { ' ' } else { c })
            .collect();
        out.push_str(&format!("# model: {}\n", model.trim()));
    }
    out.push_str(&FIXED.join(","));
    out.push_str(",ranges...\n");
    let field = |v: f64| {
        if v.is_finite() {
            v.to_string()
        } else {
            String::new()
        }
    };
    for f in &scan.frames {
        let mut cells = vec![
            f.stamp_s.map(field).unwrap_or_default(),
            field(f.angle_min_rad),
            field(f.angle_increment_rad),
            field(f.range_min_m),
            field(f.range_max_m),
        ];
        cells.extend(f.ranges_m.iter().map(|&r| field(r)));
        out.push_str(&cells.join(","));
        out.push('\n');
    }
    out
}

/// Writes a CSV scan file atomically.
pub fn write_scan_csv(path: &Path, scan: &Scan) -> Result<()> {
    crate::io::write_atomic(path, to_csv_string(scan).as_bytes())
}

#[cfg(test)]
mod tests {
    use super::*;

    const EXAMPLE: &str = "# sensor: positioning\n# model: SICK LMS111\n\
        stamp,angle_min,angle_increment,range_min,range_max,ranges...\n\
        0.0,-2.356,0.008727,0.5,20.0,1.02,,0,nan,inf,25.0,1.05\n\
        0.04,-2.356,0.008727,0.5,20.0,1.03,1.04,1.05,1.06,1.07,1.08,1.09\n";

    #[test]
    fn parses_the_documented_example() {
        let scan = parse_scan_csv(EXAMPLE).unwrap();
        assert_eq!(scan.sensor, Some(SensorRole::Positioning));
        assert_eq!(scan.model.as_deref(), Some("SICK LMS111"));
        assert_eq!(scan.frames.len(), 2);
        let f = &scan.frames[0];
        assert_eq!(f.stamp_s, Some(0.0));
        assert_eq!(f.angle_min_rad, -2.356);
        assert_eq!(f.angle_increment_rad, 0.008727);
        assert_eq!((f.range_min_m, f.range_max_m), (0.5, 20.0));
        assert_eq!(f.ranges_m.len(), 7);
        let valid: Vec<Option<f64>> = (0..7).map(|i| f.valid_range_m(i)).collect();
        assert_eq!(
            valid,
            vec![Some(1.02), None, None, None, None, None, Some(1.05)]
        );
        assert_eq!(scan.frames[1].stamp_s, Some(0.04));
        assert_eq!(scan.frames[1].valid_count(), 7);
    }

    #[test]
    fn header_and_comments_are_optional_and_blank_fields_default() {
        let scan = parse_scan_csv("\u{feff},0,0.01,,,1.0,2.0\r\n\r\n").unwrap();
        assert_eq!(scan.sensor, None);
        assert_eq!(scan.model, None);
        let f = &scan.frames[0];
        assert_eq!(f.stamp_s, None);
        assert_eq!(f.range_min_m, 0.0);
        assert_eq!(f.range_max_m, f64::INFINITY);
        assert_eq!(f.ranges_m, vec![1.0, 2.0]);
    }

    #[test]
    fn round_trips_exactly() {
        let scan = parse_scan_csv(EXAMPLE).unwrap();
        let text = to_csv_string(&scan);
        let again = parse_scan_csv(&text).unwrap();
        assert_eq!(again.sensor, scan.sensor);
        assert_eq!(again.model, scan.model);
        for (a, b) in again.frames.iter().zip(&scan.frames) {
            assert_eq!(a.stamp_s, b.stamp_s);
            assert_eq!(a.angle_min_rad.to_bits(), b.angle_min_rad.to_bits());
            assert_eq!(
                a.angle_increment_rad.to_bits(),
                b.angle_increment_rad.to_bits()
            );
            assert_eq!(
                (a.range_min_m, a.range_max_m),
                (b.range_min_m, b.range_max_m)
            );
            for i in 0..a.ranges_m.len() {
                assert_eq!(a.valid_range_m(i), b.valid_range_m(i), "beam {i}");
            }
        }
        // Awkward values survive too: unbounded range_max, no stamp, tiny numbers.
        let odd = parse_scan_csv(",1e-7,0.1234567890123456,,,0.1,0.30000000000000004\n").unwrap();
        let back = parse_scan_csv(&to_csv_string(&odd)).unwrap();
        assert_eq!(back, odd);
    }

    #[test]
    fn round_trips_through_a_file_and_leaves_no_temp_file() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("positioning.csv");
        let scan = parse_scan_csv(EXAMPLE).unwrap();
        write_scan_csv(&path, &scan).unwrap();
        let back = read_scan_csv(&path).unwrap();
        assert_eq!(back.frames.len(), 2);
        assert_eq!(back.frames[1].ranges_m, scan.frames[1].ranges_m);
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    }

    fn error(text: &str) -> String {
        parse_scan_csv(text).unwrap_err()
    }

    #[test]
    fn a_bad_number_names_line_and_column() {
        let err =
            error("# c\nstamp,angle_min,angle_increment,range_min,range_max\n0,0,0.1,,,1.0,x1,2\n");
        assert_eq!(err, "line 3, column 7 (r1): \"x1\" is not a number");
        let err = error("0,zero,0.1,,,1.0\n");
        assert_eq!(
            err,
            "line 1, column 2 (angle_min): \"zero\" is not a number"
        );
    }

    #[test]
    fn angles_must_be_finite() {
        let err = error("0,0,,,,1.0\n");
        assert!(
            err.starts_with("line 1, column 3 (angle_increment): must be a finite"),
            "{err}"
        );
        let err = error("0,nan,0.1,,,1.0\n");
        assert!(err.contains("column 2 (angle_min)"), "{err}");
        let err = error("inf,0,0.1,,,1.0\n");
        assert!(err.contains("column 1 (stamp)"), "{err}");
    }

    #[test]
    fn structural_errors_are_refused() {
        assert!(error("0,0,0.1,,\n").starts_with("line 1: 5 fields"));
        assert_eq!(error("# only\n\n"), "no data lines (scan has no frames)");
        let err = error("0,0,0.1,,,1,2,3\n\n0,0,0.1,,,1,2\n");
        assert!(
            err.starts_with("line 3: 2 ranges, but line 1 has 3"),
            "{err}"
        );
        let err = error("0,0,0.1,,,1\nstamp,angle_min,angle_increment,range_min,range_max\n");
        assert_eq!(err, "line 2: header line after data lines");
        let err = error("stamp,angle_max,angle_increment,range_min,range_max\n0,0,0.1,,,1\n");
        assert!(
            err.starts_with("line 1, column 2: header must start with"),
            "{err}"
        );
        let err = error("0,0,0.1,5,1,1\n");
        assert!(err.contains("do not form a range"), "{err}");
        let err = error("# sensor: lms\n0,0,0.1,,,1\n");
        assert!(err.starts_with("line 1: unknown sensor \"lms\""), "{err}");
    }

    #[test]
    fn scan_validation_runs() {
        assert!(error("0,0,0,,,1,2\n").contains("angle_increment must be non-zero"));
        assert!(error("0,0,0.1,,,0,,nan\n").contains("no valid returns"));
        assert!(error("0,0,0.1,,,1,2\n0,0.5,0.1,,,1,2\n").contains("other beam angles"));
    }

    #[test]
    fn read_errors_name_the_file() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("acquisition.csv");
        let err = read_scan_csv(&path).unwrap_err().to_string();
        assert!(err.starts_with(&path.display().to_string()), "{err}");
        std::fs::write(&path, "0,0,0.1,,,1,oops\n").unwrap();
        let err = read_scan_csv(&path).unwrap_err().to_string();
        assert_eq!(
            err,
            format!(
                "{}: line 1, column 7 (r1): \"oops\" is not a number",
                path.display()
            )
        );
    }
}
