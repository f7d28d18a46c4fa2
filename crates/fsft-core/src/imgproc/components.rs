//! Connected components of a binary image (8-connectivity), with their boxes, areas and the sum of
//! a score map over them.
//!
//! Flood fill from each unlabelled foreground pixel in row-major order, with a stack reserved to
//! the pixel count (each pixel is pushed once, when it is labelled). Components beyond the
//! capacity of `out` are labelled but not reported (the count of dropped ones is returned).
//! Labels are 1-based; 0 is background. The set of components does not depend on scan order;
//! their order in `out` is that of their first pixel in row-major order.

use crate::image::Image;

/// One component.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Component {
    /// Left, top, right (exclusive), bottom (exclusive), pixels.
    pub bounds: (usize, usize, usize, usize),
    /// Pixels in the component.
    pub area: usize,
    /// Sum of the score map over the component.
    pub score: f32,
}

/// Buffers for [`connected_components`].
#[derive(Clone, Debug)]
pub struct ComponentScratch {
    labels: Vec<u32>,
    stack: Vec<usize>,
}

impl ComponentScratch {
    /// Buffers for images of `pixels` pixels.
    #[must_use]
    pub fn new(pixels: usize) -> Self {
        Self {
            labels: vec![0; pixels],
            stack: Vec::with_capacity(pixels),
        }
    }
}

/// Finds the components of `mask` (non-zero = foreground), summing `score` over each, into `out`
/// (cleared; never grown past its capacity). Returns the number of components not reported.
///
/// # Panics
/// When `mask` and `score` differ in size or the scratch is too small.
pub fn connected_components(
    mask: &Image<u8>,
    score: &Image<f32>,
    out: &mut Vec<Component>,
    scratch: &mut ComponentScratch,
) -> usize {
    assert!(
        mask.same_size(score),
        "connected_components: image sizes differ"
    );
    let (w, h) = (mask.width(), mask.height());
    assert!(
        scratch.labels.len() >= w * h && scratch.stack.capacity() >= w * h,
        "connected_components: scratch too small"
    );
    let labels = &mut scratch.labels[..w * h];
    labels.fill(0);
    out.clear();
    let (m, s) = (mask.as_slice(), score.as_slice());
    let mut dropped = 0;
    let mut next = 0u32;
    for start in 0..w * h {
        if m[start] == 0 || labels[start] != 0 {
            continue;
        }
        next += 1;
        labels[start] = next;
        scratch.stack.clear();
        scratch.stack.push(start);
        let mut c = Component {
            bounds: (usize::MAX, usize::MAX, 0, 0),
            area: 0,
            score: 0.0,
        };
        while let Some(i) = scratch.stack.pop() {
            let (x, y) = (i % w, i / w);
            c.area += 1;
            c.score += s[i];
            c.bounds = (
                c.bounds.0.min(x),
                c.bounds.1.min(y),
                c.bounds.2.max(x + 1),
                c.bounds.3.max(y + 1),
            );
            for ny in y.saturating_sub(1)..=(y + 1).min(h - 1) {
                for nx in x.saturating_sub(1)..=(x + 1).min(w - 1) {
                    let j = ny * w + nx;
                    if m[j] != 0 && labels[j] == 0 {
                        labels[j] = next;
                        scratch.stack.push(j);
                    }
                }
            }
        }
        if out.len() < out.capacity() {
            out.push(c);
        } else {
            dropped += 1;
        }
    }
    dropped
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn two_blobs_and_a_diagonal_chain() {
        let mut mask = Image::<u8>::new(10, 6);
        for (x, y) in [(1, 1), (2, 1), (1, 2), (2, 2), (6, 1), (7, 2), (8, 3)] {
            mask.set(x, y, 1);
        }
        let score = Image::from_rows(&[[1.0f32; 10]; 6]);
        let mut out = Vec::with_capacity(8);
        let dropped = connected_components(&mask, &score, &mut out, &mut ComponentScratch::new(60));
        assert_eq!(dropped, 0);
        assert_eq!(
            out.len(),
            2,
            "the diagonal chain is one 8-connected component"
        );
        assert_eq!(out[0].bounds, (1, 1, 3, 3));
        assert_eq!(out[0].area, 4);
        assert_eq!(out[1].bounds, (6, 1, 9, 4));
        assert!((out[1].score - 3.0).abs() < 1e-6);
        let mut small = Vec::with_capacity(1);
        assert_eq!(
            connected_components(&mask, &score, &mut small, &mut ComponentScratch::new(60)),
            1
        );
    }
}
