//! Per-event labels (the paper's `ℓ_k = 1` if event `k` lies in the box `B(t_k)`), fast and
//! exact.
//!
//! An event at pixel `(x, y)` is inside the box when its pixel centre `(x + ½, y + ½)` satisfies
//! `|x + ½ − cx(t)| ≤ w(t)/2` and `|y + ½ − cy(t)| ≤ h(t)/2` (the pixel convention of
//! `ARCHITECTURE.md`, the same test the scene renderer labels its events with). Evaluating the
//! spline for every event would cost far more than reading it, so time is cut into slabs
//! ([`SLAB_MICROS`]); for each slab the trajectory gives rigorous outer and inner rectangles of
//! every box in it ([`EdgeBounds`](crate::EdgeBounds)), turned into integer pixel ranges. An event
//! outside the outer range is 0, inside the inner range 1, and only the few between (near a moving
//! edge) are decided by evaluating the box at their own time. The result is the exact label of
//! every event; [`LabelCounts::evaluated`] says how many needed the evaluation.
//!
//! Work is split over rayon's pool in blocks of [`BLOCK_EVENTS`]; each block keeps its own slab.

use rayon::prelude::*;

use crate::trajectory::Trajectory;

/// Length of a slab, µs. Only speed depends on it (the labels are exact): short slabs keep the
/// band between the inner and outer rectangles thin, long ones amortise the bounds.
pub const SLAB_MICROS: i64 = 1_000;
/// Events per parallel block.
pub const BLOCK_EVENTS: usize = 1 << 16;
/// Safety margin of the slab rectangles against rounding, px.
const MARGIN_PX: f64 = 1e-6;

/// What labelling found.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct LabelCounts {
    /// Events labelled.
    pub events: u64,
    /// Events inside the box (label 1).
    pub target: u64,
    /// Events outside the annotated span under [`Extrapolation::Refuse`](crate::Extrapolation)
    /// (label 0).
    pub outside_span: u64,
    /// Events near a box edge, decided by evaluating the box at their time.
    pub evaluated: u64,
}

impl std::ops::AddAssign for LabelCounts {
    fn add_assign(&mut self, other: Self) {
        self.events += other.events;
        self.target += other.target;
        self.outside_span += other.outside_span;
        self.evaluated += other.evaluated;
    }
}

/// Labels events against a trajectory.
#[derive(Clone, Copy, Debug)]
pub struct Labeller<'a, T: Trajectory + ?Sized> {
    trajectory: &'a T,
}

/// Integer pixel ranges of one slab: `x` in `outer_x` may be inside, in `inner_x` surely is.
#[derive(Clone, Copy, Debug)]
struct Slab {
    start: i64,
    end: i64,
    outer: [i32; 4],
    inner: [i32; 4],
}

/// The smallest pixel index whose centre may reach `edge`, and the largest.
fn first_pixel(edge: f64) -> i32 {
    (edge - 0.5).ceil().clamp(-1.0, 1e6) as i32
}
fn last_pixel(edge: f64) -> i32 {
    (edge - 0.5).floor().clamp(-1.0, 1e6) as i32
}

impl<'a, T: Trajectory + ?Sized> Labeller<'a, T> {
    /// A labeller over `trajectory`.
    #[must_use]
    pub fn new(trajectory: &'a T) -> Self {
        Self { trajectory }
    }

    /// Labels events given as columns (equal lengths; `labels` receives one byte per event:
    /// 1 target, 0 background), in parallel. Events may come in any time order; sorted input
    /// is fastest.
    ///
    /// # Panics
    /// If the columns and `labels` differ in length.
    pub fn label(&self, x: &[u16], y: &[u16], t: &[i64], labels: &mut [u8]) -> LabelCounts {
        assert!(
            x.len() == y.len() && y.len() == t.len() && t.len() == labels.len(),
            "label columns differ in length: x {}, y {}, t {}, labels {}",
            x.len(),
            y.len(),
            t.len(),
            labels.len()
        );
        labels
            .par_chunks_mut(BLOCK_EVENTS)
            .enumerate()
            .map(|(block, out)| {
                let range = block * BLOCK_EVENTS..block * BLOCK_EVENTS + out.len();
                self.label_serial(&x[range.clone()], &y[range.clone()], &t[range], out)
            })
            .reduce(LabelCounts::default, |mut a, b| {
                a += b;
                a
            })
    }

    /// Labels the events of a packet, in parallel.
    ///
    /// # Panics
    /// If `labels` is not as long as the packet.
    pub fn label_packet(
        &self,
        packet: &fsft_core::EventPacket<'_>,
        labels: &mut [u8],
    ) -> LabelCounts {
        self.label(packet.x(), packet.y(), packet.timestamp_micros(), labels)
    }

    /// Labels on the calling thread.
    ///
    /// # Panics
    /// If the columns and `labels` differ in length.
    pub fn label_serial(&self, x: &[u16], y: &[u16], t: &[i64], labels: &mut [u8]) -> LabelCounts {
        assert!(x.len() == labels.len() && y.len() == labels.len() && t.len() == labels.len());
        let (start, end) = self.trajectory.span_micros();
        let refuse = self.trajectory.extrapolation() == crate::Extrapolation::Refuse;
        let mut counts = LabelCounts {
            events: labels.len() as u64,
            ..LabelCounts::default()
        };
        let mut slab = Slab {
            start: 1,
            end: 0,
            outer: [0; 4],
            inner: [0; 4],
        };
        for (((&x, &y), &t), label) in x.iter().zip(y).zip(t).zip(labels.iter_mut()) {
            if refuse && (t < start || t > end) {
                *label = 0;
                counts.outside_span += 1;
                continue;
            }
            if t < slab.start || t >= slab.end {
                slab = self.slab(t);
            }
            let (x, y) = (i32::from(x), i32::from(y));
            let [ox0, ox1, oy0, oy1] = slab.outer;
            let inside = if x < ox0 || x > ox1 || y < oy0 || y > oy1 {
                false
            } else {
                let [ix0, ix1, iy0, iy1] = slab.inner;
                if x >= ix0 && x <= ix1 && y >= iy0 && y <= iy1 {
                    true
                } else {
                    counts.evaluated += 1;
                    self.exact(x, y, t)
                }
            };
            *label = u8::from(inside);
            counts.target += u64::from(inside);
        }
        counts
    }

    /// The exact test at the event's own time (clamped into the span by the policy).
    fn exact(&self, x: i32, y: i32, t: i64) -> bool {
        let Some(t) = self.trajectory.clamp_time(t) else {
            return false;
        };
        let [cx, cy, w, h] = self.trajectory.values_within(t);
        let (px, py) = (f64::from(x) + 0.5, f64::from(y) + 0.5);
        (px - cx).abs() <= 0.5 * w && (py - cy).abs() <= 0.5 * h
    }

    /// The slab holding `t` (which the policy accepts), its rectangles as pixel ranges.
    fn slab(&self, t: i64) -> Slab {
        let (start, end) = self.trajectory.span_micros();
        let index = (t - start).div_euclid(SLAB_MICROS);
        let (slab_start, slab_end) = (
            start + index * SLAB_MICROS,
            start + (index + 1) * SLAB_MICROS,
        );
        // The times of this slab the trajectory answers for, clamped into the span.
        let (from, to) = (
            slab_start.clamp(start, end),
            (slab_end - 1).clamp(start, end),
        );
        let bounds = self.trajectory.edge_bounds_within(from, to);
        let [l, r, top, bottom] = bounds.outer;
        let outer = [
            first_pixel(l - MARGIN_PX),
            last_pixel(r + MARGIN_PX),
            first_pixel(top - MARGIN_PX),
            last_pixel(bottom + MARGIN_PX),
        ];
        let [l, r, top, bottom] = bounds.inner;
        let inner = [
            first_pixel(l + MARGIN_PX),
            last_pixel(r - MARGIN_PX),
            first_pixel(top + MARGIN_PX),
            last_pixel(bottom - MARGIN_PX),
        ];
        Slab {
            start: slab_start,
            end: slab_end,
            outer,
            inner,
        }
    }
}

#[cfg(test)]
#[allow(clippy::needless_range_loop, clippy::float_cmp)] // matrix oracles index; exact values are the point
mod tests {
    use super::*;
    use crate::{Extrapolation, FitOptions, Keyframe, PiecewiseConstant, fit};

    fn keyframes() -> Vec<Keyframe> {
        (0..20)
            .map(|i| {
                let t = 1_000_000 + i * 66_667;
                let s = i as f64 / 15.0;
                Keyframe::new(
                    t,
                    [
                        60.0 + 40.0 * s + 10.0 * (4.0 * s).sin(),
                        40.0 + 15.0 * (3.0 * s).cos(),
                        16.0 + 4.0 * s,
                        9.0,
                    ],
                )
            })
            .collect()
    }

    fn events(n: usize) -> (Vec<u16>, Vec<u16>, Vec<i64>) {
        let mut state = 11u64;
        let mut next = move |m: u64| {
            state = state
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            (state >> 33) % m
        };
        let mut t: Vec<i64> = (0..n).map(|_| 900_000 + next(1_500_000) as i64).collect();
        // Mostly sorted, with a shuffled tail: order must not matter.
        t[..n * 3 / 4].sort_unstable();
        let x = (0..n).map(|_| next(140) as u16).collect();
        let y = (0..n).map(|_| next(80) as u16).collect();
        (x, y, t)
    }

    fn brute_force<T: Trajectory>(trajectory: &T, x: &[u16], y: &[u16], t: &[i64]) -> Vec<u8> {
        (0..x.len())
            .map(|i| match trajectory.values_at(t[i]) {
                Ok([cx, cy, w, h]) => u8::from(
                    (f64::from(x[i]) + 0.5 - cx).abs() <= 0.5 * w
                        && (f64::from(y[i]) + 0.5 - cy).abs() <= 0.5 * h,
                ),
                Err(_) => 0,
            })
            .collect()
    }

    fn check<T: Trajectory>(trajectory: &T) -> LabelCounts {
        let (x, y, t) = events(300_000);
        let mut labels = vec![9u8; x.len()];
        let counts = Labeller::new(trajectory).label(&x, &y, &t, &mut labels);
        let want = brute_force(trajectory, &x, &y, &t);
        let wrong = labels.iter().zip(&want).filter(|(a, b)| a != b).count();
        assert_eq!(
            wrong, 0,
            "{wrong} labels differ from evaluating every event"
        );
        assert_eq!(
            counts.target,
            want.iter().map(|&l| u64::from(l)).sum::<u64>()
        );
        assert_eq!(counts.events, x.len() as u64);
        assert!(
            counts.target > 1_000,
            "the test must hit the target: {counts:?}"
        );
        counts
    }

    #[test]
    fn spline_labels_equal_evaluating_every_event() {
        let spline = fit(&keyframes(), &FitOptions::default()).expect("well posed");
        let counts = check(&spline);
        assert!(counts.outside_span > 0);
        assert!(
            counts.evaluated < counts.events / 50,
            "the slabs decide most events: {counts:?}"
        );
        let clamped = check(&spline.with_extrapolation(Extrapolation::Clamp));
        assert_eq!(clamped.outside_span, 0);
    }

    #[test]
    fn baseline_labels_equal_evaluating_every_event() {
        let baseline = PiecewiseConstant::new(&keyframes()).expect("valid");
        check(&baseline);
        check(&baseline.with_extrapolation(Extrapolation::Clamp));
    }

    #[test]
    fn edge_bounds_hold_every_box_of_the_interval() {
        let spline = fit(&keyframes(), &FitOptions::default()).expect("well posed");
        for from in (1_000_000..2_200_000).step_by(37_000) {
            let to = from + 40_000;
            let bounds = spline.edge_bounds_within(from, to);
            for t in (from..=to).step_by(500) {
                let [cx, cy, w, h] = spline.values_within(t);
                let e = [cx - w / 2.0, cx + w / 2.0, cy - h / 2.0, cy + h / 2.0];
                let tol = 1e-9;
                assert!(e[0] >= bounds.outer[0] - tol && e[1] <= bounds.outer[1] + tol);
                assert!(e[2] >= bounds.outer[2] - tol && e[3] <= bounds.outer[3] + tol);
                assert!(e[0] <= bounds.inner[0] + tol && e[1] >= bounds.inner[1] - tol);
                assert!(e[2] <= bounds.inner[2] + tol && e[3] >= bounds.inner[3] - tol);
            }
        }
    }
}
