//! The pieces of the `--json` summaries that several commands share (`eval`, `bench`); each
//! command's own shape is beside its `run`, all of them in `docs/CLI.md`.

use serde::Serialize;

/// One tracker's overall scores, in `eval --json` and `bench --json`: the means over the
/// sequences, in %, as the tables print them.
#[derive(Debug, Serialize)]
pub struct TrackerScores {
    /// The tracker's name (`bench`: `FSFT @ 60 Hz` and the like).
    pub name: String,
    /// Evaluation frame rate, Hz.
    pub hz: f64,
    /// Sequences averaged.
    pub sequences: usize,
    /// Success AUC over 21 IoU thresholds, %.
    pub sr_auc: f64,
    /// Success rate at IoU 0.5, %.
    pub sr_50: f64,
    /// Precision at 20 px, %.
    pub pr_20: f64,
    /// Normalized precision at 0.2, %.
    pub npr_02: f64,
    /// Normalized precision AUC over [0, 0.5], %.
    pub np_auc: f64,
    /// Tracker-only frames per second, when timed.
    pub test_fps: Option<f64>,
    /// File bytes to boxes, frames per second, when timed.
    pub actual_fps: Option<f64>,
    /// SR-AUC × log₃₀(Actual FPS), when the actual FPS is known.
    pub atq: Option<f64>,
}

impl From<&aeuav_eval::TrackerResult> for TrackerScores {
    fn from(r: &aeuav_eval::TrackerResult) -> Self {
        let c = &r.overall.curves;
        Self {
            name: r.name.clone(),
            hz: r.hz,
            sequences: r.overall.sequences,
            sr_auc: c.success_auc,
            sr_50: c.success_rate_50,
            pr_20: c.precision_20,
            npr_02: c.norm_precision_02,
            np_auc: c.norm_precision_auc,
            test_fps: r.speed.test_fps,
            actual_fps: r.speed.actual_fps,
            atq: r.atq,
        }
    }
}
