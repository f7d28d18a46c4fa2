//! Binary morphology with a 3×3 square structuring element: erosion, dilation, opening
//! (erosion then dilation: removes specks) and closing (dilation then erosion: fills pinholes).
//!
//! Foreground is any non-zero pixel; outputs hold 255 or 0. Border policy as OpenCV's default
//! for morphology: pixels outside the image never change the result (they count as foreground
//! for erosion and background for dilation), so a shape touching the border is not eroded from
//! outside. Opening and closing use a caller-provided intermediate image.

use crate::image::Image;

#[derive(Clone, Copy, PartialEq, Eq)]
enum Operation {
    Erode,
    Dilate,
}

fn apply(input: &Image<u8>, out: &mut Image<u8>, operation: Operation) {
    assert!(input.same_size(out), "morphology: image sizes differ");
    let (w, h) = (input.width(), input.height());
    let src = input.as_slice();
    let dst = out.as_mut_slice();
    // On a binary image, erosion is "the window's minimum is non-zero", dilation "its maximum
    // is". The window is clipped to the image, so outside pixels never change the result.
    // Separable: the column extreme over the (up to) three rows into the output row, then the
    // extreme of each pixel's left, own and right column values, in place with a carry.
    let pick: fn(u8, u8) -> u8 = match operation {
        Operation::Erode => u8::min,
        Operation::Dilate => u8::max,
    };
    for y in 0..h {
        let row = &mut dst[y * w..(y + 1) * w];
        row.copy_from_slice(&src[y * w..(y + 1) * w]);
        for ny in [y.wrapping_sub(1), y + 1] {
            if ny < h {
                for (o, &v) in row.iter_mut().zip(&src[ny * w..(ny + 1) * w]) {
                    *o = pick(*o, v);
                }
            }
        }
        let mut previous = row.first().copied().unwrap_or(0);
        for x in 0..w {
            let here = row[x];
            let next = if x + 1 < w { row[x + 1] } else { here };
            row[x] = if pick(pick(previous, here), next) != 0 {
                255
            } else {
                0
            };
            previous = here;
        }
    }
}

/// 3×3 erosion.
///
/// # Panics
/// When the images differ in size.
pub fn erode(input: &Image<u8>, out: &mut Image<u8>) {
    apply(input, out, Operation::Erode);
}

/// 3×3 dilation.
///
/// # Panics
/// When the images differ in size.
pub fn dilate(input: &Image<u8>, out: &mut Image<u8>) {
    apply(input, out, Operation::Dilate);
}

/// Opening (erode, then dilate), through `scratch`.
///
/// # Panics
/// When the images differ in size.
pub fn open(input: &Image<u8>, out: &mut Image<u8>, scratch: &mut Image<u8>) {
    erode(input, scratch);
    dilate(scratch, out);
}

/// Closing (dilate, then erode), through `scratch`.
///
/// # Panics
/// When the images differ in size.
pub fn close(input: &Image<u8>, out: &mut Image<u8>, scratch: &mut Image<u8>) {
    dilate(input, scratch);
    erode(scratch, out);
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 6×6 square, with a speck in a corner and/or a pinhole in it.
    fn square(extras: &[(usize, usize, u8)]) -> Image<u8> {
        let mut img = Image::<u8>::new(12, 12);
        for y in 3..9 {
            for x in 3..9 {
                img.set(x, y, 1);
            }
        }
        for &(x, y, v) in extras {
            img.set(x, y, v);
        }
        img
    }

    #[test]
    fn opening_removes_specks_and_closing_fills_holes() {
        let (mut out, mut scratch) = (Image::new(12, 12), Image::new(12, 12));
        close(&square(&[(5, 5, 0)]), &mut out, &mut scratch);
        assert_eq!(out.at(5, 5), 255, "the hole is filled");
        assert_eq!(out, {
            let mut full = square(&[]);
            full.as_mut_slice()
                .iter_mut()
                .for_each(|v| *v = if *v != 0 { 255 } else { 0 });
            full
        });
        open(&square(&[(0, 11, 1)]), &mut out, &mut scratch);
        assert_eq!(out.at(0, 11), 0, "the speck is gone");
        assert_eq!(out.at(3, 3), 255, "the square survives whole");
        assert_eq!(
            out.as_slice()
                .iter()
                .map(|&v| usize::from(v == 255))
                .sum::<usize>(),
            36
        );
    }
}
