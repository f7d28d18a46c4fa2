//! The moving-square scene stays locked, and the tracker is `Send`.

use fsft_core::synthetic::MovingSquare;
use fsft_core::{EventBuffer, TrackStatus, Tracker, TrackerConfig, Variant};

fn track(
    config: TrackerConfig,
    scene: &MovingSquare,
    duration_micros: i64,
    hz: f64,
) -> Vec<(i64, f32)> {
    let mut events = EventBuffer::default();
    scene.render(duration_micros, &mut events);
    let mut tracker = Tracker::new(config, scene.sensor, scene.truth_at(0)).expect("valid");
    let mut errors = Vec::new();
    for packet in events.packets_at_rate(hz, 0, duration_micros) {
        let estimate = tracker.process(&packet);
        let t1 = packet.end_micros();
        let truth = scene.truth_at(t1);
        if estimate.status != TrackStatus::Initializing {
            errors.push((
                t1,
                (estimate.bbox.cx - truth.cx).hypot(estimate.bbox.cy - truth.cy),
            ));
        }
    }
    errors
}

#[test]
fn the_full_fast_path_keeps_a_moving_square() {
    let scene = MovingSquare::default();
    let errors = track(TrackerConfig::default(), &scene, 1_500_000, 120.0);
    let late: Vec<f32> = errors
        .iter()
        .filter(|(t, _)| *t > 500_000)
        .map(|&(_, e)| e)
        .collect();
    let mean = late.iter().sum::<f32>() / late.len() as f32;
    // The occupancy window stands for its middle time: a lag of about speed × window / 2
    // (323 px/s × 6 ms ≈ 2 px) is expected.
    assert!(
        mean < 4.0,
        "mean centre error {mean} px over the last second"
    );
    assert!(
        late.iter().all(|&e| e < 8.0),
        "max error {:?}",
        late.iter().copied().fold(0.0f32, f32::max)
    );
}

#[test]
fn every_ablation_runs() {
    let scene = MovingSquare::default();
    for variant in Variant::ALL {
        let errors = track(TrackerConfig::variant(variant), &scene, 300_000, 60.0);
        assert!(!errors.is_empty(), "{}", variant.name());
    }
}

#[test]
fn tracker_is_send() {
    fn assert_send<T: Send>() {}
    assert_send::<Tracker>();
}
