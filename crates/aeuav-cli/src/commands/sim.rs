//! `aeuav-cli sim`: synthetic air-to-air scenes with exact ground truth.

use aeuav_sim::SceneConfig;
use aeuav_sim::output::SceneOutputs;
use anyhow::{Context, bail};

use crate::cli::{SceneArgs, SimArgs, SimCommand, SuiteArgs};
use crate::resolve::{scenario, sim_imu};

/// Runs `sim` or `sim suite`.
pub fn run(args: &SimArgs) -> anyhow::Result<()> {
    match &args.command {
        Some(SimCommand::Suite(suite)) => run_suite(suite),
        None => run_scene(&args.scene),
    }
}

fn run_scene(args: &SceneArgs) -> anyhow::Result<()> {
    let Some(output) = &args.output else {
        bail!("sim needs an output event file (-o x.raw or -o x.mcap)")
    };
    let scenario = scenario(args);
    let config = SceneConfig {
        duration_s: args.duration,
        seed: args.seed,
        step_micros: args.step_us,
        target_step_micros: args.target_step_us.or(scenario
            .geometry
            .is_fast()
            .then_some(aeuav_sim::suite::FAST_TARGET_STEP_MICROS)),
        distractors: args.distractors,
        imu: sim_imu(&args.imu),
        ..SceneConfig::new(scenario)
    };
    let mut outputs = SceneOutputs::beside(output);
    outputs.labels.clone_from(&args.labels);
    outputs.preview.clone_from(&args.preview);
    let started = std::time::Instant::now();
    let summary = aeuav_sim::write_scene(config, &outputs)
        .with_context(|| format!("rendering {}", output.display()))?;
    crate::note!(
        "{}: {} events ({:.2} Mev/s of sensor time, {} on the target), box {:.1} → {:.1} px, range {:.0}–{:.0} m, in {:.1} s",
        output.display(),
        summary.events,
        summary.mean_rate_events_per_sec * 1e-6,
        summary.target_events,
        summary.box_side_px.0,
        summary.box_side_px.1,
        summary.range_m.0,
        summary.range_m.1,
        started.elapsed().as_secs_f64()
    );
    Ok(())
}

fn run_suite(args: &SuiteArgs) -> anyhow::Result<()> {
    let started = std::time::Instant::now();
    let options = aeuav_sim::suite::SuiteOptions {
        duration_s: args.duration,
        seed: args.seed,
        extension: args.format.extension().to_owned(),
        labels: args.labels,
        distractors: args.distractors,
        family: args.family,
        step_micros: args.step_us,
        target_step_micros: args.target_step_us,
        imu: sim_imu(&args.imu),
    };
    let manifest = aeuav_sim::suite::write_suite(&args.output, &options)
        .with_context(|| format!("writing the suite into {}", args.output.display()))?;
    let events: u64 = manifest.sequences.iter().map(|s| s.summary.events).sum();
    crate::note!(
        "{} {} sequences of {} s, {} events, written to {} in {:.1} s",
        manifest.sequences.len(),
        manifest.family.name(),
        args.duration,
        events,
        args.output.display(),
        started.elapsed().as_secs_f64()
    );
    Ok(())
}
