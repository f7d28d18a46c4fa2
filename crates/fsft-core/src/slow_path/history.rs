//! The events the slow pathway accumulates: a fixed-capacity ring of `(x, y, t)` over the events
//! that fell near the target, oldest overwritten first, in arrival (time) order.
//!
//! The fast pathway keeps only the latest time per pixel; the density map `D` (the paper's
//! Eq. `density`) needs counts, so the slow pathway keeps the events themselves. Only events
//! inside the gathering region are kept (the tracker passes the ROI it expects to search), so a
//! dense background far from the target costs one comparison per event and no storage.

use crate::packet::EventPacket;
use crate::region::PixelRegion;

/// The ring.
#[derive(Clone, Debug)]
pub struct EventHistory {
    x: Vec<u16>,
    y: Vec<u16>,
    t: Vec<i64>,
    /// Next slot to write.
    head: usize,
    /// Valid slots (at most the capacity).
    len: usize,
}

impl EventHistory {
    /// A ring of `capacity` events (allocated here, once).
    #[must_use]
    pub fn new(capacity: usize) -> Self {
        let capacity = capacity.max(1);
        Self {
            x: vec![0; capacity],
            y: vec![0; capacity],
            t: vec![0; capacity],
            head: 0,
            len: 0,
        }
    }

    /// Forgets every event.
    pub fn clear(&mut self) {
        self.head = 0;
        self.len = 0;
    }

    /// Events held.
    #[cfg(test)]
    #[must_use]
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether no event is held.
    #[cfg(test)]
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Keeps the events of `packet` inside `region`; returns how many.
    pub fn push_region(&mut self, packet: &EventPacket<'_>, region: PixelRegion) -> usize {
        let (xs, ys, ts) = (packet.x(), packet.y(), packet.timestamp_micros());
        let mut kept = 0;
        for i in 0..xs.len() {
            if region.contains(xs[i], ys[i]) {
                self.push(xs[i], ys[i], ts[i]);
                kept += 1;
            }
        }
        kept
    }

    /// Keeps one event (the oldest held is overwritten when full).
    #[inline]
    pub fn push(&mut self, x: u16, y: u16, t: i64) {
        let cap = self.x.len();
        self.x[self.head] = x;
        self.y[self.head] = y;
        self.t[self.head] = t;
        self.head = if self.head + 1 == cap {
            0
        } else {
            self.head + 1
        };
        self.len = (self.len + 1).min(cap);
    }

    /// The events [`Self::for_each_since`] visits, as contiguous column slices `f(xs, ys, ts)`
    /// (each in arrival order, the newest slice first): at most two per call, so a caller can
    /// run a branch-free pass over each.
    pub fn for_each_slice_since(
        &self,
        since_micros: i64,
        mut f: impl FnMut(&[u16], &[u16], &[i64]),
    ) {
        let cap = self.x.len();
        let (mut left, mut end) = (self.len, self.head);
        while left > 0 {
            if end == 0 {
                end = cap;
            }
            let start = end - left.min(end);
            // From the newest back to the first older event, as the walk stops there.
            let kept = self.t[start..end]
                .iter()
                .rev()
                .take_while(|&&t| t >= since_micros)
                .count();
            let from = end - kept;
            if kept > 0 {
                f(&self.x[from..end], &self.y[from..end], &self.t[from..end]);
            }
            if from > start {
                return;
            }
            left -= end - start;
            end = start;
        }
    }

    /// Calls `f(x, y, t)` for every held event with `t ≥ since_micros`, newest first. Packets
    /// arrive in time order, so the walk stops at the first older event: the cost is the events
    /// visited, not the capacity.
    pub fn for_each_since(&self, since_micros: i64, mut f: impl FnMut(u16, u16, i64)) {
        let cap = self.x.len();
        let mut i = self.head;
        for _ in 0..self.len {
            i = if i == 0 { cap - 1 } else { i - 1 };
            if self.t[i] < since_micros {
                break;
            }
            f(self.x[i], self.y[i], self.t[i]);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::SensorGeometry;

    #[test]
    fn keeps_the_newest_events_in_order_and_only_in_the_region() {
        let sensor = SensorGeometry::new(64, 64).unwrap();
        let xs: Vec<u16> = (0..10).map(|i| i * 5).collect();
        let ys = vec![10u16; 10];
        let ts: Vec<i64> = (0..10).map(|i| i * 100).collect();
        let ps = vec![1u8; 10];
        let packet = EventPacket::new(&xs, &ys, &ts, &ps, 0, 1000).unwrap();
        let mut history = EventHistory::new(4);
        let region = PixelRegion::around(20.0, 10.0, 12.0, sensor);
        assert_eq!(history.push_region(&packet, region), 5, "x in [8, 32)");
        assert_eq!(history.len(), 4, "capacity");
        let mut seen = Vec::new();
        history.for_each_since(i64::MIN, |x, _, t| seen.push((x, t)));
        assert_eq!(seen, [(30, 600), (25, 500), (20, 400), (15, 300)]);
        seen.clear();
        history.for_each_since(450, |x, _, t| seen.push((x, t)));
        assert_eq!(seen, [(30, 600), (25, 500)]);
        history.clear();
        assert!(history.is_empty());
    }

    #[test]
    fn the_slices_hold_the_events_the_walk_visits() {
        // A ring of 5 that has wrapped (head in the middle), times in order, cut at every time.
        let mut history = EventHistory::new(5);
        for i in 0..8u16 {
            history.push(i, 0, i64::from(i) * 10);
        }
        for since in [i64::MIN, 25, 30, 40, 45, 70, 71] {
            let mut walk: Vec<u16> = Vec::new();
            history.for_each_since(since, |x, _, _| walk.push(x));
            let mut slices: Vec<u16> = Vec::new();
            history.for_each_slice_since(since, |xs, _, ts| {
                assert!(ts.iter().all(|&t| t >= since));
                slices.extend(xs.iter().rev());
            });
            assert_eq!(slices, walk, "since {since}");
        }
        EventHistory::new(3).for_each_slice_since(0, |_, _, _| panic!("empty"));
    }
}
