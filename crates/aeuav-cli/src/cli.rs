//! The command line: argument types only; each command's work is in `commands/`.

use std::path::PathBuf;

use aeuav_dataset::{FrameBase, TimeOrigin};
use aeuav_io::hdf5::Hdf5Layout;
use aeuav_io::hdf5::writer::Compression;
use clap::{Args, Parser, Subcommand};

use crate::values::{
    BoxArg, CameraFromImuArg, Columns, ImuChoice, InitBox, KeyframeFormat, KnotsArg, Method,
    SidesPx, Spelled, SuiteFormat, TruthArg, named,
};

/// Event-camera UAV tracking: the FSFT tracker and the AE-UAV benchmark tools.
#[derive(Debug, Parser)]
#[command(name = "aeuav-cli", version, about, after_help = OUTPUTS_HELP)]
pub struct Cli {
    /// Print the command's summary on stdout as one JSON object instead of text (the shapes:
    /// docs/CLI.md).
    #[arg(long, global = true)]
    pub json: bool,
    /// No progress bars and no notes on stderr (errors still print).
    #[arg(short, long, global = true, conflicts_with = "verbose")]
    pub quiet: bool,
    /// More detail on stderr (what was opened, how it is read, each run as it ends).
    #[arg(short, long, global = true, action = clap::ArgAction::Count)]
    pub verbose: u8,
    /// The command.
    #[command(subcommand)]
    pub command: Command,
}

/// How every command writes its files, shown under `--help`.
pub const OUTPUTS_HELP: &str = "Outputs: every file is written beside its destination and renamed into place only when \
complete and flushed to disk, so an error, a full disk or an interrupted run (Ctrl-C, a kill) \
leaves the previous file (or nothing), never a torn one; Ctrl-C, SIGTERM and SIGHUP also remove \
the temporary file, and only SIGKILL may leave a hidden `.NAME.PID.N.tmp` beside it. An output that is one of the inputs (the same file through any \
link) is refused before anything is written.";

/// The commands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Describe an event file: format, geometry, counts, times, rates, polarity, triggers, topics.
    Info(InfoArgs),
    /// Convert an event file to another format (evt3, mcap, csv, npy), streaming.
    #[command(after_help = OUTPUTS_HELP)]
    Convert(ConvertArgs),
    /// Render the built-in synthetic scene, write it as EVT3 and MCAP, read both back and check
    /// them: the end-to-end job on an embedded default, no input needed.
    #[command(after_help = OUTPUTS_HELP)]
    Demo(DemoArgs),
    /// Track a target through an event file: packetize, run FSFT, write one row per packet.
    #[command(after_help = OUTPUTS_HELP)]
    Track(TrackArgs),
    /// Fit the continuous-time B-spline ground truth to sparse keyframe boxes: frame-level truth
    /// at any rate, per-event labels of a recording, comparison with dense truth.
    #[command(after_help = OUTPUTS_HELP)]
    Annotate(AnnotateArgs),
    /// Score trackers' results against ground truth (SR-AUC, PR, NPR, FPS, ATQ): JSON, got10k
    /// performance.json, CSV, Markdown, success and precision plots.
    #[command(after_help = OUTPUTS_HELP)]
    Eval(EvalArgs),
    /// Run FSFT over a synthetic suite at several packet rates and ablations, time it, score it
    /// and write the paper-shaped tables and plots.
    #[command(after_help = OUTPUTS_HELP)]
    Bench(BenchArgs),
    /// Draw a recording with a track (and truth) on it: event frames or time surfaces, boxes in
    /// their status colours, an inset zoom; GIF, PNG frames, MP4 (ffmpeg) or a Foxglove MCAP.
    #[command(after_help = OUTPUTS_HELP)]
    Render(RenderArgs),
    /// Render a synthetic air-to-air scene (a quadcopter seen from a UAV) with exact ground truth;
    /// `sim suite` renders the standard benchmark suite.
    #[command(after_help = OUTPUTS_HELP)]
    Sim(SimArgs),
    /// The AE-UAV dataset on disk: `dataset info DIR` describes a tree and checks the
    /// assumptions its unpublished details force; `dataset miniature` renders a small one.
    Dataset(DatasetArgs),
    /// The tracker's configuration: `config defaults` prints every parameter with its unit and
    /// default, as TOML that `--config` reads.
    Config(ConfigArgs),
    /// Print a shell completion script to stdout (e.g. `aeuav-cli completions bash >
    /// /etc/bash_completion.d/aeuav-cli`).
    Completions {
        /// The shell.
        #[arg(value_enum)]
        shell: clap_complete::Shell,
    },
    /// Print the man page (roff) to stdout, or with `-o DIR` write one page per command
    /// (`aeuav-cli.1`, `aeuav-cli-track.1`, …) into DIR.
    Man {
        /// Folder for one page per command (created).
        #[arg(short, long, value_name = "DIR")]
        output: Option<PathBuf>,
    },
}

/// Arguments of `config`.
#[derive(Debug, Args)]
pub struct ConfigArgs {
    /// What to print.
    #[command(subcommand)]
    pub command: ConfigCommand,
}

/// Subcommands of `config`.
#[derive(Debug, Subcommand)]
pub enum ConfigCommand {
    /// The whole default configuration as TOML, every field under its meaning, unit and
    /// default (with `--json`, the same values as JSON).
    Defaults {
        /// The configuration of this variant instead (paper: the paper's text).
        #[arg(long, default_value = "full", value_parser = named::<fsft_core::Variant>())]
        variant: fsft_core::Variant,
    },
}

/// Arguments of `dataset`.
#[derive(Debug, Args)]
pub struct DatasetArgs {
    /// What to do.
    #[command(subcommand)]
    pub command: DatasetCommand,
}

/// Subcommands of `dataset`.
#[derive(Debug, Subcommand)]
#[allow(clippy::large_enum_variant)] // parsed once per run; the typed layout values made it larger
pub enum DatasetCommand {
    /// Describe an AE-UAV tree (`<flight>/<record>/<record>.{h5,txt}` and split lists): records,
    /// duration, events, keyframes, splits, attributes, and warnings where the assumptions look
    /// wrong for a record.
    Info(DatasetInfoArgs),
    /// Render a miniature AE-UAV tree from the simulator, in the published layout (HDF5
    /// events with labels, `.txt` keyframes, split lists).
    Miniature(MiniatureArgs),
}

/// Arguments of `dataset info`.
#[derive(Debug, Args)]
pub struct DatasetInfoArgs {
    /// The dataset folder.
    pub dir: PathBuf,
    /// Also compare each record's per-event labels (when its file has them) with those the
    /// annotator derives from its keyframes: decodes every event.
    #[arg(long)]
    pub labels: bool,
    /// How to read the tree.
    #[command(flatten)]
    pub layout: DatasetLayoutArgs,
}

/// Arguments of `dataset miniature`.
#[derive(Debug, Args)]
pub struct MiniatureArgs {
    /// Folder for the tree (created).
    #[arg(short, long)]
    pub output: PathBuf,
    /// Flight folders.
    #[arg(long, default_value_t = 2)]
    pub flights: usize,
    /// Records per flight.
    #[arg(long, default_value_t = 2)]
    pub records: usize,
    /// Length of each record, whole seconds.
    #[arg(long, default_value_t = 2)]
    pub duration: u32,
    /// Seed of every random choice.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// `/CD/events` compression: ecf, gzip or none.
    #[arg(long, default_value = "ecf", value_name = "CODEC")]
    pub hdf5_compression: Compression,
}

/// How to read an AE-UAV tree. Its files' internals are not published: each default below is
/// an assumption, and `dataset info` warns where one looks wrong.
#[derive(Debug, Args)]
pub struct DatasetLayoutArgs {
    /// Only the records of this split: `train`, `val`, `test` (`DIR/<split>_dataset.txt`), or
    /// the path of a list file (one record per line, then its description).
    #[arg(long, value_name = "SPLIT|FILE")]
    pub split: Option<String>,
    /// Columns of `<record>.txt`, in order (frame, x, y, cx, cy, w, h, skip).
    #[arg(long, value_name = "LIST", default_value = "frame,x,y,w,h")]
    pub keyframe_columns: Spelled<Columns>,
    /// Annotation frame rate of `<record>.txt`, frames/s.
    #[arg(long, value_name = "FPS", default_value_t = 15.0)]
    pub keyframe_fps: f64,
    /// What the frame indices count from: `segment` (the segment start; the name's
    /// `(Fstart-Fend)` brackets them) or `annotated` (the name's `Fstart` is frame 0).
    #[arg(long, value_name = "segment|annotated", default_value = "segment")]
    pub keyframe_frames: Spelled<FrameBase>,
    /// Where frame 0 lies on the events' clock: `first-event`, `segment-start` (the name's
    /// `Sstart` seconds), or a time in µs.
    #[arg(
        long,
        value_name = "first-event|segment-start|US",
        default_value = "first-event"
    )]
    pub time_origin: Spelled<TimeOrigin>,
    /// Where each `.h5` keeps its events, when not guessed (as `--hdf5-layout` elsewhere:
    /// `events=/PATH[,labels=/PATH]` or `x=/P,y=/P,t=/P,p=/P[,labels=/P][,unit=us]`).
    #[arg(long, value_name = "LAYOUT")]
    pub hdf5_layout: Option<Spelled<Hdf5Layout>>,
}

/// Arguments of `annotate`.
#[derive(Debug, Args)]
pub struct AnnotateArgs {
    /// Keyframes: CSV `t_us,cx,cy,w,h` (or `t_us,x,y,w,h` corner boxes, by header; optional
    /// `weight` column), or an AE-UAV `<record>.txt` (frame indices at `--fps`).
    pub keyframes: PathBuf,
    /// Keyframe file layout; by default `.txt` is the AE-UAV layout and anything else CSV.
    #[arg(long, value_enum)]
    pub keyframe_format: Option<KeyframeFormat>,
    /// A headerless CSV holds top-left corner boxes `t_us,x,y,w,h`, not centres.
    #[arg(long)]
    pub corner: bool,
    /// AE-UAV layout: the column order (not published; this default is an assumption).
    #[arg(long, value_name = "LIST", default_value = "frame,x,y,w,h")]
    pub columns: Columns,
    /// AE-UAV layout: annotation frame rate, frames/s.
    #[arg(long, default_value_t = 15.0)]
    pub fps: f64,
    /// AE-UAV layout: time of frame 0 on the event clock, µs.
    #[arg(long, value_name = "US", default_value_t = 0)]
    pub origin_us: i64,
    /// Curvature penalty λ, s³ (time in seconds, as AE-UAV).
    #[arg(long, default_value_t = aeuav_annotate::DEFAULT_LAMBDA)]
    pub lambda: f64,
    /// Breakpoints: `keyframes` (one at every keyframe), `not-a-knot`, or a spacing in seconds.
    #[arg(
        long,
        value_name = "keyframes|not-a-knot|SECONDS",
        default_value = "keyframes"
    )]
    pub knots: KnotsArg,
    /// Trajectory: `bspline` (the paper's), or `linear` (EV-UAV's piecewise-constant extension).
    #[arg(long, value_enum, default_value_t = Method::Bspline)]
    pub method: Method,
    /// Hold the end boxes outside the keyframe span instead of refusing those times (events
    /// there are then labelled against the held box, not 0).
    #[arg(long)]
    pub clamp: bool,
    /// Write frame-level ground truth at this rate, Hz (to `-o`, or stdout).
    #[arg(long, value_name = "HZ")]
    pub frames: Option<f64>,
    /// Where the frame-level ground truth goes (CSV `t_us,cx,cy,w,h`).
    #[arg(short, long, value_name = "CSV", requires = "frames")]
    pub output: Option<PathBuf>,
    /// Label every event of this recording (needs `--labels`).
    #[arg(long, value_name = "FILE", requires = "labels")]
    pub events: Option<PathBuf>,
    /// Where the per-event labels go: `.npy` of `u8`, 1 on the target.
    #[arg(long, value_name = "NPY", requires = "events")]
    pub labels: Option<PathBuf>,
    /// Dense truth CSV `t_us,cx,cy,w,h` (a synthetic scene's `.gt.csv`): report the mean IoU of
    /// the B-spline and of the piecewise-constant baseline against it.
    #[arg(long, value_name = "CSV")]
    pub truth: Option<PathBuf>,
    /// Rates of the truth comparison, Hz.
    #[arg(
        long,
        value_name = "HZ,..",
        default_value = "30,200",
        value_delimiter = ','
    )]
    pub compare_hz: Vec<f64>,
    /// How to read `--events`.
    #[command(flatten)]
    pub input: InputArgs,
}

/// How results meet the truth (shared by `eval` and `bench`).
#[derive(Debug, Args)]
pub struct ScoringArgs {
    /// Toolkit conventions: aeuav (pytracking's truth rules; NaN and zero-size predictions
    /// fail), got10k, pytracking, pysot.
    #[arg(long, default_value = "aeuav", value_parser = named::<aeuav_eval::Compat>())]
    pub compat: aeuav_eval::Compat,
    /// Which truth: auto (dense `<seq>.gt.csv` when present, else the B-spline of
    /// `<seq>.keyframes.csv`), dense, keyframes.
    #[arg(long, value_enum, default_value_t = TruthArg::Auto)]
    pub truth: TruthArg,
    /// Score at each frame the last box the tracker had emitted by then (its measured
    /// latency, or `--latency-us`), instead of matching timestamps.
    #[arg(long)]
    pub latency_aware: bool,
    /// Latency of predictions that carry none, µs (latency-aware mode).
    #[arg(long, default_value_t = 0.0, value_name = "US")]
    pub latency_us: f64,
    /// Largest time difference between a prediction and its frame, µs (default half a frame).
    #[arg(long, value_name = "US")]
    pub tolerance_us: Option<i64>,
}

/// Arguments of `eval`.
#[derive(Debug, Args)]
pub struct EvalArgs {
    /// Ground truth: `<seq>.gt.csv` (dense `t_us,cx,cy,w,h`), `<seq>.keyframes.csv` (fitted by
    /// the annotator) or `<seq>/groundtruth.txt` (frame-indexed `x,y,w,h`).
    #[arg(long, value_name = "DIR", required_unless_present = "dataset")]
    pub gt: Option<std::path::PathBuf>,
    /// An AE-UAV tree instead of `--gt`: each record's truth is the annotator's B-spline of its
    /// `<record>.txt` keyframes; results are `<record>.csv`.
    #[arg(long, value_name = "DIR", conflicts_with_all = ["gt", "manifest"])]
    pub dataset: Option<std::path::PathBuf>,
    /// How to read `--dataset`.
    #[command(flatten)]
    pub dataset_layout: DatasetLayoutArgs,
    /// Results: `<seq>.csv` (our track output, or any CSV naming `t_us`) or `<seq>.txt`
    /// (frame-indexed `x,y,w,h`); a directory of such directories holds several trackers. With
    /// several, the first is also compared with each other one, paired by sequence
    /// (`paired.json`: mean SR-AUC difference, 95 % bootstrap interval, wins, sign test).
    #[arg(long, value_name = "DIR")]
    pub pred: Vec<std::path::PathBuf>,
    /// The suite manifest (sequence list and attributes); default `<gt>/manifest.json` if present.
    #[arg(long, value_name = "JSON")]
    pub manifest: Option<std::path::PathBuf>,
    /// Evaluation frame rate, Hz (default: the rate of the first timestamped results).
    #[arg(long)]
    pub hz: Option<f64>,
    /// How results meet the truth.
    #[command(flatten)]
    pub scoring: ScoringArgs,
    /// Also write every tracker's results in the common frame-indexed layout (one `x,y,w,h`
    /// line per frame of the grid, NaN where no box matched), `DIR/<tracker>/<seq>.txt`, for
    /// got10k and pytracking scripts.
    #[arg(long, value_name = "DIR")]
    pub write_txt: Option<std::path::PathBuf>,
    /// Output directory.
    #[arg(short, long, value_name = "DIR")]
    pub output: std::path::PathBuf,
}

/// Arguments of `bench`.
#[derive(Debug, Args)]
pub struct BenchArgs {
    /// A suite directory written by `aeuav-cli sim suite` (with `manifest.json`).
    #[arg(required_unless_present = "dataset")]
    pub suite: Option<std::path::PathBuf>,
    /// An AE-UAV tree instead of a suite: every record (or `--split`'s) from its `.h5`, truth
    /// from its `.txt` keyframes through the annotator.
    #[arg(long, value_name = "DIR", conflicts_with = "suite")]
    pub dataset: Option<std::path::PathBuf>,
    /// How to read `--dataset`.
    #[command(flatten)]
    pub dataset_layout: DatasetLayoutArgs,
    /// Packet rates, Hz (the temporal-resolution table).
    #[arg(long, value_delimiter = ',', default_value = "30,60,120,200")]
    pub hz: Vec<f64>,
    /// Also run the paper's ablations (without Kalman, direction, correction; Origin) at
    /// `--ablation-hz`.
    #[arg(long)]
    pub ablations: bool,
    /// Rate of the ablation table, Hz. The paper's ablation table is at FSFT's best rate on
    /// AE-UAV, 60 Hz (its full-system row is the 60 Hz result of the comparison table).
    #[arg(long, default_value_t = 60.0)]
    pub ablation_hz: f64,
    /// Only these sequences (by name), for a quick run.
    #[arg(long, value_delimiter = ',')]
    pub only: Vec<String>,
    /// Tracker configuration file (TOML or JSON; missing fields take their defaults): every
    /// variant starts from it, the ablations turning their components off.
    #[arg(long)]
    pub config: Option<std::path::PathBuf>,
    /// How results meet the truth.
    /// The observer's IMU (`x.imu.csv` beside each sequence, with `auto`).
    #[command(flatten)]
    pub imu: ImuInputArgs,
    #[command(flatten)]
    pub scoring: ScoringArgs,
    /// Output directory: report, tables, plots, and every run's results under `pred/`.
    #[arg(short, long, value_name = "DIR")]
    pub output: std::path::PathBuf,
}

/// Arguments of `render`.
#[derive(Debug, Args)]
pub struct RenderArgs {
    /// The event file (any supported format).
    pub file: std::path::PathBuf,
    /// A track CSV from `aeuav-cli track` (`t_us,cx,cy,w,h[,confidence,status]`).
    #[arg(long, value_name = "CSV")]
    pub track: Option<std::path::PathBuf>,
    /// Ground truth, CSV `t_us,cx,cy,w,h` (dense truth or frames at a rate).
    #[arg(long, value_name = "CSV")]
    pub gt: Option<std::path::PathBuf>,
    /// Frames per second of sensor time (each frame accumulates 1/hz of events).
    #[arg(long, default_value_t = 60.0)]
    pub hz: f64,
    /// Draw a time surface with this decay, ms, instead of the frame's events.
    #[arg(long, value_name = "MS")]
    pub surface_ms: Option<f64>,
    /// Scale of the written frames (default 0.5 for GIF, 1 otherwise).
    #[arg(long)]
    pub scale: Option<f32>,
    /// Start, seconds from the first event.
    #[arg(long, default_value_t = 0.0)]
    pub from: f64,
    /// End, seconds from the first event (default: the whole recording).
    #[arg(long)]
    pub to: Option<f64>,
    /// Output: `.gif`, `.mp4` (needs ffmpeg), `.mcap` (Foxglove: events, images, boxes), or a
    /// directory for PNG frames.
    #[arg(short, long)]
    pub output: std::path::PathBuf,
    /// How to read the input.
    #[command(flatten)]
    pub input: InputArgs,
}

/// Arguments of `track`.
#[derive(Debug, Args)]
pub struct TrackArgs {
    /// The event file (any supported format), or `-` for stdin (the format told by its first
    /// bytes, else `--in-format`).
    pub file: PathBuf,
    /// Initial box `cx,cy,w,h` in sensor pixels, or `auto`: the slow pathway's detector over
    /// the whole view (or `--search-region`) finds the target in the first packets.
    #[arg(
        long,
        value_name = "CX,CY,W,H|auto",
        conflicts_with = "init_from",
        required_unless_present = "init_from"
    )]
    pub init: Option<InitBox>,
    /// Take the initial box from the first row of a keyframe CSV (`t_us,cx,cy,w,h`).
    #[arg(long, value_name = "CSV")]
    pub init_from: Option<PathBuf>,
    /// With `--init auto`: search only this region `cx,cy,w,h` (sensor pixels).
    #[arg(long, value_name = "CX,CY,W,H")]
    pub search_region: Option<BoxArg>,
    /// With `--init auto`: the target's sides lie in `MIN,MAX` pixels.
    #[arg(long, value_name = "MIN,MAX", default_value = "6,128")]
    pub target_px: Spelled<SidesPx>,
    /// With `--init auto`: give up when nothing is found within this many seconds.
    #[arg(long, value_name = "SECONDS", default_value_t = 2.0)]
    pub acquire_within: f64,
    /// Packet rate, Hz.
    #[arg(long, default_value_t = 120.0, conflicts_with = "events_per_packet")]
    pub hz: f64,
    /// Packets of this many events instead of a rate.
    #[arg(long)]
    pub events_per_packet: Option<usize>,
    /// Tracker configuration file (TOML or JSON; missing fields take their defaults).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Feed the streaming front (`StreamingTracker`, as an autopilot does) in chunks of this
    /// many µs of events, with packets at `--hz`, and report the time of each `push` call; the
    /// output then holds every estimate it emits (a deferred activation's correction is a
    /// second row at its packet's time), each with the time of the call that emitted it.
    #[arg(long, value_name = "US", conflicts_with = "events_per_packet")]
    pub stream_chunk_us: Option<u32>,
    /// Variant: full, without-kalman, without-direction, without-correction, origin,
    /// without-ego-motion, without-drift-awareness, without-speed-adaptation, without-identity,
    /// or paper (the paper's text: every departure of this project off).
    #[arg(long, default_value = "full", value_parser = named::<fsft_core::Variant>())]
    pub variant: fsft_core::Variant,
    /// Output track: `.csv` (`t_us,cx,cy,w,h,confidence,status,latency_us`), `.json`, or
    /// `.mcap` (Foxglove-ready: the events, frames every 1/15 s with the boxes, the estimates).
    /// Written beside and renamed into place when complete; the input itself is refused. CSV
    /// rows are written as each packet is tracked: a read error late in the file keeps the rows
    /// before it (the file put in place, the error saying where it stopped). Without `-o` (or
    /// with `-o -`) the CSV rows go to stdout as they are tracked.
    #[arg(short, long)]
    pub output: Option<PathBuf>,
    /// The observer's IMU.
    #[command(flatten)]
    pub imu: ImuInputArgs,
    /// How to read the input.
    #[command(flatten)]
    pub input: InputArgs,
}

/// Arguments of `sim`.
#[derive(Debug, Args)]
#[command(args_conflicts_with_subcommands = true)]
pub struct SimArgs {
    /// `suite`: the standard suite instead of one scene.
    #[command(subcommand)]
    pub command: Option<SimCommand>,
    /// The scene.
    #[command(flatten)]
    pub scene: SceneArgs,
}

/// Subcommands of `sim`.
#[derive(Debug, Subcommand)]
pub enum SimCommand {
    /// Render a suite of 24 sequences (geometry × illumination × background, with trajectories
    /// and sizes rotated through them) and its manifest: the standard one, or the fast family.
    Suite(SuiteArgs),
}

/// One scene's factors and outputs.
#[derive(Debug, Args)]
pub struct SceneArgs {
    /// Motion geometry: pursuit, evasion, head-on; or of the fast family (5,000–15,000 px/s, the
    /// target rendered every 100 µs unless `--target-step-us` says otherwise): close-pass, orbit,
    /// tumble.
    #[arg(long, default_value = "pursuit", value_parser = named::<aeuav_sim::MotionGeometry>())]
    pub geometry: aeuav_sim::MotionGeometry,
    /// Illumination: day, backlit, night-on, night-off.
    #[arg(long, default_value = "day", value_parser = named::<aeuav_sim::Illumination>())]
    pub light: aeuav_sim::Illumination,
    /// Background: sky, urban.
    #[arg(long, default_value = "sky", value_parser = named::<aeuav_sim::Background>())]
    pub background: aeuav_sim::Background,
    /// Trajectory: straight, turning, lateral, vertical.
    #[arg(long, default_value = "turning", value_parser = named::<aeuav_sim::Trajectory>())]
    pub trajectory: aeuav_sim::Trajectory,
    /// Target size class at the start: tiny, small, medium, large.
    #[arg(long, default_value = "small", value_parser = named::<aeuav_sim::SizeClass>())]
    pub size: aeuav_sim::SizeClass,
    /// Length, seconds.
    #[arg(long, default_value_t = 8.0)]
    pub duration: f64,
    /// Seed of every random choice (the same seed gives the same bytes).
    #[arg(long, default_value_t = 7)]
    pub seed: u64,
    /// Render step, microseconds (1 to 1000).
    #[arg(long, default_value_t = 1000)]
    pub step_us: i64,
    /// Render the target's neighbourhood every this many microseconds inside each step (a
    /// divisor of --step-us; default: 100 for the fast geometries, none otherwise).
    #[arg(long)]
    pub target_step_us: Option<i64>,
    /// Passes of distractors near the target: another drone, a bird by day, a distant strobe
    /// at night (0 to 64).
    #[arg(long, default_value_t = 0)]
    pub distractors: u32,
    /// The event file: `.raw` (EVT 3.0) or `.mcap`. Truth (`.gt.csv`), keyframes
    /// (`.keyframes.csv`) and the sidecar (`.json`) are written beside it.
    #[arg(short, long)]
    pub output: Option<PathBuf>,
    /// Also write per-event target labels (npy of u8).
    #[arg(long)]
    pub labels: Option<PathBuf>,
    /// Also write a PNG of the events around mid-sequence with the truth box.
    #[arg(long)]
    pub preview: Option<PathBuf>,
    /// The observer's IMU.
    #[command(flatten)]
    pub imu: ImuArgs,
}

/// The observer's IMU written beside a scene (`x.imu.csv`, and `/imu` in MCAP).
#[derive(Debug, Args)]
pub struct ImuArgs {
    /// IMU sample rate, Hz; 0 writes no IMU.
    #[arg(long, default_value_t = 200.0)]
    pub imu_rate: f64,
    /// IMU clock minus camera clock, µs: the samples are stamped on the IMU's clock.
    #[arg(long, default_value_t = 0, allow_negative_numbers = true)]
    pub imu_time_offset_us: i64,
}

/// Arguments of `sim suite`.
#[derive(Debug, Args)]
pub struct SuiteArgs {
    /// Folder for the sequences and `manifest.json`.
    #[arg(short, long)]
    pub output: PathBuf,
    /// Sequence length, seconds.
    #[arg(long, default_value_t = 8.0)]
    pub duration: f64,
    /// Suite seed.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Event file format: raw (EVT 3.0) or mcap.
    #[arg(long, value_enum, default_value_t = SuiteFormat::Raw)]
    pub format: SuiteFormat,
    /// Also write per-event labels for each sequence.
    #[arg(long)]
    pub labels: bool,
    /// Passes of distractors near the target in every sequence (0 to 64).
    #[arg(long, default_value_t = 0)]
    pub distractors: u32,
    /// Which suite: plain (the standard one, `s00`…) or fast (close passes, orbits and tumbling
    /// objects at 5,000–15,000 px/s, tiny and small targets, `f00`…).
    #[arg(long, default_value = "plain", value_parser = named::<aeuav_sim::suite::Family>())]
    pub family: aeuav_sim::suite::Family,
    /// Render step, microseconds (1 to 1000).
    #[arg(long, default_value_t = 1000)]
    pub step_us: i64,
    /// Render each target's neighbourhood every this many microseconds inside each step
    /// (default: 100 for fast, none for plain).
    #[arg(long)]
    pub target_step_us: Option<i64>,
    /// The observer's IMU.
    #[command(flatten)]
    pub imu: ImuArgs,
}

/// How to read an input file.
#[derive(Debug, Args)]
pub struct InputArgs {
    /// Input format, when the content and extension should not decide
    /// (evt3, evt2, dat, mcap, aedat4, csv, npy, hdf5, bag).
    #[arg(long, value_name = "FORMAT", ignore_case = true, value_parser = named::<aeuav_io::Format>())]
    pub in_format: Option<aeuav_io::Format>,
    /// Sensor geometry WIDTHxHEIGHT, for files that do not state it.
    #[arg(long, value_name = "WxH")]
    pub geometry: Option<fsft_core::SensorGeometry>,
    /// MCAP topic to read when a file has several event topics.
    #[arg(long)]
    pub topic: Option<String>,
    /// Where an HDF5 file's events are, when the layout is not guessed: `prophesee`, `dsec`,
    /// `events=/PATH` (compound x, y, t, p), or `x=/P,y=/P,t=/P,p=/P[,t_offset=/P][,unit=us|ns|ms|s]`.
    #[arg(long, value_name = "LAYOUT")]
    pub hdf5_layout: Option<Hdf5Layout>,
}

/// The observer's IMU, for the tracker's ego-motion stage.
#[derive(Debug, Args)]
pub struct ImuInputArgs {
    /// IMU samples: `auto` (the file's own stream — AEDAT4 `IMUS`, MCAP `sensor_msgs/msg/Imu`,
    /// across every file of a ROS 2 bag folder — else an `x.imu.csv` beside it), `none`, or a
    /// file (IMU CSV, AEDAT4, MCAP) or a ROS 2 bag folder. Without one the tracker estimates the
    /// background's motion from the events.
    #[arg(long, value_name = "auto|none|PATH", default_value = "auto")]
    pub imu: ImuChoice,
    /// IMU clock minus camera clock, µs (the samples are stamped on the IMU's clock).
    #[arg(
        long,
        value_name = "US",
        default_value_t = 0,
        allow_negative_numbers = true
    )]
    pub imu_time_offset_us: i64,
    /// The IMU's mounting: `flu` (x forward, y left, z up: a body frame whose forward is the
    /// optical axis), `identity` (the IMU's axes are the camera's: x right, y down, z forward),
    /// or nine numbers, the rotation's rows (camera from IMU). Default: what the file states
    /// (MCAP channel metadata `aeuav.camera_from_imu`), else `flu`.
    #[arg(long, value_name = "flu|identity|R00,..,R22")]
    pub camera_from_imu: Option<CameraFromImuArg>,
    /// Focal length, px. Default: a 12 mm lens on the EVK4's 4.86 µm pixels (≈2469 px); the
    /// principal point is the sensor's centre.
    #[arg(long, value_name = "PX")]
    pub focal_px: Option<f64>,
}

/// Arguments of `info`.
#[derive(Debug, Args)]
pub struct InfoArgs {
    /// The event file, or `-` for stdin (the format told by its first bytes, else
    /// `--in-format`).
    pub file: PathBuf,
    /// How to read the input.
    #[command(flatten)]
    pub input: InputArgs,
}

/// Arguments of `convert`.
#[derive(Debug, Args)]
pub struct ConvertArgs {
    /// The event file to read, or `-` for stdin (read as it arrives; the format told by its
    /// first bytes, else `--in-format`).
    pub input: PathBuf,
    /// The file to write; its extension picks the format unless --format is given. Written
    /// beside and renamed into place when complete: a failed or interrupted run leaves the
    /// previous file. The input itself is refused. `-` writes to stdout: EVT 3.0, or CSV with
    /// `--format csv` (MCAP, NPY and HDF5 need a file).
    pub output: PathBuf,
    /// Output format (evt3, mcap, csv, npy, hdf5).
    #[arg(long, value_name = "FORMAT", ignore_case = true, value_parser = named::<aeuav_io::Format>())]
    pub format: Option<aeuav_io::Format>,
    /// Sensor time per MCAP message, microseconds.
    #[arg(long, default_value_t = 1000, value_name = "US")]
    pub message_span_us: i64,
    /// HDF5 `/CD/events` compression: ecf (as Metavision writes), gzip or none.
    #[arg(long, default_value = "ecf", value_name = "CODEC")]
    pub hdf5_compression: Compression,
    /// How to read the input.
    #[command(flatten)]
    pub input_args: InputArgs,
}

/// Arguments of `demo`.
#[derive(Debug, Args)]
pub struct DemoArgs {
    /// Directory for the rendered files (created if missing).
    #[arg(short, long, default_value = "aeuav-demo")]
    pub output: PathBuf,
    /// Scene length, seconds.
    #[arg(long, default_value_t = 2.0)]
    pub duration: f64,
    /// Noise seed.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
}

#[cfg(test)]
mod tests {
    use clap::CommandFactory;

    #[test]
    fn cli_definition_is_consistent() {
        super::Cli::command().debug_assert();
    }
}
