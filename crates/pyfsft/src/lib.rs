//! `pyfsft`: the Python binding of the FSFT tracker, the readers and the image operators.
//!
//! The compiled module is `pyfsft._pyfsft`; the Python package `pyfsft` (in `python/`) re-exports
//! it and adds the pure-Python conveniences (the `EVENTS_DTYPE` record layout, structured arrays).
//!
//! - `Tracker.process(x, y, t, p)` borrows the numpy arrays (contiguous `uint16`, `uint16`,
//!   `int64`, `uint8`) without copying; a polarity of another integer or bool type is converted
//!   into a buffer the tracker keeps.
//! - Errors are typed: `pyfsft.FormatError` (bad or unknown files), `pyfsft.ConfigError`
//!   (invalid configuration or box), both `pyfsft.PyfsftError`; wrong arrays are `ValueError`s.
//! - Long work (reading files, tracking a whole recording) releases the GIL.

#![forbid(unsafe_code)]
// unsafe lives only in aeuav-io (the EVT 3.0 AVX2 block loop)

// pyo3 extracts `#[pyfunction]` arguments (numpy views, paths) by value.
#![allow(clippy::needless_pass_by_value)]

mod annotate;
mod eval;
mod hdf5;
mod render;

use std::path::PathBuf;

use aeuav_io::{OpenOptions, PacketSpan, Packetizer};
use fsft_core::image::Image;
use fsft_core::{BoundingBox, EventPacket, SensorGeometry, TrackStatus, TrackerConfig};
use numpy::{
    PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2, PyUntypedArrayMethods,
};
use pyo3::create_exception;
use pyo3::exceptions::{PyException, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};

/// A numpy column as Python receives it.
type Column<'py, T> = Bound<'py, PyArray1<T>>;
/// The four columns `x, y, t, p` of some events.
type Columns<'py> = (
    Column<'py, u16>,
    Column<'py, u16>,
    Column<'py, i64>,
    Column<'py, u8>,
);
/// A numpy plane as Python receives it.
type Plane<'py, T> = Bound<'py, PyArray2<T>>;

create_exception!(
    _pyfsft,
    PyfsftError,
    PyException,
    "Base of every pyfsft error."
);
create_exception!(
    _pyfsft,
    FormatError,
    PyfsftError,
    "A file that cannot be read: unknown format, truncated or corrupt (the message says where)."
);
create_exception!(
    _pyfsft,
    ConfigError,
    PyfsftError,
    "An invalid tracker configuration or initial box (the message names the parameter)."
);

create_exception!(
    _pyfsft,
    AnnotationError,
    PyfsftError,
    "Keyframes that cannot be fitted, or a time outside the annotated span (the message says which)."
);

fn config_error(e: impl std::fmt::Display) -> PyErr {
    ConfigError::new_err(e.to_string())
}

fn format_error(e: &aeuav_io::Error) -> PyErr {
    FormatError::new_err(format!("{e:#}"))
}

fn value_error(e: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(e.to_string())
}

/// Every tracker parameter, with its unit and default (see `fsft_core::TrackerConfig`).
#[pyclass(module = "pyfsft", name = "TrackerConfig")]
#[derive(Clone, Debug, Default)]
struct PyTrackerConfig {
    inner: TrackerConfig,
}

#[pymethods]
impl PyTrackerConfig {
    /// The defaults, or the named ablation variant (`full`, `without-kalman`,
    /// `without-direction`, `without-correction`, `origin`).
    #[new]
    #[pyo3(signature = (variant = "full"))]
    fn new(variant: &str) -> PyResult<Self> {
        let v = fsft_core::Variant::ALL
            .into_iter()
            .find(|v| v.name() == variant)
            .ok_or_else(|| config_error(format!("unknown variant {variant:?}")))?;
        Ok(Self {
            inner: TrackerConfig::variant(v),
        })
    }

    /// From a nested dict (missing keys take their defaults; unknown keys are errors).
    #[staticmethod]
    fn from_dict(py: Python<'_>, values: &Bound<'_, PyDict>) -> PyResult<Self> {
        reject_non_finite(values, "")?;
        let json = py.import("json")?.call_method1("dumps", (values,))?;
        Self::from_json(&json.extract::<String>()?)
    }

    /// From JSON text.
    #[staticmethod]
    fn from_json(text: &str) -> PyResult<Self> {
        let inner: TrackerConfig = serde_json::from_str(text).map_err(config_error)?;
        inner.validate().map_err(config_error)?;
        Ok(Self { inner })
    }

    /// From TOML text (the CLI's `--config` format).
    #[staticmethod]
    fn from_toml(text: &str) -> PyResult<Self> {
        let inner: TrackerConfig = toml::from_str(text).map_err(config_error)?;
        inner.validate().map_err(config_error)?;
        Ok(Self { inner })
    }

    /// As a nested dict.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let text = serde_json::to_string(&self.inner).map_err(value_error)?;
        py.import("json")?.call_method1("loads", (text,))
    }

    /// As TOML text.
    fn to_toml(&self) -> PyResult<String> {
        toml::to_string(&self.inner).map_err(value_error)
    }

    fn __repr__(&self) -> String {
        format!("TrackerConfig({:?})", self.inner)
    }
}

/// A NaN or infinite value anywhere in a config dict is a `ConfigError` naming its key (JSON,
/// the route into the config, cannot carry it).
fn reject_non_finite(values: &Bound<'_, PyDict>, prefix: &str) -> PyResult<()> {
    for (key, value) in values.iter() {
        let name = format!("{prefix}{}", key.str()?);
        if let Ok(inner) = value.cast::<PyDict>() {
            reject_non_finite(inner, &format!("{name}."))?;
        } else if let Ok(v) = value.extract::<f64>()
            && !v.is_finite()
        {
            return Err(config_error(format!("{name} is {v}, not a finite number")));
        }
    }
    Ok(())
}

/// The tracker's output for one packet.
#[pyclass(module = "pyfsft", name = "Estimate", frozen, get_all)]
#[derive(Clone, Debug)]
struct PyEstimate {
    /// End of the packet's window, µs.
    t_us: i64,
    /// `(cx, cy, w, h)`, sensor pixels.
    r#box: (f32, f32, f32, f32),
    /// `(vx, vy)`, px/s.
    velocity: (f32, f32),
    /// Best spectral correlation of the packet, `[0, 1]`.
    confidence: f32,
    /// `initializing`, `tracking`, `coasting` or `lost`.
    status: &'static str,
}

#[pymethods]
impl PyEstimate {
    fn __repr__(&self) -> String {
        let (cx, cy, w, h) = self.r#box;
        format!(
            "Estimate(t_us={}, box=({cx:.2}, {cy:.2}, {w:.2}, {h:.2}), confidence={:.3}, status={:?})",
            self.t_us, self.confidence, self.status
        )
    }
}

impl From<fsft_core::Estimate> for PyEstimate {
    fn from(e: fsft_core::Estimate) -> Self {
        let b = e.bbox;
        Self {
            t_us: e.timestamp_micros,
            r#box: (b.cx, b.cy, b.w, b.h),
            velocity: (e.velocity_px_per_sec.x, e.velocity_px_per_sec.y),
            confidence: e.confidence,
            status: e.status.name(),
        }
    }
}

/// The FSFT tracker.
#[pyclass(module = "pyfsft", name = "Tracker")]
struct PyTracker {
    inner: fsft_core::Tracker,
    /// Polarity converted to `uint8` when the caller's is another type (reused).
    polarity: Vec<u8>,
    /// Time spent inside `fsft_core::Tracker::process`, s (for the overhead bench).
    core_seconds: f64,
}

/// Borrows a 1-D contiguous array, or says which argument is wrong and why.
fn contiguous<'a, T: numpy::Element>(
    array: &'a PyReadonlyArray1<'_, T>,
    name: &str,
) -> PyResult<&'a [T]> {
    array
        .as_slice()
        .map_err(|_| value_error(format!("{name} must be a contiguous 1-D array")))
}

/// Polarity that is not `uint8`, converted into `buffer` as `1[p > 0]` (0/1, ±1 and bool
/// conventions alike).
fn convert_polarity(p: &Bound<'_, PyAny>, buffer: &mut Vec<u8>, n: usize) -> PyResult<()> {
    let np = p.py().import("numpy")?;
    let converted = np.call_method1("asarray", (p,))?;
    let kind: String = converted.getattr("dtype")?.getattr("kind")?.extract()?;
    if !matches!(kind.as_str(), "b" | "i" | "u") {
        return Err(value_error(format!(
            "p must hold integers or bools (0/1, -1/+1), not dtype kind {kind:?}"
        )));
    }
    let on = converted
        .call_method1("__gt__", (0,))?
        .call_method1("astype", ("uint8",))?;
    let on = on
        .cast::<PyArray1<u8>>()
        .map_err(|_| value_error("p must be 1-D"))?;
    let ro = on.readonly();
    buffer.clear();
    buffer.extend_from_slice(contiguous(&ro, "p")?);
    if buffer.len() != n {
        return Err(value_error(format!(
            "p has {} values, x has {n}",
            buffer.len()
        )));
    }
    Ok(())
}

/// Calls `f` with the polarity as a `uint8` slice: borrowed when it is a contiguous `uint8`
/// array, else converted into `buffer`.
fn with_polarity<R>(
    p: &Bound<'_, PyAny>,
    buffer: &mut Vec<u8>,
    n: usize,
    f: impl FnOnce(&[u8]) -> PyResult<R>,
) -> PyResult<R> {
    if let Ok(a) = p.cast::<PyArray1<u8>>() {
        let ro = a.readonly();
        let slice = contiguous(&ro, "p")?;
        if slice.len() != n {
            return Err(value_error(format!(
                "p has {} values, x has {n}",
                slice.len()
            )));
        }
        return f(slice);
    }
    convert_polarity(p, buffer, n)?;
    f(buffer)
}

fn parse_sensor(sensor: (u16, u16)) -> PyResult<SensorGeometry> {
    SensorGeometry::new(sensor.0, sensor.1).map_err(config_error)
}

#[pymethods]
impl PyTracker {
    /// A tracker for `sensor = (width, height)` starting at `init_box = (cx, cy, w, h)`.
    #[new]
    #[pyo3(signature = (config = None, *, sensor = (1280, 720), init_box))]
    fn new(
        config: Option<PyRef<'_, PyTrackerConfig>>,
        sensor: (u16, u16),
        init_box: (f32, f32, f32, f32),
    ) -> PyResult<Self> {
        let (cx, cy, w, h) = init_box;
        let inner = fsft_core::Tracker::new(
            config.map(|c| c.inner.clone()).unwrap_or_default(),
            parse_sensor(sensor)?,
            BoundingBox { cx, cy, w, h },
        )
        .map_err(config_error)?;
        Ok(Self {
            inner,
            polarity: Vec::new(),
            core_seconds: 0.0,
        })
    }

    /// Processes one packet of events (`x`, `y` `uint16`, `t` `int64` µs, `p` integers or
    /// bools), borrowed without copying. The packet's window is `[start_us, end_us)`, by default
    /// from the first event to one past the last (an empty packet needs both).
    #[pyo3(signature = (x, y, t, p, *, start_us = None, end_us = None))]
    fn process(
        &mut self,
        x: PyReadonlyArray1<'_, u16>,
        y: PyReadonlyArray1<'_, u16>,
        t: PyReadonlyArray1<'_, i64>,
        p: &Bound<'_, PyAny>,
        start_us: Option<i64>,
        end_us: Option<i64>,
    ) -> PyResult<PyEstimate> {
        let (xs, ys, ts) = (
            contiguous(&x, "x")?,
            contiguous(&y, "y")?,
            contiguous(&t, "t")?,
        );
        if ys.len() != xs.len() || ts.len() != xs.len() {
            return Err(value_error(format!(
                "x, y and t differ in length ({}, {}, {})",
                xs.len(),
                ys.len(),
                ts.len()
            )));
        }
        let start = start_us
            .or_else(|| ts.first().copied())
            .ok_or_else(|| value_error("an empty packet needs start_us and end_us"))?;
        let end = end_us
            .or_else(|| ts.last().map(|&t| t + 1))
            .ok_or_else(|| value_error("an empty packet needs start_us and end_us"))?;
        let (tracker, core) = (&mut self.inner, &mut self.core_seconds);
        with_polarity(p, &mut self.polarity, xs.len(), |ps| {
            let packet = EventPacket::new(xs, ys, ts, ps, start, end).map_err(value_error)?;
            let clock = std::time::Instant::now();
            let estimate = tracker.process(&packet);
            *core += clock.elapsed().as_secs_f64();
            Ok(estimate.into())
        })
    }

    /// Tracks a whole recording cut into packets at `hz`: `track(x, y, t, p)` on four columns
    /// (borrowed), or `track(events)` on one structured array in any layout `pyfsft.columns`
    /// reads (copied once into columns). Returns an `(n, 6)` float64 array of `t_us, cx, cy, w,
    /// h, confidence` and the list of statuses. `imu = (t, gyro)` (as `push_imu` takes them,
    /// after `set_imu`) feeds the samples ahead of each packet. Releases the GIL while tracking.
    #[pyo3(signature = (*events, hz = 120.0, imu = None))]
    fn track<'py>(
        &mut self,
        py: Python<'py>,
        events: &Bound<'py, PyTuple>,
        hz: f64,
        imu: Option<(PyReadonlyArray1<'py, i64>, PyReadonlyArray2<'py, f32>)>,
    ) -> PyResult<(Plane<'py, f64>, Vec<&'static str>)> {
        if !(hz.is_finite() && hz > 0.0) {
            return Err(value_error(format!("hz must be positive, not {hz}")));
        }
        let columns = event_columns(py, events, "track", "x, y, t, p")?;
        let array = |k: usize, name: &str| -> PyResult<Bound<'py, PyAny>> {
            columns
                .get_item(k)
                .map_err(|_| value_error(format!("missing {name}")))
        };
        let x: PyReadonlyArray1<'py, u16> = array(0, "x")?.extract()?;
        let y: PyReadonlyArray1<'py, u16> = array(1, "y")?.extract()?;
        let t: PyReadonlyArray1<'py, i64> = array(2, "t")?.extract()?;
        let p = array(3, "p")?;
        let (xs, ys, ts) = (
            contiguous(&x, "x")?,
            contiguous(&y, "y")?,
            contiguous(&t, "t")?,
        );
        if ys.len() != xs.len() || ts.len() != xs.len() {
            return Err(value_error("x, y and t differ in length"));
        }
        let samples: Vec<fsft_core::ImuSample> = match &imu {
            Some((t, gyro)) => {
                if self.inner.imu_calibration().is_none() {
                    return Err(value_error("track(imu=...) needs set_imu() first"));
                }
                imu_samples(t, gyro)?
            }
            None => Vec::new(),
        };
        let tracker = &mut self.inner;
        let (rows, statuses) = with_polarity(&p, &mut self.polarity, xs.len(), |ps| {
            let (rows, statuses) = py.detach(|| track_all(tracker, xs, ys, ts, ps, hz, &samples));
            Ok((rows?, statuses))
        })?;
        let n = rows.len() / 6;
        let array = PyArray1::from_vec(py, rows).reshape([n, 6])?;
        Ok((array, statuses))
    }

    /// Seconds spent inside the Rust tracker's `process` by this object's `process` calls: the
    /// rest of a call's wall time is the Python-side overhead.
    #[getter]
    fn core_seconds(&self) -> f64 {
        self.core_seconds
    }

    /// Starts again at `init_box`, reusing every buffer.
    fn reset(&mut self, init_box: (f32, f32, f32, f32)) -> PyResult<()> {
        let (cx, cy, w, h) = init_box;
        self.inner
            .reset(BoundingBox { cx, cy, w, h })
            .map_err(config_error)
    }

    /// The configuration.
    #[getter]
    fn config(&self) -> PyTrackerConfig {
        PyTrackerConfig {
            inner: self.inner.config().clone(),
        }
    }

    /// Gives the tracker the observer's IMU: the focal length in px (default the EVK4 HD behind
    /// a 12 mm lens, ≈2469), the camera-from-IMU rotation's rows (default a FLU body frame:
    /// x forward along the optical axis, y left, z up) and the IMU clock minus the camera
    /// clock, µs. Forgets the samples pushed before.
    #[pyo3(signature = (*, focal_px = None, camera_from_imu = None, time_offset_us = 0))]
    fn set_imu(
        &mut self,
        focal_px: Option<f64>,
        camera_from_imu: Option<[[f32; 3]; 3]>,
        time_offset_us: i64,
    ) -> PyResult<()> {
        let calibration = imu_calibration(
            self.inner.sensor(),
            focal_px,
            camera_from_imu,
            time_offset_us,
        )?;
        self.inner.set_imu_calibration(calibration);
        Ok(())
    }

    /// Pushes IMU samples: `t` (`int64` µs, IMU clock, increasing) and `gyro` (`(n, 3)`
    /// `float32` rad/s in the IMU's axes). Push the samples up to a packet's end before
    /// `process` takes it; the tracker keeps the latest 256. Raises `ValueError` at the first
    /// sample it refuses (before `set_imu`, a NaN, a time that does not move forward), after
    /// taking the ones before it.
    fn push_imu(
        &mut self,
        t: PyReadonlyArray1<'_, i64>,
        gyro: PyReadonlyArray2<'_, f32>,
    ) -> PyResult<()> {
        for (i, sample) in imu_samples(&t, &gyro)?.iter().enumerate() {
            self.inner
                .push_imu(sample)
                .map_err(|e| value_error(format!("IMU sample {i}: {e}")))?;
        }
        Ok(())
    }
}

/// The calibration `set_imu` and `track(imu=...)` give the tracker.
fn imu_calibration(
    sensor: SensorGeometry,
    focal_px: Option<f64>,
    camera_from_imu: Option<[[f32; 3]; 3]>,
    time_offset_us: i64,
) -> PyResult<fsft_core::ImuCalibration> {
    let focal_px = focal_px.unwrap_or(fsft_core::CameraIntrinsics::EVK4_HD_12MM.focal_px);
    if !(focal_px.is_finite() && focal_px > 0.0) {
        return Err(value_error(format!(
            "focal_px must be a positive number of pixels, not {focal_px}"
        )));
    }
    let camera_from_imu = match camera_from_imu {
        Some(rows) => fsft_core::CameraFromImu::from_rows(rows).map_err(value_error)?,
        None => fsft_core::CameraFromImu::FLU_BODY,
    };
    Ok(fsft_core::ImuCalibration {
        camera: fsft_core::CameraIntrinsics::centred(sensor, focal_px),
        camera_from_imu,
        time_offset_micros: time_offset_us
            .checked_neg()
            .ok_or_else(|| value_error(format!("time_offset_us {time_offset_us}")))?,
    })
}

/// The samples of `t` and `gyro` (checked: one row of three per time).
fn imu_samples(
    t: &PyReadonlyArray1<'_, i64>,
    gyro: &PyReadonlyArray2<'_, f32>,
) -> PyResult<Vec<fsft_core::ImuSample>> {
    let ts = contiguous(t, "t")?;
    let g = gyro.as_array();
    if g.ncols() != 3 || g.nrows() != ts.len() {
        return Err(value_error(format!(
            "gyro must be ({}, 3) for {} times, not {:?}",
            ts.len(),
            ts.len(),
            g.shape()
        )));
    }
    Ok(ts
        .iter()
        .zip(g.rows())
        .map(|(&timestamp_micros, row)| fsft_core::ImuSample {
            timestamp_micros,
            gyro_rad_per_sec: [row[0], row[1], row[2]],
            accel_m_per_sec2: [f32::NAN; 3],
        })
        .collect())
}

/// The packets of `[t0, t_last]` at `hz` through `tracker`: rows of six values and statuses.
fn track_all(
    tracker: &mut fsft_core::Tracker,
    xs: &[u16],
    ys: &[u16],
    ts: &[i64],
    ps: &[u8],
    hz: f64,
    imu: &[fsft_core::ImuSample],
) -> (PyResult<Vec<f64>>, Vec<&'static str>) {
    let (Some(&t0), Some(&t1)) = (ts.first(), ts.last()) else {
        return (Ok(Vec::new()), Vec::new());
    };
    let all = match EventPacket::new(xs, ys, ts, ps, t0, t1 + 1) {
        Ok(p) => p,
        Err(e) => return (Err(value_error(e)), Vec::new()),
    };
    let mut rows = Vec::new();
    let mut statuses = Vec::new();
    let offset = tracker
        .imu_calibration()
        .map_or(0, |c| c.time_offset_micros);
    let mut next_imu = 0;
    for packet in all.packets_at_rate(hz, t0, t1 + 1) {
        while let Some(sample) = imu
            .get(next_imu)
            .filter(|s| s.timestamp_micros.saturating_add(offset) <= packet.end_micros())
        {
            if let Err(e) = tracker.push_imu(sample) {
                return (
                    Err(value_error(format!("IMU sample {next_imu}: {e}"))),
                    statuses,
                );
            }
            next_imu += 1;
        }
        let e = tracker.process(&packet);
        let b = e.bbox;
        rows.extend([
            e.timestamp_micros as f64,
            f64::from(b.cx),
            f64::from(b.cy),
            f64::from(b.w),
            f64::from(b.h),
            f64::from(e.confidence),
        ]);
        statuses.push(e.status.name());
    }
    (Ok(rows), statuses)
}

/// Every event of `path` (any supported format) as four arrays `(x, y, t, p)` (`uint16`,
/// `uint16`, `int64` µs, `uint8`) and the sensor `(width, height)` when the file states it.
/// Releases the GIL while reading.
#[pyfunction]
#[pyo3(signature = (path, *, format = None, geometry = None, topic = None))]
fn read_columns<'py>(
    py: Python<'py>,
    path: PathBuf,
    format: Option<&str>,
    geometry: Option<(u16, u16)>,
    topic: Option<String>,
) -> PyResult<(Columns<'py>, Option<(u16, u16)>)> {
    let options = open_options(format, geometry, topic)?;
    let (events, sensor) = py
        .detach(|| -> Result<_, aeuav_io::Error> {
            let mut source = aeuav_io::open(&path, &options)?;
            let sensor = source.info().geometry;
            let mut all = fsft_core::EventBuffer::with_capacity(expected_events(source.info()));
            let mut triggers = Vec::new();
            while source.read_chunk(&mut all, &mut triggers)? {
                triggers.clear();
            }
            Ok((all, sensor))
        })
        .map_err(|e| format_error(&e))?;
    Ok((
        (
            PyArray1::from_vec(py, events.x),
            PyArray1::from_vec(py, events.y),
            PyArray1::from_vec(py, events.timestamp_micros),
            PyArray1::from_vec(py, events.polarity),
        ),
        sensor.map(|s| (s.width, s.height)),
    ))
}

/// Room for every event of a whole-file read, from the file size: growing the columns
/// chunk by chunk copies them over and over (a DAT file reads 3× faster reserved). DAT holds 8
/// bytes per event and EVT 2.0 4; EVT 3.0, MCAP and the rest reserve for 2 (dense vector
/// words); untouched capacity costs address space, not memory.
fn expected_events(info: &aeuav_io::StreamInfo) -> usize {
    let per_event = match info.format {
        aeuav_io::Format::Dat => 8,
        aeuav_io::Format::Evt2 => 4,
        _ => 2,
    };
    let events = info.total_bytes.unwrap_or(0) / per_event;
    usize::try_from(events.min(1 << 28)).unwrap_or(0)
}

fn open_options(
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

/// Packets of a file, read as they are needed (constant memory): yields `((x, y, t, p),
/// start_us, end_us)` per packet.
#[pyclass(module = "pyfsft", name = "PacketReader", unsendable)]
struct PyPacketReader {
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

fn plane_f32(array: &PyReadonlyArray2<'_, f32>, name: &str) -> PyResult<Image<f32>> {
    let (h, w) = (array.shape()[0], array.shape()[1]);
    let values = array
        .as_slice()
        .map_err(|_| value_error(format!("{name} must be a C-contiguous 2-D array")))?;
    let mut image = Image::new(w, h);
    image.as_mut_slice().copy_from_slice(values);
    Ok(image)
}

fn to_numpy<'py, T: numpy::Element + Copy>(
    py: Python<'py>,
    image: &Image<T>,
) -> PyResult<Plane<'py, T>> {
    PyArray1::from_slice(py, image.as_slice()).reshape([image.height(), image.width()])
}

/// Scharr derivatives `(dx, dy)` of a float32 image (OpenCV `cv2.Scharr`, reflect-101 border).
#[pyfunction]
fn scharr<'py>(
    py: Python<'py>,
    image: PyReadonlyArray2<'py, f32>,
) -> PyResult<(Plane<'py, f32>, Plane<'py, f32>)> {
    let input = plane_f32(&image, "image")?;
    let (mut dx, mut dy) = (
        Image::new(input.width(), input.height()),
        Image::new(input.width(), input.height()),
    );
    fsft_core::imgproc::scharr(&input, &mut dx, &mut dy);
    Ok((to_numpy(py, &dx)?, to_numpy(py, &dy)?))
}

/// Canny edges (255/0) of a float32 image on Scharr derivatives, thresholds on the L2
/// magnitude.
#[pyfunction]
fn canny<'py>(
    py: Python<'py>,
    image: PyReadonlyArray2<'py, f32>,
    low: f32,
    high: f32,
) -> PyResult<Plane<'py, u8>> {
    if !(low.is_finite() && high.is_finite() && low <= high) {
        return Err(value_error(format!(
            "thresholds must be finite with low <= high ({low}, {high})"
        )));
    }
    let input = plane_f32(&image, "image")?;
    let mut edges = Image::new(input.width(), input.height());
    let mut scratch = fsft_core::imgproc::CannyScratch::new(input.width(), input.height());
    fsft_core::imgproc::canny(&input, low, high, &mut edges, &mut scratch);
    to_numpy(py, &edges)
}

/// The Zhang–Suen skeleton (255/0) of a binary uint8 image (non-zero is foreground).
#[pyfunction]
fn skeletonize<'py>(py: Python<'py>, mask: PyReadonlyArray2<'py, u8>) -> PyResult<Plane<'py, u8>> {
    let (h, w) = (mask.shape()[0], mask.shape()[1]);
    let values = mask
        .as_slice()
        .map_err(|_| value_error("mask must be a C-contiguous 2-D array"))?;
    let mut input = Image::new(w, h);
    input.as_mut_slice().copy_from_slice(values);
    let mut out = Image::new(w, h);
    let mut scratch = fsft_core::imgproc::SkeletonScratch::new(w * h);
    fsft_core::imgproc::skeletonize(&input, &mut out, &mut scratch);
    to_numpy(py, &out)
}

/// Statuses the tracker reports, in order.
const STATUSES: [TrackStatus; 4] = [
    TrackStatus::Initializing,
    TrackStatus::Tracking,
    TrackStatus::Coasting,
    TrackStatus::Lost,
];

/// The columns a `*events` argument holds: the columns themselves (as many as `names` lists), or
/// the columns `pyfsft.columns` makes of one structured array (`x, y, t, p`; callers taking
/// fewer use the first ones).
fn event_columns<'py>(
    py: Python<'py>,
    events: &Bound<'py, PyTuple>,
    method: &str,
    names: &str,
) -> PyResult<Bound<'py, PyTuple>> {
    let wanted = names.split(',').count();
    match events.len() {
        1 => py
            .import("pyfsft")?
            .call_method1("columns", (events.get_item(0)?,))?
            .cast_into::<PyTuple>()
            .map_err(Into::into),
        n if n == wanted => Ok(events.clone()),
        n => Err(value_error(format!(
            "{method} takes {names} or one structured array, not {n} arguments"
        ))),
    }
}

/// The compiled module `pyfsft._pyfsft`.
#[pymodule]
fn _pyfsft(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    let evk4 = SensorGeometry::EVK4_HD;
    m.add("EVK4_HD", (evk4.width, evk4.height))?;
    m.add(
        "STATUSES",
        STATUSES.iter().map(|s| s.name()).collect::<Vec<_>>(),
    )?;
    m.add("PyfsftError", py.get_type::<PyfsftError>())?;
    m.add("FormatError", py.get_type::<FormatError>())?;
    m.add("ConfigError", py.get_type::<ConfigError>())?;
    m.add("AnnotationError", py.get_type::<AnnotationError>())?;
    m.add_class::<annotate::PyAnnotation>()?;
    m.add_function(wrap_pyfunction!(annotate::annotate_fit, m)?)?;
    m.add_function(wrap_pyfunction!(annotate::annotate_linear, m)?)?;
    m.add_function(wrap_pyfunction!(annotate::read_keyframes, m)?)?;
    m.add_class::<eval::PyScores>()?;
    m.add_function(wrap_pyfunction!(eval::eval_scores, m)?)?;
    m.add_function(wrap_pyfunction!(eval::eval_write_report, m)?)?;
    m.add_function(wrap_pyfunction!(render::render_video, m)?)?;
    m.add_class::<PyTrackerConfig>()?;
    m.add_class::<PyEstimate>()?;
    m.add_class::<PyTracker>()?;
    m.add_class::<PyPacketReader>()?;
    m.add_function(wrap_pyfunction!(read_columns, m)?)?;
    m.add_function(wrap_pyfunction!(hdf5::read_hdf5, m)?)?;
    m.add_function(wrap_pyfunction!(hdf5::write_hdf5, m)?)?;
    m.add_function(wrap_pyfunction!(scharr, m)?)?;
    m.add_function(wrap_pyfunction!(canny, m)?)?;
    m.add_function(wrap_pyfunction!(skeletonize, m)?)?;
    Ok(())
}
