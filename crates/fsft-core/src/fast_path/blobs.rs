//! The target's blob in the region image (the identity gate's view of the refinement): the
//! on pixels connected to the predicted box, so a separate object that comes within the
//! refinement's window does not pull the centroid towards it.
//!
//! The region image is cut into square cells of about a sixth of the box side
//! ([`cell_px`]); a cell is occupied when it holds an on pixel. The target's blob is every
//! occupied cell 8-connected, through occupied cells, to one that overlaps the predicted box
//! (half its size around the prediction, so the box's own outline seeds it). A look-alike a
//! cell or more away from the target and outside that box is another blob; one that touches
//! the target, or clutter that joins them, is part of it, as without the gate. With no occupied
//! cell in the predicted box there is no blob, and the refinement sees every on pixel.
//!
//! The planes are allocated by [`Blobs::new`] for the largest region; [`Blobs::select`]
//! allocates nothing.

use crate::fast_path::region_image::RegionImage;

/// Cells per box side (the larger side), about.
const CELLS_PER_BOX_SIDE: f32 = 6.0;
/// Smallest and largest cell, px.
const CELL_PX: (usize, usize) = (2, 8);

/// The cell side for a box of larger side `side_px`, px.
pub(crate) fn cell_px(side_px: f32) -> usize {
    ((side_px / CELLS_PER_BOX_SIDE).round() as usize).clamp(CELL_PX.0, CELL_PX.1)
}

/// The occupied cells of the region image and the target's blob among them.
#[derive(Clone, Debug)]
pub(crate) struct Blobs {
    /// Whether each cell is occupied, then whether it is the target's (1: occupied, 2: the
    /// target's), row-major, `cells × cells`.
    state: Vec<u8>,
    /// The flood's queue of cell indices.
    queue: Vec<u32>,
    /// For each column of the region image, its cell column.
    column_cell: Vec<u16>,
    cells: usize,
    cell: usize,
    /// Whether [`Self::select`] found the target's blob.
    found: bool,
    /// The target blob's bounding cells: first and last column, first and last row.
    span: (usize, usize, usize, usize),
    /// The target blob's cells.
    target_cells: usize,
}

/// Cell states.
const OCCUPIED: u8 = 1;
const TARGET: u8 = 2;
/// A cell of the target's blob given to another object that touches it
/// ([`Blobs::split_towards`]).
const SPLIT: u8 = 3;
/// Rounds of the two means that part two objects that touch.
const SPLIT_ITERATIONS: usize = 3;
/// Objects [`Blobs::nearest_other`] floods before it gives up (noise and clutter are passed
/// over).
const MAX_OTHER_TRIES: usize = 4;
/// Flag on a cell the neighbour's flood ([`Blobs::nearest_other`]) reached.
const SEEN: u8 = 4;

impl Blobs {
    /// Planes for a region image of side up to `max_side` px and cells down to the smallest.
    pub(crate) fn new(max_side: usize) -> Self {
        let max_cells = max_side.div_ceil(CELL_PX.0);
        Self {
            state: vec![0; max_cells * max_cells],
            queue: vec![0; max_cells * max_cells],
            column_cell: vec![0; max_side],
            cells: 0,
            cell: CELL_PX.0,
            found: false,
            span: (0, 0, 0, 0),
            target_cells: 0,
        }
    }

    /// Finds the target's blob in `region` (centred at `region_center`) for a box of
    /// `box_size` predicted at `predicted`; returns whether there is one.
    pub(crate) fn select(
        &mut self,
        region: &RegionImage,
        region_center: (f32, f32),
        predicted: (f32, f32),
        box_size: (f32, f32),
    ) -> bool {
        let side = region.side();
        let cell = cell_px(box_size.0.max(box_size.1));
        let cells = side.div_ceil(cell);
        self.cell = cell;
        self.cells = cells;
        for (c, slot) in self.column_cell[..side].iter_mut().enumerate() {
            *slot = (c / cell) as u16;
        }
        let state = &mut self.state[..cells * cells];
        state.fill(0);
        let pixels = region.pixels();
        for (r, row) in pixels.chunks_exact(side).enumerate() {
            let cells_row = &mut state[(r / cell) * cells..(r / cell + 1) * cells];
            for (&v, &cc) in row.iter().zip(&self.column_cell[..side]) {
                cells_row[usize::from(cc)] |= u8::from(v > 0.0);
            }
        }
        // Seeds: the occupied cells that overlap the predicted box (half its size each way).
        let (hw, hh) = (box_size.0 / 2.0, box_size.1 / 2.0);
        let (c0, c1, r0, r1) = self.cells_around(region, region_center, predicted, (hw, hh));
        let state = &mut self.state[..cells * cells];
        let mut len = 0;
        for r in r0..=r1 {
            for c in c0..=c1 {
                let k = r * cells + c;
                if state[k] == OCCUPIED {
                    state[k] = TARGET;
                    self.queue[len] = k as u32;
                    len += 1;
                }
            }
        }
        self.found = len > 0;
        // The flood, 8-connected through occupied cells.
        let mut head = 0;
        let mut span = (usize::MAX, 0, usize::MAX, 0);
        while head < len {
            let k = self.queue[head] as usize;
            head += 1;
            let (r, c) = (k / cells, k % cells);
            span = (span.0.min(c), span.1.max(c), span.2.min(r), span.3.max(r));
            for nr in r.saturating_sub(1)..=(r + 1).min(cells - 1) {
                for nc in c.saturating_sub(1)..=(c + 1).min(cells - 1) {
                    let n = nr * cells + nc;
                    if state[n] == OCCUPIED {
                        state[n] = TARGET;
                        self.queue[len] = n as u32;
                        len += 1;
                    }
                }
            }
        }
        self.span = span;
        self.target_cells = len;
        self.found
    }

    /// Parts the target's blob between the target and another object that touches it: two
    /// means over its cells, started from the two predicted centres `target` and `other`
    /// ([`SPLIT_ITERATIONS`] rounds of giving each cell to the nearer centre and moving each
    /// centre to its cells' centroid); the cells given to the other object are no longer the
    /// target's. Returns how many, and the other object's centre (after a [`Self::select`]
    /// that found the blob; in the region image centred at `region_center`).
    pub(crate) fn split_towards(
        &mut self,
        region: &RegionImage,
        region_center: (f32, f32),
        target: (f32, f32),
        other: (f32, f32),
    ) -> (usize, (f32, f32)) {
        if !self.found {
            return (0, other);
        }
        let (c0, c1, r0, r1) = self.span;
        let origin = region.origin(region_center);
        let mut centres = [target, other];
        let mut moved = 0;
        for _ in 0..SPLIT_ITERATIONS {
            let mut sums = [(0.0f32, 0.0f32, 0.0f32); 2];
            moved = 0;
            for r in r0..=r1 {
                for c in c0..=c1 {
                    let k = r * self.cells + c;
                    if !matches!(self.state[k], TARGET | SPLIT) {
                        continue;
                    }
                    let at = self.cell_center(origin, r, c);
                    let d = |p: (f32, f32)| (at.0 - p.0).powi(2) + (at.1 - p.1).powi(2);
                    let side = usize::from(d(centres[1]) < d(centres[0]));
                    self.state[k] = if side == 1 { SPLIT } else { TARGET };
                    moved += side;
                    let s = &mut sums[side];
                    *s = (s.0 + at.0, s.1 + at.1, s.2 + 1.0);
                }
            }
            for (centre, (sx, sy, n)) in centres.iter_mut().zip(sums) {
                if n > 0.0 {
                    *centre = (sx / n, sy / n);
                }
            }
        }
        (moved, centres[1])
    }

    /// Whether a cell of the target's blob lies within `reach` px of `at` (a square; after a
    /// [`Self::select`], in the region image centred at `region_center`).
    pub(crate) fn target_within(
        &self,
        region: &RegionImage,
        region_center: (f32, f32),
        at: (f32, f32),
        reach: f32,
    ) -> bool {
        self.any_within(region, region_center, at, reach, TARGET)
    }

    /// Whether a cell in `state` lies within `reach` px of `at` (a square, in the region image
    /// centred at `region_center`), after a [`Self::select`] that found the blob.
    fn any_within(
        &self,
        region: &RegionImage,
        region_center: (f32, f32),
        at: (f32, f32),
        reach: f32,
        state: u8,
    ) -> bool {
        let cells = self.cells;
        if !self.found || cells == 0 {
            return false;
        }
        let (c0, c1, r0, r1) = self.cells_around(region, region_center, at, (reach, reach));
        (r0..=r1).any(|r| self.state[r * cells + c0..=r * cells + c1].contains(&state))
    }

    /// The centroid (of its cells' centres, sensor px) of the object apart from the target's
    /// blob nearest `reference`: the 8-connected occupied cells around the occupied cell
    /// nearest it within
    /// `reach` px (a square), when that object holds between `cells_ratio.0` and
    /// `cells_ratio.1` times the target blob's cells (a smaller one is noise, a larger one
    /// clutter, not an object like it). After a [`Self::select`] that found the blob;
    /// allocates nothing.
    pub(crate) fn nearest_other(
        &mut self,
        region: &RegionImage,
        region_center: (f32, f32),
        reference: (f32, f32),
        reach: f32,
        cells_ratio: (f32, f32),
    ) -> Option<(f32, f32)> {
        let cells = self.cells;
        if !self.found || cells == 0 {
            return None;
        }
        let (c0, c1, r0, r1) = self.cells_around(region, region_center, reference, (reach, reach));
        let target_cells = self.target_cells as f32;
        let min_cells = ((cells_ratio.0 * target_cells).ceil() as usize).max(2);
        let max_cells = (cells_ratio.1 * target_cells).ceil() as usize;
        let origin = region.origin(region_center);
        // The nearest object first; noise or clutter nearer than it is passed over.
        for _ in 0..MAX_OTHER_TRIES {
            let mut nearest = None;
            let mut best = f32::INFINITY;
            for r in r0..=r1 {
                for c in c0..=c1 {
                    if self.state[r * cells + c] == OCCUPIED {
                        let at = self.cell_center(origin, r, c);
                        let d = (at.0 - reference.0).powi(2) + (at.1 - reference.1).powi(2);
                        if d < best {
                            best = d;
                            nearest = Some(r * cells + c);
                        }
                    }
                }
            }
            let (len, centroid) = self.flood_other(origin, nearest?);
            if (min_cells..=max_cells).contains(&len) {
                return Some(centroid);
            }
        }
        None
    }

    /// Floods the object apart from the target's blob that holds cell `start` (8-connected
    /// occupied cells), flagging its cells seen; returns its cells and their centres'
    /// centroid, sensor px (`origin`: the region image's top-left sensor pixel).
    fn flood_other(&mut self, origin: (i32, i32), start: usize) -> (usize, (f32, f32)) {
        let cells = self.cells;
        let (mut len, mut head) = (1, 0);
        self.queue[0] = start as u32;
        self.state[start] |= SEEN;
        let (mut sx, mut sy) = (0.0f32, 0.0f32);
        while head < len {
            let k = self.queue[head] as usize;
            head += 1;
            let (r, c) = (k / cells, k % cells);
            let at = self.cell_center(origin, r, c);
            (sx, sy) = (sx + at.0, sy + at.1);
            for nr in r.saturating_sub(1)..=(r + 1).min(cells - 1) {
                for nc in c.saturating_sub(1)..=(c + 1).min(cells - 1) {
                    let n = nr * cells + nc;
                    if self.state[n] == OCCUPIED {
                        self.state[n] |= SEEN;
                        self.queue[len] = n as u32;
                        len += 1;
                    }
                }
            }
        }
        (len, (sx / len as f32, sy / len as f32))
    }

    /// The centre of cell (`r`, `c`) in sensor px, for a region image whose top-left sensor
    /// pixel is `origin`.
    fn cell_center(&self, (x0, y0): (i32, i32), r: usize, c: usize) -> (f32, f32) {
        let cell = self.cell as f32;
        (
            x0 as f32 + (c as f32 + 0.5) * cell,
            y0 as f32 + (r as f32 + 0.5) * cell,
        )
    }

    /// The target blob's width and height, px (whole cells; meaningful after a
    /// [`Self::select`] that found it).
    pub(crate) fn target_span_px(&self) -> (f32, f32) {
        let (c0, c1, r0, r1) = self.span;
        let cells = |lo: usize, hi: usize| (hi.saturating_sub(lo) + 1) as f32 * self.cell as f32;
        (cells(c0, c1), cells(r0, r1))
    }

    /// Whether an occupied cell that is not the target's lies within `reach` px of `at`
    /// (a square, in the region image centred at `region_center`): another object, or
    /// clutter, near the target (meaningful after a [`Self::select`] that found it).
    pub(crate) fn other_within(
        &self,
        region: &RegionImage,
        region_center: (f32, f32),
        at: (f32, f32),
        reach: f32,
    ) -> bool {
        self.any_within(region, region_center, at, reach, OCCUPIED)
    }

    /// The cells (first and last column, first and last row, clamped to the grid) the
    /// rectangle of half sides `half` px around `at` covers, in the region image centred at
    /// `region_center` (after [`Self::select`] set the grid).
    fn cells_around(
        &self,
        region: &RegionImage,
        region_center: (f32, f32),
        at: (f32, f32),
        half: (f32, f32),
    ) -> (usize, usize, usize, usize) {
        let (cells, cell) = (self.cells, self.cell);
        let (x0, y0) = region.origin(region_center);
        let to_cell = |v: f32, origin: i32| -> usize {
            ((v - origin as f32).max(0.0) as usize / cell).min(cells - 1)
        };
        (
            to_cell(at.0 - half.0, x0),
            to_cell(at.0 + half.0, x0),
            to_cell(at.1 - half.1, y0),
            to_cell(at.1 + half.1, y0),
        )
    }

    /// Forgets the last selection: no blob until the next [`Self::select`].
    pub(crate) fn forget(&mut self) {
        self.found = false;
    }

    /// Whether the last [`Self::select`] found the target's blob.
    pub(crate) fn found(&self) -> bool {
        self.found
    }

    /// For row `r` of the region image: a function of the column that is 1 in the target's
    /// blob, else 0 (meaningful after a [`Self::select`] that found it).
    pub(crate) fn row_mask(&self, r: usize) -> impl Fn(usize) -> u32 + '_ {
        let row = &self.state[(r / self.cell) * self.cells..(r / self.cell + 1) * self.cells];
        move |c: usize| u32::from(row[usize::from(self.column_cell[c])] == TARGET)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cells_follow_the_box_side() {
        assert_eq!(cell_px(6.0), 2);
        assert_eq!(cell_px(24.0), 4);
        assert_eq!(cell_px(200.0), 8);
    }

    /// A region image of `side` with the given on pixels.
    fn region_with(side: usize, on: &[(usize, usize)]) -> RegionImage {
        let mut region = RegionImage::new(side, 1);
        region.set_pixels_for_test(|x, y| on.contains(&(x, y)));
        region
    }

    #[test]
    fn a_separate_object_is_not_the_target_and_a_touching_one_is() {
        let side = 64;
        let square = |cx: usize, cy: usize, half: usize| {
            let mut v = Vec::new();
            for y in cy - half..cy + half {
                for x in cx - half..cx + half {
                    v.push((x, y));
                }
            }
            v
        };
        // The target at the centre (12 px), another 12 px square 20 px to its right.
        let mut on = square(32, 32, 6);
        on.extend(square(52, 32, 6));
        let region = region_with(side, &on);
        let center = (32.0, 32.0);
        let mut blobs = Blobs::new(side);
        assert!(blobs.select(&region, center, center, (12.0, 12.0)));
        assert_eq!(blobs.row_mask(32)(32), 1, "the target");
        assert_eq!(blobs.row_mask(32)(52), 0, "the other square");
        assert_eq!(blobs.target_span_px(), (12.0, 12.0));
        // The other square's nearest column is 14 px from the target's centre.
        assert!(blobs.other_within(&region, center, center, 16.0));
        assert!(!blobs.other_within(&region, center, center, 10.0));
        // Touching: the two are one blob.
        let mut on = square(32, 32, 6);
        on.extend(square(44, 32, 6));
        let region = region_with(side, &on);
        assert!(blobs.select(&region, center, center, (12.0, 12.0)));
        assert_eq!(blobs.row_mask(32)(47), 1);
        assert_eq!(
            blobs.target_span_px(),
            (24.0, 12.0),
            "the two touching squares"
        );
        assert!(
            !blobs.other_within(&region, center, center, 20.0),
            "touching is the target"
        );
        // Nothing in the predicted box: no blob.
        let region = region_with(side, &square(52, 32, 6));
        assert!(!blobs.select(&region, center, center, (12.0, 12.0)));
        assert!(!blobs.found());
    }

    /// Filled squares of side `2 half` at the given centres.
    fn squares(at: &[(usize, usize)], half: usize) -> Vec<(usize, usize)> {
        let mut v = Vec::new();
        for &(cx, cy) in at {
            for y in cy - half..cy + half {
                for x in cx - half..cx + half {
                    v.push((x, y));
                }
            }
        }
        v
    }

    #[test]
    fn two_objects_that_touch_are_parted_between_their_centres() {
        // The target at (32, 32) and a look-alike touching it at (44, 32): one blob, until the
        // two predicted centres part it.
        let side = 64;
        let region = region_with(side, &squares(&[(32, 32), (44, 32)], 6));
        let center = (32.0, 32.0);
        let mut blobs = Blobs::new(side);
        assert!(blobs.select(&region, center, center, (12.0, 12.0)));
        assert_eq!(blobs.row_mask(32)(44), 1, "joined");
        let (parted, other) = blobs.split_towards(&region, center, center, (45.0, 33.0));
        assert!(parted > 0);
        assert!(
            (other.0 - 44.0).abs() <= 2.0 && (other.1 - 32.0).abs() <= 2.0,
            "the look-alike's centre {other:?}"
        );
        for x in 26..38 {
            assert_eq!(blobs.row_mask(32)(x), 1, "the target's column {x}");
        }
        for x in 40..50 {
            assert_eq!(blobs.row_mask(32)(x), 0, "the look-alike's column {x}");
        }
    }

    #[test]
    fn the_nearest_other_object_is_neither_noise_nor_clutter() {
        let side = 64;
        let center = (32.0, 32.0);
        let mut on = squares(&[(32, 32), (52, 32)], 6);
        on.push((32, 44)); // a noise pixel, nearer than the other square
        let region = region_with(side, &on);
        let mut blobs = Blobs::new(side);
        assert!(blobs.select(&region, center, center, (12.0, 12.0)));
        let other = blobs
            .nearest_other(&region, center, center, 24.0, (0.25, 3.0))
            .expect("the other square");
        assert!(
            (other.0 - 52.0).abs() <= 2.0 && (other.1 - 32.0).abs() <= 2.0,
            "{other:?}"
        );
        // A texture much larger than the target is clutter.
        let mut on = squares(&[(32, 32)], 6);
        on.extend((0..side).flat_map(|y| (44..side).map(move |x| (x, y))));
        let region = region_with(side, &on);
        assert!(blobs.select(&region, center, center, (12.0, 12.0)));
        assert_eq!(
            blobs.nearest_other(&region, center, center, 24.0, (0.25, 3.0)),
            None
        );
    }
}
