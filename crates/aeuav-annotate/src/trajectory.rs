//! Continuous box trajectories: the B-spline fit and the piecewise-constant baseline, evaluated
//! at any time of the sensor clock, with rigorous bounds of the box edges over a time interval
//! (what the event labeller needs to decide most events without evaluating anything).

use fsft_core::BoundingBox;

use crate::bspline::{CubicBasis, ORDER};
use crate::error::{AnnotateError, Result};
use crate::keyframes::Keyframe;

/// What to do with a time outside the annotated span (first to last keyframe).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Extrapolation {
    /// Refuse: [`Trajectory::values_at`] returns [`AnnotateError::OutsideSpan`], events outside
    /// the span are labelled 0 and counted as outside.
    #[default]
    Refuse,
    /// Hold the first or last keyframe's fitted box.
    Clamp,
}

/// Bounds of the box edges over a time interval, px: `[left, right, top, bottom]` with
/// `left = cx − w/2`, `right = cx + w/2`, `top = cy − h/2`, `bottom = cy + h/2`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EdgeBounds {
    /// Every box of the interval lies inside this rectangle.
    pub outer: [f64; 4],
    /// Every box of the interval contains this rectangle (empty when `left > right`).
    pub inner: [f64; 4],
}

impl EdgeBounds {
    fn of_edges(edges: [f64; 4]) -> Self {
        Self {
            outer: edges,
            inner: edges,
        }
    }

    fn merge(&mut self, other: &Self) {
        self.outer[0] = self.outer[0].min(other.outer[0]);
        self.outer[1] = self.outer[1].max(other.outer[1]);
        self.outer[2] = self.outer[2].min(other.outer[2]);
        self.outer[3] = self.outer[3].max(other.outer[3]);
        self.inner[0] = self.inner[0].max(other.inner[0]);
        self.inner[1] = self.inner[1].min(other.inner[1]);
        self.inner[2] = self.inner[2].max(other.inner[2]);
        self.inner[3] = self.inner[3].min(other.inner[3]);
    }
}

fn edges([cx, cy, w, h]: [f64; 4]) -> [f64; 4] {
    [cx - 0.5 * w, cx + 0.5 * w, cy - 0.5 * h, cy + 0.5 * h]
}

/// A box as a function of time.
pub trait Trajectory: Sync {
    /// First and last keyframe time, µs.
    fn span_micros(&self) -> (i64, i64);

    /// The policy outside the span.
    fn extrapolation(&self) -> Extrapolation;

    /// `[cx, cy, w, h]` at `t_micros`, which the caller has put inside the span.
    fn values_within(&self, t_micros: i64) -> [f64; 4];

    /// Edge bounds over `[from, to]`, both inside the span, `from ≤ to`.
    fn edge_bounds_within(&self, from_micros: i64, to_micros: i64) -> EdgeBounds;

    /// `t_micros` put inside the span, or `None` when it is outside and the policy refuses.
    fn clamp_time(&self, t_micros: i64) -> Option<i64> {
        let (start, end) = self.span_micros();
        if (start..=end).contains(&t_micros) {
            Some(t_micros)
        } else {
            match self.extrapolation() {
                Extrapolation::Refuse => None,
                Extrapolation::Clamp => Some(t_micros.clamp(start, end)),
            }
        }
    }

    /// `[cx, cy, w, h]` at any time, under the extrapolation policy.
    fn values_at(&self, t_micros: i64) -> Result<[f64; 4]> {
        let (start_micros, end_micros) = self.span_micros();
        self.clamp_time(t_micros)
            .map(|t| self.values_within(t))
            .ok_or(AnnotateError::OutsideSpan {
                t_micros,
                start_micros,
                end_micros,
            })
    }

    /// The box at any time, under the extrapolation policy.
    fn box_at(&self, t_micros: i64) -> Result<BoundingBox> {
        self.values_at(t_micros).map(crate::keyframes::bounding_box)
    }
}

/// The fitted cubic B-spline trajectory: one spline per box value over a shared basis, with time
/// in seconds from the first keyframe (the unit in which λ is given).
#[derive(Clone, Debug, PartialEq)]
pub struct SplineTrajectory {
    pub(crate) origin_micros: i64,
    pub(crate) end_micros: i64,
    pub(crate) basis: CubicBasis,
    /// `coefficients[j] = [cx, cy, w, h]` of control point `j`.
    pub(crate) coefficients: Vec<[f64; 4]>,
    pub(crate) extrapolation: Extrapolation,
}

/// Value, velocity and acceleration of each box value at one time.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Derivatives {
    /// `[cx, cy, w, h]`, px.
    pub value: [f64; 4],
    /// Their rates, px/s.
    pub velocity: [f64; 4],
    /// Their second derivatives, px/s².
    pub acceleration: [f64; 4],
}

impl SplineTrajectory {
    /// This trajectory with another extrapolation policy.
    #[must_use]
    pub fn with_extrapolation(mut self, extrapolation: Extrapolation) -> Self {
        self.extrapolation = extrapolation;
        self
    }

    /// The basis (breakpoints in seconds from the first keyframe).
    #[must_use]
    pub fn basis(&self) -> &CubicBasis {
        &self.basis
    }

    /// Control points, `[cx, cy, w, h]` each.
    #[must_use]
    pub fn control_points(&self) -> &[[f64; 4]] {
        &self.coefficients
    }

    /// Seconds from the first keyframe.
    #[must_use]
    pub fn seconds(&self, t_micros: i64) -> f64 {
        (t_micros - self.origin_micros) as f64 * 1e-6
    }

    /// Value and two derivatives of every box value, under the extrapolation policy (clamped
    /// times have zero velocity and acceleration: the box is held).
    pub fn derivatives_at(&self, t_micros: i64) -> Result<Derivatives> {
        let (start_micros, end_micros) = self.span_micros();
        let within = self
            .clamp_time(t_micros)
            .ok_or(AnnotateError::OutsideSpan {
                t_micros,
                start_micros,
                end_micros,
            })?;
        let local = self.basis.at(self.seconds(within));
        let mut d = [[0.0; 4]; 3];
        for (order, row) in d.iter_mut().enumerate() {
            *row = self.combine(&local, order);
        }
        if within != t_micros {
            d[1] = [0.0; 4];
            d[2] = [0.0; 4];
        }
        Ok(Derivatives {
            value: d[0],
            velocity: d[1],
            acceleration: d[2],
        })
    }

    fn combine(&self, local: &crate::bspline::LocalBasis, derivative: usize) -> [f64; 4] {
        let mut out = [0.0; 4];
        for (b, c) in local.values[derivative]
            .iter()
            .zip(&self.coefficients[local.first..local.first + ORDER])
        {
            for (o, c) in out.iter_mut().zip(c) {
                *o += b * c;
            }
        }
        out
    }

    /// Edge bounds over `[a, b]` seconds inside one polynomial piece: each edge is a cubic
    /// there, and a cubic on `[a, b]` lies in the hull of its Bernstein coefficients
    /// `f(a), f(a) + (b−a)/3·f'(a), f(b) − (b−a)/3·f'(b), f(b)`.
    fn piece_bounds(&self, piece: usize, a: f64, b: f64) -> EdgeBounds {
        let (la, lb) = (self.basis.local(a, piece), self.basis.local(b, piece));
        let (va, da) = (
            edges(self.combine(&la, 0)),
            edge_rates(self.combine(&la, 1)),
        );
        let (vb, db) = (
            edges(self.combine(&lb, 0)),
            edge_rates(self.combine(&lb, 1)),
        );
        let third = (b - a) / 3.0;
        let mut bounds = EdgeBounds::of_edges(va);
        for e in 0..4 {
            let hull = [va[e], va[e] + third * da[e], vb[e] - third * db[e], vb[e]];
            let (lo, hi) = hull
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| {
                    (lo.min(v), hi.max(v))
                });
            // Left and top edges: outer takes the lowest, inner the highest; right and bottom
            // the other way round.
            let lower_edge = e % 2 == 0;
            bounds.outer[e] = if lower_edge { lo } else { hi };
            bounds.inner[e] = if lower_edge { hi } else { lo };
        }
        bounds
    }
}

fn edge_rates([vcx, vcy, vw, vh]: [f64; 4]) -> [f64; 4] {
    [
        vcx - 0.5 * vw,
        vcx + 0.5 * vw,
        vcy - 0.5 * vh,
        vcy + 0.5 * vh,
    ]
}

impl Trajectory for SplineTrajectory {
    fn span_micros(&self) -> (i64, i64) {
        (self.origin_micros, self.end_micros)
    }

    fn extrapolation(&self) -> Extrapolation {
        self.extrapolation
    }

    fn values_within(&self, t_micros: i64) -> [f64; 4] {
        self.combine(&self.basis.at(self.seconds(t_micros)), 0)
    }

    fn edge_bounds_within(&self, from_micros: i64, to_micros: i64) -> EdgeBounds {
        let (a, b) = (self.seconds(from_micros), self.seconds(to_micros));
        let breakpoints = self.basis.breakpoints();
        let (first, last) = (self.basis.piece(a), self.basis.piece(b));
        let mut bounds: Option<EdgeBounds> = None;
        for piece in first..=last {
            let lo = a.max(breakpoints[piece]);
            let hi = b.min(breakpoints[piece + 1]).max(lo);
            let part = self.piece_bounds(piece, lo, hi);
            match &mut bounds {
                Some(bounds) => bounds.merge(&part),
                None => bounds = Some(part),
            }
        }
        bounds.unwrap_or_else(|| EdgeBounds::of_edges(edges(self.values_within(from_micros))))
    }
}

/// The "linear temporal extension" baseline of EV-UAV (the paper's `B_linear`): the box of
/// keyframe `i` holds on `[t_i, t_{i+1})`, and the last keyframe's box at `t_N`.
#[derive(Clone, Debug, PartialEq)]
pub struct PiecewiseConstant {
    keyframes: Vec<Keyframe>,
    extrapolation: Extrapolation,
}

impl PiecewiseConstant {
    /// The baseline over `keyframes` (at least one, validated like a fit's input).
    pub fn new(keyframes: &[Keyframe]) -> Result<Self> {
        crate::keyframes::validate(keyframes, 1)?;
        Ok(Self {
            keyframes: keyframes.to_vec(),
            extrapolation: Extrapolation::Refuse,
        })
    }

    /// This baseline with another extrapolation policy.
    #[must_use]
    pub fn with_extrapolation(mut self, extrapolation: Extrapolation) -> Self {
        self.extrapolation = extrapolation;
        self
    }

    fn index(&self, t_micros: i64) -> usize {
        self.keyframes
            .partition_point(|k| k.timestamp_micros <= t_micros)
            .saturating_sub(1)
    }
}

impl Trajectory for PiecewiseConstant {
    fn span_micros(&self) -> (i64, i64) {
        let (first, last) = (self.keyframes[0], self.keyframes[self.keyframes.len() - 1]);
        (first.timestamp_micros, last.timestamp_micros)
    }

    fn extrapolation(&self) -> Extrapolation {
        self.extrapolation
    }

    fn values_within(&self, t_micros: i64) -> [f64; 4] {
        self.keyframes[self.index(t_micros)].values()
    }

    fn edge_bounds_within(&self, from_micros: i64, to_micros: i64) -> EdgeBounds {
        let (first, last) = (self.index(from_micros), self.index(to_micros));
        let mut bounds = EdgeBounds::of_edges(edges(self.keyframes[first].values()));
        for k in &self.keyframes[first + 1..=last] {
            bounds.merge(&EdgeBounds::of_edges(edges(k.values())));
        }
        bounds
    }
}
