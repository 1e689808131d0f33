//! Writing bags in every storage this crate reads: for the tests, the
//! benchmarks and the simulator (a simulated rig can be written as the bag a
//! real one would record). LaserScan topics by default, any other message
//! type declared by its [`MessageType`] (the pose messages' are in
//! `pose_defs.rs`). Streams like the readers: memory stays at one chunk
//! (MCAP, ROS 1) or one transaction batch (SQLite).

use std::collections::BTreeMap;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

use super::laserscan::{self, LaserScanMsg};
use super::ros1::{Ros1Compression, Ros1Writer};
use super::Encoding;
use crate::{Error, Result};

/// How a message type is declared in a bag: its ROS 1 name, md5sum and
/// message definition, its ROS 2 name and `ros2msg` schema text.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct MessageType {
    pub ros1_name: &'static str,
    pub ros1_md5: &'static str,
    pub ros1_definition: &'static str,
    pub ros2_name: &'static str,
    pub ros2_schema: &'static str,
}

/// `sensor_msgs/LaserScan`.
pub const LASER_SCAN: MessageType = MessageType {
    ros1_name: "sensor_msgs/LaserScan",
    ros1_md5: laserscan::ROS1_MD5,
    ros1_definition: laserscan::ROS1_DEFINITION,
    ros2_name: "sensor_msgs/msg/LaserScan",
    ros2_schema: laserscan::ROS2_SCHEMA,
};

/// Chunk compression of an MCAP file.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum McapCompression {
    None,
    Zstd,
    Lz4,
}

impl McapCompression {
    fn to_mcap(self) -> Option<mcap::Compression> {
        match self {
            McapCompression::None => None,
            McapCompression::Zstd => Some(mcap::Compression::Zstd),
            McapCompression::Lz4 => Some(mcap::Compression::Lz4),
        }
    }
}

/// Which bag to write.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BagKind {
    /// ROS 2 MCAP.
    Mcap(McapCompression),
    /// ROS 2 SQLite3 (`.db3`).
    Sqlite,
    /// ROS 1 format 2.0.
    Ros1(Ros1Compression),
}

impl BagKind {
    /// The storage file's usual extension.
    pub fn extension(self) -> &'static str {
        match self {
            BagKind::Mcap(_) => "mcap",
            BagKind::Sqlite => "db3",
            BagKind::Ros1(_) => "bag",
        }
    }
}

enum Sink {
    Mcap {
        writer: Box<mcap::Writer<BufWriter<std::fs::File>>>,
        /// Schema ids by ROS 2 type name, added as topics declare them.
        schemas: BTreeMap<&'static str, u16>,
    },
    Sqlite {
        conn: rusqlite::Connection,
        pending: usize,
    },
    Ros1(Ros1Writer),
}

/// A LaserScan bag being written; [`ScanBagWriter::finish`] closes it.
pub struct ScanBagWriter {
    path: PathBuf,
    kind: BagKind,
    sink: Sink,
    topics: Vec<(String, u32)>,
    counts: BTreeMap<String, u64>,
    span: Option<(u64, u64)>,
}

fn mcap_err(path: &Path, e: mcap::McapError) -> Error {
    Error::format(path, format!("writing MCAP: {e}"))
}

fn db_err(path: &Path, e: rusqlite::Error) -> Error {
    Error::format(path, format!("writing SQLite3: {e}"))
}

const SQLITE_BATCH: usize = 2000;

impl ScanBagWriter {
    /// Creates (or replaces) the storage file at `path`.
    pub fn create(path: &Path, kind: BagKind) -> Result<ScanBagWriter> {
        let sink = match kind {
            BagKind::Mcap(compression) => {
                let file = std::fs::File::create(path).map_err(|e| Error::io(path, e))?;
                let writer = mcap::WriteOptions::new()
                    .profile("ros2")
                    .compression(compression.to_mcap())
                    .chunk_size(Some(1 << 20))
                    .create(BufWriter::new(file))
                    .map_err(|e| mcap_err(path, e))?;
                Sink::Mcap {
                    writer: Box::new(writer),
                    schemas: BTreeMap::new(),
                }
            }
            BagKind::Sqlite => {
                if path.exists() {
                    std::fs::remove_file(path).map_err(|e| Error::io(path, e))?;
                }
                let conn = rusqlite::Connection::open(path).map_err(|e| db_err(path, e))?;
                conn.execute_batch(
                    "PRAGMA journal_mode=MEMORY; PRAGMA synchronous=OFF;
                     CREATE TABLE schema(schema_version INTEGER PRIMARY KEY, ros_distro TEXT NOT NULL);
                     INSERT INTO schema VALUES (3, 'humble');
                     CREATE TABLE topics(id INTEGER PRIMARY KEY, name TEXT NOT NULL, type TEXT NOT NULL,
                        serialization_format TEXT NOT NULL, offered_qos_profiles TEXT NOT NULL);
                     CREATE TABLE messages(id INTEGER PRIMARY KEY, topic_id INTEGER NOT NULL,
                        timestamp INTEGER NOT NULL, data BLOB NOT NULL);
                     CREATE INDEX timestamp_idx ON messages (timestamp ASC);
                     BEGIN;",
                )
                .map_err(|e| db_err(path, e))?;
                Sink::Sqlite { conn, pending: 0 }
            }
            BagKind::Ros1(compression) => {
                Sink::Ros1(Ros1Writer::create(path, compression, 768 * 1024)?)
            }
        };
        Ok(ScanBagWriter {
            path: path.to_path_buf(),
            kind,
            sink,
            topics: Vec::new(),
            counts: BTreeMap::new(),
            span: None,
        })
    }

    /// Declares a LaserScan topic; returns its handle for [`Self::write_scan`].
    pub fn add_topic(&mut self, topic: &str) -> Result<usize> {
        self.add_typed_topic(topic, &LASER_SCAN)
    }

    /// Declares a topic of message type `ty`; returns its handle for
    /// [`Self::write_raw`].
    pub fn add_typed_topic(&mut self, topic: &str, ty: &MessageType) -> Result<usize> {
        let path = self.path.clone();
        let id = match &mut self.sink {
            Sink::Mcap { writer, schemas } => {
                let schema = match schemas.get(ty.ros2_name) {
                    Some(&id) => id,
                    None => {
                        let id = writer
                            .add_schema(ty.ros2_name, "ros2msg", ty.ros2_schema.as_bytes())
                            .map_err(|e| mcap_err(&path, e))?;
                        schemas.insert(ty.ros2_name, id);
                        id
                    }
                };
                u32::from(
                    writer
                        .add_channel(schema, topic, "cdr", &BTreeMap::new())
                        .map_err(|e| mcap_err(&path, e))?,
                )
            }
            Sink::Sqlite { conn, .. } => {
                let id = self.topics.len() as u32 + 1;
                conn.execute(
                    "INSERT INTO topics (id, name, type, serialization_format, offered_qos_profiles) VALUES (?1, ?2, ?3, 'cdr', '')",
                    rusqlite::params![id, topic, ty.ros2_name],
                )
                .map_err(|e| db_err(&path, e))?;
                id
            }
            Sink::Ros1(writer) => {
                writer.add_connection(topic, ty.ros1_name, ty.ros1_md5, ty.ros1_definition)
            }
        };
        self.topics.push((topic.to_string(), id));
        self.counts.insert(topic.to_string(), 0);
        Ok(self.topics.len() - 1)
    }

    /// The encoding this bag's messages are in.
    pub fn encoding(&self) -> Encoding {
        match self.kind {
            BagKind::Ros1(_) => Encoding::Ros1,
            _ => Encoding::Cdr,
        }
    }

    /// Writes one scan on `topic` (a handle from [`Self::add_topic`]) logged at `log_time_ns`.
    pub fn write_scan(&mut self, topic: usize, log_time_ns: u64, msg: &LaserScanMsg) -> Result<()> {
        let data = msg.encode(self.encoding());
        self.write_raw(topic, log_time_ns, &data)
    }

    /// Writes already-serialised bytes on `topic` (for corrupt-message tests).
    pub fn write_raw(&mut self, topic: usize, log_time_ns: u64, data: &[u8]) -> Result<()> {
        let path = self.path.clone();
        let (name, id) = self
            .topics
            .get(topic)
            .cloned()
            .ok_or_else(|| Error::InvalidInput(format!("no topic handle {topic}")))?;
        match &mut self.sink {
            Sink::Mcap { writer, .. } => {
                let sequence = self.counts.get(&name).copied().unwrap_or(0) as u32;
                writer
                    .write_to_known_channel(
                        &mcap::records::MessageHeader {
                            channel_id: id as u16,
                            sequence,
                            log_time: log_time_ns,
                            publish_time: log_time_ns,
                        },
                        data,
                    )
                    .map_err(|e| mcap_err(&path, e))?;
            }
            Sink::Sqlite { conn, pending } => {
                conn.prepare_cached(
                    "INSERT INTO messages (topic_id, timestamp, data) VALUES (?1, ?2, ?3)",
                )
                .and_then(|mut s| s.execute(rusqlite::params![id, log_time_ns as i64, data]))
                .map_err(|e| db_err(&path, e))?;
                *pending += 1;
                if *pending >= SQLITE_BATCH {
                    conn.execute_batch("COMMIT; BEGIN;")
                        .map_err(|e| db_err(&path, e))?;
                    *pending = 0;
                }
            }
            Sink::Ros1(writer) => writer.write(id, log_time_ns, data)?,
        }
        *self.counts.entry(name).or_insert(0) += 1;
        self.span = Some(match self.span {
            None => (log_time_ns, log_time_ns),
            Some((a, b)) => (a.min(log_time_ns), b.max(log_time_ns)),
        });
        Ok(())
    }

    /// Closes the file (summary, index). Returns the messages written per topic.
    pub fn finish(self) -> Result<BTreeMap<String, u64>> {
        let path = self.path.clone();
        match self.sink {
            Sink::Mcap { mut writer, .. } => {
                writer.finish().map_err(|e| mcap_err(&path, e))?;
            }
            Sink::Sqlite { conn, .. } => {
                conn.execute_batch("COMMIT;")
                    .map_err(|e| db_err(&path, e))?;
            }
            Sink::Ros1(writer) => writer.finish()?,
        }
        Ok(self.counts)
    }
}

/// Writes a rosbag2 `metadata.yaml` for one storage file in `dir`.
pub fn write_metadata_yaml(
    dir: &Path,
    file_name: &str,
    kind: BagKind,
    counts: &BTreeMap<String, u64>,
    span_ns: (u64, u64),
) -> Result<()> {
    let storage = match kind {
        BagKind::Sqlite => "sqlite3",
        _ => "mcap",
    };
    let total: u64 = counts.values().sum();
    let mut text = format!(
        "rosbag2_bagfile_information:\n  version: 5\n  storage_identifier: {storage}\n  duration:\n    nanoseconds: {}\n  starting_time:\n    nanoseconds_since_epoch: {}\n  message_count: {total}\n  topics_with_message_count:\n",
        span_ns.1.saturating_sub(span_ns.0),
        span_ns.0
    );
    for (topic, count) in counts {
        text.push_str(&format!(
            "    - topic_metadata:\n        name: {topic}\n        type: sensor_msgs/msg/LaserScan\n        serialization_format: cdr\n        offered_qos_profiles: ''\n      message_count: {count}\n"
        ));
    }
    text.push_str(&format!(
        "  compression_format: ''\n  compression_mode: ''\n  relative_file_paths:\n    - {file_name}\n"
    ));
    crate::io::write_atomic(&dir.join("metadata.yaml"), text.as_bytes())
}

/// A recording of a rig that stops at each target placement and moves in
/// between, for [`write_drive`].
#[derive(Debug, Clone, PartialEq)]
pub struct DriveSpec {
    pub positioning_topic: String,
    pub acquisition_topic: String,
    /// Frames per second of each lidar.
    pub rate_hz: (f64, f64),
    /// Seconds the rig stands still at each placement.
    pub still_s: f64,
    /// Seconds it moves before the first, between, and after the last placement.
    pub move_s: f64,
    /// Log time of the first message (ns since the epoch).
    pub start_ns: u64,
}

impl Default for DriveSpec {
    fn default() -> Self {
        DriveSpec {
            positioning_topic: "/positioning/scan".into(),
            acquisition_topic: "/acquisition/scan".into(),
            rate_hz: (50.0, 10.0),
            still_s: 2.0,
            move_s: 1.0,
            start_ns: 1_700_000_000_000_000_000,
        }
    }
}

/// Writes a drive past `captures` (each a static placement): while still
/// at placement `k`, each lidar's frames cycle through that capture's
/// frames; while moving, the ranges of the capture's first frame are
/// stretched by a growing factor (every beam moves, as when the platform
/// drives). Returns each placement's still interval (log time, ns).
pub fn write_drive(
    path: &Path,
    kind: BagKind,
    captures: &[crate::scan::Capture],
    spec: &DriveSpec,
) -> Result<Vec<(u64, u64)>> {
    let mut writer = ScanBagWriter::create(path, kind)?;
    let topics = [
        writer.add_topic(&spec.positioning_topic)?,
        writer.add_topic(&spec.acquisition_topic)?,
    ];
    let frame_ids = ["laser_positioning", "laser_acquisition"];
    let mut intervals = Vec::new();
    let mut t0 = spec.start_ns;
    let ns = |secs: f64| (secs * 1e9).round() as u64;
    let seg = |writer: &mut ScanBagWriter,
               t0: u64,
               secs: f64,
               capture: &crate::scan::Capture,
               moving: bool|
     -> Result<()> {
        let mut events: Vec<(u64, usize, usize)> = Vec::new();
        for (k, rate) in [spec.rate_hz.0, spec.rate_hz.1].into_iter().enumerate() {
            let n = (secs * rate).round() as usize;
            // The acquisition lidar's clock runs 3 ms after the positioning one.
            let lag = if k == 1 { 3_000_000 } else { 0 };
            events.extend((0..n).map(|i| (t0 + lag + ns(i as f64 / rate), k, i)));
        }
        events.sort_unstable();
        for (t, k, i) in events {
            let scan = if k == 0 {
                &capture.positioning
            } else {
                &capture.acquisition
            };
            if scan.frames.is_empty() {
                continue;
            }
            let mut frame = scan.frames[if moving { 0 } else { i % scan.frames.len() }].clone();
            if moving {
                let stretch = 1.0 + 0.03 * (1.0 + i as f64);
                for r in &mut frame.ranges_m {
                    *r *= stretch;
                }
            }
            let msg = LaserScanMsg::from_frame(&frame, i128::from(t), frame_ids[k]);
            writer.write_scan(topics[k], t, &msg)?;
        }
        Ok(())
    };
    for capture in captures {
        seg(&mut writer, t0, spec.move_s, capture, true)?;
        t0 += ns(spec.move_s);
        seg(&mut writer, t0, spec.still_s, capture, false)?;
        intervals.push((t0, t0 + ns(spec.still_s)));
        t0 += ns(spec.still_s);
    }
    if let Some(last) = captures.last() {
        seg(&mut writer, t0, spec.move_s, last, true)?;
    }
    writer.finish()?;
    Ok(intervals)
}
