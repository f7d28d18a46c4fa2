//! Candidate patches cut from the region image (step 5 of the fast pathway): `n × n` samples,
//! one per pixel or the mean of a `bin × bin` block when the patch is wider than
//! `max_fft_size`, each weighted by the spectral window (apodisation) before the FFT.
//! Parts of a patch outside the region are off.

use crate::config::SpectralWindow;
use crate::fast_path::region_image::RegionImage;

/// The patch geometry and its apodisation weights.
#[derive(Clone, Debug)]
pub(crate) struct PatchSampler {
    /// Samples per side.
    n: usize,
    /// Separable window weights, row-major `n²`.
    apodisation: Vec<f32>,
}

impl PatchSampler {
    /// `n × n` patches weighted by `window` (allocates the weights).
    pub(crate) fn new(n: usize, window: SpectralWindow) -> Self {
        Self {
            n,
            apodisation: apodisation(n, window),
        }
    }

    /// Samples per side.
    pub(crate) fn samples(&self) -> usize {
        self.n
    }

    /// The region pixel at the top-left corner of the patch centred at `center + delta` in the
    /// region centred at `center` (the patch covers `n·bin` pixels a side).
    fn corner(&self, region: &RegionImage, center: (f32, f32), delta: (f32, f32)) -> (i32, i32) {
        let (x0, y0) = region.origin(center);
        let half = (self.n * region.bin()) as f32 / 2.0;
        (
            (center.0 + delta.0 - half).round() as i32 - x0,
            (center.1 + delta.1 - half).round() as i32 - y0,
        )
    }

    /// Writes the apodised patch centred at `center + delta` of the region centred at `center`
    /// into `out` (`n²`); returns the number of on pixels it covers.
    pub(crate) fn extract(
        &self,
        region: &RegionImage,
        center: (f32, f32),
        delta: (f32, f32),
        out: &mut [f32],
    ) -> usize {
        if region.bin() > 1 {
            return self.extract_binned(region, center, delta, out);
        }
        let (side, n) = (region.side(), self.n);
        let pixels = region.pixels();
        let (px, py) = self.corner(region, center, delta);
        // Columns of the patch that fall inside the region: [c0, c1).
        let c0 = (-px).clamp(0, n as i32) as usize;
        let c1 = (side as i32 - px).clamp(0, n as i32) as usize;
        let mut count = 0;
        for r in 0..n {
            let out = &mut out[r * n..(r + 1) * n];
            let ry = py + r as i32;
            if ry < 0 || ry as usize >= side || c0 >= c1 {
                out.fill(0.0);
                continue;
            }
            out[..c0].fill(0.0);
            out[c1..].fill(0.0);
            let src_start = (ry as usize) * side + (px + c0 as i32) as usize;
            let src = &pixels[src_start..src_start + (c1 - c0)];
            let weights = &self.apodisation[r * n + c0..r * n + c1];
            for ((o, &on), &w) in out[c0..c1].iter_mut().zip(src).zip(weights) {
                *o = on * w;
                count += usize::from(on > 0.0);
            }
        }
        count
    }

    /// [`Self::extract`] on the coarse grid: patch sample `(r, c)` is the mean of the
    /// `bin × bin` block of the region at `(c·bin, r·bin)` from the patch's top-left corner.
    /// Samples whose block starts outside the region are off. Returns the on pixels covered.
    fn extract_binned(
        &self,
        region: &RegionImage,
        center: (f32, f32),
        delta: (f32, f32),
        out: &mut [f32],
    ) -> usize {
        let (side, n, bin) = (region.side(), self.n, region.bin());
        let sums = region.block_sums();
        let (px, py) = self.corner(region, center, delta);
        let inv = 1.0 / (bin * bin) as f32;
        let mut covered = 0.0f32;
        for r in 0..n {
            let out = &mut out[r * n..(r + 1) * n];
            let weights = &self.apodisation[r * n..(r + 1) * n];
            let ry = py + (r * bin) as i32;
            if ry < 0 || ry as usize >= side {
                out.fill(0.0);
                continue;
            }
            let row = &sums[ry as usize * side..(ry as usize + 1) * side];
            for (c, (o, &w)) in out.iter_mut().zip(weights).enumerate() {
                let rx = px + (c * bin) as i32;
                let sum = if rx >= 0 && (rx as usize) < side {
                    row[rx as usize]
                } else {
                    0.0
                };
                covered += sum;
                *o = sum * inv * w;
            }
        }
        covered as usize
    }
}

/// Separable window weights for an `n × n` patch.
fn apodisation(n: usize, window: SpectralWindow) -> Vec<f32> {
    let w1: Vec<f32> = (0..n)
        .map(|i| match window {
            SpectralWindow::None => 1.0,
            SpectralWindow::Hann => {
                let x = (i as f32 + 0.5) / n as f32;
                (std::f32::consts::PI * x).sin().powi(2)
            }
        })
        .collect();
    let mut out = vec![0.0; n * n];
    for r in 0..n {
        for c in 0..n {
            out[r * n + c] = w1[r] * w1[c];
        }
    }
    out
}
