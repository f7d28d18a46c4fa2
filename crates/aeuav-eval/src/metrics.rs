//! Per-frame measures and the curves, as the reference toolkits compute them
//! (`../shared/notes/metrics.md`).
//!
//! Boxes here are `f64` [`Rect`]s, centre and size in sensor pixels, continuous coordinates: the
//! toolkits' corner boxes `[x, y, w, h]` give the same IoU, and their centre `x + (w − 1)/2`
//! differs from ours (`x + w/2`) by the same half pixel for prediction and truth, so centre
//! errors are the same too.

/// Number of IoU thresholds of the success curve: `0, 0.05, …, 1`.
pub const SUCCESS_THRESHOLDS: usize = 21;
/// Number of centre-error thresholds of the precision curve: `0, 1, …, 50` px.
pub const PRECISION_THRESHOLDS: usize = 51;
/// Number of thresholds of the normalized precision curve: `0, 0.01, …, 0.5`.
pub const NORM_PRECISION_THRESHOLDS: usize = 51;
/// The reported precision threshold, px (`P(20)`).
pub const PRECISION_THRESHOLD_PX: f64 = 20.0;

/// A box: centre and size, sensor pixels.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rect {
    /// Centre x.
    pub cx: f64,
    /// Centre y.
    pub cy: f64,
    /// Width.
    pub w: f64,
    /// Height.
    pub h: f64,
}

impl Rect {
    /// From a top-left corner box `[x, y, w, h]` (the toolkits' layout).
    #[must_use]
    pub fn from_corner([x, y, w, h]: [f64; 4]) -> Self {
        Self {
            cx: x + 0.5 * w,
            cy: y + 0.5 * h,
            w,
            h,
        }
    }

    /// As a top-left corner box `[x, y, w, h]`.
    #[must_use]
    pub fn corner(&self) -> [f64; 4] {
        [
            self.cx - 0.5 * self.w,
            self.cy - 0.5 * self.h,
            self.w,
            self.h,
        ]
    }

    /// Finite, with positive sides.
    #[must_use]
    pub fn is_valid(&self) -> bool {
        [self.cx, self.cy, self.w, self.h]
            .iter()
            .all(|v| v.is_finite())
            && self.w > 0.0
            && self.h > 0.0
    }

    /// Any value NaN or infinite.
    #[must_use]
    pub fn has_non_finite(&self) -> bool {
        ![self.cx, self.cy, self.w, self.h]
            .iter()
            .all(|v| v.is_finite())
    }

    /// Intersection over union by the workspace's one rule ([`fsft_core::iou_cxcywh`]:
    /// continuous coordinates as got10k's `rect_iou` and pysot's `overlap_ratio`, clipped to
    /// `[0, 1]`, 0 when either box is not [valid](Self::is_valid)).
    #[must_use]
    pub fn iou(&self, other: &Self) -> f64 {
        let wide = |r: &Self| [r.cx, r.cy, r.w, r.h];
        fsft_core::iou_cxcywh(wide(self), wide(other))
    }

    /// Distance between centres, px.
    #[must_use]
    pub fn center_error(&self, truth: &Self) -> f64 {
        (self.cx - truth.cx).hypot(self.cy - truth.cy)
    }

    /// Centre error normalised by the truth's size, `‖(Δx / w_gt, Δy / h_gt)‖`; with
    /// `clamp_size` the size is taken as at least 1 px (got10k's LaSOT experiment).
    #[must_use]
    pub fn normalized_center_error(&self, truth: &Self, clamp_size: bool) -> f64 {
        let (w, h) = if clamp_size {
            (truth.w.max(1.0), truth.h.max(1.0))
        } else {
            (truth.w, truth.h)
        };
        ((self.cx - truth.cx) / w).hypot((self.cy - truth.cy) / h)
    }
}

impl From<Rect> for fsft_core::BoundingBox {
    fn from(r: Rect) -> Self {
        Self {
            cx: r.cx as f32,
            cy: r.cy as f32,
            w: r.w as f32,
            h: r.h as f32,
        }
    }
}

impl From<fsft_core::BoundingBox> for Rect {
    fn from(b: fsft_core::BoundingBox) -> Self {
        Self {
            cx: f64::from(b.cx),
            cy: f64::from(b.cy),
            w: f64::from(b.w),
            h: f64::from(b.h),
        }
    }
}

/// `count(values > τ_k) / len` for `τ_k = k/20` (NaN never passes).
#[must_use]
pub fn success_curve(ious: &[f64]) -> [f64; SUCCESS_THRESHOLDS] {
    curve(ious, |k| k as f64 / 20.0, |v, t| v > t)
}

/// `count(errors ≤ τ_k) / len` for `τ_k = k` px.
#[must_use]
pub fn precision_curve(errors_px: &[f64]) -> [f64; PRECISION_THRESHOLDS] {
    curve(errors_px, |k| k as f64, |v, t| v <= t)
}

/// `count(errors ≤ τ_k) / len` for `τ_k = k/100`.
#[must_use]
pub fn norm_precision_curve(errors: &[f64]) -> [f64; NORM_PRECISION_THRESHOLDS] {
    curve(errors, |k| k as f64 / 100.0, |v, t| v <= t)
}

fn curve<const N: usize>(
    values: &[f64],
    threshold: impl Fn(usize) -> f64,
    passes: impl Fn(f64, f64) -> bool,
) -> [f64; N] {
    let mut out = [0.0; N];
    if values.is_empty() {
        return out;
    }
    for (k, value) in out.iter_mut().enumerate() {
        let t = threshold(k);
        *value = values.iter().filter(|&&v| passes(v, t)).count() as f64 / values.len() as f64;
    }
    out
}

/// Mean of a curve, ×100 (the AUC of the success plot; the NP AUC over `[0, 0.5]`).
#[must_use]
pub fn auc(curve: &[f64]) -> f64 {
    if curve.is_empty() {
        return 0.0;
    }
    curve.iter().sum::<f64>() / curve.len() as f64 * 100.0
}
