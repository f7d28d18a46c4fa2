//! MCAP files of ROS 2 `event_camera_msgs/msg/EventPacket` messages (CDR), read and written, and
//! their `sensor_msgs/msg/Imu` topics ([`McapImuReader`], [`McapWriter::write_imu`]).
//!
//! Reference: `../shared/notes/formats.md` §4.5 and §4.7; event_camera_codecs for the payloads.
//!
//! Reading: one event topic is chosen (the caller's, or the only one; several without a choice is
//! an error that lists them). Payloads are decoded by their `encoding`: `evt3` payloads are
//! consecutive slices of one EVT 3.0 stream, so one [`Evt3Decoder`] carries its state from
//! message to message (its time is the sensor's µs, `time_base` being undefined for evt3);
//! `libcaer_cmp` payloads restart time at each message from `time_base` (ns). Chunks may be
//! uncompressed, zstd or lz4; schemas `ros2msg` or `ros2idl` (only the name is checked).
//!
//! Writing: profile `ros2`, schema `event_camera_msgs/msg/EventPacket` in `ros2msg` text, one
//! topic, `evt3` payloads cut every `message_span_micros` of sensor time from one continuous
//! [`Evt3Encoder`] stream, zstd chunks. Streams starting past 2²⁴ µs store their time offset in the
//! channel metadata key `aeuav.time_offset_us`, which this reader honours.
//!
//! IMU: `sensor_msgs/msg/Imu` messages on their own topic (default `/imu`), `header.stamp` the
//! sample time (µs of the same clock as the events when the writer is this crate; ROS time in
//! most recorded bags), `orientation_covariance[0] = −1` (no orientation), the noise variances on
//! the diagonals of the other two covariances. Read back by [`McapImuReader`], which takes the
//! stamp floored to µs and parses the CDR by hand like the event payloads.

use std::collections::BTreeMap;
use std::io::{BufRead, Read, Seek, Write};
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};

use fsft_core::{EventBuffer, EventPacket, ImuSample, SensorGeometry};
use serde::Serialize;

use crate::OpenOptions;
use crate::error::{Error, ErrorKind, Limit, Location, Result};
use crate::evt3::{Evt3Decoder, Evt3Encoder, time_offset_for};
use crate::format::Format;
use crate::imu::{ImuChannel, ImuChecker, ImuChecks, ImuReadOptions, ImuSource, ImuStreamInfo};
use crate::libcaer_cmp::LibcaerCmpDecoder;
use crate::source::{EventSource, StreamInfo, TopicInfo, Trigger, WordDecoder};

/// The ROS 2 type name of event packets.
pub const EVENT_PACKET_SCHEMA: &str = "event_camera_msgs/msg/EventPacket";
/// Channel metadata key for a time offset in µs (see the module docs).
pub const TIME_OFFSET_METADATA_KEY: &str = "aeuav.time_offset_us";
/// Channel metadata key for the sensor geometry, `WxH`: what a file without messages states
/// (the messages' own width and height win).
pub const GEOMETRY_METADATA_KEY: &str = "aeuav.sensor";
/// Largest MCAP record (or decompressed chunk) accepted, bytes. Real files chunk at a few MB; a
/// corrupt length field beyond this is an error instead of an attempt to allocate it.
pub const MAX_RECORD_BYTES: usize = 256 << 20;
/// The record limit of a file never falls below this, bytes.
pub const MIN_RECORD_LIMIT_BYTES: usize = 1 << 20;
/// How many times its file's size a record may be: records inside compressed chunks are
/// longer than the bytes that hold them (a written recording has had a 1.97 MB message in a
/// 1.7 MB file); a top-level record longer than the file fails as a truncation.
pub const RECORD_LIMIT_PER_FILE_BYTE: usize = 32;
/// How [`record_limit`] is named in errors.
pub const RECORD_LIMIT_NAME: &str = "the MCAP record limit: 32 times the file's size, at least 1 MiB, at most aeuav_io::mcap::MAX_RECORD_BYTES";

/// The longest record believed in a file of `file_bytes` (unknown for a stream):
/// [`RECORD_LIMIT_PER_FILE_BYTE`] times its size, within
/// [`MIN_RECORD_LIMIT_BYTES`]..=[`MAX_RECORD_BYTES`]. A 1 MB file claiming a 255 MB record is
/// refused before anything is reserved for it; what a claim can cost is proportional to the
/// file.
#[must_use]
pub fn record_limit(file_bytes: Option<u64>) -> usize {
    file_bytes.map_or(MAX_RECORD_BYTES, |n| {
        usize::try_from(n)
            .unwrap_or(usize::MAX)
            .saturating_mul(RECORD_LIMIT_PER_FILE_BYTE)
            .clamp(MIN_RECORD_LIMIT_BYTES, MAX_RECORD_BYTES)
    })
}

/// Default topic written.
pub const DEFAULT_TOPIC: &str = "/event_camera/events";

/// The `ros2msg` schema text written: the message and its dependencies, each after a line of 80
/// `=` and `MSG: <type>`, as the MCAP ROS 2 profile specifies.
pub const EVENT_PACKET_ROS2MSG: &str = "\
# A packet of encoded events from an event camera
std_msgs/Header header
uint32 height
uint32 width
uint64 seq
uint64 time_base
string encoding
bool is_bigendian
uint8[] events
================================================================================
MSG: std_msgs/Header
builtin_interfaces/Time stamp
string frame_id
================================================================================
MSG: builtin_interfaces/Time
int32 sec
uint32 nanosec
";

/// The ROS 2 type name of IMU samples.
pub const IMU_SCHEMA: &str = "sensor_msgs/msg/Imu";

/// The `ros2msg` schema text written for [`IMU_SCHEMA`] (comments of the ROS definition left out).
pub const IMU_ROS2MSG: &str = "\
std_msgs/Header header
geometry_msgs/Quaternion orientation
float64[9] orientation_covariance
geometry_msgs/Vector3 angular_velocity
float64[9] angular_velocity_covariance
geometry_msgs/Vector3 linear_acceleration
float64[9] linear_acceleration_covariance
================================================================================
MSG: std_msgs/Header
builtin_interfaces/Time stamp
string frame_id
================================================================================
MSG: builtin_interfaces/Time
int32 sec
uint32 nanosec
================================================================================
MSG: geometry_msgs/Quaternion
float64 x 0
float64 y 0
float64 z 0
float64 w 1
================================================================================
MSG: geometry_msgs/Vector3
float64 x
float64 y
float64 z
";

#[derive(Debug, Serialize)]
struct Time {
    sec: i32,
    nanosec: u32,
}

#[derive(Debug, Serialize)]
struct Header {
    stamp: Time,
    frame_id: String,
}

#[derive(Debug, Serialize)]
struct EventPacketMsg {
    header: Header,
    height: u32,
    width: u32,
    seq: u64,
    time_base: u64,
    encoding: String,
    is_bigendian: bool,
    #[serde(with = "serde_bytes")]
    events: Vec<u8>,
}

#[derive(Debug, Serialize)]
struct Quaternion {
    x: f64,
    y: f64,
    z: f64,
    w: f64,
}

#[derive(Debug, Serialize)]
struct Vector3 {
    x: f64,
    y: f64,
    z: f64,
}

#[derive(Debug, Serialize)]
struct ImuMsg {
    header: Header,
    orientation: Quaternion,
    orientation_covariance: [f64; 9],
    angular_velocity: Vector3,
    angular_velocity_covariance: [f64; 9],
    linear_acceleration: Vector3,
    linear_acceleration_covariance: [f64; 9],
}

impl ImuMsg {
    fn new(sample: &ImuSample, channel: &ImuChannel) -> Self {
        let nanos = i128::from(sample.timestamp_micros) * 1000;
        let vector = |v: [f32; 3]| Vector3 {
            x: f64::from(v[0]),
            y: f64::from(v[1]),
            z: f64::from(v[2]),
        };
        let diagonal = |d: [f64; 3]| [d[0], 0.0, 0.0, 0.0, d[1], 0.0, 0.0, 0.0, d[2]];
        let mut no_orientation = [0.0; 9];
        no_orientation[0] = -1.0;
        Self {
            header: Header {
                stamp: Time {
                    sec: nanos.div_euclid(1_000_000_000) as i32,
                    nanosec: nanos.rem_euclid(1_000_000_000) as u32,
                },
                frame_id: channel.frame_id.clone(),
            },
            orientation: Quaternion {
                x: 0.0,
                y: 0.0,
                z: 0.0,
                w: 1.0,
            },
            orientation_covariance: no_orientation,
            angular_velocity: vector(sample.gyro_rad_per_sec),
            angular_velocity_covariance: diagonal(channel.gyro_variance),
            linear_acceleration: vector(sample.accel_m_per_sec2),
            linear_acceleration_covariance: diagonal(channel.accel_variance),
        }
    }
}

/// The schema name of `message`'s channel (what [`ErrorKind::BadMessage`] names).
fn schema_name(message: &mcap::Message<'_>) -> Box<str> {
    message
        .channel
        .schema
        .as_ref()
        .map_or_else(|| "schemaless".into(), |s| s.name.as_str().into())
}

fn is_imu_schema(name: &str) -> bool {
    name == IMU_SCHEMA || name == "sensor_msgs/Imu"
}

/// The `sensor_msgs/msg/Imu` topics a summary lists, sorted, each once.
pub(crate) fn imu_topics(summary: &mcap::Summary) -> Vec<String> {
    summary
        .channels
        .values()
        .filter(|c| c.schema.as_ref().is_some_and(|s| is_imu_schema(&s.name)))
        .map(|c| c.topic.clone())
        .collect::<std::collections::BTreeSet<_>>()
        .into_iter()
        .collect()
}

fn is_event_schema(name: &str) -> bool {
    name == EVENT_PACKET_SCHEMA || name == "event_camera_msgs/EventPacket"
}

/// The summary of the MCAP file at `path`, which lists its topics before any message is read,
/// and the file's length. The summary is `None` when the file has none or it does not parse:
/// such a file (a recording cut off before its summary) is read from the start, its intact
/// messages first, then the fault at its byte.
///
/// # Errors
/// The file cannot be opened.
pub(crate) fn summary_of(path: &std::path::Path) -> Result<(Option<mcap::Summary>, Option<u64>)> {
    let mut file = std::fs::File::open(path)?;
    let bytes = file.metadata().ok().map(|m| m.len());
    Ok((read_summary(&mut file).ok().flatten(), bytes))
}

/// Reads the summary section of a seekable MCAP file (`None` when the file has none).
///
/// # Errors
/// I/O faults and MCAP framing faults.
pub fn read_summary<R: std::io::Read + Seek>(file: &mut R) -> Result<Option<mcap::Summary>> {
    use mcap::sans_io::summary_reader::{SummaryReadEvent, SummaryReader};
    let size = file.seek(std::io::SeekFrom::End(0))?;
    let options = mcap::sans_io::summary_reader::SummaryReaderOptions::default()
        .with_file_size(size)
        .with_record_length_limit(record_limit(Some(size)));
    let mut reader = SummaryReader::new_with_options(options);
    while let Some(event) = reader.next_event() {
        match event? {
            SummaryReadEvent::ReadRequest(n) => {
                let buf = reader.insert(n);
                let read = file.read(buf)?;
                reader.notify_read(read);
            }
            SummaryReadEvent::SeekRequest(to) => {
                let at = file.seek(to)?;
                reader.notify_seeked(at);
            }
        }
    }
    Ok(reader.finish())
}

/// The topics of a summary, event topics marked.
#[must_use]
pub fn topics_of(summary: &mcap::Summary) -> Vec<TopicInfo> {
    let counts = summary.stats.as_ref().map(|s| &s.channel_message_counts);
    let mut topics: Vec<TopicInfo> = summary
        .channels
        .values()
        .map(|c| {
            let schema = c
                .schema
                .as_ref()
                .map(|s| s.name.clone())
                .unwrap_or_default();
            TopicInfo {
                topic: c.topic.clone(),
                is_event_topic: is_event_schema(&schema),
                schema,
                message_count: counts.and_then(|m| m.get(&c.id).copied()),
            }
        })
        .collect();
    topics.sort_by(|a, b| a.topic.cmp(&b.topic));
    topics
}

/// A source that counts the bytes taken from it.
struct Counted<R> {
    inner: R,
    taken: Arc<AtomicU64>,
}

impl<R: Read> Read for Counted<R> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let n = self.inner.read(buf)?;
        self.taken.fetch_add(n as u64, Ordering::Relaxed);
        Ok(n)
    }
}

/// The `mcap` crate's message stream with this crate's guards: records limited by the file's
/// size ([`record_limit`]), the bytes it has read counted so that each fault names the byte
/// where the crate stopped, its errors made printable, and a panic of the crate on corrupt input
/// turned into an error.
struct Messages<R> {
    reader: mcap::io::MessageReader<Counted<R>>,
    taken: Arc<AtomicU64>,
    limit: usize,
}

impl<R: Read> Messages<R> {
    fn new(source: R, file_bytes: Option<u64>) -> Self {
        let taken = Arc::new(AtomicU64::new(0));
        let limit = record_limit(file_bytes);
        let counted = Counted {
            inner: source,
            taken: Arc::clone(&taken),
        };
        Self {
            reader: mcap::io::MessageReader::new_with_options(
                counted,
                mcap::sans_io::LinearReaderOptions::default().with_record_length_limit(limit),
            ),
            taken,
            limit,
        }
    }

    /// The next message of any topic; a fault is its kind and the file byte where reading
    /// stopped (the end of what the crate had read).
    fn next(&mut self) -> std::result::Result<Option<mcap::Message<'static>>, (ErrorKind, u64)> {
        let reader = &mut self.reader;
        // A panic inside the crate on corrupt input (it has one: a record longer than its chunk
        // underflows a count where overflow checks are on) becomes an error; the caller never
        // reads this file again after an error.
        let next = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| reader.next()));
        let at = self.taken.load(Ordering::Relaxed);
        match next {
            Ok(None) => Ok(None),
            Ok(Some(Ok(message))) => Ok(Some(message)),
            Ok(Some(Err(e))) => Err((self.kind_of(&e), at)),
            Err(_) => Err((
                ErrorKind::Mcap {
                    detail: "the mcap library failed on a corrupt record or chunk".into(),
                },
                at,
            )),
        }
    }

    fn kind_of(&self, e: &mcap::McapError) -> ErrorKind {
        let over = |what: String, claimed: u64| {
            ErrorKind::OverLimit(Box::new(Limit {
                what,
                claimed,
                limit: self.limit as u64,
                unit: "bytes",
                limit_name: RECORD_LIMIT_NAME,
            }))
        };
        match e {
            mcap::McapError::UnexpectedEof => ErrorKind::Truncated {
                detail: "the file ends inside an MCAP record (a recording cut off there has no summary or footer)".into(),
            },
            mcap::McapError::RecordTooLarge { opcode, len } => {
                over(format!("an MCAP record (opcode 0x{opcode:02x})"), *len)
            }
            mcap::McapError::ChunkTooLarge(len) => over("an MCAP chunk".into(), *len),
            other => ErrorKind::from_mcap(other),
        }
    }
}

enum PayloadDecoder {
    Evt3(Evt3Decoder),
    LibcaerCmp(LibcaerCmpDecoder),
}

/// A streaming reader of one event topic of an MCAP file.
pub struct McapReader<R> {
    messages: Messages<R>,
    topic: Option<String>,
    pending: Option<mcap::Message<'static>>,
    decoder: Option<PayloadDecoder>,
    geometry: Option<SensorGeometry>,
    message_index: u64,
    events_total: u64,
    bytes: u64,
    info: StreamInfo,
    finished: bool,
}

impl<R: BufRead + Send> McapReader<R> {
    /// Prepares to read the event topic chosen by `options.topic`, or the only event topic.
    /// `summary` (from [`read_summary`], when the source is a seekable file) lists the topics up
    /// front; without it the first event topic met is read. `file_bytes`, the file's size when
    /// known, limits the records believed ([`record_limit`]).
    ///
    /// # Errors
    /// No event topic, several without a choice, a topic not in the file, MCAP faults.
    #[allow(clippy::too_many_lines)] // one pass: topics, then the first message's facts
    pub fn new(
        source: R,
        options: &OpenOptions,
        summary: Option<&mcap::Summary>,
        file_bytes: Option<u64>,
    ) -> Result<Self> {
        let mut info = StreamInfo::new(Format::Mcap);
        let mut topic = options.topic.clone();
        if let Some(summary) = summary {
            info.topics = topics_of(summary);
            let events: Vec<String> = info
                .topics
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
                    let topics = info
                        .topics
                        .iter()
                        .map(|t| format!("{} ({})", t.topic, t.schema))
                        .collect();
                    return Err(Error::bare(ErrorKind::NoEventTopic {
                        expected: EVENT_PACKET_SCHEMA,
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
            if let Some(stats) = &summary.stats {
                info.header
                    .push(("messages".into(), stats.message_count.to_string()));
                info.header
                    .push(("chunks".into(), stats.chunk_count.to_string()));
            }
        }
        let mut reader = Self {
            messages: Messages::new(source, file_bytes),
            topic,
            pending: None,
            decoder: None,
            geometry: options.geometry,
            message_index: 0,
            events_total: 0,
            bytes: 0,
            info,
            finished: false,
        };
        // Learn the geometry and encoding from the first event message.
        reader.pending = reader.next_event_message()?;
        match &reader.pending {
            Some(message) => {
                let packet = reader.parse(message)?;
                let geometry = match reader.geometry {
                    Some(g) => g,
                    None => SensorGeometry::new(packet.width as u16, packet.height as u16)
                        .map_err(|_| {
                            let detail = format!(
                                "message gives width {} height {}",
                                packet.width, packet.height
                            );
                            Error::bare(ErrorKind::NoGeometry { detail })
                        })?,
                };
                reader.geometry = Some(geometry);
                reader.info.geometry = Some(geometry);
                let offset = message
                    .channel
                    .metadata
                    .get(TIME_OFFSET_METADATA_KEY)
                    .and_then(|v| v.parse::<i64>().ok())
                    .unwrap_or(0);
                reader.decoder = Some(match packet.encoding {
                    "evt3" => PayloadDecoder::Evt3(Evt3Decoder::new(Some(geometry), offset)),
                    "libcaer_cmp" => PayloadDecoder::LibcaerCmp(LibcaerCmpDecoder::new()),
                    other => {
                        return Err(Error::bare(ErrorKind::UnsupportedEncoding {
                            encoding: other.to_owned(),
                        }));
                    }
                });
                reader
                    .info
                    .header
                    .push(("encoding".into(), packet.encoding.to_owned()));
                reader.info.event_topic.clone_from(&reader.topic);
            }
            None if reader.topic.is_none() => {
                return Err(Error::bare(ErrorKind::NoEventTopic {
                    expected: EVENT_PACKET_SCHEMA,
                    topics: Vec::new(),
                }));
            }
            None => {
                reader.info.event_topic.clone_from(&reader.topic);
                // No message to tell the geometry: the channel's metadata may.
                let stated = summary.and_then(|summary| {
                    let channel = summary
                        .channels
                        .values()
                        .find(|c| Some(&c.topic) == reader.topic.as_ref())?;
                    channel.metadata.get(GEOMETRY_METADATA_KEY)?.parse().ok()
                });
                reader.geometry = reader.geometry.or(stated);
                reader.info.geometry = reader.geometry;
            }
        }
        Ok(reader)
    }

    /// An error of this reader at `payload_byte` of the current message.
    fn error_at(&self, kind: ErrorKind, payload_byte: u64) -> Error {
        Error::new(kind, self.location(payload_byte), self.events_total)
    }

    /// The next message of the `mcap` crate's reader; its faults are errors at a file byte.
    fn next_raw(&mut self) -> Result<Option<mcap::Message<'static>>> {
        self.messages
            .next()
            .map_err(|(kind, at)| Error::new(kind, Location::Byte(at), self.events_total))
    }

    fn next_event_message(&mut self) -> Result<Option<mcap::Message<'static>>> {
        while let Some(message) = self.next_raw()? {
            let schema = message
                .channel
                .schema
                .as_ref()
                .map(|s| s.name.as_str())
                .unwrap_or_default();
            if !is_event_schema(schema) {
                continue;
            }
            match &self.topic {
                Some(t) if *t != message.channel.topic => continue,
                Some(_) => {}
                None => self.topic = Some(message.channel.topic.clone()),
            }
            return Ok(Some(message));
        }
        Ok(None)
    }

    fn location(&self, payload_byte: u64) -> Location {
        Location::Message {
            index: self.message_index,
            topic: self.topic.clone().unwrap_or_default(),
            payload_byte,
        }
    }

    fn parse<'m>(&self, message: &'m mcap::Message<'_>) -> Result<EventPacketView<'m>> {
        EventPacketView::parse(&message.data).map_err(|(at, detail)| {
            let message_type = EVENT_PACKET_SCHEMA.into();
            self.error_at(
                ErrorKind::BadMessage {
                    message_type,
                    detail,
                },
                at as u64,
            )
        })
    }
}

/// The fields of a CDR-encoded `event_camera_msgs/msg/EventPacket` the reader uses, borrowed
/// from the message: the event payload is not copied.
///
/// Parsed by hand, every length checked against the bytes left before anything is read or
/// reserved: a corrupt length prefix is an error at its byte offset, never an allocation of
/// what it claims (the `cdr` crate reserves a sequence's claimed length before checking it).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct EventPacketView<'a> {
    height: u32,
    width: u32,
    time_base: u64,
    encoding: &'a str,
    events: &'a [u8],
}

/// A cursor over a plain-CDR body: primitives aligned to their size, relative to the body's
/// start (after the 4-byte encapsulation header).
struct CdrCursor<'a> {
    body: &'a [u8],
    pos: usize,
    little_endian: bool,
}

impl<'a> CdrCursor<'a> {
    /// A cursor over a whole message: checks the encapsulation header (plain CDR, either byte
    /// order) and starts after it.
    fn over(data: &'a [u8]) -> std::result::Result<Self, (usize, String)> {
        if data.len() < CDR_HEADER_BYTES {
            return Err((
                0,
                format!(
                    "CDR message of {} bytes has no encapsulation header",
                    data.len()
                ),
            ));
        }
        if data[0] != 0 || data[1] > 1 {
            return Err((
                0,
                format!(
                    "CDR representation 0x{:02x}{:02x} is not plain CDR (XCDR2 is not supported)",
                    data[0], data[1]
                ),
            ));
        }
        Ok(CdrCursor {
            body: &data[CDR_HEADER_BYTES..],
            pos: 0,
            little_endian: data[1] == 1,
        })
    }

    /// The byte offset of the cursor in the whole message.
    fn offset(&self) -> usize {
        CDR_HEADER_BYTES + self.pos
    }

    fn take(
        &mut self,
        n: usize,
        align: usize,
        field: &str,
    ) -> std::result::Result<&'a [u8], (usize, String)> {
        let start = self.pos.next_multiple_of(align);
        match start.checked_add(n).filter(|&end| end <= self.body.len()) {
            Some(end) => {
                self.pos = end;
                Ok(&self.body[start..end])
            }
            None => Err((
                CDR_HEADER_BYTES + start.min(self.body.len()),
                format!(
                    "CDR field {field} needs {n} bytes at body byte {start}, the message body has {}",
                    self.body.len()
                ),
            )),
        }
    }

    /// `N` bytes aligned to `N`, in little-endian order whatever the stream's.
    fn le_bytes<const N: usize>(
        &mut self,
        field: &str,
    ) -> std::result::Result<[u8; N], (usize, String)> {
        let mut b: [u8; N] = self.take(N, N, field)?.try_into().unwrap_or([0; N]);
        if !self.little_endian {
            b.reverse();
        }
        Ok(b)
    }

    fn u32(&mut self, field: &str) -> std::result::Result<u32, (usize, String)> {
        Ok(u32::from_le_bytes(self.le_bytes(field)?))
    }

    fn u64(&mut self, field: &str) -> std::result::Result<u64, (usize, String)> {
        Ok(u64::from_le_bytes(self.le_bytes(field)?))
    }

    fn f64(&mut self, field: &str) -> std::result::Result<f64, (usize, String)> {
        Ok(f64::from_le_bytes(self.le_bytes(field)?))
    }

    /// Three `float64` (a `geometry_msgs/Vector3`).
    fn vector3(&mut self, field: &str) -> std::result::Result<[f64; 3], (usize, String)> {
        Ok([self.f64(field)?, self.f64(field)?, self.f64(field)?])
    }

    /// A `sequence<uint8>`: a 32-bit length, then the bytes.
    fn bytes(&mut self, field: &str) -> std::result::Result<&'a [u8], (usize, String)> {
        let n = self.u32(field)?;
        self.take(n as usize, 1, field)
    }

    /// A string: a 32-bit length counting a terminating NUL, then the bytes.
    fn string(&mut self, field: &str) -> std::result::Result<&'a str, (usize, String)> {
        let at = self.offset();
        let raw = self.bytes(field)?;
        let raw = raw.strip_suffix(&[0]).unwrap_or(raw);
        std::str::from_utf8(raw).map_err(|_| (at, format!("CDR field {field} is not UTF-8")))
    }
}

/// Bytes of the CDR encapsulation header (representation identifier and options).
const CDR_HEADER_BYTES: usize = 4;

impl<'a> EventPacketView<'a> {
    /// Parses a message; the error carries the byte offset of the fault in the message.
    fn parse(data: &'a [u8]) -> std::result::Result<Self, (usize, String)> {
        let mut c = CdrCursor::over(data)?;
        c.u32("header.stamp.sec")?;
        c.u32("header.stamp.nanosec")?;
        c.string("header.frame_id")?;
        let height = c.u32("height")?;
        let width = c.u32("width")?;
        c.u64("seq")?;
        let time_base = c.u64("time_base")?;
        let encoding = c.string("encoding")?;
        let at = c.offset();
        if c.take(1, 1, "is_bigendian")?[0] != 0 {
            return Err((at, "big-endian event payloads are not supported".into()));
        }
        let events = c.bytes("events")?;
        Ok(Self {
            height,
            width,
            time_base,
            encoding,
            events,
        })
    }
}

impl<R: BufRead + Send> EventSource for McapReader<R> {
    fn info(&self) -> &StreamInfo {
        &self.info
    }

    fn read_chunk(
        &mut self,
        events: &mut EventBuffer,
        triggers: &mut Vec<Trigger>,
    ) -> Result<bool> {
        if self.finished {
            return Ok(false);
        }
        let message = match self.pending.take() {
            Some(m) => m,
            None => match self.next_event_message() {
                Ok(Some(m)) => m,
                Ok(None) => {
                    self.finished = true;
                    return Ok(false);
                }
                Err(e) => {
                    self.finished = true;
                    return Err(e);
                }
            },
        };
        let packet = self.parse(&message)?;
        self.bytes += message.data.len() as u64;
        let geometry = self.geometry.unwrap_or(SensorGeometry::EVK4_HD);
        let before = events.len();
        let result = match &mut self.decoder {
            Some(PayloadDecoder::Evt3(d)) if packet.encoding == "evt3" => {
                d.decode(packet.events, events, triggers)
            }
            Some(PayloadDecoder::LibcaerCmp(d)) if packet.encoding == "libcaer_cmp" => {
                d.decode_message(packet.events, packet.time_base, geometry, events)
            }
            _ => Err((
                0,
                ErrorKind::UnsupportedEncoding {
                    encoding: packet.encoding.to_owned(),
                },
            )),
        };
        self.events_total += (events.len() - before) as u64;
        if let Err((at, kind)) = result {
            self.finished = true;
            return Err(self.error_at(kind, at as u64));
        }
        self.message_index += 1;
        Ok(true)
    }

    fn bytes_read(&self) -> u64 {
        self.bytes
    }
}

/// The fields of a CDR-encoded `sensor_msgs/msg/Imu` the reader uses.
#[derive(Clone, Copy, Debug, PartialEq)]
struct ImuView<'a> {
    stamp_micros: i64,
    frame_id: &'a str,
    angular_velocity: [f64; 3],
    linear_acceleration: [f64; 3],
}

impl<'a> ImuView<'a> {
    /// Parses a message; the error carries the byte offset of the fault in the message.
    fn parse(data: &'a [u8]) -> std::result::Result<Self, (usize, String)> {
        let mut c = CdrCursor::over(data)?;
        let sec = c.u32("header.stamp.sec")? as i32;
        let at = c.offset();
        let nanosec = c.u32("header.stamp.nanosec")?;
        if nanosec >= 1_000_000_000 {
            return Err((
                at,
                format!("header.stamp.nanosec {nanosec} is not below 10⁹"),
            ));
        }
        let frame_id = c.string("header.frame_id")?;
        for _ in 0..4 + 9 {
            c.f64("orientation")?;
        }
        let angular_velocity = c.vector3("angular_velocity")?;
        for _ in 0..9 {
            c.f64("angular_velocity_covariance")?;
        }
        let linear_acceleration = c.vector3("linear_acceleration")?;
        for _ in 0..9 {
            c.f64("linear_acceleration_covariance")?;
        }
        Ok(Self {
            stamp_micros: i64::from(sec) * 1_000_000 + i64::from(nanosec / 1000),
            frame_id,
            angular_velocity,
            linear_acceleration,
        })
    }

    fn sample(&self) -> ImuSample {
        ImuSample {
            timestamp_micros: self.stamp_micros,
            gyro_rad_per_sec: self.angular_velocity.map(|v| v as f32),
            accel_m_per_sec2: self.linear_acceleration.map(|v| v as f32),
        }
    }
}

/// Messages read per [`ImuSource::read_chunk`] call of [`McapImuReader`].
pub const IMU_MESSAGES_PER_CHUNK: usize = 1024;

/// A streaming reader of one `sensor_msgs/msg/Imu` topic of an MCAP file.
pub struct McapImuReader<R> {
    messages: Messages<R>,
    topic: Option<String>,
    pending: Option<mcap::Message<'static>>,
    message_index: u64,
    checker: ImuChecker,
    end: StreamEnd,
    info: ImuStreamInfo,
    finished: bool,
}

/// What the end of an [`McapImuReader`]'s file is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum StreamEnd {
    /// The end of the stream: a short stream's nominal period is settled there.
    Stream,
    /// One file of a longer stream (a ROS 2 bag's): the checks go on in the next file.
    File,
}

impl<R: BufRead + Send> McapImuReader<R> {
    /// Prepares to read the Imu topic chosen by `options.topic`, or the only one; `Ok(None)`
    /// when the file has none. `summary` (from [`read_summary`]) lists the topics up front;
    /// without it the file is read up to its first Imu message. `file_bytes` limits the records
    /// believed, as for [`McapReader::new`].
    ///
    /// # Errors
    /// Several Imu topics and none chosen, a topic that is not one, MCAP faults.
    pub fn new(
        source: R,
        options: &ImuReadOptions,
        summary: Option<&mcap::Summary>,
        file_bytes: Option<u64>,
    ) -> Result<Option<Self>> {
        let mut topic = options.topic.clone();
        if let Some(summary) = summary {
            let imu = imu_topics(summary);
            match (&topic, imu.len()) {
                (Some(t), _) if !imu.contains(t) => {
                    let detail = format!(
                        "topic {t:?} is not a {IMU_SCHEMA} topic of this file (those: [{}])",
                        imu.join(", ")
                    );
                    return Err(Error::bare(ErrorKind::BadHeader { detail }));
                }
                (Some(_), _) => {}
                (None, 0) => return Ok(None),
                (None, 1) => topic = Some(imu[0].clone()),
                (None, _) => {
                    let detail = format!(
                        "several {IMU_SCHEMA} topics [{}]: choose one",
                        imu.join(", ")
                    );
                    return Err(Error::bare(ErrorKind::BadHeader { detail }));
                }
            }
        }
        let mut reader = Self {
            messages: Messages::new(source, file_bytes),
            topic,
            pending: None,
            message_index: 0,
            checker: ImuChecker::new(options),
            end: StreamEnd::Stream,
            info: ImuStreamInfo {
                format: Some(Format::Mcap),
                ..ImuStreamInfo::default()
            },
            finished: false,
        };
        reader.pending = reader.next_imu_message()?;
        let Some(first) = &reader.pending else {
            return Ok(None);
        };
        let view = ImuView::parse(&first.data).map_err(|(at, detail)| {
            reader.error_at(
                ErrorKind::BadMessage {
                    message_type: schema_name(first),
                    detail,
                },
                at as u64,
            )
        })?;
        reader.info.frame_id = Some(view.frame_id.to_owned());
        reader.info.header = first
            .channel
            .metadata
            .iter()
            .map(|(k, v)| (k.clone(), v.clone()))
            .collect();
        reader.info.stream.clone_from(&reader.topic);
        Ok(Some(reader))
    }

    /// The topic read.
    pub(crate) fn topic(&self) -> Option<&str> {
        self.topic.as_deref()
    }

    /// Makes this file one part of a longer stream: its samples go through `checker` (the
    /// checks of the files before it, which this reader holds until
    /// [`hand_back_checks`](Self::hand_back_checks)), and its end settles nothing.
    pub(crate) fn continue_checks(&mut self, checker: &mut ImuChecker) {
        std::mem::swap(&mut self.checker, checker);
        self.end = StreamEnd::File;
    }

    /// Returns the checks taken by [`continue_checks`](Self::continue_checks) to `checker`.
    pub(crate) fn hand_back_checks(&mut self, checker: &mut ImuChecker) {
        std::mem::swap(&mut self.checker, checker);
    }

    fn location(&self, payload_byte: u64) -> Location {
        Location::Message {
            index: self.message_index,
            topic: self.topic.clone().unwrap_or_default(),
            payload_byte,
        }
    }

    fn error_at(&self, kind: ErrorKind, payload_byte: u64) -> Error {
        Error::new(
            kind,
            self.location(payload_byte),
            self.checker.checks().accepted,
        )
    }

    /// The next message on the topic.
    fn next_imu_message(&mut self) -> Result<Option<mcap::Message<'static>>> {
        loop {
            let message = match self.messages.next() {
                Ok(None) => return Ok(None),
                Ok(Some(message)) => message,
                Err((kind, at)) => {
                    let accepted = self.checker.checks().accepted;
                    return Err(Error::new(kind, Location::Byte(at), accepted));
                }
            };
            let schema = message
                .channel
                .schema
                .as_ref()
                .map(|s| s.name.as_str())
                .unwrap_or_default();
            if !is_imu_schema(schema) {
                continue;
            }
            match &self.topic {
                Some(t) if *t != message.channel.topic => continue,
                Some(_) => {}
                None => self.topic = Some(message.channel.topic.clone()),
            }
            return Ok(Some(message));
        }
    }

    fn read_messages(&mut self, samples: &mut Vec<ImuSample>) -> Result<bool> {
        let before = samples.len();
        for _ in 0..IMU_MESSAGES_PER_CHUNK {
            let next = match self.pending.take() {
                Some(m) => Some(m),
                None => self.next_imu_message()?,
            };
            let Some(message) = next else {
                self.finished = true;
                if self.end == StreamEnd::Stream {
                    self.checker.finish();
                }
                break;
            };
            let view = ImuView::parse(&message.data).map_err(|(at, detail)| {
                let message_type = schema_name(&message);
                self.error_at(
                    ErrorKind::BadMessage {
                        message_type,
                        detail,
                    },
                    at as u64,
                )
            })?;
            let at = self.location(0);
            self.checker.push(view.sample(), || at, samples)?;
            self.message_index += 1;
        }
        Ok(samples.len() > before || !self.finished)
    }
}

impl<R: BufRead + Send> ImuSource for McapImuReader<R> {
    fn info(&self) -> &ImuStreamInfo {
        &self.info
    }

    fn read_chunk(&mut self, samples: &mut Vec<ImuSample>) -> Result<bool> {
        if self.finished {
            return Ok(false);
        }
        let result = self.read_messages(samples);
        if result.is_err() {
            self.finished = true;
        }
        result
    }

    fn checks(&self) -> &ImuChecks {
        self.checker.checks()
    }
}

/// Writes events as `EventPacket` messages with `evt3` payloads.
pub struct McapWriter<W: Write + Seek> {
    writer: mcap::Writer<W>,
    geometry: SensorGeometry,
    topic: String,
    message_span_micros: i64,
    channel: Option<u16>,
    encoder: Option<Evt3Encoder>,
    payload: Vec<u8>,
    message_start: Option<i64>,
    seq: u64,
    events: u64,
    imu_channels: BTreeMap<String, (u16, u32)>,
}

impl<W: Write + Seek> McapWriter<W> {
    /// A writer for `geometry` on `topic`, cutting a message every `message_span_micros`.
    ///
    /// # Errors
    /// MCAP faults.
    pub fn new(
        sink: W,
        geometry: SensorGeometry,
        topic: &str,
        message_span_micros: i64,
    ) -> Result<Self> {
        let writer = mcap::WriteOptions::new()
            .profile("ros2")
            .library(concat!("aeuav-io ", env!("CARGO_PKG_VERSION")))
            .compression(Some(mcap::Compression::Zstd))
            .create(sink)?;
        Ok(Self {
            writer,
            geometry,
            topic: topic.to_owned(),
            message_span_micros: message_span_micros.max(1),
            channel: None,
            encoder: None,
            payload: Vec::new(),
            message_start: None,
            seq: 0,
            events: 0,
            imu_channels: BTreeMap::new(),
        })
    }

    fn open_channel(&mut self, first_micros: i64) -> Result<u16> {
        let schema = self.writer.add_schema(
            EVENT_PACKET_SCHEMA,
            "ros2msg",
            EVENT_PACKET_ROS2MSG.as_bytes(),
        )?;
        let offset = time_offset_for(first_micros);
        let mut metadata = BTreeMap::new();
        if offset != 0 {
            metadata.insert(TIME_OFFSET_METADATA_KEY.to_owned(), offset.to_string());
        }
        metadata.insert(GEOMETRY_METADATA_KEY.to_owned(), self.geometry.to_string());
        let channel = self
            .writer
            .add_channel(schema, &self.topic, "cdr", &metadata)?;
        self.encoder = Some(Evt3Encoder::new(offset));
        self.channel = Some(channel);
        Ok(channel)
    }

    /// Appends `packet` and the `triggers` of the same span.
    ///
    /// # Errors
    /// Unencodable events (see [`Evt3Encoder::encode`]), MCAP faults.
    pub fn write(&mut self, packet: &EventPacket<'_>, triggers: &[Trigger]) -> Result<()> {
        let ts = packet.timestamp_micros();
        let first = match (ts.first(), triggers.first()) {
            (Some(&a), Some(b)) => a.min(b.timestamp_micros),
            (Some(&a), None) => a,
            (None, Some(b)) => b.timestamp_micros,
            (None, None) => return Ok(()),
        };
        if self.channel.is_none() {
            self.open_channel(first)?;
        }
        // Cut the packet where a message's span is reached; triggers go with the slice whose
        // time range holds them.
        let mut start = 0;
        let mut trigger_start = 0;
        while start < ts.len() || trigger_start < triggers.len() {
            let message_start = *self.message_start.get_or_insert(if start < ts.len() {
                ts[start]
            } else {
                triggers[trigger_start].timestamp_micros
            });
            let limit = message_start.saturating_add(self.message_span_micros);
            let end = start
                + ts[start..]
                    .iter()
                    .position(|&t| t >= limit)
                    .unwrap_or(ts.len() - start);
            let trigger_end = trigger_start
                + triggers[trigger_start..]
                    .iter()
                    .position(|t| t.timestamp_micros >= limit)
                    .unwrap_or(triggers.len() - trigger_start);
            let slice = EventPacket::spanning(
                &packet.x()[start..end],
                &packet.y()[start..end],
                &ts[start..end],
                &packet.polarity()[start..end],
            )
            .map_err(|e| {
                Error::bare(ErrorKind::Unencodable {
                    detail: e.to_string(),
                })
            })?;
            if let Some(encoder) = &mut self.encoder {
                encoder
                    .encode(
                        &slice,
                        &triggers[trigger_start..trigger_end],
                        &mut self.payload,
                    )
                    .map_err(|detail| {
                        Error::new(
                            ErrorKind::Unencodable { detail },
                            Location::Unknown,
                            self.events,
                        )
                    })?;
            }
            self.events += (end - start) as u64;
            let reached = end < ts.len() || trigger_end < triggers.len();
            start = end;
            trigger_start = trigger_end;
            if reached {
                self.flush_message()?;
            }
        }
        Ok(())
    }

    fn flush_message(&mut self) -> Result<()> {
        let (Some(channel), Some(start)) = (self.channel, self.message_start.take()) else {
            return Ok(());
        };
        if self.payload.is_empty() {
            return Ok(());
        }
        let nanos = u64::try_from(start).unwrap_or(0).saturating_mul(1000);
        let msg = EventPacketMsg {
            header: Header {
                stamp: Time {
                    sec: (nanos / 1_000_000_000) as i32,
                    nanosec: (nanos % 1_000_000_000) as u32,
                },
                frame_id: "event_camera".into(),
            },
            height: u32::from(self.geometry.height),
            width: u32::from(self.geometry.width),
            seq: self.seq,
            time_base: 0,
            encoding: "evt3".into(),
            is_bigendian: false,
            events: std::mem::take(&mut self.payload),
        };
        let data = cdr::serialize::<_, _, cdr::CdrLe>(&msg, cdr::Infinite).map_err(|e| {
            Error::bare(ErrorKind::Unencodable {
                detail: format!("CDR: {e}"),
            })
        })?;
        self.payload = msg.events;
        self.payload.clear();
        let header = mcap::records::MessageHeader {
            channel_id: channel,
            sequence: self.seq as u32,
            log_time: nanos,
            publish_time: nanos,
        };
        self.writer.write_to_known_channel(&header, &data)?;
        self.seq += 1;
        Ok(())
    }

    /// Writes IMU samples as `sensor_msgs/msg/Imu` messages on `channel.topic` (the channel is
    /// added at its first samples), logged at each sample's time.
    ///
    /// # Errors
    /// MCAP faults, a message that does not serialise.
    pub fn write_imu(&mut self, channel: &ImuChannel, samples: &[ImuSample]) -> Result<()> {
        let known = self.imu_channels.get(&channel.topic).copied();
        let (id, mut sequence) = if let Some(entry) = known {
            entry
        } else {
            let schema = self
                .writer
                .add_schema(IMU_SCHEMA, "ros2msg", IMU_ROS2MSG.as_bytes())?;
            let metadata: BTreeMap<String, String> = channel.metadata.iter().cloned().collect();
            let id = self
                .writer
                .add_channel(schema, &channel.topic, "cdr", &metadata)?;
            (id, 0)
        };
        for sample in samples {
            let data =
                cdr::serialize::<_, _, cdr::CdrLe>(&ImuMsg::new(sample, channel), cdr::Infinite)
                    .map_err(|e| {
                        Error::bare(ErrorKind::Unencodable {
                            detail: format!("CDR: {e}"),
                        })
                    })?;
            let nanos = u64::try_from(sample.timestamp_micros)
                .unwrap_or(0)
                .saturating_mul(1000);
            let header = mcap::records::MessageHeader {
                channel_id: id,
                sequence,
                log_time: nanos,
                publish_time: nanos,
            };
            self.writer.write_to_known_channel(&header, &data)?;
            sequence = sequence.wrapping_add(1);
        }
        self.imu_channels
            .insert(channel.topic.clone(), (id, sequence));
        Ok(())
    }

    /// Adds a channel of JSON messages beside the events (for example `foxglove.CompressedImage`
    /// or `foxglove.ImageAnnotations`, which Foxglove recognises by these schema names), with
    /// `schema` as its JSON Schema. Returns the channel for [`write_json`](Self::write_json).
    ///
    /// # Errors
    /// MCAP faults.
    pub fn add_json_channel(
        &mut self,
        topic: &str,
        schema_name: &str,
        schema: &str,
    ) -> Result<u16> {
        let schema = self
            .writer
            .add_schema(schema_name, "jsonschema", schema.as_bytes())?;
        Ok(self
            .writer
            .add_channel(schema, topic, "json", &BTreeMap::new())?)
    }

    /// Writes one JSON message on a channel of [`add_json_channel`](Self::add_json_channel),
    /// logged at `t_micros` of the event clock (the events' log times are on the same clock).
    ///
    /// # Errors
    /// MCAP faults.
    pub fn write_json(
        &mut self,
        channel: u16,
        sequence: u32,
        t_micros: i64,
        json: &[u8],
    ) -> Result<()> {
        let nanos = u64::try_from(t_micros).unwrap_or(0).saturating_mul(1000);
        let header = mcap::records::MessageHeader {
            channel_id: channel,
            sequence,
            log_time: nanos,
            publish_time: nanos,
        };
        self.writer.write_to_known_channel(&header, json)?;
        Ok(())
    }

    /// Writes the last message and the summary.
    ///
    /// # Errors
    /// MCAP faults.
    pub fn finish(mut self) -> Result<()> {
        // A file without events still names its event topic and geometry: header-only.
        if self.channel.is_none() {
            self.open_channel(0)?;
        }
        self.flush_message()?;
        self.writer.finish()?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An MCAP file whose one uncompressed chunk says its records take 2 bytes, then 16 zero
    /// bytes: the record header read at the chunk's start runs 7 bytes past it. The shape of
    /// three inputs the `imu` fuzz target found (252–294 bytes): the `mcap` crate subtracts the
    /// record from the chunk's remaining bytes and underflows (a panic where overflow checks are
    /// on, as in tests and fuzzing; a wrapped count in release).
    fn record_straddling_its_chunk() -> Vec<u8> {
        let mut b = crate::format::MCAP_MAGIC.to_vec();
        let string = |b: &mut Vec<u8>, s: &str| {
            b.extend_from_slice(&(s.len() as u32).to_le_bytes());
            b.extend_from_slice(s.as_bytes());
        };
        b.push(0x01); // header: profile, library
        b.extend_from_slice(&(4 + 4 + 4 + 8_u64).to_le_bytes());
        string(&mut b, "ros2");
        string(&mut b, "aeuav-io");
        b.push(0x06); // chunk: start, end, uncompressed size, crc, compression, records
        b.extend_from_slice(&(8 + 8 + 8 + 4 + 4 + 8 + 2_u64).to_le_bytes());
        b.extend_from_slice(&[0; 8 + 8 + 8 + 4]);
        string(&mut b, "");
        b.extend_from_slice(&2_u64.to_le_bytes());
        b.extend_from_slice(&[0; 2 + 16]);
        b
    }

    #[test]
    fn a_record_running_past_its_chunk_is_an_error_for_events_and_imu() {
        let bytes = record_straddling_its_chunk();
        let options = crate::OpenOptions {
            format: Some(Format::Mcap),
            ..crate::OpenOptions::default()
        };
        let name = std::path::Path::new("straddle.mcap");
        let read = crate::open_reader(std::io::Cursor::new(bytes.clone()), name, &options)
            .and_then(|mut source| {
                let (mut events, mut triggers) = (EventBuffer::default(), Vec::new());
                while source.read_chunk(&mut events, &mut triggers)? {}
                Ok(events.len())
            });
        assert!(read.is_err(), "{read:?}");

        let imu =
            crate::imu::open_imu_reader(std::io::Cursor::new(bytes), &ImuReadOptions::default())
                .and_then(|source| {
                    source.map_or(Ok(0), |mut s| Ok(crate::imu::read_all(s.as_mut())?.len()))
                });
        assert!(imu.is_err(), "{imu:?}");
    }

    fn message(events: Vec<u8>, encoding: &str) -> EventPacketMsg {
        EventPacketMsg {
            header: Header {
                stamp: Time {
                    sec: 17,
                    nanosec: 5,
                },
                frame_id: "cam".into(),
            },
            height: 720,
            width: 1280,
            seq: 3,
            time_base: 0x0123_4567_89AB_CDEF,
            encoding: encoding.into(),
            is_bigendian: false,
            events,
        }
    }

    #[test]
    fn parses_what_the_writer_encodes_in_both_byte_orders() {
        let payload: Vec<u8> = (0..=255).collect();
        let msg = message(payload.clone(), "evt3");
        let le = cdr::serialize::<_, _, cdr::CdrLe>(&msg, cdr::Infinite).unwrap();
        let be = cdr::serialize::<_, _, cdr::CdrBe>(&msg, cdr::Infinite).unwrap();
        for data in [&le, &be] {
            let view = EventPacketView::parse(data).unwrap();
            assert_eq!(
                (view.width, view.height, view.time_base, view.encoding),
                (1280, 720, 0x0123_4567_89AB_CDEF, "evt3")
            );
            assert_eq!(view.events, &payload[..]);
        }
    }

    #[test]
    fn a_big_endian_payload_is_refused_at_its_flag() {
        let mut msg = message(vec![1, 2], "evt3");
        msg.is_bigendian = true;
        let data = cdr::serialize::<_, _, cdr::CdrLe>(&msg, cdr::Infinite).unwrap();
        let (at, detail) = EventPacketView::parse(&data).unwrap_err();
        assert!(detail.contains("big-endian"), "{detail}");
        // The offset is the flag byte itself.
        assert_eq!(data[at], 1, "offset {at} is the flag");
    }

    #[test]
    fn every_truncation_is_an_error_at_an_offset_inside_the_message() {
        let msg = message(vec![7; 40], "libcaer_cmp");
        let data = cdr::serialize::<_, _, cdr::CdrLe>(&msg, cdr::Infinite).unwrap();
        for n in 0..data.len() {
            let (at, detail) = EventPacketView::parse(&data[..n]).unwrap_err();
            assert!(at <= n, "offset {at} past the {n} bytes: {detail}");
        }
    }

    /// A fuzzed file (271 bytes) whose uncompressed chunk holds a record longer than the chunk:
    /// `mcap` 0.26.0 underflows its remaining-bytes count there (a panic where overflow checks
    /// are on, as in tests).
    const RECORD_LONGER_THAN_ITS_CHUNK: &str = concat!(
        "894d434150300d0a01420000000000000004000000726f733236000000636f6e7665727465642066726f6d20",
        "726f73626167207332716c69746533206279206120707974686f6e206d636170207772697465720653770800",
        "00000000b5889de9f9c27a17c14fb51bfac27a17ffffffffffff000000000000000000005b00000000000000",
        "0000000000000000000000000000000000000000000000000000000000000000000000000000000000000000",
        "0000000000000000000000000000000000000000000000000000000000000000000000000000000000000000",
        "000000000000000000000000000000000000000069aae4d76de1524925db777d57108b27b0ccf35dc0489cc1",
        "d20df0037f2ed3",
    );

    #[test]
    fn a_panic_of_the_mcap_crate_on_corrupt_input_is_an_error() {
        let bytes: Vec<u8> = (0..RECORD_LONGER_THAN_ITS_CHUNK.len())
            .step_by(2)
            .map(|i| u8::from_str_radix(&RECORD_LONGER_THAN_ITS_CHUNK[i..i + 2], 16).unwrap())
            .collect();
        let options = crate::OpenOptions {
            format: Some(crate::Format::Mcap),
            ..crate::OpenOptions::default()
        };
        let opened = crate::open_reader(
            std::io::Cursor::new(bytes),
            std::path::Path::new("fuzzed.mcap"),
            &options,
        );
        // Where overflow checks are off the crate wraps and reports the record as too large;
        // where they are on (tests) it panics, and the reader turns that into this error.
        let Err(error) = opened else {
            panic!("a corrupt file opened");
        };
        assert!(
            matches!(
                error.kind,
                ErrorKind::Mcap { .. } | ErrorKind::BadMessage { .. } | ErrorKind::OverLimit(_)
            ),
            "{error:#}"
        );
    }

    #[test]
    fn a_huge_claimed_length_is_refused_without_reserving_it() {
        let msg = message(vec![1, 2, 3, 4], "evt3");
        let mut data = cdr::serialize::<_, _, cdr::CdrLe>(&msg, cdr::Infinite).unwrap();
        // The events length prefix sits 4 + 4 bytes before the end: claim 2.4 GB.
        let at = data.len() - 8;
        data[at..at + 4].copy_from_slice(&2_400_000_000u32.to_le_bytes());
        let (offset, detail) = EventPacketView::parse(&data).unwrap_err();
        assert!(
            detail.contains("events") && detail.contains("2400000000"),
            "{detail}"
        );
        assert_eq!(offset, data.len() - 4);
    }
}
