//! The mean over a `W × W` window centred on each pixel (`W` odd; OpenCV `cv2.blur` with
//! `ksize = (W, W)`), the `x̄` of the paper's direction consistency Γ. Border policy:
//! reflect-101, OpenCV's default. Separable: a horizontal pass into the scratch, then a
//! vertical one; O(width·height·W).

use crate::image::Image;
use crate::imgproc::{filter_rows, reflect101};

/// Writes the `window × window` mean of `input` into `out` (`window` even is rounded up to odd).
///
/// # Panics
/// When the images differ in size or the scratch is smaller.
pub fn box_mean(input: &Image<f32>, window: usize, out: &mut Image<f32>, scratch: &mut Image<f32>) {
    assert!(input.same_size(out), "box_mean: image sizes differ");
    let (w, h) = (input.width(), input.height());
    scratch.reshape(w, h);
    if w == 0 || h == 0 {
        return;
    }
    let r = (window / 2) as isize;
    let scale = 1.0 / (2 * r + 1) as f32;
    let src = input.as_slice();
    let rows = scratch.as_mut_slice();
    filter_rows(
        src,
        rows,
        w,
        r as usize,
        0.0,
        |_, out, line| {
            for (o, &v) in out.iter_mut().zip(line) {
                *o += v * scale;
            }
        },
        |line, x| {
            (-r..=r)
                .map(|k| line[reflect101(x as isize + k, w)])
                .sum::<f32>()
                * scale
        },
    );
    let dst = out.as_mut_slice();
    for y in 0..h {
        let row = &mut dst[y * w..(y + 1) * w];
        row.fill(0.0);
        for k in -r..=r {
            let sy = reflect101(y as isize + k, h);
            for (o, &v) in row.iter_mut().zip(&rows[sy * w..(sy + 1) * w]) {
                *o += v * scale;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matches_a_direct_mean_inside_and_keeps_constants() {
        let rows: Vec<[f32; 9]> = (0..8)
            .map(|y| std::array::from_fn(|x| ((x * 7 + y * 3) % 5) as f32))
            .collect();
        let input = Image::from_rows(&rows);
        let (mut out, mut scratch) = (Image::new(9, 8), Image::new(9, 8));
        box_mean(&input, 3, &mut out, &mut scratch);
        for y in 1..7 {
            for x in 1..8 {
                let mut sum = 0.0;
                for j in 0..3 {
                    for i in 0..3 {
                        sum += input.at(x + i - 1, y + j - 1);
                    }
                }
                assert!((out.at(x, y) - sum / 9.0).abs() < 1e-5, "({x}, {y})");
            }
        }
        let flat = Image::from_rows(&[[2.0f32; 5]; 5]);
        let mut out = Image::new(5, 5);
        box_mean(&flat, 5, &mut out, &mut scratch);
        assert!(out.as_slice().iter().all(|&v| (v - 2.0).abs() < 1e-5));
    }
}
