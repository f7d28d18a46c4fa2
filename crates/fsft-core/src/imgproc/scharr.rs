//! Scharr derivatives (OpenCV `cv2.Scharr`, `ksize = -1`): the 3×3 kernels
//!
//! ```text
//! SCHARR_X = [[-3, 0, 3], [-10, 0, 10], [-3, 0, 3]]      SCHARR_Y = SCHARR_Xᵀ
//! ```
//!
//! applied as a correlation (as OpenCV does), unnormalised (a unit ramp along x gives 32).
//! Border policy: reflect-101 (`gfedcb|abcdefgh|gfedcba`), OpenCV's `BORDER_DEFAULT`, so a
//! parity test with `cv2.Scharr` matches to rounding. `f32` in and out; O(width·height).

use crate::image::Image;
use crate::imgproc::reflect101;

/// The x kernel (rows top to bottom).
pub const SCHARR_X: [[i32; 3]; 3] = [[-3, 0, 3], [-10, 0, 10], [-3, 0, 3]];
/// The y kernel.
pub const SCHARR_Y: [[i32; 3]; 3] = [[-3, -10, -3], [0, 0, 0], [3, 10, 3]];

/// Writes the x and y Scharr derivatives of `input` into `dx` and `dy`.
///
/// # Panics
/// When the three images differ in size (a caller bug).
pub fn scharr(input: &Image<f32>, dx: &mut Image<f32>, dy: &mut Image<f32>) {
    assert!(
        input.same_size(dx) && input.same_size(dy),
        "scharr: image sizes differ"
    );
    let (w, h) = (input.width(), input.height());
    if w == 0 || h == 0 {
        return;
    }
    let src = input.as_slice();
    // Inside, without the border index arithmetic.
    if w >= 3 && h >= 3 {
        let (x_derivative, y_derivative) = (dx.as_mut_slice(), dy.as_mut_slice());
        for y in 1..h - 1 {
            let (a, b, c) = (
                &src[(y - 1) * w..y * w],
                &src[y * w..(y + 1) * w],
                &src[(y + 1) * w..(y + 2) * w],
            );
            let n = w - 2;
            let (a0, a1, a2) = (&a[..n], &a[1..=n], &a[2..]);
            let (b0, b2) = (&b[..n], &b[2..]);
            let (c0, c1, c2) = (&c[..n], &c[1..=n], &c[2..]);
            let gx = &mut x_derivative[y * w + 1..y * w + 1 + n];
            for (o, ((&l, &r), ((&ml, &mr), (&bl, &br)))) in gx.iter_mut().zip(
                a0.iter()
                    .zip(a2)
                    .zip(b0.iter().zip(b2).zip(c0.iter().zip(c2))),
            ) {
                *o = 3.0 * (r - l + br - bl) + 10.0 * (mr - ml);
            }
            let gy = &mut y_derivative[y * w + 1..y * w + 1 + n];
            for (o, ((&tl, &bl), ((&tm, &bm), (&tr, &br)))) in gy.iter_mut().zip(
                a0.iter()
                    .zip(c0)
                    .zip(a1.iter().zip(c1).zip(a2.iter().zip(c2))),
            ) {
                *o = 3.0 * (bl - tl + br - tr) + 10.0 * (bm - tm);
            }
        }
    }
    for y in 0..h {
        let border_row = y == 0 || y + 1 >= h;
        let rows = [
            reflect101(y as isize - 1, h),
            y,
            reflect101(y as isize + 1, h),
        ];
        for x in 0..w {
            if !border_row && x > 0 && x + 1 < w {
                continue;
            }
            let cols = [
                reflect101(x as isize - 1, w),
                x,
                reflect101(x as isize + 1, w),
            ];
            let (mut gx, mut gy) = (0.0f32, 0.0f32);
            for (ky, &r) in rows.iter().enumerate() {
                for (kx, &c) in cols.iter().enumerate() {
                    let v = src[r * w + c];
                    gx += SCHARR_X[ky][kx] as f32 * v;
                    gy += SCHARR_Y[ky][kx] as f32 * v;
                }
            }
            dx.set(x, y, gx);
            dy.set(x, y, gy);
        }
    }
}

/// Writes `√(dx² + dy²)` into `magnitude`.
///
/// # Panics
/// When the images differ in size.
pub fn gradient_magnitude(dx: &Image<f32>, dy: &Image<f32>, magnitude: &mut Image<f32>) {
    assert!(
        dx.same_size(dy) && dx.same_size(magnitude),
        "gradient_magnitude: image sizes differ"
    );
    for ((m, &a), &b) in magnitude
        .as_mut_slice()
        .iter_mut()
        .zip(dx.as_slice())
        .zip(dy.as_slice())
    {
        // `hypot`'s overflow care is not needed at these magnitudes, and it is slow.
        *m = (a * a + b * b).sqrt();
    }
}

#[cfg(test)]
#[allow(clippy::float_cmp, clippy::needless_range_loop)] // exact kernel values; kernel indices
mod tests {
    use super::*;

    #[test]
    fn constant_image_has_no_gradient() {
        let input = Image::from_rows(&[[5.0f32; 6]; 5]);
        let (mut dx, mut dy) = (Image::new(6, 5), Image::new(6, 5));
        scharr(&input, &mut dx, &mut dy);
        assert!(dx.as_slice().iter().chain(dy.as_slice()).all(|&v| v == 0.0));
    }

    #[test]
    fn a_unit_ramp_gives_thirty_two() {
        let rows: Vec<[f32; 7]> = (0..5).map(|_| std::array::from_fn(|x| x as f32)).collect();
        let input = Image::from_rows(&rows);
        let (mut dx, mut dy) = (Image::new(7, 5), Image::new(7, 5));
        scharr(&input, &mut dx, &mut dy);
        for y in 0..5 {
            for x in 1..6 {
                assert_eq!(dx.at(x, y), 32.0, "({x}, {y})");
                assert_eq!(dy.at(x, y), 0.0);
            }
            // Reflect-101 mirrors the ramp at the border: the derivative there is 0.
            assert_eq!(dx.at(0, y), 0.0);
        }
    }

    #[test]
    fn matches_a_direct_convolution_inside() {
        let mut s = 7u32;
        let rows: Vec<[f32; 9]> = (0..8)
            .map(|_| {
                std::array::from_fn(|_| {
                    s = s.wrapping_mul(1_103_515_245).wrapping_add(12_345);
                    (s >> 16) as f32 / 65_536.0
                })
            })
            .collect();
        let input = Image::from_rows(&rows);
        let (mut dx, mut dy) = (Image::new(9, 8), Image::new(9, 8));
        scharr(&input, &mut dx, &mut dy);
        for y in 1..7 {
            for x in 1..8 {
                let mut gx = 0.0;
                for j in 0..3 {
                    for i in 0..3 {
                        gx += SCHARR_X[j][i] as f32 * input.at(x + i - 1, y + j - 1);
                    }
                }
                assert!((dx.at(x, y) - gx).abs() < 1e-4);
            }
        }
    }

    #[test]
    #[should_panic(expected = "image sizes differ")]
    fn size_mismatch_rejected() {
        let input = Image::<f32>::new(4, 4);
        scharr(&input, &mut Image::new(4, 3), &mut Image::new(4, 4));
    }
}
