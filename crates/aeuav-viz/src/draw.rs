//! Drawing on a frame: a box's outline and the magnified inset of its neighbourhood.
//!
//! Frames are `image::RgbImage`s in sensor pixels (x right, y down, pixel `(x, y)` covers
//! `[x, x+1) × [y, y+1)`, see ARCHITECTURE.md); boxes are [`BoundingBox`]es (centre and size in
//! the same pixels). Whatever falls outside the frame is clipped, and the work is bounded by the
//! frame's size, never by the box's.

use fsft_core::BoundingBox;
use image::{Rgb, RgbImage};
use imageproc::drawing::draw_hollow_rect_mut;
use imageproc::rect::Rect;

use crate::palette::{Colour, OUTSIDE, WHITE};

/// Side of the zoomed inset drawn in the top-left corner, pixels.
pub const INSET_PX: u32 = 240;
/// Width of the inset's white frame, pixels.
pub const INSET_FRAME_PX: u32 = 2;
/// Smallest side of the neighbourhood the inset magnifies, pixels.
pub const INSET_MIN_SOURCE_PX: f32 = 40.0;

/// Draws the outline of `b` one pixel outside the box, so the target's own pixels stay visible:
/// columns `⌊cx − w/2⌋ − 1` and `⌈cx + w/2⌉`, rows likewise. A box that is not
/// [valid](BoundingBox::is_valid) (a size that is not positive, a coordinate that is not finite)
/// has no outline and draws nothing.
///
/// # Examples
/// ```
/// use aeuav_viz::draw::draw_box;
/// use fsft_core::BoundingBox;
/// use image::{Rgb, RgbImage};
///
/// let mut frame = RgbImage::new(16, 16);
/// draw_box(&mut frame, &BoundingBox { cx: 8.0, cy: 8.0, w: 4.0, h: 4.0 }, [255, 0, 0]);
/// assert_eq!(*frame.get_pixel(5, 8), Rgb([255, 0, 0])); // ⌊8 − 2⌋ − 1
/// assert_eq!(*frame.get_pixel(10, 8), Rgb([255, 0, 0])); // ⌈8 + 2⌉
/// assert_eq!(*frame.get_pixel(8, 8), Rgb([0, 0, 0]));
/// ```
pub fn draw_box(img: &mut RgbImage, b: &BoundingBox, colour: Colour) {
    if !b.is_valid() || img.width() == 0 || img.height() == 0 {
        return;
    }
    // Edges beyond the frame are clamped to one pixel outside it: they are not drawn either
    // way, and the edges that are drawn are clipped to the frame all the same.
    let edge = |v: f32, size: u32| v.clamp(-1.0, size as f32) as i32;
    let x0 = edge((b.cx - b.w / 2.0).floor() - 1.0, img.width());
    let x1 = edge((b.cx + b.w / 2.0).ceil(), img.width());
    let y0 = edge((b.cy - b.h / 2.0).floor() - 1.0, img.height());
    let y1 = edge((b.cy + b.h / 2.0).ceil(), img.height());
    let rect = Rect::at(x0, y0).of_size((x1 - x0 + 1) as u32, (y1 - y0 + 1) as u32);
    draw_hollow_rect_mut(img, rect, Rgb(colour));
}

/// Copies the neighbourhood of `b` (the box and as much again around it, at least
/// [`INSET_MIN_SOURCE_PX`] on a side), magnified with nearest-neighbour sampling, into the
/// top-left [`INSET_PX`]² corner, framed in white. Inset pixel `(u, v)` shows the frame's pixel
/// under `(x0 + (u + ½)·s/INSET_PX, y0 + (v + ½)·s/INSET_PX)` for the neighbourhood's corner
/// `(x0, y0)` and side `s`; black where that falls outside the frame.
///
/// # Examples
/// ```
/// use aeuav_viz::draw::inset_zoom;
/// use fsft_core::BoundingBox;
/// use image::{Rgb, RgbImage};
///
/// let mut frame = RgbImage::new(640, 360);
/// frame.put_pixel(400, 200, Rgb([0, 255, 0]));
/// inset_zoom(&mut frame, &BoundingBox { cx: 400.5, cy: 200.5, w: 10.0, h: 10.0 });
/// assert_eq!(*frame.get_pixel(0, 0), Rgb([255, 255, 255])); // the frame
/// assert_eq!(*frame.get_pixel(120, 120), Rgb([0, 255, 0])); // the pixel, magnified 6×
/// ```
pub fn inset_zoom(img: &mut RgbImage, b: &BoundingBox) {
    let side = (b.w.max(b.h) * 2.0).max(INSET_MIN_SOURCE_PX);
    let (x0, y0) = (b.cx - side / 2.0, b.cy - side / 2.0);
    let source = img.clone();
    let (w, h) = (source.width() as f32, source.height() as f32);
    let inner = INSET_FRAME_PX..INSET_PX - INSET_FRAME_PX;
    for v in 0..INSET_PX.min(img.height()) {
        for u in 0..INSET_PX.min(img.width()) {
            let colour = if inner.contains(&u) && inner.contains(&v) {
                let sx = x0 + (u as f32 + 0.5) * side / INSET_PX as f32;
                let sy = y0 + (v as f32 + 0.5) * side / INSET_PX as f32;
                if (0.0..w).contains(&sx) && (0.0..h).contains(&sy) {
                    *source.get_pixel(sx as u32, sy as u32)
                } else {
                    Rgb(OUTSIDE)
                }
            } else {
                Rgb(WHITE)
            };
            img.put_pixel(u, v, colour);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The pixel loop `draw_box` was before it drew through imageproc: every column of the
    /// outline's rows and every row of its columns, clipped one pixel at a time.
    fn outline_by_loop(img: &mut RgbImage, b: &BoundingBox, colour: Colour) {
        let (w, h) = (i64::from(img.width()), i64::from(img.height()));
        let x0 = (b.cx - b.w / 2.0).floor() as i64 - 1;
        let x1 = (b.cx + b.w / 2.0).ceil() as i64;
        let y0 = (b.cy - b.h / 2.0).floor() as i64 - 1;
        let y1 = (b.cy + b.h / 2.0).ceil() as i64;
        let mut put = |x: i64, y: i64| {
            if (0..w).contains(&x) && (0..h).contains(&y) {
                img.put_pixel(x as u32, y as u32, Rgb(colour));
            }
        };
        for x in x0..=x1 {
            put(x, y0);
            put(x, y1);
        }
        for y in y0..=y1 {
            put(x0, y);
            put(x1, y);
        }
    }

    #[test]
    fn draw_box_gives_the_pixels_of_the_loop_it_replaced() {
        let mut rng = fsft_core::rng::XorShift64::new(7);
        for _ in 0..5000 {
            // Boxes inside, across the edges of and outside a 320×240 frame, 0.01 to 400 px.
            let b = BoundingBox {
                cx: (rng.next_f64() * 500.0 - 90.0) as f32,
                cy: (rng.next_f64() * 400.0 - 80.0) as f32,
                w: (rng.next_f64() * 400.0 + 0.01) as f32,
                h: (rng.next_f64() * 300.0 + 0.01) as f32,
            };
            let mut expected = RgbImage::new(320, 240);
            outline_by_loop(&mut expected, &b, [255, 0, 0]);
            let mut drawn = RgbImage::new(320, 240);
            draw_box(&mut drawn, &b, [255, 0, 0]);
            assert!(drawn == expected, "{b:?}");
        }
    }

    #[test]
    fn huge_and_invalid_boxes_are_quick_and_harmless() {
        let mut img = RgbImage::new(64, 48);
        let huge = BoundingBox {
            cx: 32.0,
            cy: 24.0,
            w: 1e30,
            h: 1e30,
        };
        draw_box(&mut img, &huge, [255, 0, 0]);
        assert!(
            img.pixels().all(|p| p.0 == [0, 0, 0]),
            "every edge is off the frame"
        );
        for b in [
            BoundingBox {
                w: f32::NAN,
                ..huge
            },
            BoundingBox {
                w: -4.0,
                h: 4.0,
                ..huge
            },
            BoundingBox {
                cx: f32::INFINITY,
                w: 4.0,
                h: 4.0,
                ..huge
            },
        ] {
            draw_box(&mut img, &b, [255, 0, 0]);
        }
        assert!(img.pixels().all(|p| p.0 == [0, 0, 0]));
    }

    #[test]
    fn inset_is_framed_and_clipped_to_a_small_frame() {
        let mut img = RgbImage::from_pixel(100, 80, Rgb([9, 9, 9]));
        let b = BoundingBox {
            cx: 50.0,
            cy: 40.0,
            w: 10.0,
            h: 10.0,
        };
        inset_zoom(&mut img, &b);
        assert_eq!(img.get_pixel(0, 79).0, WHITE, "the frame's left edge");
        assert_eq!(img.get_pixel(50, 40).0, [9, 9, 9], "magnified background");
        // 40 px of source over 240 px: inset pixel (2, 2) samples (30.1, 20.1).
        assert_eq!(img.get_pixel(2, 2).0, [9, 9, 9]);
        let mut corner = RgbImage::from_pixel(300, 300, Rgb([9, 9, 9]));
        inset_zoom(
            &mut corner,
            &BoundingBox {
                cx: 0.0,
                cy: 0.0,
                ..b
            },
        );
        assert_eq!(
            corner.get_pixel(10, 10).0,
            OUTSIDE,
            "left of and above the frame"
        );
        assert_eq!(corner.get_pixel(200, 200).0, [9, 9, 9]);
    }
}
