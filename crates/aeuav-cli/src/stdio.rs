//! `-` for standard input and output: event streams read from a pipe as they arrive (the
//! format sniffed from the first bytes, or `--in-format`), events and rows written to stdout.

use std::io::{BufReader, Read, Write};
use std::path::Path;

use aeuav_io::{EventSink, EventSource, Format, StreamInfo, Trigger, WriteSummary};
use anyhow::{Context, bail};
use fsft_core::{EventBuffer, EventPacket, SensorGeometry};

/// The name `-` stands for, in messages.
pub const STDIN_NAME: &str = "<stdin>";

/// Bytes looked at to recognise a stream's format before decoding starts: enough for any RAW
/// header or magic number, and read only until the stream has given them (or ended).
const SNIFF_BYTES: usize = 64 * 1024;

/// Whether `path` is `-`: the standard stream.
pub fn is_dash(path: &Path) -> bool {
    path.as_os_str() == "-"
}

/// Opens `path` for reading events, `-` meaning standard input.
///
/// # Errors
/// As [`aeuav_io::open`]; from stdin also a format that needs random access (HDF5, ROS 1 bags,
/// whose indexes are at the end) or content whose format cannot be told without `--in-format`.
pub fn open_events(
    path: &Path,
    options: &aeuav_io::OpenOptions,
) -> anyhow::Result<Box<dyn EventSource>> {
    if !is_dash(path) {
        return Ok(aeuav_io::open(path, options)?);
    }
    let mut head = Vec::with_capacity(SNIFF_BYTES);
    std::io::stdin()
        .take(SNIFF_BYTES as u64)
        .read_to_end(&mut head)
        .map_err(|e| aeuav_io::Error::from(e).in_file(STDIN_NAME))?;
    if head.is_empty() {
        return Err(aeuav_io::Error::bare(aeuav_io::ErrorKind::Empty)
            .in_file(STDIN_NAME)
            .into());
    }
    let format = match options.format {
        Some(f) => f,
        None => aeuav_io::format::detect(&head, path)
            .map_err(|e| e.in_file(STDIN_NAME))
            .context("pass --in-format FORMAT for a stream whose first bytes name no format")?,
    };
    if matches!(format, Format::Hdf5 | Format::Rosbag1) {
        bail!(
            "{format} needs random access and cannot be read from {STDIN_NAME}; give the file's path"
        );
    }
    let options = aeuav_io::OpenOptions {
        format: Some(format),
        ..options.clone()
    };
    let reader = BufReader::with_capacity(
        aeuav_io::READ_BUFFER_BYTES,
        std::io::Cursor::new(head).chain(std::io::stdin()),
    );
    let inner = aeuav_io::open_reader(reader, path, &options).map_err(|e| e.in_file(STDIN_NAME))?;
    Ok(Box::new(Stdin { inner }))
}

/// A source over standard input: its errors name `<stdin>`.
struct Stdin {
    inner: Box<dyn EventSource>,
}

impl EventSource for Stdin {
    fn info(&self) -> &StreamInfo {
        self.inner.info()
    }

    fn read_chunk(
        &mut self,
        events: &mut EventBuffer,
        triggers: &mut Vec<Trigger>,
    ) -> aeuav_io::Result<bool> {
        self.inner
            .read_chunk(events, triggers)
            .map_err(|e| e.in_file(STDIN_NAME))
    }

    fn bytes_read(&self) -> u64 {
        self.inner.bytes_read()
    }
}

/// A writer of events to standard output: RAW EVT 3.0 or CSV, the formats written front to
/// back (MCAP, NPY and HDF5 go back to patch their indexes and counts, so need a file).
///
/// # Errors
/// Another format, with the reason.
pub fn events_to_stdout(
    format: Option<Format>,
    geometry: SensorGeometry,
) -> anyhow::Result<Box<dyn EventSink>> {
    let out = std::io::BufWriter::with_capacity(1 << 20, std::io::stdout());
    match format.unwrap_or(Format::Evt3) {
        Format::Evt3 => Ok(Box::new(aeuav_io::writer::RawEvt3Sink::new(out, geometry))),
        Format::Csv => Ok(Box::new(CsvToStdout {
            writer: aeuav_io::csv::CsvWriter::new(out, geometry)?,
            summary: WriteSummary::default(),
        })),
        other => bail!(
            "{other} cannot be written to stdout (its writer goes back to patch the file); write evt3 or csv there, or give a file"
        ),
    }
}

struct CsvToStdout<W: Write> {
    writer: aeuav_io::csv::CsvWriter<W>,
    summary: WriteSummary,
}

impl<W: Write> EventSink for CsvToStdout<W> {
    fn write(&mut self, events: &EventPacket<'_>, triggers: &[Trigger]) -> aeuav_io::Result<()> {
        self.writer.write(events)?;
        self.summary.events += events.len() as u64;
        self.summary.triggers_dropped += triggers.len() as u64;
        Ok(())
    }

    fn finish(self: Box<Self>) -> aeuav_io::Result<WriteSummary> {
        let mut out = self.writer.finish()?;
        out.flush()?;
        Ok(self.summary)
    }
}
