//! The tracker per packet on a dense urban night scene (about 2.5 Mev/s of ego-motion events) and
//! on a sparse sky scene, at 30, 60, 120 and 200 Hz packets.
//!
//! Before divan's timings, `main` replays every packet of each scene once per rate and prints the
//! latency percentiles (p50, p99, max) and packets/s: divan reports medians, the targets are on
//! p99. Divan's allocation profiler shows allocations per `process` call (must be 0).
//!
//! The report also splits the packets where the slow pathway ran from the others, and divan
//! times one slow-pathway activation alone (`slow_path_activation`, both modes, the ROI the
//! tracker would use on the urban scene).
//!
//! The streaming front (`fsft_core::StreamingTracker`): `main` pushes the urban scene in 1 ms
//! chunks and prints the percentiles and the worst case of one call (target: under 1 ms at
//! 120 Hz, the slow pathway included).
//!
//! The stated worst case of the streaming front: packets up to the default
//! `max_events_per_packet` (2¹⁸), every event near a 70 px target (the largest patch), so that
//! every region the tracker works on is full; `main` prints the worst `push` per load.
//!
//! The end-to-end path (`end_to_end_urban_120hz`): the urban scene written as EVT 3.0 bytes in
//! memory, decoded, cut into 120 Hz packets and tracked, one core; `main` prints its real-time
//! factor (seconds of recording per second of work, median of 7; target 30).
//!
//! Targets: fast path alone (fast-path issue), p99 under 0.5 ms per packet and at least 4200
//! packets/s at 120 Hz on one core on the dense urban scene; one slow-pathway activation under
//! 0.5 ms, and the full tracker's p99 under 1 ms at 120 Hz there (slow-pathway issue).

use std::sync::OnceLock;
use std::time::Instant;

use aeuav_sim::{Background, Illumination, Scenario, SceneConfig, SceneRenderer};
use divan::{AllocProfiler, Bencher, black_box};
use fsft_core::PixelRegion;
use fsft_core::internals::{Detector, EventHistory, Expectation, roi_side, square_roi};
use fsft_core::{
    BoundingBox, DetectionMode, EventBuffer, SensorGeometry, Tracker, TrackerConfig, Variant,
};

#[global_allocator]
static ALLOC: AllocProfiler = AllocProfiler::system();

/// Scene length rendered for the benches, seconds.
const SCENE_S: f64 = 1.0;
const SCENE_MICROS: i64 = 1_000_000;
const RATES: [f64; 4] = [30.0, 60.0, 120.0, 200.0];

struct Scene {
    events: EventBuffer,
    init: BoundingBox,
    /// The true box at [`ACTIVATION_MICROS`].
    at_activation: BoundingBox,
}

/// When the standalone activation bench runs its detector, µs.
const ACTIVATION_MICROS: i64 = 500_000;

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
    let at_activation = renderer.truth_at(ACTIVATION_MICROS).bbox;
    let mut events = EventBuffer::default();
    while renderer.next_step(&mut events).is_some() {}
    Scene {
        events,
        init,
        at_activation,
    }
}

fn urban() -> &'static Scene {
    static SCENE: OnceLock<Scene> = OnceLock::new();
    SCENE.get_or_init(|| render(Background::Urban))
}

fn sky() -> &'static Scene {
    static SCENE: OnceLock<Scene> = OnceLock::new();
    SCENE.get_or_init(|| render(Background::Sky))
}

/// A tracker of `variant`, started at the scene's first box.
fn tracker_for(scene: &Scene, variant: Variant) -> Tracker {
    Tracker::new(
        TrackerConfig::variant(variant),
        SensorGeometry::EVK4_HD,
        scene.init,
    )
    .expect("valid box")
}

/// `p50 … µs, p99 … µs, max … µs` of sorted latencies (µs).
fn percentiles(sorted: &[f64]) -> String {
    if sorted.is_empty() {
        return "none".into();
    }
    let at = |q: f64| sorted[((sorted.len() - 1) as f64 * q).round() as usize];
    format!(
        "p50 {:.0} µs, p99 {:.0} µs, max {:.0} µs",
        at(0.5),
        at(0.99),
        at(1.0)
    )
}

fn report(name: &str, scene: &Scene, variant: Variant) {
    for hz in RATES {
        let packets: Vec<_> = scene.events.packets_at_rate(hz, 0, SCENE_MICROS).collect();
        let mut tracker = tracker_for(scene, variant);
        let mut latencies: Vec<f64> = Vec::with_capacity(packets.len());
        let mut activations: Vec<f64> = Vec::new();
        let (mut roi_px, mut roi_events) = (0usize, 0usize);
        let started = Instant::now();
        for packet in &packets {
            let clock = Instant::now();
            black_box(tracker.process(packet));
            let us = clock.elapsed().as_secs_f64() * 1e6;
            latencies.push(us);
            if let Some(c) = tracker.diagnostics().correction {
                activations.push(us);
                roi_px += c.roi_side_px;
                roi_events += c.stats.events;
            }
        }
        let total = started.elapsed().as_secs_f64();
        latencies.sort_by(f64::total_cmp);
        activations.sort_by(f64::total_cmp);
        println!(
            "{name} {:<18} {hz:>5} Hz: {} packets, {:.0} events/packet; {}; {:.0} packets/s; packets with a correction: {} (mean ROI {} px, {} events)",
            variant.name(),
            packets.len(),
            scene.events.len() as f64 / packets.len() as f64,
            percentiles(&latencies),
            packets.len() as f64 / total,
            percentiles(&activations),
            roi_px / activations.len().max(1),
            roi_events / activations.len().max(1),
        );
    }
}

fn main() {
    for variant in [Variant::Full, Variant::WithoutCorrection] {
        report("urban night", urban(), variant);
        report("sky night  ", sky(), variant);
    }
    streaming_report();
    worst_case_report();
    let bytes = urban_evt3();
    let mut seconds: Vec<f64> = (0..7)
        .map(|_| {
            let clock = Instant::now();
            black_box(track_bytes(bytes, urban().init));
            clock.elapsed().as_secs_f64()
        })
        .collect();
    seconds.sort_by(f64::total_cmp);
    println!(
        "end to end (EVT 3.0 bytes → packets → FSFT at 120 Hz), urban night, {} events in {} bytes: {:.1} ms per {SCENE_S} s of recording, {:.1}× real time, {:.1} Mev/s",
        urban().events.len(),
        bytes.len(),
        seconds[3] * 1e3,
        SCENE_S / seconds[3],
        urban().events.len() as f64 / seconds[3] * 1e-6
    );
    divan::main();
}

/// The streaming front on the dense urban scene: events pushed in 1 ms chunks, packets closed at
/// 120 Hz; percentiles and the worst case of one `push` call (target: under 1 ms), over 5 runs.
fn streaming_report() {
    let scene = urban();
    let mut calls: Vec<f64> = Vec::new();
    for _ in 0..5 {
        let mut stream = fsft_core::StreamingTracker::new(
            TrackerConfig::default(),
            fsft_core::StreamConfig::default(),
            SensorGeometry::EVK4_HD,
            scene.init,
        )
        .expect("valid");
        let ts = &scene.events.timestamp_micros;
        let mut i = 0;
        while i < ts.len() {
            let end = ts[i] + 1_000;
            let j = i + ts[i..].partition_point(|&t| t < end);
            let chunk = scene.events.packet(i..j, ts[i], end);
            let clock = Instant::now();
            stream.push(&chunk, |e| {
                black_box(e);
            });
            calls.push(clock.elapsed().as_secs_f64() * 1e6);
            i = j;
        }
    }
    calls.sort_by(f64::total_cmp);
    println!(
        "streaming front, urban night, 1 ms chunks, 120 Hz packets: {} push calls; {}",
        calls.len(),
        percentiles(&calls)
    );
}

/// Side of the square around the target that the worst-case stream fills, px: every event
/// lands in the regions the tracker works on (the window, the plane fit, the slow pathway's
/// history and its largest ROI, 256 px).
const WORST_SQUARE_PX: u16 = 300;
/// Largest side of the worst-case target, px: with the default patch scale (1.5) its patch is
/// the largest the configuration allows (96², the most costly spectra).
const WORST_TARGET_PX: f32 = 70.0;

/// The stated worst case of the streaming front with the default configuration: packets as full
/// as `max_events_per_packet` allows (2¹⁸ at 120 Hz, 31 Mev/s), every event near a 70 px target
/// (uniformly random in a 300 px square around it), pushed in 1 ms chunks, with fewer events
/// per packet for the scaling. Prints the percentiles and the maximum of one `push` per load.
fn worst_case_report() {
    const HZ: f64 = 120.0;
    const DURATION_MICROS: i64 = 500_000;
    let stream_config = fsft_core::StreamConfig::default();
    let center = (640.0f32, 360.0f32);
    let init = BoundingBox {
        cx: center.0,
        cy: center.1,
        w: WORST_TARGET_PX,
        h: WORST_TARGET_PX,
    };
    let mut state = 0x5851_f42d_u64;
    let mut next = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        state
    };
    let mut chunk = EventBuffer::with_capacity(1 << 16);
    for log2 in [12u32, 14, 16, 18] {
        let per_packet = 1usize << log2;
        let per_ms = (per_packet as f64 * HZ / 1000.0).round() as usize;
        let mut stream = fsft_core::StreamingTracker::new(
            TrackerConfig::default(),
            stream_config,
            SensorGeometry::EVK4_HD,
            init,
        )
        .expect("valid");
        let (mut calls, mut closing): (Vec<f64>, Vec<f64>) = (Vec::new(), Vec::new());
        let x0 = center.0 as u16 - WORST_SQUARE_PX / 2;
        let y0 = center.1 as u16 - WORST_SQUARE_PX / 2;
        for ms in 0..DURATION_MICROS / 1000 {
            chunk.clear();
            for i in 0..per_ms {
                let r = next();
                let x = x0 + (r % u64::from(WORST_SQUARE_PX)) as u16;
                let y = y0 + ((r >> 20) % u64::from(WORST_SQUARE_PX)) as u16;
                let t = ms * 1000 + (i * 1000 / per_ms) as i64;
                chunk.push_raw(x, y, t, (r >> 40) as u8 & 1);
            }
            let packet = chunk.packet(0..chunk.len(), ms * 1000, ms * 1000 + 1000);
            let mut emitted = 0;
            let clock = Instant::now();
            stream.push(&packet, |e| {
                black_box(e);
                emitted += 1;
            });
            let us = clock.elapsed().as_secs_f64() * 1e6;
            calls.push(us);
            if emitted > 0 {
                closing.push(us);
            }
        }
        calls.sort_by(f64::total_cmp);
        closing.sort_by(f64::total_cmp);
        println!(
            "worst case, {per_packet} events per packet near a {WORST_TARGET_PX} px target ({:.1} Mev/s), 1 ms chunks, 120 Hz: {} push calls; {}; the {} calls that closed a packet: {}",
            per_packet as f64 * HZ * 1e-6,
            calls.len(),
            percentiles(&calls),
            closing.len(),
            percentiles(&closing)
        );
    }
}

/// The urban scene as RAW EVT 3.0 bytes (written through the file writer once, kept).
fn urban_evt3() -> &'static [u8] {
    static BYTES: OnceLock<Vec<u8>> = OnceLock::new();
    BYTES.get_or_init(|| {
        let path =
            std::env::temp_dir().join(format!("aeuav-bench-urban-{}.raw", std::process::id()));
        let mut sink =
            aeuav_io::create(&path, &aeuav_io::WriteOptions::new(SensorGeometry::EVK4_HD))
                .expect("a temporary file");
        sink.write(&urban().events.as_packet(), &[])
            .expect("writing the scene");
        sink.finish().expect("finishing the scene");
        let bytes = std::fs::read(&path).expect("reading the scene back");
        let _ = std::fs::remove_file(&path);
        bytes
    })
}

/// Decodes `bytes`, cuts 120 Hz packets and tracks: the boxes' count.
fn track_bytes(bytes: &'static [u8], init: BoundingBox) -> usize {
    let options = aeuav_io::OpenOptions::default();
    let mut source = aeuav_io::open_reader(
        std::io::Cursor::new(bytes),
        std::path::Path::new("urban.raw"),
        &options,
    )
    .expect("our own EVT 3.0");
    let mut packets = aeuav_io::Packetizer::new(source.as_mut(), aeuav_io::PacketSpan::rate(120.0))
        .expect("a valid rate");
    let mut tracker =
        Tracker::new(TrackerConfig::default(), SensorGeometry::EVK4_HD, init).expect("valid box");
    let mut n = 0;
    while let Some(packet) = packets.next_packet().expect("our own EVT 3.0") {
        black_box(tracker.process(&packet));
        n += 1;
    }
    n
}

/// File bytes to boxes, one core: decoding, packetizing and tracking the urban scene.
#[divan::bench]
fn end_to_end_urban_120hz(bencher: Bencher<'_, '_>) {
    let bytes = urban_evt3();
    bencher
        .counter(divan::counter::ItemsCount::new(urban().events.len()))
        .bench_local(|| track_bytes(bytes, urban().init));
}

/// One slow-pathway activation: the urban scene's events up to [`ACTIVATION_MICROS`] near the
/// target in the history, the ROI the tracker would choose around the true box.
#[divan::bench(args = [DetectionMode::Contour, DetectionMode::Density])]
fn slow_path_activation(bencher: Bencher<'_, '_>, mode: DetectionMode) {
    let scene = urban();
    let config = TrackerConfig::default().slow_path;
    let target = scene.at_activation;
    let side = roi_side(
        target.w.max(target.h),
        0.0,
        config.accumulation_micros as f32 * 1e-6,
        config.roi_scale,
        config.roi_px_range,
    );
    let gather = PixelRegion::around(target.cx, target.cy, side as f32, SensorGeometry::EVK4_HD);
    let mut history = EventHistory::new(config.history_capacity);
    let packets = scene.events.packets_at_rate(120.0, 0, ACTIVATION_MICROS);
    for packet in packets {
        history.push_region(&packet, gather);
    }
    let roi = square_roi((target.cx, target.cy), side, SensorGeometry::EVK4_HD);
    let mut detector = Detector::new(config.roi_px_range.1, config.roi_px_range.1)
        .with_max_samples(config.max_roi_samples);
    bencher.bench_local(|| {
        black_box(detector.detect(
            &history,
            roi,
            ACTIVATION_MICROS,
            mode,
            Expectation::like(target),
            &config,
        ))
    });
}

fn bench_rate(bencher: Bencher<'_, '_>, scene: &'static Scene, hz: f64) {
    let packets: Vec<_> = scene.events.packets_at_rate(hz, 0, SCENE_MICROS).collect();
    let mut tracker = tracker_for(scene, Variant::Full);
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
