//! Hokuyo SCIP 2.0, the command side and the device side's encoder: what
//! the driver sends (`SCIP2.0`, `VV`, `PP`, `II`, `BM`, `QT`, `GD`, `MD`),
//! how the emulator reads it, and how the emulator's replies are built
//! (every line checksummed as [`super::scip::parse_reply`] verifies).

use super::scip::checksum;

/// One SCIP 2.0 command.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ScipCommand {
    /// Switch a SCIP 1.1 sensor to SCIP 2.0 (answered `0` or `0E` when already in 2.0).
    Scip20,
    /// Version: vendor, product, firmware, protocol, serial.
    Version,
    /// Parameters: model, DMIN, DMAX, ARES, AMIN, AMAX, AFRT, SCAN.
    Parameters,
    /// State: laser, scan speed, measurement mode, time.
    State,
    /// Laser on.
    LaserOn,
    /// Laser off and any stream stopped.
    Quit,
    /// Reset.
    Reset,
    /// One scan of 3-character values (`GS` for 2-character ones).
    Get {
        first: u32,
        last: u32,
        cluster: u32,
        three_chars: bool,
    },
    /// A stream of scans (`MD`, or `MS` with 2-character values); `count` 0 is endless.
    Stream {
        first: u32,
        last: u32,
        cluster: u32,
        interval: u32,
        count: u32,
        three_chars: bool,
    },
}

impl ScipCommand {
    /// The command line as sent (with its LF).
    pub fn encode(&self) -> Vec<u8> {
        let text = match self {
            ScipCommand::Scip20 => "SCIP2.0".to_string(),
            ScipCommand::Version => "VV".to_string(),
            ScipCommand::Parameters => "PP".to_string(),
            ScipCommand::State => "II".to_string(),
            ScipCommand::LaserOn => "BM".to_string(),
            ScipCommand::Quit => "QT".to_string(),
            ScipCommand::Reset => "RS".to_string(),
            ScipCommand::Get {
                first,
                last,
                cluster,
                three_chars,
            } => format!(
                "{}{first:04}{last:04}{cluster:02}",
                if *three_chars { "GD" } else { "GS" }
            ),
            ScipCommand::Stream {
                first,
                last,
                cluster,
                interval,
                count,
                three_chars,
            } => format!(
                "{}{first:04}{last:04}{cluster:02}{interval:01}{count:02}",
                if *three_chars { "MD" } else { "MS" }
            ),
        };
        let mut bytes = text.into_bytes();
        bytes.push(b'\n');
        bytes
    }

    /// Reads one command line (without its LF), for the device side.
    pub fn parse(line: &[u8]) -> Option<ScipCommand> {
        let text = std::str::from_utf8(line).ok()?.trim_end_matches('\r');
        let num = |range: std::ops::Range<usize>| -> Option<u32> { text.get(range)?.parse().ok() };
        Some(match text.get(..2)? {
            _ if text == "SCIP2.0" => ScipCommand::Scip20,
            "VV" => ScipCommand::Version,
            "PP" => ScipCommand::Parameters,
            "II" => ScipCommand::State,
            "BM" => ScipCommand::LaserOn,
            "QT" => ScipCommand::Quit,
            "RS" => ScipCommand::Reset,
            "GD" | "GS" => ScipCommand::Get {
                first: num(2..6)?,
                last: num(6..10)?,
                cluster: num(10..12)?,
                three_chars: text.starts_with("GD"),
            },
            "MD" | "MS" => ScipCommand::Stream {
                first: num(2..6)?,
                last: num(6..10)?,
                cluster: num(10..12)?,
                interval: num(12..13)?,
                count: num(13..15)?,
                three_chars: text.starts_with("MD"),
            },
            _ => return None,
        })
    }
}

/// Appends `line` and its checksum character and LF.
fn push_line(out: &mut Vec<u8>, line: &[u8]) {
    out.extend_from_slice(line);
    out.push(checksum(line));
    out.push(b'\n');
}

/// A reply with no data lines: the echo, the status and the empty line.
pub fn encode_status(echo: &str, status: &str) -> Vec<u8> {
    let mut out = Vec::with_capacity(echo.len() + 6);
    out.extend_from_slice(echo.as_bytes());
    out.push(b'\n');
    push_line(&mut out, status.as_bytes());
    out.push(b'\n');
    out
}

/// A `VV`/`PP`/`II` reply: `KEY:value;` lines (the checksum leaves out the `;`).
pub fn encode_info(echo: &str, pairs: &[(&str, String)]) -> Vec<u8> {
    let mut out = Vec::new();
    out.extend_from_slice(echo.as_bytes());
    out.push(b'\n');
    push_line(&mut out, b"00");
    for (key, value) in pairs {
        let line = format!("{key}:{value}");
        out.extend_from_slice(line.as_bytes());
        out.push(b';');
        out.push(checksum(line.as_bytes()));
        out.push(b'\n');
    }
    out.push(b'\n');
    out
}

/// Encodes `value` in `width` characters of 6 bits (the top bits dropped).
pub fn encode_value(value: u32, width: usize, out: &mut Vec<u8>) {
    for k in (0..width).rev() {
        out.push(((value >> (6 * k)) & 0x3F) as u8 + 0x30);
    }
}

/// A scan reply: echo, status (`00` for `GD`, `99` for a streamed scan),
/// the timestamp, then the values in lines of at most 64 characters.
pub fn encode_scan(
    echo: &str,
    status: &str,
    timestamp_ms: u32,
    values: &[u32],
    width: usize,
) -> Vec<u8> {
    let mut data = Vec::with_capacity(values.len() * width);
    for &v in values {
        encode_value(v, width, &mut data);
    }
    let mut out = Vec::with_capacity(data.len() + data.len() / 32 + 32);
    out.extend_from_slice(echo.as_bytes());
    out.push(b'\n');
    push_line(&mut out, status.as_bytes());
    let mut stamp = Vec::with_capacity(4);
    encode_value(timestamp_ms & 0xFF_FFFF, 4, &mut stamp);
    push_line(&mut out, &stamp);
    for chunk in data.chunks(64) {
        push_line(&mut out, chunk);
    }
    out.push(b'\n');
    out
}

/// A SCIP 2.0 status of `command` (`BM`, `GD`/`MD`, ...) in words.
pub fn status_meaning(command: &str, status: &str) -> &'static str {
    let scan = matches!(command.get(..2), Some("GD" | "GS" | "MD" | "MS"));
    match (status, scan) {
        ("00", _) => "ok",
        ("99", _) => "ok, streamed data",
        ("01", false) if command.starts_with("BM") => {
            "the laser cannot be switched on (malfunction)"
        }
        ("02", false) if command.starts_with("BM") => "laser already on",
        ("01", true) => "the starting step is not a number",
        ("02", true) => "the end step is not a number",
        ("03", true) => "the cluster count is not a number",
        ("04", true) => "the end step is out of range",
        ("05", true) => "the end step is smaller than the starting step",
        ("06", true) => "the scan interval is not a number",
        ("07", true) => "the scan count is not a number",
        ("10", true) => "the laser is off",
        ("98", _) => "resumed after the laser was checked",
        ("0E", _) => "command not supported",
        (s, _) if s.starts_with('5') => "hardware trouble (see the URG's manual)",
        _ => "see the SCIP 2.0 specification",
    }
}

#[cfg(test)]
mod tests {
    use super::super::scip::{decode_value, parse_info, parse_reply, parse_scan};
    use super::*;

    #[test]
    fn commands_round_trip() {
        let commands = [
            ScipCommand::Scip20,
            ScipCommand::Version,
            ScipCommand::Parameters,
            ScipCommand::State,
            ScipCommand::LaserOn,
            ScipCommand::Quit,
            ScipCommand::Reset,
            ScipCommand::Get {
                first: 44,
                last: 725,
                cluster: 1,
                three_chars: true,
            },
            ScipCommand::Stream {
                first: 44,
                last: 725,
                cluster: 2,
                interval: 0,
                count: 0,
                three_chars: false,
            },
        ];
        for c in commands {
            let bytes = c.encode();
            assert_eq!(bytes.last(), Some(&b'\n'));
            assert_eq!(ScipCommand::parse(&bytes[..bytes.len() - 1]), Some(c));
        }
        assert_eq!(
            ScipCommand::Get {
                first: 44,
                last: 725,
                cluster: 1,
                three_chars: true
            }
            .encode(),
            b"GD0044072501\n"
        );
        assert_eq!(ScipCommand::parse(b"GDxx"), None);
        assert_eq!(ScipCommand::parse(b"ZZ"), None);
    }

    #[test]
    fn status_codes_mean_what_the_specification_says_per_command() {
        assert_eq!(status_meaning("BM", "02"), "laser already on");
        assert!(status_meaning("BM", "01").contains("malfunction"));
        assert!(status_meaning("MD0044072501000", "04").contains("out of range"));
        assert!(status_meaning("GD0044072501", "05").contains("smaller"));
        assert!(status_meaning("GD0044072501", "10").contains("off"));
    }

    #[test]
    fn encoded_replies_decode() {
        let values: Vec<u32> = (0..682).map(|k| 20 + k * 7).collect();
        let bytes = encode_scan("MD0044072501000", "99", 0x123456, &values, 3);
        let scan = parse_scan(&parse_reply(&bytes).unwrap()).unwrap();
        assert_eq!(scan.values, values);
        assert_eq!(scan.timestamp_ms, 0x123456);
        let two = encode_scan("GS0044014301", "00", 7, &values[..100], 2);
        let scan = parse_scan(&parse_reply(&two).unwrap()).unwrap();
        assert_eq!(scan.values.len(), 100, "{scan:?}");
        let info = encode_info(
            "VV",
            &[("SERI", "H0000001".into()), ("PROT", "SCIP 2.0".into())],
        );
        let map = parse_info(&parse_reply(&info).unwrap()).unwrap();
        assert_eq!(map["SERI"], "H0000001");
        assert_eq!(
            parse_reply(&encode_status("BM", "02")).unwrap().status,
            "02"
        );
        let mut v = Vec::new();
        encode_value(5432, 3, &mut v);
        assert_eq!(&v, b"1Dh");
        assert_eq!(decode_value(&v).unwrap(), 5432);
    }

    proptest::proptest! {
        /// Any bytes: the reply parser and the scan decoder answer, never panic.
        #[test]
        fn arbitrary_bytes_never_panic(bytes in proptest::collection::vec(proptest::prelude::any::<u8>(), 0..400)) {
            if let Ok(reply) = parse_reply(&bytes) {
                let _ = parse_scan(&reply);
                let _ = parse_info(&reply);
            }
            let mut splitter = super::super::scip::ReplySplitter::default();
            splitter.push(&bytes);
            while splitter.next_reply().is_some() {}
        }

        /// Scans cut into arbitrary chunks come out of the splitter whole and decode.
        #[test]
        fn replies_split_anywhere_come_back_whole(
            values in proptest::collection::vec(0u32..4096, 1..300),
            cuts in proptest::collection::vec(1usize..200, 1..20),
        ) {
            let last = 44 + values.len() as u32 - 1;
            let echo = format!("GD0044{last:04}01");
            let one = encode_scan(&echo, "00", 99, &values, 3);
            let stream: Vec<u8> = [one.clone(), one.clone()].concat();
            let mut splitter = super::super::scip::ReplySplitter::default();
            let mut replies = Vec::new();
            let mut at = 0;
            for cut in cuts.iter().cycle() {
                if at >= stream.len() {
                    break;
                }
                let end = (at + cut).min(stream.len());
                splitter.push(&stream[at..end]);
                at = end;
                while let Some(r) = splitter.next_reply() {
                    replies.push(r);
                }
            }
            proptest::prop_assert_eq!(replies.len(), 2);
            for r in replies {
                let scan = parse_scan(&parse_reply(&r).unwrap()).unwrap();
                proptest::prop_assert_eq!(&scan.values, &values);
            }
        }
    }
}
