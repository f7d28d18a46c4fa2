//! Separable Gaussian smoothing: `out = G_σ * input`, the kernel `exp(−k²/2σ²)` sampled at
//! integer offsets `|k| ≤ ⌈3σ⌉` and normalised to sum 1 (OpenCV's `cv2.GaussianBlur` samples
//! the same kernel but to `|k| ≤ ⌈4σ⌉` for `f32` images, so the two differ by the tails, under
//! 0.3% of the mass). Border policy: reflect-101, OpenCV's default. A horizontal pass into the
//! scratch, then a vertical pass into `out`: O(width·height·σ).

use crate::image::Image;
use crate::imgproc::{filter_rows, reflect101};

/// The largest kernel radius a [`GaussianScratch`] holds, px.
pub const MAX_RADIUS: usize = 32;

/// Buffers for [`gaussian_blur`]: the kernel and the intermediate plane.
#[derive(Clone, Debug)]
pub struct GaussianScratch {
    kernel: Vec<f32>,
    rows: Image<f32>,
}

impl GaussianScratch {
    /// Buffers for images of up to `width × height`.
    #[must_use]
    pub fn new(width: usize, height: usize) -> Self {
        Self {
            kernel: Vec::with_capacity(2 * MAX_RADIUS + 1),
            rows: Image::new(width, height),
        }
    }
}

/// The kernel radius used for `sigma`, px: `⌈3σ⌉`, at most [`MAX_RADIUS`].
#[must_use]
pub fn radius(sigma: f32) -> usize {
    ((3.0 * sigma).ceil().max(0.0) as usize).min(MAX_RADIUS)
}

/// Writes `input` smoothed by a Gaussian of standard deviation `sigma` (px) into `out`.
/// `sigma ≤ 0` copies.
///
/// # Panics
/// When the images differ in size, the scratch is smaller than them, or `sigma` is NaN.
pub fn gaussian_blur(
    input: &Image<f32>,
    sigma: f32,
    out: &mut Image<f32>,
    scratch: &mut GaussianScratch,
) {
    assert!(input.same_size(out), "gaussian_blur: image sizes differ");
    assert!(!sigma.is_nan(), "gaussian_blur: sigma is NaN");
    let (w, h) = (input.width(), input.height());
    if sigma <= 0.0 || w == 0 || h == 0 {
        out.as_mut_slice().copy_from_slice(input.as_slice());
        return;
    }
    let r = radius(sigma);
    scratch.kernel.clear();
    let two_var = 2.0 * sigma * sigma;
    for k in 0..=2 * r {
        let d = k as f32 - r as f32;
        scratch.kernel.push((-d * d / two_var).exp());
    }
    let sum: f32 = scratch.kernel.iter().sum();
    scratch.kernel.iter_mut().for_each(|v| *v /= sum);
    let kernel = &scratch.kernel;
    scratch.rows.reshape(w, h);
    let src = input.as_slice();
    let rows = scratch.rows.as_mut_slice();
    filter_rows(
        src,
        rows,
        w,
        r,
        0.0,
        |k, out, line| {
            let g = kernel[k];
            for (o, &v) in out.iter_mut().zip(line) {
                *o += g * v;
            }
        },
        |line, x| {
            kernel
                .iter()
                .enumerate()
                .map(|(k, g)| g * line[reflect101(x as isize + k as isize - r as isize, w)])
                .sum()
        },
    );
    let dst = out.as_mut_slice();
    for y in 0..h {
        let row = &mut dst[y * w..(y + 1) * w];
        row.fill(0.0);
        for (k, &g) in kernel.iter().enumerate() {
            let sy = reflect101(y as isize + k as isize - r as isize, h);
            for (o, &v) in row.iter_mut().zip(&rows[sy * w..(sy + 1) * w]) {
                *o += g * v;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_impulse_becomes_the_normalised_kernel() {
        let mut input = Image::new(21, 21);
        input.set(10, 10, 1.0);
        let mut out = Image::new(21, 21);
        let mut scratch = GaussianScratch::new(21, 21);
        gaussian_blur(&input, 1.5, &mut out, &mut scratch);
        let total: f32 = out.as_slice().iter().sum();
        assert!((total - 1.0).abs() < 1e-5, "mass {total}");
        // Separable and symmetric: the value falls off as exp(-d²/2σ²) along both axes.
        let c = out.at(10, 10);
        let ratio = out.at(12, 10) / c;
        assert!((ratio - (-4.0f32 / 4.5).exp()).abs() < 1e-4, "{ratio}");
        assert!((out.at(10, 12) - out.at(12, 10)).abs() < 1e-7);
        assert!((out.at(8, 9) - out.at(12, 11)).abs() < 1e-7);
    }

    #[test]
    fn a_constant_image_is_unchanged() {
        let input = Image::from_rows(&[[3.0f32; 7]; 6]);
        let mut out = Image::new(7, 6);
        let mut scratch = GaussianScratch::new(7, 6);
        gaussian_blur(&input, 2.0, &mut out, &mut scratch);
        assert!(out.as_slice().iter().all(|&v| (v - 3.0).abs() < 1e-5));
        gaussian_blur(&input, 0.0, &mut out, &mut scratch);
        assert_eq!(out, input);
    }
}
