//! The maximum over a `W × W` window centred on each pixel (grey dilation with a square,
//! `scipy.ndimage.maximum_filter` with `mode='nearest'` on the interior): the
//! `max_{(u,v) ∈ N(x,y)} D(u,v)` of the paper's spatial compactness Φ. Pixels outside the
//! image are ignored (the window is clipped). Separable: rows into the scratch, then columns;
//! O(width·height·W).

use crate::image::Image;
use crate::imgproc::filter_rows;

/// Writes the `window × window` maximum of `input` into `out` (`window` even is rounded up).
///
/// # Panics
/// When the images differ in size or the scratch is smaller.
pub fn max_filter(
    input: &Image<f32>,
    window: usize,
    out: &mut Image<f32>,
    scratch: &mut Image<f32>,
) {
    assert!(input.same_size(out), "max_filter: image sizes differ");
    let (w, h) = (input.width(), input.height());
    scratch.reshape(w, h);
    let r = window / 2;
    let src = input.as_slice();
    let rows = scratch.as_mut_slice();
    filter_rows(
        src,
        rows,
        w,
        r,
        f32::NEG_INFINITY,
        |_, out, line| {
            for (o, &v) in out.iter_mut().zip(line) {
                *o = o.max(v);
            }
        },
        |line, x| {
            line[x.saturating_sub(r)..(x + r + 1).min(w)]
                .iter()
                .copied()
                .fold(f32::NEG_INFINITY, f32::max)
        },
    );
    let dst = out.as_mut_slice();
    for y in 0..h {
        let row = &mut dst[y * w..(y + 1) * w];
        row.fill(f32::NEG_INFINITY);
        for sy in y.saturating_sub(r)..(y + r + 1).min(h) {
            for (o, &v) in row.iter_mut().zip(&rows[sy * w..(sy + 1) * w]) {
                *o = o.max(v);
            }
        }
    }
}

#[cfg(test)]
#[allow(clippy::float_cmp)] // maxima are selected, not computed
mod tests {
    use super::*;

    #[test]
    fn a_peak_spreads_to_its_window_only() {
        let mut input = Image::new(9, 9);
        input.set(4, 4, 5.0);
        input.set(0, 0, 1.0);
        let (mut out, mut scratch) = (Image::new(9, 9), Image::new(9, 9));
        max_filter(&input, 3, &mut out, &mut scratch);
        for y in 0..9usize {
            for x in 0..9usize {
                let expected = if x.abs_diff(4) <= 1 && y.abs_diff(4) <= 1 {
                    5.0
                } else if x <= 1 && y <= 1 {
                    1.0
                } else {
                    0.0
                };
                assert_eq!(out.at(x, y), expected, "({x}, {y})");
            }
        }
    }
}
