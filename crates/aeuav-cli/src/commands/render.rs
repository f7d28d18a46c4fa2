//! `aeuav-cli render seq.raw --track track.csv [--gt gt.csv] --hz 60 -o out.gif|out.mp4|out.mcap|frames/`.

use std::path::Path;

use aeuav_eval::Truth as _;
use aeuav_io::{PacketSpan, Packetizer};
use anyhow::{Context, bail};
use fsft_core::{BoundingBox, Estimate, SensorGeometry, TrackStatus};

use crate::cli::RenderArgs;
use crate::render::{FoxgloveMcap, FrameRenderer, FrameSink, Overlay, scaled};

/// One row of a track CSV.
struct Row {
    t_micros: i64,
    bbox: BoundingBox,
    confidence: f32,
    status: String,
}

/// Reads a track CSV by its header (`t_us`, `cx`, `cy`, `w`, `h`; `confidence`, `status` when
/// present).
fn read_track(path: &Path) -> anyhow::Result<Vec<Row>> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    let mut lines = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty());
    let (_, header) = lines
        .next()
        .with_context(|| format!("{} is empty", path.display()))?;
    let names: Vec<&str> = header.split(',').map(str::trim).collect();
    let find = |n: &str| names.iter().position(|h| *h == n);
    let (Some(t), Some(cx), Some(cy), Some(w), Some(h)) =
        (find("t_us"), find("cx"), find("cy"), find("w"), find("h"))
    else {
        bail!(
            "{}: the header {header:?} lacks t_us,cx,cy,w,h",
            path.display()
        );
    };
    let (confidence, status) = (find("confidence"), find("status"));
    lines
        .map(|(i, line)| {
            let f: Vec<&str> = line.split(',').map(str::trim).collect();
            let num = |k: usize| -> anyhow::Result<f32> {
                f.get(k).and_then(|v| v.parse().ok()).with_context(|| {
                    format!(
                        "{}:{}: field {} is not a number",
                        path.display(),
                        i + 1,
                        k + 1
                    )
                })
            };
            Ok(Row {
                t_micros: f
                    .get(t)
                    .and_then(|v| v.parse().ok())
                    .with_context(|| format!("{}:{}: t_us", path.display(), i + 1))?,
                bbox: BoundingBox {
                    cx: num(cx)?,
                    cy: num(cy)?,
                    w: num(w)?,
                    h: num(h)?,
                },
                confidence: confidence.map(num).transpose()?.unwrap_or(f32::NAN),
                status: status
                    .and_then(|k| f.get(k))
                    .map_or_else(|| "tracking".to_owned(), |s| (*s).to_owned()),
            })
        })
        .collect()
}

/// The latest row at or before `t` (within `tolerance`).
fn row_at(rows: &[Row], t: i64, tolerance: i64) -> Option<&Row> {
    let i = rows.partition_point(|r| r.t_micros <= t + tolerance);
    rows[..i].last().filter(|r| t - r.t_micros <= tolerance)
}

/// Runs `render`.
pub fn run(args: &RenderArgs) -> anyhow::Result<()> {
    if !(args.hz.is_finite() && args.hz > 0.0) {
        bail!("--hz must be positive, not {}", args.hz);
    }
    let track = args.track.as_deref().map(read_track).transpose()?;
    let truth = args
        .gt
        .as_deref()
        .map(aeuav_eval::TruthTable::read_csv)
        .transpose()?;
    let options = super::open_options(&args.input)?;
    let mut source = aeuav_io::open(&args.file, &options)?;
    let sensor = source.info().geometry.unwrap_or(SensorGeometry::EVK4_HD);
    let mut packets = Packetizer::new(source.as_mut(), PacketSpan::rate(args.hz))?;
    let is_mcap = args
        .output
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("mcap"));
    let is_gif = args
        .output
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("gif"));
    let scale = args.scale.unwrap_or(if is_gif { 0.5 } else { 1.0 });
    if !(scale.is_finite() && scale > 0.0 && scale <= 4.0) {
        bail!("--scale must be in (0, 4], not {scale}");
    }
    let tolerance = (0.5e6 / args.hz) as i64;
    let truth_at = |t: i64| truth.as_ref().and_then(|g| g.at(t)).map(BoundingBox::from);
    let mut renderer = FrameRenderer::new(sensor, args.surface_ms.map(|ms| ms * 1e3))?;
    let mut mcap = if is_mcap {
        Some(FoxgloveMcap::create(&args.output, sensor, args.hz, scale)?)
    } else {
        None
    };
    let mut sink = None;
    let (mut first, mut frames) = (None, 0usize);
    while let Some(packet) = packets
        .next_packet()
        .with_context(|| format!("reading {}", args.file.display()))?
    {
        let end = packet.end_micros();
        let origin = *first.get_or_insert(packet.start_micros());
        let since = (end - origin) as f64 * 1e-6;
        if since < args.from {
            continue;
        }
        if args.to.is_some_and(|to| since > to) {
            break;
        }
        let row = track
            .as_deref()
            .and_then(|rows| row_at(rows, end, tolerance));
        if let Some(mcap) = &mut mcap {
            mcap.packet(&packet, row.map(Row::estimate).as_ref(), truth_at(end))?;
        } else {
            let overlay = Overlay {
                track: row.map(|r| (r.bbox, r.status.clone(), r.confidence)),
                truth: truth_at(end),
            };
            let frame = scaled(renderer.render(&packet, end, &overlay), scale);
            if sink.is_none() {
                sink = Some(FrameSink::create(
                    &args.output,
                    args.hz,
                    (frame.width(), frame.height()),
                )?);
            }
            if let Some(sink) = &mut sink {
                sink.push(&frame)?;
            }
        }
        frames += 1;
    }
    if let Some(mcap) = mcap {
        let [images, annotations, estimates] = mcap.finish()?;
        eprintln!(
            "{} packets → {}: {images} images, {annotations} annotation messages, {estimates} estimates, and the events",
            frames,
            args.output.display()
        );
    } else if let Some(sink) = sink {
        sink.finish()?;
        eprintln!(
            "{frames} frames at {} Hz → {}",
            args.hz,
            args.output.display()
        );
    } else {
        bail!("no packets in the chosen span of {}", args.file.display());
    }
    Ok(())
}

impl Row {
    /// The row as an estimate (velocity unknown).
    fn estimate(&self) -> Estimate {
        Estimate {
            timestamp_micros: self.t_micros,
            bbox: self.bbox,
            velocity_px_per_sec: fsft_core::Velocity::new(f32::NAN, f32::NAN),
            confidence: self.confidence,
            status: status_of(&self.status),
        }
    }
}

fn status_of(name: &str) -> TrackStatus {
    [
        TrackStatus::Tracking,
        TrackStatus::Coasting,
        TrackStatus::Lost,
        TrackStatus::Initializing,
    ]
    .into_iter()
    .find(|s| s.name() == name)
    .unwrap_or(TrackStatus::Tracking)
}
