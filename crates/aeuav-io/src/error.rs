//! The one error every reader and writer returns: what went wrong, where, and how far it got.

use std::fmt;
use std::path::PathBuf;

use fsft_core::SensorGeometry;

/// Where in the input a fault was found.
#[derive(Debug, Clone, PartialEq, Eq)]
#[non_exhaustive]
pub enum Location {
    /// Nowhere in particular (opening the file, a missing option).
    Unknown,
    /// Byte offset from the start of the file.
    Byte(u64),
    /// 1-based line of a text file.
    Line(u64),
    /// A chunk of an HDF5 dataset: the dataset, the chunk's 0-based index, and the file offset
    /// of the fault (the chunk's start, or the faulty byte inside it).
    Chunk {
        /// The dataset path.
        dataset: Box<str>,
        /// 0-based chunk index.
        index: u64,
        /// File offset of the fault.
        file_byte: u64,
    },
    /// A message of an MCAP file: its 0-based index among the messages read on the topic, the
    /// topic, and the byte offset inside its `events` payload.
    Message {
        /// 0-based index among the event messages read so far.
        index: u64,
        /// The topic.
        topic: String,
        /// Byte offset inside the `events` payload.
        payload_byte: u64,
    },
    /// A record of a ROS 1 bag (boxed, so that every error stays small).
    BagRecord(Box<BagRecord>),
}

/// Where in a ROS 1 bag a record is: the file offset of the outer record (the chunk that holds
/// it, or the record itself), its offset in the decompressed chunk when it is inside one, and
/// the connection of a message record.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct BagRecord {
    /// File offset of the outer record (a chunk, or an unchunked record).
    pub file_byte: u64,
    /// Offset of the record in the decompressed chunk.
    pub chunk_byte: Option<u64>,
    /// The message record's connection, once its connection record was read.
    pub connection: Option<BagConnection>,
}

/// A ROS 1 bag connection, as a [`BagRecord`] names it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct BagConnection {
    /// The connection id (`conn`).
    pub id: u32,
    /// Its topic.
    pub topic: String,
    /// Its message type (`dvs_msgs/EventArray`, …).
    pub message_type: String,
}

impl fmt::Display for Location {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Unknown => Ok(()),
            Self::Byte(b) => write!(f, " at byte {b}"),
            Self::Line(l) => write!(f, " at line {l}"),
            Self::Chunk {
                dataset,
                index,
                file_byte,
            } => write!(f, " in chunk {index} of {dataset} at file byte {file_byte}"),
            Self::Message {
                index,
                topic,
                payload_byte,
            } => {
                write!(
                    f,
                    " in message {index} of {topic} at payload byte {payload_byte}"
                )
            }
            Self::BagRecord(record) => {
                let BagRecord {
                    file_byte,
                    chunk_byte,
                    connection,
                } = &**record;
                match chunk_byte {
                    Some(c) => write!(
                        f,
                        " in the record at byte {c} of the chunk at file byte {file_byte}"
                    )?,
                    None => write!(f, " in the record at file byte {file_byte}")?,
                }
                match connection {
                    Some(c) => write!(
                        f,
                        " (connection {} on {}, {})",
                        c.id, c.topic, c.message_type
                    ),
                    None => Ok(()),
                }
            }
        }
    }
}

/// What went wrong.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ErrorKind {
    /// The operating system refused a read or write. Displayed, not a `source()`: the error's
    /// chain prints the reason once.
    #[error("{0}")]
    Io(std::io::Error),
    /// Neither the content nor the extension names a known format.
    #[error("unknown event format: {detail}")]
    UnknownFormat {
        /// What was seen.
        detail: String,
    },
    /// The input stops inside a header, a word or a record.
    #[error("truncated input: {detail}")]
    Truncated {
        /// What was cut.
        detail: String,
    },
    /// A word that no decoder state can accept.
    #[error("corrupt word 0x{word:0width$x}: {detail}", width = *width)]
    CorruptWord {
        /// The word.
        word: u32,
        /// Hex digits to print (4 for EVT3, 8 for EVT2).
        width: usize,
        /// Why it is refused.
        detail: &'static str,
    },
    /// An event lies outside the geometry the header (or the user) gave.
    #[error("event at ({x}, {y}) lies outside the {geometry} sensor the file declares")]
    OutsideGeometry {
        /// Column seen.
        x: u32,
        /// Row seen.
        y: u32,
        /// The declared geometry.
        geometry: SensorGeometry,
    },
    /// A header that cannot be read.
    #[error("bad header: {detail}")]
    BadHeader {
        /// What is wrong.
        detail: String,
    },
    /// The geometry is needed but neither the file nor the caller gives it.
    #[error("the sensor geometry is unknown: {detail}; pass it explicitly (--geometry WxH)")]
    NoGeometry {
        /// Which file facts were missing.
        detail: String,
    },
    /// MCAP framing or compression fault, as the `mcap` crate reports it, in one line: no
    /// backtrace, terminal escape or build path (see [`mcap_detail`]).
    #[error("mcap: {detail}")]
    Mcap {
        /// The `mcap` crate's reason, made printable.
        detail: String,
    },
    /// A file without an event topic: MCAP without an `event_camera_msgs/msg/EventPacket`
    /// channel, a ROS 1 bag without a `dvs_msgs/EventArray` or `prophesee_event_msgs/EventArray`
    /// connection.
    #[error("no event topic ({expected}) among topics [{}]", .topics.join(", "))]
    NoEventTopic {
        /// The message types read as events, as the format names them.
        expected: &'static str,
        /// The topics the file has.
        topics: Vec<String>,
    },
    /// More than one event topic and none chosen.
    #[error("several event topics [{}]: choose one (--topic)", .topics.join(", "))]
    SeveralEventTopics {
        /// The event topics.
        topics: Vec<String>,
    },
    /// The chosen topic is not an event topic of the file.
    #[error("topic {topic:?} is not an event topic of this file (event topics: [{}])", .topics.join(", "))]
    TopicNotFound {
        /// The topic asked for.
        topic: String,
        /// The event topics the file has.
        topics: Vec<String>,
    },
    /// A message that does not parse as its type: a CDR `EventPacket` or `Imu` of an MCAP
    /// file, a ROS 1 `EventArray`.
    #[error("bad {message_type} message: {detail}")]
    BadMessage {
        /// The message type, as the file names it.
        message_type: Box<str>,
        /// What is wrong.
        detail: String,
    },
    /// A container record that does not parse (a ROS 1 bag's record framing, header fields or
    /// chunk), as opposed to a message inside it.
    #[error("bad {container} record: {detail}")]
    BadRecord {
        /// The container (`ROS 1 bag`).
        container: &'static str,
        /// What is wrong.
        detail: String,
    },
    /// An EventPacket encoding this crate does not decode.
    #[error("unsupported EventPacket encoding {encoding:?} (supported: evt3, libcaer_cmp)")]
    UnsupportedEncoding {
        /// The encoding.
        encoding: String,
    },
    /// A text or array value that cannot be read.
    #[error("bad value: {detail}")]
    BadValue {
        /// What is wrong.
        detail: String,
    },
    /// An HDF5 container or dataset fault (bad metadata, unsupported filter, a chunk past the
    /// file's end).
    #[error("hdf5 {dataset}: {detail}")]
    Hdf5 {
        /// The dataset (empty for the container).
        dataset: Box<str>,
        /// What is wrong.
        detail: String,
    },
    /// A compressed chunk whose content does not decode (an ECF buffer).
    #[error("corrupt chunk: {detail}")]
    CorruptChunk {
        /// What is wrong.
        detail: String,
    },
    /// A file (or dataset) that does not hold events in a layout this crate knows.
    #[error("not an event file: {detail}")]
    NotEvents {
        /// What was found, and what to pass.
        detail: String,
    },
    /// IMU samples and events whose time spans do not overlap: not one clock.
    #[error(
        "IMU samples span {imu_first_micros}..={imu_last_micros} µs, the events {events_first_micros}..={events_last_micros} µs: they are not on one clock (IMU − events ≈ {} s)",
        (*imu_first_micros as f64 - *events_first_micros as f64) * 1e-6
    )]
    ImuClockMismatch {
        /// First IMU sample time.
        imu_first_micros: i64,
        /// Last IMU sample time.
        imu_last_micros: i64,
        /// First event time.
        events_first_micros: i64,
        /// Last event time.
        events_last_micros: i64,
    },
    /// A size the input claims (a line, a header, a packet, a record) beyond what this crate
    /// believes: refused before anything is reserved for it.
    #[error("{0}")]
    OverLimit(Box<Limit>),
    /// An input without a single byte: no header, no events.
    #[error("the file is empty (0 bytes): no header and no events")]
    Empty,
    /// Events that a writer cannot encode.
    #[error("cannot encode: {detail}")]
    Unencodable {
        /// Why.
        detail: String,
    },
}

/// A limit an input went over ([`ErrorKind::OverLimit`]); boxed, so that every error stays small.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{what} is {claimed} {unit}, over the limit of {limit} {unit} ({limit_name})")]
pub struct Limit {
    /// What claimed it.
    pub what: String,
    /// The size claimed (or read so far).
    pub claimed: u64,
    /// The limit.
    pub limit: u64,
    /// The unit of both: `bytes`, `lines`.
    pub unit: &'static str,
    /// The limit's name: the constant that sets it, or the rule.
    pub limit_name: &'static str,
}

/// A reader or writer fault: the problem, where it is, and how many events came before it.
#[derive(Debug)]
pub struct Error {
    /// What went wrong.
    pub kind: ErrorKind,
    /// Where.
    pub location: Location,
    /// Events decoded (or written) before the fault.
    pub events_before: u64,
    /// The file, when known.
    pub path: Option<PathBuf>,
}

impl Error {
    /// An error of `kind` at `location`, with no file attached yet.
    #[must_use]
    pub fn new(kind: ErrorKind, location: Location, events_before: u64) -> Self {
        Self {
            kind,
            location,
            events_before,
            path: None,
        }
    }

    /// An error with no location, as when opening or configuring.
    #[must_use]
    pub fn bare(kind: ErrorKind) -> Self {
        Self::new(kind, Location::Unknown, 0)
    }

    /// Attaches the file name, unless one is already attached.
    #[must_use]
    pub fn in_file(mut self, path: impl Into<PathBuf>) -> Self {
        if self.path.is_none() {
            self.path = Some(path.into());
        }
        self
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}{}", self.kind, self.location)?;
        if !matches!(self.location, Location::Unknown) || self.events_before > 0 {
            write!(f, " ({} events decoded before it)", self.events_before)?;
        }
        if let Some(path) = &self.path {
            write!(f, " in {}", path.display())?;
        }
        Ok(())
    }
}

impl std::error::Error for Error {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        self.kind.source()
    }
}

impl From<std::io::Error> for Error {
    fn from(e: std::io::Error) -> Self {
        Self::bare(ErrorKind::Io(e))
    }
}

/// Results of this crate.
pub type Result<T, E = Error> = std::result::Result<T, E>;

impl From<std::io::Error> for ErrorKind {
    fn from(e: std::io::Error) -> Self {
        Self::Io(e)
    }
}

impl ErrorKind {
    /// The `mcap` crate's error, made printable ([`mcap_detail`]).
    #[must_use]
    pub fn from_mcap(e: &mcap::McapError) -> Self {
        Self::Mcap {
            detail: mcap_detail(e),
        }
    }
}

impl From<mcap::McapError> for Error {
    fn from(e: mcap::McapError) -> Self {
        Self::bare(ErrorKind::from_mcap(&e))
    }
}

/// The `mcap` crate's error in one printable line. Its record-parse errors (`binrw`) display a
/// backtrace with terminal colours and the build machine's source paths; those become the
/// failing record's description alone, and anything left is stripped of escapes and cut at
/// the first line.
#[must_use]
pub fn mcap_detail(e: &mcap::McapError) -> String {
    let text = match e {
        mcap::McapError::Parse(_) => "a record does not parse".to_owned(),
        mcap::McapError::UnexpectedEof => "the file ends in the middle of a record".to_owned(),
        other => {
            // Its own reasons (an I/O error: "No space left on device") come along, once.
            let mut text = other.to_string();
            let mut cause = std::error::Error::source(other);
            while let Some(reason) = cause {
                text.push_str(": ");
                text.push_str(&reason.to_string());
                cause = reason.source();
            }
            text
        }
    };
    printable_line(&text)
}

/// `text` without terminal escape sequences or control characters, up to its first line break.
fn printable_line(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    let mut chars = text.chars();
    while let Some(c) = chars.next() {
        match c {
            '\u{1b}' => {
                // CSI: ESC [ parameters final-byte; other escapes: ESC and one character.
                if chars.next() == Some('[') {
                    for c in chars.by_ref() {
                        if ('@'..='~').contains(&c) {
                            break;
                        }
                    }
                }
            }
            '\n' | '\r' => break,
            c if c.is_control() => {}
            c => out.push(c),
        }
    }
    out.trim().to_owned()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// No segment of `{:#}` is repeated by a later one.
    fn assert_each_cause_once(text: &str) {
        let segments: Vec<&str> = text.split(": ").collect();
        for (i, earlier) in segments.iter().enumerate() {
            for later in &segments[i + 1..] {
                assert!(!earlier.contains(later), "repeated cause in {text:?}");
            }
        }
    }

    #[test]
    fn a_missing_file_prints_its_reason_once() {
        let Err(e) = crate::open("no/such/file.raw", &crate::OpenOptions::default()) else {
            panic!("a missing file opened");
        };
        let text = format!("{:#}", anyhow::Error::from(e));
        assert!(text.ends_with(" in no/such/file.raw"), "{text}");
        assert_eq!(text.matches("os error").count(), 1, "{text}");
        assert_each_cause_once(&text);
    }

    #[test]
    fn an_mcap_error_prints_its_reason_once() {
        let e = Error::new(
            ErrorKind::from_mcap(&mcap::McapError::BadMagic),
            Location::Byte(8),
            0,
        )
        .in_file("x.mcap");
        let text = format!("{:#}", anyhow::Error::from(e));
        assert_eq!(
            text,
            "mcap: Bad magic number at byte 8 (0 events decoded before it) in x.mcap"
        );
    }

    #[test]
    fn an_mcap_io_error_keeps_its_reason() {
        let full = std::io::Error::from_raw_os_error(28);
        let text = mcap_detail(&mcap::McapError::Io(full));
        assert!(
            text.ends_with(": No space left on device (os error 28)"),
            "{text}"
        );
    }

    #[test]
    fn printable_lines_lose_escapes_and_what_follows_a_line_break() {
        let text =
            "\u{1b}[31mRecord parse failed\u{1b}[0m at 0x10\n  /home/u/.cargo/registry/src/x.rs:12";
        assert_eq!(printable_line(text), "Record parse failed at 0x10");
    }
}
