//! `sensor_msgs/LaserScan` in both wire formats: ROS 1 serialisation
//! (little-endian, packed) and ROS 2 CDR (encapsulation header, aligned),
//! decoded into a [`LaserScanMsg`] and from there into the core's
//! [`ScanFrame`] (metres, radians, counter-clockwise as REP-103; a
//! clockwise driver's negative increment is normalised like any file's).
//!
//! Decoding never trusts a length: every string and array length is checked
//! against the bytes left before anything is allocated.

use crate::scan::ScanFrame;

use super::Encoding;

/// A decoded `sensor_msgs/LaserScan`.
#[derive(Debug, Clone, PartialEq)]
pub struct LaserScanMsg {
    /// `header.stamp` (ns since the epoch; may be 0 when the driver left it unset).
    pub stamp_ns: i128,
    pub frame_id: String,
    pub angle_min: f32,
    pub angle_max: f32,
    pub angle_increment: f32,
    pub time_increment: f32,
    pub scan_time: f32,
    pub range_min: f32,
    pub range_max: f32,
    pub ranges: Vec<f32>,
    pub intensities: Vec<f32>,
}

/// ROS 1 md5sum of `sensor_msgs/LaserScan`.
pub const ROS1_MD5: &str = "90c7ef2dc6895d81024acba2ac42f369";

/// The message definition (ROS 1 `message_definition`, ROS 2 `ros2msg` schema
/// text without the Header's dependency for ROS 2: see [`ros2_schema`]).
pub const ROS1_DEFINITION: &str = "Header header\nfloat32 angle_min\nfloat32 angle_max\nfloat32 angle_increment\nfloat32 time_increment\nfloat32 scan_time\nfloat32 range_min\nfloat32 range_max\nfloat32[] ranges\nfloat32[] intensities\n\n================================================================================\nMSG: std_msgs/Header\nuint32 seq\ntime stamp\nstring frame_id\n";

/// The `ros2msg` schema text of `sensor_msgs/msg/LaserScan`, as rosbag2 writes it.
pub fn ros2_schema() -> &'static str {
    ROS2_SCHEMA
}

/// The `ros2msg` schema text of `sensor_msgs/msg/LaserScan` (see [`ros2_schema`]).
pub const ROS2_SCHEMA: &str = "std_msgs/Header header\nfloat32 angle_min\nfloat32 angle_max\nfloat32 angle_increment\nfloat32 time_increment\nfloat32 scan_time\nfloat32 range_min\nfloat32 range_max\nfloat32[] ranges\nfloat32[] intensities\n\n================================================================================\nMSG: std_msgs/Header\nbuiltin_interfaces/Time stamp\nstring frame_id\n\n================================================================================\nMSG: builtin_interfaces/Time\nint32 sec\nuint32 nanosec\n";

impl LaserScanMsg {
    /// The seven `float32` fields in wire order (see [`FLOAT_NAMES`]).
    pub fn floats(&self) -> [f32; 7] {
        [
            self.angle_min,
            self.angle_max,
            self.angle_increment,
            self.time_increment,
            self.scan_time,
            self.range_min,
            self.range_max,
        ]
    }

    /// Decodes `data` in `encoding`; the error says what is wrong (not the file).
    pub fn decode(data: &[u8], encoding: Encoding) -> Result<LaserScanMsg, String> {
        match encoding {
            Encoding::Ros1 => decode_ros1(data),
            Encoding::Cdr => decode_cdr(data),
        }
    }

    /// Encodes in `encoding` (for the tests' and benchmarks' bag writers).
    pub fn encode(&self, encoding: Encoding) -> Vec<u8> {
        match encoding {
            Encoding::Ros1 => encode_ros1(self),
            Encoding::Cdr => encode_cdr(self),
        }
    }

    /// The header stamp in seconds since the epoch, or `fallback_ns` (the
    /// bag's log time) when the driver left the stamp at zero.
    pub fn stamp_s_or(&self, fallback_ns: u64) -> f64 {
        let ns = if self.stamp_ns > 0 {
            self.stamp_ns
        } else {
            fallback_ns as i128
        };
        ns as f64 * 1e-9
    }

    /// The message as a core frame, stamped `stamp_s`: ranges outside
    /// `[range_min, range_max]` or non-finite are no return (the frame's
    /// own `valid_range_m` applies the limits); a clockwise scan is normalised.
    pub fn to_frame(&self, stamp_s: f64) -> ScanFrame {
        let range_min = f64::from(self.range_min);
        let range_max = f64::from(self.range_max);
        let mut frame = ScanFrame {
            stamp_s: Some(stamp_s),
            angle_min_rad: f64::from(self.angle_min),
            angle_increment_rad: f64::from(self.angle_increment),
            range_min_m: if range_min.is_finite() && range_min >= 0.0 {
                range_min
            } else {
                0.0
            },
            range_max_m: if range_max.is_finite() && range_max > 0.0 {
                range_max
            } else {
                f64::INFINITY
            },
            ranges_m: self
                .ranges
                .iter()
                .map(|&r| {
                    if r.is_finite() {
                        f64::from(r)
                    } else {
                        f64::NAN
                    }
                })
                .collect(),
            intensities: (!self.intensities.is_empty()
                && self.intensities.len() == self.ranges.len())
            .then(|| self.intensities.iter().map(|&v| f64::from(v)).collect()),
            time_increment_s: Some(f64::from(self.time_increment))
                .filter(|dt| dt.is_finite() && *dt != 0.0),
        };
        frame.normalise();
        frame
    }

    /// A message carrying `frame` (ranges as f32; no return as NaN).
    pub fn from_frame(frame: &ScanFrame, stamp_ns: i128, frame_id: &str) -> LaserScanMsg {
        let n = frame.ranges_m.len();
        let f32_or_inf = |v: f64| {
            if v.is_finite() {
                v as f32
            } else {
                f32::INFINITY
            }
        };
        LaserScanMsg {
            stamp_ns,
            frame_id: frame_id.to_string(),
            angle_min: frame.angle_min_rad as f32,
            angle_max: frame.bearing_rad(n.saturating_sub(1)) as f32,
            angle_increment: frame.angle_increment_rad as f32,
            time_increment: frame.time_increment_s.map_or(0.0, |dt| dt as f32),
            scan_time: 0.0,
            range_min: frame.range_min_m as f32,
            range_max: f32_or_inf(frame.range_max_m),
            ranges: frame
                .ranges_m
                .iter()
                .map(|&r| if r.is_finite() { r as f32 } else { f32::NAN })
                .collect(),
            intensities: frame
                .intensities
                .as_ref()
                .map(|v| v.iter().map(|&i| i as f32).collect())
                .unwrap_or_default(),
        }
    }
}

/// A cursor over message bytes; `align` is relative to `origin` (CDR aligns
/// from the end of the encapsulation header; ROS 1 never aligns).
struct Cursor<'a> {
    data: &'a [u8],
    pos: usize,
    origin: usize,
    little: bool,
}

impl<'a> Cursor<'a> {
    fn take(&mut self, n: usize, what: &str) -> Result<&'a [u8], String> {
        let end = self.pos.checked_add(n).filter(|&e| e <= self.data.len());
        match end {
            Some(end) => {
                let bytes = &self.data[self.pos..end];
                self.pos = end;
                Ok(bytes)
            }
            None => Err(format!(
                "LaserScan truncated: {what} needs {n} bytes at byte {}, message has {}",
                self.pos,
                self.data.len()
            )),
        }
    }

    fn align(&mut self, to: usize) {
        let rel = self.pos - self.origin;
        let pad = (to - rel % to) % to;
        self.pos = (self.pos + pad).min(self.data.len());
    }

    fn u32(&mut self, what: &str) -> Result<u32, String> {
        let b = self.take(4, what)?;
        let a = [b[0], b[1], b[2], b[3]];
        Ok(if self.little {
            u32::from_le_bytes(a)
        } else {
            u32::from_be_bytes(a)
        })
    }

    fn f32(&mut self, what: &str) -> Result<f32, String> {
        Ok(f32::from_bits(self.u32(what)?))
    }

    fn string(&mut self, what: &str, nul_terminated: bool) -> Result<String, String> {
        let len = self.u32(what)? as usize;
        let bytes = self.take(len, what)?;
        let bytes = if nul_terminated {
            bytes.strip_suffix(&[0]).unwrap_or(bytes)
        } else {
            bytes
        };
        Ok(String::from_utf8_lossy(bytes).into_owned())
    }

    fn f32_array(&mut self, what: &str, aligned: bool) -> Result<Vec<f32>, String> {
        if aligned {
            self.align(4);
        }
        let len = self.u32(what)? as usize;
        let bytes = self.take(len.saturating_mul(4), what)?;
        Ok(bytes
            .chunks_exact(4)
            .map(|b| {
                let a = [b[0], b[1], b[2], b[3]];
                f32::from_bits(if self.little {
                    u32::from_le_bytes(a)
                } else {
                    u32::from_be_bytes(a)
                })
            })
            .collect())
    }
}

/// The names of [`LaserScanMsg::floats`], in wire order.
const FLOAT_NAMES: [&str; 7] = [
    "angle_min",
    "angle_max",
    "angle_increment",
    "time_increment",
    "scan_time",
    "range_min",
    "range_max",
];

fn body(
    c: &mut Cursor<'_>,
    stamp_ns: i128,
    frame_id: String,
    aligned: bool,
) -> Result<LaserScanMsg, String> {
    if aligned {
        c.align(4);
    }
    let mut f = [0f32; 7];
    for (v, name) in f.iter_mut().zip(FLOAT_NAMES) {
        *v = c.f32(name)?;
    }
    let ranges = c.f32_array("ranges", aligned)?;
    let intensities = c.f32_array("intensities", aligned)?;
    Ok(LaserScanMsg {
        stamp_ns,
        frame_id,
        angle_min: f[0],
        angle_max: f[1],
        angle_increment: f[2],
        time_increment: f[3],
        scan_time: f[4],
        range_min: f[5],
        range_max: f[6],
        ranges,
        intensities,
    })
}

fn decode_ros1(data: &[u8]) -> Result<LaserScanMsg, String> {
    let mut c = Cursor {
        data,
        pos: 0,
        origin: 0,
        little: true,
    };
    let _seq = c.u32("header.seq")?;
    let sec = c.u32("header.stamp.sec")?;
    let nsec = c.u32("header.stamp.nsec")?;
    let frame_id = c.string("header.frame_id", false)?;
    body(
        &mut c,
        i128::from(sec) * 1_000_000_000 + i128::from(nsec),
        frame_id,
        false,
    )
}

fn decode_cdr(data: &[u8]) -> Result<LaserScanMsg, String> {
    let header = data
        .get(..4)
        .ok_or_else(|| "CDR message shorter than its 4-byte encapsulation header".to_string())?;
    let little = match header[1] {
        0x00 | 0x02 => false,
        0x01 | 0x03 => true,
        other => {
            return Err(format!(
            "unsupported CDR encapsulation 0x{:02x}{other:02x} (expected CDR little or big endian)",
            header[0]
        ))
        }
    };
    let mut c = Cursor {
        data,
        pos: 4,
        origin: 4,
        little,
    };
    let sec = c.u32("header.stamp.sec")? as i32;
    let nanosec = c.u32("header.stamp.nanosec")?;
    let frame_id = c.string("header.frame_id", true)?;
    body(
        &mut c,
        i128::from(sec) * 1_000_000_000 + i128::from(nanosec),
        frame_id,
        true,
    )
}

fn split_stamp(stamp_ns: i128) -> (i64, u32) {
    let sec = stamp_ns.div_euclid(1_000_000_000);
    let nsec = stamp_ns.rem_euclid(1_000_000_000);
    (sec as i64, nsec as u32)
}

fn push_floats(out: &mut Vec<u8>, m: &LaserScanMsg) {
    for v in m.floats() {
        out.extend_from_slice(&v.to_le_bytes());
    }
}

fn push_array(out: &mut Vec<u8>, values: &[f32]) {
    out.extend_from_slice(&(values.len() as u32).to_le_bytes());
    for v in values {
        out.extend_from_slice(&v.to_le_bytes());
    }
}

fn encode_ros1(m: &LaserScanMsg) -> Vec<u8> {
    let (sec, nsec) = split_stamp(m.stamp_ns);
    let mut out = Vec::with_capacity(64 + 8 * m.ranges.len());
    out.extend_from_slice(&0u32.to_le_bytes());
    out.extend_from_slice(&(sec as u32).to_le_bytes());
    out.extend_from_slice(&nsec.to_le_bytes());
    out.extend_from_slice(&(m.frame_id.len() as u32).to_le_bytes());
    out.extend_from_slice(m.frame_id.as_bytes());
    push_floats(&mut out, m);
    push_array(&mut out, &m.ranges);
    push_array(&mut out, &m.intensities);
    out
}

fn encode_cdr(m: &LaserScanMsg) -> Vec<u8> {
    let (sec, nsec) = split_stamp(m.stamp_ns);
    let mut out = Vec::with_capacity(64 + 8 * m.ranges.len());
    out.extend_from_slice(&[0x00, 0x01, 0x00, 0x00]);
    out.extend_from_slice(&(sec as i32).to_le_bytes());
    out.extend_from_slice(&nsec.to_le_bytes());
    out.extend_from_slice(&(m.frame_id.len() as u32 + 1).to_le_bytes());
    out.extend_from_slice(m.frame_id.as_bytes());
    out.push(0);
    while (out.len() - 4) % 4 != 0 {
        out.push(0);
    }
    push_floats(&mut out, m);
    push_array(&mut out, &m.ranges);
    push_array(&mut out, &m.intensities);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> LaserScanMsg {
        LaserScanMsg {
            stamp_ns: 1_663_929_585_502_548_227,
            frame_id: "laser".into(),
            angle_min: -2.356,
            angle_max: 2.356,
            angle_increment: 0.0087,
            time_increment: 1e-5,
            scan_time: 0.02,
            range_min: 0.05,
            range_max: 20.0,
            ranges: vec![1.0, 2.5, f32::INFINITY, 0.0, 3.25],
            intensities: vec![10.0, 20.0, 0.0, 0.0, 30.0],
        }
    }

    #[test]
    fn both_encodings_round_trip() {
        for enc in [Encoding::Ros1, Encoding::Cdr] {
            for id in ["", "l", "la", "las", "laser"] {
                let mut m = sample();
                m.frame_id = id.into();
                let back = LaserScanMsg::decode(&m.encode(enc), enc).unwrap();
                assert_eq!(back, m, "{enc:?} frame id {id:?}");
            }
        }
    }

    #[test]
    fn cdr_big_endian_is_read() {
        let m = sample();
        // Build a big-endian CDR message by hand: header, then every field big-endian.
        let mut out = vec![0x00, 0x00, 0x00, 0x00];
        let (sec, nsec) = split_stamp(m.stamp_ns);
        out.extend_from_slice(&(sec as i32).to_be_bytes());
        out.extend_from_slice(&nsec.to_be_bytes());
        out.extend_from_slice(&6u32.to_be_bytes());
        out.extend_from_slice(b"laser\0");
        out.extend_from_slice(&[0, 0]);
        for v in m.floats() {
            out.extend_from_slice(&v.to_be_bytes());
        }
        for arr in [&m.ranges, &m.intensities] {
            out.extend_from_slice(&(arr.len() as u32).to_be_bytes());
            for v in arr.iter() {
                out.extend_from_slice(&v.to_be_bytes());
            }
        }
        assert_eq!(LaserScanMsg::decode(&out, Encoding::Cdr).unwrap(), m);
    }

    #[test]
    fn every_truncation_is_an_error_not_a_panic() {
        for enc in [Encoding::Ros1, Encoding::Cdr] {
            let bytes = sample().encode(enc);
            for n in 0..bytes.len() {
                let e = LaserScanMsg::decode(&bytes[..n], enc);
                assert!(e.is_err(), "{enc:?} cut at {n} decoded");
            }
        }
    }

    #[test]
    fn a_huge_array_length_is_refused_before_allocating() {
        let mut bytes = sample().encode(Encoding::Ros1);
        // ranges' length sits after seq, sec, nsec, len+"laser", 7 floats.
        let at = 12 + 4 + 5 + 28;
        bytes[at..at + 4].copy_from_slice(&u32::MAX.to_le_bytes());
        let e = LaserScanMsg::decode(&bytes, Encoding::Ros1).unwrap_err();
        assert!(e.contains("ranges"), "{e}");
    }

    #[test]
    fn frame_keeps_bearings_and_marks_no_returns() {
        let m = sample();
        let f = m.to_frame(m.stamp_s_or(0));
        assert_eq!(f.ranges_m.len(), 5);
        assert!((f.angle_min_rad - f64::from(m.angle_min)).abs() < 1e-12);
        assert_eq!(f.valid_range_m(0), Some(1.0));
        assert_eq!(f.valid_range_m(2), None, "inf is no return");
        assert_eq!(f.valid_range_m(3), None, "0 is below range_min");
        assert!((f.stamp_s.unwrap() - 1_663_929_585.502_548_2).abs() < 1e-6);
    }

    #[test]
    fn clockwise_scans_are_normalised() {
        let mut m = sample();
        m.angle_min = 1.0;
        m.angle_increment = -0.1;
        let f = m.to_frame(0.0);
        assert!(f.angle_increment_rad > 0.0);
        assert!((f.angle_min_rad - (1.0 - 0.4)).abs() < 1e-6);
        assert_eq!(f.ranges_m[0], 3.25, "the last beam is now the first");
    }

    #[test]
    fn zero_stamp_falls_back_to_log_time() {
        let mut m = sample();
        m.stamp_ns = 0;
        assert_eq!(m.stamp_s_or(2_500_000_000), 2.5);
    }
}
