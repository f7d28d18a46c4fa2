//! `aeuav-cli demo`: the end-to-end job on an embedded default scene.
//!
//! Renders a synthetic air-to-air scene (by default pursuit of a small quadcopter at night with
//! its lights on, against the sky: the most common AE-UAV case) to RAW EVT 3.0 with its truth,
//! keyframes and preview, converts the events to ROS 2 MCAP, reads both files back through the
//! readers, checks that they hold the same events bit for bit, prints what `info` reports, then
//! tracks the target with FSFT from the first keyframe at 120 Hz and scores the track against
//! the exact truth (SR-AUC, PR@20).

use std::io::Write as _;

use aeuav_sim::output::SceneOutputs;
use aeuav_sim::{
    Background, Illumination, MotionGeometry, Scenario, SceneConfig, SizeClass, Trajectory,
};
use anyhow::{Context, ensure};
use fsft_core::EventBuffer;

use crate::cli::DemoArgs;
use crate::stats::StreamStats;

/// The demo's scene.
fn scenario() -> Scenario {
    Scenario {
        geometry: MotionGeometry::Pursuit,
        illumination: Illumination::NightLightsOn,
        background: Background::Sky,
        trajectory: Trajectory::Turning,
        size: SizeClass::Small,
    }
}

fn read_all(
    path: &std::path::Path,
) -> anyhow::Result<(EventBuffer, StreamStats, aeuav_io::StreamInfo)> {
    let mut source = aeuav_io::open(path, &aeuav_io::OpenOptions::default())?;
    let (mut all, mut chunk, mut triggers) =
        (EventBuffer::default(), EventBuffer::default(), Vec::new());
    let mut stats = StreamStats::default();
    while source.read_chunk(&mut chunk, &mut triggers)? {
        stats.add(&chunk, &triggers);
        all.extend_from_range(&chunk, 0..chunk.len());
        chunk.clear();
    }
    Ok((all, stats, source.info().clone()))
}

/// Runs `demo`.
pub fn run(args: &DemoArgs) -> anyhow::Result<()> {
    ensure!(
        args.duration.is_finite() && args.duration > 0.0,
        "--duration must be positive seconds, got {}",
        args.duration
    );
    std::fs::create_dir_all(&args.output)
        .with_context(|| format!("creating {}", args.output.display()))?;
    let raw = args.output.join("demo.raw");
    let mcap = args.output.join("demo.mcap");
    let mut outputs = SceneOutputs::beside(&raw);
    outputs.preview = Some(args.output.join("demo.png"));
    let config = config_for(args);
    let started = std::time::Instant::now();
    let summary = aeuav_sim::write_scene(config, &outputs)?;
    let mut out = std::io::stdout().lock();
    writeln!(
        out,
        "rendered {} s of {} / {} / {} / {}: {} events ({} on the target) in {:.1} s",
        args.duration,
        summary.scenario.geometry,
        summary.scenario.illumination,
        summary.scenario.background,
        summary.scenario.trajectory,
        summary.events,
        summary.target_events,
        started.elapsed().as_secs_f64()
    )?;
    let (events, stats, info) = read_all(&raw)?;
    ensure!(
        events.len() as u64 == summary.events,
        "{} holds {} events, {} were rendered",
        raw.display(),
        events.len(),
        summary.events
    );
    let mut sink = aeuav_io::create(&mcap, &aeuav_io::WriteOptions::new(summary.camera.sensor))?;
    sink.write(&events.as_packet(), &[])?;
    sink.finish()?;
    let (from_mcap, mcap_stats, mcap_info) = read_all(&mcap)?;
    ensure!(
        from_mcap == events,
        "{} did not read back to the events of {}",
        mcap.display(),
        raw.display()
    );
    for (path, stats, info) in [(&raw, &stats, &info), (&mcap, &mcap_stats, &mcap_info)] {
        let bytes = std::fs::metadata(path)?.len();
        writeln!(
            out,
            "\n{} ({bytes} bytes) reads back identical:",
            path.display()
        )?;
        write!(out, "{}", stats.report(info).to_text())?;
    }
    writeln!(
        out,
        "\ntruth {}, keyframes {}, sidecar {}, preview {}",
        outputs.truth.display(),
        outputs.keyframes.display(),
        outputs.sidecar.display(),
        args.output.join("demo.png").display()
    )?;
    track_and_score(&mut out, &from_mcap, &config_for(args), &outputs)?;
    Ok(())
}

fn config_for(args: &DemoArgs) -> SceneConfig {
    SceneConfig {
        duration_s: args.duration,
        seed: args.seed,
        ..SceneConfig::new(scenario())
    }
}

/// Packet rate of the demo's tracking, Hz.
const DEMO_HZ: f64 = 120.0;

/// Tracks the target through `events` from the first keyframe and scores the track against the
/// scene's exact truth.
fn track_and_score(
    out: &mut impl std::io::Write,
    events: &EventBuffer,
    scene: &SceneConfig,
    outputs: &SceneOutputs,
) -> anyhow::Result<()> {
    let renderer = aeuav_sim::SceneRenderer::new(scene.clone())?;
    let keyframes = std::fs::read_to_string(&outputs.keyframes)?;
    let first: Vec<f32> = keyframes
        .lines()
        .nth(1)
        .context("no keyframe")?
        .split(',')
        .skip(1)
        .map(str::parse)
        .collect::<Result<_, _>>()?;
    let init = fsft_core::BoundingBox {
        cx: first[0],
        cy: first[1],
        w: first[2],
        h: first[3],
    };
    let mut tracker = fsft_core::Tracker::new(
        fsft_core::TrackerConfig::default(),
        scene.camera.sensor,
        init,
    )?;
    let end_micros = (scene.duration_s * 1e6) as i64;
    let (mut ious, mut errors, mut busy) = (Vec::new(), Vec::new(), std::time::Duration::ZERO);
    for packet in events.packets_at_rate(DEMO_HZ, 0, end_micros) {
        let clock = std::time::Instant::now();
        let estimate = tracker.process(&packet);
        busy += clock.elapsed();
        let t1 = packet.end_micros();
        let truth = renderer.truth_at(t1).bbox;
        ious.push(aeuav_eval::iou(&estimate.bbox, &truth));
        errors.push(aeuav_eval::center_error(&estimate.bbox, &truth));
    }
    writeln!(
        out,
        "\nFSFT at {DEMO_HZ} Hz from the first keyframe: {} packets, SR-AUC {:.1}, PR@20 {:.1}, tracker {:.0} packets/s",
        ious.len(),
        aeuav_eval::success_auc(&ious),
        aeuav_eval::precision_at_20(&errors),
        ious.len() as f64 / busy.as_secs_f64().max(1e-9)
    )?;
    Ok(())
}
