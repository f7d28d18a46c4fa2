//! `aeuav-eval`: the benchmark evaluator (the AE-UAV paper's section "Experimental Setup").
//!
//! This first part holds the per-frame measures and the curves as the reference toolkits compute
//! them (`../shared/notes/metrics.md`): IoU, centre error, the success curve over 21 IoU
//! thresholds `0, 0.05, …, 1` with strict `IoU > threshold` (so a perfect tracker scores
//! 20/21 = 95.24 %, as in got10k and pytracking), and precision at 20 px (`error ≤ 20`).
//! Reports, normalized precision, ATQ and the toolkit compatibility modes arrive with the
//! evaluation issue.
//!
//! Boxes are centre and size in sensor pixels, continuous coordinates (no "+1" pixel
//! convention). An invalid prediction (non-finite, or zero or negative size) counts as a failure:
//! IoU 0 and an infinite centre error.

pub use fsft_core::BoundingBox;

/// Number of IoU thresholds of the success curve.
pub const SUCCESS_THRESHOLDS: usize = 21;
/// The precision threshold, pixels.
pub const PRECISION_THRESHOLD_PX: f64 = 20.0;

fn valid(b: &BoundingBox) -> bool {
    b.is_valid()
}

/// Intersection over union of two boxes, in `[0, 1]`; 0 when either is invalid.
#[must_use]
pub fn iou(a: &BoundingBox, b: &BoundingBox) -> f64 {
    a.iou(b)
}

/// Distance between box centres, pixels; infinite when either box is invalid.
#[must_use]
pub fn center_error(a: &BoundingBox, b: &BoundingBox) -> f64 {
    if !valid(a) || !valid(b) {
        return f64::INFINITY;
    }
    f64::from(a.cx - b.cx).hypot(f64::from(a.cy - b.cy))
}

/// The success curve: the share of frames with `IoU > τ` for `τ = 0, 0.05, …, 1`.
#[must_use]
pub fn success_curve(ious: &[f64]) -> [f64; SUCCESS_THRESHOLDS] {
    let mut curve = [0.0; SUCCESS_THRESHOLDS];
    if ious.is_empty() {
        return curve;
    }
    for (k, value) in curve.iter_mut().enumerate() {
        let threshold = k as f64 * 0.05;
        *value = ious.iter().filter(|&&v| v > threshold).count() as f64 / ious.len() as f64;
    }
    curve
}

/// Area under the success curve, percent (the mean of the curve × 100).
#[must_use]
pub fn success_auc(ious: &[f64]) -> f64 {
    success_curve(ious).iter().sum::<f64>() / SUCCESS_THRESHOLDS as f64 * 100.0
}

/// Precision at [`PRECISION_THRESHOLD_PX`], percent: the share of frames with centre error ≤ 20 px.
#[must_use]
pub fn precision_at_20(errors_px: &[f64]) -> f64 {
    if errors_px.is_empty() {
        return 0.0;
    }
    errors_px
        .iter()
        .filter(|&&e| e <= PRECISION_THRESHOLD_PX)
        .count() as f64
        / errors_px.len() as f64
        * 100.0
}

#[cfg(test)]
#[allow(clippy::float_cmp)] // exact zeros and ones are the point of these checks
mod tests {
    use super::*;

    fn b(cx: f32, cy: f32, w: f32, h: f32) -> BoundingBox {
        BoundingBox { cx, cy, w, h }
    }

    #[test]
    fn iou_of_known_overlaps() {
        assert!((iou(&b(5.0, 5.0, 10.0, 10.0), &b(5.0, 5.0, 10.0, 10.0)) - 1.0).abs() < 1e-12);
        assert!(
            (iou(&b(5.0, 5.0, 10.0, 10.0), &b(10.0, 5.0, 10.0, 10.0)) - 1.0 / 3.0).abs() < 1e-9
        );
        assert_eq!(iou(&b(0.0, 0.0, 2.0, 2.0), &b(10.0, 10.0, 2.0, 2.0)), 0.0);
        assert_eq!(
            iou(&b(f32::NAN, 0.0, 2.0, 2.0), &b(0.0, 0.0, 2.0, 2.0)),
            0.0
        );
        assert_eq!(iou(&b(0.0, 0.0, 0.0, 2.0), &b(0.0, 0.0, 2.0, 2.0)), 0.0);
    }

    #[test]
    fn a_perfect_tracker_scores_twenty_of_twenty_one() {
        let auc = success_auc(&[1.0; 50]);
        assert!((auc - 2000.0 / 21.0).abs() < 1e-9, "{auc}");
        assert!((precision_at_20(&[0.0, 20.0, 20.5]) - 200.0 / 3.0).abs() < 1e-9);
        assert_eq!(success_auc(&[]), 0.0);
    }
}
