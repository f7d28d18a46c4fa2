//! The annotator's binding: `annotate_fit` / `annotate_linear` give an `Annotation` (the B-spline
//! trajectory or the piecewise-constant baseline), evaluable at numpy arrays of times, and the
//! per-event labels. The pure-Python `pyfsft.annotate` wraps these.

use std::path::PathBuf;

use aeuav_annotate::keyframes::{read_aeuav_txt, read_csv_file};
use aeuav_annotate::{
    AeuavLayout, AnnotateError, BoxConvention, Extrapolation, FitOptions, Keyframe, Knots,
    Labeller, PiecewiseConstant, SplineTrajectory, Trajectory,
};
use numpy::{
    PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2, PyUntypedArrayMethods,
};
use pyo3::prelude::*;
use pyo3::types::PyTuple;

use crate::error::{AnnotationError, FormatError, value_error};

/// An `(n, 4)` array of `cx, cy, w, h` rows.
type Boxes<'py> = Bound<'py, PyArray2<f64>>;
/// A 1-D numpy array.
type Array<'py, T> = Bound<'py, PyArray1<T>>;

fn annotation_error(e: &AnnotateError) -> PyErr {
    match e {
        AnnotateError::Io { source, .. } => {
            crate::error::io_error(format!("{e}: {source}"), source)
        }
        AnnotateError::Parse { .. } => FormatError::new_err(e.to_string()),
        _ => AnnotationError::new_err(e.to_string()),
    }
}

enum Inner {
    Spline(SplineTrajectory),
    Linear(PiecewiseConstant),
}

/// A continuous box trajectory: `(cx, cy, w, h)` at any time of the sensor clock, µs.
#[pyclass(module = "pyfsft", name = "Annotation", frozen)]
pub(crate) struct PyAnnotation {
    inner: Inner,
    keyframes: usize,
}

impl PyAnnotation {
    pub(crate) fn trajectory(&self) -> &dyn Trajectory {
        match &self.inner {
            Inner::Spline(s) => s,
            Inner::Linear(l) => l,
        }
    }
}

fn times<'a>(t: &'a PyReadonlyArray1<'_, i64>) -> PyResult<&'a [i64]> {
    t.as_slice()
        .map_err(|_| value_error("times must be a contiguous int64 array of µs"))
}

/// Any integer array or integer as contiguous int64 µs, and whether it was one number.
fn int64_times<'py>(
    py: Python<'py>,
    t_us: &Bound<'py, PyAny>,
) -> PyResult<(PyReadonlyArray1<'py, i64>, bool)> {
    let numpy = py.import("numpy")?;
    let array = numpy.call_method1("asarray", (t_us,))?;
    let kind: String = array.getattr("dtype")?.getattr("kind")?.extract()?;
    if kind != "i" && kind != "u" {
        return Err(value_error(format!(
            "times must be integers (µs), not dtype kind {kind:?}"
        )));
    }
    let scalar = array.getattr("ndim")?.extract::<usize>()? == 0;
    let flat = numpy
        .call_method1("ascontiguousarray", (array, "int64"))?
        .call_method1("reshape", (-1,))?;
    Ok((flat.extract()?, scalar))
}

/// Rows as an `(n, 4)` array, or the one row as `(4,)`.
fn shaped<'py>(py: Python<'py>, rows: &[[f64; 4]], scalar: bool) -> PyResult<Bound<'py, PyAny>> {
    let array = boxes(py, rows)?.into_any();
    if scalar {
        array.call_method1("reshape", (4,))
    } else {
        Ok(array)
    }
}

fn boxes<'py>(py: Python<'py>, rows: &[[f64; 4]]) -> PyResult<Bound<'py, PyArray2<f64>>> {
    PyArray1::from_iter(py, rows.iter().flatten().copied()).reshape([rows.len(), 4])
}

#[pymethods]
impl PyAnnotation {
    /// `(cx, cy, w, h)` at each time (µs, any integer array or one integer), an `(n, 4)`
    /// float64 array (`(4,)` for one time); a time outside the keyframe span raises
    /// `AnnotationError` unless the annotation clamps.
    fn __call__<'py>(
        &self,
        py: Python<'py>,
        t_us: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let (t, scalar) = int64_times(py, t_us)?;
        let trajectory = self.trajectory();
        let rows = times(&t)?
            .iter()
            .map(|&t| trajectory.values_at(t).map_err(|e| annotation_error(&e)))
            .collect::<PyResult<Vec<_>>>()?;
        shaped(py, &rows, scalar)
    }

    /// The `order`-th time derivative (1: px/s, 2: px/s²) of `(cx, cy, w, h)` at each time; the
    /// B-spline only.
    #[pyo3(signature = (t_us, order = 1))]
    fn derivative<'py>(
        &self,
        py: Python<'py>,
        t_us: &Bound<'py, PyAny>,
        order: usize,
    ) -> PyResult<Bound<'py, PyAny>> {
        let Inner::Spline(spline) = &self.inner else {
            return Err(AnnotationError::new_err(
                "the piecewise-constant baseline has no derivatives",
            ));
        };
        if !(1..=2).contains(&order) {
            return Err(value_error(format!("order {order}: 1 or 2")));
        }
        let (t, scalar) = int64_times(py, t_us)?;
        let rows = times(&t)?
            .iter()
            .map(|&t| {
                spline
                    .derivatives_at(t)
                    .map(|d| {
                        if order == 1 {
                            d.velocity
                        } else {
                            d.acceleration
                        }
                    })
                    .map_err(|e| annotation_error(&e))
            })
            .collect::<PyResult<Vec<_>>>()?;
        shaped(py, &rows, scalar)
    }

    /// Per-event labels (uint8, 1 inside the box at the event's time): `labels(x, y, t)` on
    /// contiguous columns (uint16, uint16, int64 µs; borrowed), or `labels(events)` on one
    /// structured array in any layout `pyfsft.columns` reads. Parallel, the GIL released.
    #[pyo3(signature = (*events))]
    fn labels<'py>(
        &self,
        py: Python<'py>,
        events: &Bound<'py, PyTuple>,
    ) -> PyResult<Bound<'py, PyArray1<u8>>> {
        let columns = crate::convert::event_columns(py, events, "labels", "x, y, t")?;
        let x: PyReadonlyArray1<'py, u16> = columns.get_item(0)?.extract()?;
        let y: PyReadonlyArray1<'py, u16> = columns.get_item(1)?.extract()?;
        let t: PyReadonlyArray1<'py, i64> = columns.get_item(2)?.extract()?;
        let contiguous = |name: &str| value_error(format!("{name} must be a contiguous array"));
        let xs = x.as_slice().map_err(|_| contiguous("x"))?;
        let ys = y.as_slice().map_err(|_| contiguous("y"))?;
        let ts = t.as_slice().map_err(|_| contiguous("t"))?;
        if xs.len() != ys.len() || ys.len() != ts.len() {
            return Err(value_error(format!(
                "columns differ in length: x {}, y {}, t {}",
                xs.len(),
                ys.len(),
                ts.len()
            )));
        }
        let trajectory = self.trajectory();
        let labels = py.detach(|| {
            let mut labels = vec![0u8; xs.len()];
            Labeller::new(trajectory).label(xs, ys, ts, &mut labels);
            labels
        });
        Ok(PyArray1::from_vec(py, labels))
    }

    /// Frame-level ground truth at `hz`: `(t_us int64 array, (n, 4) boxes)` at
    /// `start + floor(k * 1e6 / hz)` over the keyframe span.
    fn frames<'py>(&self, py: Python<'py>, hz: f64) -> PyResult<(Array<'py, i64>, Boxes<'py>)> {
        let rows = aeuav_annotate::frames::frames(self.trajectory(), hz)
            .map_err(|e| annotation_error(&e))?;
        let t: Vec<i64> = rows.iter().map(|r| r.0).collect();
        let values: Vec<[f64; 4]> = rows.iter().map(|r| r.1).collect();
        Ok((PyArray1::from_vec(py, t), boxes(py, &values)?))
    }

    /// First and last keyframe time, µs.
    #[getter]
    fn span_us(&self) -> (i64, i64) {
        self.trajectory().span_micros()
    }

    /// `bspline` or `linear`.
    #[getter]
    fn method(&self) -> &'static str {
        match self.inner {
            Inner::Spline(_) => "bspline",
            Inner::Linear(_) => "linear",
        }
    }

    /// Control points `(m, 4)` of the B-spline (`cx, cy, w, h` each).
    #[getter]
    fn control_points<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyArray2<f64>>>> {
        match &self.inner {
            Inner::Spline(s) => Ok(Some(boxes(py, s.control_points())?)),
            Inner::Linear(_) => Ok(None),
        }
    }

    /// Breakpoints of the B-spline, seconds from the first keyframe.
    #[getter]
    fn breakpoints_s<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<f64>>> {
        match &self.inner {
            Inner::Spline(s) => Some(PyArray1::from_slice(py, s.basis().breakpoints())),
            Inner::Linear(_) => None,
        }
    }

    fn __repr__(&self) -> String {
        let (a, b) = self.span_us();
        format!(
            "Annotation(method={:?}, keyframes={}, span_us=({a}, {b}))",
            self.method(),
            self.keyframes
        )
    }
}

/// Keyframes from an `(n, 5)` array `t_us, cx, cy, w, h` and optional weights.
fn keyframes(
    rows: &PyReadonlyArray2<'_, f64>,
    weights: Option<&PyReadonlyArray1<'_, f64>>,
) -> PyResult<Vec<Keyframe>> {
    let shape = rows.shape();
    if shape.len() != 2 || shape[1] != 5 {
        return Err(value_error(format!(
            "keyframes must be an (n, 5) array of t_us, cx, cy, w, h, not {shape:?}"
        )));
    }
    let view = rows.as_array();
    let weights = weights.map(|w| w.as_array());
    if let Some(w) = &weights
        && w.len() != shape[0]
    {
        return Err(value_error(format!(
            "{} weights for {} keyframes",
            w.len(),
            shape[0]
        )));
    }
    (0..shape[0])
        .map(|i| {
            let t = view[[i, 0]];
            if !(t.is_finite() && t.abs() < 9e18) {
                return Err(AnnotationError::new_err(format!(
                    "keyframe {i}: t_us is {t}"
                )));
            }
            let mut k = Keyframe::new(t.round() as i64, std::array::from_fn(|c| view[[i, c + 1]]));
            if let Some(w) = &weights {
                k.weight = w[i];
            }
            Ok(k)
        })
        .collect()
}

fn extrapolation(clamp: bool) -> Extrapolation {
    if clamp {
        Extrapolation::Clamp
    } else {
        Extrapolation::Refuse
    }
}

/// The regularised cubic B-spline fit (λ in s³, time in seconds).
#[pyfunction]
#[pyo3(signature = (keyframes_array, weights = None, lam = 0.001, knots = "keyframes", knot_spacing_s = None, clamp = false))]
pub(crate) fn annotate_fit(
    py: Python<'_>,
    keyframes_array: PyReadonlyArray2<'_, f64>,
    weights: Option<PyReadonlyArray1<'_, f64>>,
    lam: f64,
    knots: &str,
    knot_spacing_s: Option<f64>,
    clamp: bool,
) -> PyResult<PyAnnotation> {
    let rows = keyframes(&keyframes_array, weights.as_ref())?;
    let knots = match (knots, knot_spacing_s) {
        ("keyframes", None) => Knots::AtKeyframes,
        ("not-a-knot", None) => Knots::NotAKnot,
        ("spacing", Some(seconds)) => Knots::Spacing { seconds },
        (other, spacing) => {
            return Err(value_error(format!(
                "knots={other:?}, knot_spacing_s={spacing:?}: use \"keyframes\", \"not-a-knot\", or \"spacing\" with knot_spacing_s"
            )));
        }
    };
    let options = FitOptions {
        lambda: lam,
        knots,
        extrapolation: extrapolation(clamp),
    };
    let spline = py
        .detach(|| aeuav_annotate::fit(&rows, &options))
        .map_err(|e| annotation_error(&e))?;
    Ok(PyAnnotation {
        inner: Inner::Spline(spline),
        keyframes: rows.len(),
    })
}

/// EV-UAV's piecewise-constant "linear temporal extension" of the keyframes.
#[pyfunction]
#[pyo3(signature = (keyframes_array, clamp = false))]
pub(crate) fn annotate_linear(
    keyframes_array: PyReadonlyArray2<'_, f64>,
    clamp: bool,
) -> PyResult<PyAnnotation> {
    let rows = keyframes(&keyframes_array, None)?;
    let baseline = PiecewiseConstant::new(&rows)
        .map_err(|e| annotation_error(&e))?
        .with_extrapolation(extrapolation(clamp));
    Ok(PyAnnotation {
        inner: Inner::Linear(baseline),
        keyframes: rows.len(),
    })
}

/// Reads a keyframe file: `(n, 5)` `t_us, cx, cy, w, h` and the `(n,)` weights.
#[pyfunction]
#[pyo3(signature = (path, layout = "csv", corner = false, columns = "frame,x,y,w,h", fps = 15.0, origin_us = 0))]
pub(crate) fn read_keyframes<'py>(
    py: Python<'py>,
    path: PathBuf,
    layout: &str,
    corner: bool,
    columns: &str,
    fps: f64,
    origin_us: i64,
) -> PyResult<(Boxes<'py>, Array<'py, f64>)> {
    let rows = match layout {
        "csv" => {
            let convention = if corner {
                BoxConvention::Corner
            } else {
                BoxConvention::Center
            };
            read_csv_file(&path, convention).map_err(|e| annotation_error(&e))?
        }
        "aeuav" => {
            let layout = AeuavLayout {
                fps,
                columns: AeuavLayout::parse_columns(columns).map_err(value_error)?,
                origin_micros: origin_us,
            };
            let file = std::fs::File::open(&path).map_err(|e| {
                crate::error::io_error(format!("opening {}: {e}", path.display()), &e)
            })?;
            read_aeuav_txt(std::io::BufReader::new(file), &path, &layout)
                .map_err(|e| annotation_error(&e))?
        }
        other => {
            return Err(value_error(format!(
                "layout {other:?}: \"csv\" or \"aeuav\""
            )));
        }
    };
    let table: Vec<f64> = rows
        .iter()
        .flat_map(|k| {
            let [cx, cy, w, h] = k.values();
            [k.timestamp_micros as f64, cx, cy, w, h]
        })
        .collect();
    let weights: Vec<f64> = rows.iter().map(|k| k.weight).collect();
    Ok((
        PyArray1::from_vec(py, table).reshape([rows.len(), 5])?,
        PyArray1::from_vec(py, weights),
    ))
}
