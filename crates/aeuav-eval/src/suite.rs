//! A suite on disk: which sequences, their attributes (from an `aeuav-cli sim suite` manifest),
//! where their truth is, and one tracker's results scored over all of them.

use std::path::{Path, PathBuf};

use aeuav_annotate::FitOptions;

use crate::error::{EvalError, Result};
use crate::io::{SplineTruth, TruthTable};
use crate::protocol::Protocol;
use crate::report::{SequenceResult, Speed, TrackerResult};
use crate::results::{SpeedRecord, read_predictions};
use crate::sequence::{Matching, Predictions, Truth, frame_grid, score_sequence};

/// Where a sequence's ground truth is.
#[derive(Clone, Debug, PartialEq)]
pub enum TruthSource {
    /// A table of timed boxes, `t_us,cx,cy,w,h` (dense truth, or frames at a rate).
    Table(PathBuf),
    /// Keyframes, fitted by the B-spline annotator (the AE-UAV protocol).
    Keyframes(PathBuf),
    /// An AE-UAV `<record>.txt` read with an explicit layout (column order, rate, time of
    /// frame 0: the details the dataset does not publish), fitted by the annotator.
    AeuavKeyframes {
        /// The keyframe file.
        path: PathBuf,
        /// How to read it.
        layout: aeuav_annotate::AeuavLayout,
    },
    /// Frame-indexed `x,y,w,h` rows (`groundtruth.txt`) on the evaluation grid.
    FrameIndexed(PathBuf),
}

/// Which truth to prefer when a sequence has several.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum TruthChoice {
    /// The dense table (`<seq>.gt.csv`) when there is one, else the keyframes.
    #[default]
    Auto,
    /// Only the dense table.
    Dense,
    /// Only the keyframes (`<seq>.keyframes.csv` or `<seq>.txt`).
    Keyframes,
}

/// One sequence of a suite.
#[derive(Clone, Debug, PartialEq)]
pub struct SuiteSequence {
    /// Its name (results are `<name>.csv` or `<name>.txt`).
    pub name: String,
    /// Its attributes: challenge tags, motion geometry, illumination.
    pub attributes: Vec<String>,
    /// Its ground truth.
    pub truth: TruthSource,
}

fn unusable(path: &Path, message: impl Into<String>) -> EvalError {
    EvalError::Unusable {
        path: path.to_path_buf(),
        message: message.into(),
    }
}

fn truth_of(dir: &Path, name: &str, choice: TruthChoice) -> Option<TruthSource> {
    let dense = dir.join(format!("{name}.gt.csv"));
    let keyframes = [
        dir.join(format!("{name}.keyframes.csv")),
        dir.join(format!("{name}.txt")),
    ];
    let keyframes = keyframes.into_iter().find(|p| p.is_file());
    let frame_indexed = dir.join(name).join("groundtruth.txt");
    match choice {
        TruthChoice::Dense => dense.is_file().then_some(TruthSource::Table(dense)),
        TruthChoice::Keyframes => keyframes.map(TruthSource::Keyframes),
        TruthChoice::Auto => {
            if dense.is_file() {
                Some(TruthSource::Table(dense))
            } else if let Some(k) = keyframes {
                Some(TruthSource::Keyframes(k))
            } else {
                frame_indexed
                    .is_file()
                    .then_some(TruthSource::FrameIndexed(frame_indexed))
            }
        }
    }
}

/// The sequences of `gt_dir`: those of `manifest` (an `aeuav-cli sim suite` `manifest.json`,
/// which also gives attributes) when given, else every `<name>.gt.csv`, `<name>.keyframes.csv`
/// or `<name>/groundtruth.txt` found, sorted by name.
pub fn discover(
    gt_dir: &Path,
    manifest: Option<&Path>,
    choice: TruthChoice,
) -> Result<Vec<SuiteSequence>> {
    let mut entries: Vec<(String, Vec<String>)> = Vec::new();
    if let Some(path) = manifest {
        let text = std::fs::read_to_string(path).map_err(|source| EvalError::Io {
            action: "reading",
            path: path.to_path_buf(),
            source,
        })?;
        let json: serde_json::Value =
            serde_json::from_str(&text).map_err(|e| unusable(path, format!("not JSON: {e}")))?;
        let sequences = json["sequences"]
            .as_array()
            .ok_or_else(|| unusable(path, "no \"sequences\" list"))?;
        for s in sequences {
            let name = s["name"]
                .as_str()
                .ok_or_else(|| unusable(path, "a sequence without a \"name\""))?;
            entries.push((name.to_owned(), attributes(&s["summary"])));
        }
    } else {
        let listing = std::fs::read_dir(gt_dir).map_err(|source| EvalError::Io {
            action: "listing",
            path: gt_dir.to_path_buf(),
            source,
        })?;
        for entry in listing.flatten() {
            let file = entry.file_name().to_string_lossy().to_string();
            let name = [".gt.csv", ".keyframes.csv"]
                .iter()
                .find_map(|suffix| file.strip_suffix(suffix))
                .map(str::to_owned)
                .or_else(|| {
                    entry
                        .path()
                        .join("groundtruth.txt")
                        .is_file()
                        .then(|| file.clone())
                });
            if let Some(name) = name
                && !entries.iter().any(|(n, _)| *n == name)
            {
                entries.push((name, Vec::new()));
            }
        }
        entries.sort();
    }
    if entries.is_empty() {
        return Err(unusable(
            gt_dir,
            "no sequences (no manifest, no <name>.gt.csv, <name>.keyframes.csv or <name>/groundtruth.txt)",
        ));
    }
    entries
        .into_iter()
        .map(|(name, attributes)| {
            let truth = truth_of(gt_dir, &name, choice).ok_or_else(|| {
                unusable(
                    gt_dir,
                    format!("sequence {name}: no ground truth of the kind asked for"),
                )
            })?;
            Ok(SuiteSequence {
                name,
                attributes,
                truth,
            })
        })
        .collect()
}

/// The attributes of a manifest entry's summary: the paper's challenge tags and motion
/// geometries, and the illumination.
fn attributes(summary: &serde_json::Value) -> Vec<String> {
    let mut out = Vec::new();
    if let Some(tags) = summary["tags"].as_object() {
        for (tag, on) in tags {
            if on.as_bool() == Some(true) {
                out.push(tag.replace('_', " "));
            }
        }
    }
    for key in ["geometry", "illumination"] {
        if let Some(v) = summary["scenario"][key].as_str() {
            out.push(v.to_owned());
        }
    }
    out
}

/// The ground truth of `sequence` (`hz` places frame-indexed truth on its grid).
pub fn load_truth(sequence: &SuiteSequence, hz: f64, fit: &FitOptions) -> Result<Box<dyn Truth>> {
    Ok(match &sequence.truth {
        TruthSource::Table(path) => Box::new(TruthTable::read_csv(path)?),
        TruthSource::Keyframes(path) => Box::new(SplineTruth::read(path, fit)?),
        TruthSource::AeuavKeyframes { path, layout } => {
            Box::new(SplineTruth::read_aeuav(path, layout, fit)?)
        }
        TruthSource::FrameIndexed(path) => Box::new(TruthTable::read_frame_indexed(path, hz)?),
    })
}

/// Highest evaluation frame rate, Hz. The frame grid holds one time per frame (an hour at this
/// rate is 36 million frames, 288 MB), and no event camera tracker is scored finer than its
/// packets, which the packetizer caps at 10⁶ Hz but the paper runs at 30 to 500 Hz.
pub const MAX_EVAL_HZ: f64 = 10_000.0;

/// How to score a suite.
#[derive(Clone, Copy, Debug)]
pub struct EvalOptions {
    /// Evaluation frame rate, Hz.
    pub hz: f64,
    /// The toolkit conventions.
    pub protocol: Protocol,
    /// Score what was out by each frame's time (with this default latency, µs) instead of
    /// matching timestamps.
    pub latency_aware: Option<f64>,
    /// Timestamp tolerance, µs (default: half a frame period).
    pub tolerance_micros: Option<i64>,
    /// The annotator's options for keyframe truth.
    pub fit: FitOptions,
}

impl EvalOptions {
    /// The matching these options ask for.
    #[must_use]
    pub fn matching(&self) -> Matching {
        match self.latency_aware {
            Some(default_latency_micros) => Matching::LatencyAware {
                default_latency_micros,
            },
            None => Matching::Timestamp {
                tolerance_micros: self
                    .tolerance_micros
                    .unwrap_or((0.5e6 / self.hz).floor() as i64),
            },
        }
    }
}

/// A tracker's output for one sequence and its speed.
pub struct Run {
    /// The boxes.
    pub predictions: Predictions,
    /// Speed, when measured.
    pub speed: Speed,
}

/// Reads `<dir>/<name>.csv` or `.txt` (missing: no predictions, every frame fails), its speed
/// from per-row `latency_us`, a got10k `<name>_time.txt` (seconds per frame), and
/// `<name>.speed.json` (`{"actual_fps": …}`).
pub fn read_run(dir: &Path, name: &str) -> Result<Option<Run>> {
    let Some(path) = [format!("{name}.csv"), format!("{name}.txt")]
        .iter()
        .map(|f| dir.join(f))
        .find(|p| p.is_file())
    else {
        return Ok(None);
    };
    let predictions = read_predictions(&path)?;
    let mut speed = match &predictions {
        Predictions::Timestamped(p) => Speed::from_latencies(
            &p.iter()
                .filter_map(|p| p.latency_micros)
                .collect::<Vec<_>>(),
        ),
        Predictions::FrameIndexed(_) => Speed::default(),
    };
    let times = dir.join(format!("{name}_time.txt"));
    if let Ok(text) = std::fs::read_to_string(&times) {
        let seconds: Vec<f64> = text
            .split_whitespace()
            .filter_map(|t| t.parse().ok())
            .collect();
        speed = Speed::from_latencies(&seconds.iter().map(|s| s * 1e6).collect::<Vec<_>>());
    }
    if let Some(record) = SpeedRecord::read(&dir.join(SpeedRecord::file_name(name))) {
        speed.actual_fps = record.actual_fps;
        if let Some(fps) = record.test_fps {
            speed.test_fps = Some(fps);
        }
    }
    Ok(Some(Run { predictions, speed }))
}

/// Scores one tracker over `sequences`; `run` gives its output for a sequence (`None`: it has
/// none, every frame fails).
pub fn evaluate(
    name: &str,
    sequences: &[SuiteSequence],
    options: &EvalOptions,
    mut run: impl FnMut(&SuiteSequence) -> Result<Option<Run>>,
) -> Result<TrackerResult> {
    if !(options.hz.is_finite() && options.hz > 0.0 && options.hz <= MAX_EVAL_HZ) {
        return Err(EvalError::RateOutOfRange {
            hz: options.hz,
            max: MAX_EVAL_HZ,
        });
    }
    let mut results = Vec::with_capacity(sequences.len());
    for sequence in sequences {
        let truth = load_truth(sequence, options.hz, &options.fit)?;
        let frames = frame_grid(truth.span_micros(), options.hz);
        let init = frames.first().and_then(|&t| truth.at(t)).ok_or_else(|| {
            unusable(
                Path::new(&sequence.name),
                "the ground truth has no first frame",
            )
        })?;
        let output = run(sequence)?;
        let empty = Predictions::Timestamped(Vec::new());
        let predictions = output.as_ref().map_or(&empty, |r| &r.predictions);
        let scores = score_sequence(
            truth.as_ref(),
            &frames,
            predictions,
            init,
            options.matching(),
            &options.protocol,
        );
        results.push(SequenceResult {
            name: sequence.name.clone(),
            attributes: sequence.attributes.clone(),
            scores,
            speed: output.map(|r| r.speed).unwrap_or_default(),
        });
    }
    Ok(TrackerResult::new(name, options.hz, results))
}

/// The rate of timestamped predictions: `10⁶ /` the median spacing, rounded to 0.1 Hz.
#[must_use]
pub fn inferred_hz(predictions: &Predictions) -> Option<f64> {
    let Predictions::Timestamped(p) = predictions else {
        return None;
    };
    let mut gaps: Vec<i64> = p
        .windows(2)
        .map(|w| w[1].t_micros - w[0].t_micros)
        .filter(|&g| g > 0)
        .collect();
    if gaps.is_empty() {
        return None;
    }
    gaps.sort_unstable();
    let median = gaps[gaps.len() / 2] as f64;
    Some((1e7 / median).round() / 10.0)
}
