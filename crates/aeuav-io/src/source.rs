//! The reading side: what every reader produces ([`EventSource`]), what it knows about the stream
//! ([`StreamInfo`]), and the chunked driver shared by the word-stream formats (EVT 3.0, EVT 2.0,
//! DAT).

use std::io::Read;
use std::path::PathBuf;

use fsft_core::{EventBuffer, SensorGeometry};

use crate::error::{Error, ErrorKind, Location, Result};
use crate::format::Format;

/// An external trigger edge (EVT 3.0 / 2.0 `EXT_TRIGGER`, AEDAT4 triggers).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Trigger {
    /// Sensor time, µs.
    pub timestamp_micros: i64,
    /// Trigger channel id.
    pub channel: u8,
    /// Edge: `1` rising, `0` falling.
    pub value: u8,
}

/// One topic of an MCAP file.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct TopicInfo {
    /// The topic name.
    pub topic: String,
    /// The schema name (e.g. `event_camera_msgs/msg/EventPacket`), empty when schemaless.
    pub schema: String,
    /// Messages on the topic, when the file's statistics say.
    pub message_count: Option<u64>,
    /// Whether this crate reads events from it.
    pub is_event_topic: bool,
}

/// What a reader knows about its stream before and while reading it.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct StreamInfo {
    /// The file, when reading one.
    pub path: Option<PathBuf>,
    /// The format being decoded.
    pub format: Format,
    /// The sensor geometry, when the file or the caller states it.
    pub geometry: Option<SensorGeometry>,
    /// Header entries (`% key value` lines; AEDAT4 and MCAP facts), in file order.
    pub header: Vec<(String, String)>,
    /// Total input size in bytes, when known (for progress).
    pub total_bytes: Option<u64>,
    /// MCAP topics (empty for other formats).
    pub topics: Vec<TopicInfo>,
    /// The MCAP topic events are read from.
    pub event_topic: Option<String>,
}

impl StreamInfo {
    /// Info for `format` with nothing else known yet.
    #[must_use]
    pub fn new(format: Format) -> Self {
        Self {
            path: None,
            format,
            geometry: None,
            header: Vec::new(),
            total_bytes: None,
            topics: Vec::new(),
            event_topic: None,
        }
    }
}

/// A stream of events read in chunks, in file order.
///
/// Memory is bounded by the chunk size, not the file: each call decodes one chunk of input and
/// appends what it found. Callers usually clear the buffers between calls.
pub trait EventSource: Send {
    /// What is known of the stream.
    fn info(&self) -> &StreamInfo;

    /// Decodes the next chunk, appending CD events to `events` and trigger edges to `triggers`.
    /// Returns `Ok(false)` once the input is exhausted (and nothing was appended).
    ///
    /// # Errors
    /// Any fault of the input, with its location and the number of events decoded before it.
    fn read_chunk(&mut self, events: &mut EventBuffer, triggers: &mut Vec<Trigger>)
    -> Result<bool>;

    /// Input bytes consumed so far (for progress bars).
    fn bytes_read(&self) -> u64;

    /// Moves the stream so that the next event returned is the first with `t ≥ t_micros`, when
    /// the format has a way to skip (HDF5: `/CD/indexes`, `ms_to_idx`); returns `Ok(false)`,
    /// having moved nothing, when it has not (the caller then reads from where it is).
    ///
    /// # Errors
    /// A fault of the input met while seeking.
    fn seek_micros(&mut self, t_micros: i64) -> Result<bool> {
        let _ = t_micros;
        Ok(false)
    }
}

/// The pixel limits a decoder enforces: the declared geometry, or none (every 16-bit coordinate
/// passes).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Bounds {
    /// Exclusive limit of x (`u32::MAX` when no geometry is declared).
    pub width: u32,
    /// Exclusive limit of y.
    pub height: u32,
    geometry: Option<SensorGeometry>,
}

impl Bounds {
    /// Limits of `geometry`, or none.
    #[must_use]
    pub fn new(geometry: Option<SensorGeometry>) -> Self {
        let (width, height) = geometry.map_or((u32::MAX, u32::MAX), |g| {
            (u32::from(g.width), u32::from(g.height))
        });
        Self {
            width,
            height,
            geometry,
        }
    }

    /// Whether `(x, y)` lies outside the limits.
    #[inline]
    #[must_use]
    pub fn excludes(&self, x: u32, y: u32) -> bool {
        x >= self.width || y >= self.height
    }

    /// The error for an event at `(x, y)` outside the limits.
    #[must_use]
    pub fn outside(&self, x: u32, y: u32) -> ErrorKind {
        let geometry = self.geometry.unwrap_or(SensorGeometry {
            width: 0,
            height: 0,
        });
        ErrorKind::OutsideGeometry { x, y, geometry }
    }
}

/// A decoder of fixed-size words, stateful across chunks.
pub(crate) trait WordDecoder: Send {
    /// Bytes per word.
    const WORD_BYTES: usize;

    /// Decodes `bytes` (a whole number of words). On a fault, returns the byte offset inside
    /// `bytes` of the faulty word and what is wrong; events before it have been appended.
    fn decode(
        &mut self,
        bytes: &[u8],
        events: &mut EventBuffer,
        triggers: &mut Vec<Trigger>,
    ) -> std::result::Result<(), (usize, ErrorKind)>;
}

/// Bytes read from the file per chunk (128 KiB: the decoded chunk stays in L2).
pub const CHUNK_BYTES: usize = 128 * 1024;

/// Drives a [`WordDecoder`] over any byte source in [`CHUNK_BYTES`] chunks, carrying a partial word
/// from one chunk to the next.
pub(crate) struct WordReader<R, D> {
    source: R,
    decoder: D,
    buf: Vec<u8>,
    carry: usize,
    /// File offset of `buf[0]`.
    offset: u64,
    events_total: u64,
    finished: bool,
    info: StreamInfo,
}

impl<R: Read + Send, D: WordDecoder> WordReader<R, D> {
    /// A reader whose data starts at file offset `data_start`.
    pub(crate) fn new(source: R, decoder: D, data_start: u64, info: StreamInfo) -> Self {
        Self {
            source,
            decoder,
            buf: vec![0; CHUNK_BYTES],
            carry: 0,
            offset: data_start,
            events_total: 0,
            finished: false,
            info,
        }
    }
}

impl<R: Read + Send, D: WordDecoder> EventSource for WordReader<R, D> {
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
        let mut filled = self.carry;
        let mut at_end = false;
        while filled < self.buf.len() {
            match self.source.read(&mut self.buf[filled..]) {
                Ok(0) => {
                    at_end = true;
                    break;
                }
                Ok(n) => filled += n,
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
                Err(e) => {
                    let at = Location::Byte(self.offset + filled as u64);
                    return Err(Error::new(ErrorKind::Io(e), at, self.events_total));
                }
            }
        }
        let aligned = filled - filled % D::WORD_BYTES;
        if aligned == 0 {
            self.finished = true;
            if filled > 0 {
                let detail = format!(
                    "file ends inside a {}-byte word ({filled} trailing bytes)",
                    D::WORD_BYTES
                );
                let at = Location::Byte(self.offset);
                return Err(Error::new(
                    ErrorKind::Truncated { detail },
                    at,
                    self.events_total,
                ));
            }
            return Ok(false);
        }
        let before = events.len();
        let result = self.decoder.decode(&self.buf[..aligned], events, triggers);
        self.events_total += (events.len() - before) as u64;
        if let Err((at, kind)) = result {
            self.finished = true;
            let at = Location::Byte(self.offset + at as u64);
            return Err(Error::new(kind, at, self.events_total));
        }
        self.buf.copy_within(aligned..filled, 0);
        self.carry = filled - aligned;
        self.offset += aligned as u64;
        if at_end && self.carry == 0 {
            self.finished = true;
        }
        Ok(true)
    }

    fn bytes_read(&self) -> u64 {
        self.offset
    }
}
