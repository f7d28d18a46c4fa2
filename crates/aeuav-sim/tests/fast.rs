//! The fast family: its sequences' image speeds and accelerations, measured from the dense
//! truth as a user would, lie in the stated bands; the rendered truth file is that truth.

#![allow(clippy::unwrap_used)]

use aeuav_sim::output::SceneOutputs;
use aeuav_sim::suite::{Family, fast_scenarios, name};
use aeuav_sim::{MotionGeometry, SceneConfig, SceneRenderer};

/// Speeds (px/s) and accelerations (px/s²) of box centres 1 ms apart: central differences over
/// ±2 ms and ±5 ms (the rotor blades make the box flicker at 220 Hz; shorter baselines read that).
fn kinematics(centres: &[(f64, f64)]) -> (Vec<f64>, Vec<f64>) {
    let speeds = centres
        .windows(5)
        .map(|w| (w[4].0 - w[0].0).hypot(w[4].1 - w[0].1) / 4e-3)
        .collect();
    let accels = centres
        .windows(11)
        .map(|w| {
            let (a, b, c) = (w[0], w[5], w[10]);
            (c.0 - 2.0 * b.0 + a.0).hypot(c.1 - 2.0 * b.1 + a.1) / 25e-6
        })
        .collect();
    (speeds, accels)
}

fn quantile(values: &[f64], q: f64) -> f64 {
    let mut v = values.to_vec();
    v.sort_by(f64::total_cmp);
    v[((v.len() - 1) as f64 * q).round() as usize]
}

/// The configuration `sim suite --family fast --seed 1` renders sequence `i` with.
fn suite_config(i: usize) -> SceneConfig {
    SceneConfig {
        seed: 1000 + 500 + i as u64,
        target_step_micros: Family::Fast.target_step_micros(),
        imu: None,
        ..SceneConfig::new(fast_scenarios()[i])
    }
}

#[test]
fn every_fast_sequence_moves_at_5k_to_15k_px_per_sec_with_turns_up_to_1e6() {
    let scenarios = fast_scenarios();
    assert_eq!(scenarios.len(), 24);
    let mut busiest = 0f64;
    for (i, scenario) in scenarios.iter().enumerate() {
        assert!(scenario.geometry.is_fast());
        let renderer = SceneRenderer::new(suite_config(i)).unwrap();
        // The dense truth: the box at every 1 ms render step.
        let centres: Vec<(f64, f64)> = (1..=renderer.steps())
            .map(|k| {
                let b = renderer.truth_at(k * 1000).bbox;
                (f64::from(b.cx), f64::from(b.cy))
            })
            .collect();
        let (speeds, accels) = kinematics(&centres);
        let median = quantile(&speeds, 0.5);
        let in_band = speeds
            .iter()
            .filter(|v| (5000.0..=15_000.0).contains(*v))
            .count() as f64
            / speeds.len() as f64;
        let (accel_median, accel_p95) = (quantile(&accels, 0.5), quantile(&accels, 0.95));
        let seq = name(i, scenario);
        assert!(
            (5000.0..=15_000.0).contains(&median),
            "{seq}: median {median} px/s"
        );
        assert!(in_band > 0.85, "{seq}: {in_band} of the time at 5–15 kpx/s");
        assert!(
            accel_p95 < 1.5e6,
            "{seq}: p95 acceleration {accel_p95} px/s²"
        );
        assert!(
            accel_median > 2e4,
            "{seq}: median acceleration {accel_median} px/s²"
        );
        busiest = busiest.max(accel_p95);
        // Small targets (a spinning one's box grows at 45°, so the class is the mean's), on
        // the sensor all the time.
        let side = |k: i64| {
            let b = renderer.truth_at(k).bbox;
            f64::from((b.w * b.h).sqrt())
        };
        let mean_side = (0..800).map(|k| side(k * 10_000)).sum::<f64>() / 800.0;
        assert!(
            side(0) < 32.0 && mean_side < 32.0,
            "{seq}: {} px, mean {mean_side} px",
            side(0)
        );
        for k in (0..=8000).step_by(10) {
            let b = renderer.truth_at(k * 1000).bbox;
            assert!(
                b.validate_in(renderer.config().camera.sensor).is_ok()
                    && b.cx > 20.0
                    && b.cx < 1260.0
                    && b.cy > 20.0
                    && b.cy < 700.0,
                "{seq}: {b:?} at {k} ms"
            );
        }
    }
    // The tight turns reach the issue's ~10⁶ px/s² somewhere in the suite.
    assert!(busiest > 6e5, "busiest p95 {busiest} px/s²");
}

#[test]
fn the_written_truth_and_sidecar_measure_the_same_motion() {
    let dir = tempfile::tempdir().unwrap();
    let outputs = SceneOutputs::beside(&dir.path().join("f.raw"));
    let config = SceneConfig {
        duration_s: 0.4,
        ..suite_config(9)
    };
    assert_eq!(config.scenario.geometry, MotionGeometry::Orbit);
    let summary = aeuav_sim::write_scene(config.clone(), &outputs).unwrap();
    let text = std::fs::read_to_string(&outputs.truth).unwrap();
    let rows: Vec<(i64, f64, f64)> = text
        .lines()
        .skip(1)
        .map(|l| {
            let v: Vec<&str> = l.split(',').collect();
            (
                v[0].parse().unwrap(),
                v[1].parse().unwrap(),
                v[2].parse().unwrap(),
            )
        })
        .collect();
    assert_eq!(rows.len(), 400, "one row per 1 ms step");
    let renderer = SceneRenderer::new(config).unwrap();
    for &(t, cx, cy) in &rows {
        let b = renderer.truth_at(t).bbox;
        assert!((cx - f64::from(b.cx)).abs() < 1e-3 && (cy - f64::from(b.cy)).abs() < 1e-3);
    }
    let centres: Vec<(f64, f64)> = rows.iter().map(|&(_, x, y)| (x, y)).collect();
    let (speeds, _) = kinematics(&centres);
    let median = quantile(&speeds, 0.5);
    let reported = summary.image_motion.speed_px_per_sec.median;
    assert!(
        (median - reported).abs() < 0.01 * median,
        "{median} vs {reported}"
    );
    assert!(summary.tags.fast, "{:?}", summary.image_motion);
    // Most of the events lie on the target's box at their own time? The labels say: many do.
    assert!(summary.target_events > 10_000, "{}", summary.target_events);
}

#[test]
fn plain_sequences_are_not_tagged_fast() {
    let dir = tempfile::tempdir().unwrap();
    let outputs = SceneOutputs::beside(&dir.path().join("p.raw"));
    let summary = aeuav_sim::write_scene(
        SceneConfig {
            duration_s: 0.3,
            ..SceneConfig::new(aeuav_sim::Scenario::default())
        },
        &outputs,
    )
    .unwrap();
    assert!(!summary.tags.fast);
    assert!(summary.image_motion.speed_px_per_sec.median < 2000.0);
}
