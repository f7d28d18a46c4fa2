//! Pictures of a tracker at work: event frames (polarity colours on a neutral background, or a
//! decaying time surface) with the tracked box in its status colour, the ground-truth box, an
//! inset zoom on the target and the frame's time and confidence written on it; written as GIF,
//! PNG frames or MP4 (through `ffmpeg`), or into a Foxglove-ready MCAP beside the events.

use std::fmt::Write as _;
use std::fs::File;
use std::io::{BufWriter, Write as _};
use std::path::{Path, PathBuf};

use ab_glyph::{Font as _, FontRef, PxScale, ScaleFont as _};
use aeuav_sim::output::preview::{BACKGROUND, OFF, ON, TRUTH, draw_box, inset_zoom};
use anyhow::{Context, bail};
use base64::Engine as _;
use fsft_core::{BoundingBox, EventPacket, SensorGeometry};
use image::RgbImage;

/// Colour of the tracked box by status (RGB).
#[must_use]
pub fn status_colour(status: &str) -> [u8; 3] {
    match status {
        "tracking" => [255, 70, 40],
        "coasting" => [255, 210, 0],
        "lost" => [255, 0, 255],
        _ => [0, 200, 255],
    }
}

/// What is drawn over one frame.
#[derive(Clone, Debug, Default)]
pub struct Overlay {
    /// The tracked box, its status and confidence.
    pub track: Option<(BoundingBox, String, f32)>,
    /// The ground-truth box.
    pub truth: Option<BoundingBox>,
}

/// Renders frames into one reused image (and, for the time surface, one plane of last times).
pub struct FrameRenderer {
    frame: RgbImage,
    last_micros: Vec<i64>,
    last_on: Vec<bool>,
    surface_tau_micros: Option<f64>,
    font: FontRef<'static>,
}

impl FrameRenderer {
    /// A renderer for `sensor`; with `surface_tau_micros` frames are time surfaces
    /// `exp(−(t_end − t_last)/τ)` instead of the packet's events.
    pub fn new(sensor: SensorGeometry, surface_tau_micros: Option<f64>) -> anyhow::Result<Self> {
        let (w, h) = (u32::from(sensor.width), u32::from(sensor.height));
        let font = FontRef::try_from_slice(dejavu::sans::regular())
            .context("the embedded DejaVu Sans font")?;
        let pixels = usize::from(sensor.width) * usize::from(sensor.height);
        Ok(Self {
            frame: RgbImage::from_pixel(w, h, image::Rgb(BACKGROUND)),
            last_micros: vec![i64::MIN; pixels],
            last_on: vec![false; pixels],
            surface_tau_micros,
            font,
        })
    }

    /// The frame of `packet` (ending at `end_micros`) with `overlay` drawn on it.
    pub fn render(
        &mut self,
        packet: &EventPacket<'_>,
        end_micros: i64,
        overlay: &Overlay,
    ) -> &RgbImage {
        let width = self.frame.width() as usize;
        let (xs, ys, ts, ps) = (
            packet.x(),
            packet.y(),
            packet.timestamp_micros(),
            packet.polarity(),
        );
        match self.surface_tau_micros {
            None => {
                for p in self.frame.pixels_mut() {
                    *p = image::Rgb(BACKGROUND);
                }
                for i in 0..xs.len() {
                    let colour = if ps[i] != 0 { ON } else { OFF };
                    self.frame
                        .put_pixel(u32::from(xs[i]), u32::from(ys[i]), image::Rgb(colour));
                }
            }
            Some(tau) => {
                for i in 0..xs.len() {
                    let k = usize::from(ys[i]) * width + usize::from(xs[i]);
                    self.last_micros[k] = ts[i];
                    self.last_on[k] = ps[i] != 0;
                }
                for (k, p) in self.frame.pixels_mut().enumerate() {
                    let t = self.last_micros[k];
                    let v = if t == i64::MIN {
                        0.0
                    } else {
                        (-((end_micros - t) as f64) / tau).exp() as f32
                    };
                    let target = if self.last_on[k] { ON } else { OFF };
                    *p = image::Rgb(std::array::from_fn(|c| {
                        (f32::from(BACKGROUND[c])
                            + v * (f32::from(target[c]) - f32::from(BACKGROUND[c])))
                            as u8
                    }));
                }
            }
        }
        if let Some(truth) = &overlay.truth {
            draw_box(&mut self.frame, truth, TRUTH);
        }
        let mut text = format!("t {:.3} s", end_micros as f64 * 1e-6);
        if let Some((b, status, confidence)) = &overlay.track {
            draw_box(&mut self.frame, b, status_colour(status));
            let _ = write!(text, "   {status}   confidence {confidence:.2}");
        }
        if let Some(b) = overlay
            .track
            .as_ref()
            .map(|t| &t.0)
            .or(overlay.truth.as_ref())
            && b.is_valid()
        {
            inset_zoom(&mut self.frame, b);
        }
        let y = self.frame.height() as f32 - 30.0;
        draw_text(&mut self.frame, &self.font, 10.0, y, 20.0, &text);
        &self.frame
    }
}

/// Writes `text` in white on a dark band at `(x, y)` (top-left), `px` high.
pub fn draw_text(img: &mut RgbImage, font: &FontRef<'_>, x: f32, y: f32, px: f32, text: &str) {
    let scale = PxScale::from(px);
    let scaled = font.as_scaled(scale);
    let width: f32 = text
        .chars()
        .map(|c| scaled.h_advance(font.glyph_id(c)))
        .sum();
    let (w, h) = (i64::from(img.width()), i64::from(img.height()));
    for yy in (y - 4.0) as i64..(y + px + 4.0) as i64 {
        for xx in (x - 6.0) as i64..(x + width + 6.0) as i64 {
            if (0..w).contains(&xx) && (0..h).contains(&yy) {
                let p = img.get_pixel_mut(xx as u32, yy as u32);
                *p = image::Rgb(p.0.map(|v| v / 3));
            }
        }
    }
    let mut caret = x;
    for c in text.chars() {
        let id = font.glyph_id(c);
        let glyph = id.with_scale_and_position(scale, ab_glyph::point(caret, y + scaled.ascent()));
        caret += scaled.h_advance(id);
        let Some(outline) = font.outline_glyph(glyph) else {
            continue;
        };
        let bounds = outline.px_bounds();
        outline.draw(|gx, gy, coverage| {
            let (px_x, px_y) = (
                bounds.min.x as i64 + i64::from(gx),
                bounds.min.y as i64 + i64::from(gy),
            );
            if (0..w).contains(&px_x) && (0..h).contains(&px_y) {
                let p = img.get_pixel_mut(px_x as u32, px_y as u32);
                *p = image::Rgb(
                    p.0.map(|v| (f32::from(v) + coverage * (255.0 - f32::from(v))) as u8),
                );
            }
        });
    }
}

/// A frame scaled by `scale`; at scale 1 the frame itself, not a copy.
#[must_use]
pub fn scaled(frame: &RgbImage, scale: f32) -> std::borrow::Cow<'_, RgbImage> {
    if (scale - 1.0).abs() < 1e-6 {
        return std::borrow::Cow::Borrowed(frame);
    }
    let w = ((frame.width() as f32 * scale).round() as u32).max(1);
    let h = ((frame.height() as f32 * scale).round() as u32).max(1);
    std::borrow::Cow::Owned(image::imageops::resize(
        frame,
        w,
        h,
        image::imageops::FilterType::Triangle,
    ))
}

/// Where rendered frames go.
pub enum FrameSink {
    /// An animated GIF.
    Gif(image::codecs::gif::GifEncoder<BufWriter<File>>, u32),
    /// Numbered PNG files in a directory.
    Pngs(PathBuf, usize),
    /// MP4 through an `ffmpeg` child reading raw RGB frames.
    Mp4(std::process::Child),
}

impl FrameSink {
    /// The sink `path` names: `.gif`, `.mp4`, or anything else as a directory of PNG frames.
    pub fn create(path: &Path, hz: f64, size: (u32, u32)) -> anyhow::Result<Self> {
        let extension = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase);
        match extension.as_deref() {
            Some("gif") => {
                let file =
                    File::create(path).with_context(|| format!("creating {}", path.display()))?;
                let mut encoder =
                    image::codecs::gif::GifEncoder::new_with_speed(BufWriter::new(file), 20);
                encoder.set_repeat(image::codecs::gif::Repeat::Infinite)?;
                Ok(Self::Gif(encoder, (1000.0 / hz).round().max(10.0) as u32))
            }
            Some("mp4") => {
                let child = std::process::Command::new("ffmpeg")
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
                    .stdin(std::process::Stdio::piped())
                    .spawn();
                match child {
                    Ok(child) => Ok(Self::Mp4(child)),
                    Err(e) if e.kind() == std::io::ErrorKind::NotFound => bail!(
                        "writing {} needs ffmpeg, which is not installed (not on PATH); write a .gif or a directory of PNG frames instead",
                        path.display()
                    ),
                    Err(e) => Err(e).context("starting ffmpeg"),
                }
            }
            _ => {
                std::fs::create_dir_all(path)
                    .with_context(|| format!("creating {}", path.display()))?;
                Ok(Self::Pngs(path.to_path_buf(), 0))
            }
        }
    }

    /// Appends one frame.
    pub fn push(&mut self, frame: &RgbImage) -> anyhow::Result<()> {
        match self {
            Self::Gif(encoder, delay_ms) => {
                let rgba: image::RgbaImage = image::buffer::ConvertBuffer::convert(frame);
                let delay = image::Delay::from_numer_denom_ms(*delay_ms, 1);
                encoder.encode_frame(image::Frame::from_parts(rgba, 0, 0, delay))?;
            }
            Self::Pngs(dir, n) => {
                let path = dir.join(format!("{n:06}.png"));
                frame
                    .save(&path)
                    .with_context(|| format!("writing {}", path.display()))?;
                *n += 1;
            }
            Self::Mp4(child) => {
                let stdin = child.stdin.as_mut().context("ffmpeg's input")?;
                stdin.write_all(frame.as_raw()).context("feeding ffmpeg")?;
            }
        }
        Ok(())
    }

    /// Finishes the output.
    pub fn finish(self) -> anyhow::Result<()> {
        match self {
            Self::Gif(encoder, _) => drop(encoder),
            Self::Pngs(..) => {}
            Self::Mp4(mut child) => {
                drop(child.stdin.take());
                let status = child.wait().context("waiting for ffmpeg")?;
                if !status.success() {
                    bail!("ffmpeg failed ({status})");
                }
            }
        }
        Ok(())
    }
}

/// JSON Schemas of the Foxglove messages written (the fields we fill).
const COMPRESSED_IMAGE_SCHEMA: &str = r#"{"title":"foxglove.CompressedImage","type":"object","properties":{"timestamp":{"type":"object","properties":{"sec":{"type":"integer"},"nsec":{"type":"integer"}}},"frame_id":{"type":"string"},"data":{"type":"string","contentEncoding":"base64"},"format":{"type":"string"}}}"#;
const IMAGE_ANNOTATIONS_SCHEMA: &str = r#"{"title":"foxglove.ImageAnnotations","type":"object","properties":{"circles":{"type":"array"},"points":{"type":"array","items":{"type":"object","properties":{"timestamp":{"type":"object"},"type":{"type":"integer"},"points":{"type":"array","items":{"type":"object","properties":{"x":{"type":"number"},"y":{"type":"number"}}}},"outline_color":{"type":"object"},"outline_colors":{"type":"array"},"fill_color":{"type":"object"},"thickness":{"type":"number"}}}},"texts":{"type":"array"}}}"#;
const ESTIMATE_SCHEMA: &str = r#"{"title":"aeuav.Estimate","type":"object","properties":{"t_us":{"type":"integer"},"cx":{"type":"number"},"cy":{"type":"number"},"w":{"type":"number"},"h":{"type":"number"},"vx":{"type":"number"},"vy":{"type":"number"},"confidence":{"type":"number"},"status":{"type":"string"}}}"#;

/// Topics of the Foxglove MCAP.
pub const IMAGE_TOPIC: &str = "/aeuav/image";
/// Box annotations on [`IMAGE_TOPIC`].
pub const ANNOTATIONS_TOPIC: &str = "/aeuav/annotations";
/// One estimate per packet.
pub const ESTIMATE_TOPIC: &str = "/aeuav/estimate";

/// An MCAP that Foxglove opens as is: the events (`event_camera_msgs/EventPacket`, evt3),
/// rendered frames (`foxglove.CompressedImage`, PNG) every `image_period`, the boxes on them
/// (`foxglove.ImageAnnotations`, same timestamps) and one estimate per packet (JSON).
pub struct FoxgloveMcap {
    writer: aeuav_io::mcap::McapWriter<BufWriter<File>>,
    channels: [u16; 3],
    sequence: [u32; 3],
    renderer: FrameRenderer,
    scale: f32,
    image_period_micros: i64,
    next_image_micros: Option<i64>,
    /// Messages written per channel: images, annotations, estimates.
    pub counts: [u64; 3],
}

fn stamp(t_micros: i64) -> serde_json::Value {
    let t = t_micros.max(0);
    serde_json::json!({ "sec": t / 1_000_000, "nsec": (t % 1_000_000) * 1000 })
}

fn colour([r, g, b]: [u8; 3]) -> serde_json::Value {
    serde_json::json!({ "r": f64::from(r) / 255.0, "g": f64::from(g) / 255.0, "b": f64::from(b) / 255.0, "a": 1.0 })
}

impl FoxgloveMcap {
    /// Creates `path` for a `sensor` recording; images every `image_hz`, scaled by `scale`.
    pub fn create(
        path: &Path,
        sensor: SensorGeometry,
        image_hz: f64,
        scale: f32,
    ) -> anyhow::Result<Self> {
        let file = File::create(path).with_context(|| format!("creating {}", path.display()))?;
        let mut writer = aeuav_io::mcap::McapWriter::new(
            BufWriter::new(file),
            sensor,
            "/event_camera/events",
            10_000,
        )?;
        let channels = [
            writer.add_json_channel(
                IMAGE_TOPIC,
                "foxglove.CompressedImage",
                COMPRESSED_IMAGE_SCHEMA,
            )?,
            writer.add_json_channel(
                ANNOTATIONS_TOPIC,
                "foxglove.ImageAnnotations",
                IMAGE_ANNOTATIONS_SCHEMA,
            )?,
            writer.add_json_channel(ESTIMATE_TOPIC, "aeuav.Estimate", ESTIMATE_SCHEMA)?,
        ];
        Ok(Self {
            writer,
            channels,
            sequence: [0; 3],
            renderer: FrameRenderer::new(sensor, None)?,
            scale,
            image_period_micros: (1e6 / image_hz).round().max(1.0) as i64,
            next_image_micros: None,
            counts: [0; 3],
        })
    }

    fn put(&mut self, k: usize, t_micros: i64, value: &serde_json::Value) -> anyhow::Result<()> {
        let bytes = serde_json::to_vec(value)?;
        self.writer
            .write_json(self.channels[k], self.sequence[k], t_micros, &bytes)?;
        self.sequence[k] += 1;
        self.counts[k] += 1;
        Ok(())
    }

    /// Writes a packet's events, its estimate (when there is one) and, when an image is due, the
    /// rendered frame with its boxes.
    pub fn packet(
        &mut self,
        packet: &EventPacket<'_>,
        estimate: Option<&fsft_core::Estimate>,
        truth: Option<BoundingBox>,
    ) -> anyhow::Result<()> {
        self.writer.write(packet, &[])?;
        let end = packet.end_micros();
        if let Some(e) = estimate {
            let b = e.bbox;
            self.put(
                2,
                end,
                &serde_json::json!({
                    "t_us": e.timestamp_micros, "cx": b.cx, "cy": b.cy, "w": b.w, "h": b.h,
                    "vx": e.velocity_px_per_sec.x, "vy": e.velocity_px_per_sec.y,
                    "confidence": e.confidence, "status": e.status.name(),
                }),
            )?;
        }
        let next = *self.next_image_micros.get_or_insert(end);
        if end < next {
            return Ok(());
        }
        self.next_image_micros =
            Some(next + self.image_period_micros * ((end - next) / self.image_period_micros + 1));
        let overlay = Overlay {
            track: estimate.map(|e| (e.bbox, e.status.name().to_owned(), e.confidence)),
            truth,
        };
        let frame = scaled(self.renderer.render(packet, end, &overlay), self.scale);
        let mut png = Vec::new();
        frame.write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png)?;
        self.put(
            0,
            end,
            &serde_json::json!({
                "timestamp": stamp(end), "frame_id": "event_camera",
                "data": base64::engine::general_purpose::STANDARD.encode(&png), "format": "png",
            }),
        )?;
        let s = self.scale;
        let loop_of = |b: &BoundingBox, rgb: [u8; 3]| {
            let (x0, y0, x1, y1) = (
                (b.cx - b.w / 2.0) * s,
                (b.cy - b.h / 2.0) * s,
                (b.cx + b.w / 2.0) * s,
                (b.cy + b.h / 2.0) * s,
            );
            serde_json::json!({
                "timestamp": stamp(end), "type": 2, "thickness": 2.0,
                "points": [{"x": x0, "y": y0}, {"x": x1, "y": y0}, {"x": x1, "y": y1}, {"x": x0, "y": y1}],
                "outline_color": colour(rgb), "outline_colors": [], "fill_color": {"r": 0.0, "g": 0.0, "b": 0.0, "a": 0.0},
            })
        };
        let mut points = Vec::new();
        let mut texts = Vec::new();
        if let Some(e) = estimate {
            points.push(loop_of(&e.bbox, status_colour(e.status.name())));
            texts.push(serde_json::json!({
                "timestamp": stamp(end), "position": {"x": (e.bbox.cx - e.bbox.w / 2.0) * s, "y": (e.bbox.cy - e.bbox.h / 2.0) * s - 4.0},
                "text": format!("{} {:.2}", e.status.name(), e.confidence), "font_size": 14.0,
                "text_color": colour(status_colour(e.status.name())), "background_color": {"r": 0.0, "g": 0.0, "b": 0.0, "a": 0.6},
            }));
        }
        if let Some(t) = &truth {
            points.push(loop_of(t, TRUTH));
        }
        self.put(
            1,
            end,
            &serde_json::json!({ "circles": [], "points": points, "texts": texts }),
        )
    }

    /// Writes the summary.
    pub fn finish(self) -> anyhow::Result<[u64; 3]> {
        self.writer.finish()?;
        Ok(self.counts)
    }
}
