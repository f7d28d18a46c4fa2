//! A deterministic toy scene for doctests, tests, benches and demos: a dark square moving at
//! constant velocity over a bright, noisy background.
//!
//! This is not the air-to-air simulator (that is `aeuav-sim`); it exists so that the core can show
//! itself working with no files and no other crate. Every random number comes from a 64-bit
//! xorshift ([`crate::rng::XorShift64`]) seeded by the caller, so the same parameters give the same events on every machine.
//!
//! Event model: at each time step of `step_micros`, every pixel the square's leading edge enters
//! fires an OFF event (the pixel darkens) and every pixel its trailing edge leaves fires an ON
//! event; background-activity noise adds uniformly spread events at `noise_events_per_sec`.

use crate::event::{Event, Polarity};
use crate::geometry::{BoundingBox, Point2, SensorGeometry, Velocity};
use crate::packet::EventBuffer;
use crate::rng::XorShift64;

/// A square of side `side_px` moving from `start` at `velocity_px_per_sec`.
#[derive(Clone, Debug)]
pub struct MovingSquare {
    /// Sensor the scene is rendered for.
    pub sensor: SensorGeometry,
    /// Side of the square, pixels.
    pub side_px: f32,
    /// Centre at time 0, sensor pixels.
    pub start_center_in_sensor: Point2,
    /// Velocity, px/s.
    pub velocity_px_per_sec: Velocity,
    /// Render step, µs.
    pub step_micros: i64,
    /// Background-activity noise rate over the whole sensor, events/s.
    pub noise_events_per_sec: f64,
    /// Seed of the noise.
    pub seed: u64,
}

impl Default for MovingSquare {
    /// A 24 px square crossing an EVK4 HD sensor at (300, −120) px/s, 1 ms steps, 20 kev/s noise.
    fn default() -> Self {
        Self {
            sensor: SensorGeometry::EVK4_HD,
            side_px: 24.0,
            start_center_in_sensor: Point2::new(400.0, 420.0),
            velocity_px_per_sec: Velocity::new(300.0, -120.0),
            step_micros: 1000,
            noise_events_per_sec: 20_000.0,
            seed: 1,
        }
    }
}

impl MovingSquare {
    /// The true box at `timestamp_micros`.
    #[must_use]
    pub fn truth_at(&self, timestamp_micros: i64) -> BoundingBox {
        let t = timestamp_micros as f32 * 1e-6;
        BoundingBox {
            cx: self.start_center_in_sensor.x + self.velocity_px_per_sec.x * t,
            cy: self.start_center_in_sensor.y + self.velocity_px_per_sec.y * t,
            w: self.side_px,
            h: self.side_px,
        }
    }

    /// Renders `[0, duration_micros)` into `out` (appending), in time order.
    pub fn render(&self, duration_micros: i64, out: &mut EventBuffer) {
        let mut rng = XorShift64::new(self.seed);
        let step = self.step_micros.max(1);
        let noise_per_step = self.noise_events_per_sec * step as f64 * 1e-6;
        let mut step_events: Vec<Event> = Vec::new();
        let mut t = 0;
        while t < duration_micros {
            step_events.clear();
            let before = self.truth_at(t);
            let after = self.truth_at(t + step);
            self.edge_events(&before, &after, t, step, &mut rng, &mut step_events);
            let mut noise = noise_per_step.floor() as u64;
            if rng.next_f64() < noise_per_step.fract() {
                noise += 1;
            }
            for _ in 0..noise {
                step_events.push(Event {
                    x: rng.below(u64::from(self.sensor.width)) as u16,
                    y: rng.below(u64::from(self.sensor.height)) as u16,
                    timestamp_micros: t + rng.below(step as u64) as i64,
                    polarity: if rng.next_u64() & 1 == 0 {
                        Polarity::Off
                    } else {
                        Polarity::On
                    },
                });
            }
            step_events.sort_by_key(|e| e.timestamp_micros);
            for &event in &step_events {
                out.push(event);
            }
            t += step;
        }
    }

    /// Pixels covered by `after` but not `before` darken (OFF); the reverse brighten (ON).
    fn edge_events(
        &self,
        before: &BoundingBox,
        after: &BoundingBox,
        t0: i64,
        step: i64,
        rng: &mut XorShift64,
        out: &mut Vec<Event>,
    ) {
        let covers = |b: &BoundingBox, x: f32, y: f32| {
            (x - b.cx).abs() <= b.w / 2.0 && (y - b.cy).abs() <= b.h / 2.0
        };
        let x0 = (before.cx.min(after.cx) - self.side_px).floor().max(0.0) as u16;
        let x1 = (before.cx.max(after.cx) + self.side_px).ceil() as u16;
        let y0 = (before.cy.min(after.cy) - self.side_px).floor().max(0.0) as u16;
        let y1 = (before.cy.max(after.cy) + self.side_px).ceil() as u16;
        for y in y0..y1.min(self.sensor.height) {
            for x in x0..x1.min(self.sensor.width) {
                let (px, py) = (f32::from(x) + 0.5, f32::from(y) + 0.5);
                let polarity = match (covers(before, px, py), covers(after, px, py)) {
                    (false, true) => Polarity::Off,
                    (true, false) => Polarity::On,
                    _ => continue,
                };
                out.push(Event {
                    x,
                    y,
                    timestamp_micros: t0 + rng.below(step as u64) as i64,
                    polarity,
                });
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn same_seed_same_events() {
        let scene = MovingSquare::default();
        let (mut a, mut b) = (EventBuffer::default(), EventBuffer::default());
        scene.render(50_000, &mut a);
        scene.render(50_000, &mut b);
        assert_eq!(a, b);
        assert!(a.len() > 1000, "{} events", a.len());
    }

    #[test]
    fn edge_events_lie_near_the_true_box() {
        let scene = MovingSquare {
            noise_events_per_sec: 0.0,
            ..MovingSquare::default()
        };
        let mut events = EventBuffer::default();
        scene.render(20_000, &mut events);
        for event in events.as_packet().iter() {
            let truth = scene.truth_at(event.timestamp_micros);
            assert!((f32::from(event.x) + 0.5 - truth.cx).abs() <= truth.w / 2.0 + 2.0);
            assert!((f32::from(event.y) + 0.5 - truth.cy).abs() <= truth.h / 2.0 + 2.0);
        }
        let times = &events.timestamp_micros;
        assert!(times.windows(2).all(|w| w[0] <= w[1]));
    }
}
