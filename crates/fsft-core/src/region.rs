//! Pixel regions and the one branch-free pass that finds a packet's events inside one.
//!
//! Both pathways work on the events near the target: the fast pathway's window ingests those
//! around the prediction, the slow pathway's history those of a region twice its ROI, and the
//! plane fit of the direction those within its reach. [`RegionScan`] finds the events of the
//! union of those regions in one pass without a data-dependent branch, and [`select`] narrows a
//! block of found indices to one consumer's region the same way: on a dense background almost
//! every event is far from the target, and scans that each branched on every event were most of
//! the fast pathway's time.

use crate::geometry::SensorGeometry;

/// A rectangle of sensor pixels, `[x0, x1) × [y0, y1)`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PixelRegion {
    /// Left column.
    pub x0: u16,
    /// Top row.
    pub y0: u16,
    /// One past the right column.
    pub x1: u16,
    /// One past the bottom row.
    pub y1: u16,
}

impl PixelRegion {
    /// The region with no pixel.
    pub const EMPTY: Self = Self {
        x0: 0,
        y0: 0,
        x1: 0,
        y1: 0,
    };

    /// The region of centre `(cx, cy)` and half side `half`, clipped to `sensor`.
    #[must_use]
    pub fn around(cx: f32, cy: f32, half: f32, sensor: SensorGeometry) -> Self {
        let clip = |v: f32, hi: u16| v.clamp(0.0, f32::from(hi)) as u16;
        Self {
            x0: clip((cx - half).floor(), sensor.width),
            y0: clip((cy - half).floor(), sensor.height),
            x1: clip((cx + half).ceil(), sensor.width),
            y1: clip((cy + half).ceil(), sensor.height),
        }
    }

    /// Whether `(x, y)` lies inside.
    #[inline]
    #[must_use]
    pub fn contains(&self, x: u16, y: u16) -> bool {
        // Without short-circuits: one unsigned compare per axis and no branch (a coordinate
        // below the origin wraps to a large offset).
        let (w, h) = (
            self.x1.saturating_sub(self.x0),
            self.y1.saturating_sub(self.y0),
        );
        (x.wrapping_sub(self.x0) < w) & (y.wrapping_sub(self.y0) < h)
    }

    /// Whether no pixel lies inside.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.x0 >= self.x1 || self.y0 >= self.y1
    }

    /// The smallest region holding both (an empty region adds nothing).
    #[must_use]
    pub fn union(self, other: Self) -> Self {
        if other.is_empty() {
            return self;
        }
        if self.is_empty() {
            return other;
        }
        Self {
            x0: self.x0.min(other.x0),
            y0: self.y0.min(other.y0),
            x1: self.x1.max(other.x1),
            y1: self.y1.max(other.y1),
        }
    }
}

/// Events a [`RegionScan`] compacts at a time (a power of two: its indices are masked, so the
/// scan has no bounds check).
pub const SCAN_BLOCK: usize = 1024;

/// Finds the events of a packet inside a region with one pass that has no data-dependent
/// branch: every event writes its index into the next slot of a block, and only an event inside
/// advances the slot. A dense background far from the target then costs a few instructions per
/// event and no mispredicted branch; the caller's work runs on the compacted indices only, and
/// [`select`] narrows them to a consumer's own region the same way.
///
/// Owns two blocks of indices and a block of flags (5 KB, allocated at construction).
#[derive(Clone, Debug)]
pub struct RegionScan {
    indices: Box<[u16; SCAN_BLOCK]>,
    selected: Box<[u16; SCAN_BLOCK]>,
    mask: Box<[u8; SCAN_BLOCK]>,
}

impl Default for RegionScan {
    fn default() -> Self {
        Self {
            indices: Box::new([0; SCAN_BLOCK]),
            selected: Box::new([0; SCAN_BLOCK]),
            mask: Box::new([0; SCAN_BLOCK]),
        }
    }
}

impl RegionScan {
    /// Calls `f(i)` for every index `i` with `(xs[i], ys[i])` inside `region`, in increasing
    /// order. `xs` and `ys` have the same length (a packet's columns).
    #[cfg(test)]
    pub fn for_each_inside(
        &mut self,
        xs: &[u16],
        ys: &[u16],
        region: PixelRegion,
        mut f: impl FnMut(usize),
    ) {
        self.for_each_block_inside(xs, ys, region, |base, inside, _| {
            for &k in inside {
                f(base + usize::from(k));
            }
        });
    }

    /// The block form of [`Self::for_each_inside`]: calls `f(base, inside, spare)` once per
    /// block of [`SCAN_BLOCK`] events starting at index `base`, with the offsets from `base` of
    /// the block's events inside `region` in increasing order, and a spare block for [`select`].
    pub fn for_each_block_inside(
        &mut self,
        xs: &[u16],
        ys: &[u16],
        region: PixelRegion,
        f: impl FnMut(usize, &[u16], &mut [u16; SCAN_BLOCK]),
    ) {
        self.for_each_block_inside_every(xs, ys, region, 1, f);
    }

    /// [`Self::for_each_block_inside`] keeping one in `stride` of the events inside (the first,
    /// then every `stride`-th across blocks): an even subsample in time order.
    pub fn for_each_block_inside_every(
        &mut self,
        xs: &[u16],
        ys: &[u16],
        region: PixelRegion,
        stride: usize,
        mut f: impl FnMut(usize, &[u16], &mut [u16; SCAN_BLOCK]),
    ) {
        debug_assert_eq!(xs.len(), ys.len());
        if region.is_empty() {
            return;
        }
        let stride = stride.max(1);
        // The next kept event, counted in inside events from the current block's first.
        let mut next = 0;
        let (indices, selected, mask) = (&mut *self.indices, &mut *self.selected, &mut *self.mask);
        for (block, (bx, by)) in xs.chunks(SCAN_BLOCK).zip(ys.chunks(SCAN_BLOCK)).enumerate() {
            let mut n = compact(bx, by, region, mask, indices);
            if stride > 1 {
                let mut kept = 0;
                while next < n {
                    indices[kept] = indices[next];
                    kept += 1;
                    next += stride;
                }
                next -= n;
                n = kept;
            }
            f(block * SCAN_BLOCK, &indices[..n], selected);
        }
    }

    /// How many events of `xs, ys` lie inside `region` (one vectorised pass, nothing stored).
    #[must_use]
    pub fn count_inside(xs: &[u16], ys: &[u16], region: PixelRegion) -> usize {
        // Counted in 16-bit lanes per block (at most SCAN_BLOCK each, no overflow), which the
        // compiler vectorises; a sum in `usize` lanes it did not.
        xs.chunks(SCAN_BLOCK)
            .zip(ys.chunks(SCAN_BLOCK))
            .map(|(bx, by)| {
                let block: u16 = bx
                    .iter()
                    .zip(by)
                    .map(|(&x, &y)| u16::from(region.contains(x, y)))
                    .fold(0, u16::wrapping_add);
                usize::from(block)
            })
            .sum()
    }
}

/// The indices of `from` for which `keep` holds, in order, written to `out` without a
/// data-dependent branch (see [`RegionScan`]); `from` holds at most [`SCAN_BLOCK`] indices.
pub fn select<'a>(
    from: &[u16],
    mut keep: impl FnMut(usize) -> bool,
    out: &'a mut [u16; SCAN_BLOCK],
) -> &'a [u16] {
    let mut n = 0;
    for &k in from {
        // `n` counts the kept indices among those seen, so it never reaches the block's end
        // before the last one; the mask keeps the store in bounds without a check.
        out[n & (SCAN_BLOCK - 1)] = k;
        n += usize::from(keep(usize::from(k)));
    }
    &out[..n]
}

/// The offsets `k < xs.len()` of the events inside `region`, written to `out` in order (at most
/// [`SCAN_BLOCK`] events). The test runs first over the whole block into `mask`, where it
/// vectorises; the compaction then only reads one byte per event.
fn compact(
    xs: &[u16],
    ys: &[u16],
    region: PixelRegion,
    mask: &mut [u8; SCAN_BLOCK],
    out: &mut [u16; SCAN_BLOCK],
) -> usize {
    debug_assert!(xs.len() <= SCAN_BLOCK && xs.len() == ys.len());
    for ((m, &x), &y) in mask.iter_mut().zip(xs).zip(ys) {
        *m = u8::from(region.contains(x, y));
    }
    let mut n = 0;
    for (k, &m) in mask[..xs.len()].iter().enumerate() {
        // `n <= k < SCAN_BLOCK`: the mask never wraps.
        out[n & (SCAN_BLOCK - 1)] = k as u16;
        n += usize::from(m);
    }
    n
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_scan_finds_exactly_the_events_inside_in_order() {
        // A pseudo-random cloud over 3.5 blocks, some coordinates past the region's edges
        // (and wrapping below its origin), compared with the plain test.
        let n = 3 * SCAN_BLOCK + SCAN_BLOCK / 2;
        let mut state = 0x2545_f491_u32;
        let mut next = || {
            state ^= state << 13;
            state ^= state >> 17;
            state ^= state << 5;
            state
        };
        let xs: Vec<u16> = (0..n).map(|_| (next() % 64) as u16).collect();
        let ys: Vec<u16> = (0..n).map(|_| (next() % 64) as u16).collect();
        let mut scan = RegionScan::default();
        for region in [
            PixelRegion {
                x0: 10,
                y0: 20,
                x1: 30,
                y1: 25,
            },
            PixelRegion {
                x0: 0,
                y0: 0,
                x1: 64,
                y1: 64,
            },
            PixelRegion {
                x0: 63,
                y0: 0,
                x1: 64,
                y1: 1,
            },
            PixelRegion::EMPTY,
        ] {
            let mut found = Vec::new();
            scan.for_each_inside(&xs, &ys, region, |i| found.push(i));
            let expected: Vec<usize> = (0..n).filter(|&i| region.contains(xs[i], ys[i])).collect();
            assert_eq!(found, expected, "{region:?}");
        }
    }

    #[test]
    fn the_strided_scan_keeps_every_nth_event_inside_across_blocks() {
        let n = 2 * SCAN_BLOCK + 77;
        let xs: Vec<u16> = (0..n).map(|i| (i * 7 % 50) as u16).collect();
        let ys: Vec<u16> = (0..n).map(|i| (i * 13 % 40) as u16).collect();
        let region = PixelRegion {
            x0: 5,
            y0: 3,
            x1: 40,
            y1: 30,
        };
        let inside: Vec<usize> = (0..n).filter(|&i| region.contains(xs[i], ys[i])).collect();
        assert_eq!(RegionScan::count_inside(&xs, &ys, region), inside.len());
        let mut scan = RegionScan::default();
        for stride in [1, 2, 3, 1000] {
            let mut kept = Vec::new();
            scan.for_each_block_inside_every(&xs, &ys, region, stride, |base, found, _| {
                kept.extend(found.iter().map(|&k| base + usize::from(k)));
            });
            let expected: Vec<usize> = inside.iter().copied().step_by(stride).collect();
            assert_eq!(kept, expected, "stride {stride}");
        }
    }

    #[test]
    fn select_keeps_exactly_the_chosen_indices_in_order() {
        let from: Vec<u16> = (0..SCAN_BLOCK as u16).rev().step_by(3).collect();
        let mut out = [0u16; SCAN_BLOCK];
        for modulus in [1, 2, 7, usize::MAX] {
            let keep = |k: usize| k.is_multiple_of(modulus);
            let expected: Vec<u16> = from.iter().copied().filter(|&k| keep(k.into())).collect();
            assert_eq!(select(&from, keep, &mut out), expected, "every {modulus}th");
        }
        assert!(select(&from, |_| false, &mut out).is_empty());
        assert!(select(&[], |_| true, &mut out).is_empty());
    }

    #[test]
    fn the_union_holds_both_regions_and_ignores_an_empty_one() {
        let a = PixelRegion {
            x0: 2,
            y0: 3,
            x1: 5,
            y1: 9,
        };
        let b = PixelRegion {
            x0: 4,
            y0: 1,
            x1: 8,
            y1: 4,
        };
        assert_eq!(
            a.union(b),
            PixelRegion {
                x0: 2,
                y0: 1,
                x1: 8,
                y1: 9
            }
        );
        assert_eq!(a.union(PixelRegion::EMPTY), a);
        assert_eq!(PixelRegion::EMPTY.union(b), b);
        assert!(PixelRegion::EMPTY.is_empty());
    }
}
