//! `aeuav-io`: streaming readers and writers for the event formats cameras really produce, and a
//! packetizer that cuts any event stream into tracker packets.
//!
//! | format | read | write | notes |
//! |---|---|---|---|
//! | Prophesee RAW EVT 3.0 | yes | yes (vector words) | [`evt3`] |
//! | Prophesee RAW EVT 2.0 | yes | no | [`evt2`] |
//! | Prophesee DAT | yes | no | [`dat`] |
//! | MCAP, ROS 2 `event_camera_msgs/EventPacket` | yes (`evt3`, `libcaer_cmp`) | yes (`evt3`) | [`mcap`] |
//! | ROS 1 bag, `dvs_msgs/EventArray`, `prophesee_event_msgs/EventArray` | yes (chunks: none, lz4) | no (convert to MCAP) | [`ros1bag`] |
//! | iniVation AEDAT 4.0 | yes (events, triggers) | no | [`aedat4`] |
//! | CSV / text | yes | yes | [`csv`] |
//! | NumPy `.npy` | yes | yes (Prophesee `EventCD` layout) | [`npy`] |
//! | IMU: CSV, AEDAT4 `IMUS`, MCAP `sensor_msgs/msg/Imu` | yes | CSV, MCAP `/imu` | [`imu`] |
//!
//! Every reader streams: it decodes one chunk of input per [`EventSource::read_chunk`] call, so
//! memory is bounded by the chunk, not the file. Every fault is an [`Error`] naming the problem,
//! the byte (or line, or message) where it is, the number of events decoded before it, and the
//! file. Readers never panic on bad input (fuzzed: `fuzz/`).
//!
//! ```no_run
//! use aeuav_io::{open, OpenOptions};
//! use fsft_core::EventBuffer;
//!
//! let mut source = open("seq.raw", &OpenOptions::default())?;
//! let (mut events, mut triggers) = (EventBuffer::default(), Vec::new());
//! while source.read_chunk(&mut events, &mut triggers)? {
//!     // use the events, then
//!     events.clear();
//! }
//! # Ok::<(), aeuav_io::Error>(())
//! ```

pub mod aedat4;
pub mod columns;
pub mod csv;
pub mod dat;
pub mod ecf;
pub mod error;
pub mod evt2;
pub mod evt3;
pub mod format;
pub mod hdf5;
pub mod header;
pub mod imu;
pub mod libcaer_cmp;
pub mod mcap;
pub mod npy;
pub mod output;
pub mod packetizer;
pub mod ros1bag;
pub mod rosbag;
pub mod source;
pub mod stats;
pub mod writer;

use std::fs::File;
use std::io::{BufRead, BufReader};
use std::path::Path;

use fsft_core::SensorGeometry;

pub use error::{BagConnection, BagRecord, Error, ErrorKind, Limit, Location, Result};
pub use format::Format;
pub use imu::{ImuReadOptions, ImuSource, open_imu};
pub use packetizer::{PacketSpan, Packetizer};
pub use source::{EventSource, StreamInfo, TopicInfo, Trigger};
pub use stats::{StreamStats, WholeRecording, read_all};
pub use writer::{EventSink, WriteOptions, WriteSummary, create};

use crate::header::TextHeader;
use crate::source::WordReader;

/// Buffer size of the file readers, bytes.
pub const READ_BUFFER_BYTES: usize = 256 * 1024;

/// How to open an event file.
#[derive(Clone, Debug, Default)]
pub struct OpenOptions {
    /// The format, when the content and extension should not decide.
    pub format: Option<Format>,
    /// The sensor geometry, for files that do not state it (or state it wrongly).
    pub geometry: Option<SensorGeometry>,
    /// The MCAP topic to read, when a file has several event topics.
    pub topic: Option<String>,
    /// Where the events of an HDF5 file are, when its layout cannot be guessed.
    pub hdf5_layout: Option<hdf5::Hdf5Layout>,
}

impl OpenOptions {
    fn hdf5(&self) -> hdf5::Hdf5Options {
        hdf5::Hdf5Options {
            layout: self.hdf5_layout.clone(),
            geometry: self.geometry,
        }
    }
}

/// Opens an event file for streaming, recognising its format from its content (then extension).
///
/// # Errors
/// Unknown format, unreadable header, missing MCAP event topic, I/O faults; each names the file.
pub fn open(path: impl AsRef<Path>, options: &OpenOptions) -> Result<Box<dyn EventSource>> {
    let path = path.as_ref();
    let named = |e: Error| e.in_file(path);
    if rosbag::is_ros2_bag(path) {
        return Ok(Box::new(rosbag::Ros2BagSource::open(path, options)?));
    }
    let file = File::open(path).map_err(|e| named(e.into()))?;
    let metadata = file.metadata().ok();
    // A regular file's size; pipes and devices report 0 and are judged by their bytes.
    let total = metadata
        .as_ref()
        .filter(|m| m.is_file())
        .map(std::fs::Metadata::len);
    let mut reader = BufReader::with_capacity(READ_BUFFER_BYTES, file);
    if reader.fill_buf().map_err(|e| named(e.into()))?.is_empty() {
        return Err(named(Error::bare(ErrorKind::Empty)));
    }
    let format = match options.format {
        Some(f) => f,
        None => {
            format::detect(reader.fill_buf().map_err(|e| named(e.into()))?, path).map_err(named)?
        }
    };
    let inner: Box<dyn EventSource> = if format == Format::Hdf5 {
        Box::new(hdf5::Hdf5Reader::open(path, &options.hdf5())?)
    } else if format == Format::Rosbag1 {
        // The index section at the end lists the topics before any message is read.
        Box::new(ros1bag::open(path, options)?)
    } else if format == Format::Mcap {
        let (summary, _) = mcap::summary_of(path).map_err(named)?;
        Box::new(mcap::McapReader::new(reader, options, summary.as_ref(), total).map_err(named)?)
    } else {
        let options = OpenOptions {
            format: Some(format),
            ..options.clone()
        };
        open_reader(reader, path, &options).map_err(named)?
    };
    let mut info = inner.info().clone();
    info.path = Some(path.to_path_buf());
    info.total_bytes = total;
    Ok(Box::new(FileSource { inner, info }))
}

/// Opens any buffered byte source; `name` stands in for a path in format detection.
///
/// # Errors
/// As [`open`], without the file name.
pub fn open_reader<R: BufRead + Send + 'static>(
    mut reader: R,
    name: &Path,
    options: &OpenOptions,
) -> Result<Box<dyn EventSource>> {
    let head = reader.fill_buf()?;
    if head.is_empty() {
        return Err(Error::bare(ErrorKind::Empty));
    }
    let format = match options.format {
        Some(f) => f,
        None => format::detect(head, name)?,
    };
    Ok(match format {
        Format::Evt3 | Format::Evt2 | Format::Dat => open_word_stream(reader, format, options)?,
        Format::Csv => Box::new(csv::CsvReader::new(reader, options.geometry)?),
        Format::Npy => Box::new(npy::NpyReader::new(reader, options.geometry)?),
        Format::Mcap => Box::new(mcap::McapReader::new(reader, options, None, None)?),
        Format::Aedat4 => Box::new(aedat4::Aedat4Reader::new(reader, options.geometry)?),
        Format::Rosbag1 => Box::new(ros1bag::Ros1BagReader::new(reader, options, None)?),
        Format::Hdf5 => {
            // HDF5 needs random access: a source without a path is read into memory.
            let mut bytes = Vec::new();
            reader.read_to_end(&mut bytes)?;
            Box::new(hdf5::Hdf5Reader::from_bytes(bytes, &options.hdf5())?)
        }
    })
}

/// A source read from a named file: its errors name the file.
struct FileSource {
    inner: Box<dyn EventSource>,
    info: StreamInfo,
}

impl EventSource for FileSource {
    fn info(&self) -> &StreamInfo {
        &self.info
    }

    fn read_chunk(
        &mut self,
        events: &mut fsft_core::EventBuffer,
        triggers: &mut Vec<Trigger>,
    ) -> Result<bool> {
        let path = self.info.path.as_deref();
        self.inner
            .read_chunk(events, triggers)
            .map_err(|e| match path {
                Some(p) => e.in_file(p),
                None => e,
            })
    }

    fn bytes_read(&self) -> u64 {
        self.inner.bytes_read()
    }

    fn seek_micros(&mut self, t_micros: i64) -> Result<bool> {
        let path = self.info.path.as_deref();
        self.inner.seek_micros(t_micros).map_err(|e| match path {
            Some(p) => e.in_file(p),
            None => e,
        })
    }
}

fn open_word_stream<R: BufRead + Send + 'static>(
    mut reader: R,
    format: Format,
    options: &OpenOptions,
) -> Result<Box<dyn EventSource>> {
    let header = TextHeader::read(&mut reader)?;
    let mut data_start = header.len_bytes;
    let mut info = StreamInfo::new(format);
    info.geometry = options.geometry.or_else(|| header.geometry());
    info.header.clone_from(&header.entries);
    Ok(match format {
        Format::Evt3 => {
            let offset = match header.value(evt3::TIME_OFFSET_KEY) {
                None => 0,
                Some(v) => v.parse::<i64>().map_err(|_| {
                    let detail = format!("{} {v:?} is not an integer", evt3::TIME_OFFSET_KEY);
                    Error::bare(ErrorKind::BadHeader { detail })
                })?,
            };
            let decoder = evt3::Evt3Decoder::new(info.geometry, offset);
            Box::new(WordReader::new(reader, decoder, data_start, info))
        }
        Format::Evt2 => {
            let decoder = evt2::Evt2Decoder::new(info.geometry);
            Box::new(WordReader::new(reader, decoder, data_start, info))
        }
        _ => {
            if !header.entries.is_empty() {
                let mut type_and_size = [0u8; 2];
                reader.read_exact(&mut type_and_size).map_err(|_| {
                    let detail = "file ends before the DAT event type and size bytes".into();
                    Error::new(
                        ErrorKind::Truncated { detail },
                        Location::Byte(data_start),
                        0,
                    )
                })?;
                if usize::from(type_and_size[1]) != dat::RECORD_BYTES {
                    let detail = format!(
                        "DAT event size {} (type {}); only 8-byte CD records are supported",
                        type_and_size[1], type_and_size[0]
                    );
                    return Err(Error::new(
                        ErrorKind::BadHeader { detail },
                        Location::Byte(data_start + 1),
                        0,
                    ));
                }
                data_start += 2;
            }
            let decoder = dat::DatDecoder::new(info.geometry);
            Box::new(WordReader::new(reader, decoder, data_start, info))
        }
    })
}
