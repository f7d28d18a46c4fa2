//! Event frames: a packet's events in polarity colours on the neutral background, or a decaying
//! time surface, with the truth box, the tracked box in its status colour, an inset zoom on the
//! target and a line of text (time, status, confidence).
//!
//! A frame has the sensor's size (pixel `(x, y)` is sensor pixel `(x, y)`); [`scaled`] resizes
//! it for output. Times are µs of the sensor clock. The time surface of a pixel whose last event
//! came at `t_last` is `v = exp(−(t_end − t_last)/τ)` (0 for a pixel without events), drawn as
//! `background + v·(polarity colour − background)` per channel, truncated. Drawing order: the
//! events, the truth box, the tracked box, the inset (of the tracked box, else of the truth), the
//! text.

use std::borrow::Cow;
use std::fmt::Write as _;

use fsft_core::{BoundingBox, Estimate, EventPacket, SensorGeometry, TrackStatus};
use image::{Rgb, RgbImage};

use crate::draw::{draw_box, inset_zoom};
use crate::error::Result;
use crate::palette::{BACKGROUND, TRUTH, polarity_colour, status_colour};
use crate::text::TextRenderer;

/// Height of the frame's text, pixels.
pub const TEXT_PX: f32 = 20.0;
/// Where the text line starts: this far from the left edge, pixels.
pub const TEXT_LEFT_PX: f32 = 10.0;
/// Where the text line starts: its top this far above the bottom edge, pixels.
pub const TEXT_BOTTOM_PX: f32 = 30.0;

/// What a frame shows of the events.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum FrameStyle {
    /// The packet's events, the last event of a pixel deciding its colour.
    #[default]
    Events,
    /// Every event so far, faded by its age at the end of the packet.
    TimeSurface {
        /// Decay constant τ, µs.
        tau_micros: f64,
    },
}

/// A tracked box as a frame shows it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrackedBox {
    /// The box, sensor pixels.
    pub bbox: BoundingBox,
    /// Its status (the box's colour).
    pub status: TrackStatus,
    /// The match confidence, `[0, 1]` (NaN when unknown: written as such).
    pub confidence: f32,
}

impl From<&Estimate> for TrackedBox {
    fn from(e: &Estimate) -> Self {
        Self {
            bbox: e.bbox,
            status: e.status,
            confidence: e.confidence,
        }
    }
}

/// What is drawn over one frame.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Overlay {
    /// The tracked box.
    pub track: Option<TrackedBox>,
    /// The ground-truth box.
    pub truth: Option<BoundingBox>,
}

/// Renders frames into one reused image (and, for the time surface, planes of the last time and
/// polarity of every pixel, allocated by [`new`](Self::new)).
pub struct FrameRenderer {
    frame: RgbImage,
    last_micros: Vec<i64>,
    last_on: Vec<bool>,
    style: FrameStyle,
    text: TextRenderer,
}

impl FrameRenderer {
    /// A renderer for `sensor` in `style`.
    ///
    /// # Errors
    /// [`VizError::Font`](crate::VizError::Font) only (the embedded font).
    pub fn new(sensor: SensorGeometry, style: FrameStyle) -> Result<Self> {
        let (w, h) = (u32::from(sensor.width), u32::from(sensor.height));
        let pixels = usize::from(sensor.width) * usize::from(sensor.height);
        let surface = matches!(style, FrameStyle::TimeSurface { .. });
        Ok(Self {
            frame: RgbImage::from_pixel(w, h, Rgb(BACKGROUND)),
            last_micros: if surface {
                vec![i64::MIN; pixels]
            } else {
                Vec::new()
            },
            last_on: if surface {
                vec![false; pixels]
            } else {
                Vec::new()
            },
            style,
            text: TextRenderer::new()?,
        })
    }

    /// The frame of `packet` (ending at `end_micros`) with `overlay` drawn on it. Events
    /// outside the sensor the renderer was made for are not drawn.
    ///
    /// # Examples
    /// ```
    /// use aeuav_viz::frame::{FrameRenderer, FrameStyle, Overlay, TrackedBox};
    /// use aeuav_viz::palette::{ON, TRACKING};
    /// use fsft_core::{BoundingBox, EventPacket, SensorGeometry, TrackStatus};
    ///
    /// let sensor = SensorGeometry::new(640, 480)?;
    /// let mut renderer = FrameRenderer::new(sensor, FrameStyle::Events)?;
    /// let packet = EventPacket::new(&[300], &[200], &[1_000], &[1], 0, 16_667)?;
    /// let bbox = BoundingBox { cx: 300.5, cy: 200.5, w: 20.0, h: 20.0 };
    /// let track = TrackedBox { bbox, status: TrackStatus::Tracking, confidence: 0.9 };
    /// let overlay = Overlay { track: Some(track), truth: None };
    /// let frame = renderer.render(&packet, 16_667, &overlay);
    /// assert_eq!(frame.get_pixel(300, 200).0, ON);
    /// assert_eq!(frame.get_pixel(289, 200).0, TRACKING);
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn render(
        &mut self,
        packet: &EventPacket<'_>,
        end_micros: i64,
        overlay: &Overlay,
    ) -> &RgbImage {
        let (xs, ys, ts, ps) = (
            packet.x(),
            packet.y(),
            packet.timestamp_micros(),
            packet.polarity(),
        );
        match self.style {
            FrameStyle::Events => {
                for p in self.frame.pixels_mut() {
                    *p = Rgb(BACKGROUND);
                }
                for i in 0..xs.len() {
                    let (x, y) = (u32::from(xs[i]), u32::from(ys[i]));
                    if let Some(p) = self.frame.get_pixel_mut_checked(x, y) {
                        *p = Rgb(polarity_colour(ps[i]));
                    }
                }
            }
            FrameStyle::TimeSurface { tau_micros } => {
                let (width, height) = (self.frame.width() as usize, self.frame.height() as usize);
                for i in 0..xs.len() {
                    let (x, y) = (usize::from(xs[i]), usize::from(ys[i]));
                    if x < width && y < height {
                        self.last_micros[y * width + x] = ts[i];
                        self.last_on[y * width + x] = ps[i] != 0;
                    }
                }
                for (k, p) in self.frame.pixels_mut().enumerate() {
                    let t = self.last_micros[k];
                    let v = if t == i64::MIN {
                        0.0
                    } else {
                        (-((end_micros - t) as f64) / tau_micros).exp() as f32
                    };
                    let target = polarity_colour(u8::from(self.last_on[k]));
                    *p = Rgb(std::array::from_fn(|c| {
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
        if let Some(track) = &overlay.track {
            draw_box(&mut self.frame, &track.bbox, status_colour(track.status));
            let _ = write!(
                text,
                "   {}   confidence {:.2}",
                track.status.name(),
                track.confidence
            );
        }
        if let Some(b) = overlay
            .track
            .as_ref()
            .map(|t| &t.bbox)
            .or(overlay.truth.as_ref())
            && b.is_valid()
        {
            inset_zoom(&mut self.frame, b);
        }
        let y = self.frame.height() as f32 - TEXT_BOTTOM_PX;
        self.text
            .draw(&mut self.frame, TEXT_LEFT_PX, y, TEXT_PX, &text);
        &self.frame
    }
}

/// A frame scaled by `scale` (bilinear, `image`'s `Triangle` filter; each side rounded, at least
/// 1 px); at scale 1 the frame itself, not a copy.
///
/// # Examples
/// ```
/// use aeuav_viz::frame::scaled;
/// use image::RgbImage;
///
/// let frame = RgbImage::new(1280, 720);
/// assert_eq!(scaled(&frame, 0.5).dimensions(), (640, 360));
/// ```
#[must_use]
pub fn scaled(frame: &RgbImage, scale: f32) -> Cow<'_, RgbImage> {
    if (scale - 1.0).abs() < 1e-6 {
        return Cow::Borrowed(frame);
    }
    let w = ((frame.width() as f32 * scale).round() as u32).max(1);
    let h = ((frame.height() as f32 * scale).round() as u32).max(1);
    Cow::Owned(image::imageops::resize(
        frame,
        w,
        h,
        image::imageops::FilterType::Triangle,
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::palette::{OFF, ON, TRACKING};

    fn sensor() -> SensorGeometry {
        SensorGeometry::new(400, 300).expect("a sensor")
    }

    #[test]
    fn time_surface_fades_by_age_and_keeps_old_events() {
        let tau_micros = 10_000.0;
        let mut renderer =
            FrameRenderer::new(sensor(), FrameStyle::TimeSurface { tau_micros }).expect("font");
        let first = EventPacket::new(&[300], &[10], &[0], &[1], 0, 10_000).expect("packet");
        renderer.render(&first, 10_000, &Overlay::default());
        let second =
            EventPacket::new(&[301], &[10], &[20_000], &[0], 10_000, 20_000).expect("packet");
        let frame = renderer.render(&second, 20_000, &Overlay::default());
        // Age 0: the OFF colour itself; age 2τ: e⁻² of the way from the background to ON.
        assert_eq!(frame.get_pixel(301, 10).0, OFF);
        let v = (-2.0f64).exp() as f32;
        let expected: [u8; 3] = std::array::from_fn(|c| {
            (f32::from(BACKGROUND[c]) + v * (f32::from(ON[c]) - f32::from(BACKGROUND[c]))) as u8
        });
        assert_eq!(frame.get_pixel(300, 10).0, expected);
        assert_eq!(frame.get_pixel(302, 10).0, BACKGROUND);
    }

    #[test]
    fn events_outside_the_sensor_are_skipped_not_a_panic() {
        for style in [
            FrameStyle::Events,
            FrameStyle::TimeSurface { tau_micros: 1e4 },
        ] {
            let mut renderer = FrameRenderer::new(sensor(), style).expect("font");
            let packet =
                EventPacket::new(&[400, 5], &[0, 300], &[1, 2], &[1, 1], 0, 10).expect("packet");
            let frame = renderer.render(&packet, 10, &Overlay::default());
            assert_eq!(frame.get_pixel(399, 0).0, BACKGROUND);
        }
    }

    #[test]
    fn the_overlay_draws_truth_track_inset_and_text() {
        let mut renderer = FrameRenderer::new(sensor(), FrameStyle::Events).expect("font");
        let packet = EventPacket::new(&[], &[], &[], &[], 0, 16_667).expect("packet");
        let bbox = BoundingBox {
            cx: 300.0,
            cy: 100.0,
            w: 20.0,
            h: 10.0,
        };
        let overlay = Overlay {
            track: Some(TrackedBox {
                bbox,
                status: TrackStatus::Tracking,
                confidence: 0.5,
            }),
            truth: Some(BoundingBox { cy: 200.0, ..bbox }),
        };
        let frame = renderer.render(&packet, 16_667, &overlay);
        assert_eq!(frame.get_pixel(289, 100).0, TRACKING);
        assert_eq!(frame.get_pixel(289, 200).0, TRUTH);
        assert_eq!(frame.get_pixel(0, 0).0, crate::palette::WHITE, "the inset");
        let band = frame.get_pixel(6, frame.height() - 33).0;
        assert_eq!(band, BACKGROUND.map(|v| v / 3), "the text's band");
    }
}
