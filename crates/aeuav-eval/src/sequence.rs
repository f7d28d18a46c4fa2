//! Scoring one sequence: which prediction belongs to which ground-truth frame (by timestamp,
//! never by row, except for frame-indexed results), the truth at that time, and the curves under
//! a [`Protocol`].

use serde::Serialize;

use crate::metrics::{
    self, NORM_PRECISION_THRESHOLDS, PRECISION_THRESHOLDS, Rect, SUCCESS_THRESHOLDS,
};
use crate::protocol::{BadPrediction, OnInvalid, Protocol, TruthRule};

/// A continuous ground truth: the box at any time of its span.
pub trait Truth {
    /// First and last time with a truth box, µs.
    fn span_micros(&self) -> (i64, i64);
    /// The box at `t_micros` (inside the span).
    fn at(&self, t_micros: i64) -> Option<Rect>;
}

/// One timestamped prediction.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Prediction {
    /// The time the box is for, µs (our trackers: the end of the packet).
    pub t_micros: i64,
    /// The box.
    pub rect: Rect,
    /// How long the tracker took to produce it, µs, when known.
    pub latency_micros: Option<f64>,
}

/// A tracker's output for one sequence.
#[derive(Clone, Debug, PartialEq)]
pub enum Predictions {
    /// Boxes with their times (our track CSV).
    Timestamped(Vec<Prediction>),
    /// One box per frame of the evaluation grid, in order (the `x,y,w,h` text results of
    /// pytracking and got10k): row `k` is frame `k`.
    FrameIndexed(Vec<Rect>),
}

/// How predictions meet the truth.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub enum Matching {
    /// Each frame takes the prediction nearest its time within this tolerance, µs, and is
    /// scored against the truth at the prediction's own time.
    Timestamp {
        /// Largest accepted time difference, µs.
        tolerance_micros: i64,
    },
    /// Each frame is scored, against the truth at the frame's time, with the last box the
    /// tracker had emitted by then: a prediction for `t` is out at `t + latency` (its measured
    /// latency, or this default, µs). Before the first, the initial box.
    LatencyAware {
        /// Latency of predictions that carry none, µs.
        default_latency_micros: f64,
    },
}

/// The evaluation grid: frame `k` at `start + ⌊k·10⁶/hz⌋` µs over the truth's span (frame 0 is
/// the initial frame).
#[must_use]
pub fn frame_grid(span: (i64, i64), hz: f64) -> Vec<i64> {
    fsft_core::packet::rate_times(span.0, span.1, hz).collect()
}

/// The scores of one sequence.
#[derive(Clone, Debug, Serialize)]
pub struct SequenceScores {
    /// Frames of the grid.
    pub frames: usize,
    /// Frames that found a prediction (timestamp matching) or had one (frame-indexed).
    pub matched: usize,
    /// The curves and the scores read off them.
    #[serde(flatten)]
    pub curves: Curves,
    /// Mean IoU over the frames the success curve counts.
    pub mean_iou: f64,
    /// Per frame: time, IoU (NaN where the frame was excluded or failed on NaN).
    #[serde(skip)]
    pub per_frame: Vec<(i64, f64)>,
    /// Per frame: the box scored (the frame's prediction as the protocol took it), if any.
    #[serde(skip)]
    pub per_frame_boxes: Vec<Option<Rect>>,
}

fn rule_value(rule: TruthRule, truth: &Rect, value: f64, miss: f64, hit: f64) -> Option<f64> {
    if rule.validity.holds(truth) {
        return Some(value);
    }
    match rule.on_invalid {
        OnInvalid::Score => Some(value),
        OnInvalid::Miss => Some(miss),
        OnInvalid::Hit => Some(hit),
        OnInvalid::Exclude => None,
    }
}

/// Scores `predictions` against `truth` on the grid `frames` (frame 0 is the initial frame,
/// whose prediction is `init` unless the protocol takes the truth or a matched prediction).
#[must_use]
pub fn score_sequence(
    truth: &dyn Truth,
    frames: &[i64],
    predictions: &Predictions,
    init: Rect,
    matching: Matching,
    protocol: &Protocol,
) -> SequenceScores {
    let pairs = pair_frames(truth, frames, predictions, init, matching, protocol);
    let matched = pairs.iter().filter(|p| p.matched).count();
    let (mut ious, mut errors, mut norm_errors) = (Vec::new(), Vec::new(), Vec::new());
    let mut per_frame = Vec::with_capacity(pairs.len());
    let mut per_frame_boxes = Vec::with_capacity(pairs.len());
    let mut previous: Option<Rect> = None;
    for pair in &pairs {
        let gt = pair.truth;
        let mut prediction = pair.prediction;
        let (mut iou, mut ce, mut nce) = match prediction {
            None => FAILURE,
            Some(p) if p.is_valid() => measures(&p, &gt, protocol),
            Some(p) => match (protocol.bad_prediction, previous) {
                (BadPrediction::AsIs, _) => measures(&p, &gt, protocol),
                (BadPrediction::Previous, Some(q)) if !p.has_non_finite() => {
                    prediction = Some(q);
                    measures(&q, &gt, protocol)
                }
                _ => FAILURE,
            },
        };
        if let Some(p) = prediction
            && p.is_valid()
        {
            previous = Some(p);
        }
        per_frame_boxes.push(prediction);
        // NaN comparisons fail: a NaN measure is a miss at every threshold.
        if iou.is_nan() {
            iou = -1.0;
        }
        if ce.is_nan() {
            ce = f64::INFINITY;
        }
        if nce.is_nan() {
            nce = f64::INFINITY;
        }
        let s = rule_value(protocol.success, &gt, iou, -1.0, 2.0);
        if let Some(v) = s {
            ious.push(v);
        }
        if let Some(v) = rule_value(protocol.precision, &gt, ce, f64::INFINITY, -1.0) {
            errors.push(v);
        }
        if let Some(v) = rule_value(protocol.norm_precision, &gt, nce, f64::INFINITY, -1.0) {
            norm_errors.push(v);
        }
        per_frame.push((pair.t_micros, s.map_or(f64::NAN, |v| v.clamp(0.0, 1.0))));
    }
    let curves = Curves::new(
        metrics::success_curve(&ious).to_vec(),
        metrics::precision_curve(&errors).to_vec(),
        metrics::norm_precision_curve(&norm_errors).to_vec(),
    );
    let mean_iou = if ious.is_empty() {
        0.0
    } else {
        ious.iter().map(|v| v.clamp(0.0, 1.0)).sum::<f64>() / ious.len() as f64
    };
    SequenceScores {
        frames: frames.len(),
        matched,
        curves,
        mean_iou,
        per_frame,
        per_frame_boxes,
    }
}

/// IoU, centre error and normalized centre error of a failed frame.
const FAILURE: (f64, f64, f64) = (0.0, f64::INFINITY, f64::INFINITY);

fn measures(p: &Rect, gt: &Rect, protocol: &Protocol) -> (f64, f64, f64) {
    (
        p.iou(gt),
        p.center_error(gt),
        p.normalized_center_error(gt, protocol.clamp_norm_size),
    )
}

struct Pair {
    t_micros: i64,
    truth: Rect,
    prediction: Option<Rect>,
    matched: bool,
}

fn pair_frames(
    truth: &dyn Truth,
    frames: &[i64],
    predictions: &Predictions,
    init: Rect,
    matching: Matching,
    protocol: &Protocol,
) -> Vec<Pair> {
    let mut pairs = Vec::with_capacity(frames.len());
    let nan = Rect {
        cx: f64::NAN,
        cy: f64::NAN,
        w: f64::NAN,
        h: f64::NAN,
    };
    let mut sorted: Vec<Prediction> = match predictions {
        Predictions::Timestamped(p) => p.clone(),
        Predictions::FrameIndexed(_) => Vec::new(),
    };
    sorted.sort_by_key(|p| p.t_micros);
    let mut cursor = 0usize;
    for (k, &t) in frames.iter().enumerate() {
        let frame_truth = truth.at(t).unwrap_or(nan);
        let (mut truth_box, mut prediction, mut matched) = (frame_truth, None, false);
        match predictions {
            Predictions::FrameIndexed(rows) => {
                prediction = rows.get(k).copied();
                matched = prediction.is_some();
            }
            Predictions::Timestamped(_) => match matching {
                Matching::Timestamp { tolerance_micros } => {
                    while cursor + 1 < sorted.len()
                        && (sorted[cursor + 1].t_micros - t).abs()
                            <= (sorted[cursor].t_micros - t).abs()
                    {
                        cursor += 1;
                    }
                    if let Some(p) = sorted.get(cursor)
                        && (p.t_micros - t).abs() <= tolerance_micros
                    {
                        prediction = Some(p.rect);
                        matched = true;
                        truth_box = truth.at(p.t_micros).unwrap_or(frame_truth);
                    }
                }
                Matching::LatencyAware {
                    default_latency_micros,
                } => {
                    let out = |p: &Prediction| {
                        p.t_micros as f64 + p.latency_micros.unwrap_or(default_latency_micros)
                    };
                    while cursor < sorted.len() && out(&sorted[cursor]) <= t as f64 {
                        cursor += 1;
                    }
                    prediction = Some(if cursor == 0 {
                        init
                    } else {
                        sorted[cursor - 1].rect
                    });
                    matched = cursor > 0;
                }
            },
        }
        if k == 0 {
            if protocol.first_frame_is_truth {
                prediction = Some(truth_box);
            } else if prediction.is_none() {
                prediction = Some(init);
            }
        }
        pairs.push(Pair {
            t_micros: t,
            truth: truth_box,
            prediction,
            matched,
        });
    }
    pairs
}

/// The three curves and the scores the toolkits read off them.
#[derive(Clone, Debug, Serialize)]
pub struct Curves {
    /// Success curve over IoU thresholds `0, 0.05, …, 1`.
    pub success_curve: Vec<f64>,
    /// Precision curve over `0, 1, …, 50` px.
    pub precision_curve: Vec<f64>,
    /// Normalized precision curve over `0, 0.01, …, 0.5`.
    pub norm_precision_curve: Vec<f64>,
    /// SR-AUC: the success curve's mean, %.
    pub success_auc: f64,
    /// Precision at 20 px, %.
    pub precision_20: f64,
    /// Normalized precision at 0.2, %.
    pub norm_precision_02: f64,
    /// Area under the normalized precision curve over `[0, 0.5]` (its mean), %.
    pub norm_precision_auc: f64,
    /// Success rate at IoU 0.5, %.
    pub success_rate_50: f64,
}

impl Curves {
    /// The scores of these curves (success 21 points, precision and normalized precision 51).
    #[must_use]
    pub fn new(success: Vec<f64>, precision: Vec<f64>, norm: Vec<f64>) -> Self {
        let at = |c: &[f64], k: usize| c.get(k).copied().unwrap_or(0.0) * 100.0;
        Self {
            success_auc: metrics::auc(&success),
            precision_20: at(&precision, 20),
            norm_precision_02: at(&norm, 20),
            norm_precision_auc: metrics::auc(&norm),
            success_rate_50: at(&success, 10),
            success_curve: success,
            precision_curve: precision,
            norm_precision_curve: norm,
        }
    }
}

/// Curves averaged over sequences (each weighs the same) and the scores read off them.
#[derive(Clone, Debug, Serialize)]
pub struct Overall {
    /// Sequences averaged.
    pub sequences: usize,
    /// The mean curves and the scores read off them.
    #[serde(flatten)]
    pub curves: Curves,
}

impl Overall {
    /// The average of `scores`.
    #[must_use]
    pub fn of<'a>(scores: impl IntoIterator<Item = &'a SequenceScores>) -> Self {
        let mut success = vec![0.0; SUCCESS_THRESHOLDS];
        let mut precision = vec![0.0; PRECISION_THRESHOLDS];
        let mut norm = vec![0.0; NORM_PRECISION_THRESHOLDS];
        let mut n = 0usize;
        for s in scores {
            n += 1;
            for (a, b) in success.iter_mut().zip(&s.curves.success_curve) {
                *a += b;
            }
            for (a, b) in precision.iter_mut().zip(&s.curves.precision_curve) {
                *a += b;
            }
            for (a, b) in norm.iter_mut().zip(&s.curves.norm_precision_curve) {
                *a += b;
            }
        }
        let scale = 1.0 / n.max(1) as f64;
        for v in success.iter_mut().chain(&mut precision).chain(&mut norm) {
            *v *= scale;
        }
        Self {
            sequences: n,
            curves: Curves::new(success, precision, norm),
        }
    }
}
