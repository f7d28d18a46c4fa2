//! The tracker per packet on a dense urban night scene (about 2.5 Mev/s of ego-motion events) and
//! on a sparse sky scene, at 30, 60, 120 and 200 Hz packets.
//!
//! Before divan's timings, `main` replays every packet of each scene once per rate and prints the
//! latency percentiles (p50, p99, max) and packets/s: divan reports medians, the targets are on
//! p99. Divan's allocation profiler shows allocations per `process` call (must be 0).
//!
//! Targets (fast-path issue): p99 under 0.5 ms per packet and at least 4200 packets/s at 120 Hz on
//! one core, on the dense urban scene.

use std::sync::OnceLock;
use std::time::Instant;

use aeuav_sim::{Background, Illumination, Scenario, SceneConfig, SceneRenderer};
use divan::{AllocProfiler, Bencher, black_box};
use fsft_core::{BoundingBox, EventBuffer, Tracker, TrackerConfig};

#[global_allocator]
static ALLOC: AllocProfiler = AllocProfiler::system();

/// Scene length rendered for the benches, seconds.
const SCENE_S: f64 = 1.0;
const SCENE_MICROS: i64 = 1_000_000;
const RATES: [f64; 4] = [30.0, 60.0, 120.0, 200.0];

struct Scene {
    events: EventBuffer,
    init: BoundingBox,
}

fn render(background: Background) -> Scene {
    let scenario = Scenario {
        background,
        illumination: Illumination::NightLightsOn,
        ..Scenario::default()
    };
    let mut renderer = SceneRenderer::new(SceneConfig {
        duration_s: SCENE_S,
        seed: 11,
        ..SceneConfig::new(scenario)
    })
    .expect("valid scene");
    let init = renderer.truth_at(0).bbox;
    let mut events = EventBuffer::default();
    while renderer.next_step(&mut events).is_some() {}
    Scene { events, init }
}

fn urban() -> &'static Scene {
    static SCENE: OnceLock<Scene> = OnceLock::new();
    SCENE.get_or_init(|| render(Background::Urban))
}

fn sky() -> &'static Scene {
    static SCENE: OnceLock<Scene> = OnceLock::new();
    SCENE.get_or_init(|| render(Background::Sky))
}

/// The default tracker, started at the scene's first box.
fn tracker_for(scene: &Scene) -> Tracker {
    Tracker::new(
        TrackerConfig::default(),
        fsft_core::SensorGeometry::EVK4_HD,
        scene.init,
    )
    .expect("valid box")
}

fn report(name: &str, scene: &Scene) {
    for hz in RATES {
        let packets: Vec<_> = scene.events.packets_at_rate(hz, 0, SCENE_MICROS).collect();
        let mut tracker = tracker_for(scene);
        let mut latencies: Vec<f64> = Vec::with_capacity(packets.len());
        let started = Instant::now();
        for packet in &packets {
            let clock = Instant::now();
            black_box(tracker.process(packet));
            latencies.push(clock.elapsed().as_secs_f64() * 1e6);
        }
        let total = started.elapsed().as_secs_f64();
        latencies.sort_by(f64::total_cmp);
        let at = |q: f64| latencies[((latencies.len() - 1) as f64 * q).round() as usize];
        println!(
            "{name} {hz:>5} Hz: {} packets, {:.0} events/packet; p50 {:.0} µs, p99 {:.0} µs, max {:.0} µs; {:.0} packets/s",
            packets.len(),
            scene.events.len() as f64 / packets.len() as f64,
            at(0.5),
            at(0.99),
            at(1.0),
            packets.len() as f64 / total
        );
    }
}

fn main() {
    report("urban night", urban());
    report("sky night  ", sky());
    divan::main();
}

fn bench_rate(bencher: Bencher<'_, '_>, scene: &'static Scene, hz: f64) {
    let packets: Vec<_> = scene.events.packets_at_rate(hz, 0, SCENE_MICROS).collect();
    let mut tracker = tracker_for(scene);
    let mut k = 0;
    bencher.bench_local(|| {
        if k == packets.len() {
            k = 0;
            tracker.reset(scene.init).expect("valid box");
        }
        k += 1;
        black_box(tracker.process(&packets[k - 1]))
    });
}

#[divan::bench(args = RATES)]
fn process_packet_urban_night(bencher: Bencher<'_, '_>, hz: f64) {
    bench_rate(bencher, urban(), hz);
}

#[divan::bench(args = RATES)]
fn process_packet_sky_night(bencher: Bencher<'_, '_>, hz: f64) {
    bench_rate(bencher, sky(), hz);
}
