//! The writing side: [`EventSink`] and [`create`], which picks the writer from the options or the
//! output file's extension.

use std::fmt::Write as _;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use fsft_core::{EventPacket, ImuSample, SensorGeometry};

use crate::csv::CsvWriter;
use crate::error::{Error, ErrorKind, Location, Result};
use crate::evt3::{Evt3Encoder, TIME_OFFSET_KEY, time_offset_for};
use crate::format::Format;
use crate::hdf5::writer::Hdf5Writer;
use crate::imu::ImuChannel;
use crate::mcap::{DEFAULT_TOPIC, McapWriter};
use crate::npy::NpyWriter;
use crate::output::AtomicOutput;
use crate::source::Trigger;

/// How to write an event file.
#[derive(Clone, Debug)]
pub struct WriteOptions {
    /// The format; `None` takes it from the extension.
    pub format: Option<Format>,
    /// The sensor geometry stored in RAW headers and `EventPacket` messages.
    pub geometry: SensorGeometry,
    /// MCAP topic. Default `/event_camera/events`.
    pub topic: String,
    /// Sensor time covered by one MCAP message, µs. Default 1000 (1 ms, like the ROS drivers).
    pub message_span_micros: i64,
    /// HDF5 `/CD/events` compression. Default ECF, as Metavision writes.
    pub hdf5_compression: crate::hdf5::writer::Compression,
    /// Attributes for the HDF5 root group (the source's header entries, as OpenEB copies a RAW
    /// header). Default none.
    pub hdf5_attributes: Vec<(String, String)>,
}

impl WriteOptions {
    /// Options for `geometry`, everything else by default.
    #[must_use]
    pub fn new(geometry: SensorGeometry) -> Self {
        Self {
            format: None,
            geometry,
            topic: DEFAULT_TOPIC.to_owned(),
            message_span_micros: 1000,
            hdf5_compression: crate::hdf5::writer::Compression::default(),
            hdf5_attributes: Vec::new(),
        }
    }
}

/// What a finished write stored.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct WriteSummary {
    /// Events written.
    pub events: u64,
    /// Trigger edges written.
    pub triggers: u64,
    /// Trigger edges the format cannot store (CSV, NPY), so not written.
    pub triggers_dropped: u64,
}

/// A destination for events, written in order.
pub trait EventSink {
    /// Appends `events` and the trigger edges of the same span.
    ///
    /// # Errors
    /// Unencodable events, I/O faults.
    fn write(&mut self, events: &EventPacket<'_>, triggers: &[Trigger]) -> Result<()>;

    /// Appends IMU samples on `channel`, for formats that carry them beside the events (MCAP:
    /// `sensor_msgs/msg/Imu` messages). Returns whether the format stored them; the others
    /// store nothing and return `Ok(false)` (write a CSV sidecar with [`ImuCsvWriter`] instead).
    ///
    /// # Errors
    /// I/O and format faults.
    ///
    /// [`ImuCsvWriter`]: crate::imu::ImuCsvWriter
    fn write_imu(&mut self, channel: &ImuChannel, samples: &[ImuSample]) -> Result<bool> {
        let _ = (channel, samples);
        Ok(false)
    }

    /// Completes the file (counts, summaries, flush).
    ///
    /// # Errors
    /// I/O faults.
    fn finish(self: Box<Self>) -> Result<WriteSummary>;
}

/// Creates `path` and a writer for it. The file is written beside `path` and put in place by
/// [`EventSink::finish`] (see [`crate::output`]): a writer dropped before it, or a failed write,
/// leaves the previous file.
///
/// # Errors
/// A format that cannot be written (or no format and an unknown extension), I/O faults.
pub fn create(path: impl AsRef<Path>, options: &WriteOptions) -> Result<Box<dyn EventSink>> {
    let path = path.as_ref();
    let format = options
        .format
        .or_else(|| Format::from_extension(path))
        .ok_or_else(|| {
            let detail = format!(
                "cannot tell the output format of {}; pass --format",
                path.display()
            );
            Error::bare(ErrorKind::UnknownFormat { detail })
        })?;
    if !format.is_writable() {
        let detail = format!("{format} is read-only here; write evt3, mcap, csv, npy or hdf5");
        return Err(Error::bare(ErrorKind::UnknownFormat { detail }));
    }
    let (output, file) = AtomicOutput::create(path).map_err(|e| Error::from(e).in_file(path))?;
    let sink = BufWriter::with_capacity(1 << 20, file);
    let inner: Box<dyn EventSink> = match format {
        Format::Evt3 => Box::new(RawEvt3Sink::new(sink, options.geometry)),
        Format::Mcap => Box::new(McapSink {
            writer: McapWriter::new(
                sink,
                options.geometry,
                &options.topic,
                options.message_span_micros,
            )?,
            summary: WriteSummary::default(),
        }),
        Format::Hdf5 => Box::new(Hdf5Sink {
            writer: Hdf5Writer::new(
                sink,
                options.geometry,
                options.hdf5_compression,
                &options.hdf5_attributes,
            )?,
            summary: WriteSummary::default(),
        }),
        Format::Csv => Box::new(PlainSink {
            writer: Plain::Csv(CsvWriter::new(sink, options.geometry)?),
            summary: WriteSummary::default(),
        }),
        _ => Box::new(PlainSink {
            writer: Plain::Npy(NpyWriter::new(sink, options.geometry)?),
            summary: WriteSummary::default(),
        }),
    };
    Ok(Box::new(NamedSink {
        inner,
        path: path.to_path_buf(),
        output,
    }))
}

/// The writer of a named file: names it in errors, and puts it in place only when finished.
struct NamedSink {
    inner: Box<dyn EventSink>,
    path: PathBuf,
    output: AtomicOutput,
}

impl EventSink for NamedSink {
    fn write(&mut self, events: &EventPacket<'_>, triggers: &[Trigger]) -> Result<()> {
        self.inner
            .write(events, triggers)
            .map_err(|e| e.in_file(&self.path))
    }

    fn write_imu(&mut self, channel: &ImuChannel, samples: &[ImuSample]) -> Result<bool> {
        self.inner
            .write_imu(channel, samples)
            .map_err(|e| e.in_file(&self.path))
    }

    fn finish(self: Box<Self>) -> Result<WriteSummary> {
        let Self {
            inner,
            path,
            output,
        } = *self;
        let summary = inner.finish().map_err(|e| e.in_file(&path))?;
        output.commit().map_err(|e| Error::from(e).in_file(path))?;
        Ok(summary)
    }
}

/// RAW EVT 3.0 file: header written before the first words (the time offset depends on them).
pub struct RawEvt3Sink<W: Write> {
    sink: W,
    geometry: SensorGeometry,
    encoder: Option<Evt3Encoder>,
    words: Vec<u8>,
    summary: WriteSummary,
}

impl<W: Write> RawEvt3Sink<W> {
    /// A writer of a `geometry` sensor's events.
    pub fn new(sink: W, geometry: SensorGeometry) -> Self {
        Self {
            sink,
            geometry,
            encoder: None,
            words: Vec::new(),
            summary: WriteSummary::default(),
        }
    }

    fn write_header(&mut self, offset: i64) -> Result<()> {
        let g = self.geometry;
        let mut header = format!(
            "% evt 3.0\n% format EVT3;height={};width={}\n% geometry {}x{}\n% integrator_name aeuav\n",
            g.height, g.width, g.width, g.height
        );
        if offset != 0 {
            let _ = writeln!(header, "% {TIME_OFFSET_KEY} {offset}");
        }
        header.push_str("% end\n");
        self.sink.write_all(header.as_bytes())?;
        Ok(())
    }
}

impl<W: Write> EventSink for RawEvt3Sink<W> {
    fn write(&mut self, events: &EventPacket<'_>, triggers: &[Trigger]) -> Result<()> {
        if self.encoder.is_none() {
            let first = events
                .timestamp_micros()
                .first()
                .copied()
                .or(triggers.first().map(|t| t.timestamp_micros));
            let Some(first) = first else { return Ok(()) };
            let offset = time_offset_for(first);
            self.write_header(offset)?;
            self.encoder = Some(Evt3Encoder::new(offset));
        }
        if let Some(encoder) = &mut self.encoder {
            self.words.clear();
            encoder
                .encode(events, triggers, &mut self.words)
                .map_err(|detail| {
                    Error::new(
                        ErrorKind::Unencodable { detail },
                        Location::Unknown,
                        self.summary.events,
                    )
                })?;
        }
        for e in events.iter() {
            if !self.geometry.contains(e.x, e.y) {
                let kind = ErrorKind::OutsideGeometry {
                    x: u32::from(e.x),
                    y: u32::from(e.y),
                    geometry: self.geometry,
                };
                return Err(Error::new(kind, Location::Unknown, self.summary.events));
            }
        }
        self.sink.write_all(&self.words)?;
        self.summary.events += events.len() as u64;
        self.summary.triggers += triggers.len() as u64;
        Ok(())
    }

    fn finish(mut self: Box<Self>) -> Result<WriteSummary> {
        if self.encoder.is_none() {
            self.write_header(0)?;
        }
        self.sink.flush()?;
        Ok(self.summary)
    }
}

struct McapSink<W: Write + std::io::Seek> {
    writer: McapWriter<W>,
    summary: WriteSummary,
}

impl<W: Write + std::io::Seek> EventSink for McapSink<W> {
    fn write(&mut self, events: &EventPacket<'_>, triggers: &[Trigger]) -> Result<()> {
        self.writer.write(events, triggers)?;
        self.summary.events += events.len() as u64;
        self.summary.triggers += triggers.len() as u64;
        Ok(())
    }

    fn write_imu(&mut self, channel: &ImuChannel, samples: &[ImuSample]) -> Result<bool> {
        self.writer.write_imu(channel, samples)?;
        Ok(true)
    }

    fn finish(self: Box<Self>) -> Result<WriteSummary> {
        let summary = self.summary;
        self.writer.finish()?;
        Ok(summary)
    }
}

struct Hdf5Sink<W: Write + std::io::Seek> {
    writer: Hdf5Writer<W>,
    summary: WriteSummary,
}

impl<W: Write + std::io::Seek> EventSink for Hdf5Sink<W> {
    fn write(&mut self, events: &EventPacket<'_>, triggers: &[Trigger]) -> Result<()> {
        self.writer.write(events, triggers)?;
        self.summary.events += events.len() as u64;
        self.summary.triggers += triggers.len() as u64;
        Ok(())
    }

    fn finish(self: Box<Self>) -> Result<WriteSummary> {
        let summary = self.summary;
        self.writer.finish()?;
        Ok(summary)
    }
}

enum Plain<W: Write + std::io::Seek> {
    Csv(CsvWriter<W>),
    Npy(NpyWriter<W>),
}

struct PlainSink<W: Write + std::io::Seek> {
    writer: Plain<W>,
    summary: WriteSummary,
}

impl<W: Write + std::io::Seek> EventSink for PlainSink<W> {
    fn write(&mut self, events: &EventPacket<'_>, triggers: &[Trigger]) -> Result<()> {
        match &mut self.writer {
            Plain::Csv(w) => w.write(events)?,
            Plain::Npy(w) => w.write(events)?,
        }
        self.summary.events += events.len() as u64;
        self.summary.triggers_dropped += triggers.len() as u64;
        Ok(())
    }

    fn finish(self: Box<Self>) -> Result<WriteSummary> {
        match self.writer {
            Plain::Csv(w) => drop(w.finish()?),
            Plain::Npy(w) => drop(w.finish()?),
        }
        Ok(self.summary)
    }
}
