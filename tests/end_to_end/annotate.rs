//! The annotator on synthetic scenes with exact truth: the B-spline trajectory of noisy 15 fps
//! keyframes is closer to the truth than EV-UAV's piecewise-constant extension, at 30 and 200 Hz,
//! and so are its event labels.

use aeuav_annotate::frames::{DenseTruth, mean_iou};
use aeuav_annotate::{FitOptions, Keyframe, Labeller, PiecewiseConstant, Trajectory, fit};
use aeuav_sim::output::{ANNOTATOR_NOISE, KEYFRAME_HZ};
use aeuav_sim::render::noisy_keyframes;
use aeuav_sim::{Scenario, SceneConfig, SceneRenderer};
use fsft_core::{BoundingBox, EventBuffer};

fn keyframe(t: i64, b: &BoundingBox) -> Keyframe {
    Keyframe::new(t, [b.cx, b.cy, b.w, b.h].map(f64::from))
}

fn scene(trajectory: aeuav_sim::Trajectory, duration_s: f64) -> SceneRenderer {
    let scenario = Scenario {
        trajectory,
        ..Scenario::default()
    };
    SceneRenderer::new(SceneConfig {
        duration_s,
        seed: 21,
        ..SceneConfig::new(scenario)
    })
    .unwrap()
}

fn annotations(renderer: &SceneRenderer) -> Vec<Keyframe> {
    noisy_keyframes(renderer, KEYFRAME_HZ, ANNOTATOR_NOISE.0, ANNOTATOR_NOISE.1)
        .iter()
        .map(|k| keyframe(k.timestamp_micros, &k.bbox))
        .collect()
}

#[test]
fn spline_truth_beats_the_piecewise_constant_baseline() {
    for kind in [
        aeuav_sim::Trajectory::Straight,
        aeuav_sim::Trajectory::Turning,
        aeuav_sim::Trajectory::Lateral,
        aeuav_sim::Trajectory::Vertical,
    ] {
        let renderer = scene(kind, 4.0);
        let keyframes = annotations(&renderer);
        let spline = fit(&keyframes, &FitOptions::default()).unwrap();
        let baseline = PiecewiseConstant::new(&keyframes).unwrap();
        let truth = DenseTruth::new(
            (0..=4_000)
                .map(|ms| {
                    let t = ms * 1_000;
                    keyframe(t, &renderer.truth_at(t).bbox)
                })
                .collect(),
        )
        .unwrap();
        for hz in [30.0, 200.0] {
            let (ours, frames) = mean_iou(&spline, &truth, hz).unwrap().unwrap();
            let (theirs, _) = mean_iou(&baseline, &truth, hz).unwrap().unwrap();
            assert!(
                frames >= (4.0 * hz) as usize,
                "{kind:?} at {hz} Hz: {frames} frames"
            );
            assert!(
                ours > theirs && ours > 0.8,
                "{kind:?} at {hz} Hz: B-spline mean IoU {ours:.4}, piecewise-constant {theirs:.4}"
            );
        }
    }
}

#[test]
fn spline_labels_agree_with_the_exact_labels_better_than_the_baseline() {
    let mut renderer = scene(aeuav_sim::Trajectory::Turning, 2.0);
    let keyframes = annotations(&renderer);
    let spline = fit(&keyframes, &FitOptions::default()).unwrap();
    let baseline = PiecewiseConstant::new(&keyframes).unwrap();
    // The renderer's own labels: the event's pixel centre inside the true box of its step.
    let (mut events, mut exact) = (EventBuffer::default(), Vec::new());
    loop {
        let before = events.len();
        let Some(truth) = renderer.next_step(&mut events) else {
            break;
        };
        let b = truth.bbox;
        exact.extend((before..events.len()).map(|i| {
            let (px, py) = (f32::from(events.x[i]) + 0.5, f32::from(events.y[i]) + 0.5);
            u8::from((px - b.cx).abs() <= b.w / 2.0 && (py - b.cy).abs() <= b.h / 2.0)
        }));
    }
    let score = |trajectory: &dyn Trajectory| {
        let mut labels = vec![0u8; events.len()];
        Labeller::new(trajectory).label(
            &events.x,
            &events.y,
            &events.timestamp_micros,
            &mut labels,
        );
        let (mut tp, mut fp, mut fneg) = (0u32, 0u32, 0u32);
        for (&l, &e) in labels.iter().zip(&exact) {
            match (l, e) {
                (1, 1) => tp += 1,
                (1, 0) => fp += 1,
                (0, 1) => fneg += 1,
                _ => {}
            }
        }
        2.0 * f64::from(tp) / f64::from(2 * tp + fp + fneg)
    };
    let (ours, theirs) = (score(&spline), score(&baseline));
    assert!(
        ours > theirs && ours > 0.85,
        "target-event F1 against the exact labels: B-spline {ours:.4}, piecewise-constant {theirs:.4}"
    );
}
