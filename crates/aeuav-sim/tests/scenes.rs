//! Scenes end to end: truth, labels, rates, determinism, and the round trip through the EVT 3.0
//! reader.

#![allow(clippy::unwrap_used)]

use std::path::Path;

use aeuav_io::OpenOptions;
use aeuav_sim::output::SceneOutputs;
use aeuav_sim::render::intended_rate_range;
use aeuav_sim::{
    Background, Illumination, MotionGeometry, Scenario, SceneConfig, SceneRenderer, SizeClass,
    Trajectory,
};
use fsft_core::EventBuffer;

fn config(scenario: Scenario, duration_s: f64, seed: u64) -> SceneConfig {
    SceneConfig {
        duration_s,
        seed,
        ..SceneConfig::new(scenario)
    }
}

fn read_csv_boxes(path: &Path) -> Vec<(i64, [f32; 4])> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .skip(1)
        .map(|line| {
            let v: Vec<&str> = line.split(',').collect();
            (
                v[0].parse().unwrap(),
                [1, 2, 3, 4].map(|i| v[i].parse::<f32>().unwrap()),
            )
        })
        .collect()
}

fn read_all(path: &Path) -> EventBuffer {
    let mut source = aeuav_io::open(path, &OpenOptions::default()).unwrap();
    let mut events = EventBuffer::default();
    while source.read_chunk(&mut events, &mut Vec::new()).unwrap() {}
    events
}

/// The `u8` values of a one-dimensional `.npy` written by the simulator.
fn read_labels(path: &Path) -> Vec<u8> {
    let bytes = std::fs::read(path).unwrap();
    let header_len = usize::from(u16::from_le_bytes([bytes[8], bytes[9]]));
    bytes[10 + header_len..].to_vec()
}

#[test]
fn written_events_truth_and_labels_agree() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = Scenario {
        background: Background::Urban,
        illumination: Illumination::NightLightsOn,
        ..Scenario::default()
    };
    let mut outputs = SceneOutputs::beside(&dir.path().join("scene.raw"));
    outputs.labels = Some(dir.path().join("scene.labels.npy"));
    outputs.preview = Some(dir.path().join("scene.png"));
    let summary = aeuav_sim::write_scene(config(scenario, 0.2, 3), &outputs).unwrap();

    // The EVT3 file decodes back to exactly the events the renderer produced.
    let mut renderer = SceneRenderer::new(config(scenario, 0.2, 3)).unwrap();
    let mut expected = EventBuffer::default();
    let mut truths = Vec::new();
    while let Some(truth) = renderer.next_step(&mut expected) {
        truths.push(truth);
    }
    let decoded = read_all(&outputs.events);
    assert_eq!(decoded.len() as u64, summary.events);
    assert!(decoded == expected, "EVT3 round trip");
    assert!(
        decoded.timestamp_micros.windows(2).all(|w| w[0] <= w[1]),
        "time ordered"
    );

    // Dense truth: one row per step, equal to the silhouette's box at the step's time.
    let dense = read_csv_boxes(&outputs.truth);
    assert_eq!(dense.len(), truths.len());
    for ((t, b), truth) in dense.iter().zip(&truths) {
        assert_eq!(*t, truth.timestamp_micros);
        let want = [truth.bbox.cx, truth.bbox.cy, truth.bbox.w, truth.bbox.h];
        assert!(
            b.iter().zip(want).all(|(a, w)| (a - w).abs() < 1e-3),
            "{b:?} vs {want:?}"
        );
    }

    // Labels: one per event, 1 exactly when the event's pixel centre is inside its step's box.
    let labels = read_labels(outputs.labels.as_ref().unwrap());
    assert_eq!(labels.len(), decoded.len());
    let step = 1000;
    for (i, &label) in labels.iter().enumerate() {
        let k = (decoded.timestamp_micros[i] / step) as usize;
        let b = truths[k].bbox;
        let (x, y) = (f32::from(decoded.x[i]) + 0.5, f32::from(decoded.y[i]) + 0.5);
        let inside = (x - b.cx).abs() <= b.w / 2.0 && (y - b.cy).abs() <= b.h / 2.0;
        assert_eq!(label == 1, inside, "event {i}");
    }
    assert_eq!(
        labels.iter().map(|&l| u64::from(l)).sum::<u64>(),
        summary.target_events
    );
    assert!(
        summary.target_events > 100,
        "the target makes events: {}",
        summary.target_events
    );

    // Keyframes at 15 Hz with small annotator noise around the truth.
    let keyframes = read_csv_boxes(&outputs.keyframes);
    assert_eq!(keyframes.len(), 4, "t = 0, 66.7, 133.3 and 200 ms");
    for (t, b) in &keyframes {
        let truth = renderer.truth_at(*t).bbox;
        assert!((b[0] - truth.cx).abs() < 4.0 && (b[1] - truth.cy).abs() < 4.0);
    }
    let sidecar: serde_json::Value =
        serde_json::from_slice(&std::fs::read(&outputs.sidecar).unwrap()).unwrap();
    assert_eq!(sidecar["scenario"]["illumination"], "night-lights-on");
    assert_eq!(sidecar["tags"]["complex_background"], true);
    assert!(outputs.preview.as_ref().unwrap().exists());
}

#[test]
fn the_same_seed_gives_the_same_bytes_and_another_seed_does_not() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = Scenario {
        geometry: MotionGeometry::Evasion,
        trajectory: Trajectory::Lateral,
        ..Scenario::default()
    };
    let mut files = Vec::new();
    for (name, seed) in [("a", 11), ("b", 11), ("c", 12)] {
        let outputs = SceneOutputs::beside(&dir.path().join(format!("{name}.raw")));
        aeuav_sim::write_scene(config(scenario, 0.15, seed), &outputs).unwrap();
        files.push((
            std::fs::read(&outputs.events).unwrap(),
            std::fs::read(&outputs.truth).unwrap(),
            std::fs::read(&outputs.keyframes).unwrap(),
        ));
    }
    assert!(files[0] == files[1], "same seed, same bytes");
    assert!(files[0].0 != files[2].0, "another seed, other events");
}

#[test]
fn event_rates_fall_in_the_intended_range_per_scenario() {
    for (background, illumination, size) in [
        (Background::Sky, Illumination::Day, SizeClass::Small),
        (
            Background::Sky,
            Illumination::NightLightsOff,
            SizeClass::Tiny,
        ),
        (Background::Urban, Illumination::Day, SizeClass::Medium),
        (
            Background::Urban,
            Illumination::NightLightsOn,
            SizeClass::Small,
        ),
        (Background::Urban, Illumination::Backlit, SizeClass::Small),
    ] {
        let scenario = Scenario {
            background,
            illumination,
            size,
            ..Scenario::default()
        };
        let mut renderer = SceneRenderer::new(config(scenario, 0.25, 5)).unwrap();
        let mut events = EventBuffer::default();
        while renderer.next_step(&mut events).is_some() {}
        let rate = events.len() as f64 / 0.25;
        let (lo, hi) = intended_rate_range(&scenario);
        assert!(
            (lo..hi).contains(&rate),
            "{background} {illumination}: {rate:.0} ev/s not in [{lo}, {hi})"
        );
    }
}

#[test]
fn size_classes_and_motion_geometry_show_in_the_boxes() {
    for size in SizeClass::ALL {
        let scenario = Scenario {
            size: *size,
            geometry: MotionGeometry::Pursuit,
            ..Scenario::default()
        };
        let renderer = SceneRenderer::new(config(scenario, 1.0, 2)).unwrap();
        let b = renderer.truth_at(0).bbox;
        assert_eq!(
            SizeClass::of_box(f64::from(b.w), f64::from(b.h)),
            *size,
            "{b:?}"
        );
    }
    let head_on = Scenario {
        geometry: MotionGeometry::HeadOn,
        ..Scenario::default()
    };
    let renderer = SceneRenderer::new(config(head_on, 8.0, 2)).unwrap();
    let (start, end) = (renderer.truth_at(0).bbox, renderer.truth_at(8_000_000).bbox);
    assert!(
        end.w * end.h > 4.0 * start.w * start.h,
        "head-on grows: {start:?} → {end:?}"
    );
}

#[test]
fn bad_configs_are_refused() {
    let bad = SceneConfig {
        duration_s: f64::NAN,
        ..SceneConfig::new(Scenario::default())
    };
    assert!(SceneRenderer::new(bad).is_err());
    let bad = SceneConfig {
        step_micros: 5000,
        ..SceneConfig::new(Scenario::default())
    };
    let err = SceneRenderer::new(bad).err().unwrap();
    assert!(err.to_string().contains("step_micros"), "{err}");
    let bad = SceneConfig {
        distractors: 65,
        ..SceneConfig::new(Scenario::default())
    };
    let err = SceneRenderer::new(bad).err().unwrap();
    assert!(err.to_string().contains("distractors"), "{err}");
}

/// Events within `radius` px of `center` and `window` µs of `t`.
fn events_near(
    events: &EventBuffer,
    center: (f64, f64),
    radius: f64,
    t: i64,
    window: i64,
) -> usize {
    (0..events.len())
        .filter(|&i| {
            (events.timestamp_micros[i] - t).abs() <= window
                && (f64::from(events.x[i]) + 0.5 - center.0)
                    .hypot(f64::from(events.y[i]) + 0.5 - center.1)
                    <= radius
        })
        .count()
}

#[test]
fn a_distractor_passes_where_the_sidecar_says_and_leaves_the_truth_alone() {
    let scenario = Scenario {
        illumination: Illumination::NightLightsOn,
        ..Scenario::default()
    };
    let render = |distractors: u32| {
        let mut renderer = SceneRenderer::new(SceneConfig {
            distractors,
            ..config(scenario, 1.5, 11)
        })
        .unwrap();
        let (mut events, mut truths) = (EventBuffer::default(), Vec::new());
        while let Some(truth) = renderer.next_step(&mut events) {
            truths.push(truth);
        }
        (renderer, events, truths)
    };
    let (plain, plain_events, plain_truth) = render(0);
    let (crowded, crowded_events, crowded_truth) = render(1);
    assert!(plain.distractors().is_empty());
    assert_eq!(plain_truth, crowded_truth, "distractors are not the target");

    let [distractor] = crowded.distractors() else {
        panic!("one pass")
    };
    let pass = distractor.pass;
    let t_us = (pass.time_s * 1e6).round() as i64;
    let state = crowded.plan().state(pass.time_s);
    let camera = crowded.config().camera;
    let center = distractor
        .at(pass.time_s, &camera, state.yaw_pitch_rad)
        .center_px();
    // It is where the sidecar says: `miss_px` from the target's centre.
    let target = crowded.truth_at(t_us).bbox;
    let miss = (center.0 - f64::from(target.cx)).hypot(center.1 - f64::from(target.cy));
    assert!((miss - pass.miss_px).abs() < 0.5, "{miss} vs {pass:?}");
    // And its events are there in the crowded scene only.
    let radius = 0.4 * pass.miss_px;
    let with = events_near(&crowded_events, center, radius, t_us, 20_000);
    let without = events_near(&plain_events, center, radius, t_us, 20_000);
    assert!(
        with >= 50 && without * 10 < with,
        "{with} events vs {without} without"
    );
}

#[test]
fn mcap_output_holds_the_same_events() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = Scenario {
        illumination: Illumination::Backlit,
        ..Scenario::default()
    };
    let outputs = SceneOutputs::beside(&dir.path().join("scene.mcap"));
    aeuav_sim::write_scene(config(scenario, 0.05, 9), &outputs).unwrap();
    let mut renderer = SceneRenderer::new(config(scenario, 0.05, 9)).unwrap();
    let mut expected = EventBuffer::default();
    while renderer.next_step(&mut expected).is_some() {}
    assert!(read_all(&outputs.events) == expected);
}
