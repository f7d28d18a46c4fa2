//! `pyfsft.Tracker` and `pyfsft.Estimate`: packets borrowed from numpy, whole recordings through
//! the run loop every front end shares (`aeuav_eval::run`), the observer's IMU.

use aeuav_eval::run::{ImuInput, run_tracker};
use fsft_core::{BoundingBox, EventPacket, SensorGeometry};
use numpy::{PyArray1, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::prelude::*;
use pyo3::types::PyTuple;

use crate::config::PyTrackerConfig;
use crate::convert::{Plane, column, contiguous, event_columns, parse_sensor, with_polarity};
use crate::error::{config_error, value_error};

/// The tracker's output for one packet.
#[pyclass(module = "pyfsft", name = "Estimate", frozen, get_all)]
#[derive(Clone, Debug)]
pub(crate) struct PyEstimate {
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
pub(crate) struct PyTracker {
    inner: fsft_core::Tracker,
    /// Polarity converted to `uint8` when the caller's is another type (reused).
    polarity: Vec<u8>,
    /// Time spent inside `fsft_core::Tracker::process`, s (for the overhead bench).
    core_seconds: f64,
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
        x: &Bound<'_, PyAny>,
        y: &Bound<'_, PyAny>,
        t: &Bound<'_, PyAny>,
        p: &Bound<'_, PyAny>,
        start_us: Option<i64>,
        end_us: Option<i64>,
    ) -> PyResult<PyEstimate> {
        let (x, y, t) = (
            column::<u16>(x, "x")?,
            column::<u16>(y, "y")?,
            column::<i64>(t, "t")?,
        );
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
        let x = column::<u16>(&array(0, "x")?, "x")?;
        let y = column::<u16>(&array(1, "y")?, "y")?;
        let t = column::<i64>(&array(2, "t")?, "t")?;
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
            py.detach(|| track_all(tracker, xs, ys, ts, ps, hz, &samples))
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

/// The packets of `[t0, t_last]` at `hz` through `tracker` (the run loop of every front end),
/// the IMU samples fed ahead of each: rows of six values and statuses.
fn track_all(
    tracker: &mut fsft_core::Tracker,
    xs: &[u16],
    ys: &[u16],
    ts: &[i64],
    ps: &[u8],
    hz: f64,
    imu: &[fsft_core::ImuSample],
) -> PyResult<(Vec<f64>, Vec<&'static str>)> {
    let (Some(&t0), Some(&t1)) = (ts.first(), ts.last()) else {
        return Ok((Vec::new(), Vec::new()));
    };
    let all = EventPacket::new(xs, ys, ts, ps, t0, t1 + 1).map_err(value_error)?;
    let mut samples = ImuSlice {
        samples: imu,
        next: 0,
        offset_micros: tracker
            .imu_calibration()
            .map_or(0, |c| c.time_offset_micros),
    };
    let outcome = run_tracker::<_, PyErr>(
        &mut all.packets_at_rate(hz, t0, t1 + 1),
        std::slice::from_mut(tracker),
        Some(&mut samples),
        &mut (),
    )?;
    let estimates = &outcome.trackers[0].estimates;
    let mut rows = Vec::with_capacity(6 * estimates.len());
    for e in estimates {
        let b = e.bbox;
        rows.extend([
            e.timestamp_micros as f64,
            f64::from(b.cx),
            f64::from(b.cy),
            f64::from(b.w),
            f64::from(b.h),
            f64::from(e.confidence),
        ]);
    }
    Ok((rows, estimates.iter().map(|e| e.status.name()).collect()))
}

/// IMU samples handed over from Python: each one at or before a packet's end (on the events'
/// clock) goes in ahead of the packet; a refused sample is a `ValueError` naming it.
struct ImuSlice<'a> {
    samples: &'a [fsft_core::ImuSample],
    next: usize,
    offset_micros: i64,
}

impl ImuInput<PyErr> for ImuSlice<'_> {
    fn feed_until(
        &mut self,
        end_micros: i64,
        push: &mut dyn FnMut(&fsft_core::ImuSample) -> Result<(), fsft_core::ImuRejected>,
    ) -> PyResult<()> {
        while let Some(sample) = self
            .samples
            .get(self.next)
            .filter(|s| s.timestamp_micros.saturating_add(self.offset_micros) <= end_micros)
        {
            push(sample).map_err(|e| value_error(format!("IMU sample {}: {e}", self.next)))?;
            self.next += 1;
        }
        Ok(())
    }
}
