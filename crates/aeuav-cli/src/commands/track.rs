//! `aeuav-cli track FILE --init cx,cy,w,h`: packetize any event file and run FSFT on it.

use std::io::{BufWriter, Write as _};
use std::path::{Path, PathBuf};
use std::time::Instant;

use aeuav_eval::results::TrackCsvWriter;
use aeuav_eval::run::{Observer, Step, run_tracker};
use aeuav_io::output::{AtomicOutput, OutputFile};
use aeuav_io::{PacketSpan, Packetizer};
use anyhow::{Context, bail};
use fsft_core::{
    Acquirer, BoundingBox, Estimate, PixelRegion, SensorGeometry, Tracker, TrackerConfig,
};
use serde::Serialize;

use crate::cli::TrackArgs;
use crate::imu_feed::ImuFeed;
use crate::resolve;
use crate::shared::{self, FilePackets};
use crate::stdio::{STDIN_NAME, is_dash};
use crate::values::InitBox;

/// Refuses `-o` when it names one of the inputs, and `--json` when the rows go to stdout,
/// before anything is read or written.
fn refuse_an_input_as_output(args: &TrackArgs) -> anyhow::Result<()> {
    let Some(output) = args.output.as_ref().filter(|o| !is_dash(o)) else {
        if crate::ui::json() {
            bail!(
                "--json prints the summary on stdout, where the rows go without -o; give -o track.csv"
            );
        }
        return Ok(());
    };
    let inputs = [
        Some(&args.file).filter(|f| !is_dash(f)),
        args.config.as_ref(),
        args.init_from.as_ref(),
    ];
    aeuav_io::output::ensure_not_input(&inputs.into_iter().flatten().collect::<Vec<_>>(), output)?;
    Ok(())
}

/// Where the track goes.
enum TrackOutput {
    /// CSV rows written as each packet is tracked: to a file put in place at the end (also when
    /// a read error stops the run, with the rows before it), or to stdout.
    Rows(Box<RowSink>),
    /// `.json` (one array, written after the run).
    Json(PathBuf),
    /// `.mcap`: the Foxglove writer in the observer.
    Foxglove(PathBuf),
}

/// The CSV rows' destination.
enum RowSink {
    File {
        rows: TrackCsvWriter<BufWriter<OutputFile>>,
        output: AtomicOutput,
        path: PathBuf,
    },
    Stdout {
        rows: TrackCsvWriter<BufWriter<std::io::Stdout>>,
        /// Flush every row (a live stream's reader sees each as it is tracked).
        flush_each: bool,
    },
}

impl RowSink {
    fn open(args: &TrackArgs) -> anyhow::Result<Self> {
        match args.output.as_ref().filter(|o| !is_dash(o)) {
            None => Ok(Self::Stdout {
                rows: TrackCsvWriter::new(BufWriter::new(std::io::stdout()))?,
                flush_each: is_dash(&args.file),
            }),
            Some(path) => {
                let (output, file) = AtomicOutput::create(path)
                    .with_context(|| format!("creating {}", path.display()))?;
                let rows = TrackCsvWriter::new(BufWriter::with_capacity(1 << 20, file))
                    .with_context(|| format!("writing {}", path.display()))?;
                Ok(Self::File {
                    rows,
                    output,
                    path: path.clone(),
                })
            }
        }
    }

    fn row(&mut self, estimate: &Estimate, latency_ns: u64) -> anyhow::Result<()> {
        match self {
            Self::File { rows, path, .. } => rows
                .row(estimate, latency_ns)
                .with_context(|| format!("writing {}", path.display())),
            Self::Stdout { rows, flush_each } => {
                rows.row(estimate, latency_ns)?;
                if *flush_each {
                    rows.flush()?;
                }
                Ok(())
            }
        }
    }

    fn rows(&self) -> u64 {
        match self {
            Self::File { rows, .. } => rows.rows(),
            Self::Stdout { rows, .. } => rows.rows(),
        }
    }

    /// Flushes the rows and puts a file in place.
    fn finish(self) -> anyhow::Result<()> {
        match self {
            Self::File { rows, output, path } => {
                let mut out = rows
                    .into_inner()
                    .with_context(|| format!("writing {}", path.display()))?;
                out.flush()
                    .with_context(|| format!("writing {}", path.display()))?;
                drop(out);
                output.commit()?;
            }
            Self::Stdout { rows, .. } => {
                rows.into_inner()?.flush()?;
            }
        }
        Ok(())
    }

    fn name(&self) -> String {
        match self {
            Self::File { path, .. } => path.display().to_string(),
            Self::Stdout { .. } => "<stdout>".to_owned(),
        }
    }
}

impl TrackOutput {
    fn open(
        args: &TrackArgs,
        sensor: SensorGeometry,
    ) -> anyhow::Result<(Self, Option<aeuav_viz::FoxgloveMcap>)> {
        let extension = |path: &Path, ext: &str| {
            path.extension()
                .is_some_and(|e| e.eq_ignore_ascii_case(ext))
        };
        Ok(match args.output.as_ref().filter(|o| !is_dash(o)) {
            Some(path) if extension(path, "mcap") => (
                Self::Foxglove(path.clone()),
                Some(aeuav_viz::FoxgloveMcap::create(
                    path,
                    sensor,
                    MCAP_IMAGE_HZ,
                    MCAP_IMAGE_SCALE,
                )?),
            ),
            Some(path) if extension(path, "json") => (Self::Json(path.clone()), None),
            _ => (Self::Rows(Box::new(RowSink::open(args)?)), None),
        })
    }
}

/// What `track --json` prints (docs/CLI.md).
#[derive(Debug, Serialize)]
struct TrackSummary {
    input: String,
    output: String,
    sensor: String,
    variant: String,
    packets: usize,
    tracking_packets: usize,
    events: u64,
    packets_per_sec: f64,
    mega_events_per_sec: f64,
    latency_us: Percentiles,
    wall_s: f64,
    corrections: Option<CorrectionSummary>,
    imu_packets: Option<usize>,
}

/// What `track --stream-chunk-us --json` prints (docs/CLI.md).
#[derive(Debug, Serialize)]
struct StreamSummary {
    input: String,
    output: String,
    sensor: String,
    chunk_us: u32,
    push_calls: usize,
    packets: u64,
    estimates: usize,
    events: u64,
    overflow_dropped: u64,
    push_us: StreamPercentiles,
    wall_s: f64,
}

/// Percentiles of one `push` call, µs.
#[derive(Debug, Serialize)]
struct StreamPercentiles {
    p50: f64,
    p99: f64,
    p999: f64,
    max: f64,
}

/// Latency percentiles, µs.
#[derive(Debug, Serialize)]
struct Percentiles {
    p50: f64,
    p99: f64,
    max: f64,
}

/// The slow pathway's activity, in `track --json`.
#[derive(Debug, Serialize)]
struct CorrectionSummary {
    activations: usize,
    accepted: usize,
    density_mode: usize,
    mean_events: f64,
}

/// The packetizer over the opened file.
type Packets<'a> = Packetizer<&'a mut (dyn aeuav_io::EventSource + 'static)>;

/// Rate of the rendered frames in a `-o x.mcap` output, Hz.
const MCAP_IMAGE_HZ: f64 = 15.0;
/// Scale of those frames (half size keeps the file small).
const MCAP_IMAGE_SCALE: f32 = 0.5;

/// Runs `track`.
pub fn run(args: &TrackArgs) -> anyhow::Result<()> {
    refuse_an_input_as_output(args)?;
    let options = resolve::open_options(&args.input);
    let mut source = crate::stdio::open_events(&args.file, &options)?;
    let sensor = source.info().geometry.unwrap_or(SensorGeometry::EVK4_HD);
    sensor
        .validate_for_tracking()
        .with_context(|| format!("tracking {}", args.file.display()))?;
    let config = resolve::tracker_config(args.config.as_deref(), args.variant)?;
    let span = packet_span(args)?;
    crate::detail!(
        "reading {} as {} on the {sensor} sensor, packets {span:?}, variant {}, output {}",
        input_name(args).display(),
        source.info().format,
        args.variant.name(),
        args.output
            .as_ref()
            .filter(|o| !is_dash(o))
            .map_or_else(|| "<stdout>".to_owned(), |p| p.display().to_string())
    );
    let total_bytes = source.info().total_bytes;
    let bar = shared::progress_bar(total_bytes);
    let mut packets = Packetizer::new(source.as_mut(), span)?;
    let init = initial_box(args, &mut packets, sensor, &config)?;
    if args.stream_chunk_us.is_some() {
        return stream(args, &mut packets, sensor, config, init, &bar);
    }
    let tracker = Tracker::new(config, sensor, init)
        .with_context(|| format!("starting the tracker on the {sensor} sensor"))?;
    let mut trackers = [tracker];
    let mut imu = ImuFeed::open(&args.file, sensor, &args.imu)?;
    if let Some(imu) = &imu {
        trackers[0].set_imu_calibration(imu.calibration());
    }
    let (output, foxglove) = TrackOutput::open(args, sensor)?;
    let (output, rows) = match output {
        TrackOutput::Rows(rows) => (None, Some(*rows)),
        other => (Some(other), None),
    };
    let mut watch = Watch {
        foxglove,
        rows,
        corrections: Corrections::default(),
        packets_with_imu: 0,
        tracking_packets: 0,
        last_micros: None,
        bar: &bar,
    };
    let outcome = run_tracker(
        &mut FilePackets {
            packets: &mut packets,
            path: &input_name(args),
        },
        &mut trackers,
        imu.as_mut()
            .map(|i| i as &mut dyn aeuav_eval::run::ImuInput<anyhow::Error>),
        &mut watch,
    );
    bar.finish_and_clear();
    let outcome = match outcome {
        Ok(outcome) => outcome,
        Err(e) => return Err(keep_the_rows(e, &mut watch)),
    };
    let wall = outcome.wall.as_secs_f64();
    let [run] = <[_; 1]>::try_from(outcome.trackers).map_err(|_| anyhow::anyhow!("one tracker"))?;
    let (estimates, mut latencies_ns) = (run.estimates, run.latencies_ns);
    let output_name = finish_output(&mut watch, output, &estimates, &latencies_ns)?;
    let mut summary = summarize(
        args,
        sensor,
        output_name,
        &mut latencies_ns,
        outcome.events,
        &watch,
        imu.is_some(),
    );
    summary.wall_s = wall;
    if crate::ui::print_json(&summary)? {
        return Ok(());
    }
    crate::note!(
        "{} packets ({} tracking), {} events; tracker {:.0} packets/s, {:.2} Mev/s; latency p50 {:.1} µs, p99 {:.1} µs, max {:.1} µs; {:.2} s wall with decoding",
        summary.packets,
        summary.tracking_packets,
        summary.events,
        summary.packets_per_sec,
        summary.mega_events_per_sec,
        summary.latency_us.p50,
        summary.latency_us.p99,
        summary.latency_us.max,
        wall
    );
    if watch.corrections.activations > 0 {
        crate::note!("{}", watch.corrections);
    }
    if let Some(imu) = &imu {
        crate::note!("{}", imu.summary(watch.packets_with_imu, estimates.len()));
    }
    Ok(())
}

/// Completes the track's output: the rows flushed (the file put in place), the Foxglove MCAP
/// finished, or the JSON written; returns its name.
fn finish_output(
    watch: &mut Watch<'_>,
    output: Option<TrackOutput>,
    estimates: &[Estimate],
    latencies_ns: &[u64],
) -> anyhow::Result<String> {
    Ok(match (watch.rows.take(), watch.foxglove.take(), output) {
        (Some(rows), _, _) => {
            let name = rows.name();
            rows.finish()?;
            name
        }
        (None, Some(foxglove), Some(TrackOutput::Foxglove(path))) => {
            let images = foxglove.finish()?.images;
            crate::note!(
                "{} (Foxglove): the events, {images} frames with their boxes, {} estimates",
                path.display(),
                estimates.len()
            );
            path.display().to_string()
        }
        (None, None, Some(TrackOutput::Json(path))) => {
            aeuav_eval::write_track(&path, estimates, latencies_ns)?;
            path.display().to_string()
        }
        _ => bail!("internal: the track output and its writer disagree"),
    })
}

/// The run's summary (`wall_s` left 0 for the caller); sorts `latencies_ns`.
fn summarize(
    args: &TrackArgs,
    sensor: SensorGeometry,
    output: String,
    latencies_ns: &mut [u64],
    events: u64,
    watch: &Watch<'_>,
    with_imu: bool,
) -> TrackSummary {
    let packets = latencies_ns.len();
    let busy_ns: u128 = latencies_ns.iter().map(|&ns| u128::from(ns)).sum();
    latencies_ns.sort_unstable();
    let percentile = |q: f64| percentile_us(latencies_ns, q);
    let busy = busy_ns as f64 * 1e-9;
    let corrections = &watch.corrections;
    TrackSummary {
        input: input_name(args).display().to_string(),
        output,
        sensor: sensor.to_string(),
        variant: args.variant.name().to_owned(),
        packets,
        tracking_packets: watch.tracking_packets,
        events,
        packets_per_sec: packets as f64 / busy.max(1e-9),
        mega_events_per_sec: events as f64 / busy.max(1e-9) * 1e-6,
        latency_us: Percentiles {
            p50: percentile(0.5),
            p99: percentile(0.99),
            max: percentile(1.0),
        },
        wall_s: 0.0,
        corrections: (corrections.activations > 0).then(|| CorrectionSummary {
            activations: corrections.activations,
            accepted: corrections.accepted,
            density_mode: corrections.density,
            mean_events: corrections.events as f64 / corrections.activations as f64,
        }),
        imu_packets: with_imu.then_some(watch.packets_with_imu),
    }
}

/// The input's name in messages: the file, or `<stdin>`.
fn input_name(args: &TrackArgs) -> PathBuf {
    if is_dash(&args.file) {
        PathBuf::from(STDIN_NAME)
    } else {
        args.file.clone()
    }
}

/// A run stopped by `error`: the CSV rows tracked before it are kept (the file put in place),
/// and the error says how far the run got.
fn keep_the_rows(error: anyhow::Error, watch: &mut Watch<'_>) -> anyhow::Error {
    let Some(rows) = watch.rows.take() else {
        return error;
    };
    let (count, name) = (rows.rows(), rows.name());
    let at = watch
        .last_micros
        .map_or_else(String::new, |t| format!(" (the last at t = {t} µs)"));
    if count == 0 || rows.finish().is_err() {
        return error;
    }
    error.context(format!(
        "tracking stopped after {count} packets{at}; their rows are in {name}"
    ))
}

/// What `track` does with each packet besides keeping its estimate: the CSV rows, the Foxglove
/// output, the slow pathway's and the IMU's activity, the progress bar.
struct Watch<'a> {
    foxglove: Option<aeuav_viz::FoxgloveMcap>,
    rows: Option<RowSink>,
    corrections: Corrections,
    packets_with_imu: usize,
    tracking_packets: usize,
    last_micros: Option<i64>,
    bar: &'a indicatif::ProgressBar,
}

impl Observer<anyhow::Error> for Watch<'_> {
    fn packet(&mut self, step: &Step<'_, '_>) -> anyhow::Result<()> {
        let (tracker, estimate) = (&step.trackers[0], &step.estimates[0]);
        self.packets_with_imu += usize::from(tracker.diagnostics().ego_motion.from_imu);
        self.tracking_packets += usize::from(estimate.status == fsft_core::TrackStatus::Tracking);
        if let Some(rows) = &mut self.rows {
            rows.row(estimate, step.latencies_ns[0])?;
        }
        if let Some(foxglove) = &mut self.foxglove {
            foxglove.packet(step.packet, Some(estimate), None)?;
        }
        self.corrections.add(tracker.diagnostics().correction);
        self.last_micros = Some(estimate.timestamp_micros);
        Ok(())
    }

    fn progress(&mut self, bytes_read: u64) {
        self.bar.set_position(bytes_read);
    }
}

/// The `q` quantile of sorted nanoseconds, µs (0 when there is none).
fn percentile_us(sorted_ns: &[u64], q: f64) -> f64 {
    sorted_ns
        .get(((sorted_ns.len() as f64 - 1.0) * q).round() as usize)
        .map_or(0.0, |&v| v as f64 / 1000.0)
}

/// What the packetizer cuts: `--events-per-packet`, the streaming chunks, or `--hz` packets.
fn packet_span(args: &TrackArgs) -> anyhow::Result<PacketSpan> {
    Ok(match (args.events_per_packet, args.stream_chunk_us) {
        (Some(n), _) => PacketSpan::Count(n),
        (None, Some(0)) => bail!("--stream-chunk-us must be at least 1"),
        (None, Some(us)) => PacketSpan::rate(1e6 / f64::from(us)),
        (None, None) => PacketSpan::rate(args.hz),
    })
}

/// The initial box: given, from a keyframe file, or found (`--init auto`).
fn initial_box(
    args: &TrackArgs,
    packets: &mut Packets<'_>,
    sensor: SensorGeometry,
    config: &TrackerConfig,
) -> anyhow::Result<BoundingBox> {
    Ok(match (&args.init, &args.init_from) {
        (Some(InitBox::Auto), _) if args.stream_chunk_us.is_some() => {
            bail!("--stream-chunk-us needs a given initial box (--init cx,cy,w,h or --init-from)")
        }
        (Some(InitBox::Auto), _) => acquire(args, packets, sensor, config)?,
        (Some(InitBox::Given(b)), _) => *b,
        (None, Some(path)) => resolve::first_keyframe(path)?,
        (None, None) => bail!("give --init cx,cy,w,h, --init auto or --init-from keyframes.csv"),
    })
}

/// `--stream-chunk-us`: the file's events pushed into a `StreamingTracker` in chunks of that
/// many µs (the packetizer's windows), packets closing at `--hz`; prints the percentiles of one
/// `push` call.
fn stream(
    args: &TrackArgs,
    chunks: &mut Packets<'_>,
    sensor: SensorGeometry,
    config: TrackerConfig,
    init: BoundingBox,
    bar: &indicatif::ProgressBar,
) -> anyhow::Result<()> {
    if let Some(path) = args.output.as_ref().filter(|p| {
        p.extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("mcap"))
    }) {
        bail!(
            "{}: --stream-chunk-us writes .csv or .json (the Foxglove MCAP is for packet runs)",
            path.display()
        );
    }
    let stream_config = fsft_core::StreamConfig {
        packet_hz: args.hz,
        ..fsft_core::StreamConfig::default()
    };
    let mut stream = fsft_core::StreamingTracker::new(config, stream_config, sensor, init)
        .with_context(|| format!("starting the streaming tracker on the {sensor} sensor"))?;
    let mut imu = ImuFeed::open(&args.file, sensor, &args.imu)?;
    if let Some(imu) = &imu {
        stream.set_imu_calibration(imu.calibration());
    }
    let (mut estimates, mut emitted_ns) = (Vec::new(), Vec::new());
    let mut calls_ns: Vec<u64> = Vec::new();
    let started = Instant::now();
    // aeuav-io's error names the file (or `<stdin>`) once.
    while let Some(chunk) = chunks.next_packet()? {
        if let (Some(imu), Some(&last)) = (&mut imu, chunk.timestamp_micros().last()) {
            imu.feed_until(last, |s| stream.push_imu(s))?;
        }
        let t0 = Instant::now();
        stream.push(&chunk, |e| estimates.push(e.estimate));
        let ns = t0.elapsed().as_nanos() as u64;
        calls_ns.push(ns);
        emitted_ns.resize(estimates.len(), ns);
        if calls_ns.len().is_multiple_of(4096) {
            bar.set_position(chunks.source().bytes_read());
        }
    }
    // The file's end closes the open packet, as the batch run's last packet.
    if let Some((_, end)) = stream.window() {
        let t0 = Instant::now();
        stream.poll(end, |e| estimates.push(e.estimate));
        emitted_ns.resize(estimates.len(), t0.elapsed().as_nanos() as u64);
    }
    bar.finish_and_clear();
    let wall = started.elapsed().as_secs_f64();
    if let Some(path) = args.output.as_ref().filter(|o| !is_dash(o)) {
        aeuav_eval::write_track(path, &estimates, &emitted_ns)?;
    } else {
        let mut out = std::io::stdout().lock();
        aeuav_eval::results::write_track_csv(&mut out, &estimates, &emitted_ns)?;
        out.flush()?;
    }
    let stats = stream.stats();
    calls_ns.sort_unstable();
    let percentile = |q: f64| percentile_us(&calls_ns, q);
    let summary = StreamSummary {
        input: input_name(args).display().to_string(),
        output: args
            .output
            .as_ref()
            .filter(|o| !is_dash(o))
            .map_or_else(|| "<stdout>".to_owned(), |p| p.display().to_string()),
        sensor: sensor.to_string(),
        chunk_us: args.stream_chunk_us.unwrap_or_default(),
        push_calls: calls_ns.len(),
        packets: stats.packets,
        estimates: estimates.len(),
        events: stats.accepted,
        overflow_dropped: stats.overflow_dropped,
        push_us: StreamPercentiles {
            p50: percentile(0.5),
            p99: percentile(0.99),
            p999: percentile(0.999),
            max: percentile(1.0),
        },
        wall_s: wall,
    };
    if crate::ui::print_json(&summary)? {
        return Ok(());
    }
    crate::note!(
        "{} push calls of {} µs, {} packets, {} estimates ({} corrections), {} events ({} dropped on overflow); push p50 {:.1} µs, p99 {:.1} µs, p99.9 {:.1} µs, max {:.1} µs; {:.2} s wall with decoding",
        calls_ns.len(),
        args.stream_chunk_us.unwrap_or_default(),
        stats.packets,
        estimates.len(),
        estimates.len() as u64 - stats.packets.min(estimates.len() as u64),
        stats.accepted,
        stats.overflow_dropped,
        percentile(0.5),
        percentile(0.99),
        percentile(0.999),
        percentile(1.0),
        wall
    );
    Ok(())
}

/// The slow pathway's activity over a run.
#[derive(Debug, Default)]
struct Corrections {
    activations: usize,
    accepted: usize,
    density: usize,
    events: usize,
}

impl Corrections {
    fn add(&mut self, c: Option<fsft_core::CorrectionDiagnostics>) {
        let Some(c) = c else { return };
        self.activations += 1;
        self.accepted += usize::from(c.accepted);
        self.density += usize::from(c.mode == fsft_core::DetectionMode::Density);
        self.events += c.stats.events;
    }
}

impl std::fmt::Display for Corrections {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "correction: {} activations, {} accepted ({:.0}%), {} in density mode, {:.0} events per activation",
            self.activations,
            self.accepted,
            100.0 * self.accepted as f64 / self.activations as f64,
            self.density,
            self.events as f64 / self.activations as f64
        )
    }
}

/// `--init auto`: reads packets until the detector finds a target, within `--acquire-within`.
fn acquire(
    args: &TrackArgs,
    packets: &mut Packets<'_>,
    sensor: SensorGeometry,
    config: &TrackerConfig,
) -> anyhow::Result<BoundingBox> {
    let (min_side, max_side) = (args.target_px.value.min, args.target_px.value.max);
    let region = match args.search_region {
        None => None,
        Some(b) => {
            let b = b.0;
            b.validate_in(sensor).context("--search-region")?;
            Some(PixelRegion::around(b.cx, b.cy, 0.5 * b.w.max(b.h), sensor))
        }
    };
    let mut acquirer = Acquirer::new(sensor, region, min_side, max_side, config.slow_path);
    let mut start = None;
    while let Some(packet) = packets.next_packet()? {
        let t0 = *start.get_or_insert(packet.start_micros());
        if let Some(found) = acquirer.acquire(&packet) {
            let b = found.bbox;
            crate::note!(
                "acquired a target at {:.3} s: box {:.1},{:.1},{:.1},{:.1}",
                packet.end_micros() as f64 * 1e-6,
                b.cx,
                b.cy,
                b.w,
                b.h
            );
            return Ok(b);
        }
        if (packet.end_micros() - t0) as f64 * 1e-6 > args.acquire_within {
            break;
        }
    }
    bail!(
        "--init auto: no target of {} px found in the first {} s of {} (give --init cx,cy,w,h, or widen --target-px / --acquire-within)",
        args.target_px,
        args.acquire_within,
        args.file.display()
    )
}
