//! Acquisition without a hand-given box (`aeuav-cli track --init auto`): the slow pathway's
//! detector over the whole view, or a given region, finds the target to start tracking.
//!
//! The paper starts every sequence from the annotated first box; a deployed tracker has none.
//! [`Acquirer`] keeps the events of the search region, and once they span an accumulation it
//! runs the detector in both modes without an expected size (sides within
//! `[min_side_px, max_side_px]`, aspect at most 4) and keeps the detection of the larger fused
//! score, every half accumulation. A detection counts when its box holds at least
//! [`MIN_CONTRAST`] times the region's mean event density (a uniform noise field has no such
//! cluster over a box of a few pixels), and it is returned when it also lies within its own
//! larger side of the previous attempt's (a target persists, a chance cluster does not). Its planes are sized for the region at construction (a full EVK4 HD view holds about
//! 60 MB of planes); [`Acquirer::acquire`] allocates nothing.

use crate::config::{DetectionMode, SlowPathConfig};
use crate::geometry::SensorGeometry;
use crate::packet::EventPacket;
use crate::region::PixelRegion;
use crate::slow_path::detector::{Detection, Detector, Expectation};
use crate::slow_path::history::EventHistory;

/// Event density inside a detection over the region's mean, at least.
pub const MIN_CONTRAST: f32 = 4.0;

/// Finds a target in a region of the view.
#[derive(Debug)]
pub struct Acquirer {
    region: PixelRegion,
    config: SlowPathConfig,
    expect: Expectation,
    history: EventHistory,
    detector: Detector,
    first_micros: Option<i64>,
    last_attempt_micros: i64,
    previous: Option<Detection>,
}

impl Acquirer {
    /// An acquirer over `region` (the whole `sensor` for `None`), for targets whose sides lie in
    /// `[min_side_px, max_side_px]`, with the slow pathway's `config`.
    #[must_use]
    pub fn new(
        sensor: SensorGeometry,
        region: Option<PixelRegion>,
        min_side_px: f32,
        max_side_px: f32,
        config: SlowPathConfig,
    ) -> Self {
        let region = region.unwrap_or(PixelRegion {
            x0: 0,
            y0: 0,
            x1: sensor.width,
            y1: sensor.height,
        });
        let (w, h) = (
            usize::from(region.x1.saturating_sub(region.x0)),
            usize::from(region.y1.saturating_sub(region.y0)),
        );
        Self {
            region,
            expect: Expectation::any(min_side_px, max_side_px),
            history: EventHistory::new(config.history_capacity),
            detector: Detector::new(w, h),
            first_micros: None,
            last_attempt_micros: i64::MIN,
            previous: None,
            config,
        }
    }

    /// The search region.
    #[must_use]
    pub fn region(&self) -> PixelRegion {
        self.region
    }

    /// Keeps `packet`'s events of the region; once they span an accumulation, looks for the
    /// target at the packet's end. `None` until it is found.
    pub fn acquire(&mut self, packet: &EventPacket<'_>) -> Option<Detection> {
        self.history.push_region(packet, self.region);
        let now = packet.end_micros();
        let first = *self.first_micros.get_or_insert(packet.start_micros());
        if now - first < self.config.accumulation_micros
            || now.saturating_sub(self.last_attempt_micros) < self.config.accumulation_micros / 2
        {
            return None;
        }
        self.last_attempt_micros = now;
        let mut best: Option<Detection> = None;
        for mode in [DetectionMode::Contour, DetectionMode::Density] {
            let (found, _) = self.detector.detect(
                &self.history,
                self.region,
                now,
                mode,
                self.expect,
                &self.config,
            );
            if let Some(d) = found
                && best.is_none_or(|b| d.score > b.score)
                && self.contrast(&d, now) >= MIN_CONTRAST
            {
                best = Some(d);
            }
        }
        let confirmed = match (self.previous, best) {
            (Some(p), Some(d)) => {
                let reach = d.bbox.w.max(d.bbox.h);
                (d.bbox.cx - p.bbox.cx).hypot(d.bbox.cy - p.bbox.cy) <= reach
            }
            _ => false,
        };
        self.previous = best;
        best.filter(|_| confirmed)
    }
}

impl Acquirer {
    /// Events per pixel inside `d` over events per pixel in the region, over the accumulation.
    fn contrast(&self, d: &Detection, now: i64) -> f32 {
        let b = d.bbox;
        let (x0, x1) = (b.cx - b.w / 2.0, b.cx + b.w / 2.0);
        let (y0, y1) = (b.cy - b.h / 2.0, b.cy + b.h / 2.0);
        let (mut inside, mut all) = (0usize, 0usize);
        let r = self.region;
        self.history
            .for_each_since(now - self.config.accumulation_micros, |x, y, _| {
                if !r.contains(x, y) {
                    return;
                }
                all += 1;
                let (fx, fy) = (f32::from(x) + 0.5, f32::from(y) + 0.5);
                inside += usize::from(fx >= x0 && fx < x1 && fy >= y0 && fy < y1);
            });
        let region_px = f32::from(r.x1 - r.x0) * f32::from(r.y1 - r.y0);
        if all == 0 || b.w * b.h <= 0.0 {
            return 0.0;
        }
        (inside as f32 / (b.w * b.h)) / (all as f32 / region_px)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::packet::EventBuffer;
    use crate::synthetic::MovingSquare;

    #[test]
    fn finds_a_moving_square_in_the_whole_view() {
        let scene = MovingSquare {
            noise_events_per_sec: 200_000.0,
            ..MovingSquare::default()
        };
        let mut events = EventBuffer::default();
        scene.render(200_000, &mut events);
        let mut acquirer = Acquirer::new(scene.sensor, None, 6.0, 96.0, SlowPathConfig::default());
        let mut found = None;
        for packet in events.packets_at_rate(120.0, 0, 200_000) {
            if let Some(d) = acquirer.acquire(&packet) {
                found = Some((packet.end_micros(), d));
                break;
            }
        }
        let (t, d) = found.expect("the square is found");
        let iou = d.bbox.iou(&scene.truth_at(t));
        assert!(
            iou > 0.5,
            "{d:?} against {:?}: IoU {iou}",
            scene.truth_at(t)
        );
    }

    #[test]
    fn noise_alone_gives_nothing() {
        let scene = MovingSquare {
            noise_events_per_sec: 2_000_000.0,
            ..MovingSquare::default()
        };
        let mut events = EventBuffer::default();
        scene.render(300_000, &mut events);
        // A corner of the view the square never crosses.
        let corner = PixelRegion {
            x0: 1000,
            y0: 500,
            x1: 1200,
            y1: 700,
        };
        let mut acquirer = Acquirer::new(
            scene.sensor,
            Some(corner),
            6.0,
            96.0,
            SlowPathConfig::default(),
        );
        for packet in events.packets_at_rate(120.0, 0, 300_000) {
            assert_eq!(acquirer.acquire(&packet), None);
        }
    }
}
