//! Text on frames: one line in white on a darkened band, set in DejaVu Sans (embedded, so a
//! frame looks the same on any machine).
//!
//! Glyphs are placed by their advance widths from `(x, y)` (the top-left of the line, pixels,
//! fractional positions kept) with no kerning, rasterised by `ab_glyph` and blended by coverage
//! `c`: `v + c·(255 − v)` per channel, truncated. The band behind them, `px + 8` high and 12 wider
//! than the line, divides each channel by 3. Why this is not `imageproc::drawing::draw_text_mut`:
//! ARCHITECTURE.md ("Choices that differ").

use ab_glyph::{Font as _, FontRef, PxScale, ScaleFont as _};
use image::{Rgb, RgbImage};

use crate::error::{Result, VizError};

/// The embedded font, parsed once per renderer.
#[derive(Clone, Debug)]
pub struct TextRenderer {
    font: FontRef<'static>,
}

impl TextRenderer {
    /// DejaVu Sans, from the bytes built into the binary.
    ///
    /// # Errors
    /// [`VizError::Font`] if the embedded font does not parse (a build fault).
    pub fn new() -> Result<Self> {
        let font = FontRef::try_from_slice(dejavu::sans::regular())
            .map_err(|source| VizError::Font { source })?;
        Ok(Self { font })
    }

    /// Width of `text` set `px` high, pixels.
    #[must_use]
    pub fn width(&self, px: f32, text: &str) -> f32 {
        let scaled = self.font.as_scaled(PxScale::from(px));
        text.chars()
            .map(|c| scaled.h_advance(self.font.glyph_id(c)))
            .sum()
    }

    /// Writes `text` `px` high in white on a dark band, its line's top-left at `(x, y)`.
    /// Whatever falls outside `img` is clipped.
    ///
    /// # Examples
    /// ```
    /// use aeuav_viz::text::TextRenderer;
    /// use image::{Rgb, RgbImage};
    ///
    /// let mut img = RgbImage::from_pixel(120, 40, Rgb([90, 90, 90]));
    /// TextRenderer::new()?.draw(&mut img, 10.0, 10.0, 20.0, "t 1.000 s");
    /// assert_eq!(*img.get_pixel(5, 10), Rgb([30, 30, 30])); // the band
    /// assert!(img.pixels().any(|p| p.0 == [255, 255, 255])); // the glyphs
    /// # Ok::<(), aeuav_viz::VizError>(())
    /// ```
    pub fn draw(&self, img: &mut RgbImage, x: f32, y: f32, px: f32, text: &str) {
        let font = &self.font;
        let scale = PxScale::from(px);
        let scaled = font.as_scaled(scale);
        let width = self.width(px, text);
        let (w, h) = (i64::from(img.width()), i64::from(img.height()));
        let rows = ((y - 4.0) as i64).max(0)..((y + px + 4.0) as i64).min(h);
        let columns = ((x - 6.0) as i64).max(0)..((x + width + 6.0) as i64).min(w);
        for yy in rows {
            for xx in columns.clone() {
                let p = img.get_pixel_mut(xx as u32, yy as u32);
                *p = Rgb(p.0.map(|v| v / 3));
            }
        }
        let mut caret = x;
        for c in text.chars() {
            let id = font.glyph_id(c);
            let glyph =
                id.with_scale_and_position(scale, ab_glyph::point(caret, y + scaled.ascent()));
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
                    *p = Rgb(p
                        .0
                        .map(|v| (f32::from(v) + coverage * (255.0 - f32::from(v))) as u8));
                }
            });
        }
    }
}
