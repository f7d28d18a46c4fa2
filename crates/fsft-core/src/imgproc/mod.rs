//! Stateless image operators over caller-provided buffers: nothing here allocates per call.
//! Each operator is one function in its own file, with its reference and border policy in the
//! module docs. The tracker's slow pathway builds on them.
//!
//! # Examples
//! Scharr gradients of a vertical step edge, then their magnitude:
//! ```
//! use fsft_core::image::Image;
//! use fsft_core::imgproc::{gradient_magnitude, scharr};
//!
//! let input = Image::<f32>::from_rows(&[[0.0, 0.0, 1.0, 1.0]; 4]);
//! let (mut dx, mut dy) = (Image::new(4, 4), Image::new(4, 4));
//! scharr(&input, &mut dx, &mut dy);
//! assert!(dx.at(1, 1) > 0.0 && dy.at(1, 1).abs() < 1e-6); // the edge runs along y
//! let mut magnitude = Image::new(4, 4);
//! gradient_magnitude(&dx, &dy, &mut magnitude);
//! assert!(magnitude.at(1, 1) > 0.0);
//! ```

pub mod box_filter;
pub mod canny;
pub mod components;
pub mod gaussian;
pub mod max_filter;
pub mod morphology;
pub mod normalize;
pub mod percentile;
pub mod scharr;
pub mod skeleton;
pub mod threshold;

pub use box_filter::box_mean;
pub use canny::{CannyScratch, canny, canny_from_gradients};
pub use components::{Component, ComponentScratch, connected_components};
pub use gaussian::{GaussianScratch, gaussian_blur};
pub use max_filter::max_filter;
pub use morphology::{close, dilate, erode, open};
pub use normalize::min_max_normalize;
pub use percentile::percentile;
pub use scharr::{gradient_magnitude, scharr};
pub use skeleton::{SkeletonScratch, skeletonize};
pub use threshold::threshold;

/// Runs a horizontal window filter of radius `r` over the rows of `src` (`w` wide) into `dst`.
/// Inside a row, the output run starts at `init` and `tap(k, out_run, in_run)` folds tap `k` in
/// over the whole run at once (which vectorises); the `r` pixels at each end, where the window
/// leaves the row, come from `border(row, x)`.
pub(crate) fn filter_rows(
    src: &[f32],
    dst: &mut [f32],
    w: usize,
    r: usize,
    init: f32,
    tap: impl Fn(usize, &mut [f32], &[f32]),
    border: impl Fn(&[f32], usize) -> f32,
) {
    if w == 0 {
        return;
    }
    for (line, out) in src.chunks_exact(w).zip(dst.chunks_exact_mut(w)) {
        if w > 2 * r {
            let inner = &mut out[r..w - r];
            inner.fill(init);
            for k in 0..=2 * r {
                tap(k, inner, &line[k..k + w - 2 * r]);
            }
            for x in (0..r).chain(w - r..w) {
                out[x] = border(line, x);
            }
        } else {
            for (x, o) in out.iter_mut().enumerate() {
                *o = border(line, x);
            }
        }
    }
}

/// Reflect-101 index into `0..n` (`gfedcb|abcdefgh|gfedcba`, OpenCV's `BORDER_DEFAULT`),
/// periodic with period `2n − 2` so any offset maps inside; `n == 1` maps everything to 0.
#[inline]
pub(crate) fn reflect101(i: isize, n: usize) -> usize {
    if n <= 1 {
        return 0;
    }
    let n = n as isize;
    let period = 2 * n - 2;
    // One reflection covers every offset a window smaller than the image asks for; the
    // division is for the rest.
    let i = if (-period..2 * period).contains(&i) {
        if i < 0 { -i } else { i }
    } else {
        i.rem_euclid(period)
    };
    let i = if i >= period { i - period } else { i };
    (if i >= n { period - i } else { i }) as usize
}

#[cfg(test)]
mod tests {
    use super::reflect101;

    #[test]
    fn reflect101_is_opencvs_border_default_for_every_offset() {
        // The definition: periodic with period 2n − 2, mirrored about 0 and n − 1.
        let reference = |i: isize, n: usize| {
            if n <= 1 {
                return 0;
            }
            let period = 2 * n as isize - 2;
            let i = i.rem_euclid(period);
            (if i >= n as isize { period - i } else { i }) as usize
        };
        for n in 1..12 {
            for i in -60..60 {
                assert_eq!(reflect101(i, n), reference(i, n), "i {i}, n {n}");
            }
        }
        assert_eq!(reflect101(-1, 8), 1);
        assert_eq!(reflect101(8, 8), 6);
    }
}
