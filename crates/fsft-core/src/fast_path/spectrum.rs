//! 2-D FFT magnitude spectra of square patches, and their normalized cross-correlation (the
//! paper's Eq. `ncc`).
//!
//! [`Fft2d`] plans one length-`N` complex FFT with rustfft at construction and owns its buffers
//! and scratch. The patch is real, so [`Fft2d::magnitude`] does half the work of a complex 2-D
//! FFT, in two passes of batched `process_with_scratch`:
//! - **rows, two at a time**: rows `2p` and `2p + 1` go in as the real and imaginary parts of one
//!   complex row, `z = a + i·b`; its FFT `Z` separates by Hermitian symmetry into
//!   `A(v) = (Z(v) + Z*(−v))/2` and `B(v) = (Z(v) − Z*(−v))/(2i)` (`⌈N/2⌉` row FFTs, not `N`);
//! - **columns, half of them**: the separated rows are written transposed, and only columns
//!   `v = 0 ..= N/2` are transformed; the spectrum of a real image has
//!   `|X(u, v)| = |X(−u, −v)|`, so the other columns' magnitudes are copies.
//!
//! The spectrum is left **transposed** (index `v·N + u`): every patch and template uses the same
//! layout, and the correlation does not care, so the transpose back is skipped
//! (`../shared/notes/crates-and-speed.md` §6.3).
//!
//! Correlation: `ρ = Σ (A − μ_A)(B − μ_B) / (‖A − μ_A‖·‖B − μ_B‖)`, in `[−1, 1]`; 0 when either
//! spectrum is constant (an empty patch). [`NormalizedSpectrum`] stores `(A − μ_A)/‖A − μ_A‖`
//! once so that each candidate costs one pass.

use std::sync::Arc;

use rustfft::num_complex::Complex32;
use rustfft::{Fft, FftPlanner};

/// A planned `N × N` forward FFT with its buffers.
pub struct Fft2d {
    n: usize,
    fft: Arc<dyn Fft<f32>>,
    buffer: Vec<Complex32>,
    transposed: Vec<Complex32>,
    scratch: Vec<Complex32>,
}

impl std::fmt::Debug for Fft2d {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Fft2d")
            .field("n", &self.n)
            .finish_non_exhaustive()
    }
}

impl Fft2d {
    /// Plans an `n × n` transform (any `n ≥ 1`; sizes `2^a·3^b` are fastest).
    #[must_use]
    pub fn new(n: usize) -> Self {
        let fft = FftPlanner::new().plan_fft_forward(n);
        let scratch = vec![Complex32::default(); fft.get_inplace_scratch_len()];
        Self {
            n,
            fft,
            buffer: vec![Complex32::default(); n * n],
            transposed: vec![Complex32::default(); n * n],
            scratch,
        }
    }

    /// Writes `|FFT2(image)|` (transposed layout, see the module docs) into `magnitude`.
    ///
    /// # Panics
    /// When `image` or `magnitude` is not `n²` long (a caller bug).
    pub fn magnitude(&mut self, image: &[f32], magnitude: &mut [f32]) {
        let n = self.n;
        assert_eq!(image.len(), n * n, "image size");
        assert_eq!(magnitude.len(), n * n, "spectrum size");
        let pairs = n.div_ceil(2);
        // Rows 2p and 2p + 1 as one complex row (an odd last row pairs with zeros).
        for (p, z) in self.buffer[..pairs * n].chunks_exact_mut(n).enumerate() {
            let a = &image[2 * p * n..(2 * p + 1) * n];
            if 2 * p + 1 < n {
                let b = &image[(2 * p + 1) * n..(2 * p + 2) * n];
                for ((z, &re), &im) in z.iter_mut().zip(a).zip(b) {
                    *z = Complex32::new(re, im);
                }
            } else {
                for (z, &re) in z.iter_mut().zip(a) {
                    *z = Complex32::new(re, 0.0);
                }
            }
        }
        self.fft
            .process_with_scratch(&mut self.buffer[..pairs * n], &mut self.scratch);
        // Separate each pair into its two rows' spectra, written transposed, columns 0..=n/2.
        let half = n / 2 + 1;
        for p in 0..pairs {
            let z = &self.buffer[p * n..(p + 1) * n];
            for v in 0..half {
                let (zv, zm) = (z[v], z[(n - v) % n].conj());
                // A = (Z(v) + Z*(−v))/2, B = −i·(Z(v) − Z*(−v))/2.
                let d = zv - zm;
                self.transposed[v * n + 2 * p] = (zv + zm) * 0.5;
                if 2 * p + 1 < n {
                    self.transposed[v * n + 2 * p + 1] = Complex32::new(d.im, -d.re) * 0.5;
                }
            }
        }
        self.fft
            .process_with_scratch(&mut self.transposed[..half * n], &mut self.scratch);
        for (m, c) in magnitude[..half * n]
            .iter_mut()
            .zip(&self.transposed[..half * n])
        {
            // `norm()` is `hypot`, careful about overflow and several times slower; patch values
            // are at most 1 and n² at most 512², far from overflowing.
            *m = c.norm_sqr().sqrt();
        }
        // The other columns: |X(u, v)| = |X(−u, −v)|.
        for v in half..n {
            let (done, rest) = magnitude.split_at_mut(v * n);
            let mirror = &done[(n - v) * n..(n - v + 1) * n];
            let row = &mut rest[..n];
            row[0] = mirror[0];
            for u in 1..n {
                row[u] = mirror[n - u];
            }
        }
    }
}

/// A spectrum made zero-mean and unit-norm, ready to correlate.
#[derive(Clone, Debug, PartialEq)]
pub struct NormalizedSpectrum {
    values: Vec<f32>,
    /// False when the spectrum was constant (nothing to correlate with).
    valid: bool,
}

impl NormalizedSpectrum {
    /// Room for `len` values.
    #[must_use]
    pub fn with_len(len: usize) -> Self {
        Self {
            values: vec![0.0; len],
            valid: false,
        }
    }

    /// Stores `(s − μ)/‖s − μ‖`.
    ///
    /// # Panics
    /// When `spectrum` has another length.
    pub fn set(&mut self, spectrum: &[f32]) {
        assert_eq!(spectrum.len(), self.values.len(), "spectrum size");
        let mean = lane_sum(spectrum) / spectrum.len() as f32;
        let (_, norm2) = centred_dot_and_norm2(spectrum, spectrum, mean);
        let norm = norm2.sqrt();
        self.valid = norm > f32::EPSILON * spectrum.len() as f32;
        let scale = if self.valid { 1.0 / norm } else { 0.0 };
        for (o, v) in self.values.iter_mut().zip(spectrum) {
            *o = (v - mean) * scale;
        }
    }

    /// Forgets the stored spectrum (it correlates to 0 until set again).
    pub fn clear(&mut self) {
        self.values.fill(0.0);
        self.valid = false;
    }

    /// Whether the stored spectrum can be correlated.
    #[must_use]
    pub fn is_valid(&self) -> bool {
        self.valid
    }

    /// `ρ` between this spectrum and `other` (raw magnitudes), in `[−1, 1]`; 0 when either is
    /// constant.
    ///
    /// # Panics
    /// When `other` has another length.
    #[must_use]
    pub fn correlate(&self, other: &[f32]) -> f32 {
        assert_eq!(other.len(), self.values.len(), "spectrum size");
        if !self.valid {
            return 0.0;
        }
        let mean = lane_sum(other) / other.len() as f32;
        let (dot, norm2) = centred_dot_and_norm2(&self.values, other, mean);
        if norm2 <= f32::EPSILON * other.len() as f32 {
            return 0.0;
        }
        (dot / norm2.sqrt()).clamp(-1.0, 1.0)
    }
}

/// Accumulator lanes of the reductions below: independent partial sums that the compiler keeps
/// in one SIMD register, where a single running `f32` sum is a chain of dependent additions
/// (about four cycles each; the correlation of every candidate is three such sums over `N²`).
const LANES: usize = 8;

/// `Σ values`, summed in [`LANES`] partial sums.
fn lane_sum(values: &[f32]) -> f32 {
    let mut acc = [0.0f32; LANES];
    let (chunks, rest) = values.as_chunks::<LANES>();
    for chunk in chunks {
        for (a, v) in acc.iter_mut().zip(chunk) {
            *a += v;
        }
    }
    acc.iter().sum::<f32>() + rest.iter().sum::<f32>()
}

/// `(Σ t·(v − mean), Σ (v − mean)²)` over `t` and `v` (of equal lengths), in [`LANES`] partial
/// sums.
fn centred_dot_and_norm2(t: &[f32], v: &[f32], mean: f32) -> (f32, f32) {
    let (mut dot, mut norm2) = ([0.0f32; LANES], [0.0f32; LANES]);
    let (t_chunks, t_rest) = t.as_chunks::<LANES>();
    let (v_chunks, v_rest) = v.as_chunks::<LANES>();
    for (tc, vc) in t_chunks.iter().zip(v_chunks) {
        for k in 0..LANES {
            let d = vc[k] - mean;
            dot[k] += tc[k] * d;
            norm2[k] += d * d;
        }
    }
    let (mut dot_rest, mut norm2_rest) = (0.0f32, 0.0f32);
    for (&tk, &vk) in t_rest.iter().zip(v_rest) {
        let d = vk - mean;
        dot_rest += tk * d;
        norm2_rest += d * d;
    }
    (
        dot.iter().sum::<f32>() + dot_rest,
        norm2.iter().sum::<f32>() + norm2_rest,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The naive O(N⁴) 2-D DFT magnitude, in the same transposed layout.
    fn naive_magnitude(image: &[f32], n: usize) -> Vec<f32> {
        let mut out = vec![0.0; n * n];
        for u in 0..n {
            for v in 0..n {
                let (mut re, mut im) = (0.0f64, 0.0f64);
                for r in 0..n {
                    for c in 0..n {
                        let phase = -std::f64::consts::TAU * ((u * r + v * c) as f64) / n as f64;
                        re += f64::from(image[r * n + c]) * phase.cos();
                        im += f64::from(image[r * n + c]) * phase.sin();
                    }
                }
                // Row index r pairs with frequency u; the layout is transposed: v·N + u.
                out[v * n + u] = re.hypot(im) as f32;
            }
        }
        out
    }

    fn pseudo_random_image(n: usize, seed: u32) -> Vec<f32> {
        let mut s = seed;
        (0..n * n)
            .map(|_| {
                s = s.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
                (s >> 24) as f32 / 255.0
            })
            .collect()
    }

    #[test]
    fn fft_matches_the_naive_dft() {
        for n in [1, 2, 3, 8, 9, 12, 15, 16] {
            let image = pseudo_random_image(n, n as u32);
            let mut fft = Fft2d::new(n);
            let mut fast = vec![0.0; n * n];
            fft.magnitude(&image, &mut fast);
            let slow = naive_magnitude(&image, n);
            for (a, b) in fast.iter().zip(&slow) {
                assert!((a - b).abs() < 1e-3 * b.abs().max(1.0), "n {n}: {a} vs {b}");
            }
        }
    }

    #[test]
    fn a_spectrum_correlates_perfectly_with_itself_and_with_its_circular_shift() {
        let n = 16;
        let image = pseudo_random_image(n, 7);
        let mut shifted = vec![0.0; n * n];
        for r in 0..n {
            for c in 0..n {
                shifted[((r + 3) % n) * n + (c + 5) % n] = image[r * n + c];
            }
        }
        let mut fft = Fft2d::new(n);
        let (mut a, mut b) = (vec![0.0; n * n], vec![0.0; n * n]);
        fft.magnitude(&image, &mut a);
        fft.magnitude(&shifted, &mut b);
        let mut template = NormalizedSpectrum::with_len(n * n);
        template.set(&a);
        assert!((template.correlate(&a) - 1.0).abs() < 1e-5);
        assert!(
            (template.correlate(&b) - 1.0).abs() < 1e-4,
            "magnitude spectra ignore circular shifts"
        );
        let other = pseudo_random_image(n, 99);
        let mut c = vec![0.0; n * n];
        fft.magnitude(&other, &mut c);
        assert!(template.correlate(&c) < 0.99);
    }

    #[test]
    fn empty_patches_correlate_to_zero() {
        let n = 8;
        let mut template = NormalizedSpectrum::with_len(n * n);
        template.set(&vec![0.0; n * n]);
        assert!(!template.is_valid());
        assert!(template.correlate(&vec![1.0; n * n]).abs() < f32::EPSILON);
    }
}
