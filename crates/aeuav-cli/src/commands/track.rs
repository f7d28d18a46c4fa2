//! `aeuav-cli track FILE --init cx,cy,w,h`: packetize any event file and run FSFT on it.

use std::time::Instant;

use aeuav_eval::run::{Observer, Step, run_tracker};
use aeuav_io::{PacketSpan, Packetizer};
use anyhow::{Context, bail};
use fsft_core::{Acquirer, BoundingBox, PixelRegion, SensorGeometry, Tracker, TrackerConfig};

use crate::cli::TrackArgs;
use crate::imu_feed::ImuFeed;
use crate::resolve;
use crate::shared::{self, FilePackets};
use crate::values::InitBox;

/// Refuses `-o` when it names one of the inputs, before anything is written.
fn refuse_an_input_as_output(args: &TrackArgs) -> anyhow::Result<()> {
    if let Some(output) = &args.output {
        let inputs = [
            Some(&args.file),
            args.config.as_ref(),
            args.init_from.as_ref(),
        ];
        aeuav_io::output::ensure_not_input(
            &inputs.into_iter().flatten().collect::<Vec<_>>(),
            output,
        )?;
    }
    Ok(())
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
    let mut source = aeuav_io::open(&args.file, &options)?;
    let sensor = source.info().geometry.unwrap_or(SensorGeometry::EVK4_HD);
    sensor
        .validate_for_tracking()
        .with_context(|| format!("tracking {}", args.file.display()))?;
    let config = resolve::tracker_config(args.config.as_deref(), args.variant)?;
    let span = packet_span(args)?;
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
    let mut watch = Watch {
        foxglove: foxglove_output(args, sensor)?,
        corrections: Corrections::default(),
        packets_with_imu: 0,
        tracking_packets: 0,
        bar: &bar,
    };
    let outcome = run_tracker(
        &mut FilePackets {
            packets: &mut packets,
            path: &args.file,
        },
        &mut trackers,
        imu.as_mut()
            .map(|i| i as &mut dyn aeuav_eval::run::ImuInput<anyhow::Error>),
        &mut watch,
    )?;
    bar.finish_and_clear();
    let wall = outcome.wall.as_secs_f64();
    let [run] = <[_; 1]>::try_from(outcome.trackers).map_err(|_| anyhow::anyhow!("one tracker"))?;
    let (estimates, mut latencies_ns) = (run.estimates, run.latencies_ns);
    match (watch.foxglove, &args.output) {
        (Some(foxglove), Some(path)) => {
            let images = foxglove.finish()?.images;
            crate::note!(
                "{} (Foxglove): the events, {images} frames with their boxes, {} estimates",
                path.display(),
                estimates.len()
            );
        }
        (None, Some(path)) => aeuav_eval::write_track(path, &estimates, &latencies_ns)?,
        _ => {}
    }
    let busy_ns: u128 = latencies_ns.iter().map(|&ns| u128::from(ns)).sum();
    latencies_ns.sort_unstable();
    let percentile = |q: f64| percentile_us(&latencies_ns, q);
    let busy = busy_ns as f64 * 1e-9;
    crate::note!(
        "{} packets ({} tracking), {} events; tracker {:.0} packets/s, {:.2} Mev/s; latency p50 {:.1} µs, p99 {:.1} µs, max {:.1} µs; {:.2} s wall with decoding",
        estimates.len(),
        watch.tracking_packets,
        outcome.events,
        estimates.len() as f64 / busy.max(1e-9),
        outcome.events as f64 / busy.max(1e-9) * 1e-6,
        percentile(0.5),
        percentile(0.99),
        percentile(1.0),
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

/// What `track` does with each packet besides keeping its estimate: the Foxglove output, the
/// slow pathway's and the IMU's activity, the progress bar.
struct Watch<'a> {
    foxglove: Option<aeuav_viz::FoxgloveMcap>,
    corrections: Corrections,
    packets_with_imu: usize,
    tracking_packets: usize,
    bar: &'a indicatif::ProgressBar,
}

impl Observer<anyhow::Error> for Watch<'_> {
    fn packet(&mut self, step: &Step<'_, '_>) -> anyhow::Result<()> {
        let (tracker, estimate) = (&step.trackers[0], &step.estimates[0]);
        self.packets_with_imu += usize::from(tracker.diagnostics().ego_motion.from_imu);
        self.tracking_packets += usize::from(estimate.status == fsft_core::TrackStatus::Tracking);
        if let Some(foxglove) = &mut self.foxglove {
            foxglove.packet(step.packet, Some(estimate), None)?;
        }
        self.corrections.add(tracker.diagnostics().correction);
        Ok(())
    }

    fn progress(&mut self, bytes_read: u64) {
        self.bar.set_position(bytes_read);
    }
}

/// The Foxglove MCAP writer, when `-o` names an `.mcap`.
fn foxglove_output(
    args: &TrackArgs,
    sensor: SensorGeometry,
) -> anyhow::Result<Option<aeuav_viz::FoxgloveMcap>> {
    Ok(match &args.output {
        Some(path)
            if path
                .extension()
                .is_some_and(|e| e.eq_ignore_ascii_case("mcap")) =>
        {
            Some(aeuav_viz::FoxgloveMcap::create(
                path,
                sensor,
                MCAP_IMAGE_HZ,
                MCAP_IMAGE_SCALE,
            )?)
        }
        _ => None,
    })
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
    while let Some(chunk) = chunks
        .next_packet()
        .with_context(|| format!("reading {}", args.file.display()))?
    {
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
    if let Some(path) = &args.output {
        aeuav_eval::write_track(path, &estimates, &emitted_ns)?;
    }
    let stats = stream.stats();
    calls_ns.sort_unstable();
    let percentile = |q: f64| percentile_us(&calls_ns, q);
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
    while let Some(packet) = packets
        .next_packet()
        .with_context(|| format!("reading {}", args.file.display()))?
    {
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
