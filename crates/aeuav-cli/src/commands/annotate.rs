//! `aeuav-cli annotate keyframes.csv [--frames HZ -o gt.csv] [--events seq.raw --labels l.npy]`:
//! fit the continuous-time ground truth and write what was asked for.

use std::fs::File;
use std::io::{BufReader, BufWriter, Write as _};
use std::path::Path;
use std::time::Instant;

use aeuav_annotate::keyframes::{read_aeuav_txt, read_csv_file};
use aeuav_annotate::{
    AeuavLayout, BoxConvention, Extrapolation, FitOptions, Keyframe, LabelCounts, Labeller,
    PiecewiseConstant, Trajectory, fit, frames,
};
use anyhow::{Context, bail};
use fsft_core::EventBuffer;
use serde::Serialize;

use crate::cli::AnnotateArgs;
use crate::values::{KeyframeFormat, Method};

/// What `annotate --json` prints (docs/CLI.md).
#[derive(Debug, Default, Serialize)]
struct AnnotateSummary {
    keyframes: usize,
    span_micros: [i64; 2],
    lambda_s3: f64,
    control_points: usize,
    fit_ms: f64,
    method: &'static str,
    frames: Option<FramesSummary>,
    labels: Option<LabelsSummary>,
    truth: Vec<TruthComparison>,
}

/// The frame-level truth written, in `annotate --json`.
#[derive(Debug, Serialize)]
struct FramesSummary {
    hz: f64,
    rows: usize,
    output: String,
}

/// The per-event labels written, in `annotate --json`.
#[derive(Debug, Serialize)]
struct LabelsSummary {
    output: String,
    events: u64,
    on_target: u64,
    outside_span: u64,
    decode_s: f64,
    labelling_s: f64,
}

/// Mean IoU against dense truth at one rate, in `annotate --json` (`null`: no frames in common).
#[derive(Debug, Serialize)]
struct TruthComparison {
    hz: f64,
    frames: Option<usize>,
    bspline_iou: Option<f64>,
    linear_iou: Option<f64>,
}

/// Runs `annotate`.
pub fn run(args: &AnnotateArgs) -> anyhow::Result<()> {
    let inputs = [
        Some(&args.keyframes),
        args.events.as_ref(),
        args.truth.as_ref(),
    ];
    let inputs: Vec<_> = inputs.into_iter().flatten().collect();
    for output in [&args.output, &args.labels].into_iter().flatten() {
        aeuav_io::output::ensure_not_input(&inputs, output)?;
    }
    if crate::ui::json() && args.frames.is_some() && args.output.is_none() {
        bail!(
            "--json prints the summary on stdout, where the frames go without -o; give -o gt.csv"
        );
    }
    let keyframes = read_keyframes(args)?;
    let extrapolation = if args.clamp {
        Extrapolation::Clamp
    } else {
        Extrapolation::Refuse
    };
    let options = FitOptions {
        lambda: args.lambda,
        knots: args.knots.0,
        extrapolation,
    };
    let started = Instant::now();
    let spline = fit(&keyframes, &options)
        .with_context(|| format!("fitting {}", args.keyframes.display()))?;
    let fit_ms = started.elapsed().as_secs_f64() * 1e3;
    let baseline = PiecewiseConstant::new(&keyframes)?.with_extrapolation(extrapolation);
    let (start, end) = spline.span_micros();
    let mut summary = AnnotateSummary {
        keyframes: keyframes.len(),
        span_micros: [start, end],
        lambda_s3: args.lambda,
        control_points: spline.control_points().len(),
        fit_ms,
        method: match args.method {
            Method::Bspline => "bspline",
            Method::Linear => "linear",
        },
        ..AnnotateSummary::default()
    };
    crate::note!(
        "{} keyframes over [{start}, {end}] µs; cubic B-spline, λ = {} s³, {} control points, fitted in {fit_ms:.3} ms",
        keyframes.len(),
        args.lambda,
        spline.control_points().len(),
    );
    let trajectory: &dyn Trajectory = match args.method {
        Method::Bspline => &spline,
        Method::Linear => &baseline,
    };
    if let Some(hz) = args.frames {
        let rows = frames::frames(trajectory, hz)?;
        match &args.output {
            Some(path) => {
                aeuav_io::output::write_with(path, |out| {
                    frames::write_frames_csv(out, &rows).map_err(anyhow::Error::from)
                })
                .with_context(|| format!("writing {}", path.display()))?;
                crate::note!("{} frames at {hz} Hz → {}", rows.len(), path.display());
                summary.frames = Some(FramesSummary {
                    hz,
                    rows: rows.len(),
                    output: path.display().to_string(),
                });
            }
            None => frames::write_frames_csv(std::io::stdout().lock(), &rows)
                .context("writing the frames to stdout")?,
        }
    }
    if let (Some(events), Some(labels)) = (&args.events, &args.labels) {
        summary.labels = Some(label(args, trajectory, events, labels)?);
    }
    if let Some(path) = &args.truth {
        let truth =
            aeuav_annotate::frames::DenseTruth::new(read_csv_file(path, BoxConvention::Center)?)
                .with_context(|| format!("dense truth {}", path.display()))?;
        summary.truth = compare_truth(args, path, &truth, &spline, &baseline)?;
    }
    crate::ui::print_json(&summary)?;
    Ok(())
}

/// The mean IoU of the spline and the baseline against dense truth at each `--compare-hz`.
fn compare_truth(
    args: &AnnotateArgs,
    path: &Path,
    truth: &aeuav_annotate::frames::DenseTruth,
    spline: &dyn Trajectory,
    baseline: &dyn Trajectory,
) -> anyhow::Result<Vec<TruthComparison>> {
    let mut out = Vec::new();
    {
        for &hz in &args.compare_hz {
            let bspline = frames::mean_iou(spline, truth, hz)?;
            let linear = frames::mean_iou(baseline, truth, hz)?;
            let text = |m: Option<(f64, usize)>| match m {
                Some((iou, n)) => format!("{iou:.4} over {n} frames"),
                None => "no frames in common".to_owned(),
            };
            crate::note!(
                "mean IoU against {} at {hz} Hz: B-spline {}, piecewise-constant {}",
                path.display(),
                text(bspline),
                text(linear)
            );
            out.push(TruthComparison {
                hz,
                frames: bspline.map(|(_, n)| n),
                bspline_iou: bspline.map(|(iou, _)| iou),
                linear_iou: linear.map(|(iou, _)| iou),
            });
        }
    }
    Ok(out)
}

fn read_keyframes(args: &AnnotateArgs) -> anyhow::Result<Vec<Keyframe>> {
    let path = &args.keyframes;
    let format = match args.keyframe_format {
        Some(f) => f,
        None if path
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("txt")) =>
        {
            KeyframeFormat::Aeuav
        }
        None => KeyframeFormat::Csv,
    };
    Ok(match format {
        KeyframeFormat::Csv => {
            let headerless = if args.corner {
                BoxConvention::Corner
            } else {
                BoxConvention::Center
            };
            read_csv_file(path, headerless)?
        }
        KeyframeFormat::Aeuav => {
            let layout = AeuavLayout {
                fps: args.fps,
                columns: args.columns.0.clone(),
                origin_micros: args.origin_us,
            };
            let file = File::open(path).with_context(|| format!("opening {}", path.display()))?;
            read_aeuav_txt(BufReader::new(file), path, &layout)?
        }
    })
}

/// Streams the recording, labels each chunk in parallel, writes the labels as they come.
fn label(
    args: &AnnotateArgs,
    trajectory: &dyn Trajectory,
    events_path: &Path,
    labels_path: &Path,
) -> anyhow::Result<LabelsSummary> {
    let options = crate::resolve::open_options(&args.input);
    let mut source = aeuav_io::open(events_path, &options)?;
    let (output, file) = aeuav_io::output::AtomicOutput::create(labels_path)
        .with_context(|| format!("creating {}", labels_path.display()))?;
    let mut writer = aeuav_io::npy::NpyU8Writer::new(BufWriter::new(file))?;
    let labeller = Labeller::new(trajectory);
    let (mut events, mut triggers, mut labels) = (EventBuffer::default(), Vec::new(), Vec::new());
    let mut counts = LabelCounts::default();
    let (mut decode_s, mut labelling_s) = (0.0f64, 0.0f64);
    let bar = crate::shared::progress_bar(source.info().total_bytes);
    loop {
        let t0 = Instant::now();
        let more = source.read_chunk(&mut events, &mut triggers);
        decode_s += t0.elapsed().as_secs_f64();
        bar.set_position(source.bytes_read());
        let more = more.inspect_err(|_| bar.finish_and_clear())?; // aeuav-io's error names the file
        if !more {
            break;
        }
        let t0 = Instant::now();
        labels.resize(events.len(), 0);
        counts += labeller.label(&events.x, &events.y, &events.timestamp_micros, &mut labels);
        labelling_s += t0.elapsed().as_secs_f64();
        writer.write(&labels)?;
        events.clear();
        triggers.clear();
    }
    bar.finish_and_clear();
    let mut out = writer.finish()?;
    out.flush()
        .with_context(|| format!("writing {}", labels_path.display()))?;
    drop(out);
    output
        .commit()
        .with_context(|| format!("writing {}", labels_path.display()))?;
    let rate = |s: f64| counts.events as f64 / s.max(1e-9) * 1e-6;
    crate::note!(
        "{} events labelled → {}: {} on the target ({:.3} %), {} outside the annotated span, {} decided at their own time; decoding {decode_s:.2} s ({:.1} Mev/s), labelling {labelling_s:.3} s ({:.0} Mev/s)",
        counts.events,
        labels_path.display(),
        counts.target,
        counts.target as f64 / counts.events.max(1) as f64 * 100.0,
        counts.outside_span,
        counts.evaluated,
        rate(decode_s),
        rate(labelling_s),
    );
    Ok(LabelsSummary {
        output: labels_path.display().to_string(),
        events: counts.events,
        on_target: counts.target,
        outside_span: counts.outside_span,
        decode_s,
        labelling_s,
    })
}
