//! `aeuav-cli sim`: synthetic air-to-air scenes with exact ground truth.

use aeuav_sim::SceneConfig;
use aeuav_sim::output::SceneOutputs;
use anyhow::{Context, bail};
use serde::Serialize;

use crate::cli::{SceneArgs, SimArgs, SimCommand, SuiteArgs};
use crate::resolve::{scenario, sim_imu};

/// What `sim --json` prints (docs/CLI.md).
#[derive(Debug, Serialize)]
struct SceneSummary {
    output: String,
    events: u64,
    target_events: u64,
    mean_rate_events_per_sec: f64,
    /// Box side `sqrt(w·h)` at the start, the end, and its mean, px.
    box_side_px: [f64; 3],
    /// Closest and farthest range, m.
    range_m: [f64; 2],
    wall_s: f64,
}

/// What `sim suite --json` prints (docs/CLI.md).
#[derive(Debug, Serialize)]
struct SuiteSummary {
    output: String,
    family: &'static str,
    duration_s: f64,
    sequences: Vec<String>,
    events: u64,
    wall_s: f64,
}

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
    let json = SceneSummary {
        output: output.display().to_string(),
        events: summary.events,
        target_events: summary.target_events,
        mean_rate_events_per_sec: summary.mean_rate_events_per_sec,
        box_side_px: [
            summary.box_side_px.0,
            summary.box_side_px.1,
            summary.box_side_px.2,
        ],
        range_m: [summary.range_m.0, summary.range_m.1],
        wall_s: started.elapsed().as_secs_f64(),
    };
    if crate::ui::print_json(&json)? {
        return Ok(());
    }
    crate::note!(
        "{}: {} events ({:.2} Mev/s of sensor time, {} on the target), box {:.1} → {:.1} px, range {:.0}–{:.0} m, in {:.1} s",
        json.output,
        json.events,
        json.mean_rate_events_per_sec * 1e-6,
        json.target_events,
        json.box_side_px[0],
        json.box_side_px[1],
        json.range_m[0],
        json.range_m[1],
        json.wall_s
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
    let bar = crate::shared::count_bar(aeuav_sim::suite::sequence_count(args.family), "sequences");
    bar.tick();
    let manifest =
        aeuav_sim::suite::write_suite_with_progress(&args.output, &options, &|name: &str| {
            bar.set_message(name.to_owned());
            bar.inc(1);
        })
        .with_context(|| format!("writing the suite into {}", args.output.display()));
    bar.finish_and_clear();
    let manifest = manifest?;
    let events: u64 = manifest.sequences.iter().map(|s| s.summary.events).sum();
    let json = SuiteSummary {
        output: args.output.display().to_string(),
        family: manifest.family.name(),
        duration_s: args.duration,
        sequences: manifest.sequences.iter().map(|s| s.name.clone()).collect(),
        events,
        wall_s: started.elapsed().as_secs_f64(),
    };
    if crate::ui::print_json(&json)? {
        return Ok(());
    }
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
