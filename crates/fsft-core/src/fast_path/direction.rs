//! Normal-flow direction from a local spatiotemporal plane fit (the paper's Eqs. `plane_fitting`
//! and `normal_flow_dir`): `min Σ (tᵢ − a·xᵢ − b·yᵢ − c)²`, direction `(a, b)/‖(a, b)‖`.
//!
//! Two estimators. [`PlaneFit`] is the equation as written, one plane over the packet's events
//! near the prediction. On a closed target it is almost never confident: the leading and the
//! trailing edge fire at the same times in different places, so the plane through both has
//! little slope (`R²` stayed under 0.3 on the synthetic suites). [`GradientFit`] pools local
//! planes instead, one intercept per pair of neighbouring pixels of the window's latest times;
//! at each edge the local gradient points along the motion, so both edges agree. The tracker
//! uses the second by default (`fast_path.direction_method`).
//!
//! Pixels an edge crosses later have later timestamps, so the plane's gradient `(a, b)` (s/px)
//! points along the motion. Coordinates are centred on the window and times on their mean before
//! the normal equations are formed (in `f64`), so the 3×3 system is well conditioned.
//!
//! Confidence: the share of time variance the plane explains (`R²`), scaled down below
//! `MIN_CONFIDENT_EVENTS` events. Degenerate fits (too few events, all on a line, no time
//! spread, a vanishing gradient) return `None`, and the caller falls back to the Kalman velocity
//! or the full search disc.

use crate::event::Polarity;

/// Events below which a fit is not attempted.
pub const MIN_FIT_EVENTS: usize = 8;
/// Events from which the confidence is no longer scaled down.
pub const MIN_CONFIDENT_EVENTS: usize = 40;

/// A fitted direction.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Direction {
    /// Unit vector along the motion, sensor pixels (x right, y down).
    pub unit: (f32, f32),
    /// Confidence in `[0, 1]`.
    pub confidence: f32,
    /// Speed implied by the plane, px/s (`1/‖(a, b)‖`).
    pub speed_px_per_sec: f32,
}

/// Running sums of a plane fit; add events, then [`PlaneFit::solve`]. Nothing allocates.
#[derive(Clone, Copy, Debug, Default)]
pub struct PlaneFit {
    origin: (f64, f64),
    t0: f64,
    n: f64,
    sx: f64,
    sy: f64,
    st: f64,
    sxx: f64,
    sxy: f64,
    syy: f64,
    sxt: f64,
    syt: f64,
    stt: f64,
}

impl PlaneFit {
    /// An empty fit with coordinates centred on `origin_px` and times on `t0_micros`.
    #[must_use]
    pub fn new(origin_px: (f32, f32), t0_micros: i64) -> Self {
        Self {
            origin: (f64::from(origin_px.0), f64::from(origin_px.1)),
            t0: t0_micros as f64,
            ..Self::default()
        }
    }

    /// Adds an event (pixel centre `(x + 0.5, y + 0.5)`, time in µs).
    #[inline]
    pub fn add(&mut self, x: u16, y: u16, timestamp_micros: i64) {
        let x = f64::from(x) + 0.5 - self.origin.0;
        let y = f64::from(y) + 0.5 - self.origin.1;
        let t = (timestamp_micros as f64 - self.t0) * 1e-6;
        self.n += 1.0;
        self.sx += x;
        self.sy += y;
        self.st += t;
        self.sxx += x * x;
        self.sxy += x * y;
        self.syy += y * y;
        self.sxt += x * t;
        self.syt += y * t;
        self.stt += t * t;
    }

    /// Events added.
    #[must_use]
    pub fn count(&self) -> usize {
        self.n as usize
    }

    /// Solves the fit.
    #[must_use]
    pub fn solve(&self) -> Option<Direction> {
        if self.count() < MIN_FIT_EVENTS {
            return None;
        }
        let n = self.n;
        // Centred second moments.
        let (mx, my, mt) = (self.sx / n, self.sy / n, self.st / n);
        let cxx = self.sxx / n - mx * mx;
        let cxy = self.sxy / n - mx * my;
        let cyy = self.syy / n - my * my;
        let cxt = self.sxt / n - mx * mt;
        let cyt = self.syt / n - my * mt;
        let ctt = self.stt / n - mt * mt;
        let det = cxx * cyy - cxy * cxy;
        if det <= 1e-9 * (cxx + cyy).max(1e-12).powi(2) || ctt <= 1e-18 {
            return None;
        }
        let a = (cyy * cxt - cxy * cyt) / det;
        let b = (cxx * cyt - cxy * cxt) / det;
        let norm = a.hypot(b);
        if !(norm.is_finite() && norm > 1e-12) {
            return None;
        }
        // R²: explained over total time variance.
        let explained = (a * cxt + b * cyt) / ctt;
        let support = (self.n / MIN_CONFIDENT_EVENTS as f64).min(1.0);
        Some(Direction {
            unit: ((a / norm) as f32, (b / norm) as f32),
            confidence: (explained.clamp(0.0, 1.0) * support) as f32,
            speed_px_per_sec: (1.0 / norm) as f32,
        })
    }
}

/// Pooled local planes over a time plane: for neighbouring on pixels, the time difference along
/// x (pairs `(x, y)`, `(x + 1, y)`) and along y. The least-squares gradient with one intercept
/// per pair is `(a, b) = (mean Δt_x, mean Δt_y)`; the confidence is the share of `Σ Δt²` it
/// explains (1 when every pair agrees). Nothing allocates.
#[derive(Clone, Copy, Debug, Default)]
pub struct GradientFit {
    x: AxisSums,
    y: AxisSums,
}

/// Count, sum and sum of squares of one axis's time differences, s.
#[derive(Clone, Copy, Debug, Default)]
struct AxisSums {
    n: f64,
    s: f64,
    ss: f64,
}

impl AxisSums {
    #[inline]
    fn add(&mut self, dt_micros: i64) {
        let d = dt_micros as f64 * 1e-6;
        self.n += 1.0;
        self.s += d;
        self.ss += d * d;
    }
}

impl GradientFit {
    /// Adds the time difference of a horizontal pair, µs (right minus left).
    #[inline]
    pub fn add_x(&mut self, dt_micros: i64) {
        self.x.add(dt_micros);
    }

    /// Adds the time difference of a vertical pair, µs (lower minus upper).
    #[inline]
    pub fn add_y(&mut self, dt_micros: i64) {
        self.y.add(dt_micros);
    }

    /// Pairs added.
    #[cfg(test)]
    #[must_use]
    pub fn count(&self) -> usize {
        (self.x.n + self.y.n) as usize
    }

    /// Solves the fit (`None` below [`MIN_FIT_EVENTS`] pairs along either axis, or without a
    /// gradient).
    #[must_use]
    pub fn solve(&self) -> Option<Direction> {
        let (x, y) = (self.x, self.y);
        let min = MIN_FIT_EVENTS as f64;
        if x.n < min || y.n < min {
            return None;
        }
        let (a, b) = (x.s / x.n, y.s / y.n);
        let total = x.ss + y.ss;
        let norm = a.hypot(b);
        if !(norm.is_finite() && norm > 1e-12 && total > 0.0) {
            return None;
        }
        let explained = (x.n * a * a + y.n * b * b) / total;
        let support = ((x.n + y.n) / MIN_CONFIDENT_EVENTS as f64).min(1.0);
        Some(Direction {
            unit: ((a / norm) as f32, (b / norm) as f32),
            confidence: (explained.clamp(0.0, 1.0) * support) as f32,
            speed_px_per_sec: (1.0 / norm) as f32,
        })
    }
}

/// Running moments of the events near the target over one packet, for the regression of their
/// positions on their times: for a target of constant shape, every edge moves at the target's
/// velocity, so the slope of `x` (and `y`) on `t` over all its events is the velocity, whatever
/// the shape. Events uniform in time (noise, a static flicker) pull the slope towards zero, never
/// above the target's speed. Nothing allocates.
#[derive(Clone, Copy, Debug, Default)]
pub struct MotionMoments {
    n: f64,
    t: f64,
    tt: f64,
    x: f64,
    xx: f64,
    xt: f64,
    y: f64,
    yy: f64,
    yt: f64,
    /// The packet's length, µs (0: every event in the first slice).
    span_micros: i64,
    /// The events' sums over [`TIME_BINS`] equal slices of the packet, per polarity (OFF, ON).
    bins: [[TimeBin; TIME_BINS]; 2],
}

/// One slice of the packet: its events' count and the sums of their times and positions.
#[derive(Clone, Copy, Debug, Default)]
struct TimeBin {
    n: f64,
    t: f64,
    x: f64,
    y: f64,
}

/// Equal slices of the packet whose centroids [`MotionMoments::slices_follow`] orders.
const TIME_BINS: usize = 8;
/// Fewest slices holding events (of either polarity) that [`MotionMoments::slices_follow`]
/// judges. With few, chance passes more often than the 1.6 % below: with two slices of each
/// polarity, in one packet in four.
const MIN_TIME_BINS: usize = 4;
/// Kendall's rank correlation [`MotionMoments::slices_follow`] asks of the slices: over eight
/// slices, 0.6 (a balance of 18 of the 28 pairs in order) comes by chance in 1.6 % of packets
/// without motion (the exact distribution over the orders).
const MIN_SLICE_RANK_CORRELATION: f64 = 0.6;
/// Fewest events [`MotionMoments::velocity`] answers with.
const MIN_MOMENT_EVENTS: f64 = 32.0;
/// The slope [`MotionMoments::velocity`] answers with lies at least this many of its standard
/// errors from zero (on one axis at least): below it the times explain too little of the positions (a slow target
/// whose edges cross pixel boundaries all at once, or a handful of noise events) and the
/// slope is noise, however large.
const MIN_SLOPE_STANDARD_ERRORS: f64 = 3.0;

impl MotionMoments {
    /// Nothing yet of a packet `span_micros` long.
    #[must_use]
    pub fn new(span_micros: i64) -> Self {
        Self {
            span_micros: span_micros.max(0),
            ..Self::default()
        }
    }

    /// Adds an event of `polarity` at pixel `(x, y)`, `dt_micros` after the packet's start.
    #[inline]
    pub fn add(&mut self, x: u16, y: u16, dt_micros: i64, polarity: Polarity) {
        let t = dt_micros as f64 * 1e-6;
        let (x, y) = (f64::from(x), f64::from(y));
        let slice = if self.span_micros > 0 {
            let k = dt_micros.max(0).saturating_mul(TIME_BINS as i64) / self.span_micros;
            (k as usize).min(TIME_BINS - 1)
        } else {
            0
        };
        let bin = &mut self.bins[usize::from(polarity.as_byte())][slice];
        bin.n += 1.0;
        bin.t += t;
        bin.x += x;
        bin.y += y;
        self.n += 1.0;
        self.t += t;
        self.tt += t * t;
        self.x += x;
        self.xx += x * x;
        self.xt += x * t;
        self.y += y;
        self.yy += y * y;
        self.yt += y * t;
    }

    /// The slope of the positions on the times, px/s: `None` below 32 events, without a
    /// spread of times, or when on both axes the slope lies within three standard errors of
    /// zero (the scatter of the positions about the line, over `n − 2` degrees of freedom).
    #[must_use]
    pub fn velocity(&self) -> Option<(f32, f32)> {
        if self.n < MIN_MOMENT_EVENTS {
            return None;
        }
        let n = self.n;
        let (mt, mx, my) = (self.t / n, self.x / n, self.y / n);
        let var_t = self.tt / n - mt * mt;
        if !(var_t.is_finite() && var_t > 1e-12) {
            return None;
        }
        let vx = (self.xt / n - mx * mt) / var_t;
        let vy = (self.yt / n - my * mt) / var_t;
        if !(vx.is_finite() && vy.is_finite()) {
            return None;
        }
        // Per axis, the slope over its standard error: `v / √(scatter / ((n − 2)·var(t)))`,
        // with the scatter about the line `var(x) − v²·var(t)`; either axis may carry the
        // motion.
        let significant = |v: f64, moment: f64, mean: f64| {
            let scatter = (moment / n - mean * mean - v * v * var_t).max(0.0);
            v * v * var_t * (n - 2.0) >= MIN_SLOPE_STANDARD_ERRORS.powi(2) * scatter
        };
        (significant(vx, self.xx, mx) || significant(vy, self.yy, my))
            .then_some((vx as f32, vy as f32))
    }

    /// [`Self::velocity`], when the packet's slices also move that way
    /// ([`Self::slices_follow`]): what the tracker starts a target at before its first
    /// template, on a packet whose events are not yet known to be the target's.
    #[must_use]
    pub fn steady_velocity(&self) -> Option<(f32, f32)> {
        self.velocity().filter(|&v| self.slices_follow(v))
    }

    /// Whether the centroids of the packet's slices advance along `velocity`, in order, for
    /// each polarity: over the pairs of slices holding events of one polarity, Kendall's rank
    /// correlation of their times with their centroids' positions along it is at least
    /// [`MIN_SLICE_RANK_CORRELATION`]. The events of a background edge or a burst come
    /// together in place and time; their scatter is not the independent one
    /// [`Self::velocity`]'s test assumes, and shifts the mean position by several pixels from
    /// one millisecond to the next with no motion (a slow target over a city's façades read
    /// 2,600 px/s from a 5 ms packet). A moving target's slices follow one another; a rank test
    /// lets one slice with another object's burst through. Per polarity, because a target's
    /// leading and trailing edges fire with opposite polarities and cross pixel boundaries at
    /// their own times: a crisp square's slices alternate between its two edges.
    #[must_use]
    pub fn slices_follow(&self, velocity: (f32, f32)) -> bool {
        let speed = f64::from(velocity.0).hypot(f64::from(velocity.1));
        if !(speed.is_finite() && speed > 0.0) {
            return false;
        }
        let (ux, uy) = (f64::from(velocity.0) / speed, f64::from(velocity.1) / speed);
        let (mut concordance, mut pairs, mut occupied_all) = (0i32, 0usize, 0usize);
        for bins in &self.bins {
            let mut along = [0.0f64; TIME_BINS];
            let mut occupied = 0;
            for b in bins.iter().filter(|b| b.n > 0.0) {
                along[occupied] = (ux * b.x + uy * b.y) / b.n;
                occupied += 1;
            }
            let along = &along[..occupied];
            for (i, a) in along.iter().enumerate() {
                for b in &along[i + 1..] {
                    concordance += i32::from(b > a) - i32::from(b < a);
                }
            }
            pairs += occupied * occupied.saturating_sub(1) / 2;
            occupied_all += occupied;
        }
        occupied_all >= MIN_TIME_BINS
            && pairs > 0
            && f64::from(concordance) >= MIN_SLICE_RANK_CORRELATION * pairs as f64
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_fit_recovers_a_moving_edge() {
        // A straight edge moving at 200 px/s along (0.6, 0.8): pixel p fires at t = (p·d)/v.
        let (dx, dy, v) = (0.6f64, 0.8f64, 200.0f64);
        let mut fit = PlaneFit::new((20.0, 20.0), 0);
        for y in 10..30u16 {
            for x in 10..30u16 {
                let s = (f64::from(x) + 0.5 - 10.0) * dx + (f64::from(y) + 0.5 - 10.0) * dy;
                fit.add(x, y, (s / v * 1e6).round() as i64);
            }
        }
        let d = fit.solve().unwrap();
        assert!(
            (d.unit.0 - 0.6).abs() < 1e-3 && (d.unit.1 - 0.8).abs() < 1e-3,
            "{d:?}"
        );
        assert!((d.speed_px_per_sec - 200.0).abs() < 1.0, "{d:?}");
        assert!(d.confidence > 0.99);
    }

    #[test]
    fn the_local_gradient_recovers_the_motion_of_both_edges_of_a_bar() {
        // A bar 10 px wide moving at 250 px/s along (0.8, -0.6): its leading and trailing edges
        // fire at the same times 10 px apart. One plane over both has little slope; the pooled
        // local gradient has the full one.
        let (dx, dy, v) = (0.8f64, -0.6f64, 250.0f64);
        let time = |x: i64, y: i64, edge: f64| {
            ((x as f64 * dx + y as f64 * dy - edge) / v * 1e6).round() as i64
        };
        let mut local = GradientFit::default();
        let mut plane = PlaneFit::new((0.0, 0.0), 0);
        for edge in [0.0, 10.0] {
            // Pixels within 2 px of the edge line (the band it swept in 8 ms).
            let band = |x: i64, y: i64| {
                let s = x as f64 * dx + y as f64 * dy - edge;
                (0.0..2.0).contains(&s)
            };
            for y in -20..20i64 {
                for x in -20..20i64 {
                    if !band(x, y) {
                        continue;
                    }
                    plane.add((x + 40) as u16, (y + 40) as u16, time(x, y, edge));
                    if band(x + 1, y) {
                        local.add_x(time(x + 1, y, edge) - time(x, y, edge));
                    }
                    if band(x, y + 1) {
                        local.add_y(time(x, y + 1, edge) - time(x, y, edge));
                    }
                }
            }
        }
        let d = local.solve().unwrap();
        assert!(
            (d.unit.0 - 0.8).abs() < 0.05 && (d.unit.1 + 0.6).abs() < 0.05,
            "{d:?}"
        );
        assert!(d.confidence > 0.9, "{d:?}");
        let p = plane.solve().unwrap();
        assert!(p.confidence < 0.3, "one plane over both edges: {p:?}");
        assert!(GradientFit::default().solve().is_none(), "no pairs");
    }

    #[test]
    fn the_moments_recover_the_velocity_of_a_bar_with_both_edges() {
        // A 10 px bar moving at (6000, -2000) px/s: its leading and trailing edges fire
        // over the packet; the slope of position on time is the bar's velocity.
        let (vx, vy) = (6000.0f64, -2000.0f64);
        let mut m = MotionMoments::new(5_000);
        // Over 5 ms: 30 px along x, 10 px along y, rounded to pixels.
        for step in 0..100i64 {
            let t = step as f64 * 50e-6;
            for edge in [0.0, 10.0] {
                for k in 0..8 {
                    let x = 100.0 + edge + vx * t;
                    let y = 100.0 + f64::from(k) + vy * t;
                    m.add(x.round() as u16, y.round() as u16, step * 50, Polarity::On);
                }
            }
        }
        let (ex, ey) = m.velocity().unwrap();
        assert!(
            (ex - 6000.0).abs() < 120.0 && (ey + 2000.0).abs() < 60.0,
            "{ex} {ey}"
        );
        let mut still = MotionMoments::new(1_000);
        for step in 0..100i64 {
            still.add(50, 60, step * 10, Polarity::On);
        }
        let (sx, sy) = still.velocity().unwrap();
        assert!(sx.abs() < 1e-3 && sy.abs() < 1e-3, "{sx} {sy}");
        assert!(MotionMoments::default().velocity().is_none());
    }

    #[test]
    fn edges_that_fire_at_unrelated_times_have_no_velocity() {
        // A slow 24 px square: its two edge columns cross a pixel boundary within the same
        // millisecond, each event at a time that has nothing to do with its column. The raw
        // slope is thousands of px/s; it is noise.
        let mut m = MotionMoments::default();
        let mut state = 0x2545_f491_4f6c_dd1d_u64;
        for x in [388u16, 412] {
            for y in 348..372u16 {
                state ^= state << 13;
                state ^= state >> 7;
                state ^= state << 17;
                m.add(x, y, 5_000 + (state % 1_000) as i64, Polarity::On);
            }
        }
        assert!(m.velocity().is_none(), "{:?}", m.velocity());
    }

    #[test]
    fn degenerate_inputs_give_no_direction() {
        let mut fit = PlaneFit::new((0.0, 0.0), 0);
        for k in 0..5u16 {
            fit.add(k, k, i64::from(k));
        }
        assert!(fit.solve().is_none(), "too few events");
        let mut line = PlaneFit::new((0.0, 0.0), 0);
        for k in 0..50u16 {
            line.add(k, 7, i64::from(k) * 100);
        }
        assert!(line.solve().is_none(), "collinear events");
        let mut flat = PlaneFit::new((0.0, 0.0), 0);
        for k in 0..50u16 {
            flat.add(k % 7, k / 7, 1000);
        }
        assert!(flat.solve().is_none(), "no time spread");
    }

    #[test]
    fn a_start_velocity_needs_slices_that_follow_one_another() {
        // A target moving at 7,000 px/s over a 1 ms packet, and in the last slice a burst of
        // another object's events 8 px away: the slices still follow the target.
        let mut moving = MotionMoments::new(1_000);
        for dt in 0..1_000i64 {
            let x = 450.0 + 7_000.0 * dt as f64 * 1e-6;
            moving.add(x.round() as u16, 268, dt, Polarity::On);
            if dt >= 875 {
                moving.add(452, 276, dt, Polarity::from_byte(u8::from(dt % 2 == 0)));
            }
        }
        let v = moving.velocity().unwrap();
        assert!(moving.slices_follow(v), "{v:?}");
        assert_eq!(moving.steady_velocity(), Some(v));
        // A still target among bursts of a background's events that come and go in place:
        // the events' slope is large and "significant", the slices go back and forth.
        let mut bursts = MotionMoments::new(5_000);
        for dt in 0..5_000i64 {
            bursts.add(594, 217, dt, Polarity::from_byte(u8::from(dt % 2 == 0)));
            let slice = dt / 625;
            if matches!(slice, 4 | 5 | 7) {
                bursts.add(590, 232, dt, Polarity::from_byte(u8::from(dt % 3 == 0)));
            }
        }
        let v = bursts
            .velocity()
            .expect("the event-level test passes the bursts");
        assert!(!bursts.slices_follow(v), "{v:?}");
        assert_eq!(bursts.steady_velocity(), None);
    }

    #[test]
    fn a_crisp_square_s_two_edges_follow_each_in_its_polarity() {
        // A 12 px square at 6,000 px/s over a 2 ms packet: its leading edge (ON) crosses a
        // pixel boundary every 167 µs, its trailing edge (OFF) half a crossing later, so
        // the slices' centroids of both edges jump back and forth by up to 12 px. Each
        // polarity's slices advance in order.
        let mut m = MotionMoments::new(2_000);
        for k in 0..12u16 {
            let t = i64::from(k) * 167;
            for row in 300..312u16 {
                m.add(112 + k, row, t, Polarity::On);
                m.add(100 + k, row, t + 83, Polarity::Off);
            }
        }
        let v = m.velocity().unwrap();
        assert!(v.0 > 3_000.0, "{v:?}");
        assert!(m.slices_follow(v), "{v:?}");
    }
}
