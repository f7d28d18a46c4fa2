//! The one place where parsed arguments become the libraries' configurations (ripgrep's "low
//! to high" arguments): open options, the tracker configuration, the evaluation options, the
//! dataset's assumptions, the scene, and what `bench` and `eval` run over. Commands call these;
//! no command reaches into another.

use std::path::{Path, PathBuf};

use aeuav_annotate::AeuavLayout;
use aeuav_dataset::{Assumptions, Dataset, Record, Selection, TimeOrigin};
use aeuav_eval::Protocol;
use aeuav_eval::suite::{self, EvalOptions, SuiteSequence, TruthChoice};
use aeuav_sim::Scenario;
use anyhow::{Context, bail};
use fsft_core::{BoundingBox, TrackerConfig, Variant};

use crate::cli::{BenchArgs, DatasetLayoutArgs, ImuArgs, InputArgs, SceneArgs, ScoringArgs};
use crate::values::TruthArg;

/// The library's open options from the command line's input arguments.
pub fn open_options(input: &InputArgs) -> aeuav_io::OpenOptions {
    aeuav_io::OpenOptions {
        format: input.in_format,
        geometry: input.geometry,
        topic: input.topic.clone(),
        hdf5_layout: input.hdf5_layout.clone(),
    }
}

/// Largest configuration file read, bytes. The full default configuration is about 4 KB of
/// TOML; anything past 1 MiB is not a configuration (`--config /dev/zero` would otherwise read
/// until memory runs out).
pub const MAX_CONFIG_BYTES: u64 = 1 << 20;

/// The text of `path`, refused past `max_bytes` (read at most one byte more).
fn read_bounded(path: &Path, max_bytes: u64) -> anyhow::Result<String> {
    use std::io::Read as _;
    let file = std::fs::File::open(path).with_context(|| format!("reading {}", path.display()))?;
    let mut bytes = Vec::new();
    file.take(max_bytes + 1)
        .read_to_end(&mut bytes)
        .with_context(|| format!("reading {}", path.display()))?;
    if bytes.len() as u64 > max_bytes {
        bail!(
            "{} is larger than the {max_bytes}-byte limit of a configuration file",
            path.display()
        );
    }
    String::from_utf8(bytes).with_context(|| format!("{} is not UTF-8 text", path.display()))
}

/// The tracker configuration in `path` (TOML, or JSON by extension; missing fields take their
/// defaults), validated; the defaults without a path.
pub fn read_config(path: Option<&Path>) -> anyhow::Result<TrackerConfig> {
    let Some(path) = path else {
        return Ok(TrackerConfig::default());
    };
    let text = read_bounded(path, MAX_CONFIG_BYTES)?;
    let config: TrackerConfig = if path.extension().is_some_and(|e| e == "json") {
        serde_json::from_str(&text).with_context(|| format!("parsing {}", path.display()))?
    } else {
        toml::from_str(&text).with_context(|| format!("parsing {}", path.display()))?
    };
    config
        .validate()
        .with_context(|| format!("the tracker configuration in {}", path.display()))?;
    Ok(config)
}

/// `--config` with `--variant` applied, validated.
pub fn tracker_config(path: Option<&Path>, variant: Variant) -> anyhow::Result<TrackerConfig> {
    let config = read_config(path)?.with_variant(variant);
    config
        .validate()
        .with_context(|| "the tracker configuration")?;
    Ok(config)
}

/// The first keyframe of a keyframe CSV (`t_us,cx,cy,w,h`, corner boxes by header too), read
/// by the annotator's reader.
pub fn first_keyframe(path: &Path) -> anyhow::Result<BoundingBox> {
    let keyframes =
        aeuav_annotate::keyframes::read_csv_file(path, aeuav_annotate::BoxConvention::Center)?;
    keyframes
        .first()
        .map(aeuav_annotate::Keyframe::bounding_box)
        .with_context(|| format!("{} has no keyframe row t_us,cx,cy,w,h", path.display()))
}

/// The evaluation options from the command line (`hz` decided by the caller).
pub fn eval_options(scoring: &ScoringArgs, hz: f64) -> anyhow::Result<EvalOptions> {
    let max = suite::MAX_EVAL_HZ;
    if !(hz.is_finite() && hz > 0.0 && hz <= max) {
        bail!("the evaluation rate (--hz) must be in (0, {max}] Hz, not {hz}");
    }
    if scoring.latency_aware && !(scoring.latency_us.is_finite() && scoring.latency_us >= 0.0) {
        bail!("--latency-us must be a non-negative number of µs");
    }
    Ok(EvalOptions {
        hz,
        protocol: Protocol::of(scoring.compat),
        latency_aware: scoring.latency_aware.then_some(scoring.latency_us),
        tolerance_micros: scoring.tolerance_us,
        fit: aeuav_annotate::FitOptions::default(),
    })
}

/// `--truth` as the evaluator's choice.
pub fn truth_choice(truth: TruthArg) -> TruthChoice {
    match truth {
        TruthArg::Auto => TruthChoice::Auto,
        TruthArg::Dense => TruthChoice::Dense,
        TruthArg::Keyframes => TruthChoice::Keyframes,
    }
}

/// The sequences of a `--gt` folder (its manifest when given or present).
pub fn suite_sequences(
    gt: &Path,
    manifest: Option<&Path>,
    layout: &DatasetLayoutArgs,
    truth: TruthArg,
) -> anyhow::Result<Vec<SuiteSequence>> {
    if layout.split.is_some() {
        bail!("--split selects records of a --dataset tree");
    }
    let manifest = manifest
        .map(Path::to_path_buf)
        .or_else(|| Some(gt.join("manifest.json")).filter(|p| p.is_file()));
    Ok(suite::discover(
        gt,
        manifest.as_deref(),
        truth_choice(truth),
    )?)
}

/// The dataset's assumptions from the command line.
pub fn assumptions(args: &DatasetLayoutArgs) -> anyhow::Result<Assumptions> {
    if !(args.keyframe_fps.is_finite() && args.keyframe_fps > 0.0) {
        bail!(
            "--keyframe-fps must be a positive rate, not {}",
            args.keyframe_fps
        );
    }
    Ok(Assumptions {
        keyframes: AeuavLayout {
            fps: args.keyframe_fps,
            columns: args.keyframe_columns.value.0.clone(),
            origin_micros: 0,
        },
        time_origin: args.time_origin.value,
        frame_base: args.keyframe_frames.value,
        hdf5_layout: args.hdf5_layout.as_ref().map(|l| l.value.clone()),
    })
}

/// The assumptions in a sentence.
pub fn describe(args: &DatasetLayoutArgs) -> String {
    let origin = match args.time_origin.value {
        TimeOrigin::FirstEvent => "the record's first event".to_owned(),
        TimeOrigin::SegmentStart => "the name's segment start".to_owned(),
        TimeOrigin::Micros(_) => format!("{} µs", args.time_origin),
    };
    format!(
        "events {}; keyframes {} at {} fps, frames counted from the {} start; frame 0 at {origin}",
        args.hdf5_layout
            .as_ref()
            .map_or_else(|| "in the guessed layout".to_owned(), |l| format!("at {l}")),
        args.keyframe_columns,
        args.keyframe_fps,
        args.keyframe_frames,
    )
}

/// The split's records, saying on stderr which listed ones the tree lacks.
pub fn select<'a>(dataset: &'a Dataset, args: &DatasetLayoutArgs) -> anyhow::Result<Selection<'a>> {
    let selection = dataset.select(args.split.as_deref())?;
    if !selection.missing.is_empty() {
        crate::note!(
            "split {}: {} listed record(s) not in the tree, left out: {}",
            selection.split,
            selection.missing.len(),
            selection.missing.join(", ")
        );
    }
    Ok(selection)
}

fn keyframe_truth_only(truth: TruthArg) -> anyhow::Result<()> {
    match truth {
        TruthArg::Auto | TruthArg::Keyframes => Ok(()),
        TruthArg::Dense => {
            bail!("--truth dense: an AE-UAV tree's truth is its keyframes (through the annotator)")
        }
    }
}

/// The records of `--split` as the evaluator's sequences (`eval --dataset`).
pub fn dataset_sequences(
    dir: &Path,
    args: &DatasetLayoutArgs,
    scoring: &ScoringArgs,
) -> anyhow::Result<Vec<SuiteSequence>> {
    keyframe_truth_only(scoring.truth)?;
    let assumptions = assumptions(args)?;
    let dataset = Dataset::open(dir)?;
    select(&dataset, args)?
        .records
        .iter()
        .map(|r| r.sequence(&assumptions).map_err(Into::into))
        .collect()
}

/// One sequence to run: its truth, its events, how to open them, and where its first box is.
pub struct BenchInput {
    /// The sequence (name, attributes, truth).
    pub sequence: SuiteSequence,
    /// Its event file.
    pub events: PathBuf,
    /// How to open it.
    pub open: aeuav_io::OpenOptions,
    /// A keyframe CSV whose first row starts the tracker; `None`: the truth at its start.
    pub keyframes: Option<PathBuf>,
}

/// What `bench` runs over: a suite or a dataset tree, its sequences, and the title of its tables.
pub struct BenchSet {
    /// The folder.
    pub root: PathBuf,
    /// The heading of `tables.md`.
    pub title: String,
    /// The sequences.
    pub inputs: Vec<BenchInput>,
}

/// What `bench` runs over: `--dataset DIR` or the suite folder.
pub fn bench_set(args: &BenchArgs) -> anyhow::Result<BenchSet> {
    match (&args.dataset, &args.suite) {
        (Some(dir), _) => dataset_bench_set(dir, args),
        (None, Some(suite)) => suite_bench_set(args, suite),
        (None, None) => bail!("give a suite folder or --dataset DIR"),
    }
}

/// The records of `--split` (and `--only`) for `bench --dataset`.
fn dataset_bench_set(dir: &Path, bench: &BenchArgs) -> anyhow::Result<BenchSet> {
    let args = &bench.dataset_layout;
    keyframe_truth_only(bench.scoring.truth)?;
    let assumptions = assumptions(args)?;
    let dataset = Dataset::open(dir)?;
    let selection = select(&dataset, args)?;
    let mut records: Vec<&Record> = selection.records.clone();
    if !bench.only.is_empty() {
        records.retain(|r| bench.only.contains(&r.name));
        if records.is_empty() {
            bail!("--only {:?} matches no record of the selection", bench.only);
        }
    }
    let inputs = records
        .into_iter()
        .map(|r| {
            Ok(BenchInput {
                sequence: r.sequence(&assumptions)?,
                events: r.events.clone(),
                open: assumptions.open_options(),
                keyframes: None,
            })
        })
        .collect::<anyhow::Result<_>>()?;
    Ok(BenchSet {
        root: dir.to_path_buf(),
        title: format!("FSFT on the AE-UAV tree ({} records)", selection.split),
        inputs,
    })
}

/// The sequences of a suite folder (and `--only`) for `bench`.
fn suite_bench_set(args: &BenchArgs, dir: &Path) -> anyhow::Result<BenchSet> {
    if args.dataset_layout.split.is_some() {
        bail!("--split selects records of a --dataset tree; a suite has none");
    }
    let manifest = dir.join(aeuav_sim::suite::MANIFEST);
    if !manifest.is_file() {
        bail!(
            "{} has no {} (write a suite with `aeuav-cli sim suite -o DIR`)",
            dir.display(),
            aeuav_sim::suite::MANIFEST
        );
    }
    let mut sequences = suite::discover(dir, Some(&manifest), truth_choice(args.scoring.truth))?;
    if !args.only.is_empty() {
        sequences.retain(|s| args.only.contains(&s.name));
        if sequences.is_empty() {
            bail!("--only {:?} matches no sequence of the suite", args.only);
        }
    }
    let inputs = sequences
        .into_iter()
        .map(|sequence| {
            let keyframes = dir.join(format!("{}.keyframes.csv", sequence.name));
            Ok(BenchInput {
                events: suite_events(dir, &sequence.name)?,
                open: aeuav_io::OpenOptions::default(),
                keyframes: keyframes.is_file().then_some(keyframes),
                sequence,
            })
        })
        .collect::<anyhow::Result<_>>()?;
    Ok(BenchSet {
        root: dir.to_path_buf(),
        title: "FSFT on the synthetic suite".into(),
        inputs,
    })
}

fn suite_events(suite: &Path, name: &str) -> anyhow::Result<PathBuf> {
    ["raw", "mcap"]
        .iter()
        .map(|e| suite.join(format!("{name}.{e}")))
        .find(|p| p.is_file())
        .with_context(|| format!("no {name}.raw or {name}.mcap in {}", suite.display()))
}

/// The scene's factors.
pub fn scenario(args: &SceneArgs) -> Scenario {
    Scenario {
        geometry: args.geometry,
        illumination: args.light,
        background: args.background,
        trajectory: args.trajectory,
        size: args.size,
    }
}

/// The simulated IMU of `--imu-rate` and `--imu-time-offset-us` (none at rate 0).
pub fn sim_imu(args: &ImuArgs) -> Option<aeuav_sim::ImuConfig> {
    (args.imu_rate != 0.0).then(|| aeuav_sim::ImuConfig {
        rate_hz: args.imu_rate,
        time_offset_micros: args.imu_time_offset_us,
        ..aeuav_sim::ImuConfig::default()
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_shipped_paper_config_is_the_paper_variant() {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs/paper.toml");
        let shipped = read_config(Some(&path)).unwrap();
        assert_eq!(shipped, TrackerConfig::paper());
        assert_eq!(
            TrackerConfig::default().with_variant(Variant::Paper),
            shipped
        );
    }
}
