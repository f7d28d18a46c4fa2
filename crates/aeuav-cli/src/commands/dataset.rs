//! `aeuav-cli dataset info DIR` and `dataset miniature -o DIR`; the AE-UAV tree as `bench
//! --dataset` and `eval --dataset` read it (`aeuav_dataset` does the reading).

use std::fmt::Write as _;
use std::io::Write as _;

use aeuav_annotate::FitOptions;
use aeuav_dataset::{Dataset, Record, RecordFacts, Selection};
use anyhow::{Context, bail};
use serde::Serialize;

use crate::cli::{DatasetArgs, DatasetCommand, DatasetInfoArgs, DatasetLayoutArgs, MiniatureArgs};
use crate::resolve::{assumptions, describe, select};

/// Runs `dataset`.
pub fn run(args: &DatasetArgs) -> anyhow::Result<()> {
    match &args.command {
        DatasetCommand::Info(args) => info(args),
        DatasetCommand::Miniature(args) => miniature(args),
    }
}

/// `dataset miniature`.
fn miniature(args: &MiniatureArgs) -> anyhow::Result<()> {
    let options = aeuav_dataset::MiniatureOptions {
        flights: args.flights,
        records_per_flight: args.records,
        duration_secs: args.duration,
        seed: args.seed,
        compression: args.hdf5_compression,
    };
    if options.flights == 0 || options.records_per_flight == 0 || options.duration_secs == 0 {
        bail!("--flights, --records and --duration must be at least 1");
    }
    let started = std::time::Instant::now();
    let records = aeuav_dataset::write_miniature(&args.output, &options)?;
    let json = MiniatureSummary {
        output: args.output.display().to_string(),
        flights: options.flights,
        duration_s: options.duration_secs,
        seed: options.seed,
        records: records
            .iter()
            .map(|r| MiniatureRow {
                flight: &r.flight,
                name: &r.name,
                split: r.split,
                events: r.events,
                target_events: r.target_events,
                keyframes: r.keyframes,
            })
            .collect(),
        wall_s: started.elapsed().as_secs_f64(),
    };
    if crate::ui::print_json(&json)? {
        return Ok(());
    }
    for r in &records {
        crate::note!(
            "{}/{} ({}): {} events, {} on the target, {} keyframes",
            r.flight,
            r.name,
            r.split,
            r.events,
            r.target_events,
            r.keyframes
        );
    }
    crate::note!("{} records → {}", records.len(), args.output.display());
    Ok(())
}

/// What `dataset miniature --json` prints (docs/CLI.md).
#[derive(Debug, Serialize)]
struct MiniatureSummary<'a> {
    output: String,
    flights: usize,
    duration_s: u32,
    seed: u64,
    records: Vec<MiniatureRow<'a>>,
    wall_s: f64,
}

/// One record of `dataset miniature --json`.
#[derive(Debug, Serialize)]
struct MiniatureRow<'a> {
    flight: &'a str,
    name: &'a str,
    split: &'static str,
    events: u64,
    target_events: u64,
    keyframes: usize,
}

fn secs(micros: i64) -> f64 {
    micros as f64 * 1e-6
}

/// `dataset info`.
fn info(args: &DatasetInfoArgs) -> anyhow::Result<()> {
    let assumptions = assumptions(&args.layout)?;
    let dataset = Dataset::open(&args.dir)?;
    let selection = select(&dataset, &args.layout)?;
    let fit = FitOptions::default();
    let mut rows = Vec::new();
    for record in &selection.records {
        let facts = record
            .facts(&assumptions)
            .with_context(|| format!("record {}", record.name))?;
        let agreement = if args.labels && facts.labels.is_some() && record.keyframes.is_some() {
            record
                .label_agreement(&assumptions, &fit)
                .with_context(|| format!("labels of {}", record.name))?
        } else {
            None
        };
        rows.push((*record, facts, agreement));
    }
    let out = if crate::ui::json() {
        let value = json(&dataset, &selection, &rows, &args.layout);
        format!("{}\n", serde_json::to_string_pretty(&value)?)
    } else {
        text(&dataset, &selection, &rows, &args.layout)
    };
    std::io::stdout()
        .lock()
        .write_all(out.as_bytes())
        .context("writing to stdout")?;
    Ok(())
}

type Row<'a> = (
    &'a Record,
    RecordFacts,
    Option<aeuav_dataset::LabelAgreement>,
);

fn duration_s(facts: &RecordFacts) -> f64 {
    facts.span_micros.map_or(0.0, |(a, b)| secs(b - a))
}

fn text(
    dataset: &Dataset,
    selection: &Selection<'_>,
    rows: &[Row<'_>],
    layout: &DatasetLayoutArgs,
) -> String {
    let mut out = String::new();
    let flights: std::collections::BTreeSet<&str> =
        rows.iter().map(|(r, _, _)| r.flight.as_str()).collect();
    let events: u64 = rows.iter().map(|(_, f, _)| f.events).sum();
    let keyframes: usize = rows.iter().map(|(_, f, _)| f.keyframes).sum();
    let duration: f64 = rows.iter().map(|(_, f, _)| duration_s(f)).sum();
    let _ = writeln!(
        out,
        "AE-UAV tree {} ({}): {} records in {} flights, {duration:.1} s, {events} events, {keyframes} keyframes",
        dataset.root.display(),
        selection.split,
        rows.len(),
        flights.len(),
    );
    let _ = writeln!(out, "splits: {}", split_summary(dataset));
    let _ = writeln!(out, "assumed: {}", describe(layout));
    let _ = writeln!(
        out,
        "\n| record | flight | split | events | duration s | layout | keyframes | frames | truth s | labels | spline .pkl | attributes |"
    );
    out.push_str("|---|---|---|---:|---:|---|---:|---|---|---|---|---|\n");
    for (record, facts, agreement) in rows {
        out.push_str(&record_row(record, facts, agreement.as_ref()));
    }
    let warnings: Vec<String> = rows
        .iter()
        .flat_map(|(r, f, _)| f.warnings.iter().map(move |w| format!("{}: {w}", r.name)))
        .collect();
    if !warnings.is_empty() {
        let _ = writeln!(out, "\nwarnings:");
        for w in warnings {
            let _ = writeln!(out, "- {w}");
        }
    }
    if rows.iter().any(|(r, _, _)| r.spline_pickle.is_some()) {
        out.push_str("\nThe .pkl splines are Python pickles and are never opened (unpickling runs code): the truth is the annotator's fit of the .txt keyframes; pyfsft.annotate.load_pickle(path, trust_pickle=True) compares one with it.\n");
    }
    out
}

/// `test 1, train 2, val 1` (and what is missing or unlisted).
fn split_summary(dataset: &Dataset) -> String {
    let splits: Vec<String> = dataset
        .splits
        .iter()
        .map(|s| {
            let found = s
                .entries
                .iter()
                .filter(|(n, _)| dataset.records.iter().any(|r| r.name == *n))
                .count();
            if found == s.entries.len() {
                format!("{} {}", s.name, found)
            } else {
                format!("{} {found} of {} listed", s.name, s.entries.len())
            }
        })
        .collect();
    let unlisted = dataset
        .records
        .iter()
        .filter(|r| r.splits.is_empty())
        .count();
    format!(
        "{}{}",
        if splits.is_empty() {
            "none (no <split>_dataset.txt)".to_owned()
        } else {
            splits.join(", ")
        },
        if unlisted > 0 {
            format!("; {unlisted} records in no split")
        } else {
            String::new()
        }
    )
}

/// One record's line of the table.
fn record_row(
    record: &Record,
    facts: &RecordFacts,
    agreement: Option<&aeuav_dataset::LabelAgreement>,
) -> String {
    let frames = facts
        .keyframe_frames
        .map_or_else(|| "–".to_owned(), |(a, b)| format!("{a:.0}–{b:.0}"));
    let truth = facts.keyframe_span_micros.map_or_else(
        || "–".to_owned(),
        |(a, b)| {
            let o = facts.origin_micros;
            format!("{:.3}–{:.3}", secs(a - o), secs(b - o))
        },
    );
    let labels = match (&facts.labels, agreement) {
        (None, _) => "none".to_owned(),
        (Some(d), None) => d.clone(),
        (Some(d), Some(a)) => format!(
            "{d}: {} target in span, ours {}, IoU {}",
            a.file_target,
            a.ours_target,
            a.iou().map_or_else(
                || "– (no event in the keyframe span)".to_owned(),
                |v| format!("{v:.3}")
            )
        ),
    };
    format!(
        "| {} | {} | {} | {} | {:.3} | {} | {} | {frames} | {truth} | {labels} | {} | {} |\n",
        record.name,
        record.flight,
        if record.splits.is_empty() {
            "–".to_owned()
        } else {
            record.splits.join(",")
        },
        facts.events,
        duration_s(facts),
        facts.layout,
        facts.keyframes,
        if record.spline_pickle.is_some() {
            "present (not read)"
        } else {
            "–"
        },
        record.attributes.join(", "),
    )
}

fn json(
    dataset: &Dataset,
    selection: &Selection<'_>,
    rows: &[Row<'_>],
    layout: &DatasetLayoutArgs,
) -> serde_json::Value {
    let records: Vec<serde_json::Value> = rows
        .iter()
        .map(|(r, f, a)| {
            serde_json::json!({
                "name": r.name,
                "flight": r.flight,
                "events_file": r.events,
                "splits": r.splits,
                "description": r.description,
                "attributes": r.attributes,
                "events": f.events,
                "span_us": f.span_micros,
                "duration_s": duration_s(f),
                "geometry": f.geometry.map(|g| format!("{}x{}", g.width, g.height)),
                "layout": f.layout,
                "labels": f.labels,
                "origin_us": f.origin_micros,
                "keyframes": f.keyframes,
                "keyframe_span_us": f.keyframe_span_micros,
                "keyframe_frames": f.keyframe_frames,
                "name_frames": r.parsed.as_ref().map(|n| n.frames),
                "segment_s": r.parsed.as_ref().map(|n| n.segment_secs),
                "spline_pickle": r.spline_pickle,
                "warnings": f.warnings,
                "label_agreement": a.map(|a| serde_json::json!({
                    "events_in_span": a.events,
                    "events_outside_span": a.outside_span,
                    "file_target": a.file_target,
                    "file_target_outside_span": a.file_target_outside_span,
                    "ours_target": a.ours_target,
                    "both": a.both,
                    "iou": a.iou(),
                })),
            })
        })
        .collect();
    let splits: serde_json::Map<String, serde_json::Value> = dataset
        .splits
        .iter()
        .map(|s| {
            let missing: Vec<&str> = s
                .entries
                .iter()
                .map(|(n, _)| n.as_str())
                .filter(|n| !dataset.records.iter().any(|r| r.name == *n))
                .collect();
            (
                s.name.clone(),
                serde_json::json!({"file": s.path, "listed": s.entries.len(), "missing": missing}),
            )
        })
        .collect();
    serde_json::json!({
        "root": dataset.root,
        "selection": selection.split,
        "assumptions": {
            "summary": describe(layout),
            "hdf5_layout": layout.hdf5_layout,
            "keyframe_columns": layout.keyframe_columns,
            "keyframe_fps": layout.keyframe_fps,
            "keyframe_frames": layout.keyframe_frames,
            "time_origin": layout.time_origin,
        },
        "splits": splits,
        "records": records,
    })
}
