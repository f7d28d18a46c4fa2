//! ROS 1 bags (format 2.0, `#ROSBAG V2.0`) with `dvs_msgs/EventArray` or
//! `prophesee_event_msgs/EventArray` messages, read as one event stream.
//!
//! The format (ROS wiki, "Bags/Format/2.0"): after the 13-byte magic, records of a
//! `u32` header length, header fields (`u32` length, then `name=value`), a `u32` data length and
//! the data, all little-endian. The header's `op` field says what a record is: `0x03` the bag
//! header (`index_pos`, `conn_count`, `chunk_count`), `0x05` a chunk (`compression` none, lz4 or
//! bz2; `size` uncompressed) whose data holds `0x07` connection and `0x02` message records,
//! `0x04` index data after each chunk, and, from `index_pos`, the connections again and `0x06`
//! chunk infos (message counts per connection).
//!
//! Both message types serialize the same way: `std_msgs/Header` (`seq`, `stamp` as `u32` s and
//! ns, `frame_id`), `u32 height`, `u32 width`, then a `u32` count of 13-byte events (`u16 x`,
//! `u16 y`, `ts` as `u32` s and ns, `u8 polarity`). Times become µs since the epoch
//! (`s·10⁶ + ns/1000`), as the bag stores them; the geometry comes from the first message
//! unless the caller gives one.
//!
//! Streaming and bounded memory: records are read one at a time; a chunk is decompressed into
//! one reused buffer (at most [`MAX_CHUNK_BYTES`]), and each [`EventSource::read_chunk`] decodes
//! the event messages of one bag chunk. When the reader has the file (not only a stream), the
//! index section at `index_pos` is read first for the topics and their message counts, so the
//! event topic is chosen before any message is read. bz2 chunks are refused with a hint
//! (`rosbag decompress`): no bzip2 decoder is linked. Every fault names the byte offset of the
//! record (and, inside a chunk, the record's offset in the decompressed chunk).

use std::io::{Read, Seek, SeekFrom};

use fsft_core::{EventBuffer, SensorGeometry};

use crate::OpenOptions;
use crate::error::{BagConnection, BagRecord, Error, ErrorKind, Limit, Location, Result};
use crate::format::Format;
use crate::source::{Bounds, EventSource, StreamInfo, TopicInfo, Trigger};

/// The magic line of a ROS 1 bag, format 2.0.
pub const MAGIC: &[u8] = b"#ROSBAG V2.0\n";
/// The message types read as events.
pub const EVENT_TYPES: [&str; 2] = ["dvs_msgs/EventArray", "prophesee_event_msgs/EventArray"];
/// Largest record header read, bytes.
pub const MAX_HEADER_BYTES: u32 = 1 << 20;
/// Largest chunk (uncompressed) or record data read, bytes.
pub const MAX_CHUNK_BYTES: u32 = 256 << 20;
/// Bytes of one serialized event (`u16 x, u16 y, u32 s, u32 ns, u8 polarity`).
const EVENT_BYTES: usize = 13;

const OP_MESSAGE: u8 = 0x02;
const OP_BAG_HEADER: u8 = 0x03;
const OP_CHUNK: u8 = 0x05;
const OP_CHUNK_INFO: u8 = 0x06;
const OP_CONNECTION: u8 = 0x07;

/// Whether `t` is one of [`EVENT_TYPES`].
#[must_use]
pub fn is_event_type(t: &str) -> bool {
    EVENT_TYPES.contains(&t)
}

/// The fields of a record header.
struct Header<'a> {
    fields: Vec<(&'a [u8], &'a [u8])>,
}

impl<'a> Header<'a> {
    /// Parses `bytes` (`u32` length, `name=value`)*; `None` when a field overruns or has no `=`.
    fn parse(mut bytes: &'a [u8]) -> Option<Self> {
        let mut fields = Vec::new();
        while !bytes.is_empty() {
            let len = usize::try_from(u32::from_le_bytes(bytes.get(..4)?.try_into().ok()?)).ok()?;
            let field = bytes.get(4..4 + len)?;
            let eq = field.iter().position(|&b| b == b'=')?;
            fields.push((&field[..eq], &field[eq + 1..]));
            bytes = &bytes[4 + len..];
        }
        Some(Self { fields })
    }

    fn value(&self, name: &str) -> Option<&'a [u8]> {
        self.fields
            .iter()
            .find(|(n, _)| *n == name.as_bytes())
            .map(|(_, v)| *v)
    }

    fn op(&self) -> Option<u8> {
        match self.value("op") {
            Some([op]) => Some(*op),
            _ => None,
        }
    }

    fn u32(&self, name: &str) -> Option<u32> {
        Some(u32::from_le_bytes(self.value(name)?.try_into().ok()?))
    }

    fn u64(&self, name: &str) -> Option<u64> {
        Some(u64::from_le_bytes(self.value(name)?.try_into().ok()?))
    }

    fn text(&self, name: &str) -> Option<String> {
        self.value(name)
            .map(|v| String::from_utf8_lossy(v).into_owned())
    }
}

/// A connection: its id, topic and message type.
#[derive(Clone, Debug, PartialEq, Eq)]
struct Connection {
    id: u32,
    topic: String,
    message_type: String,
}

impl Connection {
    /// From a connection record's header (`conn`, `topic`) and data (`type`, among others).
    fn parse(header: &Header<'_>, data: &[u8]) -> Option<Self> {
        let fields = Header::parse(data)?;
        Some(Self {
            id: header.u32("conn")?,
            topic: header.text("topic").or_else(|| fields.text("topic"))?,
            message_type: fields.text("type")?,
        })
    }
}

/// The message types of [`EVENT_TYPES`], as [`ErrorKind::NoEventTopic`] names them.
const EVENT_TYPES_TEXT: &str = "dvs_msgs/EventArray or prophesee_event_msgs/EventArray";

/// A record of the bag's framing (not a message inside it) that does not parse, at file `byte`.
fn bad(detail: String, byte: u64, events_before: u64) -> Error {
    Error::new(
        ErrorKind::BadRecord {
            container: "ROS 1 bag",
            detail,
        },
        Location::Byte(byte),
        events_before,
    )
}

/// Refuses a length a record claims over `limit` (the constant `limit_name`), at file `byte`,
/// before anything is reserved for it.
fn within(
    what: &str,
    claimed: u32,
    (limit, limit_name): (u32, &'static str),
    byte: u64,
    events_before: u64,
) -> Result<()> {
    if claimed <= limit {
        return Ok(());
    }
    Err(Error::new(
        ErrorKind::OverLimit(Box::new(Limit {
            what: format!("a ROS 1 bag {what}"),
            claimed: u64::from(claimed),
            limit: u64::from(limit),
            unit: "bytes",
            limit_name,
        })),
        Location::Byte(byte),
        events_before,
    ))
}

const HEADER_LIMIT: (u32, &str) = (MAX_HEADER_BYTES, "aeuav_io::ros1bag::MAX_HEADER_BYTES");
const CHUNK_LIMIT: (u32, &str) = (MAX_CHUNK_BYTES, "aeuav_io::ros1bag::MAX_CHUNK_BYTES");

fn truncated(detail: String, byte: u64, events_before: u64) -> Error {
    Error::new(
        ErrorKind::Truncated { detail },
        Location::Byte(byte),
        events_before,
    )
}

/// Reads exactly `out.len()` bytes; `Ok(false)` at a clean end (nothing read), an error naming
/// `what` and `byte` when the input stops partway.
fn read_exact_or_end<R: Read>(
    source: &mut R,
    out: &mut [u8],
    what: &str,
    byte: u64,
) -> Result<bool> {
    let mut filled = 0;
    while filled < out.len() {
        match source.read(&mut out[filled..]) {
            Ok(0) if filled == 0 => return Ok(false),
            Ok(0) => {
                let detail = format!("the bag ends {filled} bytes into {what}");
                return Err(truncated(detail, byte, 0));
            }
            Ok(n) => filled += n,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
            Err(e) => return Err(Error::new(ErrorKind::Io(e), Location::Byte(byte), 0)),
        }
    }
    Ok(true)
}

/// One record read from the outer stream into owned buffers.
struct OuterRecord {
    header: Vec<u8>,
    data: Vec<u8>,
    /// File offset of the record.
    byte: u64,
}

/// Reads the next outer record at `*offset` (advanced past it); `Ok(None)` at the end of the
/// input. Header and data lengths are checked against the limits before anything is allocated.
fn read_outer<R: Read>(
    source: &mut R,
    offset: &mut u64,
    keep_data: bool,
) -> Result<Option<OuterRecord>> {
    let byte = *offset;
    let mut len = [0u8; 4];
    if !read_exact_or_end(source, &mut len, "a record's header length", byte)? {
        return Ok(None);
    }
    let header_len = u32::from_le_bytes(len);
    within("record header", header_len, HEADER_LIMIT, byte, 0)?;
    let mut header = vec![0u8; header_len as usize];
    let cut = |what: &str| truncated(format!("the bag ends inside a record's {what}"), byte, 0);
    if !read_exact_or_end(source, &mut header, "a record header", byte)? && header_len > 0 {
        return Err(cut("header"));
    }
    if !read_exact_or_end(source, &mut len, "a record's data length", byte)? {
        return Err(cut("data length"));
    }
    let data_len = u32::from_le_bytes(len);
    within("record's data", data_len, CHUNK_LIMIT, byte, 0)?;
    let data = if keep_data {
        let mut data = vec![0u8; data_len as usize];
        if !read_exact_or_end(source, &mut data, "a record's data", byte)? && data_len > 0 {
            return Err(cut("data"));
        }
        data
    } else {
        let skipped = std::io::copy(&mut source.take(u64::from(data_len)), &mut std::io::sink())
            .map_err(|e| Error::new(ErrorKind::Io(e), Location::Byte(byte), 0))?;
        if skipped < u64::from(data_len) {
            return Err(cut("data"));
        }
        Vec::new()
    };
    *offset = byte + 8 + u64::from(header_len) + u64::from(data_len);
    Ok(Some(OuterRecord { header, data, byte }))
}

/// The connections and per-connection message counts of a bag's index section (the bag header's
/// `index_pos`), read from a seekable file. `Ok(None)` for an unindexed bag (`index_pos` 0) and
/// for one that ends before its `index_pos`.
///
/// # Errors
/// Not a ROS 1 bag, a corrupt bag header or index record.
fn read_index<F: Read + Seek>(file: &mut F) -> Result<Option<Vec<TopicInfo>>> {
    let mut magic = [0u8; MAGIC.len()];
    file.read_exact(&mut magic)
        .map_err(|_| truncated("the file ends inside the bag magic".into(), 0, 0))?;
    if magic != MAGIC {
        return Err(bad(
            "not a ROS 1 bag 2.0 (no #ROSBAG V2.0 magic)".into(),
            0,
            0,
        ));
    }
    let mut offset = MAGIC.len() as u64;
    let Some(record) = read_outer(file, &mut offset, false)? else {
        return Err(truncated(
            "the bag ends before its header record".into(),
            offset,
            0,
        ));
    };
    let header = Header::parse(&record.header)
        .ok_or_else(|| bad("corrupt bag header record fields".into(), record.byte, 0))?;
    if header.op() != Some(OP_BAG_HEADER) {
        return Err(bad(
            "the first record is not the bag header (op 0x03)".into(),
            record.byte,
            0,
        ));
    }
    let index_pos = header
        .u64("index_pos")
        .ok_or_else(|| bad("bag header without index_pos".into(), record.byte, 0))?;
    if index_pos == 0 {
        return Ok(None);
    }
    // A bag cut off before its index section (a recording that never closed) is read from the
    // start like an unindexed one: its intact messages come first, then the cut at its byte.
    let file_bytes = file
        .seek(SeekFrom::End(0))
        .map_err(|e| Error::new(ErrorKind::Io(e), Location::Byte(index_pos), 0))?;
    if index_pos >= file_bytes {
        return Ok(None);
    }
    file.seek(SeekFrom::Start(index_pos))
        .map_err(|e| Error::new(ErrorKind::Io(e), Location::Byte(index_pos), 0))?;
    let mut offset = index_pos;
    let mut connections = Vec::new();
    let mut counts: Vec<(u32, u64)> = Vec::new();
    while let Some(record) = read_outer(file, &mut offset, true)? {
        let header = Header::parse(&record.header)
            .ok_or_else(|| bad("corrupt index record fields".into(), record.byte, 0))?;
        match header.op() {
            Some(OP_CONNECTION) => {
                let c = Connection::parse(&header, &record.data).ok_or_else(|| {
                    bad(
                        "connection record without conn, topic or type".into(),
                        record.byte,
                        0,
                    )
                })?;
                connections.push(c);
            }
            Some(OP_CHUNK_INFO) => {
                for pair in record.data.chunks_exact(8) {
                    let id = u32::from_le_bytes([pair[0], pair[1], pair[2], pair[3]]);
                    let n = u32::from_le_bytes([pair[4], pair[5], pair[6], pair[7]]);
                    match counts.iter_mut().find(|(c, _)| *c == id) {
                        Some((_, total)) => *total += u64::from(n),
                        None => counts.push((id, u64::from(n))),
                    }
                }
            }
            _ => {}
        }
    }
    let mut topics: Vec<TopicInfo> = Vec::new();
    for c in connections {
        let n = counts.iter().find(|(id, _)| *id == c.id).map(|(_, n)| *n);
        match topics.iter_mut().find(|t| t.topic == c.topic) {
            Some(t) => t.message_count = Some(t.message_count.unwrap_or(0) + n.unwrap_or(0)),
            None => topics.push(TopicInfo {
                is_event_topic: is_event_type(&c.message_type),
                topic: c.topic,
                schema: c.message_type,
                message_count: n,
            }),
        }
    }
    Ok(Some(topics))
}

/// A streaming reader of the event messages on one topic of a ROS 1 bag.
pub struct Ros1BagReader<R> {
    source: R,
    /// File offset of the next outer record.
    offset: u64,
    /// The bag header's `index_pos` (0 until read, or for an unindexed bag): the records from
    /// there on hold no messages, and a bag that ends before it is truncated.
    index_pos: u64,
    /// The current chunk, decompressed, and where its next record starts.
    chunk: Vec<u8>,
    chunk_pos: usize,
    /// File offset of the current chunk record.
    chunk_byte: u64,
    /// Whether `chunk` is one outer record of an unchunked bag, not a decompressed chunk.
    unchunked: bool,
    /// The compressed data of the current chunk (reused).
    compressed: Vec<u8>,
    connections: Vec<Connection>,
    topic: Option<String>,
    bounds: Option<Bounds>,
    geometry: Option<SensorGeometry>,
    events_total: u64,
    /// The events of the first bag chunk, decoded at opening (for the geometry and topic).
    pending: EventBuffer,
    info: StreamInfo,
    finished: bool,
}

impl<R: Read + Send> Ros1BagReader<R> {
    /// Prepares to read `source` (a bag from its first byte). `topics` (from the index section,
    /// when the bag is a seekable file) lets the event topic be chosen up front: the one given
    /// in `options.topic`, or the only event topic; without them the first event topic met is
    /// read (or the one named).
    ///
    /// # Errors
    /// Not a bag, no event topic, several without a choice, a topic that is not an event topic.
    pub fn new(
        mut source: R,
        options: &OpenOptions,
        topics: Option<Vec<TopicInfo>>,
    ) -> Result<Self> {
        let mut magic = [0u8; MAGIC.len()];
        if !read_exact_or_end(&mut source, &mut magic, "the bag magic", 0)? || magic != MAGIC {
            return Err(Error::new(
                ErrorKind::BadHeader {
                    detail: "not a ROS 1 bag 2.0 (no #ROSBAG V2.0 magic)".into(),
                },
                Location::Byte(0),
                0,
            ));
        }
        let mut info = StreamInfo::new(Format::Rosbag1);
        info.geometry = options.geometry;
        let mut topic = options.topic.clone();
        if let Some(topics) = topics {
            let events: Vec<String> = topics
                .iter()
                .filter(|t| t.is_event_topic)
                .map(|t| t.topic.clone())
                .collect();
            match (&topic, events.len()) {
                (Some(t), _) if !events.contains(t) => {
                    return Err(Error::bare(ErrorKind::TopicNotFound {
                        topic: t.clone(),
                        topics: events,
                    }));
                }
                (Some(_), _) => {}
                (None, 0) => {
                    let topics = topics
                        .iter()
                        .map(|t| format!("{} ({})", t.topic, t.schema))
                        .collect();
                    return Err(Error::bare(ErrorKind::NoEventTopic {
                        expected: EVENT_TYPES_TEXT,
                        topics,
                    }));
                }
                (None, 1) => topic = Some(events[0].clone()),
                (None, _) => {
                    return Err(Error::bare(ErrorKind::SeveralEventTopics {
                        topics: events,
                    }));
                }
            }
            info.topics = topics;
        }
        info.event_topic.clone_from(&topic);
        let mut reader = Self {
            source,
            offset: MAGIC.len() as u64,
            index_pos: 0,
            chunk: Vec::new(),
            chunk_pos: 0,
            chunk_byte: 0,
            unchunked: false,
            compressed: Vec::new(),
            connections: Vec::new(),
            topic,
            bounds: options.geometry.map(|g| Bounds::new(Some(g))),
            geometry: options.geometry,
            events_total: 0,
            pending: EventBuffer::default(),
            info,
            finished: false,
        };
        // The first events give the geometry (and topic) before the caller reads: writers
        // opened from `info()` need it.
        let mut first = EventBuffer::default();
        reader.read_events(&mut first)?;
        reader.pending = first;
        Ok(reader)
    }

    /// Reads outer records until a chunk is loaded (`Ok(true)`) or the input ends.
    fn next_chunk(&mut self) -> Result<bool> {
        loop {
            let at = self.offset;
            if self.index_pos > 0 && at >= self.index_pos {
                return Ok(false);
            }
            let mut len = [0u8; 4];
            if !read_exact_or_end(&mut self.source, &mut len, "a record's header length", at)? {
                if self.index_pos > 0 {
                    let detail = format!(
                        "the bag ends before its index section at byte {}",
                        self.index_pos
                    );
                    return Err(truncated(detail, at, self.events_total));
                }
                return Ok(false);
            }
            let header_len = u32::from_le_bytes(len);
            within(
                "record header",
                header_len,
                HEADER_LIMIT,
                at,
                self.events_total,
            )?;
            let mut header = vec![0u8; header_len as usize];
            let cut = |what: &str, events: u64| {
                truncated(format!("the bag ends inside a record's {what}"), at, events)
            };
            if header_len > 0
                && !read_exact_or_end(&mut self.source, &mut header, "a record header", at)?
            {
                return Err(cut("header", self.events_total));
            }
            if !read_exact_or_end(&mut self.source, &mut len, "a record's data length", at)? {
                return Err(cut("data length", self.events_total));
            }
            let data_len = u32::from_le_bytes(len);
            within(
                "record's data",
                data_len,
                CHUNK_LIMIT,
                at,
                self.events_total,
            )?;
            self.offset = at + 8 + u64::from(header_len) + u64::from(data_len);
            let fields = Header::parse(&header)
                .ok_or_else(|| bad("corrupt record header fields".into(), at, self.events_total))?;
            let op = fields.op();
            let keep = matches!(op, Some(OP_CHUNK | OP_CONNECTION | OP_MESSAGE));
            self.compressed.clear();
            if keep {
                self.compressed.resize(data_len as usize, 0);
                if data_len > 0
                    && !read_exact_or_end(
                        &mut self.source,
                        &mut self.compressed,
                        "a record's data",
                        at,
                    )?
                {
                    return Err(cut("data", self.events_total));
                }
            } else {
                let skipped = std::io::copy(
                    &mut (&mut self.source).take(u64::from(data_len)),
                    &mut std::io::sink(),
                )
                .map_err(|e| Error::new(ErrorKind::Io(e), Location::Byte(at), self.events_total))?;
                if skipped < u64::from(data_len) {
                    return Err(cut("data", self.events_total));
                }
            }
            match op {
                Some(OP_CHUNK) => {
                    self.load_chunk(&fields, at)?;
                    return Ok(true);
                }
                Some(OP_BAG_HEADER) => self.index_pos = fields.u64("index_pos").unwrap_or(0),
                Some(OP_CONNECTION | OP_MESSAGE) => {
                    // Outside a chunk (an unchunked writer): treat the record as a chunk of one.
                    let mut record = Vec::with_capacity(8 + header.len() + self.compressed.len());
                    record.extend_from_slice(&header_len.to_le_bytes());
                    record.extend_from_slice(&header);
                    record.extend_from_slice(&data_len.to_le_bytes());
                    record.extend_from_slice(&self.compressed);
                    self.chunk = record;
                    self.chunk_pos = 0;
                    self.chunk_byte = at;
                    self.unchunked = true;
                    return Ok(true);
                }
                Some(_) => {}
                None => {
                    return Err(bad(
                        "record header without an op field".into(),
                        at,
                        self.events_total,
                    ));
                }
            }
        }
    }

    /// Decompresses the chunk record at file byte `at` (its data in `self.compressed`).
    fn load_chunk(&mut self, fields: &Header<'_>, at: u64) -> Result<()> {
        let events = self.events_total;
        let size = fields
            .u32("size")
            .ok_or_else(|| bad("chunk record without size".into(), at, events))?;
        within("chunk (uncompressed)", size, CHUNK_LIMIT, at, events)?;
        let compression = fields.text("compression").unwrap_or_default();
        self.chunk.clear();
        match compression.as_str() {
            "none" => std::mem::swap(&mut self.chunk, &mut self.compressed),
            "lz4" => {
                let mut decoder = lz4_flex::frame::FrameDecoder::new(&self.compressed[..]);
                let limit = u64::from(size) + 1;
                (&mut decoder)
                    .take(limit)
                    .read_to_end(&mut self.chunk)
                    .map_err(|e| {
                        let kind = ErrorKind::CorruptChunk {
                            detail: format!("lz4 chunk does not decode: {e}"),
                        };
                        Error::new(kind, Location::Byte(at), events)
                    })?;
            }
            "bz2" => {
                let detail = "a bz2-compressed chunk: no bzip2 decoder is linked; run `rosbag decompress` (or `rosbag compress --lz4`) first".into();
                return Err(Error::new(
                    ErrorKind::CorruptChunk { detail },
                    Location::Byte(at),
                    events,
                ));
            }
            other => {
                let detail = format!("chunk compression {other:?} (known: none, lz4, bz2)");
                return Err(bad(detail, at, events));
            }
        }
        if self.chunk.len() != size as usize {
            let kind = ErrorKind::CorruptChunk {
                detail: format!(
                    "chunk decompresses to {} bytes, its header says {size}",
                    self.chunk.len()
                ),
            };
            return Err(Error::new(kind, Location::Byte(at), events));
        }
        self.chunk_pos = 0;
        self.chunk_byte = at;
        self.unchunked = false;
        Ok(())
    }

    /// A record of the current chunk (at `chunk_pos`, decompressed) that does not parse.
    fn in_chunk(&self, detail: &str, chunk_pos: usize) -> Error {
        Error::new(
            ErrorKind::BadRecord {
                container: "ROS 1 bag",
                detail: detail.to_owned(),
            },
            self.record_location(chunk_pos, None),
            self.events_total,
        )
    }

    /// The record at `chunk_pos` of the current chunk, and the connection (an index into
    /// `self.connections`) of a message record.
    fn record_location(&self, chunk_pos: usize, connection: Option<usize>) -> Location {
        Location::BagRecord(Box::new(BagRecord {
            file_byte: self.chunk_byte,
            chunk_byte: (!self.unchunked).then_some(chunk_pos as u64),
            connection: connection
                .and_then(|i| self.connections.get(i))
                .map(|c| BagConnection {
                    id: c.id,
                    topic: c.topic.clone(),
                    message_type: c.message_type.clone(),
                }),
        }))
    }

    /// A fault of the message record at `chunk_pos` on connection `connection`.
    fn in_message(&self, kind: ErrorKind, chunk_pos: usize, connection: usize) -> Error {
        Error::new(
            kind,
            self.record_location(chunk_pos, Some(connection)),
            self.events_total,
        )
    }

    /// Decodes the records of the current chunk; event messages on the topic go to `events`.
    fn decode_chunk(&mut self, events: &mut EventBuffer) -> Result<()> {
        while self.chunk_pos < self.chunk.len() {
            let pos = self.chunk_pos;
            let rest = &self.chunk[pos..];
            let word = |at: usize| -> Option<u32> {
                Some(u32::from_le_bytes(rest.get(at..at + 4)?.try_into().ok()?))
            };
            let header_len = word(0)
                .ok_or_else(|| self.in_chunk("record cut in its header length", pos))?
                as usize;
            let header = rest
                .get(4..4 + header_len)
                .ok_or_else(|| self.in_chunk("record header past the chunk's end", pos))?;
            let data_len = word(4 + header_len)
                .ok_or_else(|| self.in_chunk("record cut in its data length", pos))?
                as usize;
            let data_start = 8 + header_len;
            let data = rest
                .get(data_start..data_start + data_len)
                .ok_or_else(|| self.in_chunk("record data past the chunk's end", pos))?;
            let fields = Header::parse(header)
                .ok_or_else(|| self.in_chunk("corrupt record header fields", pos))?;
            match fields.op() {
                Some(OP_CONNECTION) => {
                    let c = Connection::parse(&fields, data).ok_or_else(|| {
                        self.in_chunk("connection record without conn, topic or type", pos)
                    })?;
                    if !self.connections.iter().any(|k| k.id == c.id) {
                        self.connections.push(c);
                    }
                }
                Some(OP_MESSAGE) => {
                    let conn = fields
                        .u32("conn")
                        .ok_or_else(|| self.in_chunk("message record without conn", pos))?;
                    let Some(index) = self.connections.iter().position(|k| k.id == conn) else {
                        return Err(self.in_chunk(
                            &format!(
                                "message on connection {conn}, which no connection record defines"
                            ),
                            pos,
                        ));
                    };
                    let c = &self.connections[index];
                    if is_event_type(&c.message_type) {
                        match &self.topic {
                            Some(t) if *t != c.topic => {}
                            _ => {
                                if self.topic.is_none() {
                                    self.topic = Some(c.topic.clone());
                                    self.info.event_topic.clone_from(&self.topic);
                                }
                                let data = data.to_vec();
                                self.decode_message(&data, pos, index, events)?;
                            }
                        }
                    }
                }
                Some(_) => {}
                None => return Err(self.in_chunk("record header without an op field", pos)),
            }
            self.chunk_pos = pos + data_start + data_len;
        }
        Ok(())
    }

    /// Decodes the data of one `EventArray` message: the record at byte `at` of the chunk, on
    /// connection `connection` (an index into `self.connections`).
    fn decode_message(
        &mut self,
        data: &[u8],
        at: usize,
        connection: usize,
        events: &mut EventBuffer,
    ) -> Result<()> {
        let bad_message = |detail: String| {
            let message_type = self.connections[connection].message_type.as_str().into();
            self.in_message(
                ErrorKind::BadMessage {
                    message_type,
                    detail,
                },
                at,
                connection,
            )
        };
        let cut = |what: &str| {
            bad_message(format!(
                "the data ({} bytes) is cut in its {what}",
                data.len()
            ))
        };
        let word = |p: usize| -> Option<u32> {
            Some(u32::from_le_bytes(data.get(p..p + 4)?.try_into().ok()?))
        };
        // std_msgs/Header: seq, stamp (s, ns), frame_id.
        let frame_id_len = word(12).ok_or_else(|| cut("header"))? as usize;
        let mut p = 16usize
            .checked_add(frame_id_len)
            .filter(|&p| p <= data.len())
            .ok_or_else(|| cut("frame_id"))?;
        let height = word(p).ok_or_else(|| cut("height"))?;
        let width = word(p + 4).ok_or_else(|| cut("width"))?;
        let count = word(p + 8).ok_or_else(|| cut("event count"))? as usize;
        p += 12;
        let available = (data.len() - p) / EVENT_BYTES;
        if count > available {
            return Err(bad_message(format!(
                "the message says {count} events, its data holds {available}"
            )));
        }
        let bounds = if let Some(b) = self.bounds {
            b
        } else {
            let geometry = u16::try_from(width)
                .ok()
                .zip(u16::try_from(height).ok())
                .and_then(|(w, h)| SensorGeometry::new(w, h).ok())
                .ok_or_else(|| {
                    let detail =
                        format!("the first EventArray message gives width {width} height {height}");
                    self.in_message(ErrorKind::NoGeometry { detail }, at, connection)
                })?;
            self.geometry = Some(geometry);
            self.info.geometry = Some(geometry);
            let b = Bounds::new(Some(geometry));
            self.bounds = Some(b);
            b
        };
        events.x.reserve(count);
        events.y.reserve(count);
        events.timestamp_micros.reserve(count);
        events.polarity.reserve(count);
        for e in data[p..p + count * EVENT_BYTES].chunks_exact(EVENT_BYTES) {
            let x = u16::from_le_bytes([e[0], e[1]]);
            let y = u16::from_le_bytes([e[2], e[3]]);
            if bounds.excludes(u32::from(x), u32::from(y)) {
                return Err(self.in_message(
                    bounds.outside(u32::from(x), u32::from(y)),
                    at,
                    connection,
                ));
            }
            let secs = u32::from_le_bytes([e[4], e[5], e[6], e[7]]);
            let nanos = u32::from_le_bytes([e[8], e[9], e[10], e[11]]);
            events.x.push(x);
            events.y.push(y);
            events
                .timestamp_micros
                .push(i64::from(secs) * 1_000_000 + i64::from(nanos / 1000));
            events.polarity.push(u8::from(e[12] != 0));
            self.events_total += 1;
        }
        Ok(())
    }
}

impl<R: Read + Send> EventSource for Ros1BagReader<R> {
    fn info(&self) -> &StreamInfo {
        &self.info
    }

    fn read_chunk(
        &mut self,
        events: &mut EventBuffer,
        _triggers: &mut Vec<Trigger>,
    ) -> Result<bool> {
        if !self.pending.is_empty() {
            let pending = std::mem::take(&mut self.pending);
            events.x.extend_from_slice(&pending.x);
            events.y.extend_from_slice(&pending.y);
            events
                .timestamp_micros
                .extend_from_slice(&pending.timestamp_micros);
            events.polarity.extend_from_slice(&pending.polarity);
            return Ok(true);
        }
        self.read_events(events)
    }

    fn bytes_read(&self) -> u64 {
        self.offset
    }
}

impl<R: Read + Send> Ros1BagReader<R> {
    /// Appends the event messages of the next bag chunk holding any; `Ok(false)` at the end.
    fn read_events(&mut self, events: &mut EventBuffer) -> Result<bool> {
        if self.finished {
            return Ok(false);
        }
        let before = events.len();
        loop {
            if self.chunk_pos >= self.chunk.len() && !self.next_chunk()? {
                self.finished = true;
                if self.topic.is_none() {
                    let topics = self
                        .connections
                        .iter()
                        .map(|c| format!("{} ({})", c.topic, c.message_type))
                        .collect();
                    return Err(Error::bare(ErrorKind::NoEventTopic {
                        expected: EVENT_TYPES_TEXT,
                        topics,
                    }));
                }
                return Ok(events.len() > before);
            }
            self.decode_chunk(events)?;
            if events.len() > before {
                return Ok(true);
            }
        }
    }
}

/// Opens the bag at `path`: its index section for the topics, then a buffered stream.
///
/// # Errors
/// As [`from_seekable`]; each names the file.
pub fn open(
    path: &std::path::Path,
    options: &OpenOptions,
) -> Result<Ros1BagReader<std::io::BufReader<std::fs::File>>> {
    let named = |e: Error| e.in_file(path);
    let file = std::fs::File::open(path).map_err(|e| named(e.into()))?;
    let reader = std::io::BufReader::with_capacity(crate::READ_BUFFER_BYTES, file);
    from_seekable(reader, options).map_err(named)
}

/// Reads a seekable bag (a file, or bytes in memory): its index section for the topics, then
/// the records from the first byte, as [`open`] does with a file.
///
/// # Errors
/// As [`Ros1BagReader::new`], and a corrupt bag header or index record.
pub fn from_seekable<R: Read + Seek + Send>(
    mut source: R,
    options: &OpenOptions,
) -> Result<Ros1BagReader<R>> {
    let topics = read_index(&mut source)?;
    source.seek(SeekFrom::Start(0))?;
    Ros1BagReader::new(source, options, topics)
}

#[cfg(test)]
mod tests {
    //! Bags written here, record by record, as the format page describes them (an independent
    //! writer would be `rosbags`; this one keeps the Rust tests free of Python).

    use std::io::Write as _;

    use super::*;
    use crate::{WriteOptions, create, open_reader};

    type TestEvent = (u16, u16, u32, u32, u8);
    /// A chunk: its compression, its records, and message counts per connection.
    type TestChunk<'a> = (&'a str, Vec<u8>, Vec<(u32, u32)>);

    fn fields(items: &[(&str, &[u8])]) -> Vec<u8> {
        let mut out = Vec::new();
        for (name, value) in items {
            let len = u32::try_from(name.len() + 1 + value.len()).unwrap();
            out.extend_from_slice(&len.to_le_bytes());
            out.extend_from_slice(name.as_bytes());
            out.push(b'=');
            out.extend_from_slice(value);
        }
        out
    }

    fn record(header: &[(&str, &[u8])], data: &[u8]) -> Vec<u8> {
        let header = fields(header);
        let mut out = Vec::new();
        out.extend_from_slice(&u32::try_from(header.len()).unwrap().to_le_bytes());
        out.extend_from_slice(&header);
        out.extend_from_slice(&u32::try_from(data.len()).unwrap().to_le_bytes());
        out.extend_from_slice(data);
        out
    }

    fn connection(conn: u32, topic: &str, message_type: &str) -> Vec<u8> {
        let data = fields(&[
            ("topic", topic.as_bytes()),
            ("type", message_type.as_bytes()),
            ("md5sum", b"*"),
            ("message_definition", b"# test"),
        ]);
        record(
            &[
                ("op", &[OP_CONNECTION]),
                ("conn", &conn.to_le_bytes()),
                ("topic", topic.as_bytes()),
            ],
            &data,
        )
    }

    fn event_array(width: u32, height: u32, events: &[TestEvent]) -> Vec<u8> {
        let mut out = Vec::new();
        out.extend_from_slice(&7u32.to_le_bytes()); // seq
        out.extend_from_slice(&[0; 8]); // stamp
        out.extend_from_slice(&3u32.to_le_bytes());
        out.extend_from_slice(b"cam");
        out.extend_from_slice(&height.to_le_bytes());
        out.extend_from_slice(&width.to_le_bytes());
        out.extend_from_slice(&u32::try_from(events.len()).unwrap().to_le_bytes());
        for &(x, y, s, ns, p) in events {
            out.extend_from_slice(&x.to_le_bytes());
            out.extend_from_slice(&y.to_le_bytes());
            out.extend_from_slice(&s.to_le_bytes());
            out.extend_from_slice(&ns.to_le_bytes());
            out.push(p);
        }
        out
    }

    fn message(conn: u32, data: &[u8]) -> Vec<u8> {
        record(
            &[
                ("op", &[OP_MESSAGE]),
                ("conn", &conn.to_le_bytes()),
                ("time", &[0; 8]),
            ],
            data,
        )
    }

    /// A bag of `chunks` (compression, inner records, message counts per connection) and the
    /// index section listing `connections`.
    fn bag(chunks: &[TestChunk<'_>], connections: &[Vec<u8>]) -> Vec<u8> {
        let bag_header = |index_pos: u64| {
            record(
                &[
                    ("op", &[OP_BAG_HEADER]),
                    ("index_pos", &index_pos.to_le_bytes()),
                    (
                        "conn_count",
                        &u32::try_from(connections.len()).unwrap().to_le_bytes(),
                    ),
                    (
                        "chunk_count",
                        &u32::try_from(chunks.len()).unwrap().to_le_bytes(),
                    ),
                ],
                &[b' '; 64],
            )
        };
        let mut body = Vec::new();
        let mut infos = Vec::new();
        let start = (MAGIC.len() + bag_header(0).len()) as u64;
        for (compression, inner, counts) in chunks {
            let data = match *compression {
                "lz4" => {
                    let mut encoder = lz4_flex::frame::FrameEncoder::new(Vec::new());
                    encoder.write_all(inner).unwrap();
                    encoder.finish().unwrap()
                }
                _ => inner.clone(),
            };
            let size = u32::try_from(inner.len()).unwrap();
            let chunk_pos = start + body.len() as u64;
            body.extend(record(
                &[
                    ("op", &[OP_CHUNK]),
                    ("compression", compression.as_bytes()),
                    ("size", &size.to_le_bytes()),
                ],
                &data,
            ));
            // Index data after the chunk (skipped by the reader).
            body.extend(record(
                &[
                    ("op", &[0x04]),
                    ("ver", &1u32.to_le_bytes()),
                    ("conn", &0u32.to_le_bytes()),
                    ("count", &0u32.to_le_bytes()),
                ],
                &[],
            ));
            let mut pairs = Vec::new();
            for (c, n) in counts {
                pairs.extend_from_slice(&c.to_le_bytes());
                pairs.extend_from_slice(&n.to_le_bytes());
            }
            infos.push(record(
                &[
                    ("op", &[OP_CHUNK_INFO]),
                    ("ver", &1u32.to_le_bytes()),
                    ("chunk_pos", &chunk_pos.to_le_bytes()),
                ],
                &pairs,
            ));
        }
        let index_pos = start + body.len() as u64;
        let mut out = MAGIC.to_vec();
        out.extend(bag_header(index_pos));
        out.extend(body);
        for c in connections {
            out.extend_from_slice(c);
        }
        for i in infos {
            out.extend(i);
        }
        out
    }

    const DVS: &str = "dvs_msgs/EventArray";
    const PROPHESEE: &str = "prophesee_event_msgs/EventArray";

    fn events_a() -> Vec<TestEvent> {
        vec![
            (1, 2, 1_600_000_000, 5_000, 1),
            (345, 259, 1_600_000_000, 999_999_999, 0),
        ]
    }

    fn events_b() -> Vec<TestEvent> {
        vec![
            (0, 0, 1_600_000_001, 1_000, 1),
            (10, 20, 1_600_000_001, 2_999, 1),
            (7, 8, 1_600_000_002, 0, 0),
        ]
    }

    /// Two chunks (none, lz4) of `/dvs/events` (of `message_type`) with a text topic between.
    fn sample_bag(message_type: &str) -> Vec<u8> {
        let mut first = connection(0, "/dvs/events", message_type);
        first.extend(connection(1, "/chatter", "std_msgs/String"));
        first.extend(message(0, &event_array(346, 260, &events_a())));
        first.extend(message(1, b"\x02\0\0\0hi"));
        let second = message(0, &event_array(346, 260, &events_b()));
        bag(
            &[
                ("none", first, vec![(0, 1), (1, 1)]),
                ("lz4", second, vec![(0, 1)]),
            ],
            &[
                connection(0, "/dvs/events", message_type),
                connection(1, "/chatter", "std_msgs/String"),
            ],
        )
    }

    fn write_temp(name: &str, bytes: &[u8]) -> std::path::PathBuf {
        let path =
            std::env::temp_dir().join(format!("aeuav-io-ros1bag-{}-{name}", std::process::id()));
        std::fs::write(&path, bytes).unwrap();
        path
    }

    fn read_all(source: &mut dyn EventSource) -> Result<EventBuffer> {
        let mut all = EventBuffer::default();
        let mut triggers = Vec::new();
        while source.read_chunk(&mut all, &mut triggers)? {}
        Ok(all)
    }

    fn expected() -> EventBuffer {
        let mut out = EventBuffer::default();
        for (x, y, s, ns, p) in events_a().into_iter().chain(events_b()) {
            out.x.push(x);
            out.y.push(y);
            out.timestamp_micros
                .push(i64::from(s) * 1_000_000 + i64::from(ns / 1000));
            out.polarity.push(p);
        }
        out
    }

    #[test]
    fn reads_dvs_events_from_plain_and_lz4_chunks_with_the_index_topics() {
        let path = write_temp("dvs.bag", &sample_bag(DVS));
        let mut source = crate::open(&path, &OpenOptions::default()).unwrap();
        assert_eq!(source.info().format, Format::Rosbag1);
        assert_eq!(
            source.info().geometry,
            Some(SensorGeometry::new(346, 260).unwrap())
        );
        assert_eq!(source.info().event_topic.as_deref(), Some("/dvs/events"));
        let topics: Vec<_> = source
            .info()
            .topics
            .iter()
            .map(|t| (t.topic.as_str(), t.message_count, t.is_event_topic))
            .collect();
        assert_eq!(
            topics,
            [("/dvs/events", Some(2), true), ("/chatter", Some(1), false)]
        );
        let all = read_all(source.as_mut()).unwrap();
        assert_eq!(all, expected());
        assert_eq!(all.timestamp_micros[1], 1_600_000_000_999_999);
        std::fs::remove_file(path).unwrap();
    }

    #[test]
    fn reads_prophesee_event_arrays_from_a_stream_without_the_index() {
        let bytes = sample_bag(PROPHESEE);
        let mut source = open_reader(
            std::io::Cursor::new(bytes),
            std::path::Path::new("x.bag"),
            &OpenOptions::default(),
        )
        .unwrap();
        assert_eq!(source.info().format, Format::Rosbag1);
        assert_eq!(read_all(source.as_mut()).unwrap(), expected());
    }

    #[test]
    fn several_event_topics_need_a_choice() {
        let mut inner = connection(0, "/left/events", DVS);
        inner.extend(connection(1, "/right/events", DVS));
        inner.extend(message(0, &event_array(346, 260, &events_a())));
        inner.extend(message(1, &event_array(346, 260, &events_b())));
        let bytes = bag(
            &[("none", inner, vec![(0, 1), (1, 1)])],
            &[
                connection(0, "/left/events", DVS),
                connection(1, "/right/events", DVS),
            ],
        );
        let path = write_temp("two.bag", &bytes);
        let e = crate::open(&path, &OpenOptions::default()).err().unwrap();
        assert!(
            e.to_string()
                .contains("several event topics [/left/events, /right/events]"),
            "{e}"
        );
        let options = OpenOptions {
            topic: Some("/right/events".into()),
            ..OpenOptions::default()
        };
        let mut source = crate::open(&path, &options).unwrap();
        assert_eq!(read_all(source.as_mut()).unwrap().len(), events_b().len());
        let options = OpenOptions {
            topic: Some("/chatter".into()),
            ..OpenOptions::default()
        };
        let e = crate::open(&path, &options).err().unwrap();
        assert!(
            e.to_string().contains("\"/chatter\" is not an event topic"),
            "{e}"
        );
        std::fs::remove_file(path).unwrap();
    }

    #[test]
    fn every_truncation_is_an_error_naming_a_byte_never_a_panic() {
        let bytes = sample_bag(DVS);
        for len in 0..bytes.len() {
            let cut = bytes[..len].to_vec();
            let result = open_reader(
                std::io::Cursor::new(cut),
                std::path::Path::new("x.bag"),
                &OpenOptions {
                    format: Some(Format::Rosbag1),
                    ..OpenOptions::default()
                },
            )
            .and_then(|mut s| read_all(s.as_mut()));
            // The index section follows the last chunk: a cut inside it loses no event.
            match result {
                Ok(all) => assert_eq!(all, expected(), "cut at {len}"),
                Err(e) => {
                    let text = e.to_string();
                    assert!(!text.contains("EventPacket"), "cut at {len}: {text}");
                    assert!(
                        text.contains("at byte")
                            || text.contains("at file byte")
                            || text.contains("no event topic")
                            || (len == 0 && matches!(e.kind, ErrorKind::Empty)),
                        "cut at {len}: {text}"
                    );
                }
            }
        }
    }

    #[test]
    fn corrupt_messages_and_chunks_name_the_chunk_byte() {
        // An event count larger than the message holds.
        let mut data = event_array(346, 260, &events_a());
        let count_at = data.len() - 2 * EVENT_BYTES - 4;
        data[count_at..count_at + 4].copy_from_slice(&1000u32.to_le_bytes());
        let mut inner = connection(0, "/dvs/events", DVS);
        inner.extend(message(0, &data));
        let bytes = bag(
            &[("none", inner, vec![(0, 1)])],
            &[connection(0, "/dvs/events", DVS)],
        );
        let chunk_byte = MAGIC.len() + bag(&[], &[]).len() - MAGIC.len();
        let e = crate::open(write_temp("count.bag", &bytes), &OpenOptions::default())
            .err()
            .unwrap();
        let text = e.to_string();
        assert!(
            text.starts_with(
                "bad dvs_msgs/EventArray message: the message says 1000 events, its data holds 2"
            ),
            "{text}"
        );
        assert!(
            text.contains(&format!("of the chunk at file byte {chunk_byte} (connection 0 on /dvs/events, dvs_msgs/EventArray)")),
            "{text}"
        );
        assert!(text.contains("count.bag"), "{text}");
        let Location::BagRecord(record) = &e.location else {
            panic!("{:?}", e.location)
        };
        let BagRecord {
            file_byte,
            chunk_byte: Some(record_byte),
            connection: Some(c),
        } = &**record
        else {
            panic!("{record:?}")
        };
        assert_eq!(*file_byte, chunk_byte as u64);
        // The message record follows the connection record in the chunk.
        assert_eq!(*record_byte, connection(0, "/dvs/events", DVS).len() as u64);
        assert_eq!((c.id, c.message_type.as_str()), (0, DVS));

        // A bz2 chunk, and an event outside the given geometry.
        let mut inner = connection(0, "/dvs/events", DVS);
        inner.extend(message(0, &event_array(346, 260, &events_a())));
        let bz2 = bag(
            &[("bz2", inner.clone(), vec![(0, 1)])],
            &[connection(0, "/dvs/events", DVS)],
        );
        let e = crate::open(write_temp("bz2.bag", &bz2), &OpenOptions::default())
            .err()
            .unwrap();
        assert!(e.to_string().contains("rosbag decompress"), "{e}");
        let plain = bag(
            &[("none", inner, vec![(0, 1)])],
            &[connection(0, "/dvs/events", DVS)],
        );
        let options = OpenOptions {
            geometry: Some(SensorGeometry::new(100, 100).unwrap()),
            ..OpenOptions::default()
        };
        let e = crate::open(write_temp("small.bag", &plain), &options)
            .err()
            .unwrap();
        assert!(
            e.to_string().contains("event at (345, 259) lies outside"),
            "{e}"
        );
    }

    #[test]
    fn a_length_over_the_limit_is_over_limit_at_its_record() {
        let bytes = sample_bag(DVS);
        let chunk_byte = bag(&[], &[]).len();
        let header_len = u32::from_le_bytes(bytes[chunk_byte..chunk_byte + 4].try_into().unwrap());
        let data_len_at = chunk_byte + 4 + header_len as usize;
        for (at, claimed, limit_name) in [
            (
                data_len_at,
                0xFFFF_FF00,
                "aeuav_io::ros1bag::MAX_CHUNK_BYTES",
            ),
            (
                chunk_byte,
                MAX_HEADER_BYTES + 1,
                "aeuav_io::ros1bag::MAX_HEADER_BYTES",
            ),
        ] {
            let mut patched = bytes.clone();
            patched[at..at + 4].copy_from_slice(&u32::to_le_bytes(claimed));
            let path = write_temp("over-limit.bag", &patched);
            let e = crate::open(&path, &OpenOptions::default()).err().unwrap();
            let ErrorKind::OverLimit(limit) = &e.kind else {
                panic!("{e}")
            };
            assert_eq!(
                (limit.claimed, limit.limit_name),
                (u64::from(claimed), limit_name)
            );
            assert_eq!(e.location, Location::Byte(chunk_byte as u64), "{e}");
            let text = e.to_string();
            assert!(
                text.contains("a ROS 1 bag record") && text.contains("over-limit.bag"),
                "{text}"
            );
            std::fs::remove_file(path).unwrap();
        }
    }

    #[test]
    fn a_bag_without_event_arrays_names_the_bag_types_and_its_own() {
        let mut inner = connection(0, "/camera/image", "sensor_msgs/Image");
        inner.extend(message(0, b"not events"));
        let bytes = bag(
            &[("none", inner, vec![(0, 1)])],
            &[connection(0, "/camera/image", "sensor_msgs/Image")],
        );
        let path = write_temp("images.bag", &bytes);
        let e = crate::open(&path, &OpenOptions::default()).err().unwrap();
        assert!(matches!(e.kind, ErrorKind::NoEventTopic { .. }), "{e}");
        let text = e.to_string();
        assert!(
            text.contains("(dvs_msgs/EventArray or prophesee_event_msgs/EventArray)")
                && text.contains("/camera/image (sensor_msgs/Image)")
                && !text.contains("EventPacket"),
            "{text}"
        );
        std::fs::remove_file(path).unwrap();
        // Streamed (no index read first): the same, from the connections met.
        let e = open_reader(
            std::io::Cursor::new(bytes),
            std::path::Path::new("images.bag"),
            &OpenOptions {
                format: Some(Format::Rosbag1),
                ..OpenOptions::default()
            },
        )
        .err()
        .unwrap();
        assert!(
            e.to_string().contains("/camera/image (sensor_msgs/Image)"),
            "{e}"
        );
    }

    #[test]
    fn a_bag_cut_before_its_index_is_read_from_the_start_to_the_cut() {
        let bag = sample_bag(DVS);
        let mut offset = MAGIC.len() as u64;
        let mut cursor = std::io::Cursor::new(&bag[MAGIC.len()..]);
        let record = read_outer(&mut cursor, &mut offset, false)
            .unwrap()
            .unwrap();
        let index_pos = Header::parse(&record.header).unwrap().u64("index_pos");
        let index_pos = usize::try_from(index_pos.unwrap()).unwrap();
        let path = write_temp("cut-before-index.bag", &bag[..index_pos - 1]);
        let mut source = crate::open(&path, &OpenOptions::default()).unwrap();
        let err = read_all(source.as_mut()).unwrap_err();
        assert!(matches!(err.kind, ErrorKind::Truncated { .. }), "{err}");
        assert!(
            matches!(err.location, Location::Byte(b) if b < index_pos as u64),
            "{err}"
        );
        std::fs::remove_file(path).unwrap();
    }

    #[test]
    fn converts_to_mcap_and_back_unchanged() {
        let bag_path = write_temp("convert.bag", &sample_bag(DVS));
        let mcap_path = write_temp("convert.mcap", &[]);
        let mut source = crate::open(&bag_path, &OpenOptions::default()).unwrap();
        let geometry = source.info().geometry.unwrap();
        let all = read_all(source.as_mut()).unwrap();
        let mut sink = create(&mcap_path, &WriteOptions::new(geometry)).unwrap();
        sink.write(&all.as_packet(), &[]).unwrap();
        sink.finish().unwrap();
        let mut back = crate::open(&mcap_path, &OpenOptions::default()).unwrap();
        assert_eq!(read_all(back.as_mut()).unwrap(), all);
        std::fs::remove_file(bag_path).unwrap();
        std::fs::remove_file(mcap_path).unwrap();
    }
}
