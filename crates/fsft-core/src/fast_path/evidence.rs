//! The evidence a measurement carries (drift awareness), read off the region image: the
//! *contrast* of the box against its surroundings and the trimmed *extent* of its on pixels.
//!
//! - Contrast: the density of on pixels in the box, over the density in the ring between the
//!   box and the box grown to twice its size, plus one pixel's worth of density (so an empty
//!   ring reads as a finite, large contrast). A target seen against an empty sky, or against a
//!   background whose events the ego-motion stage set aside, stands out (contrast ≥ 10 on 99 %
//!   of the training suites' packets that overlapped the truth); a box on a façade, on a
//!   building's edge or on sensor noise does not (contrast near 1).
//! - Density ratio: the same two densities without the pixel's worth, infinite when the ring
//!   holds no on pixel. Unlike the contrast it does not fall for a target of few on pixels
//!   against an empty ring (a night target's lights); it is what a match must show against the
//!   clutter around it before the track is established.
//! - Extent: per axis, the span between the `trim` and `1 − trim` quantiles of the on pixels'
//!   coordinates inside the box grown by `scale` (marginal histograms, so the cost is one pass
//!   over that window). It gives a box that follows the target's own events as it grows or
//!   shrinks; the tracker uses it only when the contrast says the view is clean.
//!
//! Both read the region image centred at `region_center` (sensor px); windows are clipped to it.

use crate::fast_path::region_image::RegionImage;

/// Columns (and rows) of the region image a window spans, `[lo, hi)`, for a window of centre
/// `at` and half sides `half` (sensor px), in region pixels.
fn window(
    region: &RegionImage,
    region_center: (f32, f32),
    at: (f32, f32),
    half: (f32, f32),
) -> ((usize, usize), (usize, usize)) {
    let side = region.side();
    let (x0, y0) = region.origin(region_center);
    let clip = |v: f32| (v.max(0.0) as usize).min(side);
    (
        (
            clip((at.0 - half.0 - x0 as f32).floor()),
            clip((at.0 + half.0 - x0 as f32).ceil()),
        ),
        (
            clip((at.1 - half.1 - y0 as f32).floor()),
            clip((at.1 + half.1 - y0 as f32).ceil()),
        ),
    )
}

/// On pixels and pixels of a window.
fn count(
    region: &RegionImage,
    ((c0, c1), (r0, r1)): ((usize, usize), (usize, usize)),
) -> (u32, u32) {
    let (side, pixels) = (region.side(), region.pixels());
    let mut on = 0u32;
    for r in r0..r1 {
        for &v in &pixels[r * side + c0..r * side + c1] {
            on += u32::from(v > 0.0);
        }
    }
    (on, ((c1 - c0) * (r1 - r0)) as u32)
}

/// What a box shows against its ring (the box grown to twice its size, less the box).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct BoxEvidence {
    /// The box's on-pixel density over the ring's plus one pixel's worth.
    pub(crate) contrast: f32,
    /// The box's on-pixel density over the ring's: infinite when the ring holds no on pixel,
    /// 0 when the box holds none.
    pub(crate) density_ratio: f32,
}

/// The contrast and the density ratio of the box of size `box_size` centred at `at`.
pub(crate) fn box_evidence(
    region: &RegionImage,
    region_center: (f32, f32),
    at: (f32, f32),
    box_size: (f32, f32),
) -> BoxEvidence {
    let half = (box_size.0 / 2.0, box_size.1 / 2.0);
    let (on_in, area_in) = count(region, window(region, region_center, at, half));
    let (on_out, area_out) = count(
        region,
        window(region, region_center, at, (2.0 * half.0, 2.0 * half.1)),
    );
    let area_in = area_in.max(1);
    let ring = (on_out - on_in) as f32 / area_out.saturating_sub(area_in).max(1) as f32;
    let (inside, area) = (on_in as f32 / area_in as f32, area_in as f32);
    let density_ratio = if ring > 0.0 {
        inside / ring
    } else if on_in > 0 {
        f32::INFINITY
    } else {
        0.0
    };
    BoxEvidence {
        contrast: inside / (ring + 1.0 / area),
        density_ratio,
    }
}

/// The trimmed extent of the on pixels in the box of size `box_size` grown by `scale` around
/// `at`: its centre (sensor px), its size (px, at least 2), and the on pixels it counted.
/// `None` below `min_pixels` on pixels.
pub(crate) fn extent(
    region: &RegionImage,
    region_center: (f32, f32),
    at: (f32, f32),
    box_size: (f32, f32),
    scale: f32,
    trim: f32,
    min_pixels: usize,
) -> Option<((f32, f32), (f32, f32))> {
    const MAX: usize = 1024;
    let half = (scale * box_size.0 / 2.0, scale * box_size.1 / 2.0);
    let ((c0, c1), (r0, r1)) = window(region, region_center, at, half);
    let (side, pixels) = (region.side(), region.pixels());
    // Marginal histograms of the window (a region is at most a few hundred px a side).
    let (mut cols, mut rows) = ([0u32; MAX], [0u32; MAX]);
    let (nc, nr) = ((c1 - c0).min(MAX), (r1 - r0).min(MAX));
    let mut total = 0u32;
    for (j, r) in (r0..r0 + nr).enumerate() {
        let line = &pixels[r * side + c0..r * side + c0 + nc];
        let mut on_row = 0u32;
        for (col, &v) in cols.iter_mut().zip(line) {
            let on = u32::from(v > 0.0);
            *col += on;
            on_row += on;
        }
        rows[j] = on_row;
        total += on_row;
    }
    if (total as usize) < min_pixels {
        return None;
    }
    let lo_count = (trim * total as f32) as u32;
    let span = |h: &[u32]| {
        // First index past `lo_count` on pixels, and one past the index reaching
        // `total − lo_count`.
        let (mut acc, mut lo) = (0u32, None);
        for (i, &v) in h.iter().enumerate() {
            acc += v;
            if lo.is_none() && acc > lo_count {
                lo = Some(i);
            }
            if acc >= total - lo_count {
                return (lo.unwrap_or(i) as f32, (i + 1) as f32);
            }
        }
        (lo.unwrap_or(0) as f32, h.len() as f32)
    };
    let (left, right) = span(&cols[..nc]);
    let (top, bottom) = span(&rows[..nr]);
    let (x0, y0) = region.origin(region_center);
    let center = (
        x0 as f32 + c0 as f32 + f32::midpoint(left, right),
        y0 as f32 + r0 as f32 + f32::midpoint(top, bottom),
    );
    Some((center, ((right - left).max(2.0), (bottom - top).max(2.0))))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fast_path::event_filter::EventWindow;
    use crate::geometry::SensorGeometry;

    /// A region image of side 64 centred at (32, 32) with the pixels of `on` lit.
    fn image(on: &[(u16, u16)]) -> RegionImage {
        let sensor = SensorGeometry {
            width: 64,
            height: 64,
        };
        let mut window = EventWindow::new(sensor, 1000);
        let mut stats = crate::fast_path::event_filter::FilterStats::default();
        for &(x, y) in on {
            window.offer_unfiltered(x, y, 500, &mut stats);
        }
        let mut region = RegionImage::new(64, 1);
        region.fill(&window, (32.0, 32.0), 600);
        region
    }

    #[test]
    fn a_lit_box_on_an_empty_ring_has_a_high_contrast_and_its_own_extent() {
        let mut on = Vec::new();
        for y in 26..38 {
            for x in 24..40 {
                on.push((x, y));
            }
        }
        let region = image(&on);
        let c = box_evidence(&region, (32.0, 32.0), (32.0, 32.0), (16.0, 12.0)).contrast;
        assert!(c > 100.0, "{c}");
        let (center, size) = extent(
            &region,
            (32.0, 32.0),
            (33.0, 31.0),
            (20.0, 16.0),
            1.5,
            0.0,
            10,
        )
        .unwrap();
        assert_eq!(center, (32.0, 32.0));
        assert_eq!(size, (16.0, 12.0));
    }

    #[test]
    fn a_uniform_texture_has_a_contrast_near_one() {
        let on: Vec<_> = (0..64u16)
            .flat_map(|y| (0..64u16).map(move |x| (x, y)))
            .filter(|&(x, y)| (x * 7 + y * 3) % 5 == 0)
            .collect();
        let region = image(&on);
        let c = box_evidence(&region, (32.0, 32.0), (30.0, 33.0), (14.0, 10.0)).contrast;
        assert!((0.7..1.3).contains(&c), "{c}");
    }

    #[test]
    fn the_density_ratio_passes_a_sparse_target_alone_and_refuses_one_in_clutter() {
        // Three lights in an empty ring: a contrast of 3 (the pixel's worth), but nothing
        // around them to be confused with.
        let lights = [(28, 30), (36, 30), (32, 34)];
        let region = image(&lights);
        let (at, size) = ((32.0, 32.0), (16.0, 12.0));
        let alone = box_evidence(&region, (32.0, 32.0), at, size);
        assert!(
            alone.contrast < 4.0 && alone.density_ratio.is_infinite(),
            "{alone:?}"
        );
        // The same box on a texture as dense as its ring.
        let texture: Vec<_> = (0..64u16)
            .flat_map(|y| (0..64u16).map(move |x| (x, y)))
            .filter(|&(x, y)| (x * 7 + y * 3) % 5 == 0)
            .collect();
        let region = image(&texture);
        let ratio = box_evidence(&region, (32.0, 32.0), at, size).density_ratio;
        assert!((0.7..1.3).contains(&ratio), "{ratio}");
    }

    #[test]
    fn trimming_drops_a_stray_pixel_and_few_pixels_give_no_extent() {
        let mut on: Vec<_> = (28..36)
            .flat_map(|y| (28..36).map(move |x| (x, y)))
            .collect();
        on.push((12, 12));
        let region = image(&on);
        let (_, size) = extent(
            &region,
            (32.0, 32.0),
            (32.0, 32.0),
            (24.0, 24.0),
            1.5,
            0.03,
            10,
        )
        .unwrap();
        assert_eq!(size, (8.0, 8.0));
        assert!(
            extent(
                &region,
                (32.0, 32.0),
                (32.0, 32.0),
                (24.0, 24.0),
                1.5,
                0.0,
                100
            )
            .is_none()
        );
    }
}
