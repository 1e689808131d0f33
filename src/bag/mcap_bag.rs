//! ROS 2 bags in MCAP storage, read through the `mcap` crate's streaming
//! (sans-I/O) readers: the summary section for the topic list, then one
//! linear pass that holds one chunk at a time (uncompressed, zstd, lz4).
//! A file without a summary (a recorder that did not close it) is indexed
//! by a linear pass, with a warning; a file cut off mid-record keeps the
//! messages before the cut, with a warning naming the byte.

use std::collections::{BTreeMap, HashMap};
use std::fs::File;
use std::io::{Read, Seek};
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};

use mcap::records::Record;
use mcap::sans_io::linear_reader::{LinearReadEvent, LinearReader};
use mcap::sans_io::summary_reader::{SummaryReadEvent, SummaryReader};

use super::{BagFormat, BagReader, Encoding, RawMessage, ReadFilter, TopicInfo};
use crate::{Error, Result};

/// An MCAP file opened for reading.
pub struct McapBag {
    path: PathBuf,
    topics: Vec<TopicInfo>,
    span_ns: Option<(u64, u64)>,
    warnings: Vec<String>,
}

fn mcap_error(path: &Path, e: mcap::McapError) -> Error {
    Error::format(path, format!("not a readable MCAP file: {e}"))
}

fn encoding_of(message_encoding: &str) -> Encoding {
    if message_encoding.eq_ignore_ascii_case("ros1") {
        Encoding::Ros1
    } else {
        Encoding::Cdr
    }
}

fn type_name(schema: Option<&str>, message_encoding: &str) -> String {
    let name = schema.unwrap_or("(no schema)");
    match message_encoding {
        "cdr" | "ros1" => name.to_string(),
        other => format!("{name} ({other})"),
    }
}

/// Per-topic counts and the time span, gathered as a pass goes.
#[derive(Default)]
struct Tally {
    topics: BTreeMap<String, TopicInfo>,
    channels: HashMap<u16, String>,
    span: Option<(u64, u64)>,
}

impl Tally {
    fn channel(&mut self, id: u16, topic: &str, message_type: String, encoding: Encoding) {
        self.channels.insert(id, topic.to_string());
        self.topics.entry(topic.to_string()).or_insert(TopicInfo {
            name: topic.to_string(),
            message_type,
            encoding,
            message_count: Some(0),
        });
    }

    fn message(&mut self, channel: u16, log_time: u64) {
        if let Some(t) = self
            .channels
            .get(&channel)
            .and_then(|name| self.topics.get_mut(name))
        {
            t.message_count = Some(t.message_count.unwrap_or(0) + 1);
        }
        self.span = Some(match self.span {
            None => (log_time, log_time),
            Some((a, b)) => (a.min(log_time), b.max(log_time)),
        });
    }
}

impl McapBag {
    /// Opens `path` and reads its summary (or, without one, indexes it by a pass).
    pub fn open(path: &Path) -> Result<McapBag> {
        let mut file = File::open(path).map_err(|e| Error::io(path, e))?;
        let mut magic = [0u8; 8];
        let n = file.read(&mut magic).map_err(|e| Error::io(path, e))?;
        if n < 8 || magic != *mcap::MAGIC {
            return Err(Error::format(
                path,
                "not an MCAP file (it does not start with the MCAP magic bytes)",
            ));
        }
        file.rewind().map_err(|e| Error::io(path, e))?;
        let summary = read_summary(&mut file);
        let mut bag = McapBag {
            path: path.to_path_buf(),
            topics: Vec::new(),
            span_ns: None,
            warnings: Vec::new(),
        };
        match summary {
            Ok(Some(summary)) if !summary.channels.is_empty() => {
                let counts = summary.stats.as_ref().map(|s| &s.channel_message_counts);
                let mut topics: BTreeMap<String, TopicInfo> = BTreeMap::new();
                for channel in summary.channels.values() {
                    let count = counts.map(|c| c.get(&channel.id).copied().unwrap_or(0));
                    let entry = topics.entry(channel.topic.clone()).or_insert(TopicInfo {
                        name: channel.topic.clone(),
                        message_type: type_name(
                            channel.schema.as_ref().map(|s| s.name.as_str()),
                            &channel.message_encoding,
                        ),
                        encoding: encoding_of(&channel.message_encoding),
                        message_count: Some(0),
                    });
                    entry.message_count = match (entry.message_count, count) {
                        (Some(a), Some(b)) => Some(a + b),
                        _ => None,
                    };
                }
                bag.topics = topics.into_values().collect();
                bag.span_ns = summary
                    .stats
                    .as_ref()
                    .filter(|s| s.message_count > 0)
                    .map(|s| (s.message_start_time, s.message_end_time));
            }
            other => {
                if let Err(e) = other {
                    bag.warnings.push(format!(
                        "summary section unreadable ({e}): indexed by reading the file"
                    ));
                } else {
                    bag.warnings.push(
                        "no summary section (a recording that was not closed?): indexed by reading the file"
                            .to_string(),
                    );
                }
                let mut tally = Tally::default();
                bag.pass(&mut |record| {
                    match record {
                        Pass::Channel {
                            id,
                            topic,
                            message_type,
                            encoding,
                        } => tally.channel(id, topic, message_type, encoding),
                        Pass::Message {
                            channel, log_time, ..
                        } => tally.message(channel, log_time),
                    }
                    ControlFlow::Continue(())
                })?;
                bag.topics = tally.topics.into_values().collect();
                bag.span_ns = tally.span;
            }
        }
        Ok(bag)
    }

    /// One linear pass over the file, one chunk in memory at a time.
    fn pass(&mut self, visit: &mut dyn FnMut(Pass<'_>) -> ControlFlow<()>) -> Result<()> {
        let path = self.path.clone();
        let mut file = File::open(&path).map_err(|e| Error::io(&path, e))?;
        let mut reader = LinearReader::new();
        let mut schemas: HashMap<u16, String> = HashMap::new();
        let mut offset: u64 = 0;
        let mut delivered = 0usize;
        while let Some(event) = reader.next_event() {
            let event = match event {
                Ok(event) => event,
                Err(mcap::McapError::UnexpectedEof) if delivered > 0 => {
                    let warning = format!(
                        "file ends inside a record (truncated after {offset} bytes): the messages before the cut were read"
                    );
                    if !self.warnings.contains(&warning) {
                        self.warnings.push(warning);
                    }
                    return Ok(());
                }
                Err(mcap::McapError::UnexpectedEof) => {
                    return Err(Error::format(
                        &path,
                        format!("MCAP file truncated after {offset} bytes, before any message"),
                    ))
                }
                Err(e) => return Err(mcap_error(&path, e)),
            };
            match event {
                LinearReadEvent::ReadRequest(need) => {
                    let n = file
                        .read(reader.insert(need))
                        .map_err(|e| Error::io(&path, e))?;
                    offset += n as u64;
                    reader.notify_read(n);
                }
                LinearReadEvent::Record { opcode, data } => {
                    let record =
                        mcap::parse_record(opcode, data).map_err(|e| mcap_error(&path, e))?;
                    match record {
                        Record::Schema { header, .. } => {
                            schemas.insert(header.id, header.name);
                        }
                        Record::Channel(channel) => {
                            let message_type = type_name(
                                schemas.get(&channel.schema_id).map(String::as_str),
                                &channel.message_encoding,
                            );
                            let flow = visit(Pass::Channel {
                                id: channel.id,
                                topic: &channel.topic,
                                message_type,
                                encoding: encoding_of(&channel.message_encoding),
                            });
                            if flow.is_break() {
                                return Ok(());
                            }
                        }
                        Record::Message { header, data } => {
                            delivered += 1;
                            let flow = visit(Pass::Message {
                                channel: header.channel_id,
                                log_time: header.log_time,
                                data: &data,
                            });
                            if flow.is_break() {
                                return Ok(());
                            }
                        }
                        _ => {}
                    }
                }
            }
        }
        Ok(())
    }
}

/// What a pass hands its visitor.
enum Pass<'a> {
    Channel {
        id: u16,
        topic: &'a str,
        message_type: String,
        encoding: Encoding,
    },
    Message {
        channel: u16,
        log_time: u64,
        data: &'a [u8],
    },
}

fn read_summary(file: &mut File) -> std::result::Result<Option<mcap::Summary>, String> {
    let mut reader = SummaryReader::new();
    while let Some(event) = reader.next_event() {
        match event.map_err(|e| e.to_string())? {
            SummaryReadEvent::ReadRequest(need) => {
                let n = file.read(reader.insert(need)).map_err(|e| e.to_string())?;
                reader.notify_read(n);
            }
            SummaryReadEvent::SeekRequest(to) => {
                let pos = file.seek(to).map_err(|e| e.to_string())?;
                reader.notify_seeked(pos);
            }
        }
    }
    Ok(reader.finish())
}

impl BagReader for McapBag {
    fn path(&self) -> &Path {
        &self.path
    }

    fn format(&self) -> BagFormat {
        BagFormat::Mcap
    }

    fn topics(&self) -> &[TopicInfo] {
        &self.topics
    }

    fn time_span_ns(&self) -> Option<(u64, u64)> {
        self.span_ns
    }

    fn warnings(&self) -> Vec<String> {
        self.warnings.clone()
    }

    fn read(
        &mut self,
        filter: &ReadFilter,
        visit: &mut dyn FnMut(RawMessage<'_>) -> ControlFlow<()>,
    ) -> Result<()> {
        let mut channels: HashMap<u16, String> = HashMap::new();
        self.pass(&mut |record| match record {
            Pass::Channel { id, topic, .. } => {
                channels.insert(id, topic.to_string());
                ControlFlow::Continue(())
            }
            Pass::Message {
                channel,
                log_time,
                data,
            } => match channels.get(&channel) {
                Some(topic) if filter.wants(topic, log_time) => visit(RawMessage {
                    topic,
                    log_time_ns: log_time,
                    data,
                }),
                _ => ControlFlow::Continue(()),
            },
        })
    }
}
