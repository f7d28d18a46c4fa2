//! `aeuav-eval`: the benchmark evaluator (the AE-UAV paper's section "Experimental Setup").
//!
//! Metrics exactly as the reference toolkits compute them (`../shared/notes/metrics.md`):
//! SR-AUC over 21 IoU thresholds `0, 0.05, …, 1` with strict `IoU > τ` (a perfect tracker scores
//! 20/21 = 95.24 %), PR at 20 px (`error ≤ 20`), NPR at 0.2 and the NP AUC over `[0, 0.5]`; every
//! sequence weighs the same ([`metrics`], [`sequence::Overall`]). The conventions that differ
//! between got10k, pytracking and pysot are explicit ([`Protocol`], [`Compat`]).
//!
//! Predictions meet the ground truth by timestamp ([`Matching`]): the truth is the continuous
//! B-spline of the keyframes or a dense truth table ([`io`]), evaluated at each prediction's own
//! time; frame-indexed `x,y,w,h` results (pytracking, got10k) are read row `k` = frame `k` of
//! the grid. A latency-aware mode scores, at each frame time, the last box the tracker had
//! emitted by then. [`report`] writes JSON, got10k's `performance.json`, CSV, Markdown and the
//! plots (drawn by `aeuav_viz::plot`).
//!
//! Boxes are centre and size in sensor pixels, continuous coordinates (no "+1" pixel
//! convention). An invalid prediction (non-finite, zero or negative size) is a failure under the
//! default protocol.

#![forbid(unsafe_code)] // unsafe lives only in aeuav-io (the EVT 3.0 AVX2 block loop)

pub mod compare;
pub mod error;
pub mod io;
pub mod metrics;
pub mod protocol;
pub mod reliability;
pub mod report;
pub mod results;
pub mod run;
pub mod sequence;
pub mod suite;

pub use compare::{PairedComparison, compare};
pub use error::EvalError;
pub use fsft_core::BoundingBox;
pub use io::{SplineTruth, TrajectoryTruth, TruthTable};
pub use metrics::{PRECISION_THRESHOLD_PX, Rect, SUCCESS_THRESHOLDS};
pub use protocol::{Compat, Protocol};
pub use report::{Report, SequenceResult, Speed, TrackerResult};
pub use results::{SpeedRecord, read_predictions, read_track, write_track};
pub use sequence::{
    Matching, Overall, Prediction, Predictions, SequenceScores, Truth, frame_grid, score_sequence,
};

/// Distance between box centres, pixels; infinite when either box is invalid.
#[must_use]
pub fn center_error(a: &BoundingBox, b: &BoundingBox) -> f64 {
    let (a, b) = (Rect::from(*a), Rect::from(*b));
    if !a.is_valid() || !b.is_valid() {
        return f64::INFINITY;
    }
    a.center_error(&b)
}

/// The success curve: the share of frames with `IoU > τ` for `τ = 0, 0.05, …, 1`.
#[must_use]
pub fn success_curve(ious: &[f64]) -> [f64; SUCCESS_THRESHOLDS] {
    metrics::success_curve(ious)
}

/// Area under the success curve, percent (the mean of the curve × 100).
#[must_use]
pub fn success_auc(ious: &[f64]) -> f64 {
    metrics::auc(&metrics::success_curve(ious))
}

/// Precision at [`PRECISION_THRESHOLD_PX`], percent: the share of frames with centre error ≤ 20 px.
#[must_use]
pub fn precision_at_20(errors_px: &[f64]) -> f64 {
    metrics::precision_curve(errors_px)[20] * 100.0
}

#[cfg(test)]
#[allow(clippy::float_cmp)] // exact zeros and ones are the point of these checks
mod tests {
    use super::*;
    use crate::protocol::Protocol;

    fn b(cx: f32, cy: f32, w: f32, h: f32) -> BoundingBox {
        BoundingBox { cx, cy, w, h }
    }

    fn r(cx: f64, cy: f64, w: f64, h: f64) -> Rect {
        Rect { cx, cy, w, h }
    }

    #[test]
    fn iou_of_known_overlaps() {
        assert!((b(5.0, 5.0, 10.0, 10.0).iou(&b(5.0, 5.0, 10.0, 10.0)) - 1.0).abs() < 1e-12);
        assert!((b(5.0, 5.0, 10.0, 10.0).iou(&b(10.0, 5.0, 10.0, 10.0)) - 1.0 / 3.0).abs() < 1e-9);
        assert_eq!(b(0.0, 0.0, 2.0, 2.0).iou(&b(10.0, 10.0, 2.0, 2.0)), 0.0);
        assert_eq!(b(f32::NAN, 0.0, 2.0, 2.0).iou(&b(0.0, 0.0, 2.0, 2.0)), 0.0);
        assert_eq!(b(0.0, 0.0, 0.0, 2.0).iou(&b(0.0, 0.0, 2.0, 2.0)), 0.0);
    }

    #[test]
    fn a_perfect_tracker_scores_twenty_of_twenty_one() {
        let auc = success_auc(&[1.0; 50]);
        assert!((auc - 2000.0 / 21.0).abs() < 1e-9, "{auc}");
        assert!((precision_at_20(&[0.0, 20.0, 20.5]) - 200.0 / 3.0).abs() < 1e-9);
        assert_eq!(success_auc(&[]), 0.0);
    }

    /// Truth moving right at 1 px per ms from x = 100, 20 × 10 px.
    struct Moving;
    impl Truth for Moving {
        fn span_micros(&self) -> (i64, i64) {
            (0, 1_000_000)
        }
        fn at(&self, t: i64) -> Option<Rect> {
            (0..=1_000_000)
                .contains(&t)
                .then(|| r(100.0 + t as f64 / 1000.0, 50.0, 20.0, 10.0))
        }
    }

    fn exact(times: impl Iterator<Item = i64>) -> Vec<Prediction> {
        times
            .map(|t| Prediction {
                t_micros: t,
                rect: Moving.at(t).expect("inside"),
                latency_micros: Some(500.0),
            })
            .collect()
    }

    fn score(predictions: &Predictions, matching: Matching, compat: Compat) -> SequenceScores {
        let frames = frame_grid(Moving.span_micros(), 100.0);
        score_sequence(
            &Moving,
            &frames,
            predictions,
            r(100.0, 50.0, 20.0, 10.0),
            matching,
            &Protocol::of(compat),
        )
    }

    const MATCH: Matching = Matching::Timestamp {
        tolerance_micros: 5_000,
    };

    #[test]
    fn predictions_meet_the_truth_by_timestamp_at_their_own_time() {
        // Off the grid by 3 ms, in reverse order: still perfect, scored at their own times.
        let mut p = exact((1..=100).map(|k| k * 10_000 - 3_000));
        p.reverse();
        let s = score(&Predictions::Timestamped(p), MATCH, Compat::Aeuav);
        assert_eq!((s.frames, s.matched), (101, 100));
        assert!(
            (s.curves.success_auc - 2000.0 / 21.0).abs() < 1e-9,
            "{}",
            s.curves.success_auc
        );
        // At 50 Hz on a 100 Hz grid: odd frames are 10 ms from any prediction and fail.
        let sparse = exact((1..=50).map(|k| k * 20_000));
        let s = score(&Predictions::Timestamped(sparse), MATCH, Compat::Aeuav);
        assert_eq!(s.matched, 50);
        assert!(
            (s.curves.precision_20 - 5100.0 / 101.0).abs() < 1e-9,
            "{}",
            s.curves.precision_20
        );
    }

    #[test]
    fn a_sequence_shorter_than_its_truth_fails_the_rest() {
        let half = exact((1..=50).map(|k| k * 10_000));
        let s = score(&Predictions::Timestamped(half), MATCH, Compat::Aeuav);
        assert!((s.curves.success_curve[0] - 51.0 / 101.0).abs() < 1e-12);
        let empty = score(&Predictions::Timestamped(Vec::new()), MATCH, Compat::Aeuav);
        assert!(
            (empty.curves.success_curve[0] - 1.0 / 101.0).abs() < 1e-12,
            "only the initial frame"
        );
        let rows = score(&Predictions::FrameIndexed(Vec::new()), MATCH, Compat::Aeuav);
        assert_eq!(rows.matched, 0);
    }

    #[test]
    fn nan_and_zero_size_predictions_follow_the_protocol() {
        let mut p = exact((1..=100).map(|k| k * 10_000));
        p[9].rect.cx = f64::NAN;
        p[19].rect.w = 0.0;
        let timed = Predictions::Timestamped(p);
        let ours = score(&timed, MATCH, Compat::Aeuav);
        assert!(
            (ours.curves.success_curve[0] - 99.0 / 101.0).abs() < 1e-12,
            "both fail"
        );
        assert!((ours.curves.precision_curve[0] - 99.0 / 101.0).abs() < 1e-12);
        // got10k: NaN fails every comparison, a zero-size box keeps its centre.
        let got10k = score(&timed, MATCH, Compat::Got10k);
        assert!((got10k.curves.success_curve[0] - 99.0 / 101.0).abs() < 1e-12);
        assert!((got10k.curves.precision_curve[0] - 100.0 / 101.0).abs() < 1e-12);
        // pytracking: the zero-size box becomes the previous one (10 px behind: IoU 1/3).
        let pytracking = score(&timed, MATCH, Compat::Pytracking);
        assert!((pytracking.curves.success_curve[6] - 100.0 / 101.0).abs() < 1e-12);
        assert!((pytracking.curves.success_curve[7] - 99.0 / 101.0).abs() < 1e-12);
    }

    #[test]
    fn invalid_truth_counts_as_each_toolkit_counts_it() {
        // Truth starting left of the view (x < 0): invalid for pytracking and pysot.
        struct Left;
        impl Truth for Left {
            fn span_micros(&self) -> (i64, i64) {
                (0, 90_000)
            }
            fn at(&self, t: i64) -> Option<Rect> {
                Some(r(-5.0 + t as f64 / 10_000.0 * 4.0, 50.0, 20.0, 10.0))
            }
        }
        let frames = frame_grid(Left.span_micros(), 100.0);
        let p: Vec<Prediction> = frames
            .iter()
            .map(|&t| Prediction {
                t_micros: t,
                rect: Left.at(t).expect("inside"),
                latency_micros: None,
            })
            .collect();
        let run = |c| {
            score_sequence(
                &Left,
                &frames,
                &Predictions::Timestamped(p.clone()),
                r(0.0, 0.0, 1.0, 1.0),
                MATCH,
                &Protocol::of(c),
            )
        };
        // x = cx - 10 > 0 from cx > 10: frames 4..=9 (cx = 11, 15, …) are valid, 0..=3 are not.
        let (ours, got10k, pysot) = (run(Compat::Aeuav), run(Compat::Got10k), run(Compat::Pysot));
        assert!(
            (ours.curves.success_curve[0] - 0.6).abs() < 1e-12
                && (ours.curves.precision_curve[0] - 0.6).abs() < 1e-12
        );
        assert_eq!(
            ours.curves.norm_precision_curve[0], 1.0,
            "pytracking: invalid frames hit in NP"
        );
        assert_eq!(got10k.curves.success_curve[0], 1.0);
        // pysot: success misses; precision hits unless the centre is left of 0.5 px.
        assert!((pysot.curves.success_curve[0] - 0.6).abs() < 1e-12);
        assert_eq!(pysot.curves.precision_curve[0], 1.0);
    }

    #[test]
    fn boxes_partly_outside_the_image_are_scored_as_they_are() {
        struct Fixed(Rect);
        impl Truth for Fixed {
            fn span_micros(&self) -> (i64, i64) {
                (0, 10_000)
            }
            fn at(&self, _: i64) -> Option<Rect> {
                Some(self.0)
            }
        }
        // A prediction hanging 10 px over the left edge (x from -10) against truth at the edge:
        // no clipping to the image (got10k's OTB and pytracking do not clip either).
        let truth = r(10.0, 50.0, 20.0, 10.0);
        let over = r(0.0, 50.0, 20.0, 10.0);
        assert!((over.iou(&truth) - 1.0 / 3.0).abs() < 1e-12);
        assert!((over.center_error(&truth) - 10.0).abs() < 1e-12);
        let frames = [0, 10_000];
        let p = Predictions::FrameIndexed(vec![truth, over]);
        let s = score_sequence(
            &Fixed(truth),
            &frames,
            &p,
            truth,
            MATCH,
            &Protocol::of(Compat::Got10k),
        );
        assert!(
            (s.curves.success_curve[6] - 1.0).abs() < 1e-12
                && (s.curves.success_curve[7] - 0.5).abs() < 1e-12
        );
    }

    #[test]
    fn normalized_precision_matches_the_pytracking_definition() {
        // Oracle: error / truth size per axis, Euclidean norm, thresholds k/100, ≤.
        let truth = r(100.0, 100.0, 40.0, 20.0);
        let preds = [
            r(104.0, 100.0, 40.0, 20.0),
            r(100.0, 103.0, 40.0, 20.0),
            r(110.0, 106.0, 40.0, 20.0),
        ];
        let nce: Vec<f64> = preds
            .iter()
            .map(|p| p.normalized_center_error(&truth, false))
            .collect();
        assert!((nce[0] - 0.1).abs() < 1e-12 && (nce[1] - 0.15).abs() < 1e-12);
        assert!((nce[2] - (0.25f64.powi(2) + 0.3f64.powi(2)).sqrt()).abs() < 1e-12);
        let curve = metrics::norm_precision_curve(&nce);
        assert_eq!(
            (curve[9], curve[10], curve[15], curve[20], curve[40]),
            (0.0, 1.0 / 3.0, 2.0 / 3.0, 2.0 / 3.0, 1.0)
        );
    }

    #[test]
    fn latency_aware_scoring_uses_what_was_out_by_then() {
        // Exact boxes that take 15 ms: at each frame the box out is 2 frames old (20 px behind).
        let mut p = exact((1..=100).map(|k| k * 10_000));
        for q in &mut p {
            q.latency_micros = Some(15_000.0);
        }
        let timed = Predictions::Timestamped(p);
        let on_time = score(&timed, MATCH, Compat::Aeuav);
        let aware = score(
            &timed,
            Matching::LatencyAware {
                default_latency_micros: 0.0,
            },
            Compat::Aeuav,
        );
        assert!(on_time.curves.success_auc > 95.0);
        assert!(aware.curves.success_auc < on_time.curves.success_auc);
        assert!(
            (aware.curves.precision_curve[20] - 1.0).abs() < 1e-12
                && aware.curves.precision_curve[19] < 0.1
        );
    }

    #[test]
    fn paired_comparison_pairs_by_name_and_counts_wins() {
        // Boxes `offset` px right of the truth.
        let seq = |name: &str, offset: f64| {
            let mut predictions = exact((1..=100).map(|k| k * 10_000));
            for p in &mut predictions {
                p.rect.cx += offset;
            }
            SequenceResult {
                name: name.into(),
                attributes: vec![],
                scores: score(&Predictions::Timestamped(predictions), MATCH, Compat::Aeuav),
                speed: Speed::default(),
            }
        };
        let a = TrackerResult::new(
            "A",
            100.0,
            vec![seq("s0", 0.0), seq("s1", 0.0), seq("s2", 0.0)],
        );
        // B is 8 px off on s0 and s2, matches A on s1, and has a sequence A lacks.
        let b = TrackerResult::new(
            "B",
            100.0,
            vec![
                seq("s2", 8.0),
                seq("s1", 0.0),
                seq("s0", 8.0),
                seq("s9", 0.0),
            ],
        );
        let c = compare(&a, &b).expect("shared sequences");
        assert_eq!((c.sequences, c.wins, c.losses, c.ties), (3, 2, 0, 1));
        let lag =
            a.sequences[0].scores.curves.success_auc - b.sequences[2].scores.curves.success_auc;
        assert!(
            lag > 1.0,
            "an 8 px offset on a 20 px box costs score: {lag}"
        );
        assert!((c.mean_difference - 2.0 * lag / 3.0).abs() < 1e-9);
        assert!(c.interval_95.0 >= 0.0 && c.interval_95.1 <= lag + 1e-9);
        assert!((c.sign_test_p - 0.5).abs() < 1e-12, "2 wins of 2: p = 2/4");
        let reverse = compare(&b, &a).expect("shared sequences");
        assert!((reverse.mean_difference + c.mean_difference).abs() < 1e-12);
        assert_eq!((reverse.wins, reverse.losses), (0, 2));
        let alone = TrackerResult::new("D", 100.0, vec![seq("s7", 0.0)]);
        assert!(compare(&a, &alone).is_none());
    }

    #[test]
    fn reports_write_every_file_and_plots_of_the_right_size() {
        let dir = tempfile::tempdir().expect("temp dir");
        let seq = |name: &str, shift: i64| SequenceResult {
            name: name.into(),
            attributes: vec!["pursuit".into()],
            scores: score(
                &Predictions::Timestamped(exact((1..=100).map(|k| k * 10_000 - shift))),
                MATCH,
                Compat::Aeuav,
            ),
            speed: Speed::from_latencies(&[500.0, 1000.0]),
        };
        let a = TrackerResult::new("A", 100.0, vec![seq("s0", 0), seq("s1", 0)]);
        let b = TrackerResult::new("B", 100.0, vec![seq("s0", 4_000), seq("s1", 4_000)]);
        assert!((a.speed.test_fps.expect("timed") - 2000.0 / 1.5).abs() < 1e-9);
        let report = Report {
            protocol: Protocol::of(Compat::Aeuav),
            matching: MATCH,
            trackers: vec![a, b],
        };
        report.write(dir.path()).expect("written");
        for name in [
            "report.json",
            "performance.json",
            "summary.csv",
            "sequences.csv",
            "report.md",
            "success.svg",
            "precision.png",
            "norm_precision.png",
        ] {
            assert!(dir.path().join(name).exists(), "{name}");
        }
        let png = image::open(dir.path().join("success.png")).expect("a PNG");
        assert_eq!((png.width(), png.height()), (800, 600));
        let perf: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(dir.path().join("performance.json")).expect("read"),
        )
        .expect("json");
        assert!(
            (perf["A"]["overall"]["success_score"]
                .as_f64()
                .expect("score")
                - 20.0 / 21.0)
                .abs()
                < 1e-9
        );
        assert_eq!(
            perf["B"]["seq_wise"]["s1"]["precision_curve"]
                .as_array()
                .map(Vec::len),
            Some(51)
        );
        let md = std::fs::read_to_string(dir.path().join("report.md")).expect("read");
        assert!(
            md.contains("| pursuit |") && md.contains("| A | 95.24 |"),
            "{md}"
        );
    }
}
