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
}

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
        x >= self.x0 && x < self.x1 && y >= self.y0 && y < self.y1
    }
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

    /// Forgets every event (reuses the planes).
    pub fn clear(&mut self) {
        self.last_micros.fill(NEVER);
        self.packet_stamp.fill(0);
        self.packet = 0;
    }

    /// Window length, µs.
    #[must_use]
    pub fn window_micros(&self) -> i64 {
        self.window_micros
    }

    /// The plane index of `(x, y)` when it lies in `region` and on the sensor.
    #[inline]
    fn pixel(&self, region: PixelRegion, x: u16, y: u16) -> Option<usize> {
        let on_sensor = usize::from(x) < self.width && usize::from(y) < self.height;
        (region.contains(x, y) && on_sensor).then(|| usize::from(y) * self.width + usize::from(x))
    }

    /// Ingests the events of `packet` that fall in `region`.
    pub fn ingest(&mut self, packet: &EventPacket<'_>, region: PixelRegion) -> FilterStats {
        self.packet = self.packet.wrapping_add(1).max(1);
        let (start, end) = (packet.start_micros(), packet.end_micros());
        let (leave_lo, leave_hi) = (start - self.window_micros, end - self.window_micros);
        let mut stats = FilterStats::default();
        let (xs, ys, ts) = (packet.x(), packet.y(), packet.timestamp_micros());
        for i in 0..xs.len() {
            let Some(p) = self.pixel(region, xs[i], ys[i]) else {
                stats.outside += 1;
                continue;
            };
            if self.packet_stamp[p] == self.packet {
                self.last_micros[p] = self.last_micros[p].max(ts[i]);
                stats.repeated += 1;
                continue;
            }
            let last = self.last_micros[p];
            if last >= leave_lo && last < leave_hi {
                stats.reactivated += 1;
                continue;
            }
            self.last_micros[p] = ts[i];
            self.packet_stamp[p] = self.packet;
            stats.accepted += 1;
        }
        stats
    }

    /// Ingests the events of `packet` in `region` without filtering (the ablation without event
    /// filtering): each pixel keeps its latest time.
    pub fn ingest_unfiltered(
        &mut self,
        packet: &EventPacket<'_>,
        region: PixelRegion,
    ) -> FilterStats {
        let mut stats = FilterStats::default();
        let (xs, ys, ts) = (packet.x(), packet.y(), packet.timestamp_micros());
        for i in 0..xs.len() {
            let Some(p) = self.pixel(region, xs[i], ys[i]) else {
                stats.outside += 1;
                continue;
            };
            self.last_micros[p] = self.last_micros[p].max(ts[i]);
            stats.accepted += 1;
        }
        stats
    }

    /// Whether pixel `(x, y)` is on at time `now_micros` (its latest event is younger than the
    /// window). Pixels off the sensor are off.
    #[inline]
    #[must_use]
    pub fn is_on(&self, x: i32, y: i32, now_micros: i64) -> bool {
        if x < 0 || y < 0 || x as usize >= self.width || y as usize >= self.height {
            return false;
        }
        self.last_micros[y as usize * self.width + x as usize] > now_micros - self.window_micros
    }

    /// The latest event time of pixel `(x, y)`, if it is on at `now_micros`.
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
}
