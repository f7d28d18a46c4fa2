//! `aeuav-cli track FILE --init cx,cy,w,h`: packetize any event file and run FSFT on it.

use std::path::Path;
use std::time::Instant;

use aeuav_io::{PacketSpan, Packetizer};
use anyhow::{Context, bail};
use fsft_core::Acquirer;
use fsft_core::PixelRegion;
use fsft_core::{BoundingBox, Estimate, SensorGeometry, Tracker, TrackerConfig, Variant};

use crate::cli::TrackArgs;
use crate::imu_feed::ImuFeed;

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
type FilePackets<'a> = Packetizer<&'a mut (dyn aeuav_io::EventSource + 'static)>;

/// Rate of the rendered frames in a `-o x.mcap` output, Hz.
const MCAP_IMAGE_HZ: f64 = 15.0;
/// Scale of those frames (half size keeps the file small).
const MCAP_IMAGE_SCALE: f32 = 0.5;

/// Runs `track`.
pub fn run(args: &TrackArgs) -> anyhow::Result<()> {
    refuse_an_input_as_output(args)?;
    let options = super::open_options(&args.input)?;
    let mut source = aeuav_io::open(&args.file, &options)?;
    let sensor = source.info().geometry.unwrap_or(SensorGeometry::EVK4_HD);
    sensor
        .validate_for_tracking()
        .with_context(|| format!("tracking {}", args.file.display()))?;
    let config = load_config(args)?;
    let span = packet_span(args)?;
    let total_bytes = source.info().total_bytes;
    let bar = super::progress_bar(total_bytes);
    let mut packets = Packetizer::new(source.as_mut(), span)?;
    let init = initial_box(args, &mut packets, sensor, &config)?;
    if args.stream_chunk_us.is_some() {
        return stream(args, &mut packets, sensor, config, init, &bar);
    }
    let mut tracker = Tracker::new(config, sensor, init)
        .with_context(|| format!("starting the tracker on the {sensor} sensor"))?;
    let mut imu = ImuFeed::open(&args.file, sensor, &args.imu)?;
    if let Some(imu) = &imu {
        tracker.set_imu_calibration(imu.calibration());
    }
    let mut packets_with_imu = 0;
    let mut estimates: Vec<Estimate> = Vec::new();
    let mut latencies_ns: Vec<u64> = Vec::new();
    let (mut events, mut busy_ns) = (0u64, 0u128);
    let mut corrections = Corrections::default();
    let mut foxglove = foxglove_output(args, sensor)?;
    let started = Instant::now();
    while let Some(packet) = packets
        .next_packet()
        .with_context(|| format!("reading {}", args.file.display()))?
    {
        if let Some(imu) = &mut imu {
            imu.feed_until(packet.end_micros(), |s| tracker.push_imu(s))?;
        }
        let t0 = Instant::now();
        let estimate = tracker.process(&packet);
        let dt = t0.elapsed().as_nanos();
        packets_with_imu += usize::from(tracker.diagnostics().ego_motion.from_imu);
        busy_ns += dt;
        latencies_ns.push(dt as u64);
        events += packet.len() as u64;
        if let Some(foxglove) = &mut foxglove {
            foxglove.packet(&packet, Some(&estimate), None)?;
        }
        estimates.push(estimate);
        corrections.add(tracker.diagnostics().correction);
        if estimates.len().is_multiple_of(256) {
            bar.set_position(packets.source().bytes_read());
        }
    }
    bar.finish_and_clear();
    let wall = started.elapsed().as_secs_f64();
    match (foxglove, &args.output) {
        (Some(foxglove), Some(path)) => {
            let images = foxglove.finish()?.images;
            crate::note!(
                "{} (Foxglove): the events, {images} frames with their boxes, {} estimates",
                path.display(),
                estimates.len()
            );
        }
        (None, Some(path)) => write_track(path, &estimates, &latencies_ns)?,
        _ => {}
    }
    latencies_ns.sort_unstable();
    let percentile = |q: f64| percentile_us(&latencies_ns, q);
    let busy = busy_ns as f64 * 1e-9;
    let tracking_packets = estimates
        .iter()
        .filter(|e| e.status == fsft_core::TrackStatus::Tracking)
        .count();
    crate::note!(
        "{} packets ({tracking_packets} tracking), {events} events; tracker {:.0} packets/s, {:.2} Mev/s; latency p50 {:.1} µs, p99 {:.1} µs, max {:.1} µs; {:.2} s wall with decoding",
        estimates.len(),
        estimates.len() as f64 / busy.max(1e-9),
        events as f64 / busy.max(1e-9) * 1e-6,
        percentile(0.5),
        percentile(0.99),
        percentile(1.0),
        wall
    );
    if corrections.activations > 0 {
        crate::note!("{corrections}");
    }
    if let Some(imu) = &imu {
        crate::note!("{}", imu.summary(packets_with_imu, estimates.len()));
    }
    Ok(())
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
    packets: &mut FilePackets<'_>,
    sensor: SensorGeometry,
    config: &TrackerConfig,
) -> anyhow::Result<BoundingBox> {
    Ok(match (&args.init, &args.init_from) {
        (Some(text), _) if text.trim() == "auto" && args.stream_chunk_us.is_some() => {
            bail!("--stream-chunk-us needs a given initial box (--init cx,cy,w,h or --init-from)")
        }
        (Some(text), _) if text.trim() == "auto" => acquire(args, packets, sensor, config)?,
        (Some(text), _) => parse_box(text)?,
        (None, Some(path)) => first_keyframe(path)?,
        (None, None) => bail!("give --init cx,cy,w,h, --init auto or --init-from keyframes.csv"),
    })
}

/// `--stream-chunk-us`: the file's events pushed into a `StreamingTracker` in chunks of that
/// many µs (the packetizer's windows), packets closing at `--hz`; prints the percentiles of one
/// `push` call.
fn stream(
    args: &TrackArgs,
    chunks: &mut FilePackets<'_>,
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
        write_track(path, &estimates, &emitted_ns)?;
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
    packets: &mut FilePackets<'_>,
    sensor: SensorGeometry,
    config: &TrackerConfig,
) -> anyhow::Result<BoundingBox> {
    let (min_side, max_side) = parse_pair(&args.target_px)
        .with_context(|| format!("--target-px {:?}: expected MIN,MAX pixels", args.target_px))?;
    if !(min_side > 0.0 && max_side >= min_side) {
        bail!("--target-px {:?}: need 0 < MIN <= MAX", args.target_px);
    }
    let region = match &args.search_region {
        None => None,
        Some(text) => {
            let b = parse_box(text).context("--search-region")?;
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

/// Parses `a,b`.
fn parse_pair(text: &str) -> anyhow::Result<(f32, f32)> {
    let values: Vec<f32> = text
        .split(',')
        .map(|v| v.trim().parse::<f32>())
        .collect::<Result<_, _>>()?;
    let [a, b] = values[..] else {
        bail!("expected two numbers, got {}", values.len())
    };
    Ok((a, b))
}

/// Parses `cx,cy,w,h`.
fn parse_box(text: &str) -> anyhow::Result<BoundingBox> {
    let values: Vec<f32> = text
        .split(',')
        .map(|v| v.trim().parse::<f32>())
        .collect::<Result<_, _>>()
        .with_context(|| format!("--init {text:?}: expected four numbers cx,cy,w,h"))?;
    let [cx, cy, w, h] = values[..] else {
        bail!(
            "--init {text:?}: expected four numbers cx,cy,w,h, got {}",
            values.len()
        )
    };
    Ok(BoundingBox { cx, cy, w, h })
}

/// The first row of a `t_us,cx,cy,w,h` CSV.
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

fn load_config(args: &TrackArgs) -> anyhow::Result<TrackerConfig> {
    let variant = Variant::ALL
        .into_iter()
        .find(|v| v.name() == args.variant)
        .with_context(|| {
            let names: Vec<_> = Variant::ALL.iter().map(|v| v.name()).collect();
            format!(
                "--variant {:?} is not one of {}",
                args.variant,
                names.join(", ")
            )
        })?;
    let config = read_config(args.config.as_deref())?.with_variant(variant);
    config
        .validate()
        .with_context(|| "the tracker configuration")?;
    Ok(config)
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

/// Writes one row per packet: `.json` (the estimates), or CSV
/// `t_us,cx,cy,w,h,confidence,status,latency_us` (the tracker's time for the packet).
pub fn write_track(
    path: &Path,
    estimates: &[Estimate],
    latencies_ns: &[u64],
) -> anyhow::Result<()> {
    aeuav_io::output::write_with(path, |out| {
        write_track_rows(out, path, estimates, latencies_ns)
    })
    .with_context(|| format!("writing {}", path.display()))
}

fn write_track_rows(
    out: &mut impl std::io::Write,
    path: &Path,
    estimates: &[Estimate],
    latencies_ns: &[u64],
) -> anyhow::Result<()> {
    if path.extension().is_some_and(|e| e == "json") {
        serde_json::to_writer_pretty(&mut *out, estimates)?;
    } else {
        writeln!(out, "t_us,cx,cy,w,h,confidence,status,latency_us")?;
        for (e, ns) in estimates.iter().zip(latencies_ns) {
            let b = e.bbox;
            writeln!(
                out,
                "{},{:.3},{:.3},{:.3},{:.3},{:.4},{},{:.1}",
                e.timestamp_micros,
                b.cx,
                b.cy,
                b.w,
                b.h,
                e.confidence,
                e.status.name(),
                *ns as f64 * 1e-3
            )?;
        }
    }
    Ok(())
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
