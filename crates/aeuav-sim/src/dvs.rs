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

/// A rectangle of sensor pixels, `[x0, x1) × [y0, y1)`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PixelRect {
    /// First column.
    pub x0: usize,
    /// First row.
    pub y0: usize,
    /// One past the last column.
    pub x1: usize,
    /// One past the last row.
    pub y1: usize,
}

impl PixelRect {
    /// Pixels inside.
    #[must_use]
    pub fn area(&self) -> usize {
        self.x1.saturating_sub(self.x0) * self.y1.saturating_sub(self.y0)
    }

    /// Whether pixel `(x, y)` is inside.
    #[must_use]
    pub fn contains(&self, x: usize, y: usize) -> bool {
        (self.x0..self.x1).contains(&x) && (self.y0..self.y1).contains(&y)
    }

    /// Whether it lies within a `width × height` sensor (and is not inverted).
    #[must_use]
    pub fn fits(&self, width: usize, height: usize) -> bool {
        self.x0 <= self.x1 && self.y0 <= self.y1 && self.x1 <= width && self.y1 <= height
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
        self.step_span(frame, 0..frame.len(), t0_micros, dt_micros, out);
        self.add_noise(t0_micros, dt_micros, out);
    }

    /// As [`Dvs::step`] for the pixels of `rect` only (noise too): the others keep their state.
    ///
    /// # Panics
    /// When `frame` is not one sensor frame or `rect` does not fit the sensor.
    pub fn step_rect(
        &mut self,
        frame: &[f32],
        rect: PixelRect,
        t0_micros: i64,
        dt_micros: i64,
        out: &mut Vec<Event>,
    ) {
        assert_eq!(frame.len(), self.reference.len(), "frame size");
        assert!(rect.fits(self.width, self.height), "rect {rect:?}");
        for y in rect.y0..rect.y1 {
            let row = y * self.width;
            self.step_span(
                frame,
                row + rect.x0..row + rect.x1,
                t0_micros,
                dt_micros,
                out,
            );
        }
        self.add_noise_where(t0_micros, dt_micros, out, rect.area(), |idx, width| {
            rect.contains(idx % width, idx / width)
        });
    }

    /// As [`Dvs::step`] for every pixel outside `rect` (noise too).
    ///
    /// # Panics
    /// When `frame` is not one sensor frame or `rect` does not fit the sensor.
    pub fn step_outside(
        &mut self,
        frame: &[f32],
        rect: PixelRect,
        t0_micros: i64,
        dt_micros: i64,
        out: &mut Vec<Event>,
    ) {
        assert_eq!(frame.len(), self.reference.len(), "frame size");
        assert!(rect.fits(self.width, self.height), "rect {rect:?}");
        let width = self.width;
        let mut start = 0;
        for y in rect.y0..rect.y1 {
            let row = y * width;
            self.step_span(frame, start..row + rect.x0, t0_micros, dt_micros, out);
            start = row + rect.x1;
        }
        self.step_span(frame, start..frame.len(), t0_micros, dt_micros, out);
        let outside = width * self.height - rect.area();
        self.add_noise_where(t0_micros, dt_micros, out, outside, |idx, width| {
            !rect.contains(idx % width, idx / width)
        });
    }

    /// The pixel update of [`Dvs::step`] over the pixel indices `span`.
    fn step_span(
        &mut self,
        frame: &[f32],
        span: std::ops::Range<usize>,
        t0_micros: i64,
        dt_micros: i64,
        out: &mut Vec<Event>,
    ) {
        let width = self.width;
        let first = span.start;
        for (k, &level) in frame[span].iter().enumerate() {
            let idx = first + k;
            let diff = level - self.reference[idx];
            if diff >= self.threshold_on[idx] || -diff >= self.threshold_off[idx] {
                self.fire(idx, level, t0_micros, dt_micros, width, out);
            }
            self.previous[idx] = level;
        }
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

    /// The noise of [`Dvs::add_noise`] on the `pixels` pixels where `inside(idx, width)` holds:
    /// uniform positions drawn until one is inside (rejection), hot pixels that are inside.
    fn add_noise_where(
        &mut self,
        t0: i64,
        dt: i64,
        out: &mut Vec<Event>,
        pixels: usize,
        inside: impl Fn(usize, usize) -> bool,
    ) {
        let all = (self.width * self.height) as u64;
        let lambda = self.config.background_rate_hz * pixels as f64 * dt as f64 * 1e-6;
        for _ in 0..self.noise.poisson(lambda) {
            let idx = loop {
                let idx = self.noise.below(all) as usize;
                if inside(idx, self.width) {
                    break idx;
                }
            };
            self.noise_event(idx, t0, dt, out);
        }
        let hot_lambda = self.config.hot_pixel_rate_hz * dt as f64 * 1e-6;
        for k in 0..self.hot.len() {
            let idx = self.hot[k];
            if !inside(idx, self.width) {
                continue;
            }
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

    #[test]
    fn stepping_a_rect_and_the_rest_equals_stepping_the_frame() {
        let (w, h) = (40, 30);
        let start: Vec<f32> = (0..w * h).map(|i| (i % 7) as f32 * 0.1).collect();
        let next: Vec<f32> = (0..w * h).map(|i| (i % 11) as f32 * 0.13).collect();
        let rect = PixelRect {
            x0: 5,
            y0: 3,
            x1: 17,
            y1: 20,
        };
        let mut whole = Dvs::new(w, h, quiet(), &start, 2);
        let mut parts = Dvs::new(w, h, quiet(), &start, 2);
        let (mut a, mut b) = (Vec::new(), Vec::new());
        whole.step(&next, 0, 1000, &mut a);
        parts.step_rect(&next, rect, 0, 1000, &mut b);
        parts.step_outside(&next, rect, 0, 1000, &mut b);
        let key = |e: &Event| (e.timestamp_micros, e.y, e.x, e.polarity.as_byte());
        a.sort_by_key(key);
        b.sort_by_key(key);
        assert!(!a.is_empty());
        assert_eq!(a, b);
        assert_eq!(whole.reference, parts.reference);
    }

    #[test]
    fn noise_stays_in_its_region_at_its_rate() {
        let config = DvsConfig {
            background_rate_hz: 5.0,
            hot_pixels: 0,
            ..DvsConfig::default()
        };
        let frame = vec![0.0; 100 * 100];
        let rect = PixelRect {
            x0: 10,
            y0: 20,
            x1: 60,
            y1: 40,
        };
        let mut dvs = Dvs::new(100, 100, config, &frame, 3);
        let (mut inside, mut outside) = (Vec::new(), Vec::new());
        for k in 0..1000 {
            dvs.step_rect(&frame, rect, k * 1000, 1000, &mut inside);
            dvs.step_outside(&frame, rect, k * 1000, 1000, &mut outside);
        }
        let at = |e: &Event| (usize::from(e.x), usize::from(e.y));
        assert!(inside.iter().all(|e| rect.contains(at(e).0, at(e).1)));
        assert!(outside.iter().all(|e| !rect.contains(at(e).0, at(e).1)));
        // 5 Hz × 1000 pixels × 1 s and 5 Hz × 9000 pixels × 1 s.
        assert!((4500..5500).contains(&inside.len()), "{}", inside.len());
        assert!(
            (43_000..47_000).contains(&outside.len()),
            "{}",
            outside.len()
        );
    }
}
