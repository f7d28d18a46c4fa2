//! The evaluator's binding: `eval_scores` scores one sequence (frame-indexed or timestamped
//! boxes against frame-indexed or timed truth, or an `Annotation`), `eval_write_report` writes
//! the reports of several trackers. The pure-Python `pyfsft.eval` wraps these.

use std::collections::HashMap;
use std::path::PathBuf;

use aeuav_eval::suite::inferred_hz;
use aeuav_eval::{
    Compat, Matching, Prediction, Predictions, Protocol, Rect, Report, SequenceResult,
    SequenceScores, Speed, TrackerResult, TrajectoryTruth, Truth, TruthTable, frame_grid,
    score_sequence,
};
use numpy::{PyArray1, PyReadonlyArray1, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::annotate::PyAnnotation;
use crate::error::value_error;

/// The scores of one sequence (curves as numpy arrays, scores in %).
#[pyclass(module = "pyfsft", name = "Scores", frozen)]
#[derive(Clone)]
pub(crate) struct PyScores {
    inner: SequenceScores,
}

#[pymethods]
impl PyScores {
    /// Success curve over IoU thresholds 0, 0.05, ..., 1.
    #[getter]
    fn success_curve<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.inner.curves.success_curve)
    }
    /// Precision curve over 0, 1, ..., 50 px.
    #[getter]
    fn precision_curve<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.inner.curves.precision_curve)
    }
    /// Normalized precision curve over 0, 0.01, ..., 0.5.
    #[getter]
    fn norm_precision_curve<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.inner.curves.norm_precision_curve)
    }
    /// SR-AUC, %.
    #[getter]
    fn success_auc(&self) -> f64 {
        self.inner.curves.success_auc
    }
    /// Precision at 20 px, %.
    #[getter]
    fn precision_20(&self) -> f64 {
        self.inner.curves.precision_20
    }
    /// Normalized precision at 0.2, %.
    #[getter]
    fn norm_precision_02(&self) -> f64 {
        self.inner.curves.norm_precision_02
    }
    /// Area under the normalized precision curve on [0, 0.5], %.
    #[getter]
    fn norm_precision_auc(&self) -> f64 {
        self.inner.curves.norm_precision_auc
    }
    /// Success rate at IoU 0.5, %.
    #[getter]
    fn success_rate_50(&self) -> f64 {
        self.inner.curves.success_rate_50
    }
    /// Mean IoU.
    #[getter]
    fn mean_iou(&self) -> f64 {
        self.inner.mean_iou
    }
    /// Frames of the evaluation grid.
    #[getter]
    fn frames(&self) -> usize {
        self.inner.frames
    }
    /// Frames that found a prediction.
    #[getter]
    fn matched(&self) -> usize {
        self.inner.matched
    }

    fn __repr__(&self) -> String {
        let s = &self.inner;
        format!(
            "Scores(success_auc={:.2}, precision_20={:.2}, norm_precision_02={:.2}, frames={}, matched={})",
            s.curves.success_auc,
            s.curves.precision_20,
            s.curves.norm_precision_02,
            s.frames,
            s.matched
        )
    }
}

fn rects(array: &PyReadonlyArray2<'_, f64>, what: &str, corner: bool) -> PyResult<Vec<Rect>> {
    let shape = array.shape();
    if shape.len() != 2 || shape[1] != 4 {
        return Err(value_error(format!(
            "{what} must be an (n, 4) array of boxes, not {shape:?}"
        )));
    }
    let view = array.as_array();
    Ok((0..shape[0])
        .map(|i| {
            let v = [view[[i, 0]], view[[i, 1]], view[[i, 2]], view[[i, 3]]];
            if corner {
                Rect::from_corner(v)
            } else {
                Rect {
                    cx: v[0],
                    cy: v[1],
                    w: v[2],
                    h: v[3],
                }
            }
        })
        .collect())
}

fn slice<'a>(
    array: Option<&'a PyReadonlyArray1<'_, i64>>,
    what: &str,
) -> PyResult<Option<&'a [i64]>> {
    array
        .map(|a| {
            a.as_slice()
                .map_err(|_| value_error(format!("{what} must be a contiguous int64 array")))
        })
        .transpose()
}

/// Scores one sequence.
#[pyfunction]
#[pyo3(signature = (pred, gt, *, hz = None, pred_t_us = None, gt_t_us = None, compat = "aeuav", box_format = "cxcywh", latency_aware = false, latency_us = None, default_latency_us = 0.0, tolerance_us = None))]
#[allow(clippy::too_many_arguments)] // one keyword argument per option, as Python callers pass them
pub(crate) fn eval_scores(
    pred: PyReadonlyArray2<'_, f64>,
    gt: &Bound<'_, PyAny>,
    hz: Option<f64>,
    pred_t_us: Option<PyReadonlyArray1<'_, i64>>,
    gt_t_us: Option<PyReadonlyArray1<'_, i64>>,
    compat: &str,
    box_format: &str,
    latency_aware: bool,
    latency_us: Option<PyReadonlyArray1<'_, f64>>,
    default_latency_us: f64,
    tolerance_us: Option<i64>,
) -> PyResult<PyScores> {
    let compat: Compat = compat.parse().map_err(value_error)?;
    let corner = match box_format {
        "cxcywh" => false,
        "xywh" => true,
        other => {
            return Err(value_error(format!(
                "box_format {other:?}: \"cxcywh\" or \"xywh\""
            )));
        }
    };
    let boxes = rects(&pred, "pred", corner)?;
    let pred_t = slice(pred_t_us.as_ref(), "pred_t_us")?;
    let latencies = latency_us
        .as_ref()
        .map(|a| {
            a.as_slice()
                .map_err(|_| value_error("latency_us must be a contiguous float64 array"))
        })
        .transpose()?;
    let predictions = match pred_t {
        Some(t) => {
            if t.len() != boxes.len() || latencies.is_some_and(|l| l.len() != boxes.len()) {
                return Err(value_error(
                    "pred, pred_t_us and latency_us differ in length",
                ));
            }
            Predictions::Timestamped(
                boxes
                    .iter()
                    .zip(t)
                    .enumerate()
                    .map(|(i, (&rect, &t_micros))| Prediction {
                        t_micros,
                        rect,
                        latency_micros: latencies.map(|l| l[i]),
                    })
                    .collect(),
            )
        }
        None => Predictions::FrameIndexed(boxes),
    };
    let hz = hz
        .or_else(|| inferred_hz(&predictions))
        .ok_or_else(|| value_error("give hz: frame-indexed predictions carry no rate"))?;
    if !(hz.is_finite() && hz > 0.0) {
        return Err(value_error(format!("hz must be positive, not {hz}")));
    }
    let table;
    let annotation;
    let truth: &dyn Truth = if let Ok(a) = gt.cast::<PyAnnotation>() {
        annotation = a.clone();
        &TrajectoryTruth(annotation.get().trajectory())
    } else {
        let gt: PyReadonlyArray2<'_, f64> = gt.extract()?;
        let rows = rects(&gt, "gt", corner)?;
        let times: Vec<i64> = match slice(gt_t_us.as_ref(), "gt_t_us")? {
            Some(t) => t.to_vec(),
            None => (0..rows.len() as u64)
                .map(|k| fsft_core::packet::rate_window(0, hz, k).0)
                .collect(),
        };
        if times.len() != rows.len() {
            return Err(value_error("gt and gt_t_us differ in length"));
        }
        table =
            TruthTable::new(&times, &rows, std::path::Path::new("<gt>")).map_err(value_error)?;
        &table
    };
    let frames = frame_grid(truth.span_micros(), hz);
    let init = frames
        .first()
        .and_then(|&t| truth.at(t))
        .ok_or_else(|| value_error("the ground truth has no first frame"))?;
    let matching = if latency_aware {
        Matching::LatencyAware {
            default_latency_micros: default_latency_us,
        }
    } else {
        Matching::Timestamp {
            tolerance_micros: tolerance_us.unwrap_or((0.5e6 / hz).floor() as i64),
        }
    };
    let inner = score_sequence(
        truth,
        &frames,
        &predictions,
        init,
        matching,
        &Protocol::of(compat),
    );
    Ok(PyScores { inner })
}

/// Writes the reports of `results` (`{tracker: {sequence: Scores}}`) into `out_dir`: report.json,
/// performance.json, CSV, Markdown and the plots. `attributes` gives each sequence's attributes;
/// `hz` the rate shown; `test_fps` each tracker's speed.
#[pyfunction]
#[pyo3(signature = (results, out_dir, *, hz, compat = "aeuav", attributes = None, test_fps = None))]
pub(crate) fn eval_write_report(
    py: Python<'_>,
    results: &Bound<'_, PyDict>,
    out_dir: PathBuf,
    hz: f64,
    compat: &str,
    attributes: Option<HashMap<String, Vec<String>>>,
    test_fps: Option<HashMap<String, f64>>,
) -> PyResult<()> {
    let compat: Compat = compat.parse().map_err(value_error)?;
    if !(hz.is_finite() && hz > 0.0) {
        return Err(value_error(format!(
            "hz must be the positive frame rate the scores were taken at, not {hz}"
        )));
    }
    let mut trackers = Vec::new();
    for (name, sequences) in results.iter() {
        let name: String = name.extract()?;
        let sequences = sequences.cast::<PyDict>()?;
        let mut list = Vec::new();
        for (sequence, scores) in sequences.iter() {
            let sequence: String = sequence.extract()?;
            let scores = scores.cast::<PyScores>()?.get().inner.clone();
            list.push(SequenceResult {
                attributes: attributes
                    .as_ref()
                    .and_then(|a| a.get(&sequence).cloned())
                    .unwrap_or_default(),
                name: sequence,
                scores,
                speed: Speed {
                    test_fps: test_fps.as_ref().and_then(|f| f.get(&name).copied()),
                    ..Speed::default()
                },
            });
        }
        trackers.push(TrackerResult::new(name, hz, list));
    }
    let report = Report {
        protocol: Protocol::of(compat),
        matching: Matching::Timestamp {
            tolerance_micros: (0.5e6 / hz).floor() as i64,
        },
        trackers,
    };
    py.detach(|| report.write(&out_dir)).map_err(|e| {
        crate::error::FormatError::new_err(format!(
            "{e}: {}",
            std::error::Error::source(&e)
                .map(ToString::to_string)
                .unwrap_or_default()
        ))
    })
}
