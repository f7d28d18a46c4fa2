//! How the rendered event stream changes with the render step, for fast targets: the measurement
//! behind the fast family's step (docs/BENCHMARKS.md, simulator section).
//!
//! `cargo run --release -p aeuav-sim --example step_study [-- SECONDS]` renders a few fast scenes
//! at uniform steps from 1000 µs down to 25 µs, and at 1000 or 500 µs steps with the target's
//! neighbourhood sub-stepped ([`SceneConfig::target_step_micros`]), and compares each with the
//! uniform 25 µs render. The sensor's noise (background activity, hot pixels) is off, so that the
//! differences are the step's, not the noise generator's:
//! - target events: events whose pixel lies inside the true box (grown by 1 px) **at the event's
//!   own time** (the truth is analytic, so this does not depend on the step), as a share of the
//!   events within 40 px of the target, and their count;
//! - the event histogram near the target (1 ms × 4 × 4 px bins, within 40 px of the box) and over
//!   the whole sensor (1 ms × 16 × 16 px): L1 distance to the reference over the reference's total;
//! - render cost, ms of wall time per ms of scene.

use std::collections::HashMap;
use std::time::Instant;

use aeuav_sim::dvs::DvsConfig;
use aeuav_sim::{
    Background, Illumination, MotionGeometry, Scenario, SceneConfig, SceneRenderer, SizeClass,
    Trajectory,
};
use fsft_core::{BoundingBox, EventBuffer};

/// (render step, target step) pairs, µs; the last is the reference.
const STEPS_MICROS: [(i64, Option<i64>); 10] = [
    (1000, None),
    (500, None),
    (250, None),
    (100, None),
    (50, None),
    (1000, Some(100)),
    (1000, Some(50)),
    (500, Some(100)),
    (500, Some(50)),
    (25, None),
];

struct Render {
    events: EventBuffer,
    wall_s: f64,
}

fn render(
    scenario: Scenario,
    duration_s: f64,
    steps: (i64, Option<i64>),
) -> (SceneRenderer, Render) {
    let dvs = DvsConfig {
        background_rate_hz: 0.0,
        hot_pixels: 0,
        ..aeuav_sim::render::default_dvs(scenario.illumination)
    };
    let config = SceneConfig {
        duration_s,
        seed: 3,
        step_micros: steps.0,
        target_step_micros: steps.1,
        dvs: Some(dvs),
        imu: None,
        ..SceneConfig::new(scenario)
    };
    let mut renderer = SceneRenderer::new(config).expect("a valid scene");
    let mut events = EventBuffer::default();
    let started = Instant::now();
    while renderer.next_step(&mut events).is_some() {}
    let wall_s = started.elapsed().as_secs_f64();
    (renderer, Render { events, wall_s })
}

fn near(b: &BoundingBox, x: u16, y: u16, margin: f32) -> bool {
    let (px, py) = (f32::from(x) + 0.5, f32::from(y) + 0.5);
    (px - b.cx).abs() <= b.w / 2.0 + margin && (py - b.cy).abs() <= b.h / 2.0 + margin
}

/// Histogram of `events` in (1 ms, cell × cell px) bins, optionally only near the target.
fn histogram(
    renderer: &SceneRenderer,
    events: &EventBuffer,
    cell: u16,
    near_target: bool,
) -> HashMap<(i64, u16, u16), u32> {
    let mut h = HashMap::new();
    for i in 0..events.len() {
        let (x, y, t) = (events.x[i], events.y[i], events.timestamp_micros[i]);
        if near_target && !near(&renderer.truth_at(t).bbox, x, y, 40.0) {
            continue;
        }
        *h.entry((t / 1000, x / cell, y / cell)).or_insert(0) += 1;
    }
    h
}

fn l1(a: &HashMap<(i64, u16, u16), u32>, reference: &HashMap<(i64, u16, u16), u32>) -> f64 {
    let total: u64 = reference.values().map(|&v| u64::from(v)).sum();
    let mut diff: u64 = 0;
    for (k, &r) in reference {
        diff += u64::from(a.get(k).copied().unwrap_or(0).abs_diff(r));
    }
    for (k, &v) in a {
        if !reference.contains_key(k) {
            diff += u64::from(v);
        }
    }
    diff as f64 / total.max(1) as f64
}

fn main() {
    let duration_s: f64 = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(0.4);
    let scenes = [
        (
            MotionGeometry::Tumble,
            Illumination::Day,
            Background::Sky,
            SizeClass::Tiny,
        ),
        (
            MotionGeometry::ClosePass,
            Illumination::NightLightsOn,
            Background::Urban,
            SizeClass::Small,
        ),
        (
            MotionGeometry::Orbit,
            Illumination::Day,
            Background::Urban,
            SizeClass::Small,
        ),
    ];
    for (geometry, illumination, background, size) in scenes {
        let scenario = Scenario {
            geometry,
            illumination,
            background,
            trajectory: Trajectory::Turning,
            size,
        };
        println!("\n{geometry} {illumination} {background} {size}, {duration_s} s");
        println!(
            "| step µs | target step µs | events | near target | on target at own time | share | L1 near target | L1 sensor | wall ms / scene ms |"
        );
        println!("|---|---|---|---|---|---|---|---|---|");
        let (reference_renderer, reference) =
            render(scenario, duration_s, STEPS_MICROS[STEPS_MICROS.len() - 1]);
        let reference_near = histogram(&reference_renderer, &reference.events, 4, true);
        let reference_all = histogram(&reference_renderer, &reference.events, 16, false);
        for steps in STEPS_MICROS {
            let (renderer, result) = render(scenario, duration_s, steps);
            let e = &result.events;
            let (mut near_count, mut on_target) = (0u64, 0u64);
            for i in 0..e.len() {
                let b = renderer.truth_at(e.timestamp_micros[i]).bbox;
                if near(&b, e.x[i], e.y[i], 40.0) {
                    near_count += 1;
                    on_target += u64::from(near(&b, e.x[i], e.y[i], 1.0));
                }
            }
            let near_h = histogram(&renderer, e, 4, true);
            let all_h = histogram(&renderer, e, 16, false);
            let target_step = steps.1.map_or_else(|| "–".to_owned(), |d| d.to_string());
            println!(
                "| {} | {target_step} | {} | {near_count} | {on_target} | {:.3} | {:.3} | {:.3} | {:.1} |",
                steps.0,
                e.len(),
                on_target as f64 / near_count.max(1) as f64,
                l1(&near_h, &reference_near),
                l1(&all_h, &reference_all),
                result.wall_s * 1e3 / (duration_s * 1e3),
            );
        }
    }
}
