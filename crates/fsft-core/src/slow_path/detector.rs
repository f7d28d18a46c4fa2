//! One activation of the slow pathway: event-intrinsic features inside the ROI, their weighted
//! fusion and the candidate boxes (the paper's "Event-Intrinsic Feature Extraction" and
//! "Weighted Feature Fusion", Eqs. `density` to `select`).
//!
//! 1. Accumulation over the ROI from the events younger than `accumulation_micros`: the count
//!    per pixel and the latest time per pixel.
//! 2. `D = G_σ * counts` (Eq. `density`); the time surface `S = exp(−(now − t_last)/τ)` (0
//!    where no event), its Scharr derivatives and `‖∇S‖` (Eq. `gradient`).
//! 3. Density mode: `D`, the direction consistency `Γ = √(mean(d_x·m)² + mean(d_y·m)²)` over
//!    `W × W` with the mask `m = 1[‖∇S‖ > τ_g]` (Eq. `direction_consistency`), the spatial
//!    compactness `Φ = D / (max_N D + ε)` (Eq. `spatial_compactness`), and `‖∇S‖`.
//!    Contour mode: the edge density `G_σe * Canny(S, τ_l, τ_h)` with thresholds from the median
//!    of `S` over the pixels with events (Eq. `edge_density`), the contour coherence
//!    `Ψ = exp(−λ_c |n_nb − 2|)` on the skeleton of `S > binarize_threshold`
//!    (Eq. `contour_coherence`), `‖∇S‖`, and `D`.
//! 4. Each feature min-max normalised, the weighted mean (Eq. `select`); the score thresholded
//!    at its `score_quantile`; closing (joins the pieces of one target) then opening (removes
//!    specks); 8-connected components with their score sums.
//! 5. Each component's box is validated: aspect ratio within `max_aspect_change` of the
//!    expected box's, size within `[min_scale_change, 1/min_scale_change]` of it, compactness
//!    (area over box area) at least `min_compactness`. Among the valid ones the largest score
//!    sum times a Gaussian prior on the distance from the ROI centre wins.
//!
//! Every plane is allocated by [`Detector::new`] for the largest ROI and reshaped per call:
//! [`Detector::detect`] allocates nothing.

use crate::config::{DetectionMode, SlowPathConfig};
use crate::geometry::BoundingBox;
use crate::image::Image;
use crate::imgproc::{
    CannyScratch, Component, ComponentScratch, GaussianScratch, SkeletonScratch, box_mean,
    canny_from_gradients, close, connected_components, gaussian_blur, gradient_magnitude,
    max_filter, min_max_normalize, open, percentile, scharr, skeletonize, threshold,
};
use crate::region::{PixelRegion, RegionScan, SCAN_BLOCK};
use crate::slow_path::history::EventHistory;

/// Scharr magnitude of a unit step (the scale of the Canny thresholds).
const SCHARR_UNIT_STEP: f32 = 16.0;
/// Most components examined per activation.
pub const MAX_COMPONENTS: usize = 256;
/// Seeds (best components) tried per activation before giving up.
pub const MAX_SEEDS: usize = 4;
/// No event at a pixel.
const NEVER: i64 = i64::MIN;

/// What the activation expects: the box the fast path holds (its size is the scale the
/// validation compares with), or none for a free search (`--init auto`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Expectation {
    /// Expected size `(w, h)`, px; `None` accepts any size between the sides below.
    pub size: Option<(f32, f32)>,
    /// Smallest side accepted without an expected size, px.
    pub min_side_px: f32,
    /// Largest side accepted without an expected size, px (it also sets the threshold
    /// quantile, as the expected size does).
    pub max_side_px: f32,
    /// Largest aspect ratio accepted without an expected size.
    pub max_aspect: f32,
}

impl Expectation {
    /// Expects a box of `bbox`'s size.
    #[must_use]
    pub fn like(bbox: BoundingBox) -> Self {
        Self {
            size: Some((bbox.w, bbox.h)),
            min_side_px: 2.0,
            max_side_px: bbox.w.max(bbox.h),
            max_aspect: 4.0,
        }
    }

    /// Any box with sides in `[min_side_px, max_side_px]`, aspect at most 4.
    #[must_use]
    pub fn any(min_side_px: f32, max_side_px: f32) -> Self {
        Self {
            size: None,
            min_side_px,
            max_side_px,
            max_aspect: 4.0,
        }
    }
}

/// A validated detection.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Detection {
    /// The component's box, sensor px.
    pub bbox: BoundingBox,
    /// Sum of the fused score over the component.
    pub score: f32,
    /// Component pixels.
    pub area: usize,
}

/// What one activation saw (diagnostics).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ActivationStats {
    /// Events accumulated inside the ROI.
    pub events: usize,
    /// Components found.
    pub components: usize,
    /// Components that passed validation.
    pub valid: usize,
}

/// The detector's planes, sized once.
#[derive(Clone, Debug)]
pub struct Detector {
    max_pixels: usize,
    /// Largest ROI side in samples (0: every ROI at one sample per pixel).
    max_samples: usize,
    /// Pixels per sample along each axis in the last activation.
    bin: usize,
    counts: Image<f32>,
    latest: Image<i64>,
    surface: Image<f32>,
    density: Image<f32>,
    dx: Image<f32>,
    dy: Image<f32>,
    gradient: Image<f32>,
    feature: Image<f32>,
    aux: Image<f32>,
    aux2: Image<f32>,
    /// Intermediate rows of the separable filters.
    rows: Image<f32>,
    score: Image<f32>,
    mask: Image<u8>,
    mask_tmp: Image<u8>,
    mask_out: Image<u8>,
    gaussian: GaussianScratch,
    canny: CannyScratch,
    skeleton: SkeletonScratch,
    components: ComponentScratch,
    found: Vec<Component>,
    quantile: Vec<f32>,
    scan: RegionScan,
    begun: Begun,
}

/// What [`Detector::begin`] leaves for [`Detector::finish`].
#[derive(Clone, Copy, Debug)]
struct Begun {
    region: PixelRegion,
    events: usize,
    /// Whether the planes hold features to finish (else `finish` finds nothing).
    ready: bool,
}

impl Detector {
    /// A detector for regions of up to `max_width × max_height` pixels.
    #[must_use]
    pub fn new(max_width: usize, max_height: usize) -> Self {
        let (w, h) = (max_width.max(1), max_height.max(1));
        let n = w * h;
        Self {
            max_pixels: n,
            max_samples: 0,
            bin: 1,
            counts: Image::new(w, h),
            latest: Image::new(w, h),
            surface: Image::new(w, h),
            density: Image::new(w, h),
            dx: Image::new(w, h),
            dy: Image::new(w, h),
            gradient: Image::new(w, h),
            feature: Image::new(w, h),
            aux: Image::new(w, h),
            aux2: Image::new(w, h),
            rows: Image::new(w, h),
            score: Image::new(w, h),
            mask: Image::new(w, h),
            mask_tmp: Image::new(w, h),
            mask_out: Image::new(w, h),
            gaussian: GaussianScratch::new(w, h),
            canny: CannyScratch::new(w, h),
            skeleton: SkeletonScratch::new(n),
            components: ComponentScratch::new(n),
            found: Vec::with_capacity(MAX_COMPONENTS),
            quantile: vec![0.0; n],
            scan: RegionScan::default(),
            begun: Begun {
                region: PixelRegion::EMPTY,
                events: 0,
                ready: false,
            },
        }
    }

    /// Samples a ROI wider than `max_samples` pixels on a coarser grid: `b × b` pixel blocks,
    /// `b = ⌈side / max_samples⌉` (counts summed, latest times the latest of the block), so an
    /// activation's cost is bounded whatever the ROI. The features' sizes (σ, windows) are then
    /// in samples, which scale with the ROI, as the ROI scales with the target. 0 turns it off.
    #[must_use]
    pub fn with_max_samples(mut self, max_samples: usize) -> Self {
        self.max_samples = max_samples;
        self
    }

    /// Pixels per sample along each axis in the last activation (1 unless its ROI was wider than
    /// the limit of [`Self::with_max_samples`]).
    #[cfg(test)]
    #[must_use]
    pub fn bin(&self) -> usize {
        self.bin
    }

    /// Fills `counts` and `latest` over `region` (in samples of `bin × bin` pixels) from the
    /// newest `limit` events inside it since `since`; returns the events accumulated.
    fn accumulate(
        &mut self,
        history: &EventHistory,
        region: PixelRegion,
        since: i64,
        limit: usize,
    ) -> usize {
        let (pw, ph) = (
            usize::from(region.x1 - region.x0),
            usize::from(region.y1 - region.y0),
        );
        let bin = if self.max_samples > 0 {
            pw.max(ph).div_ceil(self.max_samples).max(1)
        } else {
            1
        };
        self.bin = bin;
        let (w, h) = (pw.div_ceil(bin), ph.div_ceil(bin));
        let (w, h) = if w * h > self.max_pixels {
            // A caller asked for more than the planes hold: keep the top-left part that fits.
            let h2 = (self.max_pixels / w.max(1)).max(1).min(h);
            (w.min(self.max_pixels), h2)
        } else {
            (w, h)
        };
        self.counts.reshape(w, h);
        self.counts.fill(0.0);
        self.latest.reshape(w, h);
        self.latest.fill(NEVER);
        // Pixels of the ROI that the (possibly clipped) planes cover.
        let (x_limit, y_limit) = (pw.min(w * bin), ph.min(h * bin));
        let covered = PixelRegion {
            x0: region.x0,
            y0: region.y0,
            x1: region.x0 + x_limit as u16,
            y1: region.y0 + y_limit as u16,
        };
        let per_bin = Reciprocal::new(bin);
        let counts = self.counts.as_mut_slice();
        let latest = self.latest.as_mut_slice();
        let scan = &mut self.scan;
        let mut events = 0;
        // The walk compacts each block of held events to those inside without a branch (a
        // quarter of the history falls in the ROI, at random), then bins those: newest block
        // first, the newest of a block first, until `limit`.
        history.for_each_slice_since(since, |xs, ys, ts| {
            let blocks = xs.len().div_ceil(SCAN_BLOCK);
            for block in (0..blocks).rev() {
                let base = block * SCAN_BLOCK;
                let end = (base + SCAN_BLOCK).min(xs.len());
                if events >= limit {
                    return;
                }
                scan.for_each_block_inside(
                    &xs[base..end],
                    &ys[base..end],
                    covered,
                    |_, inside, _| {
                        let take = inside.len().min(limit - events);
                        for &k in &inside[inside.len() - take..] {
                            let k = base + usize::from(k);
                            let cx = per_bin.quotient(xs[k] - covered.x0);
                            let cy = per_bin.quotient(ys[k] - covered.y0);
                            let i = cy * w + cx;
                            counts[i] += 1.0;
                            latest[i] = latest[i].max(ts[k]);
                        }
                        events += take;
                    },
                );
            }
        });
        events
    }

    /// Runs one activation over `region` at `now_micros` in `mode` (`Auto` is treated as
    /// contour: the caller resolves it). Returns the best valid detection and the statistics.
    /// The same as [`Self::begin`] then [`Self::finish`].
    pub fn detect(
        &mut self,
        history: &EventHistory,
        region: PixelRegion,
        now_micros: i64,
        mode: DetectionMode,
        expect: Expectation,
        config: &SlowPathConfig,
    ) -> (Option<Detection>, ActivationStats) {
        self.begin(history, region, now_micros, config);
        self.finish(mode, expect, config)
    }

    /// The first half of an activation, which needs neither the mode nor the expected box:
    /// accumulation (step 1) and the time surface, density and gradient (step 2). Returns the
    /// events accumulated. The planes keep them for [`Self::finish`].
    pub fn begin(
        &mut self,
        history: &EventHistory,
        region: PixelRegion,
        now_micros: i64,
        config: &SlowPathConfig,
    ) -> usize {
        let events = self.accumulate(
            history,
            region,
            now_micros - config.accumulation_micros,
            config.max_accumulated_events,
        );
        self.begun = Begun {
            region,
            events,
            ready: false,
        };
        let (w, h) = (self.counts.width(), self.counts.height());
        if events == 0 || w < 3 || h < 3 {
            return events;
        }
        for plane in [
            &mut self.surface,
            &mut self.density,
            &mut self.dx,
            &mut self.dy,
            &mut self.gradient,
            &mut self.feature,
            &mut self.aux,
            &mut self.aux2,
            &mut self.score,
        ] {
            plane.reshape(w, h);
        }
        for plane in [&mut self.mask, &mut self.mask_tmp, &mut self.mask_out] {
            plane.reshape(w, h);
        }
        self.primary_features(now_micros, config);
        self.begun.ready = true;
        events
    }

    /// The second half of the activation [`Self::begin`] started: the mode's features and
    /// their fusion (steps 3 and 4), the components and their validation (step 5).
    pub fn finish(
        &mut self,
        mode: DetectionMode,
        expect: Expectation,
        config: &SlowPathConfig,
    ) -> (Option<Detection>, ActivationStats) {
        let Begun {
            region,
            events,
            ready,
        } = self.begun;
        let mut stats = ActivationStats {
            events,
            ..ActivationStats::default()
        };
        if !ready {
            return (None, stats);
        }
        self.begun.ready = false;

        // Features, fused as they are computed.
        self.score.fill(0.0);
        match mode {
            DetectionMode::Density => self.density_mode(config),
            DetectionMode::Contour | DetectionMode::Auto => self.contour_mode(config),
        }

        self.segment(expect, config);
        stats.components = self.found.len();

        let best = self.select(region, expect, config);
        stats.valid = usize::from(best.is_some());
        (best, stats)
    }

    /// The time surface, the density map and the gradient of the time surface.
    fn primary_features(&mut self, now_micros: i64, config: &SlowPathConfig) {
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

    /// Thresholds the score, cleans the mask and finds its components (into `found`). With an
    /// expected box, the quantile leaves about `score_area_factor` times its area above the
    /// threshold.
    fn segment(&mut self, expect: Expectation, config: &SlowPathConfig) {
        let (w, h) = (self.score.width(), self.score.height());
        let expected_area = expect
            .size
            .map_or(expect.max_side_px * expect.max_side_px, |(bw, bh)| bw * bh);
        // In samples.
        let expected_area = expected_area / (self.bin * self.bin) as f32;
        let share = config.score_area_factor * expected_area / (w * h) as f32;
        let quantile = config.score_quantile.max(1.0 - share);
        let q = percentile(self.score.as_slice(), quantile, &mut self.quantile).unwrap_or(0.0);
        // Zero scores (no feature at all) never pass, whatever the quantile.
        threshold(&self.score, q.max(0.0), &mut self.mask);
        close(&self.mask, &mut self.mask_out, &mut self.mask_tmp);
        open(&self.mask_out, &mut self.mask, &mut self.mask_tmp);
        connected_components(
            &self.mask,
            &self.score,
            &mut self.found,
            &mut self.components,
        );
    }

    /// The first valid box among the best [`MAX_SEEDS`] components (by score sum times the
    /// centre prior), in sensor coordinates.
    fn select(
        &mut self,
        region: PixelRegion,
        expect: Expectation,
        config: &SlowPathConfig,
    ) -> Option<Detection> {
        let (w, h) = (self.score.width(), self.score.height());
        let center = (w as f32 / 2.0, h as f32 / 2.0);
        let bin = self.bin as f32;
        let prior_sigma = config.center_prior_box_sides
            * expect
                .size
                .map_or(w.max(h) as f32 / 2.0, |(bw, bh)| bw.max(bh) / bin);
        // Components by score times the centre prior: the best MAX_SEEDS, by repeated scans.
        let weight = |c: &Component| {
            let (l, t, r, b) = c.bounds;
            let cx = (l + r) as f32 / 2.0 - center.0;
            let cy = (t + b) as f32 / 2.0 - center.1;
            c.score * (-(cx * cx + cy * cy) / (2.0 * prior_sigma * prior_sigma)).exp()
        };
        let mut tried = [usize::MAX; MAX_SEEDS];
        for slot in 0..MAX_SEEDS {
            let mut best = None;
            for (i, c) in self.found.iter().enumerate() {
                if tried[..slot].contains(&i) {
                    continue;
                }
                let w = weight(c);
                if best.is_none_or(|(_, bw)| w > bw) {
                    best = Some((i, w));
                }
            }
            let Some((k, _)) = best else { break };
            tried[slot] = k;
            let Component {
                bounds,
                area,
                score,
            } = self.found[k];
            let Some((l, t, r, b)) =
                recent_bounds(bounds, &self.mask, &self.surface, config.binarize_threshold)
            else {
                continue;
            };
            // Sensor pixels from samples.
            let (cw, ch) = ((r - l) as f32 * bin, (b - t) as f32 * bin);
            let area = area * self.bin * self.bin;
            if !valid(cw, ch, area, expect, config) {
                continue;
            }
            let detection = Detection {
                bbox: BoundingBox {
                    cx: f32::from(region.x0) + l as f32 * bin + cw / 2.0,
                    cy: f32::from(region.y0) + t as f32 * bin + ch / 2.0,
                    w: cw,
                    h: ch,
                },
                score,
                area,
            };
            return Some(detection);
        }
        None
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
    fn density_mode(&mut self, config: &SlowPathConfig) {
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
    fn contour_mode(&mut self, config: &SlowPathConfig) {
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

/// The bounds of the recent events (`S > threshold`) on the mask inside `bounds`: the box of
/// the target's events rather than of the smoothed score around them.
fn recent_bounds(
    bounds: (usize, usize, usize, usize),
    mask: &Image<u8>,
    surface: &Image<f32>,
    threshold: f32,
) -> Option<(usize, usize, usize, usize)> {
    let (l, t, r, b) = bounds;
    let mut out: Option<(usize, usize, usize, usize)> = None;
    for y in t..b {
        for x in l..r {
            if mask.at(x, y) != 0 && surface.at(x, y) > threshold {
                out = Some(out.map_or((x, y, x + 1, y + 1), |(l, t, r, b)| {
                    (l.min(x), t.min(y), r.max(x + 1), b.max(y + 1))
                }));
            }
        }
    }
    out
}

/// Whether a component of size `w × h` and `area` pixels passes the validation.
fn valid(w: f32, h: f32, area: usize, expect: Expectation, config: &SlowPathConfig) -> bool {
    let compact = area as f32 / (w * h) >= config.min_compactness;
    let aspect = w / h;
    match expect.size {
        Some((bw, bh)) => {
            let change = (aspect / (bw / bh)).max((bw / bh) / aspect);
            let scale = (w * h / (bw * bh)).sqrt();
            compact
                && change <= config.max_aspect_change
                && scale >= config.min_scale_change
                && scale <= 1.0 / config.min_scale_change
        }
        None => {
            compact
                && w.min(h) >= expect.min_side_px
                && w.max(h) <= expect.max_side_px
                && aspect.max(1.0 / aspect) <= expect.max_aspect
        }
    }
}

/// Division of a pixel offset by a fixed bin, as a multiply: `q = ⌊v · m / 2³²⌋` with
/// `m = ⌊2³² / d⌋ + 1` equals `⌊v / d⌋` for every `v < 2¹⁶` and `d < 2¹⁶` (the error
/// `v·(m − 2³²/d)/2³²` stays below `2⁻¹⁶ < 1/d`).
#[derive(Clone, Copy, Debug)]
struct Reciprocal {
    m: u64,
}

impl Reciprocal {
    fn new(d: usize) -> Self {
        debug_assert!((1..1 << 16).contains(&d));
        Self {
            m: (1u64 << 32) / d as u64 + 1,
        }
    }

    #[inline]
    fn quotient(self, v: u16) -> usize {
        ((u64::from(v) * self.m) >> 32) as usize
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::SensorGeometry;
    use crate::geometry::{Point2, Velocity};
    use crate::packet::EventBuffer;
    use crate::rng::XorShift64;
    use crate::synthetic::MovingSquare;
    use crate::{Event, Polarity};

    const SENSOR: SensorGeometry = SensorGeometry::EVK4_HD;

    #[test]
    fn the_reciprocal_divides_exactly() {
        for d in (1..=40).chain([255, 256, 1000, 4097, 65_535]) {
            let r = Reciprocal::new(d);
            for v in 0..=u16::MAX {
                assert_eq!(r.quotient(v), usize::from(v) / d, "{v} / {d}");
            }
        }
    }

    /// A history of a square moving at `velocity` and uniform noise, over `duration` µs.
    fn square_history(
        side: f32,
        velocity: (f32, f32),
        noise: f64,
    ) -> (EventHistory, MovingSquare, i64) {
        let square = MovingSquare {
            side_px: side,
            start_center_in_sensor: Point2::new(400.0, 300.0),
            velocity_px_per_sec: Velocity::new(velocity.0, velocity.1),
            noise_events_per_sec: noise,
            ..MovingSquare::default()
        };
        let mut events = EventBuffer::default();
        let duration = 40_000;
        square.render(duration, &mut events);
        let mut history = EventHistory::new(1 << 18);
        let all = PixelRegion::around(640.0, 360.0, 640.0, SENSOR);
        history.push_region(&events.as_packet(), all);
        (history, square, duration)
    }

    fn roi(center: (f32, f32), side: f32) -> PixelRegion {
        PixelRegion::around(center.0, center.1, side / 2.0, SENSOR)
    }

    /// Both modes find a `side` px square (with noise) in a `roi_side` px ROI whose centre is
    /// `offset` px off the square's, with an IoU above 0.5; `check` sees the detector after
    /// each activation.
    fn both_modes_find_the_square(
        side: f32,
        offset: f32,
        roi_side: f32,
        detector: &mut Detector,
        check: impl Fn(&Detector, &ActivationStats),
    ) {
        let (history, square, now) = square_history(side, (300.0, -120.0), 2e6);
        let truth = square.truth_at(now);
        let config = SlowPathConfig::default();
        for mode in [DetectionMode::Contour, DetectionMode::Density] {
            let region = roi((truth.cx + offset, truth.cy - offset), roi_side);
            let (found, stats) = detector.detect(
                &history,
                region,
                now,
                mode,
                Expectation::like(truth),
                &config,
            );
            check(detector, &stats);
            let found = found.unwrap_or_else(|| panic!("{mode:?}: nothing found, {stats:?}"));
            let iou = found.bbox.iou(&truth);
            assert!(
                iou > 0.5,
                "{mode:?}: {found:?} against {truth:?}, IoU {iou}"
            );
        }
    }

    #[test]
    fn both_modes_find_a_moving_square_among_noise() {
        // The ROI is off-centre by a third of the box, as a drifted track would leave it.
        both_modes_find_the_square(24.0, 8.0, 96.0, &mut Detector::new(256, 256), |_, stats| {
            assert!(stats.events > 0 && stats.valid >= 1);
        });
    }

    #[test]
    fn a_wide_roi_sampled_in_blocks_finds_a_large_square_in_sensor_pixels() {
        // A 60 px square in a 200 px ROI with at most 128 samples a side: 2 × 2 px blocks.
        let mut detector = Detector::new(256, 256).with_max_samples(128);
        both_modes_find_the_square(60.0, 10.0, 200.0, &mut detector, |d, _| {
            assert_eq!(d.bin(), 2);
        });
    }

    #[test]
    fn a_free_search_over_a_wide_region_finds_the_square() {
        let (history, square, now) = square_history(20.0, (-200.0, 50.0), 1e5);
        let truth = square.truth_at(now);
        let mut detector = Detector::new(512, 512);
        let region = roi((500.0, 300.0), 480.0);
        let (found, _) = detector.detect(
            &history,
            region,
            now,
            DetectionMode::Contour,
            Expectation::any(6.0, 64.0),
            &SlowPathConfig::default(),
        );
        let found = found.expect("the square");
        assert!(found.bbox.iou(&truth) > 0.4, "{found:?} against {truth:?}");
    }

    #[test]
    fn no_events_or_only_far_events_give_nothing() {
        let mut detector = Detector::new(128, 128);
        let config = SlowPathConfig::default();
        let expect = Expectation::like(BoundingBox {
            cx: 100.0,
            cy: 100.0,
            w: 20.0,
            h: 20.0,
        });
        let empty = EventHistory::new(1024);
        let region = roi((100.0, 100.0), 96.0);
        let (found, stats) = detector.detect(
            &empty,
            region,
            10_000,
            DetectionMode::Contour,
            expect,
            &config,
        );
        assert!(found.is_none() && stats.events == 0);
        // Events outside the ROI, or older than the accumulation, are not seen.
        let mut rng = XorShift64::new(3);
        let mut events = EventBuffer::default();
        for k in 0..500 {
            events.push(Event {
                x: 600 + rng.below(50) as u16,
                y: 600 + rng.below(50) as u16,
                timestamp_micros: k,
                polarity: Polarity::On,
            });
        }
        let mut history = EventHistory::new(1024);
        history.push_region(&events.as_packet(), roi((640.0, 360.0), 1280.0));
        let (found, stats) = detector.detect(
            &history,
            region,
            10_000,
            DetectionMode::Density,
            expect,
            &config,
        );
        assert!(found.is_none() && stats.events == 0, "{stats:?}");
    }

    #[test]
    fn a_box_of_the_wrong_shape_is_not_valid() {
        let config = SlowPathConfig::default();
        let expect = Expectation::like(BoundingBox {
            cx: 0.0,
            cy: 0.0,
            w: 20.0,
            h: 20.0,
        });
        assert!(valid(20.0, 18.0, 300, expect, &config));
        assert!(
            !valid(60.0, 10.0, 500, expect, &config),
            "aspect 6 against 1"
        );
        assert!(!valid(6.0, 6.0, 36, expect, &config), "a third of the size");
        assert!(!valid(20.0, 20.0, 20, expect, &config), "compactness 0.05");
        assert!(valid(10.0, 10.0, 60, Expectation::any(4.0, 64.0), &config));
        assert!(!valid(3.0, 3.0, 9, Expectation::any(4.0, 64.0), &config));
        assert!(!valid(
            80.0,
            80.0,
            3000,
            Expectation::any(4.0, 64.0),
            &config
        ));
    }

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
