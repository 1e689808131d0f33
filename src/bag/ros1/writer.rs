//! [`Ros1Writer`]: writes a ROS 1 bag (format 2.0) the way `rosbag record`
//! does, streaming: one chunk in memory, the index at the end.
//!
//! Layout: version line; bag header (padded to 4096 bytes, rewritten by
//! [`Ros1Writer::finish`]); per chunk a chunk record (a connection record
//! the first time a connection is used, then message data records) followed
//! by one index data record per connection in it; at `index_pos` every
//! connection record, then one chunk info record per chunk.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::{BufWriter, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};

use super::chunk::Ros1Compression;
use super::record::{
    encode_fields, encode_record, time_bytes, BAG_HEADER_PADDED, OP_BAG_HEADER, OP_CHUNK,
    OP_CHUNK_INFO, OP_CONNECTION, OP_INDEX_DATA, OP_MSG_DATA, VERSION_LINE,
};
use crate::{Error, Result};

/// A connection as the writer keeps it.
struct WConnection {
    topic: String,
    /// The connection record's data: topic, type, md5sum, message_definition.
    data: Vec<u8>,
    /// Whether its record went into a chunk yet.
    written: bool,
}

/// One written chunk, for its chunk info record.
struct WChunk {
    pos: u64,
    start: [u8; 8],
    end: [u8; 8],
    counts: Vec<(u32, u32)>,
}

/// Writes a ROS 1 bag (format 2.0) that `rosbag` and other readers accept.
/// Memory: one chunk (about `chunk_threshold_bytes`) plus its index entries.
/// A writer dropped without [`finish`](Self::finish) leaves a bag whose
/// header says `index_pos` 0, like an interrupted `rosbag record`: readers
/// (this crate's too) then scan its chunks.
pub struct Ros1Writer {
    path: PathBuf,
    out: BufWriter<File>,
    /// Bytes written so far (the offset of the next record).
    pos: u64,
    compression: Ros1Compression,
    chunk_threshold: usize,
    connections: Vec<WConnection>,
    chunks: Vec<WChunk>,
    /// The open chunk's uncompressed records.
    chunk: Vec<u8>,
    /// Per connection in the open chunk: (time, offset in the chunk).
    chunk_index: BTreeMap<u32, Vec<([u8; 8], u32)>>,
    chunk_span: Option<(u64, u64)>,
}

impl Ros1Writer {
    /// Creates (or truncates) `path` and writes the version line and a
    /// placeholder bag header. A chunk is closed once its uncompressed
    /// records reach `chunk_threshold_bytes` (`rosbag record` uses 768 KiB).
    pub fn create(
        path: impl AsRef<Path>,
        compression: Ros1Compression,
        chunk_threshold_bytes: usize,
    ) -> Result<Ros1Writer> {
        let path = path.as_ref().to_path_buf();
        let file = File::create(&path).map_err(|e| Error::io(&path, e))?;
        let mut writer = Ros1Writer {
            path,
            out: BufWriter::with_capacity(1 << 16, file),
            pos: 0,
            compression,
            chunk_threshold: chunk_threshold_bytes.max(1),
            connections: Vec::new(),
            chunks: Vec::new(),
            chunk: Vec::new(),
            chunk_index: BTreeMap::new(),
            chunk_span: None,
        };
        writer.put(VERSION_LINE)?;
        writer.put_bag_header(0)?;
        Ok(writer)
    }

    /// Declares a connection (a topic as one publisher sends it) and returns
    /// its id for [`write`](Self::write). Several connections may share a topic.
    pub fn add_connection(
        &mut self,
        topic: &str,
        message_type: &str,
        md5sum: &str,
        message_definition: &str,
    ) -> u32 {
        let data = encode_fields(&[
            ("md5sum", md5sum.as_bytes()),
            ("message_definition", message_definition.as_bytes()),
            ("topic", topic.as_bytes()),
            ("type", message_type.as_bytes()),
        ]);
        self.connections.push(WConnection {
            topic: topic.to_string(),
            data,
            written: false,
        });
        (self.connections.len() - 1) as u32
    }

    /// Appends one message on connection `conn`, logged at `log_time_ns`
    /// (ns since the epoch).
    pub fn write(&mut self, conn: u32, log_time_ns: u64, data: &[u8]) -> Result<()> {
        let Some(connection) = self.connections.get_mut(conn as usize) else {
            return Err(Error::InvalidInput(format!(
                "{}: connection {conn} was never added",
                self.path.display()
            )));
        };
        let time = time_bytes(log_time_ns).ok_or_else(|| {
            Error::InvalidInput(format!(
                "{}: log time {log_time_ns} ns is past what a ROS 1 time holds",
                self.path.display()
            ))
        })?;
        if u32::try_from(data.len()).is_err() {
            return Err(Error::InvalidInput(format!(
                "{}: a message of {} bytes is too big for a ROS 1 bag",
                self.path.display(),
                data.len()
            )));
        }
        let conn_bytes = conn.to_le_bytes();
        if !connection.written {
            connection.written = true;
            encode_record(
                &mut self.chunk,
                &[
                    ("conn", &conn_bytes),
                    ("op", &[OP_CONNECTION]),
                    ("topic", connection.topic.as_bytes()),
                ],
                &connection.data,
            );
        }
        let offset = self.chunk.len() as u32;
        encode_record(
            &mut self.chunk,
            &[
                ("conn", &conn_bytes),
                ("op", &[OP_MSG_DATA]),
                ("time", &time),
            ],
            data,
        );
        self.chunk_index
            .entry(conn)
            .or_default()
            .push((time, offset));
        self.chunk_span = Some(
            self.chunk_span
                .map_or((log_time_ns, log_time_ns), |(a, b)| {
                    (a.min(log_time_ns), b.max(log_time_ns))
                }),
        );
        if self.chunk.len() >= self.chunk_threshold {
            self.close_chunk()?;
        }
        Ok(())
    }

    /// Closes the last chunk, writes the index (connections and chunk infos
    /// at `index_pos`) and rewrites the bag header to point at it.
    pub fn finish(mut self) -> Result<()> {
        self.close_chunk()?;
        let index_pos = self.pos;
        let mut rec = Vec::new();
        for (id, conn) in self.connections.iter().enumerate() {
            encode_record(
                &mut rec,
                &[
                    ("conn", &(id as u32).to_le_bytes()),
                    ("op", &[OP_CONNECTION]),
                    ("topic", conn.topic.as_bytes()),
                ],
                &conn.data,
            );
        }
        for chunk in &self.chunks {
            let data: Vec<u8> = chunk
                .counts
                .iter()
                .flat_map(|(id, n)| id.to_le_bytes().into_iter().chain(n.to_le_bytes()))
                .collect();
            encode_record(
                &mut rec,
                &[
                    ("chunk_pos", &chunk.pos.to_le_bytes()),
                    ("count", &(chunk.counts.len() as u32).to_le_bytes()),
                    ("end_time", &chunk.end),
                    ("op", &[OP_CHUNK_INFO]),
                    ("start_time", &chunk.start),
                    ("ver", &1u32.to_le_bytes()),
                ],
                &data,
            );
        }
        self.put(&rec)?;
        let io = |path: &Path, e| Error::io(path, e);
        self.out
            .seek(SeekFrom::Start(VERSION_LINE.len() as u64))
            .map_err(|e| io(&self.path, e))?;
        self.put_bag_header(index_pos)?;
        self.out.flush().map_err(|e| io(&self.path, e))?;
        self.out.get_ref().sync_all().map_err(|e| io(&self.path, e))
    }

    fn put(&mut self, bytes: &[u8]) -> Result<()> {
        self.out
            .write_all(bytes)
            .map_err(|e| Error::io(&self.path, e))?;
        self.pos += bytes.len() as u64;
        Ok(())
    }

    /// The bag header record, padded with spaces to 4096 bytes of header + data.
    fn put_bag_header(&mut self, index_pos: u64) -> Result<()> {
        let header = encode_fields(&[
            ("chunk_count", &(self.chunks.len() as u32).to_le_bytes()),
            ("conn_count", &(self.connections.len() as u32).to_le_bytes()),
            ("index_pos", &index_pos.to_le_bytes()),
            ("op", &[OP_BAG_HEADER]),
        ]);
        let padding = vec![b' '; BAG_HEADER_PADDED.saturating_sub(header.len())];
        let mut rec = Vec::with_capacity(BAG_HEADER_PADDED + 8);
        rec.extend_from_slice(&(header.len() as u32).to_le_bytes());
        rec.extend_from_slice(&header);
        rec.extend_from_slice(&(padding.len() as u32).to_le_bytes());
        rec.extend_from_slice(&padding);
        self.put(&rec)
    }

    /// Writes the open chunk (if any) and its index data records.
    fn close_chunk(&mut self) -> Result<()> {
        let Some((start_ns, end_ns)) = self.chunk_span.take() else {
            return Ok(());
        };
        let size = u32::try_from(self.chunk.len()).map_err(|_| {
            Error::InvalidInput(format!(
                "{}: a chunk of {} bytes is too big for a ROS 1 bag",
                self.path.display(),
                self.chunk.len()
            ))
        })?;
        let data = self
            .compression
            .compress(&self.chunk)
            .map_err(|e| Error::io(&self.path, e))?;
        let pos = self.pos;
        let mut rec = Vec::new();
        let header = encode_fields(&[
            ("compression", self.compression.name().as_bytes()),
            ("op", &[OP_CHUNK]),
            ("size", &size.to_le_bytes()),
        ]);
        rec.extend_from_slice(&(header.len() as u32).to_le_bytes());
        rec.extend_from_slice(&header);
        rec.extend_from_slice(&(data.len() as u32).to_le_bytes());
        self.put(&rec)?;
        self.put(&data)?;
        rec.clear();
        let mut counts = Vec::with_capacity(self.chunk_index.len());
        for (conn, entries) in std::mem::take(&mut self.chunk_index) {
            let mut data = Vec::with_capacity(entries.len() * 12);
            for (time, offset) in &entries {
                data.extend_from_slice(time);
                data.extend_from_slice(&offset.to_le_bytes());
            }
            encode_record(
                &mut rec,
                &[
                    ("conn", &conn.to_le_bytes()),
                    ("count", &(entries.len() as u32).to_le_bytes()),
                    ("op", &[OP_INDEX_DATA]),
                    ("ver", &1u32.to_le_bytes()),
                ],
                &data,
            );
            counts.push((conn, entries.len() as u32));
        }
        self.put(&rec)?;
        // Both were checked by `write`.
        let start = time_bytes(start_ns).unwrap_or_default();
        let end = time_bytes(end_ns).unwrap_or_default();
        self.chunks.push(WChunk {
            pos,
            start,
            end,
            counts,
        });
        self.chunk.clear();
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::super::chunk::{chunk_head_from, read_chunk_data};
    use super::super::record::{read_file_record, read_small_data, Fields, SliceRecords};
    use super::*;
    use std::collections::HashMap;
    use std::io::{Cursor, Read};

    /// The file laid out as the spec and `rosbag` lay it: after each chunk
    /// one index data record per connection in it, whose offsets point at
    /// that connection's message records; at index_pos every connection,
    /// then one chunk info per chunk.
    #[test]
    fn layout_follows_the_spec() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("layout.bag");
        let mut w = Ros1Writer::create(&path, Ros1Compression::Lz4, 700).unwrap();
        let a = w.add_connection(
            "/a",
            "std_msgs/String",
            "992ce8a1687cec8c8bd883ec73ca41d1",
            "string data\n",
        );
        let b = w.add_connection(
            "/b",
            "std_msgs/String",
            "992ce8a1687cec8c8bd883ec73ca41d1",
            "string data\n",
        );
        for i in 0..100u64 {
            let conn = if i % 4 == 0 { b } else { a };
            w.write(conn, 5_000_000_000 + i * 1_000_000, &[i as u8; 37])
                .unwrap();
        }
        w.finish().unwrap();
        let bytes = std::fs::read(&path).unwrap();
        let len = bytes.len() as u64;
        assert_eq!(&bytes[..13], VERSION_LINE);
        let mut r = Cursor::new(&bytes[..]);
        r.set_position(13);
        let head = read_file_record(&mut r, 13, len).unwrap();
        assert_eq!(head.end(), 13 + 8 + 4096);
        let f = head.fields().unwrap();
        assert_eq!(f.op().unwrap(), OP_BAG_HEADER);
        let index_pos = f.u64("index_pos").unwrap();
        let chunk_count = f.u32("chunk_count").unwrap();
        assert_eq!(f.u32("conn_count").unwrap(), 2);
        assert!(chunk_count > 3);

        let mut pos = head.end();
        let mut chunk_positions = Vec::new();
        let mut buf = Vec::new();
        let mut messages = 0;
        while pos < index_pos {
            r.set_position(pos);
            let rec = read_file_record(&mut r, pos, len).unwrap();
            assert_eq!(rec.fields().unwrap().op().unwrap(), OP_CHUNK);
            chunk_positions.push(pos);
            let chunk = chunk_head_from(rec).unwrap();
            read_chunk_data(&mut r, &chunk, &mut buf).unwrap();
            // offset → (conn, time) of every message record.
            let mut at = 0usize;
            let mut in_chunk = HashMap::new();
            for rec in SliceRecords::new(&buf, pos) {
                let rec = rec.unwrap();
                let header_len = u32::from_le_bytes(buf[at..at + 4].try_into().unwrap()) as usize;
                if rec.fields.op().unwrap() == OP_MSG_DATA {
                    let key = (
                        rec.fields.u32("conn").unwrap(),
                        rec.fields.time_ns("time").unwrap(),
                    );
                    in_chunk.insert(at as u32, key);
                }
                at += 8 + header_len + rec.data.len();
            }
            let conns: std::collections::BTreeSet<u32> = in_chunk.values().map(|k| k.0).collect();
            pos = chunk.record.end();
            for conn in conns {
                r.set_position(pos);
                let rec = read_file_record(&mut r, pos, len).unwrap();
                let data = read_small_data(&mut r, &rec).unwrap();
                let f = rec.fields().unwrap();
                assert_eq!(f.op().unwrap(), OP_INDEX_DATA);
                assert_eq!(f.u32("ver").unwrap(), 1);
                assert_eq!(f.u32("conn").unwrap(), conn);
                let count = f.u32("count").unwrap() as usize;
                assert_eq!(data.len(), count * 12);
                for e in data.chunks_exact(12) {
                    let t = super::super::record::time_ns_from_bytes(e[..8].try_into().unwrap());
                    let off = u32::from_le_bytes(e[8..].try_into().unwrap());
                    assert_eq!(in_chunk.get(&off), Some(&(conn, t)));
                    messages += 1;
                }
                pos = rec.end();
            }
        }
        assert_eq!(pos, index_pos);
        assert_eq!(messages, 100);
        assert_eq!(chunk_positions.len(), chunk_count as usize);
        let mut ops = Vec::new();
        while pos < len {
            r.set_position(pos);
            let rec = read_file_record(&mut r, pos, len).unwrap();
            let mut data = Vec::new();
            (&mut r)
                .take(u64::from(rec.data_len))
                .read_to_end(&mut data)
                .unwrap();
            let f = rec.fields().unwrap();
            let op = f.op().unwrap();
            if op == OP_CHUNK_INFO {
                let at = ops.iter().filter(|&&o| o == OP_CHUNK_INFO).count();
                assert_eq!(f.u64("chunk_pos").unwrap(), chunk_positions[at]);
            } else {
                assert_eq!(op, OP_CONNECTION);
                let inner = Fields::parse(&data, 0).unwrap();
                assert_eq!(inner.string("type").unwrap(), "std_msgs/String");
                assert!(inner.get("md5sum").is_some() && inner.get("message_definition").is_some());
            }
            ops.push(op);
            pos = rec.end();
        }
        let mut expect = vec![OP_CONNECTION; 2];
        expect.extend(vec![OP_CHUNK_INFO; chunk_count as usize]);
        assert_eq!(ops, expect);
    }
}
