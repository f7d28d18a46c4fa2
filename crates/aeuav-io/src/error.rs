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
        }
    }
}

/// What went wrong.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ErrorKind {
    /// The operating system refused a read or write.
    #[error("{0}")]
    Io(#[from] std::io::Error),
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
    /// MCAP framing or compression fault, as the `mcap` crate reports it.
    #[error("mcap: {0}")]
    Mcap(#[from] mcap::McapError),
    /// An MCAP file without an `event_camera_msgs/msg/EventPacket` channel.
    #[error("no event topic (event_camera_msgs/msg/EventPacket) among topics [{}]", .topics.join(", "))]
    NoEventTopic {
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
    /// A CDR message that does not parse as an EventPacket.
    #[error("bad EventPacket message: {detail}")]
    BadMessage {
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
    /// Events that a writer cannot encode.
    #[error("cannot encode: {detail}")]
    Unencodable {
        /// Why.
        detail: String,
    },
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

impl From<mcap::McapError> for Error {
    fn from(e: mcap::McapError) -> Self {
        Self::bare(ErrorKind::Mcap(e))
    }
}
