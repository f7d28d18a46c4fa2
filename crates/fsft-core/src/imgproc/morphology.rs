//! Binary morphology with a 3×3 square structuring element: erosion, dilation, opening
//! (erosion then dilation: removes specks) and closing (dilation then erosion: fills pinholes).
//!
//! Foreground is any non-zero pixel; outputs hold 255 or 0. Border policy as OpenCV's default
//! for morphology: pixels outside the image never change the result (they count as foreground
//! for erosion and background for dilation), so a shape touching the border is not eroded from
//! outside. Opening and closing use a caller-provided intermediate image.

use crate::image::Image;

/// Pixels of a row the horizontal pass reads into a local block at a time (with one neighbour
/// on each side): a fixed-size loop the compiler vectorises.
const CHUNK: usize = 32;

/// The extreme of two values: the minimum for erosion, the maximum for dilation.
#[inline]
fn pick<const ERODE: bool>(a: u8, b: u8) -> u8 {
    if ERODE { a.min(b) } else { a.max(b) }
}

fn apply<const ERODE: bool>(input: &Image<u8>, out: &mut Image<u8>) {
    assert!(input.same_size(out), "morphology: image sizes differ");
    let (w, h) = (input.width(), input.height());
    let src = input.as_slice();
    let dst = out.as_mut_slice();
    // On a binary image, erosion is "the window's minimum is non-zero", dilation "its maximum
    // is". The window is clipped to the image, so outside pixels never change the result.
    // Separable: the column extreme over the (up to) three rows into the output row, then the
    // extreme of each pixel's left, own and right column values, in place, a block at a time.
    for y in 0..h {
        let row = &mut dst[y * w..(y + 1) * w];
        row.copy_from_slice(&src[y * w..(y + 1) * w]);
        for ny in [y.wrapping_sub(1), y + 1] {
            if ny < h {
                for (o, &v) in row.iter_mut().zip(&src[ny * w..(ny + 1) * w]) {
                    *o = pick::<ERODE>(*o, v);
                }
            }
        }
        horizontal::<ERODE>(row);
    }
}

/// `row[x] ← 255 if extreme(row[x−1], row[x], row[x+1]) ≠ 0 else 0`, the window clipped at
/// the ends (a missing neighbour repeats the end pixel, which leaves the extreme unchanged).
fn horizontal<const ERODE: bool>(row: &mut [u8]) {
    let w = row.len();
    let Some(&first) = row.first() else { return };
    // `local[i]` is the column value left of the block's pixel `i`; the block's pixels are
    // `local[1..=len]`, then its right neighbour, read before the next block is overwritten.
    let mut left = first;
    let mut x = 0;
    while x < w {
        let end = (x + CHUNK).min(w);
        let len = end - x;
        let mut local = [0u8; CHUNK + 2];
        local[0] = left;
        local[1..=len].copy_from_slice(&row[x..end]);
        local[len + 1] = if end < w { row[end] } else { row[end - 1] };
        left = row[end - 1];
        let binary = |i: usize| {
            let v = pick::<ERODE>(pick::<ERODE>(local[i], local[i + 1]), local[i + 2]);
            if v != 0 { 255 } else { 0 }
        };
        if len == CHUNK {
            let block: &mut [u8; CHUNK] = (&mut row[x..end]).try_into().expect("a full block");
            for (i, o) in block.iter_mut().enumerate() {
                *o = binary(i);
            }
        } else {
            for (i, o) in row[x..end].iter_mut().enumerate() {
                *o = binary(i);
            }
        }
        x = end;
    }
}

/// 3×3 erosion.
///
/// # Panics
/// When the images differ in size.
pub fn erode(input: &Image<u8>, out: &mut Image<u8>) {
    apply::<true>(input, out);
}

/// 3×3 dilation.
///
/// # Panics
/// When the images differ in size.
pub fn dilate(input: &Image<u8>, out: &mut Image<u8>) {
    apply::<false>(input, out);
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

    /// The definition: the extreme over the 3×3 window clipped to the image, binarised.
    fn naive(input: &Image<u8>, erode: bool) -> Image<u8> {
        let (w, h) = (input.width(), input.height());
        let mut out = Image::new(w, h);
        for y in 0..h {
            for x in 0..w {
                let mut v = input.at(x, y);
                for ny in y.saturating_sub(1)..(y + 2).min(h) {
                    for nx in x.saturating_sub(1)..(x + 2).min(w) {
                        let n = input.at(nx, ny);
                        v = if erode { v.min(n) } else { v.max(n) };
                    }
                }
                out.set(x, y, if v != 0 { 255 } else { 0 });
            }
        }
        out
    }

    #[test]
    fn erosion_and_dilation_match_the_clipped_window_definition() {
        let mut state = 0x9e37_79b9_u32;
        // Widths around the block size, and degenerate ones.
        for (w, h) in [
            (1, 1),
            (1, 5),
            (5, 1),
            (31, 3),
            (32, 4),
            (33, 7),
            (70, 9),
            (97, 2),
        ] {
            let mut img = Image::<u8>::new(w, h);
            for y in 0..h {
                for x in 0..w {
                    state ^= state << 13;
                    state ^= state >> 17;
                    state ^= state << 5;
                    // Mostly foreground, so that erosion keeps something.
                    img.set(
                        x,
                        y,
                        u8::from(!state.is_multiple_of(5)) * (1 + (state >> 8) as u8 % 200),
                    );
                }
            }
            let mut out = Image::new(w, h);
            erode(&img, &mut out);
            assert_eq!(
                out.as_slice(),
                naive(&img, true).as_slice(),
                "erode {w}x{h}"
            );
            dilate(&img, &mut out);
            assert_eq!(
                out.as_slice(),
                naive(&img, false).as_slice(),
                "dilate {w}x{h}"
            );
        }
    }
}
