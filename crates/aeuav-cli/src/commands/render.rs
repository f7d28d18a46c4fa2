//! `aeuav-cli render seq.raw --track track.csv [--gt gt.csv] --hz 60 -o out.gif|out.mp4|out.mcap|frames/`:
//! the track read by `aeuav_eval::results`, the drawing by `aeuav_viz::Video`.

use aeuav_eval::Truth as _;
use aeuav_io::{PacketSpan, Packetizer};
use aeuav_viz::video::TruthAt;
use aeuav_viz::{FrameStyle, Video, VideoOptions, VideoSummary};
use anyhow::bail;
use fsft_core::{BoundingBox, SensorGeometry};

use crate::cli::RenderArgs;

/// Runs `render`.
pub fn run(args: &RenderArgs) -> anyhow::Result<()> {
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
    let mut packets = Packetizer::new(source.as_mut(), PacketSpan::rate(args.hz))?;
    video.push_all(&mut packets)?;
    match video.finish()? {
        VideoSummary {
            frames,
            mcap: Some(counts),
        } => crate::note!(
            "{frames} packets → {}: {} images, {} annotation messages, {} estimates, and the events",
            args.output.display(),
            counts.images,
            counts.annotations,
            counts.estimates,
        ),
        VideoSummary { frames: 0, .. } => {
            bail!("no packets in the chosen span of {}", args.file.display())
        }
        VideoSummary { frames, .. } => crate::note!(
            "{frames} frames at {} Hz → {}",
            args.hz,
            args.output.display()
        ),
    }
    Ok(())
}
