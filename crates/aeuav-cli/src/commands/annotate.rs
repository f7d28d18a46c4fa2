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
use anyhow::Context;
use fsft_core::EventBuffer;

use crate::cli::AnnotateArgs;
use crate::values::{KeyframeFormat, Method};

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
            }
            None => frames::write_frames_csv(std::io::stdout().lock(), &rows)
                .context("writing the frames to stdout")?,
        }
    }
    if let (Some(events), Some(labels)) = (&args.events, &args.labels) {
        label(args, trajectory, events, labels)?;
    }
    if let Some(path) = &args.truth {
        let truth =
            aeuav_annotate::frames::DenseTruth::new(read_csv_file(path, BoxConvention::Center)?)
                .with_context(|| format!("dense truth {}", path.display()))?;
        for &hz in &args.compare_hz {
            let mean = |t: &dyn Trajectory| -> anyhow::Result<String> {
                Ok(match frames::mean_iou(t, &truth, hz)? {
                    Some((iou, n)) => format!("{iou:.4} over {n} frames"),
                    None => "no frames in common".to_owned(),
                })
            };
            crate::note!(
                "mean IoU against {} at {hz} Hz: B-spline {}, piecewise-constant {}",
                path.display(),
                mean(&spline)?,
                mean(&baseline)?
            );
        }
    }
    Ok(())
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
) -> anyhow::Result<()> {
    let options = crate::resolve::open_options(&args.input);
    let mut source = aeuav_io::open(events_path, &options)?;
    let (output, file) = aeuav_io::output::AtomicOutput::create(labels_path)
        .with_context(|| format!("creating {}", labels_path.display()))?;
    let mut writer = aeuav_io::npy::NpyU8Writer::new(BufWriter::new(file))?;
    let labeller = Labeller::new(trajectory);
    let (mut events, mut triggers, mut labels) = (EventBuffer::default(), Vec::new(), Vec::new());
    let mut counts = LabelCounts::default();
    let (mut decode_s, mut labelling_s) = (0.0f64, 0.0f64);
    loop {
        let t0 = Instant::now();
        let more = source
            .read_chunk(&mut events, &mut triggers)
            .with_context(|| format!("reading {}", events_path.display()))?;
        decode_s += t0.elapsed().as_secs_f64();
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
    Ok(())
}
