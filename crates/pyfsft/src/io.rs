//! Reading events and tracks from Python: whole files as columns, packets as they are needed,
//! the CLI's track files (through `aeuav_eval::results`, the one owner of that format).

use std::path::PathBuf;

use aeuav_io::{OpenOptions, PacketSpan, Packetizer};
use numpy::{PyArray1, PyArrayMethods};
use pyo3::exceptions::PyOSError;
use pyo3::prelude::*;

use crate::convert::{Column, Columns, Plane, columns_of, parse_sensor};
use crate::error::{FormatError, format_error, value_error};

/// Every event of `path` (any supported format) as four arrays `(x, y, t, p)` (`uint16`,
/// `uint16`, `int64` µs, `uint8`) and the sensor `(width, height)` when the file states it.
/// Releases the GIL while reading.
#[pyfunction]
#[pyo3(signature = (path, *, format = None, geometry = None, topic = None))]
pub(crate) fn read_columns<'py>(
    py: Python<'py>,
    path: PathBuf,
    format: Option<&str>,
    geometry: Option<(u16, u16)>,
    topic: Option<String>,
) -> PyResult<(Columns<'py>, Option<(u16, u16)>)> {
    let (columns, sensor, _) = read_events(py, path, format, geometry, topic)?;
    Ok((columns, sensor))
}

/// Trigger columns: times (µs), channels, edges (1 rising, 0 falling).
type TriggerColumns<'py> = (Column<'py, i64>, Column<'py, u8>, Column<'py, u8>);

/// A whole recording: its event columns, its sensor when stated, its triggers.
type RecordingColumns<'py> = (Columns<'py>, Option<(u16, u16)>, TriggerColumns<'py>);

/// As `read_columns`, and the external triggers of the file (`(t, channel, value)` columns:
/// `int64` µs, `uint8`, `uint8` 1 rising and 0 falling), in file order. Releases the GIL while
/// reading.
#[pyfunction]
#[pyo3(signature = (path, *, format = None, geometry = None, topic = None))]
pub(crate) fn read_events<'py>(
    py: Python<'py>,
    path: PathBuf,
    format: Option<&str>,
    geometry: Option<(u16, u16)>,
    topic: Option<String>,
) -> PyResult<RecordingColumns<'py>> {
    let options = open_options(format, geometry, topic)?;
    let (events, sensor, triggers) = py
        .detach(|| -> Result<_, aeuav_io::Error> {
            let mut source = aeuav_io::open(&path, &options)?;
            let sensor = source.info().geometry;
            let mut all = fsft_core::EventBuffer::with_capacity(expected_events(source.info()));
            let mut triggers = Vec::new();
            // Each chunk appends to both.
            while source.read_chunk(&mut all, &mut triggers)? {}
            Ok((all, sensor, triggers))
        })
        .map_err(|e| format_error(&e))?;
    let trigger_columns = (
        PyArray1::from_iter(py, triggers.iter().map(|t| t.timestamp_micros)),
        PyArray1::from_iter(py, triggers.iter().map(|t| t.channel)),
        PyArray1::from_iter(py, triggers.iter().map(|t| t.value)),
    );
    Ok((
        columns_of(py, events),
        sensor.map(|s| (s.width, s.height)),
        trigger_columns,
    ))
}

/// What `aeuav-cli info --json` reports of the events of `path` (format, geometry, counts,
/// time span, rates, topics, header), as that JSON text: one pass in constant memory, the GIL
/// released. The IMU and HDF5 listings `info` adds are not part of it.
#[pyfunction]
#[pyo3(signature = (path, *, format = None, geometry = None, topic = None))]
pub(crate) fn info_json(
    py: Python<'_>,
    path: PathBuf,
    format: Option<&str>,
    geometry: Option<(u16, u16)>,
    topic: Option<String>,
) -> PyResult<String> {
    let options = open_options(format, geometry, topic)?;
    let report = py
        .detach(|| -> Result<_, aeuav_io::Error> {
            let mut source = aeuav_io::open(&path, &options)?;
            let mut stats = aeuav_io::StreamStats::default();
            let (mut events, mut triggers) =
                (fsft_core::EventBuffer::with_capacity(1 << 16), Vec::new());
            while source.read_chunk(&mut events, &mut triggers)? {
                stats.add(&events, &triggers);
                events.clear();
                triggers.clear();
            }
            Ok(stats.report(source.info()))
        })
        .map_err(|e| format_error(&e))?;
    serde_json::to_string(&report).map_err(value_error)
}

/// Room for every event of a whole-file read, from the file size: growing the columns
/// chunk by chunk copies them over and over (a DAT file reads 3× faster reserved). DAT holds 8
/// bytes per event and EVT 2.0 4; EVT 3.0, MCAP and the rest reserve for 2 (dense vector
/// words); untouched capacity costs address space, not memory.
pub(crate) fn expected_events(info: &aeuav_io::StreamInfo) -> usize {
    let per_event = match info.format {
        aeuav_io::Format::Dat => 8,
        aeuav_io::Format::Evt2 => 4,
        _ => 2,
    };
    let events = info.total_bytes.unwrap_or(0) / per_event;
    usize::try_from(events.min(1 << 28)).unwrap_or(0)
}

pub(crate) fn open_options(
    format: Option<&str>,
    geometry: Option<(u16, u16)>,
    topic: Option<String>,
) -> PyResult<OpenOptions> {
    let format = format
        .map(|f| {
            f.parse::<aeuav_io::Format>()
                .map_err(|e| FormatError::new_err(format!("{e:#}")))
        })
        .transpose()?;
    let geometry = geometry.map(parse_sensor).transpose()?;
    Ok(OpenOptions {
        format,
        geometry,
        topic,
        ..OpenOptions::default()
    })
}

/// Writes events (columns `x, y, t, p`: `uint16`, `uint16`, `int64` µs in time order, `uint8`
/// 1 for ON) of a `sensor` to `path` through the CLI's writers (`aeuav_io::create`: the format
/// from `format` or the extension: evt3 `.raw`, mcap, csv, npy, hdf5), atomically: the file
/// appears only when complete. Returns the events written. Releases the GIL while writing.
#[pyfunction]
#[pyo3(signature = (path, x, y, t, p, *, sensor, format = None))]
#[allow(clippy::too_many_arguments)] // the four columns, then keyword options
pub(crate) fn write_columns(
    py: Python<'_>,
    path: PathBuf,
    x: &Bound<'_, PyAny>,
    y: &Bound<'_, PyAny>,
    t: &Bound<'_, PyAny>,
    p: &Bound<'_, PyAny>,
    sensor: (u16, u16),
    format: Option<&str>,
) -> PyResult<u64> {
    use crate::convert::{column, contiguous};
    let mut options = aeuav_io::WriteOptions::new(parse_sensor(sensor)?);
    options.format = open_options(format, None, None)?.format;
    let (x, y, t, p) = (
        column::<u16>(x, "x")?,
        column::<u16>(y, "y")?,
        column::<i64>(t, "t")?,
        column::<u8>(p, "p")?,
    );
    let (x, y, t, p) = (
        contiguous(&x, "x")?,
        contiguous(&y, "y")?,
        contiguous(&t, "t")?,
        contiguous(&p, "p")?,
    );
    let packet = fsft_core::EventPacket::spanning(x, y, t, p).map_err(value_error)?;
    py.detach(|| -> Result<u64, aeuav_io::Error> {
        let mut sink = aeuav_io::create(&path, &options)?;
        sink.write(&packet, &[])?;
        Ok(sink.finish()?.events)
    })
    .map_err(|e| format_error(&e))
}

/// Packets of a file, read as they are needed (constant memory): yields `((x, y, t, p),
/// start_us, end_us)` per packet.
#[pyclass(module = "pyfsft", name = "PacketReader", unsendable)]
pub(crate) struct PyPacketReader {
    packets: Packetizer<Box<dyn aeuav_io::EventSource>>,
}

#[pymethods]
impl PyPacketReader {
    #[new]
    #[pyo3(signature = (path, *, hz = None, n_events = None, format = None, geometry = None, topic = None))]
    fn new(
        path: PathBuf,
        hz: Option<f64>,
        n_events: Option<usize>,
        format: Option<&str>,
        geometry: Option<(u16, u16)>,
        topic: Option<String>,
    ) -> PyResult<Self> {
        let span = match (hz, n_events) {
            (Some(_), Some(_)) => return Err(value_error("give hz or n_events, not both")),
            (None, Some(n)) => PacketSpan::Count(n),
            (Some(hz), None) => PacketSpan::rate(hz),
            (None, None) => PacketSpan::rate(120.0),
        };
        let options = open_options(format, geometry, topic)?;
        let source = aeuav_io::open(&path, &options).map_err(|e| format_error(&e))?;
        let packets = Packetizer::new(source, span).map_err(|e| value_error(format!("{e:#}")))?;
        Ok(Self { packets })
    }

    fn __iter__(slf: PyRef<'_, Self>) -> PyRef<'_, Self> {
        slf
    }

    fn __next__<'py>(&mut self, py: Python<'py>) -> PyResult<Option<(Columns<'py>, i64, i64)>> {
        let packet = self.packets.next_packet().map_err(|e| format_error(&e))?;
        Ok(packet.map(|p| {
            (
                (
                    PyArray1::from_slice(py, p.x()),
                    PyArray1::from_slice(py, p.y()),
                    PyArray1::from_slice(py, p.timestamp_micros()),
                    PyArray1::from_slice(py, p.polarity()),
                ),
                p.start_micros(),
                p.end_micros(),
            )
        }))
    }
}

/// A track as four columns: times (µs), `(n, 4)` boxes, confidences, status names.
type TrackColumns<'py> = (
    Column<'py, i64>,
    Plane<'py, f64>,
    Column<'py, f64>,
    Vec<&'static str>,
);

/// A track file as `aeuav-cli track` writes it (read by `aeuav_eval::results`, as `aeuav-cli
/// render --track` reads it): `(t_us, boxes, confidence, statuses)`, the boxes `(n, 4)` `cx, cy,
/// w, h`; a missing `confidence` is NaN, a missing `status` `"tracking"`. An unreadable file is
/// an `OSError`, a malformed one (a bad number, an unknown status) a `ValueError` naming the
/// line.
#[pyfunction]
pub(crate) fn read_track(py: Python<'_>, path: PathBuf) -> PyResult<TrackColumns<'_>> {
    let estimates = aeuav_eval::read_track(&path).map_err(|e| match e {
        aeuav_eval::EvalError::Io { .. } => PyOSError::new_err(e.to_string()),
        other => value_error(other),
    })?;
    let boxes: Vec<f64> = estimates
        .iter()
        .flat_map(|e| [e.bbox.cx, e.bbox.cy, e.bbox.w, e.bbox.h].map(f64::from))
        .collect();
    Ok((
        PyArray1::from_iter(py, estimates.iter().map(|e| e.timestamp_micros)),
        PyArray1::from_vec(py, boxes).reshape([estimates.len(), 4])?,
        PyArray1::from_iter(py, estimates.iter().map(|e| f64::from(e.confidence))),
        estimates.iter().map(|e| e.status.name()).collect(),
    ))
}
