//! Mean-shift refinement of the best candidate's centre (this project's addition: magnitude
//! spectra carry no position, so the paper's candidate grid alone drifts). The centroid of the
//! on pixels of the region image inside a window of the box's size times `patch_scale`,
//! re-centred up to [`MEAN_SHIFT_ITERATIONS`] times or until it moves less than
//! [`MEAN_SHIFT_TOLERANCE_PX`]. Unweighted, so the window's own position does not bias the
//! result.

use crate::fast_path::blobs::Blobs;
use crate::fast_path::region_image::RegionImage;

/// Most mean-shift steps of the centroid refinement.
pub(crate) const MEAN_SHIFT_ITERATIONS: usize = 4;
/// Mean-shift stops when a step moves less than this, px.
pub(crate) const MEAN_SHIFT_TOLERANCE_PX: f32 = 0.25;

/// Refines `start` (sensor px) over `region` (centred at `region_center`) with a window of half
/// sides `half_size` px, counting only the target's blob's pixels when `blob` is given (and
/// found one); `None` when the window holds no such pixel.
pub(crate) fn mean_shift(
    region: &RegionImage,
    region_center: (f32, f32),
    start: (f32, f32),
    half_size: (f32, f32),
    blob: Option<&Blobs>,
) -> Option<(f32, f32)> {
    let blob = blob.filter(|b| b.found());
    let side = region.side();
    let pixels = region.pixels();
    let (x0, y0) = region.origin(region_center);
    let (x0, y0) = (x0 as f32, y0 as f32);
    let (hw, hh) = half_size;
    let mut at = start;
    let mut found = false;
    for _ in 0..MEAN_SHIFT_ITERATIONS {
        let clip = |v: f32| (v.max(0.0) as usize).min(side);
        let (c0, c1) = (
            clip((at.0 - hw - x0).floor()),
            clip((at.0 + hw - x0).ceil()),
        );
        let (r0, r1) = (
            clip((at.1 - hh - y0).floor()),
            clip((at.1 + hh - y0).ceil()),
        );
        // Counts and twice the coordinate sums of the on pixels (pixel centres are at
        // half-integers), in integers: exact, and a branch-free loop over each row.
        let (mut count, mut sx2, mut sy2) = (0u64, 0u64, 0u64);
        for r in r0..r1 {
            let row = &pixels[r * side + c0..r * side + c1];
            let (row_count, row_sx2) = match blob {
                Some(blob) => row_sums(row, c0, blob.row_mask(r)),
                None => row_sums(row, c0, |_| 1),
            };
            count += u64::from(row_count);
            sx2 += u64::from(row_sx2);
            sy2 += u64::from(row_count) * (2 * r as u64 + 1);
        }
        if count == 0 {
            break;
        }
        found = true;
        let (count, sx, sy) = (count as f32, sx2 as f32 / 2.0, sy2 as f32 / 2.0);
        let next = (x0 + sx / count, y0 + sy / count);
        let moved = (next.0 - at.0).hypot(next.1 - at.1);
        at = next;
        if moved < MEAN_SHIFT_TOLERANCE_PX {
            break;
        }
    }
    found.then_some(at)
}

/// The on pixels of `row` (its first column `c0`) that `mask` keeps: their count and twice the
/// sum of their column centres. One loop, monomorphised for each mask.
#[inline]
fn row_sums(row: &[f32], c0: usize, mask: impl Fn(usize) -> u32) -> (u32, u32) {
    let (mut count, mut sx2) = (0u32, 0u32);
    for (c, &v) in (c0..).zip(row) {
        let on = u32::from(v > 0.0) * mask(c);
        count += on;
        sx2 += on * (2 * c as u32 + 1);
    }
    (count, sx2)
}
