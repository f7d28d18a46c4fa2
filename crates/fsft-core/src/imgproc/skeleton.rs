//! Morphological skeleton by Zhang–Suen thinning (Zhang & Suen, CACM 1984; scikit-image
//! `skeletonize` for 2-D images uses the same two-subiteration scheme).
//!
//! Foreground is any non-zero input pixel; the output holds 255 on the skeleton, 0 elsewhere.
//! Pixels outside the image count as background. Each pass runs two subiterations; a pixel `P1`
//! with neighbours `P2..P9` (clockwise from north) is deleted when `2 ≤ B ≤ 6`, `A = 1`, and
//! `P2·P4·P6 = 0`, `P4·P6·P8 = 0` (first) or `P2·P4·P8 = 0`, `P2·P6·P8 = 0` (second), where `B`
//! counts foreground neighbours and `A` counts 0→1 transitions around them. Deletions of a
//! subiteration are decided on its input and applied together, so the result does not depend on
//! scan order. It stops when a pass deletes nothing: the skeleton is a subset of the input,
//! and thinning it again changes nothing.

use crate::image::Image;

/// Buffers for [`skeletonize`].
#[derive(Clone, Debug)]
pub struct SkeletonScratch {
    deletions: Vec<usize>,
}

impl SkeletonScratch {
    /// Buffers for images of up to `pixels` pixels.
    #[must_use]
    pub fn new(pixels: usize) -> Self {
        Self {
            deletions: Vec::with_capacity(pixels),
        }
    }
}

/// Writes the skeleton of `input` into `out`.
///
/// # Panics
/// When the images differ in size or the scratch is smaller than the image.
pub fn skeletonize(input: &Image<u8>, out: &mut Image<u8>, scratch: &mut SkeletonScratch) {
    assert!(input.same_size(out), "skeletonize: image sizes differ");
    assert!(
        scratch.deletions.capacity() >= input.as_slice().len(),
        "skeletonize: scratch too small"
    );
    let (w, h) = (input.width(), input.height());
    for (o, &i) in out.as_mut_slice().iter_mut().zip(input.as_slice()) {
        *o = if i != 0 { 255 } else { 0 };
    }
    let img = out.as_mut_slice();
    let at = |img: &[u8], x: isize, y: isize| -> u8 {
        if x < 0 || y < 0 || x as usize >= w || y as usize >= h {
            0
        } else {
            u8::from(img[y as usize * w + x as usize] != 0)
        }
    };
    loop {
        let mut changed = false;
        for step in 0..2 {
            scratch.deletions.clear();
            for y in 0..h {
                for x in 0..w {
                    if img[y * w + x] == 0 {
                        continue;
                    }
                    let (xi, yi) = (x as isize, y as isize);
                    // P2..P9 clockwise from north.
                    let p = [
                        at(img, xi, yi - 1),
                        at(img, xi + 1, yi - 1),
                        at(img, xi + 1, yi),
                        at(img, xi + 1, yi + 1),
                        at(img, xi, yi + 1),
                        at(img, xi - 1, yi + 1),
                        at(img, xi - 1, yi),
                        at(img, xi - 1, yi - 1),
                    ];
                    let b: u8 = p.iter().sum();
                    let a = (0..8).filter(|&k| p[k] == 0 && p[(k + 1) % 8] == 1).count();
                    let (p2, p4, p6, p8) = (p[0], p[2], p[4], p[6]);
                    let cond = if step == 0 {
                        p2 * p4 * p6 == 0 && p4 * p6 * p8 == 0
                    } else {
                        p2 * p4 * p8 == 0 && p2 * p6 * p8 == 0
                    };
                    if (2..=6).contains(&b) && a == 1 && cond {
                        scratch.deletions.push(y * w + x);
                    }
                }
            }
            for &i in &scratch.deletions {
                img[i] = 0;
            }
            changed |= !scratch.deletions.is_empty();
        }
        if !changed {
            return;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rectangle(w: usize, h: usize, x0: usize, y0: usize, rw: usize, rh: usize) -> Image<u8> {
        let mut img = Image::new(w, h);
        for y in y0..y0 + rh {
            for x in x0..x0 + rw {
                img.set(x, y, 1);
            }
        }
        img
    }

    #[test]
    fn the_skeleton_of_a_bar_is_its_medial_line() {
        let input = rectangle(30, 11, 3, 3, 24, 5);
        let mut out = Image::new(30, 11);
        skeletonize(&input, &mut out, &mut SkeletonScratch::new(330));
        let on: Vec<(usize, usize)> = (0..330)
            .filter(|&i| out.as_slice()[i] == 255)
            .map(|i| (i % 30, i / 30))
            .collect();
        assert!(on.len() >= 15, "{on:?}");
        // Most skeleton pixels lie on the middle row (y = 5); the ends may bend.
        let middle = on.iter().filter(|&&(_, y)| y == 5).count();
        assert!(middle as f32 >= 0.8 * on.len() as f32, "{on:?}");
    }

    #[test]
    fn the_skeleton_is_a_subset_and_idempotent() {
        let mut input = rectangle(24, 24, 4, 4, 14, 9);
        for y in 10..20 {
            for x in 8..13 {
                input.set(x, y, 1);
            }
        }
        let mut scratch = SkeletonScratch::new(576);
        let mut once = Image::new(24, 24);
        skeletonize(&input, &mut once, &mut scratch);
        assert!(
            once.as_slice()
                .iter()
                .zip(input.as_slice())
                .all(|(&s, &i)| s == 0 || i != 0),
            "subset"
        );
        assert!(once.as_slice().contains(&255));
        let mut twice = Image::new(24, 24);
        skeletonize(&once, &mut twice, &mut scratch);
        assert_eq!(once, twice, "idempotent");
    }
}
