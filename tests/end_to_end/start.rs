//! The start of a track over a city, at every packet rate: rendered scenes where a start used to
//! go wrong. At 200 Hz a 5 ms first packet's façade bursts made a slow target's events look
//! fast, and the start carried the box off; refused, the tracker at rest matched the city
//! 7–10 px off the target and learnt that offset as a velocity (the establishing density
//! ratio now refuses such a match).

use aeuav_sim::output::{ANNOTATOR_NOISE, KEYFRAME_HZ};
use aeuav_sim::render::noisy_keyframes;
use aeuav_sim::{Background, Illumination, MotionGeometry, Scenario, SceneConfig, SceneRenderer};
use aeuav_sim::{SizeClass, Trajectory};
use fsft_core::{EventBuffer, Tracker, TrackerConfig};

/// The first second of `scenario` (scene seed `seed`): its events, and the renderer for its
/// truth.
fn render(scenario: Scenario, seed: u64) -> (EventBuffer, SceneRenderer) {
    let mut renderer = SceneRenderer::new(SceneConfig {
        duration_s: 1.0,
        seed,
        ..SceneConfig::new(scenario)
    })
    .unwrap();
    let mut events = EventBuffer::default();
    while renderer.next_step(&mut events).is_some() {}
    (events, renderer)
}

/// The final and the largest centre error, px, of a track of `events` at `hz`, from the events
/// only, started as `aeuav-cli track --init-from x.keyframes.csv` starts it: from the first of
/// the annotator's noisy keyframes.
fn errors(events: &EventBuffer, renderer: &SceneRenderer, hz: f64) -> (f32, f32) {
    let keyframes = noisy_keyframes(renderer, KEYFRAME_HZ, ANNOTATOR_NOISE.0, ANNOTATOR_NOISE.1);
    let (t0, first) = (keyframes[0].timestamp_micros, keyframes[0].bbox);
    let sensor = fsft_core::SensorGeometry::EVK4_HD;
    let mut tracker = Tracker::new(TrackerConfig::default(), sensor, first).unwrap();
    let (mut last, mut worst) = (0.0f32, 0.0f32);
    for packet in events.packets_at_rate(hz, t0, 1_000_000) {
        let estimate = tracker.process(&packet);
        let truth = renderer.truth_at(packet.end_micros()).bbox;
        last = (estimate.bbox.cx - truth.cx).hypot(estimate.bbox.cy - truth.cy);
        worst = worst.max(last);
    }
    (last, worst)
}

#[test]
fn a_track_started_over_a_city_stays_on_the_target_at_every_packet_rate() {
    let backlit = Scenario {
        geometry: MotionGeometry::Pursuit,
        illumination: Illumination::Backlit,
        background: Background::Urban,
        trajectory: Trajectory::Vertical,
        size: SizeClass::Small,
    };
    let day = Scenario {
        background: Background::Urban,
        ..Scenario::default()
    };
    // `s03` of the plain suite of seed 2 (scene seed 2003), and the pyfsft tests' daylight city.
    for (name, scenario, seed) in [("backlit", backlit, 2003), ("day", day, 5)] {
        let (events, renderer) = render(scenario, seed);
        for hz in [60.0, 120.0, 200.0] {
            let (last, worst) = errors(&events, &renderer, hz);
            assert!(
                last < 6.0 && worst < 15.0,
                "{name} city at {hz} Hz: {last} px at the end, {worst} px at worst"
            );
        }
    }
}
