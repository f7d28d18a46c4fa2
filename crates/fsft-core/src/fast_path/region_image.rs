//! The region image: the window's binary occupancy in a square around the prediction, the
//! surface every candidate patch and the mean-shift refinement read (step 5 of the fast
//! pathway). When patches are sampled coarser than a pixel it also keeps the sums of the
//! `bin × bin` blocks, so a coarse patch sample is one read.

use crate::fast_path::event_filter::EventWindow;

/// Occupancy of the search region, row-major, `side²`, and its block sums. The planes are
/// allocated for the largest side; [`RegionImage::set_side`] chooses the side of each packet.
#[derive(Clone, Debug)]
pub(crate) struct RegionImage {
    pixels: Vec<f32>,
    side: usize,
    max_side: usize,
    /// Region pixels per patch sample along each axis (1 unless the patch is wider than
    /// `max_fft_size`).
    bin: usize,
    /// With `bin > 1`: the sums of the `bin × bin` blocks of the image, each at its top-left
    /// pixel, and the row sums they are made from.
    binned: Vec<f32>,
    binned_rows: Vec<f32>,
}

impl RegionImage {
    /// A `side × side` image for patches sampled every `bin` px (allocates its planes).
    #[cfg(test)]
    pub(crate) fn new(side: usize, bin: usize) -> Self {
        Self::with_max_side(side, side, bin)
    }

    /// A `side × side` image that [`Self::set_side`] may grow up to `max_side × max_side`, for
    /// patches sampled every `bin` px (allocates its planes for `max_side`).
    pub(crate) fn with_max_side(side: usize, max_side: usize, bin: usize) -> Self {
        let max_side = max_side.max(side);
        let binned_len = if bin > 1 { max_side * max_side } else { 0 };
        Self {
            pixels: vec![0.0; max_side * max_side],
            side,
            max_side,
            bin,
            binned: vec![0.0; binned_len],
            binned_rows: vec![0.0; binned_len],
        }
    }

    /// Side, px.
    pub(crate) fn side(&self) -> usize {
        self.side
    }

    /// Sets the side of the next fills, px (at most the allocated one).
    pub(crate) fn set_side(&mut self, side: usize) {
        self.side = side.min(self.max_side);
    }

    /// Pixels per patch sample.
    pub(crate) fn bin(&self) -> usize {
        self.bin
    }

    /// The occupancy, row-major.
    pub(crate) fn pixels(&self) -> &[f32] {
        &self.pixels[..self.side * self.side]
    }

    /// The block sums (empty unless `bin > 1`).
    pub(crate) fn block_sums(&self) -> &[f32] {
        let n = if self.bin > 1 {
            self.side * self.side
        } else {
            0
        };
        &self.binned[..n]
    }

    /// The sensor pixel at the top-left corner of the image centred at `center`.
    pub(crate) fn origin(&self, center: (f32, f32)) -> (i32, i32) {
        let half = (self.side / 2) as f32;
        (
            (center.0 - half).floor() as i32,
            (center.1 - half).floor() as i32,
        )
    }

    /// Sets each pixel to 1 where `on(x, y)`, else 0 (block sums are not updated).
    #[cfg(test)]
    pub(crate) fn set_pixels_for_test(&mut self, on: impl Fn(usize, usize) -> bool) {
        let side = self.side;
        for (i, v) in self.pixels[..side * side].iter_mut().enumerate() {
            *v = f32::from(u8::from(on(i % side, i / side)));
        }
    }

    /// Fills the image with the window's occupancy around `center` at time `now`.
    pub(crate) fn fill(&mut self, window: &EventWindow, center: (f32, f32), now: i64) {
        let side = self.side;
        let n = side * side;
        let (x0, y0) = self.origin(center);
        for (r, row) in self.pixels[..n].chunks_exact_mut(side).enumerate() {
            window.occupancy_row(x0, y0 + r as i32, now, row);
        }
        if self.bin > 1 {
            block_sums(
                &self.pixels[..n],
                side,
                self.bin,
                &mut self.binned_rows[..n],
                &mut self.binned[..n],
            );
        }
    }
}

/// `out[y][x] = Σ region[y + dy][x + dx]` over `dy, dx < bin`, the block clipped to the
/// `side × side` region (pixels past its right and bottom edges count 0); `rows` holds the
/// horizontal sums.
fn block_sums(region: &[f32], side: usize, bin: usize, rows: &mut [f32], out: &mut [f32]) {
    for (line, sums) in region.chunks_exact(side).zip(rows.chunks_exact_mut(side)) {
        sums.copy_from_slice(line);
        for dx in 1..bin.min(side) {
            for (s, &v) in sums[..side - dx].iter_mut().zip(&line[dx..]) {
                *s += v;
            }
        }
    }
    for y in 0..side {
        let out_row = &mut out[y * side..(y + 1) * side];
        out_row.copy_from_slice(&rows[y * side..(y + 1) * side]);
        for dy in 1..bin.min(side - y) {
            for (o, &v) in out_row
                .iter_mut()
                .zip(&rows[(y + dy) * side..(y + dy + 1) * side])
            {
                *o += v;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::block_sums;

    #[test]
    fn block_sums_are_the_clipped_block_totals() {
        let side = 7;
        let region: Vec<f32> = (0..side * side).map(|i| ((i * 37) % 5) as f32).collect();
        for bin in [1, 2, 3, 8] {
            let (mut rows, mut out) = (vec![0.0; side * side], vec![0.0; side * side]);
            block_sums(&region, side, bin, &mut rows, &mut out);
            for y in 0..side {
                for x in 0..side {
                    let mut total = 0.0;
                    for dy in 0..bin {
                        for dx in 0..bin {
                            if y + dy < side && x + dx < side {
                                total += region[(y + dy) * side + x + dx];
                            }
                        }
                    }
                    assert!(
                        (out[y * side + x] - total).abs() < 1e-6,
                        "bin {bin} at ({x}, {y})"
                    );
                }
            }
        }
    }
}
