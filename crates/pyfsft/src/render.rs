//! The renderer's binding: `render_video` draws a recording (a file, read and cut into packets as
//! `aeuav-cli render` does, or four event columns cut as `Tracker.track` cuts them) with a track
//! and truth into a GIF, PNG frames, an MP4 or a Foxglove MCAP through `aeuav_viz::Video`, so
//! the bytes are the CLI's. The pure-Python `pyfsft.render` wraps it (and reads the CLI's track
//! CSV).

use std::path::{Path, PathBuf};

use aeuav_eval::{Rect, Truth as _, TruthTable};
use aeuav_io::{PacketSpan, Packetizer};
use aeuav_viz::video::TruthAt;
use aeuav_viz::{FrameStyle, Video, VideoOptions, VizError};
use fsft_core::{BoundingBox, Estimate, EventPacket, SensorGeometry, Velocity};
use numpy::{PyReadonlyArray1, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::exceptions::PyOSError;
use pyo3::prelude::*;
use pyo3::types::PyTuple;

use crate::convert::{STATUSES, contiguous, parse_sensor};
use crate::error::{FormatError, value_error};
use crate::io::open_options;

/// A track as Python hands it over: times (µs), `(n, 4)` boxes `cx, cy, w, h`, confidences and
/// status names.
type TrackColumns<'py> = (
    PyReadonlyArray1<'py, i64>,
    PyReadonlyArray2<'py, f64>,
    PyReadonlyArray1<'py, f64>,
    Vec<String>,
);

/// An error with its causes, `a: b: c`.
fn chain(e: &dyn std::error::Error) -> String {
    let mut text = e.to_string();
    let mut cause = e.source();
    while let Some(c) = cause {
        text.push_str(": ");
        text.push_str(&c.to_string());
        cause = c.source();
    }
    text
}

/// A bad option is a `ValueError`, unreadable events a `FormatError`, anything else (writing
/// the output) an `OSError`.
fn viz_error(e: &VizError) -> PyErr {
    match e {
        VizError::BadOption { .. } => value_error(chain(e)),
        VizError::Read { .. } => FormatError::new_err(chain(e)),
        _ => PyOSError::new_err(chain(e)),
    }
}

/// The rows of an `(n, k)` float64 array, checked to have `k` columns.
fn rows<'a>(array: &'a PyReadonlyArray2<'_, f64>, k: usize, name: &str) -> PyResult<&'a [f64]> {
    if array.shape()[1] != k {
        return Err(value_error(format!(
            "{name} must have {k} columns, not {}",
            array.shape()[1]
        )));
    }
    array
        .as_slice()
        .map_err(|_| value_error(format!("{name} must be a C-contiguous 2-D array")))
}

/// The track as estimates (velocity unknown), in time order as given.
fn estimates(track: &TrackColumns<'_>) -> PyResult<Vec<Estimate>> {
    let (t, boxes, confidence, statuses) = track;
    let t = contiguous(t, "track times")?;
    let boxes = rows(boxes, 4, "track boxes")?;
    let confidence = contiguous(confidence, "track confidences")?;
    let n = t.len();
    if boxes.len() != 4 * n || confidence.len() != n || statuses.len() != n {
        return Err(value_error(format!(
            "the track's columns differ in length: {n} times, {} boxes, {} confidences, {} statuses",
            boxes.len() / 4,
            confidence.len(),
            statuses.len()
        )));
    }
    (0..n)
        .map(|i| {
            let name = &statuses[i];
            let status = STATUSES
                .into_iter()
                .find(|s| s.name() == name)
                .ok_or_else(|| {
                    value_error(format!(
                        "track row {i}: unknown status {name:?} (expected one of pyfsft.STATUSES)"
                    ))
                })?;
            let b = &boxes[4 * i..4 * i + 4];
            Ok(Estimate {
                timestamp_micros: t[i],
                bbox: BoundingBox {
                    cx: b[0] as f32,
                    cy: b[1] as f32,
                    w: b[2] as f32,
                    h: b[3] as f32,
                },
                velocity_px_per_sec: Velocity::new(f32::NAN, f32::NAN),
                confidence: confidence[i] as f32,
                status,
            })
        })
        .collect()
}

/// The truth: a CSV `t_us,cx,cy,w,h` (as `aeuav-cli render --gt` reads it), or `(t_us, boxes)`.
fn truth_table(truth: &Bound<'_, PyAny>) -> PyResult<TruthTable> {
    if let Ok((t, boxes)) =
        truth.extract::<(PyReadonlyArray1<'_, i64>, PyReadonlyArray2<'_, f64>)>()
    {
        let t = contiguous(&t, "truth times")?;
        let rects: Vec<Rect> = rows(&boxes, 4, "truth boxes")?
            .chunks_exact(4)
            .map(|b| Rect {
                cx: b[0],
                cy: b[1],
                w: b[2],
                h: b[3],
            })
            .collect();
        if rects.len() != t.len() {
            return Err(value_error("the truth's times and boxes differ in length"));
        }
        return TruthTable::new(t, &rects, Path::new("<truth>")).map_err(value_error);
    }
    let path: PathBuf = truth.extract()?;
    TruthTable::read_csv(&path).map_err(|e| FormatError::new_err(chain(&e)))
}

/// Draws a recording with its track and truth into `output` (`.gif`, `.mp4`, `.mcap`, or a
/// directory of PNG frames) and returns the number of frames (packets, for an MCAP; no frame
/// in the span is a `ValueError`). `events`
/// is a path (any supported format; `sensor`, `format`, `topic` as `read` takes them) or four
/// contiguous columns `(x, y, t, p)` in time order (on `sensor`, default EVK4 HD). `track` is
/// `(t_us, boxes, confidence, statuses)`, `truth` a CSV path or `(t_us, boxes)`. Releases the
/// GIL while drawing.
#[pyfunction]
#[pyo3(signature = (output, events, *, track = None, truth = None, hz = 60.0, scale = None, surface_ms = None, start_s = 0.0, end_s = None, sensor = None, format = None, topic = None))]
#[allow(clippy::too_many_arguments)] // the keyword arguments of one Python function
pub(crate) fn render_video(
    py: Python<'_>,
    output: PathBuf,
    events: &Bound<'_, PyAny>,
    track: Option<TrackColumns<'_>>,
    truth: Option<&Bound<'_, PyAny>>,
    hz: f64,
    scale: Option<f32>,
    surface_ms: Option<f64>,
    start_s: f64,
    end_s: Option<f64>,
    sensor: Option<(u16, u16)>,
    format: Option<&str>,
    topic: Option<String>,
) -> PyResult<usize> {
    let track = track
        .as_ref()
        .map(estimates)
        .transpose()?
        .unwrap_or_default();
    let truth = truth.map(truth_table).transpose()?;
    let truth_at = |t: i64| truth.as_ref().and_then(|g| g.at(t)).map(BoundingBox::from);
    let options = VideoOptions {
        hz,
        style: surface_ms.map_or(FrameStyle::Events, |ms| FrameStyle::TimeSurface {
            tau_micros: ms * 1e3,
        }),
        scale,
        from_secs: start_s,
        to_secs: end_s,
    };
    let video = |sensor: SensorGeometry| {
        Video::create(
            &output,
            sensor,
            &options,
            &track,
            Some(&truth_at as TruthAt<'_>),
        )
        .map_err(|e| viz_error(&e))
    };
    let summary = if let Ok(columns) = events.cast::<PyTuple>() {
        let x: PyReadonlyArray1<'_, u16> = columns.get_item(0)?.extract()?;
        let y: PyReadonlyArray1<'_, u16> = columns.get_item(1)?.extract()?;
        let t: PyReadonlyArray1<'_, i64> = columns.get_item(2)?.extract()?;
        let p: PyReadonlyArray1<'_, u8> = columns.get_item(3)?.extract()?;
        let (xs, ys, ts, ps) = (
            contiguous(&x, "x")?,
            contiguous(&y, "y")?,
            contiguous(&t, "t")?,
            contiguous(&p, "p")?,
        );
        let sensor = parse_sensor(sensor.unwrap_or((
            SensorGeometry::EVK4_HD.width,
            SensorGeometry::EVK4_HD.height,
        )))?;
        let (t0, t1) = (
            ts.first().copied().unwrap_or(0),
            ts.last().copied().unwrap_or(-1),
        );
        let all = EventPacket::new(xs, ys, ts, ps, t0, t1 + 1).map_err(value_error)?;
        let mut video = video(sensor)?;
        py.detach(|| {
            for packet in all.packets_at_rate(hz, t0, t1 + 1) {
                if video.push(&packet)? == aeuav_viz::Progress::Done {
                    break;
                }
            }
            video.finish()
        })
    } else {
        let path: PathBuf = events.extract()?;
        let options = open_options(format, sensor, topic)?;
        let mut source = py
            .detach(|| aeuav_io::open(&path, &options))
            .map_err(|e| crate::error::format_error(&e))?;
        let sensor = source.info().geometry.unwrap_or(SensorGeometry::EVK4_HD);
        let mut video = video(sensor)?;
        let mut packets = Packetizer::new(source.as_mut(), PacketSpan::rate(hz))
            .map_err(|e| value_error(chain(&e)))?;
        py.detach(|| {
            video.push_all(&mut packets)?;
            video.finish()
        })
    }
    .map_err(|e| viz_error(&e))?;
    if summary.frames == 0 && summary.mcap.is_none() {
        return Err(value_error("no packets in the chosen span: nothing drawn"));
    }
    Ok(summary.frames)
}
