//! `aeuav-cli render seq.raw --track track.csv [--gt gt.csv] --hz 60 -o out.gif|out.mp4|out.mcap|frames/`:
//! the track read by `aeuav_eval::results`, the drawing by `aeuav_viz::Video`.

use aeuav_eval::Truth as _;
use aeuav_io::{EventSource, PacketSpan, Packetizer};
use aeuav_viz::video::TruthAt;
use aeuav_viz::{FrameStyle, Progress, Video, VideoOptions, VizError};
use anyhow::bail;
use fsft_core::{BoundingBox, SensorGeometry};
use serde::Serialize;

use crate::cli::RenderArgs;

/// What `render --json` prints (docs/CLI.md).
#[derive(Debug, Serialize)]
struct RenderSummary {
    input: String,
    output: String,
    sensor: String,
    hz: f64,
    /// Packets drawn (one frame, or one MCAP image, each).
    frames: u64,
    /// Rows of `--track` (0 without one).
    track_rows: usize,
    /// Whether `--gt` was drawn.
    truth: bool,
    /// MCAP outputs only: the messages of each kind.
    mcap: Option<McapCounts>,
    wall_s: f64,
}

/// The messages of an MCAP `render`.
#[derive(Debug, Serialize)]
struct McapCounts {
    images: u64,
    annotations: u64,
    estimates: u64,
}

/// Runs `render`.
pub fn run(args: &RenderArgs) -> anyhow::Result<()> {
    let started = std::time::Instant::now();
    let track = match args.track.as_deref() {
        Some(path) => aeuav_eval::read_track(path)?,
        None => Vec::new(),
    };
    let truth = args
        .gt
        .as_deref()
        .map(aeuav_eval::TruthTable::read_csv)
        .transpose()?;
    let truth_at = |t: i64| truth.as_ref().and_then(|g| g.at(t)).map(BoundingBox::from);
    let inputs = [Some(&args.file), args.track.as_ref(), args.gt.as_ref()];
    aeuav_io::output::ensure_not_input(
        &inputs.into_iter().flatten().collect::<Vec<_>>(),
        &args.output,
    )?;
    let options = crate::resolve::open_options(&args.input);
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
    let bar = crate::shared::bytes_bar(source.info().total_bytes);
    let mut packets = Packetizer::new(source.as_mut(), PacketSpan::rate(args.hz))?;
    let drawn = draw(&mut video, &mut packets, &bar);
    bar.finish_and_clear();
    drawn?;
    let summary = video.finish()?;
    if summary.frames == 0 {
        bail!("no packets in the chosen span of {}", args.file.display())
    }
    let json = RenderSummary {
        input: args.file.display().to_string(),
        output: args.output.display().to_string(),
        sensor: sensor.to_string(),
        hz: args.hz,
        frames: summary.frames as u64,
        track_rows: track.len(),
        truth: truth.is_some(),
        mcap: summary.mcap.as_ref().map(|c| McapCounts {
            images: c.images,
            annotations: c.annotations,
            estimates: c.estimates,
        }),
        wall_s: started.elapsed().as_secs_f64(),
    };
    if crate::ui::print_json(&json)? {
        return Ok(());
    }
    match &json.mcap {
        Some(counts) => crate::note!(
            "{} packets → {}: {} images, {} annotation messages, {} estimates, and the events",
            json.frames,
            json.output,
            counts.images,
            counts.annotations,
            counts.estimates,
        ),
        None => crate::note!("{} frames at {} Hz → {}", json.frames, args.hz, json.output),
    }
    Ok(())
}

/// Draws every packet until the span asked for is over (`Video::push_all`, with the bytes read
/// on `bar`).
fn draw<S>(
    video: &mut Video<'_>,
    packets: &mut Packetizer<S>,
    bar: &indicatif::ProgressBar,
) -> anyhow::Result<()>
where
    S: std::ops::DerefMut,
    S::Target: EventSource,
{
    loop {
        bar.set_position(packets.source().bytes_read());
        let next = packets.next_packet().map_err(|source| VizError::Read {
            source: Box::new(source),
        })?;
        let Some(packet) = next else {
            return Ok(());
        };
        if video.push(&packet)? == Progress::Done {
            return Ok(());
        }
    }
}
