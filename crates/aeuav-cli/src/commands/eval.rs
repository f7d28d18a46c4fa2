//! `aeuav-cli eval --gt DIR --pred DIR [--pred DIR…] -o report/`: score results written by any
//! tracker against the ground truth, as the reference toolkits score them.

use std::path::{Path, PathBuf};

use aeuav_eval::Report;
use aeuav_eval::suite::{self, SuiteSequence};
use anyhow::{Context, bail};
use serde::Serialize;

use crate::cli::EvalArgs;
use crate::resolve;
use crate::summary::TrackerScores;

/// What `eval --json` prints (docs/CLI.md).
#[derive(Debug, Serialize)]
struct EvalSummary {
    output: String,
    hz: f64,
    compat: &'static str,
    sequences: usize,
    trackers: Vec<TrackerScores>,
    /// The first tracker against each other one (as `paired.json`); empty with one tracker.
    paired: Vec<aeuav_eval::PairedComparison>,
}

/// The trackers under `--pred` dirs: a directory holding results is one tracker (named after
/// it); one holding only directories holds one tracker per sub-directory.
fn trackers(dirs: &[PathBuf]) -> anyhow::Result<Vec<(String, PathBuf)>> {
    let mut out = Vec::new();
    for dir in dirs {
        let entries: Vec<PathBuf> = std::fs::read_dir(dir)
            .with_context(|| format!("listing {}", dir.display()))?
            .flatten()
            .map(|e| e.path())
            .collect();
        let has_results = entries
            .iter()
            .any(|p| p.is_file() && p.extension().is_some_and(|e| e == "csv" || e == "txt"));
        let name = |p: &Path| {
            p.file_name().map_or_else(
                || p.display().to_string(),
                |n| n.to_string_lossy().to_string(),
            )
        };
        if has_results {
            out.push((name(dir), dir.clone()));
        } else {
            let mut subs: Vec<PathBuf> = entries.into_iter().filter(|p| p.is_dir()).collect();
            subs.sort();
            out.extend(subs.into_iter().map(|p| (name(&p), p)));
        }
    }
    if out.is_empty() {
        bail!("no results under {dirs:?}");
    }
    Ok(out)
}

/// Runs `eval`.
pub fn run(args: &EvalArgs) -> anyhow::Result<()> {
    let sequences = match (&args.dataset, &args.gt) {
        (Some(dir), _) => resolve::dataset_sequences(dir, &args.dataset_layout, &args.scoring)?,
        (None, Some(gt)) => resolve::suite_sequences(
            gt,
            args.manifest.as_deref(),
            &args.dataset_layout,
            args.scoring.truth,
        )?,
        (None, None) => bail!("give --gt DIR or --dataset DIR"),
    };
    let trackers = trackers(&args.pred)?;
    let hz = match args.hz {
        Some(hz) => hz,
        None => infer_hz(&trackers, &sequences)?,
    };
    let options = resolve::eval_options(&args.scoring, hz)?;
    let mut results = Vec::new();
    let bar = crate::shared::count_bar(trackers.len() * sequences.len(), "sequences");
    for (name, dir) in &trackers {
        let mut missing = Vec::new();
        let result = suite::evaluate(name, &sequences, &options, |s| {
            bar.set_message(format!("{name}: {}", s.name));
            let run = suite::read_run(dir, &s.name)?;
            bar.inc(1);
            if run.is_none() {
                missing.push(s.name.clone());
            }
            Ok(run)
        })
        .with_context(|| format!("scoring {name} ({})", dir.display()));
        let result = result.inspect_err(|_| bar.finish_and_clear())?;
        if !missing.is_empty() {
            crate::note!(
                "{name}: no results for {} sequence(s), scored as failures: {}",
                missing.len(),
                missing.join(", ")
            );
        }
        if let Some(root) = &args.write_txt {
            write_txt(&root.join(name), &result)?;
        }
        results.push(result);
    }
    bar.finish_and_clear();
    let report = Report {
        protocol: options.protocol,
        matching: options.matching(),
        trackers: results,
    };
    report.write(&args.output)?;
    let mut text = aeuav_eval::report::overall_table(&report.trackers);
    // With several trackers, the first against each other one, paired by sequence.
    let mut paired = Vec::new();
    if let [first, others @ ..] = report.trackers.as_slice()
        && !others.is_empty()
    {
        paired = others
            .iter()
            .filter_map(|other| aeuav_eval::compare(first, other))
            .collect();
        let path = args.output.join("paired.json");
        aeuav_io::output::write_atomically(&path, serde_json::to_string_pretty(&paired)?)
            .with_context(|| format!("writing {}", path.display()))?;
        text.push('\n');
        text.push_str(&aeuav_eval::compare::paired_table(&paired));
    }
    let summary = EvalSummary {
        output: args.output.display().to_string(),
        hz,
        compat: options.protocol.compat.name(),
        sequences: sequences.len(),
        trackers: report.trackers.iter().map(TrackerScores::from).collect(),
        paired,
    };
    if !crate::ui::print_json(&summary)? {
        use std::io::Write as _;
        let mut out = std::io::stdout().lock();
        out.write_all(text.as_bytes())?;
        out.flush()?;
    }
    crate::note!(
        "{} sequences at {hz} Hz, {} conventions → {}",
        sequences.len(),
        options.protocol.compat.name(),
        args.output.display()
    );
    Ok(())
}

/// The frame-indexed results of `result`, one file per sequence.
fn write_txt(dir: &Path, result: &aeuav_eval::TrackerResult) -> anyhow::Result<()> {
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let nan = aeuav_eval::Rect {
        cx: f64::NAN,
        cy: f64::NAN,
        w: f64::NAN,
        h: f64::NAN,
    };
    for s in &result.sequences {
        let rows: Vec<aeuav_eval::Rect> = s
            .scores
            .per_frame_boxes
            .iter()
            .map(|b| b.unwrap_or(nan))
            .collect();
        aeuav_eval::results::write_frame_indexed(&dir.join(format!("{}.txt", s.name)), &rows)?;
    }
    Ok(())
}

fn infer_hz(trackers: &[(String, PathBuf)], sequences: &[SuiteSequence]) -> anyhow::Result<f64> {
    for (_, dir) in trackers {
        for s in sequences {
            if let Some(run) = suite::read_run(dir, &s.name)?
                && let Some(hz) = suite::inferred_hz(&run.predictions)
            {
                return Ok(hz);
            }
        }
    }
    bail!(
        "cannot tell the evaluation rate from the results (frame-indexed results carry no times): give --hz"
    )
}
