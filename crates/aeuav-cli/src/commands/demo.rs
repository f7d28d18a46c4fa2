//! `aeuav-cli demo`: the end-to-end job on an embedded default scene.
//!
//! Renders a synthetic air-to-air scene (by default pursuit of a small quadcopter at night with
//! its lights on, against the sky: the most common AE-UAV case) to RAW EVT 3.0 with its truth,
//! keyframes and preview, converts the events to ROS 2 MCAP, reads both files back through the
//! readers, checks that they hold the same events bit for bit, prints what `info` reports, then
//! fits the continuous-time B-spline ground truth to the noisy 15 fps keyframes (compared with
//! the exact truth and with the piecewise-constant baseline; per-event labels compared with the
//! renderer's exact labels), then tracks the target with FSFT from the first keyframe at 120 Hz
//! and scores the track against the exact truth (SR-AUC, PR@20).

use std::io::Write as _;

use aeuav_annotate::frames::{self, DenseTruth};
use aeuav_annotate::keyframes::read_csv_file;
use aeuav_annotate::{
    BoxConvention, FitOptions, Keyframe, Labeller, PiecewiseConstant, Trajectory as _,
};
use aeuav_eval::run::{Observer, Step, run_tracker};
use aeuav_sim::output::SceneOutputs;
use aeuav_sim::{
    Background, Illumination, MotionGeometry, Scenario, SceneConfig, SizeClass, Trajectory,
};
use anyhow::{Context, ensure};
use fsft_core::EventBuffer;
use serde::Serialize;

use crate::cli::DemoArgs;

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

/// What `demo --json` prints (docs/CLI.md): the scene, the two recordings as `info` reports
/// them, the ground truth's scores and the track's.
#[derive(Debug, Serialize)]
struct DemoSummary {
    output: String,
    duration_s: f64,
    seed: u64,
    scenario: [String; 4],
    events: u64,
    target_events: u64,
    render_s: f64,
    recordings: Vec<Recording>,
    files: Files,
    annotation: Annotation,
    tracking: Tracking,
    wall_s: f64,
}

/// One recording written and read back identical.
#[derive(Debug, Serialize)]
struct Recording {
    path: String,
    bytes: u64,
    info: aeuav_io::stats::Report,
}

/// The files beside the recordings.
#[derive(Debug, Serialize)]
struct Files {
    truth: String,
    keyframes: String,
    sidecar: String,
    preview: String,
    labels: String,
    gt: String,
}

/// The B-spline ground truth against the exact truth and the piecewise-constant baseline.
#[derive(Debug, Serialize)]
struct Annotation {
    lambda_s3: f64,
    keyframes: usize,
    hz: f64,
    frames: usize,
    mean_iou: Vec<MeanIou>,
    labels: Vec<LabelAgreement>,
}

/// Mean IoU against the exact truth at one rate.
#[derive(Debug, Serialize)]
struct MeanIou {
    hz: f64,
    bspline: f64,
    piecewise_constant: f64,
}

/// One trajectory's event labels against the renderer's exact ones.
#[derive(Debug, Serialize)]
struct LabelAgreement {
    trajectory: &'static str,
    on_target: u64,
    shared: u64,
    extra: u64,
    missed: u64,
    f1: f64,
}

/// FSFT's track against the exact truth.
#[derive(Debug, Serialize)]
struct Tracking {
    hz: f64,
    packets: usize,
    sr_auc: f64,
    pr_20: f64,
    packets_per_sec: f64,
}

/// Runs `demo`: the text report on stdout, or with `--json` the summary there and the text on
/// stderr (none under `-q`).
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
    outputs.labels = Some(args.output.join("demo.labels.npy"));
    let config = config_for(args);
    let started = std::time::Instant::now();
    let summary = aeuav_sim::write_scene(config, &outputs)?;
    let render_s = started.elapsed().as_secs_f64();
    let mut out: Box<dyn std::io::Write> = match (crate::ui::json(), crate::ui::get().quiet) {
        (false, _) => Box::new(std::io::stdout().lock()),
        (true, false) => Box::new(std::io::stderr().lock()),
        (true, true) => Box::new(std::io::sink()),
    };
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
        render_s
    )?;
    let (from_mcap, recordings) = round_trip(&mut out, &raw, &mcap, &summary)?;
    writeln!(
        out,
        "\ntruth {}, keyframes {}, sidecar {}, preview {}",
        outputs.truth.display(),
        outputs.keyframes.display(),
        outputs.sidecar.display(),
        args.output.join("demo.png").display()
    )?;
    let renderer = aeuav_sim::SceneRenderer::new(config_for(args))?;
    let keyframes = read_csv_file(&outputs.keyframes, BoxConvention::Center)?;
    let annotation = annotate(
        &mut out,
        &from_mcap,
        &renderer,
        &keyframes,
        &outputs,
        &args.output,
    )?;
    let tracking = track_and_score(&mut out, &from_mcap, &renderer, &keyframes)?;
    out.flush()?;
    drop(out);
    let path = |p: &std::path::Path| p.display().to_string();
    crate::ui::print_json(&DemoSummary {
        output: path(&args.output),
        duration_s: args.duration,
        seed: args.seed,
        scenario: [
            summary.scenario.geometry.to_string(),
            summary.scenario.illumination.to_string(),
            summary.scenario.background.to_string(),
            summary.scenario.trajectory.to_string(),
        ],
        events: summary.events,
        target_events: summary.target_events,
        render_s,
        recordings,
        files: Files {
            truth: path(&outputs.truth),
            keyframes: path(&outputs.keyframes),
            sidecar: path(&outputs.sidecar),
            preview: path(&args.output.join("demo.png")),
            labels: path(&args.output.join("demo.labels.npy")),
            gt: path(&args.output.join("demo.gt120.csv")),
        },
        annotation,
        tracking,
        wall_s: started.elapsed().as_secs_f64(),
    })?;
    Ok(())
}

/// Reads `raw` back, writes its events to `mcap`, reads that back, checks that both hold the
/// events rendered, bit for bit, and reports each as `info` does. Returns the events.
fn round_trip(
    out: &mut impl std::io::Write,
    raw: &std::path::Path,
    mcap: &std::path::Path,
    summary: &aeuav_sim::output::SceneSummary,
) -> anyhow::Result<(EventBuffer, Vec<Recording>)> {
    let open = aeuav_io::OpenOptions::default();
    let aeuav_io::WholeRecording {
        events,
        stats,
        info,
    } = aeuav_io::read_all(raw, &open)?;
    ensure!(
        events.len() as u64 == summary.events,
        "{} holds {} events, {} were rendered",
        raw.display(),
        events.len(),
        summary.events
    );
    let mut sink = aeuav_io::create(mcap, &aeuav_io::WriteOptions::new(summary.camera.sensor))?;
    sink.write(&events.as_packet(), &[])?;
    sink.finish()?;
    let aeuav_io::WholeRecording {
        events: from_mcap,
        stats: mcap_stats,
        info: mcap_info,
    } = aeuav_io::read_all(mcap, &open)?;
    ensure!(
        from_mcap == events,
        "{} did not read back to the events of {}",
        mcap.display(),
        raw.display()
    );
    let mut recordings = Vec::new();
    for (path, stats, info) in [(raw, &stats, &info), (mcap, &mcap_stats, &mcap_info)] {
        let bytes = std::fs::metadata(path)?.len();
        writeln!(
            out,
            "\n{} ({bytes} bytes) reads back identical:",
            path.display()
        )?;
        let report = stats.report(info);
        write!(out, "{}", report.to_text())?;
        recordings.push(Recording {
            path: path.display().to_string(),
            bytes,
            info: report,
        });
    }
    Ok((from_mcap, recordings))
}

/// Fits the B-spline ground truth to the keyframes, writes it at 120 Hz and the events' labels,
/// and compares both with the exact truth and with the piecewise-constant baseline.
fn annotate(
    out: &mut impl std::io::Write,
    events: &EventBuffer,
    renderer: &aeuav_sim::SceneRenderer,
    keyframes: &[Keyframe],
    outputs: &SceneOutputs,
    dir: &std::path::Path,
) -> anyhow::Result<Annotation> {
    let spline = aeuav_annotate::fit(keyframes, &FitOptions::default())?;
    let baseline = PiecewiseConstant::new(keyframes)?;
    let (_, end) = spline.span_micros();
    let truth = DenseTruth::new(
        (0..=end / 1_000)
            .map(|ms| {
                let b = renderer.truth_at(ms * 1_000).bbox;
                Keyframe::new(ms * 1_000, [b.cx, b.cy, b.w, b.h].map(f64::from))
            })
            .collect(),
    )?;
    let gt = dir.join("demo.gt120.csv");
    let rows = frames::frames(&spline, DEMO_HZ)?;
    let file = std::fs::File::create(&gt).with_context(|| format!("creating {}", gt.display()))?;
    frames::write_frames_csv(std::io::BufWriter::new(file), &rows)?;
    writeln!(
        out,
        "
B-spline ground truth (λ = {} s³) from {} keyframes → {} ({} frames at {DEMO_HZ} Hz)",
        aeuav_annotate::DEFAULT_LAMBDA,
        keyframes.len(),
        gt.display(),
        rows.len()
    )?;
    let mut mean_iou = Vec::new();
    for hz in [30.0, 200.0] {
        let mean = |t: &dyn aeuav_annotate::Trajectory| {
            frames::mean_iou(t, &truth, hz).map(|m| m.map_or(0.0, |m| m.0))
        };
        let (bspline, piecewise_constant) = (mean(&spline)?, mean(&baseline)?);
        writeln!(
            out,
            "  mean IoU against the exact truth at {hz} Hz: B-spline {bspline:.3}, piecewise-constant {piecewise_constant:.3}",
        )?;
        mean_iou.push(MeanIou {
            hz,
            bspline,
            piecewise_constant,
        });
    }
    // The renderer labelled every event against the exact box of its step.
    let exact_path = outputs.labels.as_ref().context("the demo writes labels")?;
    let exact = std::fs::read(exact_path)?;
    let exact = exact
        .get(exact.len().saturating_sub(events.len())..)
        .context("labels file shorter than the events")?;
    let mut agreement = Vec::new();
    for (name, trajectory) in [
        ("B-spline", &spline as &dyn aeuav_annotate::Trajectory),
        ("piecewise-constant", &baseline),
    ] {
        let mut labels = vec![0u8; events.len()];
        let counts = Labeller::new(trajectory).label(
            &events.x,
            &events.y,
            &events.timestamp_micros,
            &mut labels,
        );
        let (mut both, mut ours_only, mut exact_only) = (0u64, 0u64, 0u64);
        for (&l, &e) in labels.iter().zip(exact) {
            match (l, e) {
                (1, 1) => both += 1,
                (1, _) => ours_only += 1,
                (_, 1) => exact_only += 1,
                _ => {}
            }
        }
        let f1 = 2.0 * both as f64 / (2 * both + ours_only + exact_only).max(1) as f64;
        writeln!(
            out,
            "  {name} event labels: {} on the target; against the exact labels {both} shared, {ours_only} extra, {exact_only} missed (F1 {f1:.3})",
            counts.target,
        )?;
        agreement.push(LabelAgreement {
            trajectory: name,
            on_target: counts.target,
            shared: both,
            extra: ours_only,
            missed: exact_only,
            f1,
        });
    }
    Ok(Annotation {
        lambda_s3: aeuav_annotate::DEFAULT_LAMBDA,
        keyframes: keyframes.len(),
        hz: DEMO_HZ,
        frames: rows.len(),
        mean_iou,
        labels: agreement,
    })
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
    renderer: &aeuav_sim::SceneRenderer,
    keyframes: &[Keyframe],
) -> anyhow::Result<Tracking> {
    let first = keyframes.first().context("no keyframe")?;
    let init = first.bounding_box();
    let scene = renderer.config();
    let tracker = fsft_core::Tracker::new(
        fsft_core::TrackerConfig::default(),
        scene.camera.sensor,
        init,
    )?;
    let end_micros = (scene.duration_s * 1e6) as i64;
    let mut score = Score {
        renderer,
        ious: Vec::new(),
        errors: Vec::new(),
    };
    let outcome = run_tracker(
        &mut events.packets_at_rate(DEMO_HZ, 0, end_micros),
        &mut [tracker],
        None,
        &mut score,
    )?;
    let (ious, errors) = (score.ious, score.errors);
    let busy_s = outcome.trackers[0].busy_secs();
    let tracking = Tracking {
        hz: DEMO_HZ,
        packets: ious.len(),
        sr_auc: aeuav_eval::success_auc(&ious),
        pr_20: aeuav_eval::precision_at_20(&errors),
        packets_per_sec: ious.len() as f64 / busy_s.max(1e-9),
    };
    writeln!(
        out,
        "\nFSFT at {DEMO_HZ} Hz from the first keyframe: {} packets, SR-AUC {:.1}, PR@20 {:.1}, tracker {:.0} packets/s",
        tracking.packets, tracking.sr_auc, tracking.pr_20, tracking.packets_per_sec
    )?;
    Ok(tracking)
}

/// Each packet's estimate against the scene's exact truth at the packet's end.
struct Score<'a> {
    renderer: &'a aeuav_sim::SceneRenderer,
    ious: Vec<f64>,
    errors: Vec<f64>,
}

impl Observer<anyhow::Error> for Score<'_> {
    fn packet(&mut self, step: &Step<'_, '_>) -> anyhow::Result<()> {
        let estimate = &step.estimates[0];
        let truth = self.renderer.truth_at(step.packet.end_micros()).bbox;
        self.ious.push(estimate.bbox.iou(&truth));
        self.errors
            .push(aeuav_eval::center_error(&estimate.bbox, &truth));
        Ok(())
    }
}
