//! Event filtering after eFFT (the paper's "Event Filtering" and Eq. `reactivated`), and the
//! sliding window the template and candidate patches are drawn from.
//!
//! The window is binary occupancy, as in eFFT: a pixel is *on* while its latest accepted event is
//! younger than `window_micros`. Per pixel only that latest time is kept.
//!
//! - **Repeated events**: within one packet only the most recent event of a pixel is kept (a
//!   later event at the same pixel just refreshes its time; it is counted as repeated).
//! - **Reactivated events**: an incoming event at a pixel whose latest event leaves the window
//!   during this packet (its time lies in `[start − W, end − W)`) both enters and exits the
//!   window at that pixel. It is excluded: the pixel turns off as its old event expires, which
//!   removes pixels that fire with a period close to the window (flicker, static edges under
//!   vibration, hot pixels) while a fresh activation after a gap is accepted.
//!
//! Only events inside the tracking region are ingested (the caller passes it), so the per-packet
//! cost is a scan of the packet plus writes to a few hundred kB of state. Order within a packet
//! does not matter for the result but for which event counts as "repeated".

use crate::geometry::SensorGeometry;
use crate::packet::EventPacket;
use crate::region::PixelRegion;

/// Counts of one packet's filtering.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct FilterStats {
    /// Events inside the region and accepted.
    pub accepted: u32,
    /// Events that refreshed a pixel already hit in this packet.
    pub repeated: u32,
    /// Events excluded as reactivated.
    pub reactivated: u32,
    /// Events outside the region (not ingested).
    pub outside: u32,
    /// Events near the target left out by the per-packet budget
    /// (`fast_path.max_events_near_target`).
    pub skipped: u32,
}

/// The times that make an event reactivated in one packet (from [`EventWindow::begin_packet`]):
/// a pixel whose latest time lies in `[start − W, end − W)` leaves the window during it.
#[derive(Clone, Copy, Debug)]
pub struct Leaving {
    lo: i64,
    hi: i64,
}

/// The sliding occupancy window over the whole sensor.
#[derive(Clone, Debug)]
pub struct EventWindow {
    width: usize,
    height: usize,
    window_micros: i64,
    last_micros: Vec<i64>,
    /// Packet counter stamp of the last accepted event per pixel (repeated-event detection).
    packet_stamp: Vec<u32>,
    packet: u32,
}

/// A time far enough in the past to be outside any window.
const NEVER: i64 = i64::MIN / 4;

impl EventWindow {
    /// A window of `window_micros` over `sensor`: allocates two per-pixel planes.
    #[must_use]
    pub fn new(sensor: SensorGeometry, window_micros: i64) -> Self {
        let n = sensor.pixel_count();
        Self {
            width: usize::from(sensor.width),
            height: usize::from(sensor.height),
            window_micros,
            last_micros: vec![NEVER; n],
            packet_stamp: vec![0; n],
            packet: 0,
        }
    }

    /// The window's length, µs.
    pub fn window_micros(&self) -> i64 {
        self.window_micros
    }

    /// Sets the window's length from the next packet on, µs (positive).
    pub fn set_window_micros(&mut self, window_micros: i64) {
        self.window_micros = window_micros.max(1);
    }

    /// Forgets every event (reuses the planes).
    pub fn clear(&mut self) {
        self.last_micros.fill(NEVER);
        self.packet_stamp.fill(0);
        self.packet = 0;
    }

    /// The plane index of `(x, y)` when it lies on the sensor.
    #[inline]
    fn pixel(&self, x: u16, y: u16) -> Option<usize> {
        let on_sensor = usize::from(x) < self.width && usize::from(y) < self.height;
        on_sensor.then(|| usize::from(y) * self.width + usize::from(x))
    }

    /// Ingests the events of `packet` that fall in `region`.
    #[cfg(test)]
    pub fn ingest(&mut self, packet: &EventPacket<'_>, region: PixelRegion) -> FilterStats {
        let leaving = self.begin_packet(packet);
        let mut stats = FilterStats::default();
        let (xs, ys, ts) = (packet.x(), packet.y(), packet.timestamp_micros());
        for i in 0..xs.len() {
            if region.contains(xs[i], ys[i]) {
                self.offer(xs[i], ys[i], ts[i], leaving, &mut stats);
            } else {
                stats.outside += 1;
            }
        }
        stats
    }

    /// Starts a packet for [`Self::offer`] (what [`Self::ingest`] does first): the events it
    /// offers next count as one packet for the repeated-event rule.
    pub fn begin_packet(&mut self, packet: &EventPacket<'_>) -> Leaving {
        self.packet = self.packet.wrapping_add(1).max(1);
        Leaving {
            lo: packet.start_micros() - self.window_micros,
            hi: packet.end_micros() - self.window_micros,
        }
    }

    /// Offers one event of the packet begun by [`Self::begin_packet`] to the filter, counting it
    /// in `stats`. Events off the sensor count as outside.
    #[inline]
    #[allow(clippy::needless_bitwise_bool)] // `&` on purpose: no branch (see below)
    pub fn offer(&mut self, x: u16, y: u16, t: i64, leaving: Leaving, stats: &mut FilterStats) {
        let Some(p) = self.pixel(x, y) else {
            stats.outside += 1;
            return;
        };
        // The three outcomes as selects, without a branch: which one a pixel takes depends on
        // its history, which no predictor guesses in a dense region.
        let (stamp, last) = (self.packet_stamp[p], self.last_micros[p]);
        let repeated = stamp == self.packet;
        let reactivated = !repeated & (last >= leaving.lo) & (last < leaving.hi);
        let accepted = !repeated & !reactivated;
        let refreshed = if repeated { last.max(t) } else { t };
        self.last_micros[p] = if reactivated { last } else { refreshed };
        self.packet_stamp[p] = if accepted { self.packet } else { stamp };
        stats.repeated += u32::from(repeated);
        stats.reactivated += u32::from(reactivated);
        stats.accepted += u32::from(accepted);
    }

    /// Offers one event without filtering: the pixel keeps its latest time.
    #[inline]
    pub fn offer_unfiltered(&mut self, x: u16, y: u16, t: i64, stats: &mut FilterStats) {
        let Some(p) = self.pixel(x, y) else {
            stats.outside += 1;
            return;
        };
        self.last_micros[p] = self.last_micros[p].max(t);
        stats.accepted += 1;
    }

    /// Whether pixel `(x, y)` is on at time `now_micros` (its latest event is younger than the
    /// window). Pixels off the sensor are off.
    #[cfg(test)]
    #[inline]
    #[must_use]
    pub fn is_on(&self, x: i32, y: i32, now_micros: i64) -> bool {
        if x < 0 || y < 0 || x as usize >= self.width || y as usize >= self.height {
            return false;
        }
        self.last_micros[y as usize * self.width + x as usize] > now_micros - self.window_micros
    }

    /// Writes the occupancy of row `y` from column `x0` on at `now_micros` into `out` (1 for
    /// on, 0 for off; pixels off the sensor are off): [`Self::is_on`] over a run of pixels, in
    /// one pass over the row's times.
    pub fn occupancy_row(&self, x0: i32, y: i32, now_micros: i64, out: &mut [f32]) {
        if y < 0 || y as usize >= self.height {
            out.fill(0.0);
            return;
        }
        // Columns of `out` that fall on the sensor: [lo, hi).
        let lo = usize::try_from(-i64::from(x0)).unwrap_or(0).min(out.len());
        let hi = usize::try_from(self.width as i64 - i64::from(x0))
            .unwrap_or(0)
            .clamp(lo, out.len());
        out[..lo].fill(0.0);
        out[hi..].fill(0.0);
        if lo < hi {
            let start = y as usize * self.width + (i64::from(x0) + lo as i64) as usize;
            let threshold = now_micros - self.window_micros;
            for (o, &t) in out[lo..hi]
                .iter_mut()
                .zip(&self.last_micros[start..start + (hi - lo)])
            {
                *o = f32::from(u8::from(t > threshold));
            }
        }
    }

    /// Pools the time differences of neighbouring on pixels in `region` at `now_micros` into
    /// `fit` (see [`GradientFit`](crate::fast_path::direction::GradientFit)).
    pub fn gradient(
        &self,
        region: PixelRegion,
        now_micros: i64,
        fit: &mut crate::fast_path::direction::GradientFit,
    ) {
        let threshold = now_micros - self.window_micros;
        let (x0, x1) = (
            usize::from(region.x0),
            usize::from(region.x1).min(self.width),
        );
        let (y0, y1) = (
            usize::from(region.y0),
            usize::from(region.y1).min(self.height),
        );
        if x0 + 1 >= x1 || y0 + 1 >= y1 {
            return;
        }
        for y in y0..y1 {
            let row = &self.last_micros[y * self.width + x0..y * self.width + x1];
            for pair in row.windows(2) {
                if pair[0] > threshold && pair[1] > threshold {
                    fit.add_x(pair[1] - pair[0]);
                }
            }
            if y + 1 < y1 {
                let below = &self.last_micros[(y + 1) * self.width + x0..(y + 1) * self.width + x1];
                for (&up, &down) in row.iter().zip(below) {
                    if up > threshold && down > threshold {
                        fit.add_y(down - up);
                    }
                }
            }
        }
    }

    /// The latest event time of pixel `(x, y)`, if it is on at `now_micros`.
    #[cfg(test)]
    #[inline]
    #[must_use]
    pub fn last_if_on(&self, x: i32, y: i32, now_micros: i64) -> Option<i64> {
        self.is_on(x, y, now_micros)
            .then(|| self.last_micros[y as usize * self.width + x as usize])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn packet<'a>(
        xs: &'a [u16],
        ys: &'a [u16],
        ts: &'a [i64],
        ps: &'a [u8],
        start: i64,
        end: i64,
    ) -> EventPacket<'a> {
        EventPacket::new(xs, ys, ts, ps, start, end).unwrap()
    }

    fn everything() -> PixelRegion {
        PixelRegion {
            x0: 0,
            y0: 0,
            x1: 16,
            y1: 16,
        }
    }

    #[test]
    fn repeated_events_keep_the_latest_time() {
        let mut w = EventWindow::new(
            SensorGeometry {
                width: 16,
                height: 16,
            },
            1000,
        );
        let s = w.ingest(
            &packet(
                &[3, 3, 3, 4],
                &[2, 2, 2, 2],
                &[10, 20, 30, 40],
                &[1, 0, 1, 1],
                0,
                100,
            ),
            everything(),
        );
        assert_eq!((s.accepted, s.repeated), (2, 2));
        assert_eq!(w.last_if_on(3, 2, 100), Some(30));
    }

    #[test]
    fn a_pixel_turns_off_after_the_window() {
        let mut w = EventWindow::new(
            SensorGeometry {
                width: 16,
                height: 16,
            },
            1000,
        );
        w.ingest(&packet(&[5], &[5], &[100], &[1], 0, 200), everything());
        assert!(w.is_on(5, 5, 200) && w.is_on(5, 5, 1099));
        assert!(!w.is_on(5, 5, 1100));
        assert!(
            !w.is_on(-1, 5, 200) && !w.is_on(5, 16, 200),
            "off-sensor pixels are off"
        );
    }

    #[test]
    fn reactivated_events_are_excluded_but_fresh_activations_accepted() {
        let mut w = EventWindow::new(
            SensorGeometry {
                width: 16,
                height: 16,
            },
            1000,
        );
        w.ingest(
            &packet(&[1, 2], &[1, 1], &[50, 50], &[1, 1], 0, 100),
            everything(),
        );
        // Packet [1000, 1100): the events at t = 50 leave the window now. Pixel 1 fires again:
        // reactivated. Pixel 3 is new: accepted.
        let s = w.ingest(
            &packet(&[1, 3], &[1, 1], &[1060, 1070], &[1, 1], 1000, 1100),
            everything(),
        );
        assert_eq!((s.accepted, s.reactivated), (1, 1));
        assert!(!w.is_on(1, 1, 1100), "the reactivated pixel turned off");
        // Later, pixel 1 fires after a gap: a fresh activation.
        let s = w.ingest(&packet(&[1], &[1], &[2500], &[1], 2400, 2600), everything());
        assert_eq!(s.accepted, 1);
        assert!(w.is_on(1, 1, 2600));
    }

    #[test]
    fn events_outside_the_region_are_skipped() {
        let mut w = EventWindow::new(
            SensorGeometry {
                width: 16,
                height: 16,
            },
            1000,
        );
        let region = PixelRegion {
            x0: 4,
            y0: 4,
            x1: 8,
            y1: 8,
        };
        let s = w.ingest(
            &packet(&[1, 5], &[1, 5], &[10, 10], &[1, 1], 0, 100),
            region,
        );
        assert_eq!((s.accepted, s.outside), (1, 1));
        assert!(!w.is_on(1, 1, 100));
    }

    #[test]
    fn the_window_gradient_pools_pairs_of_on_pixels_only() {
        // A time ramp t = 1000 + 100·x + 50·y over 8×8 pixels, and one stale pixel far older
        // than the window that would break it: the gradient is (2, 1)/√5, every pair agreeing.
        let sensor = SensorGeometry::new(16, 16).unwrap();
        let mut w = EventWindow::new(sensor, 5000);
        let (mut xs, mut ys, mut ts) = (vec![3u16], vec![3u16], vec![0i64]);
        for y in 0..8u16 {
            for x in 0..8u16 {
                if (x, y) != (3, 3) {
                    xs.push(x);
                    ys.push(y);
                    ts.push(2000 + 100 * i64::from(x) + 50 * i64::from(y));
                }
            }
        }
        let order: Vec<usize> = {
            let mut o: Vec<usize> = (0..ts.len()).collect();
            o.sort_by_key(|&i| ts[i]);
            o
        };
        let pick = |v: &[u16]| order.iter().map(|&i| v[i]).collect::<Vec<u16>>();
        let (xs, ys) = (pick(&xs), pick(&ys));
        let ts: Vec<i64> = order.iter().map(|&i| ts[i]).collect();
        let ps = vec![1u8; ts.len()];
        w.ingest(&packet(&xs, &ys, &ts, &ps, 0, 3200), everything());
        let mut fit = crate::fast_path::direction::GradientFit::default();
        w.gradient(everything(), 6000, &mut fit);
        // 8 rows of 7 horizontal pairs and 7 rows of 8 vertical ones, less the stale pixel's 4.
        assert_eq!(fit.count(), 7 * 8 * 2 - 4);
        let d = fit.solve().unwrap();
        let s = 5f32.sqrt();
        assert!(
            (d.unit.0 - 2.0 / s).abs() < 1e-4 && (d.unit.1 - 1.0 / s).abs() < 1e-4,
            "{d:?}"
        );
        assert!(d.confidence > 0.99, "{d:?}");
    }

    #[test]
    fn an_occupancy_row_is_is_on_over_the_run_off_the_sensor_too() {
        let sensor = SensorGeometry {
            width: 16,
            height: 4,
        };
        let mut w = EventWindow::new(sensor, 1000);
        let xs: Vec<u16> = (0..16).collect();
        let ys = vec![2; 16];
        let ts: Vec<i64> = (0..16).map(|i| 100 * i).collect();
        let ps = vec![1; 16];
        w.ingest(&packet(&xs, &ys, &ts, &ps, 0, 1600), everything());
        let now = 1800;
        for (x0, y) in [
            (-5, 2),
            (0, 2),
            (7, 2),
            (12, 2),
            (20, 2),
            (-30, 2),
            (3, -1),
            (3, 4),
        ] {
            let mut row = vec![9.0; 10];
            w.occupancy_row(x0, y, now, &mut row);
            for (c, &v) in row.iter().enumerate() {
                let expected = f32::from(u8::from(w.is_on(x0 + c as i32, y, now)));
                assert!(
                    (v - expected).abs() < f32::EPSILON,
                    "x0 {x0}, y {y}, column {c}"
                );
            }
        }
    }
}
