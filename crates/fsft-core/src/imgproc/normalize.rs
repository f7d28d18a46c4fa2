//! Min-max normalisation in place: `f̃ = (f − min) / (max − min)`, the paper's `f̃_k` before the
//! weighted fusion. A constant plane (or one without finite values) becomes all zeros, so it
//! adds nothing to the fusion. Returns `(min, max)`.

use crate::image::Image;

/// Normalises `plane` to `[0, 1]` in place; returns its `(min, max)` before.
pub fn min_max_normalize(plane: &mut Image<f32>) -> (f32, f32) {
    let values = plane.as_mut_slice();
    let (lo, hi) = values
        .iter()
        .fold((f32::INFINITY, f32::NEG_INFINITY), |(lo, hi), &v| {
            (lo.min(v), hi.max(v))
        });
    let span = hi - lo;
    if span.is_finite() && span > 0.0 {
        let scale = 1.0 / span;
        for v in values.iter_mut() {
            *v = (*v - lo) * scale;
        }
    } else {
        values.fill(0.0);
    }
    (lo, hi)
}

#[cfg(test)]
#[allow(clippy::float_cmp)] // exact end points
mod tests {
    use super::*;

    #[test]
    fn spans_zero_to_one_and_flattens_constants() {
        let mut plane = Image::from_rows(&[[2.0f32, 4.0, 6.0]]);
        assert_eq!(min_max_normalize(&mut plane), (2.0, 6.0));
        assert_eq!(plane.as_slice(), &[0.0, 0.5, 1.0]);
        let mut flat = Image::from_rows(&[[3.0f32; 4]]);
        min_max_normalize(&mut flat);
        assert!(flat.as_slice().iter().all(|&v| v == 0.0));
    }
}
