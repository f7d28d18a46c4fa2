//! A recording drawn with its track: one frame per packet of `1/hz` s, the track's box of that
//! moment in its status colour, the truth's in green, into a GIF, PNG frames, an MP4 or a
//! Foxglove MCAP ([`OutputKind`]).
//!
//! The caller cuts the packets (`aeuav_io::Packetizer` at `hz`, handed to [`Video::push_all`],
//! or `EventPacket::packets_at_rate` over arrays in time order: the same windows) and pushes
//! them in time order.
//! A frame ending at `t` (µs) shows the latest estimate at or before `t + ½/hz` and no older than
//! `t − ½/hz`, and the truth at `t`. `from_secs`/`to_secs` are measured from the first packet's
//! start to each packet's end.

use std::ops::DerefMut;
use std::path::{Path, PathBuf};

use aeuav_io::{EventSource, Packetizer};
use fsft_core::{BoundingBox, Estimate, EventPacket, SensorGeometry};

use crate::error::{Result, VizError};
use crate::foxglove::{FoxgloveMcap, McapCounts};
use crate::frame::{FrameRenderer, FrameStyle, Overlay, TrackedBox, scaled};
use crate::sink::{FrameSink, OutputKind};

/// Largest frame scale.
pub const MAX_SCALE: f32 = 4.0;

/// How a recording is drawn.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VideoOptions {
    /// Frames per second of sensor time: each frame shows `1/hz` s of events. Default 60.
    pub hz: f64,
    /// Events or a time surface. Default events.
    pub style: FrameStyle,
    /// Scale of the written frames, `(0, 4]`; `None` takes the output's default
    /// ([`OutputKind::default_scale`]: 0.5 for GIF, 1 otherwise).
    pub scale: Option<f32>,
    /// Skip the frames that end earlier than this after the first packet's start, s. Default 0.
    pub from_secs: f64,
    /// Stop at the first frame that ends later than this after the first packet's start, s.
    pub to_secs: Option<f64>,
}

impl Default for VideoOptions {
    fn default() -> Self {
        Self {
            hz: 60.0,
            style: FrameStyle::Events,
            scale: None,
            from_secs: 0.0,
            to_secs: None,
        }
    }
}

/// Whether [`Video::push`] wants more packets.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Progress {
    /// Push the next packet.
    More,
    /// The span asked for is over: finish.
    Done,
}

/// What [`Video::finish`] wrote.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct VideoSummary {
    /// Packets drawn (GIF, PNG, MP4: frames; MCAP: packets written).
    pub frames: usize,
    /// The MCAP's messages per channel, for an MCAP.
    pub mcap: Option<McapCounts>,
}

#[allow(clippy::large_enum_variant)] // one per video, built once and never moved in a loop
enum Output {
    Frames {
        renderer: FrameRenderer,
        sink: Option<FrameSink>,
    },
    Mcap(FoxgloveMcap),
}

/// The truth's box at a time (µs), if it has one then (`Sync`, so a [`Video`] can be sent to
/// another thread).
pub type TruthAt<'a> = &'a (dyn Fn(i64) -> Option<BoundingBox> + Sync);

/// Draws a recording packet by packet (see the [module docs](self)).
///
/// # Examples
/// ```
/// use aeuav_viz::video::{Video, VideoOptions};
/// use fsft_core::{BoundingBox, EventBuffer, SensorGeometry};
///
/// let dir = tempfile::tempdir()?;
/// let sensor = SensorGeometry::new(320, 240)?;
/// let events = EventBuffer::default();
/// let options = VideoOptions { hz: 30.0, ..VideoOptions::default() };
/// let gif = dir.path().join("x.gif");
/// let mut video = Video::create(&gif, sensor, &options, &[], None)?;
/// for packet in events.packets_at_rate(30.0, 0, 100_000) {
///     video.push(&packet)?;
/// }
/// assert_eq!(video.finish()?.frames, 3);
/// assert!(gif.exists());
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub struct Video<'a> {
    path: PathBuf,
    options: VideoOptions,
    scale: f32,
    tolerance_micros: i64,
    track: &'a [Estimate],
    truth: Option<TruthAt<'a>>,
    output: Output,
    origin_micros: Option<i64>,
    frames: usize,
}

fn check(name: &'static str, value: f64, ok: bool, expected: &'static str) -> Result<()> {
    if ok {
        Ok(())
    } else {
        Err(VizError::BadOption {
            name,
            value,
            expected,
        })
    }
}

impl<'a> Video<'a> {
    /// Starts drawing a recording of `sensor` into `path`, with `track` (estimates in time
    /// order; `velocity` is only written to an MCAP) and `truth`. A GIF, MP4 or PNG directory is
    /// created with the first frame; an MCAP at once.
    ///
    /// # Errors
    /// An option out of range (`hz` not positive, `scale` outside `(0, 4]`, a time surface's τ
    /// not positive); an MCAP that cannot be created.
    pub fn create(
        path: &Path,
        sensor: SensorGeometry,
        options: &VideoOptions,
        track: &'a [Estimate],
        truth: Option<TruthAt<'a>>,
    ) -> Result<Self> {
        let hz = options.hz;
        check("hz", hz, hz.is_finite() && hz > 0.0, "positive")?;
        let kind = OutputKind::of(path);
        let scale = options.scale.unwrap_or(kind.default_scale());
        check(
            "scale",
            f64::from(scale),
            scale.is_finite() && scale > 0.0 && scale <= MAX_SCALE,
            "in (0, 4]",
        )?;
        if let FrameStyle::TimeSurface { tau_micros } = options.style {
            check(
                "the time surface's decay (µs)",
                tau_micros,
                tau_micros.is_finite() && tau_micros > 0.0,
                "positive",
            )?;
        }
        let output = match kind {
            OutputKind::Mcap => Output::Mcap(FoxgloveMcap::create(path, sensor, hz, scale)?),
            _ => Output::Frames {
                renderer: FrameRenderer::new(sensor, options.style)?,
                sink: None,
            },
        };
        Ok(Self {
            path: path.to_path_buf(),
            options: *options,
            scale,
            tolerance_micros: (0.5e6 / hz) as i64,
            track,
            truth,
            output,
            origin_micros: None,
            frames: 0,
        })
    }

    /// The track's estimate for a frame ending at `t_micros`: the latest at or before
    /// `t + tolerance`, if it is no older than `t − tolerance`.
    fn estimate_at(&self, t_micros: i64) -> Option<&Estimate> {
        let tolerance = self.tolerance_micros;
        let i = self
            .track
            .partition_point(|e| e.timestamp_micros <= t_micros + tolerance);
        self.track[..i]
            .last()
            .filter(|e| t_micros - e.timestamp_micros <= tolerance)
    }

    /// Draws `packet` (the next, in time order), unless it ends before `from_secs`.
    ///
    /// # Errors
    /// Writing fails.
    pub fn push(&mut self, packet: &EventPacket<'_>) -> Result<Progress> {
        let end = packet.end_micros();
        let origin = *self.origin_micros.get_or_insert(packet.start_micros());
        let since = (end - origin) as f64 * 1e-6;
        if since < self.options.from_secs {
            return Ok(Progress::More);
        }
        if self.options.to_secs.is_some_and(|to| since > to) {
            return Ok(Progress::Done);
        }
        let estimate = self.estimate_at(end).copied();
        let truth = self.truth.and_then(|at| at(end));
        match &mut self.output {
            Output::Mcap(mcap) => mcap.packet(packet, estimate.as_ref(), truth)?,
            Output::Frames { renderer, sink } => {
                let overlay = Overlay {
                    track: estimate.as_ref().map(TrackedBox::from),
                    truth,
                };
                let frame = scaled(renderer.render(packet, end, &overlay), self.scale);
                let sink = match sink {
                    Some(sink) => sink,
                    None => sink.insert(FrameSink::create(
                        &self.path,
                        self.options.hz,
                        frame.dimensions(),
                    )?),
                };
                sink.push(&frame)?;
            }
        }
        self.frames += 1;
        Ok(Progress::More)
    }

    /// Pushes every packet of `packets` (cut at the options' `hz`:
    /// `PacketSpan::rate(hz)`, as `aeuav-cli render` cuts them) until the span asked for is over.
    ///
    /// # Errors
    /// [`VizError::Read`] when the source fails; writing fails.
    pub fn push_all<S>(&mut self, packets: &mut Packetizer<S>) -> Result<()>
    where
        S: DerefMut,
        S::Target: EventSource,
    {
        while let Some(packet) = packets.next_packet().map_err(|source| VizError::Read {
            source: Box::new(source),
        })? {
            if self.push(&packet)? == Progress::Done {
                break;
            }
        }
        Ok(())
    }

    /// Finishes the output.
    ///
    /// # Errors
    /// Writing fails.
    pub fn finish(self) -> Result<VideoSummary> {
        let mcap = match self.output {
            Output::Mcap(mcap) => Some(mcap.finish()?),
            Output::Frames { sink, .. } => {
                if let Some(sink) = sink {
                    sink.finish()?;
                }
                None
            }
        };
        Ok(VideoSummary {
            frames: self.frames,
            mcap,
        })
    }
}

#[cfg(test)]
mod tests {
    use fsft_core::{EventBuffer, TrackStatus};

    use super::*;

    fn estimate(t: i64, cx: f32) -> Estimate {
        Estimate {
            timestamp_micros: t,
            bbox: BoundingBox {
                cx,
                cy: 50.0,
                w: 10.0,
                h: 10.0,
            },
            velocity_px_per_sec: fsft_core::Velocity::new(0.0, 0.0),
            confidence: 0.5,
            status: TrackStatus::Coasting,
        }
    }

    #[test]
    fn a_frame_shows_the_latest_estimate_within_half_a_period() {
        let track = [estimate(10_000, 20.0), estimate(30_000, 40.0)];
        let sensor = SensorGeometry::new(100, 80).expect("sensor");
        let options = VideoOptions {
            hz: 50.0,
            ..VideoOptions::default()
        };
        let dir = tempfile::tempdir().expect("dir");
        let video =
            Video::create(&dir.path().join("f"), sensor, &options, &track, None).expect("video");
        // Tolerance 10 ms: a frame ending at 20 ms may show the estimate of 30 ms.
        assert_eq!(video.estimate_at(20_000).map(|e| e.bbox.cx), Some(40.0));
        assert_eq!(video.estimate_at(15_000).map(|e| e.bbox.cx), Some(20.0));
        assert_eq!(video.estimate_at(-1), None, "before the track");
        assert_eq!(video.estimate_at(40_001), None, "older than the tolerance");
    }

    #[test]
    fn the_span_skips_early_frames_and_ends_after_the_last() {
        let sensor = SensorGeometry::new(100, 80).expect("sensor");
        let options = VideoOptions {
            hz: 10.0,
            from_secs: 0.15,
            to_secs: Some(0.45),
            ..VideoOptions::default()
        };
        let dir = tempfile::tempdir().expect("dir");
        let frames = dir.path().join("frames");
        let mut video = Video::create(&frames, sensor, &options, &[], None).expect("video");
        let events = EventBuffer::default();
        let progress: Vec<Progress> = events
            .packets_at_rate(10.0, 0, 1_000_000)
            .map(|p| video.push(&p).expect("drawn"))
            .take_while(|&p| p == Progress::More)
            .collect();
        // Ends at 0.1 (skipped), 0.2, 0.3, 0.4 (drawn), 0.5 (done).
        assert_eq!(progress.len(), 4);
        assert_eq!(video.finish().expect("finished").frames, 3);
        let mut names: Vec<String> = std::fs::read_dir(&frames)
            .expect("frames")
            .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
            .collect();
        names.sort();
        assert_eq!(names, ["000000.png", "000001.png", "000002.png"]);
    }

    #[test]
    fn options_out_of_range_are_refused_by_name() {
        let sensor = SensorGeometry::new(100, 80).expect("sensor");
        let dir = tempfile::tempdir().expect("dir");
        let gif = dir.path().join("x.gif");
        for (options, name) in [
            (
                VideoOptions {
                    hz: 0.0,
                    ..VideoOptions::default()
                },
                "hz",
            ),
            (
                VideoOptions {
                    scale: Some(4.5),
                    ..VideoOptions::default()
                },
                "scale",
            ),
            (
                VideoOptions {
                    style: FrameStyle::TimeSurface { tau_micros: 0.0 },
                    ..VideoOptions::default()
                },
                "the time surface's decay (µs)",
            ),
        ] {
            match Video::create(&gif, sensor, &options, &[], None) {
                Err(VizError::BadOption { name: n, .. }) => assert_eq!(n, name),
                Err(e) => panic!("{e}"),
                Ok(_) => panic!("{name} accepted"),
            }
        }
        assert!(!gif.exists(), "nothing written");
    }

    #[test]
    fn an_mcap_counts_a_frame_per_image_period_and_every_estimate() {
        let sensor = SensorGeometry::new(100, 80).expect("sensor");
        let dir = tempfile::tempdir().expect("dir");
        let track: Vec<Estimate> = (1..=12).map(|k| estimate(k * 25_000, 30.0)).collect();
        let options = VideoOptions {
            hz: 40.0,
            ..VideoOptions::default()
        };
        let path = dir.path().join("x.mcap");
        let mut video = Video::create(&path, sensor, &options, &track, None).expect("video");
        let events = EventBuffer::default();
        for packet in events.packets_at_rate(40.0, 0, 300_000) {
            video.push(&packet).expect("written");
        }
        let summary = video.finish().expect("finished");
        assert_eq!(summary.frames, 12);
        // Images at 40 Hz here (the render command's rate), one annotation message each.
        let counts = summary.mcap.expect("an mcap");
        assert_eq!(
            (counts.images, counts.annotations, counts.estimates),
            (12, 12, 12)
        );
        assert!(std::fs::metadata(&path).expect("written").len() > 0);
    }
}
