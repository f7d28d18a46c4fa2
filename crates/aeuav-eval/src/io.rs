//! Reading and writing what trackers and annotators leave behind: our track CSV (`t_us,cx,cy,w,h,
//! …`), the frame-indexed `x,y,w,h` text results of pytracking and got10k, ground truth as a
//! table of timed boxes (dense truth, frames at a rate) or as keyframes fitted by the B-spline
//! annotator.

use std::io::{BufRead, BufReader, Write};
use std::path::{Path, PathBuf};

use aeuav_annotate::frames::DenseTruth;
use aeuav_annotate::{FitOptions, Keyframe, SplineTrajectory};

use crate::metrics::Rect;
use crate::sequence::{Prediction, Predictions, Truth};

/// What can go wrong reading results and truth.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum EvalError {
    /// A file could not be read or written.
    #[error("{action} {}", path.display())]
    Io {
        /// Reading or writing.
        action: &'static str,
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// A line could not be parsed.
    #[error("{}:{line}: {message}", path.display())]
    Parse {
        /// The file.
        path: PathBuf,
        /// 1-based line.
        line: usize,
        /// What is wrong.
        message: String,
    },
    /// A file holds nothing to evaluate.
    #[error("{}: {message}", path.display())]
    Unusable {
        /// The file.
        path: PathBuf,
        /// What is missing.
        message: String,
    },
    /// A plot could not be drawn or written.
    #[error("drawing the plots")]
    Plot {
        /// The renderer's error (it names the file).
        #[from]
        source: aeuav_viz::VizError,
    },
    /// An evaluation rate that is not in `(0, MAX_EVAL_HZ]`.
    #[error("evaluation rate {hz} Hz is not in (0, {max}] Hz")]
    RateOutOfRange {
        /// The rate asked for.
        hz: f64,
        /// [`crate::suite::MAX_EVAL_HZ`].
        max: f64,
    },
    /// Keyframes the annotator cannot fit, or truth rows out of time order.
    #[error("the ground truth of {}", path.display())]
    Annotate {
        /// The keyframe file.
        path: PathBuf,
        /// The annotator's error.
        source: aeuav_annotate::AnnotateError,
    },
}

/// Result with [`EvalError`].
pub type Result<T, E = EvalError> = std::result::Result<T, E>;

fn open(path: &Path) -> Result<BufReader<std::fs::File>> {
    std::fs::File::open(path)
        .map(BufReader::new)
        .map_err(|source| EvalError::Io {
            action: "reading",
            path: path.to_path_buf(),
            source,
        })
}

fn fields(line: &str) -> Vec<&str> {
    line.split(|c: char| c == ',' || c == ';' || c.is_whitespace())
        .filter(|f| !f.is_empty())
        .collect()
}

fn number(path: &Path, line: usize, fields: &[&str], index: usize, name: &str) -> Result<f64> {
    let text = fields.get(index).ok_or_else(|| EvalError::Parse {
        path: path.to_path_buf(),
        line,
        message: format!("missing {name} (field {})", index + 1),
    })?;
    text.parse::<f64>().map_err(|_| EvalError::Parse {
        path: path.to_path_buf(),
        line,
        message: format!("{name} = {text:?} is not a number"),
    })
}

/// Reads a tracker's results: a CSV whose header names `t_us` (our `track` output; `cx, cy, w,
/// h` or `x, y, w, h` columns; an optional `latency_us`) is timestamped; anything else is the
/// frame-indexed text layout, one top-left corner box `x,y,w,h` per line (commas, tabs or
/// spaces; `nan` allowed).
pub fn read_predictions(path: &Path) -> Result<Predictions> {
    let mut lines = Vec::new();
    for (i, line) in open(path)?.lines().enumerate() {
        let line = line.map_err(|source| EvalError::Io {
            action: "reading",
            path: path.to_path_buf(),
            source,
        })?;
        let trimmed = line.trim();
        if !trimmed.is_empty() && !trimmed.starts_with('#') {
            lines.push((i + 1, trimmed.to_owned()));
        }
    }
    let Some((_, first)) = lines.first() else {
        return Ok(Predictions::FrameIndexed(Vec::new()));
    };
    let header = fields(first);
    if header.iter().any(|f| f.eq_ignore_ascii_case("t_us")) {
        let find = |name: &str| header.iter().position(|f| f.eq_ignore_ascii_case(name));
        let t = find("t_us").unwrap_or(0);
        let (a, b, corner) = match (find("cx"), find("cy"), find("x"), find("y")) {
            (Some(a), Some(b), _, _) => (a, b, false),
            (_, _, Some(a), Some(b)) => (a, b, true),
            _ => {
                return Err(EvalError::Parse {
                    path: path.to_path_buf(),
                    line: lines[0].0,
                    message: "header has t_us but neither cx,cy nor x,y".into(),
                });
            }
        };
        let (w, h) = (find("w"), find("h"));
        let (Some(w), Some(h)) = (w, h) else {
            return Err(EvalError::Parse {
                path: path.to_path_buf(),
                line: lines[0].0,
                message: "header has no w and h columns".into(),
            });
        };
        let latency = find("latency_us");
        let mut out = Vec::with_capacity(lines.len());
        for (line, text) in &lines[1..] {
            let f = fields(text);
            let get = |i, name| number(path, *line, &f, i, name);
            let (va, vb, vw, vh) = (get(a, "x")?, get(b, "y")?, get(w, "w")?, get(h, "h")?);
            let rect = if corner {
                Rect::from_corner([va, vb, vw, vh])
            } else {
                Rect {
                    cx: va,
                    cy: vb,
                    w: vw,
                    h: vh,
                }
            };
            let t_value = get(t, "t_us")?;
            if !t_value.is_finite() {
                return Err(EvalError::Parse {
                    path: path.to_path_buf(),
                    line: *line,
                    message: format!("t_us = {t_value} is not a time"),
                });
            }
            out.push(Prediction {
                t_micros: t_value.round() as i64,
                rect,
                latency_micros: latency.map(|i| get(i, "latency_us")).transpose()?,
            });
        }
        return Ok(Predictions::Timestamped(out));
    }
    let mut out = Vec::with_capacity(lines.len());
    for (line, text) in &lines {
        let f = fields(text);
        if f.len() < 4 {
            return Err(EvalError::Parse {
                path: path.to_path_buf(),
                line: *line,
                message: format!("{} fields, a box is x,y,w,h", f.len()),
            });
        }
        let get = |i, name| number(path, *line, &f, i, name);
        out.push(Rect::from_corner([
            get(0, "x")?,
            get(1, "y")?,
            get(2, "w")?,
            get(3, "h")?,
        ]));
    }
    Ok(Predictions::FrameIndexed(out))
}

/// Writes frame-indexed results: one top-left corner box `x,y,w,h` per line (full precision).
pub fn write_frame_indexed(path: &Path, rects: &[Rect]) -> Result<()> {
    let io = |source| EvalError::Io {
        action: "writing",
        path: path.to_path_buf(),
        source,
    };
    aeuav_io::output::write_with(path, |out| {
        for r in rects {
            let [x, y, w, h] = r.corner();
            writeln!(out, "{x},{y},{w},{h}")?;
        }
        Ok(())
    })
    .map_err(io)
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
