//! An MCAP that Foxglove opens as it is: the events (`event_camera_msgs/EventPacket`, evt3, one
//! message per 10 ms, through [`aeuav_io::mcap::McapWriter`]), rendered frames as `foxglove.CompressedImage` (PNG,
//! base64 in JSON) every image period, the boxes on them as `foxglove.ImageAnnotations` (same
//! timestamps; a closed polyline per box, the tracked box labelled with its status and
//! confidence), and every estimate as JSON (`aeuav.Estimate`).
//!
//! Log times are the packet ends (µs of the sensor clock; the writer turns them into ns).
//! Annotation coordinates are pixels of the scaled image. The JSON schemas name only the fields
//! written.

use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

use base64::Engine as _;
use fsft_core::{BoundingBox, Estimate, EventPacket, SensorGeometry};
use serde_json::{Value, json};

use crate::error::{Result, VizError};
use crate::frame::{FrameRenderer, FrameStyle, Overlay, TrackedBox, scaled};
use crate::palette::{Colour, TRUTH, status_colour};

const COMPRESSED_IMAGE_SCHEMA: &str = r#"{"title":"foxglove.CompressedImage","type":"object","properties":{"timestamp":{"type":"object","properties":{"sec":{"type":"integer"},"nsec":{"type":"integer"}}},"frame_id":{"type":"string"},"data":{"type":"string","contentEncoding":"base64"},"format":{"type":"string"}}}"#;
const IMAGE_ANNOTATIONS_SCHEMA: &str = r#"{"title":"foxglove.ImageAnnotations","type":"object","properties":{"circles":{"type":"array"},"points":{"type":"array","items":{"type":"object","properties":{"timestamp":{"type":"object"},"type":{"type":"integer"},"points":{"type":"array","items":{"type":"object","properties":{"x":{"type":"number"},"y":{"type":"number"}}}},"outline_color":{"type":"object"},"outline_colors":{"type":"array"},"fill_color":{"type":"object"},"thickness":{"type":"number"}}}},"texts":{"type":"array"}}}"#;
const ESTIMATE_SCHEMA: &str = r#"{"title":"aeuav.Estimate","type":"object","properties":{"t_us":{"type":"integer"},"cx":{"type":"number"},"cy":{"type":"number"},"w":{"type":"number"},"h":{"type":"number"},"vx":{"type":"number"},"vy":{"type":"number"},"confidence":{"type":"number"},"status":{"type":"string"}}}"#;

/// The topic of the events.
pub const EVENTS_TOPIC: &str = "/event_camera/events";
/// The topic of the rendered frames.
pub const IMAGE_TOPIC: &str = "/aeuav/image";
/// Box annotations on [`IMAGE_TOPIC`].
pub const ANNOTATIONS_TOPIC: &str = "/aeuav/annotations";
/// One estimate per packet.
pub const ESTIMATE_TOPIC: &str = "/aeuav/estimate";
/// Sensor time each `EventPacket` message spans, µs.
pub const EVENTS_MESSAGE_SPAN_MICROS: i64 = 10_000;

/// Messages written per channel.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct McapCounts {
    /// Frames (`foxglove.CompressedImage`).
    pub images: u64,
    /// Annotation messages, one per frame.
    pub annotations: u64,
    /// Estimates.
    pub estimates: u64,
}

/// Channel indices in `channels`, `sequence`.
const IMAGE: usize = 0;
const ANNOTATIONS: usize = 1;
const ESTIMATE: usize = 2;

/// The Foxglove MCAP writer (see the [module docs](self)).
pub struct FoxgloveMcap {
    path: PathBuf,
    writer: aeuav_io::mcap::McapWriter<BufWriter<File>>,
    channels: [u16; 3],
    sequence: [u32; 3],
    renderer: FrameRenderer,
    scale: f32,
    image_period_micros: i64,
    next_image_micros: Option<i64>,
    counts: McapCounts,
}

fn stamp(t_micros: i64) -> Value {
    let t = t_micros.max(0);
    json!({ "sec": t / 1_000_000, "nsec": (t % 1_000_000) * 1000 })
}

fn colour([r, g, b]: Colour) -> Value {
    json!({ "r": f64::from(r) / 255.0, "g": f64::from(g) / 255.0, "b": f64::from(b) / 255.0, "a": 1.0 })
}

impl FoxgloveMcap {
    /// Creates `path` for a recording of `sensor`; a frame every `1/image_hz` s of sensor time
    /// (the first with the first packet), scaled by `scale`.
    ///
    /// # Errors
    /// The file cannot be created or its header written.
    ///
    /// # Examples
    /// ```
    /// use aeuav_viz::FoxgloveMcap;
    /// use fsft_core::{Estimate, EventPacket, SensorGeometry};
    ///
    /// let dir = tempfile::tempdir()?;
    /// let sensor = SensorGeometry::new(320, 240)?;
    /// let mut mcap = FoxgloveMcap::create(&dir.path().join("x.mcap"), sensor, 15.0, 1.0)?;
    /// let packet = EventPacket::new(&[10], &[20], &[100], &[1], 0, 8_333)?;
    /// mcap.packet(&packet, None, None)?;
    /// assert_eq!(mcap.finish()?.images, 1);
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn create(path: &Path, sensor: SensorGeometry, image_hz: f64, scale: f32) -> Result<Self> {
        let failed = |source| VizError::Mcap {
            path: path.to_path_buf(),
            source: Box::new(source),
        };
        let file = File::create(path).map_err(VizError::io("creating", path))?;
        let mut writer = aeuav_io::mcap::McapWriter::new(
            BufWriter::new(file),
            sensor,
            EVENTS_TOPIC,
            EVENTS_MESSAGE_SPAN_MICROS,
        )
        .map_err(failed)?;
        let channels = [
            writer
                .add_json_channel(
                    IMAGE_TOPIC,
                    "foxglove.CompressedImage",
                    COMPRESSED_IMAGE_SCHEMA,
                )
                .map_err(failed)?,
            writer
                .add_json_channel(
                    ANNOTATIONS_TOPIC,
                    "foxglove.ImageAnnotations",
                    IMAGE_ANNOTATIONS_SCHEMA,
                )
                .map_err(failed)?,
            writer
                .add_json_channel(ESTIMATE_TOPIC, "aeuav.Estimate", ESTIMATE_SCHEMA)
                .map_err(failed)?,
        ];
        Ok(Self {
            path: path.to_path_buf(),
            writer,
            channels,
            sequence: [0; 3],
            renderer: FrameRenderer::new(sensor, FrameStyle::Events)?,
            scale,
            image_period_micros: (1e6 / image_hz).round().max(1.0) as i64,
            next_image_micros: None,
            counts: McapCounts::default(),
        })
    }

    fn mcap_error(&self) -> impl FnOnce(aeuav_io::Error) -> VizError + '_ {
        |source| VizError::Mcap {
            path: self.path.clone(),
            source: Box::new(source),
        }
    }

    fn put(&mut self, k: usize, t_micros: i64, value: &Value) -> Result<()> {
        let bytes = value.to_string().into_bytes();
        let written = self
            .writer
            .write_json(self.channels[k], self.sequence[k], t_micros, &bytes);
        written.map_err(self.mcap_error())?;
        self.sequence[k] += 1;
        match k {
            IMAGE => self.counts.images += 1,
            ANNOTATIONS => self.counts.annotations += 1,
            _ => self.counts.estimates += 1,
        }
        Ok(())
    }

    /// Writes a packet's events, its estimate (when there is one) and, when a frame is due, the
    /// rendered frame with its boxes.
    ///
    /// # Errors
    /// Writing fails.
    pub fn packet(
        &mut self,
        packet: &EventPacket<'_>,
        estimate: Option<&Estimate>,
        truth: Option<BoundingBox>,
    ) -> Result<()> {
        self.writer.write(packet, &[]).map_err(self.mcap_error())?;
        let end = packet.end_micros();
        if let Some(e) = estimate {
            let b = e.bbox;
            self.put(
                ESTIMATE,
                end,
                &json!({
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
            track: estimate.map(TrackedBox::from),
            truth,
        };
        let frame = scaled(self.renderer.render(packet, end, &overlay), self.scale);
        let mut png = Vec::new();
        frame
            .write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png)
            .map_err(VizError::image(&self.path))?;
        self.put(
            IMAGE,
            end,
            &json!({
                "timestamp": stamp(end), "frame_id": "event_camera",
                "data": base64::engine::general_purpose::STANDARD.encode(&png), "format": "png",
            }),
        )?;
        let s = self.scale;
        let outline = |b: &BoundingBox, rgb: Colour| {
            let (x0, y0, x1, y1) = (
                (b.cx - b.w / 2.0) * s,
                (b.cy - b.h / 2.0) * s,
                (b.cx + b.w / 2.0) * s,
                (b.cy + b.h / 2.0) * s,
            );
            json!({
                "timestamp": stamp(end), "type": 2, "thickness": 2.0,
                "points": [{"x": x0, "y": y0}, {"x": x1, "y": y0}, {"x": x1, "y": y1}, {"x": x0, "y": y1}],
                "outline_color": colour(rgb), "outline_colors": [], "fill_color": {"r": 0.0, "g": 0.0, "b": 0.0, "a": 0.0},
            })
        };
        let mut points = Vec::new();
        let mut texts = Vec::new();
        if let Some(e) = estimate {
            let rgb = status_colour(e.status);
            points.push(outline(&e.bbox, rgb));
            texts.push(json!({
                "timestamp": stamp(end), "position": {"x": (e.bbox.cx - e.bbox.w / 2.0) * s, "y": (e.bbox.cy - e.bbox.h / 2.0) * s - 4.0},
                "text": format!("{} {:.2}", e.status.name(), e.confidence), "font_size": 14.0,
                "text_color": colour(rgb), "background_color": {"r": 0.0, "g": 0.0, "b": 0.0, "a": 0.6},
            }));
        }
        if let Some(t) = &truth {
            points.push(outline(t, TRUTH));
        }
        self.put(
            ANNOTATIONS,
            end,
            &json!({ "circles": [], "points": points, "texts": texts }),
        )
    }

    /// Messages written so far.
    #[must_use]
    pub fn counts(&self) -> McapCounts {
        self.counts
    }

    /// Writes the summary; the messages written per channel.
    ///
    /// # Errors
    /// Writing fails.
    pub fn finish(self) -> Result<McapCounts> {
        let counts = self.counts;
        self.writer.finish().map_err(|source| VizError::Mcap {
            path: self.path,
            source: Box::new(source),
        })?;
        Ok(counts)
    }
}
