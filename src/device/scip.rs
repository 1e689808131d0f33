//! Hokuyo SCIP 2.0, the reply side: a reply is the echoed command, a
//! status line, then lines each ending in a checksum character, then an
//! empty line. Checksum: `(sum of the line's bytes & 0x3F) + 0x30`, over
//! the line before it (for `KEY:value;c` lines, over `KEY:value`). Values
//! are 2, 3 or 4 characters of 6 bits each (`c − 0x30`), most significant
//! first; a scan's data lines are concatenated (checksums removed) before
//! they are cut into values. Ranges below DMIN (20 mm on the URG-04LX) are
//! error codes, not distances. See urg_library (`urg_sensor.c`) and the
//! SCIP 2.0 specification.

use std::collections::BTreeMap;

/// What is wrong with a reply (one line; the caller adds where it came from).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ScipError {
    #[error("reply line {line}: checksum {found:?}, expected {expected:?}")]
    Checksum {
        line: usize,
        found: char,
        expected: char,
    },
    #[error("reply line {line} is empty where a checksummed line was expected")]
    EmptyLine { line: usize },
    #[error("character 0x{0:02x} is not SCIP-encoded (0x30..0x6f)")]
    BadCharacter(u8),
    #[error("reply has {0} lines: too short for a SCIP reply")]
    TooShort(usize),
    #[error("{0}")]
    Malformed(String),
}

/// The checksum character of `bytes`.
pub fn checksum(bytes: &[u8]) -> u8 {
    let sum: u32 = bytes.iter().map(|&b| u32::from(b)).sum();
    ((sum & 0x3F) as u8) + 0x30
}

/// Decodes one value of 2, 3 or 4 characters.
pub fn decode_value(chars: &[u8]) -> Result<u32, ScipError> {
    chars.iter().try_fold(0u32, |v, &c| {
        if (0x30..0x70).contains(&c) {
            Ok((v << 6) | u32::from(c - 0x30))
        } else {
            Err(ScipError::BadCharacter(c))
        }
    })
}

/// One reply, its lines split and checked.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Reply {
    /// The command as echoed (`GD0044072501`, `VV`, `BM`).
    pub echo: String,
    /// The two-character status (`00` ok, `99` ok for streamed scans, `02` laser already on, ...).
    pub status: String,
    /// The lines after the status, without their checksum character.
    pub lines: Vec<Vec<u8>>,
}

/// Splits one reply (LF line ends; a trailing empty line optional) and
/// verifies every checksum (the status line's too).
pub fn parse_reply(bytes: &[u8]) -> Result<Reply, ScipError> {
    let mut lines: Vec<&[u8]> = bytes.split(|&b| b == b'\n').collect();
    while lines.last().is_some_and(|l| l.is_empty()) {
        lines.pop();
    }
    if lines.len() < 2 {
        return Err(ScipError::TooShort(lines.len()));
    }
    let echo = String::from_utf8_lossy(lines[0]).into_owned();
    // Only identity replies have `KEY:value;` lines; in a scan, ';' is a data character.
    let info = matches!(lines[0].get(..2), Some(b"VV") | Some(b"PP") | Some(b"II"));
    let strip = |k: usize, line: &[u8]| -> Result<Vec<u8>, ScipError> {
        let (body, sum) = match line.split_last() {
            Some((&sum, body)) if !body.is_empty() => (body, sum),
            _ => return Err(ScipError::EmptyLine { line: k + 1 }),
        };
        // An info line's checksum leaves out its ';' separator.
        let covered = if info && k >= 2 {
            body.strip_suffix(b";").unwrap_or(body)
        } else {
            body
        };
        let expected = checksum(covered);
        if sum != expected {
            return Err(ScipError::Checksum {
                line: k + 1,
                found: char::from(sum),
                expected: char::from(expected),
            });
        }
        Ok(body.to_vec())
    };
    let status_line = lines[1];
    // SCIP 2.0 checksums the status line; the checksum-less "0" of a SCIP 1.1
    // sensor answering `SCIP2.0` is read by the driver without this parser.
    let status = strip(1, status_line)?;
    let mut rest = Vec::with_capacity(lines.len() - 2);
    for (k, line) in lines.iter().enumerate().skip(2) {
        rest.push(strip(k, line)?);
    }
    Ok(Reply {
        echo,
        status: String::from_utf8_lossy(&status).into_owned(),
        lines: rest,
    })
}

/// A decoded GD / MD scan.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ScipScan {
    pub first_step: u32,
    pub last_step: u32,
    pub cluster: u32,
    /// The sensor's timestamp (ms, wraps at 2²⁴).
    pub timestamp_ms: u32,
    /// One value per cluster (mm; below DMIN: an error code).
    pub values: Vec<u32>,
}

/// Decodes a `GD`/`GS` (3 or 2 characters per value) or `MD`/`MS` reply.
pub fn parse_scan(reply: &Reply) -> Result<ScipScan, ScipError> {
    let echo = reply.echo.as_bytes();
    let width = match echo.get(..2) {
        Some(b"GD") | Some(b"MD") => 3,
        Some(b"GS") | Some(b"MS") => 2,
        _ => {
            return Err(ScipError::Malformed(format!(
                "not a scan reply: {}",
                reply.echo
            )))
        }
    };
    let field = |range: std::ops::Range<usize>| -> Result<u32, ScipError> {
        std::str::from_utf8(echo.get(range).unwrap_or_default())
            .ok()
            .and_then(|s| s.parse().ok())
            .ok_or_else(|| ScipError::Malformed(format!("bad scan command echo {}", reply.echo)))
    };
    let (first_step, last_step, cluster) = (field(2..6)?, field(6..10)?, field(10..12)?.max(1));
    if !matches!(reply.status.as_str(), "00" | "99") {
        return Err(ScipError::Malformed(format!(
            "scan refused with status {}",
            reply.status
        )));
    }
    let (stamp, data) = reply
        .lines
        .split_first()
        .ok_or_else(|| ScipError::Malformed("scan reply without a timestamp".into()))?;
    if stamp.len() != 4 {
        return Err(ScipError::Malformed(format!(
            "timestamp has {} characters, expected 4",
            stamp.len()
        )));
    }
    let timestamp_ms = decode_value(stamp)?;
    let joined: Vec<u8> = data.concat();
    if !joined.len().is_multiple_of(width) {
        return Err(ScipError::Malformed(format!(
            "{} data characters are not a whole number of {width}-character values",
            joined.len()
        )));
    }
    let values = joined
        .chunks(width)
        .map(decode_value)
        .collect::<Result<Vec<u32>, _>>()?;
    let expected = (last_step.saturating_sub(first_step) / cluster + 1) as usize;
    if last_step < first_step || values.len() != expected {
        return Err(ScipError::Malformed(format!(
            "{} values for steps {first_step}..{last_step} in clusters of {cluster} (expected {expected})",
            values.len()
        )));
    }
    Ok(ScipScan {
        first_step,
        last_step,
        cluster,
        timestamp_ms,
        values,
    })
}

/// The `KEY:value` pairs of a `VV`, `PP` or `II` reply.
pub fn parse_info(reply: &Reply) -> Result<BTreeMap<String, String>, ScipError> {
    let mut out = BTreeMap::new();
    for line in &reply.lines {
        let text = String::from_utf8_lossy(line);
        let text = text.strip_suffix(';').unwrap_or(&text);
        let (key, value) = text
            .split_once(':')
            .ok_or_else(|| ScipError::Malformed(format!("info line without ':': {text}")))?;
        out.insert(key.to_string(), value.to_string());
    }
    Ok(out)
}

/// Bearing (rad, REP-103: counter-clockwise from the sensor's front) of
/// `step`, for a sensor whose front step is `afrt` of `ares` per turn.
pub fn step_bearing_rad(step: u32, afrt: u32, ares: u32) -> f64 {
    (f64::from(step) - f64::from(afrt)) * std::f64::consts::TAU / f64::from(ares.max(1))
}

/// Cuts a byte stream into replies (each ends in an empty line), holding at
/// most [`ReplySplitter::CAP`] bytes: a stream with no reply end in that
/// much is garbage and is dropped (counted).
#[derive(Debug, Default)]
pub struct ReplySplitter {
    buf: Vec<u8>,
    /// Bytes dropped because no reply ended in them.
    pub dropped_bytes: u64,
    /// Times bytes were dropped.
    pub drops: u64,
}

impl ReplySplitter {
    pub const CAP: usize = 64 * 1024;

    pub fn push(&mut self, bytes: &[u8]) {
        self.buf.extend_from_slice(bytes);
        if self.buf.len() > Self::CAP && find_end(&self.buf).is_none() {
            // Keep the last byte: it may be the first LF of an end.
            let drop = self.buf.len() - 1;
            self.dropped_bytes += drop as u64;
            self.drops += 1;
            self.buf.drain(..drop);
        }
    }

    /// The next complete reply (with its final LF LF), or `None`.
    pub fn next_reply(&mut self) -> Option<Vec<u8>> {
        // Empty lines before a reply (a stray LF) are skipped.
        let lead = self.buf.iter().take_while(|&&b| b == b'\n').count();
        if lead > 0 {
            self.buf.drain(..lead);
        }
        let end = find_end(&self.buf)?;
        Some(self.buf.drain(..end + 2).collect())
    }

    /// Forgets everything buffered (after a reconnect).
    pub fn clear(&mut self) {
        self.buf.clear();
    }
}

fn find_end(buf: &[u8]) -> Option<usize> {
    buf.windows(2).position(|w| w == b"\n\n")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_specification_test_vectors_decode() {
        assert_eq!(decode_value(b"CB").unwrap(), 1234);
        assert_eq!(decode_value(b"1Dh").unwrap(), 5432);
        assert_eq!(decode_value(b"m2@0").unwrap(), 16_000_000);
        assert_eq!(decode_value(b"0\x7f"), Err(ScipError::BadCharacter(0x7f)));
        assert_eq!(checksum(b"00"), b'P');
        assert_eq!(checksum(b"PROT:SCIP 2.0"), b'N');
    }

    #[test]
    fn a_wrong_checksum_names_its_line() {
        let e = parse_reply(b"BM\n02S\n\n").unwrap_err();
        assert_eq!(
            e,
            ScipError::Checksum {
                line: 2,
                found: 'S',
                expected: 'R'
            }
        );
        assert!(parse_reply(b"BM\n").is_err());
        assert_eq!(parse_reply(b"BM\n02R\n\n").unwrap().status, "02");
        // In a scan, a data line may end in ';' (value 11): it is checksummed like any character.
        let line = b"00;";
        let scan = [
            b"GD0044004401\n00P\n" as &[u8],
            b"ZR3h7\n",
            line,
            &[checksum(line)],
            b"\n\n",
        ]
        .concat();
        let s = parse_scan(&parse_reply(&scan).unwrap()).unwrap();
        assert_eq!(s.values, vec![decode_value(b"00;").unwrap()]);
    }

    #[test]
    fn the_step_angles_follow_the_front_step() {
        assert_eq!(step_bearing_rad(384, 384, 1024), 0.0);
        let left = step_bearing_rad(640, 384, 1024);
        assert!(
            (left - std::f64::consts::FRAC_PI_2).abs() < 1e-12,
            "+90° is left"
        );
    }

    fn shared(name: &str) -> Option<Vec<u8>> {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../shared/data/hokuyo")
            .join(name);
        match std::fs::read(&path) {
            Ok(b) => Some(b),
            Err(_) => {
                eprintln!(
                    "skipped: {} not found (real URG replies live in ../shared/data)",
                    path.display()
                );
                None
            }
        }
    }

    /// The real URG-04LX-UG01 replies: every checksum verifies, 682 values
    /// of steps 44..725, ranges within DMIN..DMAX where they are ranges.
    #[test]
    fn the_real_urg_scans_decode() {
        for name in ["a", "b", "c"] {
            let Some(bytes) = shared(&format!("urg04lx_ug01_GD0044072501_capture_{name}.scip"))
            else {
                return;
            };
            let scan = parse_scan(&parse_reply(&bytes).unwrap()).unwrap();
            assert_eq!(
                (scan.first_step, scan.last_step, scan.cluster),
                (44, 725, 1)
            );
            assert_eq!(scan.values.len(), 682, "capture {name}");
            let ranges: Vec<u32> = scan.values.iter().copied().filter(|&v| v >= 20).collect();
            assert!(
                ranges.len() > 300,
                "capture {name}: {} ranges",
                ranges.len()
            );
            assert!(
                ranges.iter().all(|&r| r <= 5600),
                "capture {name}: beyond DMAX"
            );
            let mut corrupt = bytes.clone();
            corrupt[40] ^= 0x01;
            assert!(matches!(
                parse_reply(&corrupt),
                Err(ScipError::Checksum { .. })
            ));
        }
    }

    #[test]
    fn the_real_identity_and_laser_on_replies() {
        let Some(bytes) = shared("urg04lx_ug01_VV_BM_responses.scip") else {
            return;
        };
        let text = bytes.split(|&b| b == b'\n').collect::<Vec<_>>();
        let blank = text.iter().position(|l| l.is_empty()).unwrap();
        let vv: Vec<u8> = text[..blank].join(&b'\n');
        let info = parse_info(&parse_reply(&vv).unwrap()).unwrap();
        assert_eq!(info["SERI"], "H1510998");
        assert!(info["FIRM"].starts_with("3.4.03"));
        assert_eq!(info["PROT"], "SCIP 2.0");
        let bm: Vec<u8> = text[blank + 1..].join(&b'\n');
        assert_eq!(parse_reply(&bm).unwrap().status, "02", "laser already on");
    }
}
