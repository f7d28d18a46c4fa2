//! Backgrounds as log-intensity textures that the camera's rotation slides across the sensor.
//!
//! A texture is [`TEXTURE_WIDTH`] pixels wide and wraps horizontally (a panorama, so any amount
//! of yaw is covered) and `sensor height + 2·TEXTURE_MARGIN_Y` tall (pitch beyond the margin
//! clamps). Each row is stored with the first `sensor width + 1` columns repeated at its end, so
//! that a frame's row is one contiguous span: sampling a shifted frame is a bilinear blend with
//! the same four weights for every pixel, which the compiler vectorises.
//!
//! Values are `ln(I + LOG_EPS)` of a linear intensity `I` in `[0, ~1.2]` (1 ≈ a bright day sky),
//! the quantity an event pixel's photoreceptor compares.
//!
//! - Sky: a vertical gradient with soft clouds (value noise, a few percent); backlit adds a sun
//!   glow; night is dark with faint stars.
//! - Urban: the sky above a skyline of buildings (random widths, heights and facade brightness)
//!   with window grids (dark by day, a share lit at night), and the ground below.

use crate::dvs::PixelRect;
use crate::rng::{Distributions, XorShift64, stream};
use crate::scenario::{Background, Illumination};

/// Width of every texture, pixels (a 90° panorama at the EVK4's focal length is 4937 px).
pub const TEXTURE_WIDTH: usize = 4096;
/// Rows above and below the sensor's view at zero pitch, pixels.
pub const TEXTURE_MARGIN_Y: usize = 400;
/// Offset inside the logarithm: the photoreceptor's dark floor, in units of a bright sky.
pub const LOG_EPS: f32 = 1e-3;

/// A log-intensity panorama.
#[derive(Clone, Debug)]
pub struct Texture {
    /// Rows, each `TEXTURE_WIDTH + view_width + 1` values (the tail repeats the head).
    rows: Vec<f32>,
    stride: usize,
    height: usize,
    view_width: usize,
    view_height: usize,
}

/// Linear intensities of one lighting.
struct Palette {
    sky_top: f64,
    sky_horizon: f64,
    cloud_contrast: f64,
    facade: (f64, f64),
    window_dark: (f64, f64),
    window_lit: (f64, f64),
    lit_share: f64,
    ground: (f64, f64),
    sun_glow: f64,
    stars: usize,
}

fn palette(illumination: Illumination) -> Palette {
    match illumination {
        Illumination::Day => Palette {
            sky_top: 0.55,
            sky_horizon: 0.85,
            cloud_contrast: 0.05,
            facade: (0.25, 0.5),
            window_dark: (0.17, 0.3),
            window_lit: (0.17, 0.3),
            lit_share: 0.0,
            ground: (0.22, 0.32),
            sun_glow: 0.0,
            stars: 0,
        },
        Illumination::Backlit => Palette {
            sky_top: 0.8,
            sky_horizon: 1.0,
            cloud_contrast: 0.03,
            facade: (0.06, 0.14),
            window_dark: (0.03, 0.06),
            window_lit: (0.03, 0.06),
            lit_share: 0.0,
            ground: (0.05, 0.08),
            sun_glow: 1.2,
            stars: 0,
        },
        Illumination::NightLightsOn | Illumination::NightLightsOff => Palette {
            sky_top: 0.006,
            sky_horizon: 0.02,
            cloud_contrast: 0.1,
            facade: (0.006, 0.012),
            window_dark: (0.004, 0.008),
            window_lit: (0.08, 0.3),
            lit_share: 0.15,
            ground: (0.006, 0.012),
            sun_glow: 0.0,
            stars: 300,
        },
    }
}

/// Smooth value noise in `[−1, 1]` on a grid of `cell` pixels (bilinear, smoothstep-eased).
struct ValueNoise {
    grid: Vec<f64>,
    cols: usize,
    rows: usize,
    cell: f64,
}

impl ValueNoise {
    fn new(rng: &mut XorShift64, width: usize, height: usize, cell: f64) -> Self {
        let cols = (width as f64 / cell).ceil() as usize + 2;
        let rows = (height as f64 / cell).ceil() as usize + 2;
        let grid = (0..cols * rows).map(|_| rng.uniform(-1.0, 1.0)).collect();
        Self {
            grid,
            cols,
            rows,
            cell,
        }
    }

    fn at(&self, x: f64, y: f64) -> f64 {
        let (gx, gy) = (x / self.cell, y / self.cell);
        let (ix, iy) = (gx.floor() as usize, gy.floor() as usize);
        let (fx, fy) = (gx.fract(), gy.fract());
        let (sx, sy) = (fx * fx * (3.0 - 2.0 * fx), fy * fy * (3.0 - 2.0 * fy));
        let g =
            |c: usize, r: usize| self.grid[(r.min(self.rows - 1)) * self.cols + (c % self.cols)];
        let top = g(ix, iy) * (1.0 - sx) + g(ix + 1, iy) * sx;
        let bottom = g(ix, iy + 1) * (1.0 - sx) + g(ix + 1, iy + 1) * sx;
        top * (1.0 - sy) + bottom * sy
    }
}

impl Texture {
    /// The texture for `background` under `illumination`, for a view of `view_width × view_height`.
    #[must_use]
    pub fn new(
        background: Background,
        illumination: Illumination,
        view_width: usize,
        view_height: usize,
        seed: u64,
    ) -> Self {
        let mut rng = stream(seed, "texture");
        let pal = palette(illumination);
        let height = view_height + 2 * TEXTURE_MARGIN_Y;
        let mut linear = vec![0f64; TEXTURE_WIDTH * height];
        // Sky everywhere first.
        let clouds = ValueNoise::new(&mut rng, TEXTURE_WIDTH, height, 160.0);
        let fine = ValueNoise::new(&mut rng, TEXTURE_WIDTH, height, 40.0);
        let sun = (
            rng.uniform(0.0, TEXTURE_WIDTH as f64),
            rng.uniform(0.2, 0.45) * height as f64,
        );
        let horizon = TEXTURE_MARGIN_Y as f64 + view_height as f64 * rng.uniform(0.55, 0.75);
        for y in 0..height {
            let up = (1.0 - y as f64 / horizon).clamp(0.0, 1.0);
            let base = pal.sky_horizon + (pal.sky_top - pal.sky_horizon) * up.sqrt();
            for x in 0..TEXTURE_WIDTH {
                let (xf, yf) = (x as f64, y as f64);
                let cloud =
                    1.0 + pal.cloud_contrast * (0.75 * clouds.at(xf, yf) + 0.25 * fine.at(xf, yf));
                let mut value = base * cloud;
                if pal.sun_glow > 0.0 {
                    let dx = (xf - sun.0)
                        .abs()
                        .min(TEXTURE_WIDTH as f64 - (xf - sun.0).abs());
                    let d2 = dx * dx + (yf - sun.1).powi(2);
                    value += pal.sun_glow * (-d2 / (2.0 * 260.0f64.powi(2))).exp();
                }
                linear[y * TEXTURE_WIDTH + x] = value;
            }
        }
        for _ in 0..pal.stars {
            let (x, y) = (
                rng.below(TEXTURE_WIDTH as u64) as usize,
                rng.below(horizon as u64) as usize,
            );
            linear[y * TEXTURE_WIDTH + x] += rng.uniform(0.02, 0.2);
        }
        if background == Background::Urban {
            draw_city(&mut linear, height, horizon, &pal, &mut rng);
        }
        let view = view_width + 1;
        let stride = TEXTURE_WIDTH + view;
        let mut rows = vec![0f32; stride * height];
        for y in 0..height {
            let src = &linear[y * TEXTURE_WIDTH..(y + 1) * TEXTURE_WIDTH];
            let dst = &mut rows[y * stride..(y + 1) * stride];
            for (x, v) in dst.iter_mut().enumerate() {
                *v = (src[x % TEXTURE_WIDTH] as f32 + LOG_EPS).ln();
            }
        }
        Self {
            rows,
            stride,
            height,
            view_width,
            view_height,
        }
    }

    /// The vertical shift [`Texture::render`] applies for `shift_y_px`: pitch beyond the
    /// texture's margin clamps.
    #[must_use]
    pub fn clamp_shift_y(&self, shift_y_px: f64) -> f64 {
        let margin = TEXTURE_MARGIN_Y as f64;
        (shift_y_px + margin).clamp(0.0, (self.height - self.view_height - 1) as f64) - margin
    }

    /// Fills `frame` (`view_width × view_height`, row-major) with the view shifted by `shift_px`:
    /// frame pixel `(x, y)` shows texture point `(x + shift.0, y + shift.1 + margin)`.
    ///
    /// # Panics
    /// When `frame` does not hold exactly one view.
    pub fn render(&self, shift_px: (f64, f64), frame: &mut [f32]) {
        assert_eq!(
            frame.len(),
            self.view_width * self.view_height,
            "frame size"
        );
        let (ix, iy, w) = self.sample_at(shift_px);
        let width = self.view_width;
        for (y, out) in frame.chunks_exact_mut(width).enumerate() {
            self.blend_row(ix, iy + y, w, out);
        }
    }

    /// As [`Texture::render`] for the pixels of `rect` only (the same values there).
    ///
    /// # Panics
    /// When `frame` does not hold exactly one view or `rect` does not fit it.
    pub fn render_rect(&self, shift_px: (f64, f64), rect: PixelRect, frame: &mut [f32]) {
        assert_eq!(
            frame.len(),
            self.view_width * self.view_height,
            "frame size"
        );
        assert!(
            rect.fits(self.view_width, self.view_height),
            "rect {rect:?}"
        );
        let (ix, iy, w) = self.sample_at(shift_px);
        let width = self.view_width;
        for y in rect.y0..rect.y1 {
            let out = &mut frame[y * width + rect.x0..y * width + rect.x1];
            self.blend_row(ix + rect.x0, iy + y, w, out);
        }
    }

    /// The texture column and row of frame pixel (0, 0) for `shift_px`, and the four bilinear
    /// weights (one set for every pixel).
    fn sample_at(&self, shift_px: (f64, f64)) -> (usize, usize, [f32; 4]) {
        let sx = shift_px.0.rem_euclid(TEXTURE_WIDTH as f64);
        let sy = (shift_px.1 + TEXTURE_MARGIN_Y as f64)
            .clamp(0.0, (self.height - self.view_height - 1) as f64);
        let (ix, iy) = (sx.floor() as usize, sy.floor() as usize);
        let (fx, fy) = ((sx - ix as f64) as f32, (sy - iy as f64) as f32);
        let ix = ix.min(TEXTURE_WIDTH - 1);
        (
            ix,
            iy,
            [
                (1.0 - fx) * (1.0 - fy),
                fx * (1.0 - fy),
                (1.0 - fx) * fy,
                fx * fy,
            ],
        )
    }

    /// Blends `out.len()` pixels of texture row `row` (and the next) from column `column`.
    fn blend_row(&self, column: usize, row: usize, w: [f32; 4], out: &mut [f32]) {
        let n = out.len();
        let r0 = &self.rows[row * self.stride + column..][..=n];
        let r1 = &self.rows[(row + 1) * self.stride + column..][..=n];
        let [w00, w10, w01, w11] = w;
        for x in 0..n {
            out[x] = w00 * r0[x] + w10 * r0[x + 1] + w01 * r1[x] + w11 * r1[x + 1];
        }
    }
}

/// Buildings along the whole panorama, their tops above the horizon line, windows in grids.
fn draw_city(linear: &mut [f64], height: usize, horizon: f64, pal: &Palette, rng: &mut XorShift64) {
    let ground_top = horizon as usize;
    let mut x0 = 0usize;
    while x0 < TEXTURE_WIDTH {
        let width = rng.uniform(40.0, 220.0) as usize;
        let top = (horizon - rng.uniform(40.0, 420.0)).max(0.0) as usize;
        let facade = rng.uniform(pal.facade.0, pal.facade.1);
        let (win_w, win_h) = (
            rng.uniform(5.0, 10.0) as usize,
            rng.uniform(7.0, 14.0) as usize,
        );
        let (gap_x, gap_y) = (
            win_w + rng.uniform(4.0, 10.0) as usize,
            win_h + rng.uniform(5.0, 12.0) as usize,
        );
        for y in top..ground_top.min(height) {
            for dx in 0..width {
                let x = (x0 + dx) % TEXTURE_WIDTH;
                linear[y * TEXTURE_WIDTH + x] = facade;
            }
        }
        // Windows: per window a state drawn once (lit or not at night, reflection by day).
        let mut wy = top + 6;
        while wy + win_h < ground_top.min(height) {
            let mut wx = 4;
            while wx + win_w + 4 < width {
                let lit = rng.next_f64() < pal.lit_share;
                let value = if lit {
                    rng.uniform(pal.window_lit.0, pal.window_lit.1)
                } else {
                    rng.uniform(pal.window_dark.0, pal.window_dark.1)
                };
                for y in wy..wy + win_h {
                    for dx in wx..wx + win_w {
                        linear[y * TEXTURE_WIDTH + (x0 + dx) % TEXTURE_WIDTH] = value;
                    }
                }
                wx += gap_x;
            }
            wy += gap_y;
        }
        x0 += width + rng.uniform(0.0, 30.0) as usize;
    }
    // Ground: streets and blocks as coarse noise.
    let blocks = ValueNoise::new(rng, TEXTURE_WIDTH, height, 24.0);
    for y in ground_top..height {
        for x in 0..TEXTURE_WIDTH {
            let n = 0.5 + 0.5 * blocks.at(x as f64, y as f64);
            linear[y * TEXTURE_WIDTH + x] = pal.ground.0 + (pal.ground.1 - pal.ground.0) * n;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn integer_shifts_reproduce_texture_rows_and_wrap() {
        let t = Texture::new(Background::Urban, Illumination::Day, 64, 32, 5);
        let mut a = vec![0f32; 64 * 32];
        let mut b = vec![0f32; 64 * 32];
        t.render((10.0, 3.0), &mut a);
        t.render((10.0 + TEXTURE_WIDTH as f64, 3.0), &mut b);
        assert_eq!(a, b, "the panorama wraps");
        t.render((11.0, 3.0), &mut b);
        assert_eq!(
            a[1..64],
            b[..63],
            "a one-pixel shift moves the view by one pixel"
        );
    }

    #[test]
    fn night_is_darker_than_day() {
        let day = Texture::new(Background::Sky, Illumination::Day, 32, 32, 1);
        let night = Texture::new(Background::Sky, Illumination::NightLightsOn, 32, 32, 1);
        let (mut a, mut b) = (vec![0f32; 1024], vec![0f32; 1024]);
        day.render((0.0, 0.0), &mut a);
        night.render((0.0, 0.0), &mut b);
        assert!(a.iter().sum::<f32>() > b.iter().sum::<f32>() + 1024.0 * 2.0);
    }

    #[test]
    fn a_rect_renders_the_values_of_the_whole_view() {
        let t = Texture::new(Background::Urban, Illumination::Day, 64, 32, 5);
        let (mut whole, mut part) = (vec![0f32; 64 * 32], vec![-1f32; 64 * 32]);
        let shift = (4091.3, -7.6);
        let rect = PixelRect {
            x0: 9,
            y0: 4,
            x1: 64,
            y1: 21,
        };
        t.render(shift, &mut whole);
        t.render_rect(shift, rect, &mut part);
        for y in 0..32 {
            for x in 0..64 {
                let (a, b) = (whole[y * 64 + x], part[y * 64 + x]);
                if rect.contains(x, y) {
                    assert_eq!(a.to_bits(), b.to_bits(), "({x}, {y})");
                } else {
                    assert_eq!(b.to_bits(), (-1f32).to_bits());
                }
            }
        }
    }
}
