//! ROS 2 bags in SQLite3 storage (`.db3`, rosbag2's default up to Humble),
//! read through `rusqlite` with SQLite bundled (nothing to install). The
//! `topics` table gives names, types and serialisation formats; `messages`
//! is streamed row by row in insertion order, so memory stays at one row.

use std::ops::ControlFlow;
use std::path::{Path, PathBuf};

use rusqlite::{Connection, OpenFlags};

use super::{BagFormat, BagReader, Encoding, RawMessage, ReadFilter, TopicInfo};
use crate::{Error, Result};

/// A rosbag2 SQLite3 storage file opened read-only.
pub struct SqliteBag {
    path: PathBuf,
    conn: Connection,
    /// `topics.id` of each topic, in the order of `topics`.
    ids: Vec<i64>,
    topics: Vec<TopicInfo>,
    span_ns: Option<(u64, u64)>,
}

fn db_error(path: &Path, e: rusqlite::Error) -> Error {
    Error::format(path, format!("not a readable rosbag2 SQLite3 file: {e}"))
}

impl SqliteBag {
    /// Opens `path` read-only and reads its topic table and per-topic counts.
    pub fn open(path: &Path) -> Result<SqliteBag> {
        let mut head = [0u8; 16];
        {
            use std::io::Read;
            let mut f = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
            let n = f.read(&mut head).map_err(|e| Error::io(path, e))?;
            if n < 16 || &head != b"SQLite format 3\0" {
                return Err(Error::format(
                    path,
                    "not an SQLite3 file (it does not start with \"SQLite format 3\")",
                ));
            }
        }
        let conn = Connection::open_with_flags(
            path,
            OpenFlags::SQLITE_OPEN_READ_ONLY | OpenFlags::SQLITE_OPEN_NO_MUTEX,
        )
        .map_err(|e| db_error(path, e))?;
        let mut ids = Vec::new();
        let mut topics = Vec::new();
        {
            let mut stmt = conn
                .prepare("SELECT id, name, type, serialization_format FROM topics ORDER BY id")
                .map_err(|e| db_error(path, e))?;
            let rows = stmt
                .query_map([], |row| {
                    Ok((
                        row.get::<_, i64>(0)?,
                        row.get::<_, String>(1)?,
                        row.get::<_, String>(2)?,
                        row.get::<_, String>(3)?,
                    ))
                })
                .map_err(|e| db_error(path, e))?;
            for row in rows {
                let (id, name, message_type, format) = row.map_err(|e| db_error(path, e))?;
                ids.push(id);
                topics.push(TopicInfo {
                    name,
                    message_type,
                    encoding: if format.eq_ignore_ascii_case("ros1") {
                        Encoding::Ros1
                    } else {
                        Encoding::Cdr
                    },
                    message_count: Some(0),
                });
            }
        }
        let mut span: Option<(u64, u64)> = None;
        {
            let mut stmt = conn
                .prepare(
                    "SELECT topic_id, COUNT(*), MIN(timestamp), MAX(timestamp) FROM messages GROUP BY topic_id",
                )
                .map_err(|e| db_error(path, e))?;
            let rows = stmt
                .query_map([], |row| {
                    Ok((
                        row.get::<_, i64>(0)?,
                        row.get::<_, i64>(1)?,
                        row.get::<_, i64>(2)?,
                        row.get::<_, i64>(3)?,
                    ))
                })
                .map_err(|e| db_error(path, e))?;
            for row in rows {
                let (id, count, first, last) = row.map_err(|e| db_error(path, e))?;
                if let Some(k) = ids.iter().position(|&i| i == id) {
                    topics[k].message_count = Some(count.max(0) as u64);
                }
                let (first, last) = (first.max(0) as u64, last.max(0) as u64);
                span = Some(match span {
                    None => (first, last),
                    Some((a, b)) => (a.min(first), b.max(last)),
                });
            }
        }
        Ok(SqliteBag {
            path: path.to_path_buf(),
            conn,
            ids,
            topics,
            span_ns: span,
        })
    }
}

impl BagReader for SqliteBag {
    fn path(&self) -> &Path {
        &self.path
    }

    fn format(&self) -> BagFormat {
        BagFormat::Sqlite
    }

    fn topics(&self) -> &[TopicInfo] {
        &self.topics
    }

    fn time_span_ns(&self) -> Option<(u64, u64)> {
        self.span_ns
    }

    fn warnings(&self) -> Vec<String> {
        Vec::new()
    }

    fn read(
        &mut self,
        filter: &ReadFilter,
        visit: &mut dyn FnMut(RawMessage<'_>) -> ControlFlow<()>,
    ) -> Result<()> {
        let path = self.path.clone();
        let (from, to) = filter.window_ns.unwrap_or((0, u64::MAX));
        let to = i64::try_from(to).unwrap_or(i64::MAX);
        let from = i64::try_from(from).unwrap_or(i64::MAX);
        let mut stmt = self
            .conn
            .prepare(
                "SELECT topic_id, timestamp, data FROM messages WHERE timestamp >= ?1 AND timestamp <= ?2 ORDER BY id",
            )
            .map_err(|e| db_error(&path, e))?;
        let mut rows = stmt
            .query(rusqlite::params![from, to])
            .map_err(|e| db_error(&path, e))?;
        while let Some(row) = rows.next().map_err(|e| db_error(&path, e))? {
            let topic_id: i64 = row.get(0).map_err(|e| db_error(&path, e))?;
            let Some(k) = self.ids.iter().position(|&i| i == topic_id) else {
                continue;
            };
            let topic = &self.topics[k].name;
            let stamp: i64 = row.get(1).map_err(|e| db_error(&path, e))?;
            let stamp = stamp.max(0) as u64;
            if !filter.wants(topic, stamp) {
                continue;
            }
            let data = row
                .get_ref(2)
                .and_then(|v| v.as_blob().map_err(rusqlite::Error::from))
                .map_err(|e| db_error(&path, e))?;
            if visit(RawMessage {
                topic,
                log_time_ns: stamp,
                data,
            })
            .is_break()
            {
                break;
            }
        }
        Ok(())
    }
}
