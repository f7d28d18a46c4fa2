//! Ground truth as the evaluator reads it: a table of timed boxes (dense truth, frames at a rate;
//! read by [`crate::results`]' CSV reader, as results are) or keyframes fitted by the B-spline
//! annotator; and the evaluator's error.

use std::io::BufReader;
use std::path::Path;

use aeuav_annotate::frames::DenseTruth;
use aeuav_annotate::{FitOptions, Keyframe, SplineTrajectory};

pub use crate::error::{EvalError, Result};
use crate::metrics::Rect;
use crate::results::read_predictions;
use crate::sequence::{Predictions, Truth};

fn open(path: &Path) -> Result<BufReader<std::fs::File>> {
    std::fs::File::open(path)
        .map(BufReader::new)
        .map_err(|source| EvalError::Io {
            action: "reading",
            path: path.to_path_buf(),
            source,
        })
}

/// Ground truth as timed rows (dense truth every step, or frames at a rate): the annotator's
/// [`DenseTruth`], linearly interpolated between rows; rows may be invalid (NaN, zero size),
/// the protocol decides.
#[derive(Clone, Debug, PartialEq)]
pub struct TruthTable(DenseTruth);

impl TruthTable {
    /// Rows with strictly increasing times (at least one).
    pub fn new(times: &[i64], rects: &[Rect], path: &Path) -> Result<Self> {
        if times.len() != rects.len() {
            return Err(EvalError::Unusable {
                path: path.to_path_buf(),
                message: format!("{} times for {} boxes", times.len(), rects.len()),
            });
        }
        let rows = times
            .iter()
            .zip(rects)
            .map(|(&t, r)| Keyframe::new(t, [r.cx, r.cy, r.w, r.h]))
            .collect();
        DenseTruth::new(rows)
            .map(Self)
            .map_err(|source| EvalError::Annotate {
                path: path.to_path_buf(),
                source,
            })
    }

    /// Reads `t_us,cx,cy,w,h` (or `t_us,x,y,w,h`) CSV with a header.
    pub fn read_csv(path: &Path) -> Result<Self> {
        match read_predictions(path)? {
            Predictions::Timestamped(rows) => {
                let times: Vec<i64> = rows.iter().map(|p| p.t_micros).collect();
                let rects: Vec<Rect> = rows.iter().map(|p| p.rect).collect();
                Self::new(&times, &rects, path)
            }
            Predictions::FrameIndexed(_) => Err(EvalError::Unusable {
                path: path.to_path_buf(),
                message: "ground truth needs a header naming t_us (CSV t_us,cx,cy,w,h)".into(),
            }),
        }
    }

    /// Frame-indexed truth (`groundtruth.txt`, `x,y,w,h` per frame) on the grid `frame k at
    /// ⌊k·10⁶/hz⌋` µs.
    pub fn read_frame_indexed(path: &Path, hz: f64) -> Result<Self> {
        let Predictions::FrameIndexed(rects) = read_predictions(path)? else {
            return Err(EvalError::Unusable {
                path: path.to_path_buf(),
                message: "expected x,y,w,h rows without a header".into(),
            });
        };
        let times: Vec<i64> = (0..rects.len() as u64)
            .map(|k| fsft_core::packet::rate_window(0, hz, k).0)
            .collect();
        Self::new(&times, &rects, path)
    }
}

impl Truth for TruthTable {
    fn span_micros(&self) -> (i64, i64) {
        self.0.span_micros()
    }

    fn at(&self, t_micros: i64) -> Option<Rect> {
        self.0
            .at(t_micros)
            .map(|[cx, cy, w, h]| Rect { cx, cy, w, h })
    }
}

/// Ground truth from keyframes through the B-spline annotator (the AE-UAV protocol).
#[derive(Clone, Debug)]
pub struct SplineTruth(pub SplineTrajectory);

impl SplineTruth {
    /// Fits the keyframes of `path` (CSV `t_us,cx,cy,w,h`, or an AE-UAV `.txt` in its default
    /// layout) with `options`.
    pub fn read(path: &Path, options: &FitOptions) -> Result<Self> {
        if path
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("txt"))
        {
            return Self::read_aeuav(path, &aeuav_annotate::AeuavLayout::default(), options);
        }
        let annotate = |source| EvalError::Annotate {
            path: path.to_path_buf(),
            source,
        };
        let keyframes =
            aeuav_annotate::keyframes::read_csv_file(path, aeuav_annotate::BoxConvention::Center)
                .map_err(annotate)?;
        aeuav_annotate::fit(&keyframes, options)
            .map(Self)
            .map_err(annotate)
    }

    /// Fits the keyframes of an AE-UAV `<record>.txt` read with `layout` (columns, rate, time of
    /// frame 0).
    pub fn read_aeuav(
        path: &Path,
        layout: &aeuav_annotate::AeuavLayout,
        options: &FitOptions,
    ) -> Result<Self> {
        let annotate = |source| EvalError::Annotate {
            path: path.to_path_buf(),
            source,
        };
        let keyframes = aeuav_annotate::keyframes::read_aeuav_txt(open(path)?, path, layout)
            .map_err(annotate)?;
        aeuav_annotate::fit(&keyframes, options)
            .map(Self)
            .map_err(annotate)
    }
}

impl Truth for SplineTruth {
    fn span_micros(&self) -> (i64, i64) {
        TrajectoryTruth(&self.0).span_micros()
    }

    fn at(&self, t_micros: i64) -> Option<Rect> {
        TrajectoryTruth(&self.0).at(t_micros)
    }
}

/// Any annotator trajectory (B-spline or piecewise-constant) as ground truth, under its own
/// extrapolation policy.
#[derive(Clone, Copy)]
pub struct TrajectoryTruth<'a>(pub &'a dyn aeuav_annotate::Trajectory);

impl Truth for TrajectoryTruth<'_> {
    fn span_micros(&self) -> (i64, i64) {
        self.0.span_micros()
    }

    fn at(&self, t_micros: i64) -> Option<Rect> {
        self.0
            .values_at(t_micros)
            .ok()
            .map(|[cx, cy, w, h]| Rect { cx, cy, w, h })
    }
}
