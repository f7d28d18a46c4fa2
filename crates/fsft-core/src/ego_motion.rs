//! The ego-motion stage: the background's image motion near the target, and which events move
//! with it.
//!
//! In air-to-air scenes the observer turns, so the whole background streams across the sensor;
//! over a textured city its events outnumber the target's ten to one near the box. A rotation
//! moves a distant background almost rigidly across a narrow field of view (29° for the EVK4 HD
//! behind a 12 mm lens), so near the target its image motion is one velocity `v` (px/s).
//!
//! **Where `v` comes from.** From the observer's IMU when the caller gives its samples (the
//! tracker turns the gyro's rate into the image motion it induces, see [`image_velocity`]); else
//! from the events (the *event-only* estimate): every sampled event of the scanned region
//! outside the box (grown by `exclusion_box_scale`) gives the time-surface gradient `g` at its
//! pixel, `g = (∂t/∂x, ∂t/∂y)` in s/px, from its most recent neighbour along each axis (the
//! edge that just reached the pixel passed that neighbour `1/v_n` earlier; the other neighbour
//! holds an older edge). A pattern moving rigidly at `v` satisfies the flow constraint
//! `g·v = 1` at every pixel whatever the edge's orientation, so `v` is the least-squares
//! solution of the samples' constraints, reweighted (Huber, from the previous packet's `v`) so
//! that the target's and the noise's samples weigh little. The estimate of a packet serves the
//! next one.
//!
//! **Which events move with it** (the consistency test): an event at pixel `p` moves with the
//! background when the pixel `k = upstream_px` upstream along `v` (`p − k·v/‖v‖`, rounded)
//! fired between `lo·k/‖v‖` and `hi·k/‖v‖` earlier (`age_ratio_range`): the pattern that makes
//! this event was there then. Such events are set aside before the pathways take theirs, but
//! only where the background makes them: when, on the previous packet, the events around the
//! box (outside it) that pass the test reached `min_clutter_events_per_px_per_sec`. Over an
//! empty sky the target's own events can pass the test (a target the camera follows moves with
//! the background), and there they are kept.
//!
//! The stage keeps the latest time of every event of the scanned region in its own plane (the
//! sliding window's holds only the events its filter accepted). Cost: a few loads and compares
//! per scanned event; the solve is a 2×2 system per iteration over at most `max_samples`.

use crate::config::EgoMotionConfig;
use crate::geometry::SensorGeometry;
use crate::region::{PixelRegion, SCAN_BLOCK};

/// The solve's ridge, relative to the mean diagonal of the normal equations.
const RIDGE: f64 = 1e-3;

/// A time far enough in the past to be outside any test.
const NEVER: i64 = i64::MIN / 4;

/// The image velocity a rotation of the camera induces at a pixel, px/s: a world point at
/// infinity seen at `pixel` moves by `ẋ = f·(ū·v̄·ωx − (1 + ū²)·ωy + v̄·ωz)`,
/// `ẏ = f·((1 + v̄²)·ωx − ū·v̄·ωy − ū·ωz)`, with `(ū, v̄)` the pixel's normalised coordinates
/// (offsets from the principal point over `f`) and `ω` the camera's angular rate in its own
/// frame (x right, y down, z forward), rad/s. Near the principal point this is `(−f·ωy, f·ωx)`.
#[must_use]
pub fn image_velocity(
    focal_px: f32,
    principal_px: (f32, f32),
    pixel: (f32, f32),
    omega_camera: [f32; 3],
) -> (f32, f32) {
    let u = (pixel.0 - principal_px.0) / focal_px;
    let v = (pixel.1 - principal_px.1) / focal_px;
    let [wx, wy, wz] = omega_camera;
    (
        focal_px * (u * v * wx - (1.0 + u * u) * wy + v * wz),
        focal_px * ((1.0 + v * v) * wx - u * v * wy - u * wz),
    )
}

/// The test a packet's events go through: the upstream pixel's plane offset and the age window.
#[derive(Clone, Copy, Debug)]
struct UpstreamTest {
    /// Plane index offset of the upstream pixel.
    offset: isize,
    /// Ages (µs) that pass: `[lo, hi)`.
    lo: i64,
    hi: i64,
}

/// What the stage reports of a packet (diagnostics).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct EgoMotionDiagnostics {
    /// The background velocity the packet's test used, px/s (`None`: no test).
    pub velocity_px_per_sec: Option<(f32, f32)>,
    /// Whether it came from the IMU (else from the events of the packets before).
    pub from_imu: bool,
    /// Events that moved with the background.
    pub background_events: u32,
    /// Whether they were set aside (the clutter around the target was high enough).
    pub filtering: bool,
    /// Background-consistent events around the box, per px per second.
    pub clutter_events_per_px_per_sec: f32,
    /// Gradient samples of the event-only estimate.
    pub samples: u32,
}

/// The ego-motion stage: its time plane, the gradient samples, the estimate.
#[derive(Debug)]
pub(crate) struct EgoMotion {
    config: EgoMotionConfig,
    width: usize,
    height: usize,
    /// Latest time of every scanned event, per pixel.
    latest_micros: Vec<i64>,
    /// This packet's gradient samples (s/px), at most `max_samples`.
    samples: Vec<(f32, f32)>,
    /// The events' own estimate from the packets before, px/s.
    estimate: Option<(f32, f32)>,
    /// Background-consistent events around the box on the previous packet, per px per second.
    clutter: f32,
    /// Scanned events of the previous packet (sets the sampling stride).
    last_scanned: usize,
    /// The foreground indices of the block being scanned.
    kept: Box<[u16; SCAN_BLOCK]>,
}

impl EgoMotion {
    /// Allocates the plane over `sensor` and the sample buffer.
    pub(crate) fn new(config: EgoMotionConfig, sensor: SensorGeometry) -> Self {
        Self {
            width: usize::from(sensor.width),
            height: usize::from(sensor.height),
            latest_micros: vec![NEVER; sensor.pixel_count()],
            samples: Vec::with_capacity(config.max_samples),
            estimate: None,
            clutter: 0.0,
            last_scanned: 0,
            kept: Box::new([0; SCAN_BLOCK]),
            config,
        }
    }

    /// Forgets everything (reuses the buffers).
    pub(crate) fn reset(&mut self) {
        self.latest_micros.fill(NEVER);
        self.samples.clear();
        self.estimate = None;
        self.clutter = 0.0;
        self.last_scanned = 0;
    }

    /// The events' own estimate from the packets so far, px/s.
    pub(crate) fn estimate(&self) -> Option<(f32, f32)> {
        self.estimate
    }

    /// Starts a packet's share of the scan. `velocity` is the background's image velocity for
    /// this packet (the IMU's, or `None` to use the events' estimate); `exclude` is the box
    /// grown by `exclusion_box_scale`; `scanned` the region the scan covers (for the clutter
    /// density); `packet_secs` the packet's length.
    pub(crate) fn begin_scan(
        &mut self,
        imu_velocity: Option<(f32, f32)>,
        exclude: PixelRegion,
        scanned: PixelRegion,
        packet_secs: f32,
    ) -> EgoIngest<'_> {
        let velocity = imu_velocity.or(self.estimate);
        let test = velocity.and_then(|v| self.upstream_test(v));
        let stride = (self.last_scanned / self.config.max_samples).max(1);
        self.samples.clear();
        let filtering =
            test.is_some() && self.clutter >= self.config.min_clutter_events_per_px_per_sec;
        EgoIngest {
            diagnostics: EgoMotionDiagnostics {
                velocity_px_per_sec: test.and(velocity),
                from_imu: imu_velocity.is_some(),
                filtering,
                ..EgoMotionDiagnostics::default()
            },
            stage: self,
            test,
            exclude,
            scanned,
            packet_secs,
            stride,
            phase: 0,
            seen: 0,
            around: 0,
        }
    }

    /// The upstream test for background velocity `v`, when it is fast enough.
    fn upstream_test(&self, (vx, vy): (f32, f32)) -> Option<UpstreamTest> {
        let speed = vx.hypot(vy);
        if !(speed.is_finite() && speed >= self.config.min_speed_px_per_sec) {
            return None;
        }
        let k = self.config.upstream_px;
        // The pixel whose centre is nearest `p + ½ − k·v/‖v‖`.
        let dx = (0.5 - vx / speed * k).floor() as isize;
        let dy = (0.5 - vy / speed * k).floor() as isize;
        let unit_micros = k / speed * 1e6;
        let (lo, hi) = self.config.age_ratio_range;
        Some(UpstreamTest {
            offset: dy * self.width as isize + dx,
            lo: (lo * unit_micros) as i64,
            hi: (hi * unit_micros) as i64,
        })
    }

    /// The robust fit of `g·v = 1` over this packet's samples, from the previous estimate.
    fn solve(&self) -> Option<(f32, f32)> {
        let c = &self.config;
        if self.samples.len() < c.min_samples {
            return None;
        }
        let huber = f64::from(c.huber_threshold);
        let start = self.estimate.map(|(x, y)| (f64::from(x), f64::from(y)));
        let mut v = start.unwrap_or((0.0, 0.0));
        for iteration in 0..c.iterations {
            // Without a previous estimate the first pass is plain least squares.
            let plain = iteration == 0 && start.is_none();
            let (mut sxx, mut sxy, mut syy, mut sx, mut sy) = (0f64, 0f64, 0f64, 0f64, 0f64);
            for &(gx, gy) in &self.samples {
                let (gx, gy) = (f64::from(gx), f64::from(gy));
                let r = (gx * v.0 + gy * v.1 - 1.0).abs();
                let w = if plain || r <= huber { 1.0 } else { huber / r };
                sxx += w * gx * gx;
                sxy += w * gx * gy;
                syy += w * gy * gy;
                sx += w * gx;
                sy += w * gy;
            }
            // A ridge of a thousandth of the mean curvature: a background whose edges share
            // one orientation constrains only the velocity across them (the aperture
            // problem); along them the solution stays near zero instead of the system being
            // singular.
            let ridge = RIDGE * 0.5 * (sxx + syy);
            let (sxx, syy) = (sxx + ridge, syy + ridge);
            let det = sxx * syy - sxy * sxy;
            if !(det.is_finite() && det.abs() > 1e-30) {
                return None;
            }
            v = ((syy * sx - sxy * sy) / det, (sxx * sy - sxy * sx) / det);
        }
        let speed = v.0.hypot(v.1);
        (speed.is_finite() && speed <= f64::from(c.max_speed_px_per_sec))
            .then_some((v.0 as f32, v.1 as f32))
    }
}

/// The ego-motion stage's share of the packet scan: it tests and records every scanned event
/// and hands the pathways the ones that do not move with the background.
#[derive(Debug)]
pub(crate) struct EgoIngest<'a> {
    stage: &'a mut EgoMotion,
    test: Option<UpstreamTest>,
    exclude: PixelRegion,
    scanned: PixelRegion,
    packet_secs: f32,
    stride: usize,
    phase: usize,
    seen: usize,
    /// Background-consistent events outside `exclude`.
    around: u32,
    diagnostics: EgoMotionDiagnostics,
}

impl EgoIngest<'_> {
    /// Tests the events at offsets `inside` of one scan block, records their times and samples
    /// their gradients; returns the offsets the pathways take (all of them unless filtering).
    #[inline]
    pub(crate) fn take<'b>(
        &'b mut self,
        (xs, ys, ts): (&[u16], &[u16], &[i64]),
        inside: &'b [u16],
    ) -> &'b [u16] {
        self.seen += inside.len();
        let filtering = self.diagnostics.filtering;
        let mut n = 0;
        for &k in inside {
            let i = usize::from(k);
            let (x, y, t) = (xs[i], ys[i], ts[i]);
            let Some(p) = self.pixel(x, y) else {
                continue;
            };
            let background = self.moves_with_background(p, t);
            let around = !self.exclude.contains(x, y);
            self.stage.latest_micros[p] = self.stage.latest_micros[p].max(t);
            if around {
                self.around += u32::from(background);
                self.sample(p, t);
            }
            self.diagnostics.background_events += u32::from(background);
            // `n` counts the kept offsets among those seen, so the masked store stays in bounds.
            self.stage.kept[n & (SCAN_BLOCK - 1)] = k;
            n += usize::from(!(background & filtering));
        }
        if filtering {
            &self.stage.kept[..n]
        } else {
            inside
        }
    }

    /// The plane index of `(x, y)`.
    #[inline]
    fn pixel(&self, x: u16, y: u16) -> Option<usize> {
        let (x, y) = (usize::from(x), usize::from(y));
        (x < self.stage.width && y < self.stage.height).then(|| y * self.stage.width + x)
    }

    /// Whether the event at plane index `p` and time `t` passes the upstream test.
    #[inline]
    fn moves_with_background(&self, p: usize, t: i64) -> bool {
        self.test.is_some_and(|test| {
            p.checked_add_signed(test.offset)
                .and_then(|u| self.stage.latest_micros.get(u))
                .is_some_and(|&upstream| {
                    let age = t - upstream;
                    age >= test.lo && age < test.hi
                })
        })
    }

    /// One time-surface gradient sample at `p` (every `stride`-th event around the box): along
    /// each axis the most recent neighbour within `max_gradient_age_micros`.
    fn sample(&mut self, p: usize, t: i64) {
        self.phase += 1;
        if self.phase < self.stride || self.stage.samples.len() >= self.stage.config.max_samples {
            return;
        }
        self.phase = 0;
        let w = self.stage.width;
        let (x, y) = (p % w, p / w);
        if x == 0 || y == 0 || x + 1 >= w || y + 1 >= self.stage.height {
            return;
        }
        let plane = &self.stage.latest_micros;
        let max_age = self.stage.config.max_gradient_age_micros;
        let axis = |before: i64, after: i64| {
            let (recent, sign) = if before >= after {
                (before, 1.0)
            } else {
                (after, -1.0)
            };
            (t - recent < max_age).then(|| sign * (t - recent) as f32 * 1e-6)
        };
        if let (Some(gx), Some(gy)) = (
            axis(plane[p - 1], plane[p + 1]),
            axis(plane[p - w], plane[p + w]),
        ) {
            self.stage.samples.push((gx, gy));
        }
    }

    /// Ends the packet: the events' estimate for the next packet, the clutter density.
    pub(crate) fn finish(self) -> EgoMotionDiagnostics {
        let mut diagnostics = self.diagnostics;
        diagnostics.samples = self.stage.samples.len() as u32;
        self.stage.estimate = self.stage.solve();
        let area = |r: PixelRegion| f32::from(r.x1 - r.x0) * f32::from(r.y1 - r.y0);
        let ring = (area(self.scanned) - area(self.exclude)).max(1.0);
        self.stage.clutter = self.around as f32 / ring / self.packet_secs.max(1e-4);
        self.stage.last_scanned = self.seen;
        diagnostics.clutter_events_per_px_per_sec = self.stage.clutter;
        diagnostics
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::EgoMotionConfig;

    const SENSOR: SensorGeometry = SensorGeometry {
        width: 200,
        height: 120,
    };

    /// A background of vertical edges every `spacing` px moving at `vx` px/s: each pixel fires
    /// when an edge crosses its centre. Returns (x, y, t) sorted by time over `[t0, t1)`.
    fn moving_edges(vx: f32, spacing: f32, t0: i64, t1: i64) -> Vec<(u16, u16, i64)> {
        let mut out = Vec::new();
        for y in 0..SENSOR.height {
            for x in 0..SENSOR.width {
                // Edge j is at x = j·spacing + vx·t; it crosses x + ½ at t = (x + ½ − j·s)/vx.
                let c = f32::from(x) + 0.5;
                for j in -40..40 {
                    let t = (c - j as f32 * spacing) / vx * 1e6;
                    let t = t.round() as i64;
                    if t >= t0 && t < t1 {
                        out.push((x, y, t));
                    }
                }
            }
        }
        out.sort_by_key(|e| e.2);
        out
    }

    fn scan(
        stage: &mut EgoMotion,
        events: &[(u16, u16, i64)],
        exclude: PixelRegion,
    ) -> EgoMotionDiagnostics {
        let all = PixelRegion::around(100.0, 60.0, 1000.0, SENSOR);
        let mut ingest = stage.begin_scan(None, exclude, all, 0.01);
        for chunk in events.chunks(SCAN_BLOCK) {
            let xs: Vec<u16> = chunk.iter().map(|e| e.0).collect();
            let ys: Vec<u16> = chunk.iter().map(|e| e.1).collect();
            let ts: Vec<i64> = chunk.iter().map(|e| e.2).collect();
            let inside: Vec<u16> = (0..chunk.len() as u16).collect();
            ingest.take((&xs, &ys, &ts), &inside);
        }
        ingest.finish()
    }

    #[test]
    fn the_event_estimate_recovers_a_translating_background() {
        let mut stage = EgoMotion::new(EgoMotionConfig::default(), SENSOR);
        let none = PixelRegion::EMPTY;
        for k in 0..6 {
            let events = moving_edges(-240.0, 7.3, k * 10_000, (k + 1) * 10_000);
            scan(&mut stage, &events, none);
        }
        let (vx, vy) = stage.estimate().expect("an estimate");
        assert!((vx + 240.0).abs() < 15.0 && vy.abs() < 15.0, "{vx}, {vy}");
    }

    #[test]
    fn events_that_move_with_the_background_are_set_aside_only_in_clutter() {
        let mut stage = EgoMotion::new(EgoMotionConfig::default(), SENSOR);
        let none = PixelRegion::EMPTY;
        for k in 0..6 {
            scan(
                &mut stage,
                &moving_edges(300.0, 9.0, k * 10_000, (k + 1) * 10_000),
                none,
            );
        }
        let d = scan(&mut stage, &moving_edges(300.0, 9.0, 60_000, 70_000), none);
        assert!(d.filtering, "{d:?}");
        assert!(d.background_events as f32 > 0.8 * d.samples as f32, "{d:?}");
        // With the whole view excluded there is no clutter around the box: nothing is set aside
        // on the next packet.
        let all = PixelRegion::around(100.0, 60.0, 1000.0, SENSOR);
        scan(&mut stage, &moving_edges(300.0, 9.0, 70_000, 80_000), all);
        let d = scan(&mut stage, &moving_edges(300.0, 9.0, 80_000, 90_000), all);
        assert!(
            !d.filtering && d.clutter_events_per_px_per_sec == 0.0,
            "{d:?}"
        );
    }

    #[test]
    fn a_rotation_about_the_optical_axis_turns_the_image_about_the_principal_point() {
        let (f, c) = (1000.0, (640.0, 360.0));
        // Near the principal point a yaw rate moves the image sideways.
        let (vx, vy) = image_velocity(f, c, c, [0.0, 0.1, 0.0]);
        assert!((vx + 100.0).abs() < 1e-3 && vy.abs() < 1e-3);
        // Roll: a point to the right moves up (−y) for a positive rate about +z (forward).
        let (vx, vy) = image_velocity(f, c, (740.0, 360.0), [0.0, 0.0, 0.2]);
        assert!(vx.abs() < 1e-3 && (vy + 20.0).abs() < 1e-3, "{vx}, {vy}");
    }
}
