//! Separable Gaussian smoothing: `out = G_σ * input`, the kernel `exp(−k²/2σ²)` sampled at
//! integer offsets `|k| ≤ ⌈3σ⌉` and normalised to sum 1 (OpenCV's `cv2.GaussianBlur` samples
//! the same kernel but to `|k| ≤ ⌈4σ⌉` for `f32` images, so the two differ by the tails, under
//! 0.3% of the mass). Border policy: reflect-101, OpenCV's default. A horizontal pass into the
//! scratch, then a vertical pass into `out`: O(width·height·σ).
//!
//! Both passes compute 16 outputs at a time with the taps accumulated in registers (one
//! load per tap and a single store, where folding tap by tap over a whole row loads and stores
//! the row once per tap). Each row is first copied into a line padded by reflection, so the
//! border pixels take the same path as the interior. The sums run over the taps in order, as a
//! direct convolution would.

use crate::image::Image;
use crate::imgproc::reflect101;

/// The largest kernel radius a [`GaussianScratch`] holds, px.
pub const MAX_RADIUS: usize = 32;

/// Outputs computed at a time (two AVX registers of `f32`).
const BLOCK: usize = 16;

/// Buffers for [`gaussian_blur`]: the kernel, a padded line and the intermediate plane.
#[derive(Clone, Debug)]
pub struct GaussianScratch {
    kernel: Vec<f32>,
    line: Vec<f32>,
    rows: Image<f32>,
}

impl GaussianScratch {
    /// Buffers for images of up to `width × height` (rows wider than `width`, in a plane
    /// reshaped to fewer rows, take a slower path).
    #[must_use]
    pub fn new(width: usize, height: usize) -> Self {
        Self {
            kernel: Vec::with_capacity(2 * MAX_RADIUS + 1),
            line: vec![0.0; width + 2 * MAX_RADIUS],
            rows: Image::new(width, height),
        }
    }
}

/// The kernel radius used for `sigma`, px: `⌈3σ⌉`, at most [`MAX_RADIUS`].
#[must_use]
pub fn radius(sigma: f32) -> usize {
    ((3.0 * sigma).ceil().max(0.0) as usize).min(MAX_RADIUS)
}

/// `out[x] = Σ_k kernel[k] · source(k)[x]` for every `x`, where `source(k)` is a slice at least
/// as long as `out`: [`BLOCK`] outputs at a time, taps in order.
#[inline]
fn weighted_sum<'a>(kernel: &[f32], source: impl Fn(usize) -> &'a [f32], out: &mut [f32]) {
    let mut blocks = out.chunks_exact_mut(BLOCK);
    let mut x = 0;
    for block in &mut blocks {
        let mut acc = [0.0f32; BLOCK];
        for (k, &g) in kernel.iter().enumerate() {
            let src: &[f32; BLOCK] = source(k)[x..x + BLOCK].try_into().expect("a block");
            for (a, &v) in acc.iter_mut().zip(src) {
                *a += g * v;
            }
        }
        block.copy_from_slice(&acc);
        x += BLOCK;
    }
    for (i, o) in blocks.into_remainder().iter_mut().enumerate() {
        let mut acc = 0.0f32;
        for (k, &g) in kernel.iter().enumerate() {
            acc += g * source(k)[x + i];
        }
        *o = acc;
    }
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
    // Horizontal: each row padded by reflection, then `rows[x] = Σ_k g_k · padded[x + k]`.
    for (line, out_row) in src.chunks_exact(w).zip(rows.chunks_exact_mut(w)) {
        if let Some(padded) = scratch.line.get_mut(..w + 2 * r) {
            for (i, p) in padded.iter_mut().enumerate() {
                *p = if (r..r + w).contains(&i) {
                    line[i - r]
                } else {
                    line[reflect101(i as isize - r as isize, w)]
                };
            }
            let padded = &*padded;
            weighted_sum(kernel, |k| &padded[k..], out_row);
        } else {
            // A row wider than the scratch was built for: reflect tap by tap.
            for (x, o) in out_row.iter_mut().enumerate() {
                let mut acc = 0.0f32;
                for (k, &g) in kernel.iter().enumerate() {
                    acc += g * line[reflect101(x as isize + k as isize - r as isize, w)];
                }
                *o = acc;
            }
        }
    }
    // Vertical: `out[y] = Σ_k g_k · rows[reflect(y + k − r)]`.
    let rows = &*rows;
    let dst = out.as_mut_slice();
    let mut starts = [0usize; 2 * MAX_RADIUS + 1];
    for (y, out_row) in dst.chunks_exact_mut(w).enumerate() {
        for (k, start) in starts[..kernel.len()].iter_mut().enumerate() {
            *start = reflect101(y as isize + k as isize - r as isize, h) * w;
        }
        weighted_sum(kernel, |k| &rows[starts[k]..starts[k] + w], out_row);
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

    /// The definition: the 2-D sum over the separable kernel, borders by reflect-101.
    fn direct(input: &Image<f32>, sigma: f32) -> Image<f32> {
        let (w, h) = (input.width(), input.height());
        let r = radius(sigma) as isize;
        let g: Vec<f64> = (-r..=r)
            .map(|d| (-(d * d) as f64 / (2.0 * f64::from(sigma).powi(2))).exp())
            .collect();
        let total: f64 = g.iter().sum();
        let mut out = Image::new(w, h);
        for y in 0..h {
            for x in 0..w {
                let mut acc = 0.0f64;
                for (i, gy) in g.iter().enumerate() {
                    for (j, gx) in g.iter().enumerate() {
                        let sy = reflect101(y as isize + i as isize - r, h);
                        let sx = reflect101(x as isize + j as isize - r, w);
                        acc += gy * gx * f64::from(input.at(sx, sy));
                    }
                }
                out.set(x, y, (acc / (total * total)) as f32);
            }
        }
        out
    }

    #[test]
    fn matches_the_direct_convolution_at_every_size_and_border() {
        let mut state = 0x1234_5678_u32;
        // Narrower than the kernel, around the block size, and a plane reshaped wider than the
        // scratch was built for (the tap-by-tap path).
        for (w, h, sigma) in [
            (1, 1, 1.0),
            (2, 3, 1.5),
            (5, 4, 1.5),
            (16, 9, 1.5),
            (37, 21, 2.0),
            (100, 2, 1.5),
        ] {
            let mut input = Image::new(w, h);
            for y in 0..h {
                for x in 0..w {
                    state = state.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
                    input.set(x, y, (state >> 24) as f32 / 16.0);
                }
            }
            let expected = direct(&input, sigma);
            for (sw, sh) in [(w, h), (1, w * h)] {
                let mut scratch = GaussianScratch::new(sw, sh);
                let mut out = Image::new(w, h);
                gaussian_blur(&input, sigma, &mut out, &mut scratch);
                for (a, b) in out.as_slice().iter().zip(expected.as_slice()) {
                    assert!(
                        (a - b).abs() < 1e-5 * b.abs().max(1.0),
                        "{w}x{h}: {a} vs {b}"
                    );
                }
            }
        }
    }
}
