//! The moving-square scene stays locked, and the tracker is `Send`.

use fsft_core::synthetic::MovingSquare;
use fsft_core::{
    BoundingBox, Estimate, EventBuffer, Point2, TrackStatus, Tracker, TrackerConfig, Variant,
};

fn track(
    config: TrackerConfig,
    scene: &MovingSquare,
    duration_micros: i64,
    hz: f64,
) -> Vec<(i64, f32)> {
    estimates(config, scene, duration_micros, hz)
        .into_iter()
        .filter(|e| e.status != TrackStatus::Initializing)
        .map(|e| {
            let truth = scene.truth_at(e.timestamp_micros);
            let error = (e.bbox.cx - truth.cx).hypot(e.bbox.cy - truth.cy);
            (e.timestamp_micros, error)
        })
        .collect()
}

/// Every estimate over `duration_micros` of `scene` at `hz` (each stamped with its packet's
/// end).
fn estimates(
    config: TrackerConfig,
    scene: &MovingSquare,
    duration_micros: i64,
    hz: f64,
) -> Vec<Estimate> {
    let mut events = EventBuffer::default();
    scene.render(duration_micros, &mut events);
    let mut tracker = Tracker::new(config, scene.sensor, scene.truth_at(0)).expect("valid");
    events
        .packets_at_rate(hz, 0, duration_micros)
        .map(|packet| tracker.process(&packet))
        .collect()
}

#[test]
fn the_full_fast_path_keeps_a_moving_square() {
    let scene = MovingSquare::default();
    let errors = track(TrackerConfig::default(), &scene, 1_500_000, 120.0);
    let (mean, worst) = mean_and_worst_after(&errors, 500_000);
    // The occupancy window stands for its middle time: a lag of about speed × window / 2
    // (323 px/s × 6 ms ≈ 2 px) is expected.
    assert!(
        mean < 4.0,
        "mean centre error {mean} px over the last second"
    );
    assert!(worst < 8.0, "max error {worst} px");
}

/// The mean and the largest centre error after `micros`.
fn mean_and_worst_after(errors: &[(i64, f32)], micros: i64) -> (f32, f32) {
    let late: Vec<f32> = errors
        .iter()
        .filter(|(t, _)| *t > micros)
        .map(|&(_, e)| e)
        .collect();
    let mean = late.iter().sum::<f32>() / late.len() as f32;
    (mean, late.iter().copied().fold(0.0f32, f32::max))
}

#[test]
fn a_large_square_is_kept_with_coarse_patches_as_with_fine_ones() {
    // A 60 px square: its 90 px patch is wider than the default largest FFT (64), so the
    // patch is sampled every 2 px (48 samples); with a largest FFT of 128 it is not.
    let scene = MovingSquare {
        side_px: 60.0,
        ..MovingSquare::default()
    };
    let coarse = TrackerConfig::default();
    let tracker = Tracker::new(coarse.clone(), scene.sensor, scene.truth_at(0)).expect("valid");
    assert_eq!((tracker.patch_bin(), tracker.patch_samples()), (2, 48));
    let mut fine = TrackerConfig::default();
    fine.fast_path.max_fft_size = 128;
    let tracker = Tracker::new(fine.clone(), scene.sensor, scene.truth_at(0)).expect("valid");
    assert_eq!((tracker.patch_bin(), tracker.patch_samples()), (1, 96));
    for (name, config) in [("coarse", coarse), ("fine", fine)] {
        let errors = track(config, &scene, 1_000_000, 120.0);
        let (mean, worst) = mean_and_worst_after(&errors, 300_000);
        assert!(mean < 4.0, "{name}: mean centre error {mean} px");
        assert!(worst < 10.0, "{name}: max error {worst} px");
    }
}

#[test]
fn a_square_is_kept_on_a_budget_of_events_near_it() {
    // Budgets far below the scene's events near the target: each packet feeds an even
    // subsample, each activation its newest events; the estimates stay as good.
    let scene = MovingSquare {
        side_px: 60.0,
        ..MovingSquare::default()
    };
    let mut config = TrackerConfig::default();
    config.fast_path.max_events_near_target = 256;
    config.slow_path.max_accumulated_events = 256;
    let mut events = EventBuffer::default();
    scene.render(1_000_000, &mut events);
    let mut tracker = Tracker::new(config.clone(), scene.sensor, scene.truth_at(0)).expect("valid");
    let (mut skipped, mut accumulated) = (0, 0);
    for packet in events.packets_at_rate(120.0, 0, 1_000_000) {
        tracker.process(&packet);
        let d = tracker.diagnostics();
        let f = d.filter;
        assert_eq!(
            (f.accepted + f.repeated + f.reactivated + f.outside + f.skipped) as usize,
            packet.len(),
            "every event counted once"
        );
        skipped += f.skipped;
        if let Some(c) = d.correction {
            assert!(c.stats.events <= 256, "{c:?}");
            accumulated = accumulated.max(c.stats.events);
        }
    }
    assert!(
        skipped > 0 && accumulated == 256,
        "{skipped} skipped, {accumulated}"
    );
    let errors = track(config, &scene, 1_000_000, 120.0);
    let (mean, worst) = mean_and_worst_after(&errors, 300_000);
    assert!(
        mean < 4.0,
        "mean centre error {mean} px ({skipped} skipped)"
    );
    assert!(worst < 10.0, "max error {worst} px");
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

/// IoU of the last estimate of each packet after `from_micros`, averaged.
fn late_iou(
    config: TrackerConfig,
    scene: &MovingSquare,
    init: fsft_core::BoundingBox,
    from_micros: i64,
) -> f64 {
    late_iou_with_margin(config, scene, init, from_micros, 1.0, 120.0)
}

/// [`late_iou`] against the truth's box grown `margin` times about its centre.
fn late_iou_with_margin(
    config: TrackerConfig,
    scene: &MovingSquare,
    init: fsft_core::BoundingBox,
    from_micros: i64,
    margin: f32,
    hz: f64,
) -> f64 {
    let duration = 1_500_000;
    let mut events = EventBuffer::default();
    scene.render(duration, &mut events);
    let mut tracker = Tracker::new(config, scene.sensor, init).expect("valid");
    let mut ious = Vec::new();
    for packet in events.packets_at_rate(hz, 0, duration) {
        let estimate = tracker.process(&packet);
        if packet.end_micros() > from_micros {
            let truth = grown(scene.truth_at(packet.end_micros()), margin);
            ious.push(estimate.bbox.iou(&truth));
        }
    }
    ious.iter().sum::<f64>() / ious.len() as f64
}

/// `b` grown `factor` times about its centre.
fn grown(b: fsft_core::BoundingBox, factor: f32) -> fsft_core::BoundingBox {
    fsft_core::BoundingBox {
        w: b.w * factor,
        h: b.h * factor,
        ..b
    }
}

/// The truth at the start, 1.45 times too large each way.
fn oversized_start(scene: &MovingSquare) -> fsft_core::BoundingBox {
    grown(scene.truth_at(0), 1.45)
}

/// The default scene, its oversized start, and the default configuration with drift awareness
/// off: the slow pathway is then the only one that can correct the size.
fn oversized_for_the_slow_pathway() -> (MovingSquare, fsft_core::BoundingBox, TrackerConfig) {
    let scene = MovingSquare::default();
    let init = oversized_start(&scene);
    let mut config = TrackerConfig::default();
    config.ablation.drift_awareness = false;
    (scene, init, config)
}

#[test]
fn the_slow_pathway_corrects_a_wrong_initial_size() {
    // Drift awareness sizes the box from the target's events too: off here (the next test
    // checks the other).
    let (scene, init, base) = oversized_for_the_slow_pathway();
    let with = late_iou(base.clone(), &scene, init, 800_000);
    let without = late_iou(
        base.with_variant(Variant::WithoutCorrection),
        &scene,
        init,
        800_000,
    );
    // The box stays 1.45 times too large without correction: IoU at most 1/1.45² ≈ 0.48.
    assert!(without < 0.5, "without correction {without}");
    assert!(
        with > 0.65 && with > without + 0.15,
        "with {with}, without {without}"
    );
}

#[test]
fn drift_awareness_sizes_the_box_from_the_target_events() {
    let scene = MovingSquare::default();
    let init = oversized_start(&scene);
    // Without the slow pathway, the extent of the target's events alone brings the box to size
    // when it is taken as the box (no calibration: the next test has it).
    let mut config = TrackerConfig::variant(Variant::WithoutCorrection);
    config.evidence.extent_calibration_micros = 0;
    let sized = late_iou(config.clone(), &scene, init, 800_000);
    config.ablation.drift_awareness = false;
    let fixed_size = late_iou(config, &scene, init, 800_000);
    assert!(
        sized > 0.65 && fixed_size < 0.5,
        "with drift awareness {sized}, without {fixed_size}"
    );
}

/// The late IoU of a box drawn 1.3 times the square whose edges fire, with the calibration
/// (ratio clamp 1.5, so that 1.3 is learnt) and with `other` changing that configuration, at
/// `hz`.
fn calibrated_and_other(other: fn(&mut TrackerConfig), hz: f64) -> (f64, f64) {
    let margin = 1.3;
    let scene = MovingSquare::default();
    let init = grown(scene.truth_at(0), margin);
    let mut calibrated = TrackerConfig::variant(Variant::WithoutCorrection);
    calibrated.evidence.max_extent_ratio = 1.5;
    let mut changed = calibrated.clone();
    other(&mut changed);
    (
        late_iou_with_margin(calibrated, &scene, init, 800_000, margin, hz),
        late_iou_with_margin(changed, &scene, init, 800_000, margin, hz),
    )
}

#[test]
fn the_box_keeps_its_initial_relation_to_the_target_events() {
    // What the events show of a target is not its box: a night target's lights span less
    // than its body. Here the box is 1.3 times the square whose edges fire. Taken as the box,
    // the extent shrinks the box to the square; calibrated on the first extents, it keeps the
    // initial box's relation to them.
    let (with, without) = calibrated_and_other(|c| c.evidence.extent_calibration_micros = 0, 120.0);
    // The square inside a box 1.3 times its side has an IoU of 1/1.3² ≈ 0.59.
    assert!(without < 0.75, "extent taken as the box: {without}");
    assert!(
        with > 0.85 && with > without + 0.1,
        "calibrated {with}, taken as the box {without}"
    );
}

#[test]
fn the_calibration_learns_at_a_slow_packet_rate_too() {
    // At 30 Hz the third measurement ends at 100 ms: a span in time alone closes before any
    // extent counts and leaves the ratio at 1; the span of at least six packets holds two.
    let (with, without) =
        calibrated_and_other(|c| c.evidence.extent_calibration_min_packets = 0, 30.0);
    assert!(without < 0.75, "span in time only: {without}");
    assert!(
        with > 0.8 && with > without + 0.1,
        "at least six packets {with}, in time only {without}"
    );
}

#[test]
fn a_too_large_initial_box_keeps_at_most_the_clamped_margin() {
    // The other side of the calibration: a box drawn 1.45 times too large is taken as a margin
    // the user wants, but only up to `max_extent_ratio` (1.2) of what the events show; with the
    // calibration off the extent brings it to the target's size.
    let scene = MovingSquare::default();
    let init = oversized_start(&scene);
    let by_default = late_iou(TrackerConfig::default(), &scene, init, 800_000);
    let mut off = TrackerConfig::default();
    off.evidence.extent_calibration_micros = 0;
    let taken_as_box = late_iou(off, &scene, init, 800_000);
    // A box 1.2 times the square has an IoU of 1/1.2² ≈ 0.69 with it; 1.45 times, 0.48.
    assert!(
        by_default > 0.55 && by_default < 0.75,
        "calibrated: {by_default}"
    );
    assert!(
        taken_as_box > 0.75,
        "extent taken as the box: {taken_as_box}"
    );
}

#[test]
fn a_lost_target_is_reacquired_by_the_slow_pathway() {
    // The square flies for 0.4 s, vanishes for 0.7 s (longer than `lost_after_packets`), then
    // reappears 90 px further on (beyond the fast path's largest search radius) and flies on.
    let first = MovingSquare {
        noise_events_per_sec: 5_000.0,
        ..MovingSquare::default()
    };
    let gap_start = 400_000;
    let gap_end = 1_100_000;
    let end_of_first = first.truth_at(gap_start);
    let second = MovingSquare {
        start_center_in_sensor: Point2::new(end_of_first.cx + 90.0, end_of_first.cy),
        seed: 99,
        ..first
    };
    let mut events = EventBuffer::default();
    first.render(gap_start, &mut events);
    let mut later = EventBuffer::default();
    second.render(900_000, &mut later);
    for e in later.as_packet().iter() {
        events.push(fsft_core::Event {
            timestamp_micros: e.timestamp_micros + gap_end,
            ..e
        });
    }
    let mut tracker =
        Tracker::new(TrackerConfig::default(), first.sensor, first.truth_at(0)).expect("valid");
    let mut lost = false;
    let mut errors = Vec::new();
    for packet in events.packets_at_rate(120.0, 0, 2_000_000) {
        let estimate = tracker.process(&packet);
        lost |= estimate.status == TrackStatus::Lost;
        let t = packet.end_micros();
        if t > gap_end + 500_000 {
            let truth = second.truth_at(t - gap_end);
            errors.push((estimate.bbox.cx - truth.cx).hypot(estimate.bbox.cy - truth.cy));
        }
    }
    assert!(lost, "the gap is long enough to lose the target");
    let worst = errors.iter().copied().fold(0.0f32, f32::max);
    assert!(worst < 6.0, "worst error {worst} px after re-acquisition");
}

/// A 12 px square at 6,000 px/s along x: it crosses its own side in 2 ms.
fn fast_square() -> MovingSquare {
    MovingSquare {
        side_px: 12.0,
        start_center_in_sensor: Point2::new(100.0, 360.0),
        velocity_px_per_sec: fsft_core::Velocity::new(6000.0, 0.0),
        step_micros: 50,
        ..MovingSquare::default()
    }
}

#[test]
fn a_fast_square_is_kept_at_1_khz_with_the_window_following_its_speed() {
    // 6,000 px/s: it crosses its own 12 px in 2 ms. The constant 12 ms window smears it over
    // 72 px and the centroid lags by about 36 px; the window that follows the speed (half a
    // side of motion, 1 ms) keeps it.
    let scene = fast_square();
    let duration = 150_000;
    let adapted = track(TrackerConfig::default(), &scene, duration, 1000.0);
    let constant = track(
        TrackerConfig::variant(Variant::WithoutSpeedAdaptation),
        &scene,
        duration,
        1000.0,
    );
    let (mean, worst) = mean_and_worst_after(&adapted, 50_000);
    let (constant_mean, _) = mean_and_worst_after(&constant, 50_000);
    assert!(
        mean < 4.0 && worst < 10.0,
        "adapted: mean {mean} px, worst {worst} px"
    );
    assert!(
        constant_mean > 3.0 * mean,
        "the constant window should lag: {constant_mean} px against {mean} px"
    );
}

#[test]
fn a_target_that_leaves_its_initial_box_within_the_first_packet_is_followed() {
    // An 8 px square at 12,000 px/s, given at the first packet's start, with a first packet
    // of 2 ms: by its end the square is 24 px (three sides) from the box, and no template can
    // be cut there. The next packet looks where the events' velocity took it.
    let scene = MovingSquare {
        side_px: 8.0,
        start_center_in_sensor: Point2::new(100.0, 360.0),
        velocity_px_per_sec: fsft_core::Velocity::new(12_000.0, 0.0),
        step_micros: 20,
        ..MovingSquare::default()
    };
    let duration = 60_000;
    let mut events = EventBuffer::default();
    scene.render(duration, &mut events);
    let mut tracker =
        Tracker::new(TrackerConfig::default(), scene.sensor, scene.truth_at(0)).expect("valid");
    let first_end = 2000;
    let n = events.timestamp_micros.partition_point(|&t| t < first_end);
    let first = events.packet(0..n, 0, first_end);
    let mut errors = Vec::new();
    for packet in std::iter::once(first).chain(events.packets_at_rate(1000.0, first_end, duration))
    {
        let estimate = tracker.process(&packet);
        let truth = scene.truth_at(packet.end_micros());
        if estimate.status == TrackStatus::Tracking {
            let error = (estimate.bbox.cx - truth.cx).hypot(estimate.bbox.cy - truth.cy);
            errors.push((packet.end_micros(), error));
        }
    }
    let (mean, worst) = mean_and_worst_after(&errors, 10_000);
    assert!(
        errors.len() > 40 && mean < 3.0 && worst < 8.0,
        "{} tracking packets, mean {mean} px, worst {worst} px",
        errors.len()
    );
}

/// The target square (24 px, 60 px/s), and a look-alike of side `side` px with no background
/// noise of its own whose closest approach, at 1 s, is `miss` px below the target's centre,
/// moving `speed` px/s along x: the two scenes' events merged in time order.
fn crossing_scene_with(miss: f32, side: f32, speed: f32) -> (MovingSquare, EventBuffer, i64) {
    let target = MovingSquare {
        start_center_in_sensor: Point2::new(400.0, 360.0),
        velocity_px_per_sec: fsft_core::Velocity::new(60.0, 0.0),
        ..MovingSquare::default()
    };
    let look_alike = MovingSquare {
        side_px: side,
        start_center_in_sensor: Point2::new(460.0 - speed, 360.0 + miss),
        velocity_px_per_sec: fsft_core::Velocity::new(speed, 0.0),
        noise_events_per_sec: 0.0,
        seed: 2,
        ..MovingSquare::default()
    };
    let duration = 1_800_000;
    let (mut a, mut b) = (EventBuffer::default(), EventBuffer::default());
    target.render(duration, &mut a);
    look_alike.render(duration, &mut b);
    let mut all: Vec<_> = a.as_packet().iter().chain(b.as_packet().iter()).collect();
    all.sort_by_key(|e| e.timestamp_micros);
    let mut events = EventBuffer::default();
    for e in all {
        events.push(e);
    }
    (target, events, duration)
}

/// The centre error at the end of the crossing scene.
fn crossing_scene() -> (MovingSquare, EventBuffer, i64) {
    crossing_scene_with(32.0, 40.0, 300.0)
}

fn final_error(config: TrackerConfig) -> f32 {
    final_error_in(config, crossing_scene())
}

/// The centre error at the end of a scene (its target, its events and its length, µs) tracked
/// at 60 Hz.
fn final_error_in(
    config: TrackerConfig,
    (scene, events, duration): (MovingSquare, EventBuffer, i64),
) -> f32 {
    let mut tracker = Tracker::new(config, scene.sensor, scene.truth_at(0)).expect("valid");
    let mut last = None;
    for packet in events.packets_at_rate(60.0, 0, duration) {
        last = Some(tracker.process(&packet));
    }
    let last = last.expect("packets");
    let truth = scene.truth_at(last.timestamp_micros);
    (last.bbox.cx - truth.cx).hypot(last.bbox.cy - truth.cy)
}

#[test]
fn a_look_alike_that_crosses_near_the_target_does_not_take_the_track() {
    // A 40 px look-alike whose edge grazes the target's at 300 px/s. Without the gate the
    // refinement follows its larger mass; with it the measurements that jump to it are sought
    // again from the prediction. (A look-alike that overlaps the target for longer, crossing at
    // 160 px/s, takes the track with the gate too: the gate holds identity through a pass, not
    // through an occlusion.)
    let kept = final_error(TrackerConfig::default());
    assert!(
        kept < 6.0,
        "with the identity gate: {kept} px from the target at the end"
    );
    let taken = final_error(TrackerConfig::variant(Variant::WithoutIdentity));
    assert!(
        taken > 60.0,
        "without it the look-alike should take the track: {taken} px from the target"
    );
}

/// The centre error at the end of the crossing scene with a look-alike of side `side` px that
/// passes `miss` px from the target at `speed` px/s, with another object followed up to
/// `reach` box sides away (0: not followed).
fn final_error_with(reach: f32, side: f32, miss: f32, speed: f32) -> f32 {
    let mut config = TrackerConfig::default();
    config.identity.neighbour_reach_box_sides = reach;
    final_error_in(config, crossing_scene_with(miss, side, speed))
}

#[test]
fn look_alikes_that_touch_the_target_take_it_less_often_when_followed() {
    // Eighteen crossings: look-alikes of 16 and 24 px whose closest approach is 16 to 24 px
    // below the target's centre (they touch or overlap it), at 160 to 360 px/s. Joined to the
    // target, a look-alike pulls the blob's centroid a little each packet, inside the gate;
    // followed while it was apart, its prediction parts the blob. The track is taken when it
    // ends more than two box sides from the target (9 times followed, 12 not, when written).
    let mut taken = [0, 0];
    for side in [16.0, 24.0] {
        for miss in [16.0, 20.0, 24.0] {
            for speed in [160.0, 240.0, 360.0] {
                for (k, reach) in [2.0, 0.0].into_iter().enumerate() {
                    let error = final_error_with(reach, side, miss, speed);
                    taken[k] += usize::from(error > 48.0);
                }
            }
        }
    }
    let [followed, not_followed] = taken;
    assert!(
        followed < not_followed,
        "taken {followed} times of 18 when followed, {not_followed} times when not"
    );
}

/// The mean of the box's width over the truth's, after the first 50 ms of 150 ms at 1 kHz.
fn mean_width_ratio(config: TrackerConfig, scene: &MovingSquare) -> f32 {
    let (duration, after) = (150_000, 50_000);
    let mut events = EventBuffer::default();
    scene.render(duration, &mut events);
    let mut tracker = Tracker::new(config, scene.sensor, scene.truth_at(0)).expect("valid");
    let (mut sum, mut n) = (0.0, 0);
    for packet in events.packets_at_rate(1000.0, 0, duration) {
        let estimate = tracker.process(&packet);
        if packet.end_micros() > after {
            sum += estimate.bbox.w / scene.truth_at(packet.end_micros()).w;
            n += 1;
        }
    }
    sum / n as f32
}

#[test]
fn a_fast_square_keeps_its_size_once_the_blur_is_taken_off() {
    // A 12 px square at 2,000 and 6,000 px/s along x: the window the speed gives holds half a
    // side of motion, so the sizes measured from events grow by about that along x.
    for speed in [2000.0, 6000.0] {
        let scene = MovingSquare {
            side_px: 12.0,
            start_center_in_sensor: Point2::new(100.0, 360.0),
            velocity_px_per_sec: fsft_core::Velocity::new(speed, 0.0),
            step_micros: 50,
            ..MovingSquare::default()
        };
        let corrected = mean_width_ratio(TrackerConfig::default(), &scene);
        let mut config = TrackerConfig::default();
        config.speed.blur_correction = 0.0;
        let smeared = mean_width_ratio(config, &scene);
        assert!(
            smeared > 1.3,
            "{speed} px/s: without the correction the width should grow, {smeared}x"
        );
        assert!(
            (corrected - 1.0).abs() < 0.5 * (smeared - 1.0),
            "{speed} px/s: with it {corrected}x the truth's width, without it {smeared}x"
        );
    }
}

#[test]
fn the_slow_pathway_corrects_a_size_as_fast_at_every_packet_rate() {
    // Only the slow pathway corrects the oversized start (drift awareness off), every six
    // packets. Weighted per time, its detections bring the box to size over the same time at
    // 60 and 240 Hz; weighted per activation, four times as fast at 240 Hz.
    let (scene, init, per_time) = oversized_for_the_slow_pathway();
    let mut per_activation = per_time.clone();
    per_activation.slow_path.scale_learning_reference_micros = 0;
    let early = |config: &TrackerConfig, hz| {
        late_iou_with_margin(config.clone(), &scene, init, 100_000, 1.0, hz)
    };
    let (t60, t240) = (early(&per_time, 60.0), early(&per_time, 240.0));
    let (a60, a240) = (early(&per_activation, 60.0), early(&per_activation, 240.0));
    // Measured: 0.71 and 0.74 per time, 0.65 and 0.78 per activation.
    let message = format!("per time {t60} {t240}, per activation {a60} {a240}");
    assert!(a240 - a60 > 0.08, "{message}");
    assert!((t240 - t60).abs() < 0.5 * (a240 - a60), "{message}");
}

#[test]
fn a_fast_target_missed_for_a_while_is_still_searched_for_as_fast() {
    // A 12 px square at 6,000 px/s, tracked for 60 ms, then gone for 150 ms (the coasting
    // velocity decays within a tenth of a second), then back through the place the tracker
    // waits at, at the same speed: a tumbling or circling target that comes round again.
    let scene = fast_square();
    let (seen, gap) = (60_000, 150_000);
    let mut events = EventBuffer::default();
    scene.render(seen, &mut events);
    let mut tracker =
        Tracker::new(TrackerConfig::default(), scene.sensor, scene.truth_at(0)).expect("valid");
    for packet in events.packets_at_rate(1000.0, 0, seen + gap) {
        tracker.process(&packet);
    }
    let window = tracker.diagnostics().window_micros;
    let fast_window = TrackerConfig::default().fast_path.window_micros / 4;
    assert!(
        window < fast_window,
        "after {gap} µs unobserved the window is {window} µs"
    );
    // The square comes back 60 px before where the tracker waits, on the same line.
    let empty = EventBuffer::default();
    let waiting = tracker
        .process(&empty.packet(0..0, seen + gap, seen + gap + 1000))
        .bbox;
    let back = MovingSquare {
        start_center_in_sensor: Point2::new(waiting.cx - 60.0, waiting.cy),
        seed: 7,
        ..scene
    };
    let mut later = EventBuffer::default();
    back.render(40_000, &mut later);
    let start = seen + gap + 1000;
    let mut shifted = EventBuffer::default();
    for e in later.as_packet().iter() {
        shifted.push(fsft_core::Event {
            timestamp_micros: e.timestamp_micros + start,
            ..e
        });
    }
    let mut errors = Vec::new();
    for packet in shifted.packets_at_rate(1000.0, start, start + 40_000) {
        let estimate = tracker.process(&packet);
        let truth = back.truth_at(packet.end_micros() - start);
        errors.push((
            packet.end_micros() - start,
            (estimate.bbox.cx - truth.cx).hypot(estimate.bbox.cy - truth.cy),
        ));
    }
    // It is matched again within about 25 ms, and followed: without the speed kept, the window
    // is back to 12 ms, the square goes by, and the error ends past 200 px.
    let (mean, _) = mean_and_worst_after(&errors, 30_000);
    let last = errors.last().map_or(f32::INFINITY, |&(_, e)| e);
    assert!(
        mean < 3.0 && last < 4.0,
        "mean error {mean} px from 30 ms after it is back, {last} px at the end"
    );
}

/// Every estimate's box and confidence (the template's correlation shows in it).
fn boxes_and_confidences(
    config: TrackerConfig,
    scene: &MovingSquare,
    duration_micros: i64,
    hz: f64,
) -> Vec<(BoundingBox, f32)> {
    estimates(config, scene, duration_micros, hz)
        .into_iter()
        .map(|e| (e.bbox, e.confidence))
        .collect()
}

#[test]
fn a_detection_rebuilds_the_template_of_a_fast_target_only() {
    use fsft_core::TemplateReseed::{Always, FastTargets, Never};
    let with = |reseed, reset_velocity| {
        let mut config = TrackerConfig::default();
        config.slow_path.reseed_template = reseed;
        config.slow_path.reset_velocity = reset_velocity;
        config
    };
    // A slow square (323 px/s, 24 px) at 120 Hz: its detections move the box only, as with
    // `never`; `always` rebuilds the template, and the matches after differ.
    let slow = MovingSquare::default();
    let run = |reseed| boxes_and_confidences(with(reseed, false), &slow, 1_000_000, 120.0);
    let never = run(Never);
    assert!(
        run(FastTargets) == never,
        "a slow target's template was rebuilt"
    );
    assert!(run(Always) != never, "the detections rebuilt no template");
    // A fast one (6,000 px/s, 12 px) at 1 kHz: rebuilt as with `always`, also when the
    // detection resets the whole Kalman state (fast or slow is judged before the reset).
    let fast = fast_square();
    for reset_velocity in [false, true] {
        let run =
            |reseed| boxes_and_confidences(with(reseed, reset_velocity), &fast, 150_000, 1000.0);
        let always = run(Always);
        assert!(
            run(FastTargets) == always,
            "reset_velocity {reset_velocity}"
        );
        assert!(run(Never) != always, "reset_velocity {reset_velocity}");
    }
}
