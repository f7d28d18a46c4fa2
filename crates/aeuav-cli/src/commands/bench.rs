//! `aeuav-cli bench SUITE [--hz 30,60,120,200] [--ablations] -o report/`: run FSFT over a suite
//! at each packet rate (and each ablation), timing the tracker alone (Test FPS) and the whole
//! path from file bytes to boxes (Actual FPS), then score every run and write the paper's
//! tables: temporal resolution, ablation, attributes; and `reliability.md`, whether `tracking`
//! can be believed.

use std::collections::HashMap;
use std::fmt::Write as _;
use std::path::Path;
use std::time::Instant;

use aeuav_eval::compare::{PairedComparison, compare, paired_table};
use aeuav_eval::metrics::Rect;
use aeuav_eval::reliability::{Claim, Reliability};
use aeuav_eval::report::{attribute_table, overall_table};
use aeuav_eval::run::{ImuInput, run_tracker};
use aeuav_eval::suite::{self, SuiteSequence};
use aeuav_eval::{Report, SpeedRecord, TrackerResult};
use aeuav_io::{PacketSpan, Packetizer};
use anyhow::Context;
use fsft_core::{BoundingBox, SensorGeometry, Tracker, TrackerConfig, Variant};
use serde::Serialize;

use crate::cli::{BenchArgs, ImuInputArgs};
use crate::imu_feed::ImuFeed;
use crate::resolve::{self, BenchInput, BenchSet};
use crate::summary::TrackerScores;

/// What `bench --json` prints (docs/CLI.md).
#[derive(Debug, Serialize)]
struct BenchSummary {
    output: String,
    tables: String,
    sequences: usize,
    runs: Vec<BenchRun>,
}

/// One configuration's scores in `bench --json`.
#[derive(Debug, Serialize)]
struct BenchRun {
    variant: &'static str,
    packet_hz: f64,
    #[serde(flatten)]
    scores: TrackerScores,
}

/// Whether two rates (Hz, as typed on the command line) are the same.
fn same_rate(a: f64, b: f64) -> bool {
    (a - b).abs() < 1e-9
}

/// Paper-style names of the variants.
fn label(variant: Variant) -> &'static str {
    match variant {
        Variant::Full => "FSFT",
        Variant::WithoutKalman => "FSFT w/o Kalman",
        Variant::WithoutDirection => "FSFT w/o direction",
        Variant::WithoutCorrection => "FSFT w/o correction",
        Variant::Origin => "Origin",
        Variant::WithoutEgoMotion => "FSFT w/o ego-motion",
        Variant::WithoutDriftAwareness => "FSFT w/o drift awareness",
        Variant::WithoutSpeedAdaptation => "FSFT w/o speed adaptation",
        Variant::WithoutIdentity => "FSFT w/o identity",
        Variant::Paper => "FSFT (paper)",
    }
}

/// One configuration: a variant at a rate.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Config {
    variant: Variant,
    hz: f64,
}

impl Config {
    fn name(self) -> String {
        format!("{} @ {} Hz", label(self.variant), self.hz)
    }

    fn dir(self) -> String {
        format!("{}-{}hz", self.variant.name(), self.hz)
    }
}

/// Runs `bench`.
pub fn run(args: &BenchArgs) -> anyhow::Result<()> {
    let set = resolve::bench_set(args)?;
    let mut rates: Vec<f64> = args.hz.clone();
    if args.ablations && !rates.iter().any(|&r| same_rate(r, args.ablation_hz)) {
        rates.push(args.ablation_hz);
    }
    let base = resolve::read_config(args.config.as_deref())?;
    let pred_root = args.output.join("pred");
    let mut done: Vec<Config> = Vec::new();
    let mut reliability: HashMap<String, Reliability> = HashMap::new();
    let bar = crate::shared::count_bar(rates.len() * set.inputs.len(), "runs");
    for &hz in &rates {
        let mut configs = Vec::new();
        if args.hz.iter().any(|&r| same_rate(r, hz)) || same_rate(hz, args.ablation_hz) {
            configs.push(Config {
                variant: Variant::Full,
                hz,
            });
        }
        if args.ablations && same_rate(hz, args.ablation_hz) {
            configs.extend(
                Variant::ALL
                    .into_iter()
                    .filter(|&v| v != Variant::Full)
                    .map(|variant| Config { variant, hz }),
            );
        }
        for input in &set.inputs {
            let name = &input.sequence.name;
            bar.set_message(format!("{name} at {hz} Hz"));
            let timing = run_sequence(
                input,
                &configs,
                &base,
                &args.imu,
                &pred_root,
                &mut reliability,
            )
            .with_context(|| format!("{name} at {hz} Hz"))?;
            bar.inc(1);
            if bar.is_hidden() {
                crate::note!("{name} at {hz} Hz: {timing}");
            } else {
                bar.println(format!("{name} at {hz} Hz: {timing}"));
            }
        }
        done.extend(configs);
    }
    let sequences: Vec<SuiteSequence> = set.inputs.iter().map(|i| i.sequence.clone()).collect();
    let mut results: Vec<(Config, TrackerResult)> = Vec::new();
    for config in &done {
        let options = resolve::eval_options(&args.scoring, config.hz)?;
        let dir = pred_root.join(config.dir());
        let result = suite::evaluate(&config.name(), &sequences, &options, |s| {
            suite::read_run(&dir, &s.name)
        })?;
        results.push((*config, result));
    }
    bar.finish_and_clear();
    let tables = write_tables(args, &set, &results)?;
    write_reliability(&args.output, &done, &reliability)?;
    let summary = BenchSummary {
        output: args.output.display().to_string(),
        tables: args.output.join("tables.md").display().to_string(),
        sequences: sequences.len(),
        runs: results
            .iter()
            .map(|(c, r)| BenchRun {
                variant: c.variant.name(),
                packet_hz: c.hz,
                scores: TrackerScores::from(r),
            })
            .collect(),
    };
    if !crate::ui::print_json(&summary)? {
        use std::io::Write as _;
        let mut out = std::io::stdout().lock();
        out.write_all(tables.as_bytes())?;
        out.flush()?;
    }
    Ok(())
}

/// `reliability.md`: per configuration, the reliability table of its `tracking` estimates and
/// the sequences that said `tracking` with IoU 0 for over half a second.
fn write_reliability(
    out: &Path,
    done: &[Config],
    tables: &HashMap<String, Reliability>,
) -> anyhow::Result<()> {
    let mut text = String::from(
        "# Reliability of `tracking`

Of the estimates that say `tracking` (and have a truth box), the fraction whose box overlaps the truth (IoU > 0), by confidence bin; then the sequences whose longest stretch of `tracking` with IoU 0 exceeds 0.5 s.
",
    );
    for config in done {
        let Some(table) = tables.get(&config.dir()) else {
            continue;
        };
        let over = table.sequences_over(0.5);
        let _ = write!(
            text,
            "
## {}

{:.1} % of `tracking` estimates overlap the truth.

{}
{} of {} sequences over 0.5 s of false tracking{}
",
            config.name(),
            100.0 * table.overlap_fraction(),
            table.to_markdown(),
            over.len(),
            table.false_tracking_secs.len(),
            if over.is_empty() {
                ".".to_string()
            } else {
                format!(
                    ": {}.",
                    over.iter()
                        .map(|(name, secs)| format!("{name} ({secs:.2} s)"))
                        .collect::<Vec<_>>()
                        .join(", ")
                )
            }
        );
        if config.variant == Variant::Full {
            crate::note!(
                "{}: {:.1} % of tracking estimates overlap the truth; {} sequences over 0.5 s of false tracking",
                config.name(),
                100.0 * table.overlap_fraction(),
                over.len()
            );
        }
    }
    let path = out.join("reliability.md");
    aeuav_io::output::write_atomically(&path, text)
        .with_context(|| format!("writing {}", path.display()))
}

/// The initial box: the first keyframe (what a user gives the tracker), else the truth at its
/// start.
fn init_box(input: &BenchInput, truth: &dyn aeuav_eval::Truth) -> anyhow::Result<BoundingBox> {
    if let Some(keyframes) = &input.keyframes {
        return resolve::first_keyframe(keyframes);
    }
    let (start, _) = truth.span_micros();
    truth
        .at(start)
        .map(BoundingBox::from)
        .context("the truth has no first box")
}

/// Decodes and packetizes the sequence once, feeding every configuration's tracker each packet;
/// writes each one's track and speed.
fn run_sequence(
    input: &BenchInput,
    configs: &[Config],
    base: &TrackerConfig,
    imu_args: &ImuInputArgs,
    pred_root: &Path,
    reliability: &mut HashMap<String, Reliability>,
) -> anyhow::Result<String> {
    let Some(&Config { hz, .. }) = configs.first() else {
        return Ok("nothing to run".into());
    };
    let sequence = &input.sequence;
    let truth = suite::load_truth(sequence, hz, &aeuav_annotate::FitOptions::default())?;
    let init = init_box(input, truth.as_ref())?;
    let started = Instant::now();
    let mut source = aeuav_io::open(&input.events, &input.open)?;
    let sensor = source.info().geometry.unwrap_or(SensorGeometry::EVK4_HD);
    let (start, _) = truth.span_micros();
    // Files with a seek table (HDF5) skip what comes before the truth; others are read from
    // their start (the first packet then holds the events before it too).
    source.seek_micros(start)?;
    let mut packets = Packetizer::new(
        source.as_mut(),
        PacketSpan::Rate {
            hz,
            start_micros: Some(start),
        },
    )?;
    let mut trackers: Vec<Tracker> = configs
        .iter()
        .map(|c| Tracker::new(base.clone().with_variant(c.variant), sensor, init))
        .collect::<Result<_, _>>()?;
    let mut imu = ImuFeed::open(&input.events, sensor, imu_args)?;
    if let Some(imu) = &imu {
        for tracker in &mut trackers {
            tracker.set_imu_calibration(imu.calibration());
        }
    }
    let outcome = run_tracker::<_, anyhow::Error>(
        &mut packets,
        &mut trackers,
        imu.as_mut().map(|i| i as &mut dyn ImuInput<anyhow::Error>),
        &mut (),
    )?;
    let wall = started.elapsed().as_secs_f64();
    let mut summary = format!(
        "{} packets, decode+packetize {:.2} s, wall {wall:.2} s;",
        outcome.trackers[0].estimates.len(),
        outcome.read.as_secs_f64()
    );
    for (i, config) in configs.iter().enumerate() {
        let run = &outcome.trackers[i];
        let claims: Vec<Claim> = run
            .estimates
            .iter()
            .map(|e| Claim {
                t_micros: e.timestamp_micros,
                rect: Rect::from_corner([
                    f64::from(e.bbox.cx - e.bbox.w / 2.0),
                    f64::from(e.bbox.cy - e.bbox.h / 2.0),
                    f64::from(e.bbox.w),
                    f64::from(e.bbox.h),
                ]),
                confidence: f64::from(e.confidence),
                tracking: e.status == fsft_core::TrackStatus::Tracking,
            })
            .collect();
        reliability
            .entry(config.dir())
            .or_default()
            .add(&sequence.name, truth.as_ref(), &claims);
        let dir = pred_root.join(config.dir());
        std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
        aeuav_eval::write_track(
            &dir.join(format!("{}.csv", sequence.name)),
            &run.estimates,
            &run.latencies_ns,
        )?;
        outcome
            .speed(i)
            .write(&dir.join(SpeedRecord::file_name(&sequence.name)))?;
        let _ = write!(
            summary,
            " {} {:.0} fps",
            label(config.variant),
            run.test_fps()
        );
    }
    Ok(summary)
}

/// The full tracker against each variant, then each step of the paper's ordering (full > w/o
/// direction > w/o Kalman > w/o correction > Origin), paired by sequence.
fn paired_ablation(at_ref: &[&(Config, TrackerResult)]) -> Vec<PairedComparison> {
    const ORDER: [Variant; 5] = [
        Variant::Full,
        Variant::WithoutDirection,
        Variant::WithoutKalman,
        Variant::WithoutCorrection,
        Variant::Origin,
    ];
    let result = |v: Variant| at_ref.iter().find(|(c, _)| c.variant == v).map(|(_, r)| r);
    let against_full = ORDER[1..].iter().map(|&v| (Variant::Full, v));
    let steps = ORDER[1..].windows(2).map(|w| (w[0], w[1]));
    against_full
        .chain(steps)
        .filter_map(|(a, b)| compare(result(a)?, result(b)?))
        .collect()
}

/// Writes the reports and `tables.md`; returns the tables' text.
fn write_tables(
    args: &BenchArgs,
    set: &BenchSet,
    results: &[(Config, TrackerResult)],
) -> anyhow::Result<String> {
    let protocol = resolve::eval_options(&args.scoring, args.ablation_hz)?;
    let full: Vec<&(Config, TrackerResult)> = results
        .iter()
        .filter(|(c, _)| c.variant == Variant::Full && args.hz.iter().any(|&r| same_rate(r, c.hz)))
        .collect();
    let at_ref: Vec<&(Config, TrackerResult)> = results
        .iter()
        .filter(|(c, _)| same_rate(c.hz, args.ablation_hz))
        .collect();
    let report = |trackers: Vec<TrackerResult>, dir: &Path| -> anyhow::Result<()> {
        Report {
            protocol: protocol.protocol,
            matching: protocol.matching(),
            trackers,
        }
        .write(dir)
        .map_err(Into::into)
    };
    report(
        full.iter().map(|(_, r)| r.clone()).collect(),
        &args.output.join("resolution"),
    )?;
    if args.ablations {
        report(
            at_ref.iter().map(|(_, r)| r.clone()).collect(),
            &args.output.join("ablation"),
        )?;
    }
    let mut md = format!("# {}\n\n", set.title);
    let sequences = results.first().map_or(0, |(_, r)| r.sequences.len());
    let _ = writeln!(
        md,
        "{sequences} sequences from `{}`; `{}` conventions; the truth of each sequence at each packet rate. Scores in %. Test FPS: tracker only; Actual FPS: file bytes to boxes (decoding and packetizing included); ATQ = SR-AUC × log₃₀(Actual FPS).\n",
        set.root.display(),
        protocol.protocol.compat.name()
    );
    let _ = writeln!(
        md,
        "Tracker configuration: {}.\n",
        args.config.as_ref().map_or_else(
            || "the defaults".to_owned(),
            |p| format!("`{}`", p.display())
        )
    );
    md.push_str("## Temporal resolution (SR-AUC / PR@20)\n\n| tracker |");
    for (c, _) in &full {
        let _ = write!(md, " {} Hz |", c.hz);
    }
    md.push_str(" mean SR-AUC |\n|---|");
    md.push_str(&"---:|".repeat(full.len() + 1));
    let _ = write!(md, "\n| FSFT |");
    for (_, r) in &full {
        let _ = write!(
            md,
            " {:.2} / {:.2} |",
            r.overall.curves.success_auc, r.overall.curves.precision_20
        );
    }
    let mean = full
        .iter()
        .map(|(_, r)| r.overall.curves.success_auc)
        .sum::<f64>()
        / full.len().max(1) as f64;
    let _ = writeln!(md, " {mean:.2} |\n");
    md.push_str(&overall_table(
        &full.iter().map(|(_, r)| r.clone()).collect::<Vec<_>>(),
    ));
    if args.ablations {
        let _ = writeln!(md, "\n## Ablation at {} Hz\n", args.ablation_hz);
        md.push_str(&overall_table(
            &at_ref.iter().map(|(_, r)| r.clone()).collect::<Vec<_>>(),
        ));
        let paired = paired_ablation(&at_ref);
        let path = args.output.join("ablation").join("paired.json");
        aeuav_io::output::write_atomically(&path, serde_json::to_string_pretty(&paired)?)
            .with_context(|| format!("writing {}", path.display()))?;
        md.push_str(
            "\n### Paired by sequence (SR-AUC, points)\n\nThe full tracker against each variant, then the paper's order pair by pair. A gap is resolved when its 95 % paired-bootstrap interval excludes zero; the sign test counts sequences, so a few large losses cannot outweigh many small wins as they can in a mean.\n\n",
        );
        md.push_str(&paired_table(&paired));
    }
    let _ = writeln!(
        md,
        "\n## Attributes at {} Hz (SR-AUC / PR@20 (sequences))\n",
        args.ablation_hz
    );
    md.push_str(&attribute_table(
        &at_ref.iter().map(|(_, r)| r.clone()).collect::<Vec<_>>(),
    ));
    md.push_str("\nReports and plots: `resolution/` (FSFT at each rate), `ablation/` (the variants); every run's boxes and speed: `pred/`.\n");
    let path = args.output.join("tables.md");
    aeuav_io::output::write_atomically(&path, &md)
        .with_context(|| format!("writing {}", path.display()))?;
    Ok(md)
}
