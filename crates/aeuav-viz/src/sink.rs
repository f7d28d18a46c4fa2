//! Where rendered frames go: an animated GIF (looping, `image`'s encoder at speed 20, each frame
//! shown `round(1000/hz)` ms, at least 10), numbered PNG files (`000000.png`, …) in a directory,
//! or an MP4 written by an `ffmpeg` child fed raw RGB (`yuv420p`, sides padded to even).
//!
//! The kind follows the path: `.gif`, `.mp4`, `.mcap` ([`OutputKind::of`]); anything else is a
//! directory of PNG frames.

use std::fs::File;
use std::io::{BufWriter, Write as _};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};

use image::RgbImage;
use image::codecs::gif::{GifEncoder, Repeat};

use crate::error::{Result, VizError};

/// GIF encoder speed (1 best quality … 30 fastest; `image`'s colour quantiser).
pub const GIF_SPEED: i32 = 20;
/// Shortest GIF frame delay, ms (browsers slow shorter delays down).
pub const GIF_MIN_DELAY_MS: f64 = 10.0;

/// What a path asks to be written.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum OutputKind {
    /// `.gif`: an animated GIF.
    Gif,
    /// `.mp4`: H.264 through `ffmpeg`.
    Mp4,
    /// `.mcap`: the events and frames for Foxglove ([`FoxgloveMcap`](crate::FoxgloveMcap)).
    Mcap,
    /// Anything else: a directory of numbered PNG frames.
    PngFrames,
}

impl OutputKind {
    /// The kind `path`'s extension names (case-insensitive).
    ///
    /// # Examples
    /// ```
    /// use aeuav_viz::sink::OutputKind;
    ///
    /// assert_eq!(OutputKind::of("out.GIF".as_ref()), OutputKind::Gif);
    /// assert_eq!(OutputKind::of("frames".as_ref()), OutputKind::PngFrames);
    /// ```
    #[must_use]
    pub fn of(path: &Path) -> Self {
        let extension = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase);
        match extension.as_deref() {
            Some("gif") => Self::Gif,
            Some("mp4") => Self::Mp4,
            Some("mcap") => Self::Mcap,
            _ => Self::PngFrames,
        }
    }

    /// The scale frames are written at unless told: half for GIF (a full EVK4 HD frame makes a
    /// heavy GIF), 1 otherwise.
    #[must_use]
    pub const fn default_scale(self) -> f32 {
        match self {
            Self::Gif => 0.5,
            _ => 1.0,
        }
    }
}

enum Target {
    Gif(GifEncoder<BufWriter<File>>, u32),
    Pngs(usize),
    Mp4(Child),
}

/// Frames out to a GIF, PNG files or an MP4.
pub struct FrameSink {
    path: PathBuf,
    target: Target,
}

impl FrameSink {
    /// The sink `path` names ([`OutputKind::of`]; an `.mcap` path becomes a directory of PNG
    /// frames here: MCAP output is [`FoxgloveMcap`](crate::FoxgloveMcap)'s), for frames shown
    /// at `hz` of `size` pixels (width, height; used by MP4).
    ///
    /// # Errors
    /// The file or directory cannot be created; `ffmpeg` is not installed or does not start.
    pub fn create(path: &Path, hz: f64, size: (u32, u32)) -> Result<Self> {
        let target = match OutputKind::of(path) {
            OutputKind::Gif => {
                let file = File::create(path).map_err(VizError::io("creating", path))?;
                let mut encoder = GifEncoder::new_with_speed(BufWriter::new(file), GIF_SPEED);
                encoder
                    .set_repeat(Repeat::Infinite)
                    .map_err(VizError::image(path))?;
                Target::Gif(encoder, (1000.0 / hz).round().max(GIF_MIN_DELAY_MS) as u32)
            }
            OutputKind::Mp4 => Target::Mp4(spawn_ffmpeg(path, hz, size)?),
            OutputKind::Mcap | OutputKind::PngFrames => {
                std::fs::create_dir_all(path).map_err(VizError::io("creating", path))?;
                Target::Pngs(0)
            }
        };
        Ok(Self {
            path: path.to_path_buf(),
            target,
        })
    }

    /// Appends one frame.
    ///
    /// # Errors
    /// Encoding or writing fails (the PNG file is named).
    pub fn push(&mut self, frame: &RgbImage) -> Result<()> {
        match &mut self.target {
            Target::Gif(encoder, delay_ms) => {
                let rgba: image::RgbaImage = image::buffer::ConvertBuffer::convert(frame);
                let delay = image::Delay::from_numer_denom_ms(*delay_ms, 1);
                encoder
                    .encode_frame(image::Frame::from_parts(rgba, 0, 0, delay))
                    .map_err(VizError::image(&self.path))?;
            }
            Target::Pngs(n) => {
                let path = self.path.join(format!("{n:06}.png"));
                frame.save(&path).map_err(VizError::image(&path))?;
                *n += 1;
            }
            Target::Mp4(child) => {
                let fed = match child.stdin.as_mut() {
                    Some(stdin) => stdin.write_all(frame.as_raw()),
                    None => Err(std::io::Error::other("no input pipe")),
                };
                fed.map_err(|e| VizError::Ffmpeg {
                    path: self.path.clone(),
                    detail: format!("feeding it a frame: {e}"),
                })?;
            }
        }
        Ok(())
    }

    /// Finishes the output (the GIF's trailer, `ffmpeg`'s end).
    ///
    /// # Errors
    /// `ffmpeg` fails.
    pub fn finish(self) -> Result<()> {
        match self.target {
            Target::Gif(encoder, _) => drop(encoder),
            Target::Pngs(_) => {}
            Target::Mp4(mut child) => {
                drop(child.stdin.take());
                let failed = |detail: String| VizError::Ffmpeg {
                    path: self.path.clone(),
                    detail,
                };
                let status = child
                    .wait()
                    .map_err(|e| failed(format!("waiting for it: {e}")))?;
                if !status.success() {
                    return Err(failed(format!("it failed ({status})")));
                }
            }
        }
        Ok(())
    }
}

fn spawn_ffmpeg(path: &Path, hz: f64, size: (u32, u32)) -> Result<Child> {
    let child = Command::new("ffmpeg")
        .args([
            "-loglevel",
            "error",
            "-y",
            "-f",
            "rawvideo",
            "-pix_fmt",
            "rgb24",
            "-s",
        ])
        .arg(format!("{}x{}", size.0, size.1))
        .args([
            "-r",
            &format!("{hz}"),
            "-i",
            "-",
            "-pix_fmt",
            "yuv420p",
            "-vf",
            "pad=ceil(iw/2)*2:ceil(ih/2)*2",
        ])
        .arg(path)
        .stdin(Stdio::piped())
        .spawn();
    match child {
        Ok(child) => Ok(child),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Err(VizError::FfmpegMissing {
            path: path.to_path_buf(),
        }),
        Err(e) => Err(VizError::Ffmpeg {
            path: path.to_path_buf(),
            detail: format!("starting it: {e}"),
        }),
    }
}
