//! Stateless image operators over caller-provided buffers: nothing here allocates per call.
//! Each operator is one function in its own file, with its reference and border policy in the
//! module docs. The slow pathway ([`crate::slow_path`]) builds on them.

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

/// Reflect-101 index into `0..n` (`gfedcb|abcdefgh|gfedcba`, OpenCV's `BORDER_DEFAULT`),
/// periodic with period `2n − 2` so any offset maps inside; `n == 1` maps everything to 0.
#[inline]
pub(crate) fn reflect101(i: isize, n: usize) -> usize {
    if n <= 1 {
        return 0;
    }
    let n = n as isize;
    let period = 2 * n - 2;
    let i = i.rem_euclid(period);
    (if i >= n { period - i } else { i }) as usize
}
