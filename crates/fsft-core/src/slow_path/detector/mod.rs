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
use crate::imgproc::{CannyScratch, Component, ComponentScratch, GaussianScratch, SkeletonScratch};
use crate::region::{PixelRegion, RegionScan, SCAN_BLOCK};
use crate::slow_path::history::EventHistory;

mod features;
mod segment;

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
}
