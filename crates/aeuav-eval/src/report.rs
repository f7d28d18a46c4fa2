//! Reports of one or several trackers over a suite: JSON (ours and got10k's `performance.json`),
//! CSV, Markdown (overall, per attribute, per sequence), and the plots.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

use aeuav_viz::plot::{Curve, PlotSpec, write_plot};
use serde::Serialize;

use crate::error::{EvalError, Result};
use crate::protocol::Protocol;
use crate::sequence::{Matching, Overall, SequenceScores};

/// Throughput of a tracker on one sequence.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct Speed {
    /// Frames per second of tracker time only (frames / Σ per-frame latency).
    pub test_fps: Option<f64>,
    /// got10k's speed: the mean of `1 / latency` over frames with a latency.
    pub mean_frame_fps: Option<f64>,
    /// Frames per second from raw events to boxes (decoding, packetizing and any rendering
    /// included), when measured.
    pub actual_fps: Option<f64>,
}

impl Speed {
    /// Speed from per-frame latencies, µs.
    #[must_use]
    pub fn from_latencies(latencies_micros: &[f64]) -> Self {
        let positive: Vec<f64> = latencies_micros
            .iter()
            .copied()
            .filter(|&l| l > 0.0)
            .collect();
        if positive.is_empty() {
            return Self::default();
        }
        let total_s: f64 = positive.iter().sum::<f64>() * 1e-6;
        Self {
            test_fps: Some(positive.len() as f64 / total_s),
            mean_frame_fps: Some(
                positive.iter().map(|l| 1e6 / l).sum::<f64>() / positive.len() as f64,
            ),
            actual_fps: None,
        }
    }
}

/// One sequence of one tracker.
#[derive(Clone, Debug, Serialize)]
pub struct SequenceResult {
    /// Sequence name.
    pub name: String,
    /// Its attributes (from the suite manifest).
    pub attributes: Vec<String>,
    /// Its scores.
    pub scores: SequenceScores,
    /// Its speed.
    pub speed: Speed,
}

/// One tracker over the suite.
#[derive(Clone, Debug, Serialize)]
pub struct TrackerResult {
    /// The tracker's name (legend and table label).
    pub name: String,
    /// The frame rate it was scored at, Hz.
    pub hz: f64,
    /// Every sequence.
    pub sequences: Vec<SequenceResult>,
    /// Averages over the sequences.
    pub overall: Overall,
    /// Mean speeds over the sequences that have them.
    pub speed: Speed,
    /// ATQ = SR-AUC × log₃₀(Actual FPS), when the actual FPS is known.
    pub atq: Option<f64>,
    /// Averages over the sequences with each attribute.
    pub attributes: BTreeMap<String, Overall>,
}

fn mean(values: impl Iterator<Item = Option<f64>>) -> Option<f64> {
    let v: Vec<f64> = values.flatten().filter(|v| v.is_finite()).collect();
    (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64)
}

impl TrackerResult {
    /// Averages `sequences`.
    #[must_use]
    pub fn new(name: impl Into<String>, hz: f64, sequences: Vec<SequenceResult>) -> Self {
        let overall = Overall::of(sequences.iter().map(|s| &s.scores));
        let speed = Speed {
            test_fps: mean(sequences.iter().map(|s| s.speed.test_fps)),
            mean_frame_fps: mean(sequences.iter().map(|s| s.speed.mean_frame_fps)),
            actual_fps: mean(sequences.iter().map(|s| s.speed.actual_fps)),
        };
        let atq = speed
            .actual_fps
            .filter(|&f| f > 0.0)
            .map(|f| overall.curves.success_auc * f.ln() / 30f64.ln());
        let mut names: Vec<&String> = sequences.iter().flat_map(|s| &s.attributes).collect();
        names.sort();
        names.dedup();
        let attributes = names
            .into_iter()
            .map(|a| {
                let with = sequences
                    .iter()
                    .filter(|s| s.attributes.contains(a))
                    .map(|s| &s.scores);
                (a.clone(), Overall::of(with))
            })
            .collect();
        Self {
            name: name.into(),
            hz,
            sequences,
            overall,
            speed,
            atq,
            attributes,
        }
    }
}

/// A whole evaluation.
#[derive(Clone, Debug, Serialize)]
pub struct Report {
    /// The conventions used.
    pub protocol: Protocol,
    /// How predictions met the truth (the tolerance of the first tracker's rate).
    pub matching: Matching,
    /// Every tracker.
    pub trackers: Vec<TrackerResult>,
}

fn opt(v: Option<f64>, digits: usize) -> String {
    v.map_or_else(|| "–".to_owned(), |v| format!("{v:.digits$}"))
}

impl Report {
    /// Writes `report.json`, `performance.json` (got10k layout), `summary.csv`,
    /// `sequences.csv`, `report.md` and the success, precision and normalized precision plots
    /// (PNG and SVG) into `dir` (created).
    pub fn write(&self, dir: &Path) -> Result<()> {
        let io = |path: &Path| {
            let path = path.to_path_buf();
            move |source| EvalError::Io {
                action: "writing",
                path,
                source,
            }
        };
        std::fs::create_dir_all(dir).map_err(io(dir))?;
        let put = |name: &str, text: String| {
            let path = dir.join(name);
            aeuav_io::output::write_atomically(&path, text).map_err(io(&path))
        };
        put(
            "report.json",
            serde_json::to_string_pretty(self).unwrap_or_default(),
        )?;
        put(
            "performance.json",
            serde_json::to_string_pretty(&self.got10k()).unwrap_or_default(),
        )?;
        put("summary.csv", self.summary_csv())?;
        put("sequences.csv", self.sequences_csv())?;
        put("report.md", self.markdown())?;
        self.write_suite_plots(dir)?;
        self.write_iou_plots(&dir.join("iou"))
    }

    /// The three suite plots in `dir`: `success`, `precision`, `norm_precision` (PNG and SVG),
    /// one curve per tracker over the thresholds of [`crate::metrics`], scores as fractions.
    fn write_suite_plots(&self, dir: &Path) -> Result<()> {
        let curves = |curve: fn(&Overall) -> (&[f64], f64), step: f64| -> Vec<Curve<'_>> {
            self.trackers
                .iter()
                .map(|t| {
                    let (values, score) = curve(&t.overall);
                    Curve {
                        name: &t.name,
                        points: values
                            .iter()
                            .enumerate()
                            .map(|(k, &v)| (k as f64 * step, v))
                            .collect(),
                        score,
                    }
                })
                .collect()
        };
        let success = curves(
            |o| (&o.curves.success_curve, o.curves.success_auc / 100.0),
            0.05,
        );
        let precision = curves(
            |o| (&o.curves.precision_curve, o.curves.precision_20 / 100.0),
            1.0,
        );
        let norm_precision = curves(
            |o| {
                (
                    &o.curves.norm_precision_curve,
                    o.curves.norm_precision_02 / 100.0,
                )
            },
            0.01,
        );
        for (name, spec) in [
            ("success", PlotSpec::success(success)),
            ("precision", PlotSpec::precision(precision)),
            ("norm_precision", PlotSpec::norm_precision(norm_precision)),
        ] {
            write_plot(&dir.join(name), &spec)?;
        }
        Ok(())
    }

    /// IoU over time of every sequence, one curve per tracker: `<dir>/<sequence>.png|svg`.
    fn write_iou_plots(&self, dir: &Path) -> Result<()> {
        let Some(first) = self.trackers.first() else {
            return Ok(());
        };
        std::fs::create_dir_all(dir).map_err(|source| EvalError::Io {
            action: "writing",
            path: dir.to_path_buf(),
            source,
        })?;
        for (i, sequence) in first.sequences.iter().enumerate() {
            let series: Vec<(&str, &[(i64, f64)])> = self
                .trackers
                .iter()
                .filter_map(|t| {
                    t.sequences
                        .get(i)
                        .map(|s| (t.name.as_str(), s.scores.per_frame.as_slice()))
                })
                .collect();
            let title = format!("IoU over time: {}", sequence.name);
            write_plot(
                &dir.join(&sequence.name),
                &PlotSpec::iou_over_time(&title, &series),
            )?;
        }
        Ok(())
    }

    /// got10k's `performance.json`: per tracker, `overall` and `seq_wise` curves and scores
    /// (success and precision scores as fractions, as got10k writes them), and speed.
    #[must_use]
    pub fn got10k(&self) -> serde_json::Value {
        let entry = |success: &[f64], precision: &[f64], speed: Option<f64>| {
            serde_json::json!({
                "success_curve": success,
                "precision_curve": precision,
                "success_score": success.iter().sum::<f64>() / success.len().max(1) as f64,
                "precision_score": precision.get(20).copied().unwrap_or(0.0),
                "success_rate": success.get(10).copied().unwrap_or(0.0),
                "speed_fps": speed.unwrap_or(-1.0),
            })
        };
        let mut out = serde_json::Map::new();
        for t in &self.trackers {
            let seq_wise: serde_json::Map<String, serde_json::Value> = t
                .sequences
                .iter()
                .map(|s| {
                    let e = entry(
                        &s.scores.curves.success_curve,
                        &s.scores.curves.precision_curve,
                        s.speed.mean_frame_fps,
                    );
                    (s.name.clone(), e)
                })
                .collect();
            out.insert(
                t.name.clone(),
                serde_json::json!({
                    "overall": entry(&t.overall.curves.success_curve, &t.overall.curves.precision_curve, t.speed.mean_frame_fps),
                    "seq_wise": seq_wise,
                }),
            );
        }
        serde_json::Value::Object(out)
    }

    fn summary_csv(&self) -> String {
        let mut s = String::from(
            "tracker,hz,sequences,sr_auc,pr_20,npr_0.2,np_auc,sr_0.5,test_fps,actual_fps,atq\n",
        );
        for t in &self.trackers {
            let o = &t.overall;
            let _ = writeln!(
                s,
                "{},{},{},{:.4},{:.4},{:.4},{:.4},{:.4},{},{},{}",
                t.name,
                t.hz,
                o.sequences,
                o.curves.success_auc,
                o.curves.precision_20,
                o.curves.norm_precision_02,
                o.curves.norm_precision_auc,
                o.curves.success_rate_50,
                opt(t.speed.test_fps, 1),
                opt(t.speed.actual_fps, 1),
                opt(t.atq, 3)
            );
        }
        s
    }

    fn sequences_csv(&self) -> String {
        let mut s = String::from(
            "tracker,sequence,frames,matched,sr_auc,pr_20,npr_0.2,np_auc,sr_0.5,mean_iou,test_fps,actual_fps,attributes\n",
        );
        for t in &self.trackers {
            for q in &t.sequences {
                let c = &q.scores;
                let _ = writeln!(
                    s,
                    "{},{},{},{},{:.4},{:.4},{:.4},{:.4},{:.4},{:.5},{},{},{}",
                    t.name,
                    q.name,
                    c.frames,
                    c.matched,
                    c.curves.success_auc,
                    c.curves.precision_20,
                    c.curves.norm_precision_02,
                    c.curves.norm_precision_auc,
                    c.curves.success_rate_50,
                    c.mean_iou,
                    opt(q.speed.test_fps, 1),
                    opt(q.speed.actual_fps, 1),
                    q.attributes.join(";")
                );
            }
        }
        s
    }

    /// The Markdown report: overall table, per-attribute table, per-sequence table.
    #[must_use]
    pub fn markdown(&self) -> String {
        let mut s = String::from("# Evaluation\n\n");
        let mut rates: Vec<String> = self.trackers.iter().map(|t| format!("{}", t.hz)).collect();
        rates.dedup();
        let _ = writeln!(
            s,
            "Protocol: `{}` conventions ({:?}); frames at {} Hz; matching {:?}. Scores in %, every sequence weighs the same.\n",
            self.protocol.compat.name(),
            self.protocol,
            rates.join(", "),
            self.matching
        );
        s.push_str(&overall_table(&self.trackers));
        s.push_str("\n## Per attribute (SR-AUC / PR@20)\n\n");
        s.push_str(&attribute_table(&self.trackers));
        s.push_str("\n## Per sequence (SR-AUC)\n\n| sequence |");
        for t in &self.trackers {
            let _ = write!(s, " {} |", t.name);
        }
        s.push_str("\n|---|");
        s.push_str(&"---:|".repeat(self.trackers.len()));
        s.push('\n');
        if let Some(first) = self.trackers.first() {
            for (i, q) in first.sequences.iter().enumerate() {
                let _ = write!(s, "| {} |", q.name);
                for t in &self.trackers {
                    let _ = write!(
                        s,
                        " {} |",
                        opt(t.sequences.get(i).map(|q| q.scores.curves.success_auc), 1)
                    );
                }
                s.push('\n');
            }
        }
        s.push_str("\nPlots: `success.png`, `precision.png`, `norm_precision.png`, and per sequence `iou/<sequence>.png` (each also as `.svg`).\n");
        s
    }
}

/// The overall table, one row per tracker.
#[must_use]
pub fn overall_table(trackers: &[TrackerResult]) -> String {
    let mut s = String::from(
        "| tracker | SR-AUC | PR@20 | NPR@0.2 | NP-AUC | SR@0.5 | Test FPS | Actual FPS | ATQ |\n|---|---:|---:|---:|---:|---:|---:|---:|---:|\n",
    );
    for t in trackers {
        let o = &t.overall;
        let _ = writeln!(
            s,
            "| {} | {:.2} | {:.2} | {:.2} | {:.2} | {:.2} | {} | {} | {} |",
            t.name,
            o.curves.success_auc,
            o.curves.precision_20,
            o.curves.norm_precision_02,
            o.curves.norm_precision_auc,
            o.curves.success_rate_50,
            opt(t.speed.test_fps, 0),
            opt(t.speed.actual_fps, 0),
            opt(t.atq, 2)
        );
    }
    s
}

/// Rows: attributes; columns: trackers; cells `SR-AUC / PR@20 (sequences)`.
#[must_use]
pub fn attribute_table(trackers: &[TrackerResult]) -> String {
    let mut names: Vec<&String> = trackers.iter().flat_map(|t| t.attributes.keys()).collect();
    names.sort();
    names.dedup();
    let mut s = String::from("| attribute |");
    for t in trackers {
        let _ = write!(s, " {} |", t.name);
    }
    s.push_str("\n|---|");
    s.push_str(&"---:|".repeat(trackers.len()));
    s.push('\n');
    for a in names {
        let _ = write!(s, "| {a} |");
        for t in trackers {
            match t.attributes.get(a) {
                Some(o) => {
                    let _ = write!(
                        s,
                        " {:.1} / {:.1} ({}) |",
                        o.curves.success_auc, o.curves.precision_20, o.sequences
                    );
                }
                None => s.push_str(" – |"),
            }
        }
        s.push('\n');
    }
    s
}
