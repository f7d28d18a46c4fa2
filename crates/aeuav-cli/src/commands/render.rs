//! `aeuav-cli render seq.raw --track track.csv [--gt gt.csv] --hz 60 -o out.gif|out.mp4|out.mcap|frames/`:
//! the track CSV read here, the drawing by `aeuav_viz::Video`.

use std::path::Path;

use aeuav_eval::Truth as _;
use aeuav_io::{PacketSpan, Packetizer};
use aeuav_viz::video::TruthAt;
use aeuav_viz::{FrameStyle, Video, VideoOptions, VideoSummary};
use anyhow::{Context, bail};
use fsft_core::{BoundingBox, Estimate, SensorGeometry, TrackStatus};

use crate::cli::RenderArgs;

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

/// Runs `render`.
pub fn run(args: &RenderArgs) -> anyhow::Result<()> {
    let track = match args.track.as_deref() {
        Some(path) => read_track(path)?
            .iter()
            .map(|row| row.estimate(path))
            .collect::<anyhow::Result<Vec<_>>>()?,
        None => Vec::new(),
    };
    let truth = args
        .gt
        .as_deref()
        .map(aeuav_eval::TruthTable::read_csv)
        .transpose()?;
    let truth_at = |t: i64| truth.as_ref().and_then(|g| g.at(t)).map(BoundingBox::from);
    let options = super::open_options(&args.input)?;
    let mut source = aeuav_io::open(&args.file, &options)?;
    let sensor = source.info().geometry.unwrap_or(SensorGeometry::EVK4_HD);
    let video_options = VideoOptions {
        hz: args.hz,
        style: args
            .surface_ms
            .map_or(FrameStyle::Events, |ms| FrameStyle::TimeSurface {
                tau_micros: ms * 1e3,
            }),
        scale: args.scale,
        from_secs: args.from,
        to_secs: args.to,
    };
    let mut video = Video::create(
        &args.output,
        sensor,
        &video_options,
        &track,
        Some(&truth_at as TruthAt<'_>),
    )?;
    let mut packets = Packetizer::new(source.as_mut(), PacketSpan::rate(args.hz))?;
    video.push_all(&mut packets)?;
    match video.finish()? {
        VideoSummary {
            frames,
            mcap: Some(counts),
        } => eprintln!(
            "{frames} packets → {}: {} images, {} annotation messages, {} estimates, and the events",
            args.output.display(),
            counts.images,
            counts.annotations,
            counts.estimates,
        ),
        VideoSummary { frames: 0, .. } => {
            bail!("no packets in the chosen span of {}", args.file.display())
        }
        VideoSummary { frames, .. } => eprintln!(
            "{frames} frames at {} Hz → {}",
            args.hz,
            args.output.display()
        ),
    }
    Ok(())
}

impl Row {
    /// The row as an estimate (velocity unknown); an unknown status is an error.
    fn estimate(&self, path: &Path) -> anyhow::Result<Estimate> {
        Ok(Estimate {
            timestamp_micros: self.t_micros,
            bbox: self.bbox,
            velocity_px_per_sec: fsft_core::Velocity::new(f32::NAN, f32::NAN),
            confidence: self.confidence,
            status: status_of(&self.status).with_context(|| {
                format!(
                    "{}: unknown status {:?} at t_us {} (expected initializing, tracking, coasting or lost)",
                    path.display(),
                    self.status,
                    self.t_micros
                )
            })?,
        })
    }
}

fn status_of(name: &str) -> Option<TrackStatus> {
    [
        TrackStatus::Tracking,
        TrackStatus::Coasting,
        TrackStatus::Lost,
        TrackStatus::Initializing,
    ]
    .into_iter()
    .find(|s| s.name() == name)
}
