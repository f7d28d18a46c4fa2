//! The features of one activation (the paper's "Event-Intrinsic Feature Extraction" and
//! "Weighted Feature Fusion"): the primary planes every mode shares (time surface, density,
//! gradient of the time surface), each mode's own features, and their weighted fusion into the
//! score.

use super::{Detector, NEVER, SCHARR_UNIT_STEP};
use crate::config::SlowPathConfig;
use crate::image::Image;
use crate::imgproc::{
    box_mean, canny_from_gradients, gaussian_blur, gradient_magnitude, max_filter,
    min_max_normalize, scharr, skeletonize, threshold,
};

impl Detector {
    /// The time surface, the density map and the gradient of the time surface.
    pub(super) fn primary_features(&mut self, now_micros: i64, config: &SlowPathConfig) {
        let inv_tau = 1.0 / config.time_surface_tau_micros;
        for (s, &t) in self
            .surface
            .as_mut_slice()
            .iter_mut()
            .zip(self.latest.as_slice())
        {
            *s = if t == NEVER {
                0.0
            } else {
                (-((now_micros - t).max(0) as f32) * inv_tau).exp()
            };
        }
        gaussian_blur(
            &self.counts,
            config.density_sigma_px,
            &mut self.density,
            &mut self.gaussian,
        );
        scharr(&self.surface, &mut self.dx, &mut self.dy);
        gradient_magnitude(&self.dx, &self.dy, &mut self.gradient);
    }

    /// Adds `weight · normalise(feature)` to the score.
    fn fuse(&mut self, weight: f32, total: f32) {
        min_max_normalize(&mut self.feature);
        let k = weight / total;
        for (s, &f) in self
            .score
            .as_mut_slice()
            .iter_mut()
            .zip(self.feature.as_slice())
        {
            *s += k * f;
        }
    }

    /// Density mode: `D`, `Γ`, `Φ`, `‖∇S‖` with `density_weights`.
    pub(super) fn density_mode(&mut self, config: &SlowPathConfig) {
        let weights = config.density_weights;
        let total: f32 = weights.iter().sum();
        // D.
        self.feature
            .as_mut_slice()
            .copy_from_slice(self.density.as_slice());
        self.fuse(weights[0], total);
        // Γ: masked unit gradients, averaged over W × W.
        let tau_g = config.gradient_threshold;
        for (((ux, uy), (&gx, &gy)), &g) in self
            .aux
            .as_mut_slice()
            .iter_mut()
            .zip(self.aux2.as_mut_slice().iter_mut())
            .zip(self.dx.as_slice().iter().zip(self.dy.as_slice()))
            .zip(self.gradient.as_slice())
        {
            (*ux, *uy) = if g > tau_g && g > 0.0 {
                (gx / g, gy / g)
            } else {
                (0.0, 0.0)
            };
        }
        let window = config.consistency_window_px;
        box_mean(&self.aux, window, &mut self.feature, &mut self.rows);
        self.aux
            .as_mut_slice()
            .copy_from_slice(self.feature.as_slice());
        box_mean(&self.aux2, window, &mut self.feature, &mut self.rows);
        for (f, &mx) in self
            .feature
            .as_mut_slice()
            .iter_mut()
            .zip(self.aux.as_slice())
        {
            *f = (mx * mx + *f * *f).sqrt();
        }
        self.fuse(weights[1], total);
        // Φ = D / (max_N D + ε).
        max_filter(
            &self.density,
            config.compactness_window_px,
            &mut self.aux,
            &mut self.aux2,
        );
        let eps = config.compactness_epsilon;
        for ((f, &d), &m) in self
            .feature
            .as_mut_slice()
            .iter_mut()
            .zip(self.density.as_slice())
            .zip(self.aux.as_slice())
        {
            *f = d / (m + eps);
        }
        self.fuse(weights[2], total);
        // ‖∇S‖.
        self.feature
            .as_mut_slice()
            .copy_from_slice(self.gradient.as_slice());
        self.fuse(weights[3], total);
    }

    /// Contour mode: edge density, `Ψ`, `‖∇S‖`, `D` with `contour_weights`.
    pub(super) fn contour_mode(&mut self, config: &SlowPathConfig) {
        let weights = config.contour_weights;
        let total: f32 = weights.iter().sum();
        // Edge density: Canny on S with thresholds from the median of S where it is non-zero.
        let mut active = 0;
        for &s in self.surface.as_slice() {
            if s > 0.0 {
                self.quantile[active] = s;
                active += 1;
            }
        }
        let values = &mut self.quantile[..active];
        let median = if active == 0 {
            0.0
        } else {
            let mid = active / 2;
            *values.select_nth_unstable_by(mid, f32::total_cmp).1
        };
        let (low, high) = (
            config.canny_fractions.0 * SCHARR_UNIT_STEP * median,
            config.canny_fractions.1 * SCHARR_UNIT_STEP * median,
        );
        canny_from_gradients(
            &self.dx,
            &self.dy,
            &self.gradient,
            low,
            high,
            &mut self.mask,
            &mut self.canny,
        );
        for (f, &e) in self.aux.as_mut_slice().iter_mut().zip(self.mask.as_slice()) {
            *f = f32::from(u8::from(e != 0));
        }
        gaussian_blur(
            &self.aux,
            config.edge_sigma_px,
            &mut self.feature,
            &mut self.gaussian,
        );
        self.fuse(weights[0], total);
        // Ψ on the skeleton of the binarised time surface.
        threshold(&self.surface, config.binarize_threshold, &mut self.mask_tmp);
        skeletonize(&self.mask_tmp, &mut self.mask_out, &mut self.skeleton);
        coherence(&self.mask_out, config.coherence_decay, &mut self.feature);
        self.fuse(weights[1], total);
        // ‖∇S‖ and D.
        self.feature
            .as_mut_slice()
            .copy_from_slice(self.gradient.as_slice());
        self.fuse(weights[2], total);
        self.feature
            .as_mut_slice()
            .copy_from_slice(self.density.as_slice());
        self.fuse(weights[3], total);
    }
}

/// `Ψ = exp(−λ_c |n_nb − 2|)` on skeleton pixels (8-neighbours on the skeleton), 0 elsewhere.
pub fn coherence(skeleton: &Image<u8>, decay: f32, out: &mut Image<f32>) {
    let (w, h) = (skeleton.width(), skeleton.height());
    let k = skeleton.as_slice();
    let o = out.as_mut_slice();
    for y in 0..h {
        for x in 0..w {
            let i = y * w + x;
            if k[i] == 0 {
                o[i] = 0.0;
                continue;
            }
            let mut n = 0i32;
            for ny in y.saturating_sub(1)..=(y + 1).min(h - 1) {
                for nx in x.saturating_sub(1)..=(x + 1).min(w - 1) {
                    n += i32::from((nx, ny) != (x, y) && k[ny * w + nx] != 0);
                }
            }
            o[i] = (-decay * (n - 2).abs() as f32).exp();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::coherence;
    use crate::image::Image;

    #[test]
    fn coherence_peaks_inside_a_line_and_falls_at_ends_and_junctions() {
        let mut skeleton = Image::<u8>::new(9, 5);
        for x in 1..8 {
            skeleton.set(x, 2, 255);
        }
        skeleton.set(4, 1, 255); // a branch: (4, 2) has three neighbours
        let mut out = Image::new(9, 5);
        coherence(&skeleton, 0.7, &mut out);
        assert!((out.at(2, 2) - 1.0).abs() < 1e-6, "two neighbours");
        assert!((out.at(1, 2) - (-0.7f32).exp()).abs() < 1e-6, "an end");
        assert!(out.at(4, 2) < 1.0 && out.at(0, 0) == 0.0);
    }
}
