//! The event pixel: a DVS model in the manner of v2e and ESIM.
//!
//! Each pixel keeps the log intensity of its last event (its reference). When a new frame's log
//! intensity `L` has moved from the reference by at least the pixel's ON (or OFF) threshold, the
//! pixel emits one event per threshold crossed, each timed by linear interpolation of `L` between
//! the previous frame and this one (microsecond resolution), and its reference moves by the
//! thresholds crossed. Thresholds vary per pixel (mismatch: `C·(1 + σ·N(0,1))`). After an event a
//! pixel is blind for the refractory period: crossings then are lost (the reference still moves,
//! as the pixel's reset level would). Background activity: Poisson events at a rate per pixel,
//! uniformly in time, polarity at random; hot pixels: a few pixels firing at a high rate. Noise
//! events do not move the reference (they model leakage and shot noise, not light).

use fsft_core::{Event, Polarity};
use serde::{Deserialize, Serialize};

use crate::rng::{Distributions, XorShift64, stream};

/// Sensor model parameters.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DvsConfig {
    /// Mean contrast threshold, log-intensity units. Default 0.25 (v2e's default 0.2; the IMX636's
    /// nominal sensitivity is about 25 %).
    pub threshold: f32,
    /// Relative per-pixel threshold mismatch σ. Default 0.03.
    pub threshold_sigma: f32,
    /// Refractory period, µs. Default 100.
    pub refractory_micros: i64,
    /// Background-activity rate per pixel, Hz. Default 0.05 (day); night scenes use more.
    pub background_rate_hz: f64,
    /// Number of hot pixels. Default 12.
    pub hot_pixels: usize,
    /// Event rate of a hot pixel, Hz. Default 300.
    pub hot_pixel_rate_hz: f64,
    /// Most events one pixel emits in one render step (bounds bursts at sudden flashes).
    pub max_events_per_step: u32,
}

impl Default for DvsConfig {
    fn default() -> Self {
        Self {
            threshold: 0.25,
            threshold_sigma: 0.03,
            refractory_micros: 100,
            background_rate_hz: 0.05,
            hot_pixels: 12,
            hot_pixel_rate_hz: 300.0,
            max_events_per_step: 8,
        }
    }
}

/// Per-pixel state of the sensor.
pub struct Dvs {
    width: usize,
    height: usize,
    config: DvsConfig,
    reference: Vec<f32>,
    previous: Vec<f32>,
    threshold_on: Vec<f32>,
    threshold_off: Vec<f32>,
    last_event_micros: Vec<i64>,
    hot: Vec<usize>,
    noise: XorShift64,
}

impl Dvs {
    /// A sensor of `width × height` pixels that starts adapted to `initial` (log intensities).
    ///
    /// # Panics
    /// When `initial` is not `width · height` long.
    #[must_use]
    pub fn new(width: usize, height: usize, config: DvsConfig, initial: &[f32], seed: u64) -> Self {
        assert_eq!(initial.len(), width * height, "initial frame size");
        let mut rng = stream(seed, "dvs-mismatch");
        let mut threshold = || {
            let c = config.threshold * (1.0 + config.threshold_sigma * rng.gaussian() as f32);
            c.max(0.01)
        };
        let threshold_on: Vec<f32> = (0..width * height).map(|_| threshold()).collect();
        let threshold_off: Vec<f32> = (0..width * height).map(|_| threshold()).collect();
        let mut hot_rng = stream(seed, "dvs-hot");
        let hot = (0..config.hot_pixels)
            .map(|_| hot_rng.below((width * height) as u64) as usize)
            .collect();
        Self {
            width,
            height,
            reference: initial.to_vec(),
            previous: initial.to_vec(),
            threshold_on,
            threshold_off,
            last_event_micros: vec![i64::MIN / 2; width * height],
            hot,
            config,
            noise: stream(seed, "dvs-noise"),
        }
    }

    /// Adapts every pixel to `frame` (reference and previous level), as a sensor left to settle
    /// on a still scene; thresholds, noise state and hot pixels are kept.
    ///
    /// # Panics
    /// When `frame` is not one sensor frame.
    pub fn adapt(&mut self, frame: &[f32]) {
        self.reference.copy_from_slice(frame);
        self.previous.copy_from_slice(frame);
    }

    /// Advances from the previous frame to `frame` over `[t0, t0 + dt)` µs, appending the events
    /// (unsorted) to `out`.
    ///
    /// # Panics
    /// When `frame` is not one sensor frame.
    pub fn step(&mut self, frame: &[f32], t0_micros: i64, dt_micros: i64, out: &mut Vec<Event>) {
        assert_eq!(frame.len(), self.reference.len(), "frame size");
        let width = self.width;
        for (idx, &level) in frame.iter().enumerate() {
            let diff = level - self.reference[idx];
            if diff >= self.threshold_on[idx] || -diff >= self.threshold_off[idx] {
                self.fire(idx, level, t0_micros, dt_micros, width, out);
            }
            self.previous[idx] = level;
        }
        self.add_noise(t0_micros, dt_micros, out);
    }

    #[cold]
    fn fire(
        &mut self,
        idx: usize,
        level: f32,
        t0: i64,
        dt: i64,
        width: usize,
        out: &mut Vec<Event>,
    ) {
        let (prev, reference) = (self.previous[idx], self.reference[idx]);
        let on = level > reference;
        let threshold = if on {
            self.threshold_on[idx]
        } else {
            self.threshold_off[idx]
        };
        let crossings = ((level - reference).abs() / threshold).floor() as u32;
        let sign = if on { 1.0 } else { -1.0 };
        let span = level - prev;
        for k in 1..=crossings.min(self.config.max_events_per_step) {
            let crossing = reference + sign * threshold * k as f32;
            let fraction = if span.abs() > f32::EPSILON {
                ((crossing - prev) / span).clamp(0.0, 1.0)
            } else {
                1.0
            };
            let t = t0 + ((f64::from(fraction) * dt as f64) as i64).min(dt - 1);
            if t - self.last_event_micros[idx] < self.config.refractory_micros {
                continue;
            }
            self.last_event_micros[idx] = t;
            out.push(Event {
                x: (idx % width) as u16,
                y: (idx / width) as u16,
                timestamp_micros: t,
                polarity: if on { Polarity::On } else { Polarity::Off },
            });
        }
        self.reference[idx] = reference + sign * threshold * crossings as f32;
    }

    fn add_noise(&mut self, t0: i64, dt: i64, out: &mut Vec<Event>) {
        let pixels = self.width * self.height;
        let lambda = self.config.background_rate_hz * pixels as f64 * dt as f64 * 1e-6;
        for _ in 0..self.noise.poisson(lambda) {
            let idx = self.noise.below(pixels as u64) as usize;
            self.noise_event(idx, t0, dt, out);
        }
        let hot_lambda = self.config.hot_pixel_rate_hz * dt as f64 * 1e-6;
        for k in 0..self.hot.len() {
            let idx = self.hot[k];
            for _ in 0..self.noise.poisson(hot_lambda) {
                self.noise_event(idx, t0, dt, out);
            }
        }
    }

    /// One noise event at pixel `idx`, at a uniform time in the step, unless refractory.
    fn noise_event(&mut self, idx: usize, t0: i64, dt: i64, out: &mut Vec<Event>) {
        let t = t0 + self.noise.below(dt.max(1) as u64) as i64;
        if t - self.last_event_micros[idx] < self.config.refractory_micros {
            return;
        }
        self.last_event_micros[idx] = t;
        let polarity = if self.noise.next_u64() & 1 == 0 {
            Polarity::Off
        } else {
            Polarity::On
        };
        out.push(Event {
            x: (idx % self.width) as u16,
            y: (idx / self.width) as u16,
            timestamp_micros: t,
            polarity,
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn quiet() -> DvsConfig {
        DvsConfig {
            background_rate_hz: 0.0,
            hot_pixels: 0,
            threshold_sigma: 0.0,
            ..DvsConfig::default()
        }
    }

    #[test]
    fn a_ramp_crosses_one_threshold_per_step_of_contrast() {
        let mut dvs = Dvs::new(1, 1, quiet(), &[0.0], 1);
        let mut out = Vec::new();
        // 0 → 1.0 in one step: four crossings of 0.25, at a quarter of the step each.
        dvs.step(&[1.0], 0, 1000, &mut out);
        let times: Vec<i64> = out.iter().map(|e| e.timestamp_micros).collect();
        assert_eq!(times, vec![250, 500, 750, 999]);
        assert!(out.iter().all(|e| e.polarity == Polarity::On));
        out.clear();
        dvs.step(&[0.4], 1000, 1000, &mut out);
        assert_eq!(out.len(), 2, "1.0 → 0.4 crosses two OFF thresholds");
        assert!(out.iter().all(|e| e.polarity == Polarity::Off));
    }

    #[test]
    fn the_refractory_period_drops_close_events() {
        let config = DvsConfig {
            refractory_micros: 400,
            ..quiet()
        };
        let mut dvs = Dvs::new(1, 1, config, &[0.0], 1);
        let mut out = Vec::new();
        dvs.step(&[1.0], 0, 1000, &mut out);
        let times: Vec<i64> = out.iter().map(|e| e.timestamp_micros).collect();
        assert_eq!(times, vec![250, 750]);
    }

    #[test]
    fn noise_rate_matches_its_setting() {
        let config = DvsConfig {
            background_rate_hz: 2.0,
            hot_pixels: 0,
            ..DvsConfig::default()
        };
        let frame = vec![0.0; 100 * 100];
        let mut dvs = Dvs::new(100, 100, config, &frame, 3);
        let mut out = Vec::new();
        for k in 0..1000 {
            dvs.step(&frame, k * 1000, 1000, &mut out);
        }
        // 2 Hz × 10⁴ pixels × 1 s = 20 000 expected.
        assert!((19_000..21_000).contains(&out.len()), "{}", out.len());
    }
}
