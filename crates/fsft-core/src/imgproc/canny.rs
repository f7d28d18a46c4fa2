//! Canny edges (Canny 1986; OpenCV `cv2.Canny` with `L2gradient=True` on Scharr derivatives):
//!
//! 1. Scharr derivatives (reflect-101 border) and the L2 gradient magnitude;
//! 2. non-maximum suppression along the gradient direction quantised to 0°, 45°, 90° or 135°
//!    (`tan 22.5° ≈ 0.4142` splits the bins); a pixel survives when its magnitude exceeds the
//!    neighbour before it and is at least the one after it, so a plateau keeps one pixel;
//! 3. hysteresis: pixels above `high` are edges, pixels above `low` that connect to one through
//!    8-neighbours too. The stack is reserved to the pixel count; each pixel is pushed at most
//!    once (it is marked when pushed), so it never grows.
//!
//! Output: 255 on edges, 0 elsewhere. Thresholds are on the Scharr magnitude (a unit step edge
//! has magnitude 16). The result does not depend on visiting order: hysteresis computes the
//! connected components of the candidates that contain a strong pixel.

use crate::image::Image;
use crate::imgproc::scharr::{gradient_magnitude, scharr};

/// Mark of a pixel above `low` that survived suppression, before hysteresis.
const CANDIDATE: u8 = 1;
/// Mark of an edge pixel (the output value).
const EDGE: u8 = 255;

/// `tan(22.5°)`, the direction bin boundary.
const TAN_22_5: f32 = 0.414_213_57;

/// Buffers for [`canny`], sized once for an image.
#[derive(Clone, Debug)]
pub struct CannyScratch {
    dx: Image<f32>,
    dy: Image<f32>,
    magnitude: Image<f32>,
    stack: Vec<usize>,
}

impl CannyScratch {
    /// Buffers for `width × height` images.
    #[must_use]
    pub fn new(width: usize, height: usize) -> Self {
        Self {
            dx: Image::new(width, height),
            dy: Image::new(width, height),
            magnitude: Image::new(width, height),
            stack: Vec::with_capacity(width * height),
        }
    }

    /// Resizes the buffers to `width × height` within what [`CannyScratch::new`] allocated.
    ///
    /// # Panics
    /// When `width × height` exceeds it.
    pub fn reshape(&mut self, width: usize, height: usize) {
        self.dx.reshape(width, height);
        self.dy.reshape(width, height);
        self.magnitude.reshape(width, height);
    }

    /// The gradient magnitude of the last call (for callers that also want it).
    #[must_use]
    pub fn magnitude(&self) -> &Image<f32> {
        &self.magnitude
    }
}

/// Writes the Canny edges of `input` into `edges`.
///
/// # Panics
/// When `edges` or the scratch has another size than `input`, or when `low > high` or either
/// threshold is NaN (caller bugs: configurations are validated before).
pub fn canny(
    input: &Image<f32>,
    low: f32,
    high: f32,
    edges: &mut Image<u8>,
    scratch: &mut CannyScratch,
) {
    assert!(
        input.same_size(edges) && input.same_size(&scratch.magnitude),
        "canny: image sizes differ"
    );
    scharr(input, &mut scratch.dx, &mut scratch.dy);
    gradient_magnitude(&scratch.dx, &scratch.dy, &mut scratch.magnitude);
    let CannyScratch {
        dx,
        dy,
        magnitude,
        stack,
    } = scratch;
    suppress_and_link(dx, dy, magnitude, low, high, edges, stack);
}

/// Steps 2 and 3 of [`canny`] on Scharr derivatives the caller already has (`dx`, `dy` and
/// their magnitude, as [`scharr`] and [`gradient_magnitude`] give them): the same edges,
/// without computing the gradient twice. `scratch` lends its stack only.
///
/// # Panics
/// As [`canny`].
pub fn canny_from_gradients(
    dx: &Image<f32>,
    dy: &Image<f32>,
    magnitude: &Image<f32>,
    low: f32,
    high: f32,
    edges: &mut Image<u8>,
    scratch: &mut CannyScratch,
) {
    assert!(
        dx.same_size(dy) && dx.same_size(magnitude) && dx.same_size(edges),
        "canny: image sizes differ"
    );
    suppress_and_link(dx, dy, magnitude, low, high, edges, &mut scratch.stack);
}

/// Non-maximum suppression and hysteresis.
fn suppress_and_link(
    dx: &Image<f32>,
    dy: &Image<f32>,
    magnitude: &Image<f32>,
    low: f32,
    high: f32,
    edges: &mut Image<u8>,
    stack: &mut Vec<usize>,
) {
    assert!(
        low <= high,
        "canny: thresholds reversed or NaN ({low} > {high})"
    );
    assert!(
        stack.capacity() >= dx.as_slice().len(),
        "canny: scratch too small"
    );
    let (w, h) = (dx.width(), dx.height());
    edges.fill(0);
    let mag = magnitude.as_slice();
    // Candidates (non-maxima suppressed, above low) marked CANDIDATE; strong ones pushed.
    let out = edges.as_mut_slice();
    stack.clear();
    for y in 1..h.saturating_sub(1) {
        for x in 1..w.saturating_sub(1) {
            let i = y * w + x;
            let m = mag[i];
            if m <= low {
                continue;
            }
            let (gx, gy) = (dx.as_slice()[i], dy.as_slice()[i]);
            let (ax, ay) = (gx.abs(), gy.abs());
            let (before, after) = if ay <= TAN_22_5 * ax {
                (mag[i - 1], mag[i + 1])
            } else if ax <= TAN_22_5 * ay {
                (mag[i - w], mag[i + w])
            } else if (gx > 0.0) == (gy > 0.0) {
                (mag[i - w - 1], mag[i + w + 1])
            } else {
                (mag[i - w + 1], mag[i + w - 1])
            };
            if m > before && m >= after {
                if m > high {
                    out[i] = EDGE;
                    debug_assert!(stack.len() < stack.capacity());
                    stack.push(i);
                } else {
                    out[i] = CANDIDATE;
                }
            }
        }
    }
    // Hysteresis: grow edges into 8-connected candidates. Each pixel is pushed once: when it
    // turns from CANDIDATE (or strong) to EDGE.
    while let Some(i) = stack.pop() {
        let (x, y) = (i % w, i / w);
        for ny in y.saturating_sub(1)..=(y + 1).min(h - 1) {
            for nx in x.saturating_sub(1)..=(x + 1).min(w - 1) {
                let j = ny * w + nx;
                if out[j] == CANDIDATE {
                    out[j] = EDGE;
                    debug_assert!(stack.len() < stack.capacity());
                    stack.push(j);
                }
            }
        }
    }
    for v in out.iter_mut() {
        if *v == CANDIDATE {
            *v = 0;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn from_gradients_gives_the_same_edges() {
        let img = disc(32, 9.0);
        let (mut a, mut b) = (Image::new(32, 32), Image::new(32, 32));
        let mut scratch = CannyScratch::new(32, 32);
        canny(&img, 4.0, 10.0, &mut a, &mut scratch);
        let (mut dx, mut dy, mut m) = (Image::new(32, 32), Image::new(32, 32), Image::new(32, 32));
        scharr(&img, &mut dx, &mut dy);
        gradient_magnitude(&dx, &dy, &mut m);
        canny_from_gradients(&dx, &dy, &m, 4.0, 10.0, &mut b, &mut scratch);
        assert_eq!(a, b);
        assert!(a.as_slice().iter().any(|&v| v != 0));
    }

    fn disc(n: usize, r: f32) -> Image<f32> {
        let mut img = Image::new(n, n);
        let c = n as f32 / 2.0;
        for y in 0..n {
            for x in 0..n {
                let d = (x as f32 + 0.5 - c).hypot(y as f32 + 0.5 - c);
                img.set(x, y, (r - d + 0.5).clamp(0.0, 1.0));
            }
        }
        img
    }

    #[test]
    fn constant_image_no_edges() {
        let input = Image::from_rows(&[[0.7f32; 10]; 10]);
        let mut edges = Image::new(10, 10);
        canny(&input, 1.0, 3.0, &mut edges, &mut CannyScratch::new(10, 10));
        assert!(edges.as_slice().iter().all(|&v| v == 0));
    }

    #[test]
    fn a_disc_gives_a_closed_thin_contour() {
        let n = 40;
        let input = disc(n, 12.0);
        let mut edges = Image::new(n, n);
        canny(&input, 2.0, 6.0, &mut edges, &mut CannyScratch::new(n, n));
        let on: Vec<(usize, usize)> = (0..n * n)
            .filter(|&i| edges.as_slice()[i] == 255)
            .map(|i| (i % n, i / n))
            .collect();
        assert!(on.len() > 50, "{} edge pixels", on.len());
        assert!(edges.as_slice().iter().all(|&v| v == 0 || v == 255));
        let c = n as f32 / 2.0;
        for &(x, y) in &on {
            let d = (x as f32 + 0.5 - c).hypot(y as f32 + 0.5 - c);
            assert!(
                (d - 12.0).abs() < 1.6,
                "edge at ({x}, {y}) is {d} from the centre"
            );
        }
        // Closed: every edge pixel has at least two 8-neighbours on the contour.
        let is_on = |x: isize, y: isize| {
            x >= 0
                && y >= 0
                && (x as usize) < n
                && (y as usize) < n
                && edges.at(x as usize, y as usize) == 255
        };
        for &(x, y) in &on {
            let neighbours = (-1..=1)
                .flat_map(|dy| (-1..=1).map(move |dx| (dx, dy)))
                .filter(|&(dx, dy)| (dx, dy) != (0, 0) && is_on(x as isize + dx, y as isize + dy))
                .count();
            assert!(neighbours >= 2, "({x}, {y}) has {neighbours} neighbours");
        }
        // Thin: no 2×2 block fully on.
        for y in 0..n - 1 {
            for x in 0..n - 1 {
                let block = [(x, y), (x + 1, y), (x, y + 1), (x + 1, y + 1)]
                    .iter()
                    .filter(|&&(a, b)| edges.at(a, b) == 255)
                    .count();
                assert!(block < 4, "thick at ({x}, {y})");
            }
        }
    }

    #[test]
    #[should_panic(expected = "thresholds reversed")]
    fn reversed_thresholds_rejected() {
        let input = Image::<f32>::new(5, 5);
        canny(
            &input,
            5.0,
            1.0,
            &mut Image::new(5, 5),
            &mut CannyScratch::new(5, 5),
        );
    }
}
