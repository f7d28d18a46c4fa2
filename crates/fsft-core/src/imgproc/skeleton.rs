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
    /// The pixels each subiteration's table must look at next.
    candidates: [Vec<usize>; 2],
    /// Bit `k` set: the pixel is in `candidates[k]`.
    queued: Vec<u8>,
}

impl SkeletonScratch {
    /// Buffers for images of up to `pixels` pixels.
    #[must_use]
    pub fn new(pixels: usize) -> Self {
        Self {
            deletions: Vec::with_capacity(pixels),
            candidates: [Vec::with_capacity(pixels), Vec::with_capacity(pixels)],
            queued: vec![0; pixels],
        }
    }
}

/// Writes the skeleton of `input` into `out`.
///
/// Only pixels whose neighbourhood changed since their subiteration last looked at them are
/// looked at again (a pixel kept once is kept while its neighbours stay), so the cost is the
/// foreground plus the deletions' neighbours, not a scan of the image per pass: a filled blob
/// of side `s` takes about `s / 2` passes.
///
/// # Panics
/// When the images differ in size or the scratch is smaller than the image.
pub fn skeletonize(input: &Image<u8>, out: &mut Image<u8>, scratch: &mut SkeletonScratch) {
    assert!(input.same_size(out), "skeletonize: image sizes differ");
    let n = input.as_slice().len();
    assert!(
        scratch.deletions.capacity() >= n && scratch.queued.len() >= n,
        "skeletonize: scratch too small"
    );
    let (w, h) = (input.width(), input.height());
    let SkeletonScratch {
        deletions,
        candidates,
        queued,
    } = scratch;
    for c in candidates.iter_mut() {
        c.clear();
    }
    queued[..n].fill(0);
    for (i, (o, &v)) in out
        .as_mut_slice()
        .iter_mut()
        .zip(input.as_slice())
        .enumerate()
    {
        *o = if v != 0 { 255 } else { 0 };
        if v != 0 {
            candidates[0].push(i);
            candidates[1].push(i);
            queued[i] = 0b11;
        }
    }
    let img = out.as_mut_slice();
    let tables = [&DELETE_FIRST, &DELETE_SECOND];
    // Two subiterations in a row that delete nothing: stable under both tables, as a pass of
    // the plain scan that deletes nothing.
    let (mut step, mut idle) = (0, 0);
    while idle < 2 {
        deletions.clear();
        for &i in &candidates[step] {
            queued[i] &= !(1 << step);
            if img[i] == 0 {
                continue;
            }
            let (x, y) = (i % w, i / w);
            let mask = if y > 0 && y + 1 < h && x > 0 && x + 1 < w {
                interior_mask(img, i, w)
            } else {
                border_mask(img, x, y, w, h)
            };
            if tables[step][usize::from(mask)] {
                deletions.push(i);
            }
        }
        candidates[step].clear();
        for &i in deletions.iter() {
            img[i] = 0;
        }
        for &i in deletions.iter() {
            let (x, y) = (i % w, i / w);
            for ny in y.saturating_sub(1)..(y + 2).min(h) {
                for nx in x.saturating_sub(1)..(x + 2).min(w) {
                    let j = ny * w + nx;
                    if img[j] == 0 {
                        continue;
                    }
                    for (k, list) in candidates.iter_mut().enumerate() {
                        if queued[j] & (1 << k) == 0 {
                            queued[j] |= 1 << k;
                            list.push(j);
                        }
                    }
                }
            }
        }
        idle = if deletions.is_empty() { idle + 1 } else { 0 };
        step ^= 1;
    }
}

/// The neighbours `P2..P9` (clockwise from north) of pixel `i` as bits 0..7, for a pixel off
/// the border.
#[inline]
fn interior_mask(img: &[u8], i: usize, w: usize) -> u8 {
    let on = |j: usize| u8::from(img[j] != 0);
    on(i - w)
        | on(i - w + 1) << 1
        | on(i + 1) << 2
        | on(i + w + 1) << 3
        | on(i + w) << 4
        | on(i + w - 1) << 5
        | on(i - 1) << 6
        | on(i - w - 1) << 7
}

/// [`interior_mask`] for a border pixel: outside the image is background.
fn border_mask(img: &[u8], x: usize, y: usize, w: usize, h: usize) -> u8 {
    let (xi, yi) = (x as isize, y as isize);
    let at = |dx: isize, dy: isize| -> u8 {
        let (u, v) = (xi + dx, yi + dy);
        if u < 0 || v < 0 || u as usize >= w || v as usize >= h {
            0
        } else {
            u8::from(img[v as usize * w + u as usize] != 0)
        }
    };
    at(0, -1)
        | at(1, -1) << 1
        | at(1, 0) << 2
        | at(1, 1) << 3
        | at(0, 1) << 4
        | at(-1, 1) << 5
        | at(-1, 0) << 6
        | at(-1, -1) << 7
}

/// Bit `k` of `m`.
const fn bit(m: usize, k: usize) -> usize {
    (m >> k) & 1
}

/// Whether a foreground pixel with neighbour mask `m` (bit k is `P(k+2)`) is deleted in the
/// first (`second = false`) or second subiteration.
const fn deletes(m: usize, second: bool) -> bool {
    let b = m.count_ones();
    let mut a = 0;
    let mut k = 0;
    while k < 8 {
        if bit(m, k) == 0 && bit(m, (k + 1) % 8) == 1 {
            a += 1;
        }
        k += 1;
    }
    let (p2, p4, p6, p8) = (bit(m, 0), bit(m, 2), bit(m, 4), bit(m, 6));
    let cond = if second {
        p2 * p4 * p8 == 0 && p2 * p6 * p8 == 0
    } else {
        p2 * p4 * p6 == 0 && p4 * p6 * p8 == 0
    };
    b >= 2 && b <= 6 && a == 1 && cond
}

const fn table(second: bool) -> [bool; 256] {
    let mut t = [false; 256];
    let mut m = 0;
    while m < 256 {
        t[m] = deletes(m, second);
        m += 1;
    }
    t
}

/// Deletion decisions of the two subiterations for every neighbourhood.
const DELETE_FIRST: [bool; 256] = table(false);
const DELETE_SECOND: [bool; 256] = table(true);

#[cfg(test)]
mod tests {
    use super::*;

    /// Zhang–Suen written out per pixel from the module's definition (the oracle of the
    /// table-driven version).
    fn reference(input: &Image<u8>) -> Vec<u8> {
        let (w, h) = (input.width() as isize, input.height() as isize);
        let mut img: Vec<u8> = input.as_slice().iter().map(|&v| u8::from(v != 0)).collect();
        let at = |img: &[u8], x: isize, y: isize| {
            if x < 0 || y < 0 || x >= w || y >= h {
                0
            } else {
                img[(y * w + x) as usize]
            }
        };
        loop {
            let mut changed = false;
            for step in 0..2 {
                let mut deletions = Vec::new();
                for y in 0..h {
                    for x in 0..w {
                        if img[(y * w + x) as usize] == 0 {
                            continue;
                        }
                        let p = [
                            at(&img, x, y - 1),
                            at(&img, x + 1, y - 1),
                            at(&img, x + 1, y),
                            at(&img, x + 1, y + 1),
                            at(&img, x, y + 1),
                            at(&img, x - 1, y + 1),
                            at(&img, x - 1, y),
                            at(&img, x - 1, y - 1),
                        ];
                        let b: u8 = p.iter().sum();
                        let a = (0..8).filter(|&k| p[k] == 0 && p[(k + 1) % 8] == 1).count();
                        let cond = if step == 0 {
                            p[0] * p[2] * p[4] == 0 && p[2] * p[4] * p[6] == 0
                        } else {
                            p[0] * p[2] * p[6] == 0 && p[0] * p[4] * p[6] == 0
                        };
                        if (2..=6).contains(&b) && a == 1 && cond {
                            deletions.push((y * w + x) as usize);
                        }
                    }
                }
                for &i in &deletions {
                    img[i] = 0;
                }
                changed |= !deletions.is_empty();
            }
            if !changed {
                return img.iter().map(|&v| v * 255).collect();
            }
        }
    }

    #[test]
    fn the_table_driven_thinning_equals_the_definition() {
        let mut seed = 99u64;
        let mut next = move || {
            seed = seed.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1);
            (seed >> 33) as usize
        };
        for (w, h) in [(1, 1), (3, 2), (17, 9), (64, 64), (112, 80)] {
            for _ in 0..6 {
                let mut input = Image::new(w, h);
                // Blobs and strokes touching the borders, plus speckle.
                for _ in 0..(w * h / 40).max(1) {
                    let r = if next() % 8 == 0 {
                        1 + next() % 20
                    } else {
                        1 + next() % 4
                    };
                    let (cx, cy) = (next() % w, next() % h);
                    for y in cy.saturating_sub(r)..(cy + r).min(h) {
                        for x in cx.saturating_sub(r)..(cx + r).min(w) {
                            input.set(x, y, 1);
                        }
                    }
                }
                let mut out = Image::new(w, h);
                skeletonize(&input, &mut out, &mut SkeletonScratch::new(w * h));
                assert_eq!(out.as_slice(), reference(&input).as_slice(), "{w}x{h}");
            }
        }
    }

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
