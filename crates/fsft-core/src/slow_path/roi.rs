//! The predictive region of interest (the paper's "Predictive Region of Interest"): recent
//! positions are fitted by a straight line in time (least squares, per axis) and extrapolated to
//! the activation's time; the ROI is a square around that point whose side is the box's larger
//! side times `roi_scale`, grown by the distance the target moves over the accumulation, and
//! clamped to the configured range and to the sensor.

use crate::config::MAX_EXTRAPOLATION_POSITIONS;
use crate::geometry::SensorGeometry;
use crate::region::PixelRegion;

/// A ring of the last `(t, x, y)` estimates.
#[derive(Clone, Debug)]
pub struct PositionHistory {
    samples: [(i64, f32, f32); MAX_EXTRAPOLATION_POSITIONS],
    capacity: usize,
    head: usize,
    len: usize,
}

impl PositionHistory {
    /// A history of the last `capacity` positions (clamped to `2..=64`).
    #[must_use]
    pub fn new(capacity: usize) -> Self {
        Self {
            samples: [(0, 0.0, 0.0); MAX_EXTRAPOLATION_POSITIONS],
            capacity: capacity.clamp(2, MAX_EXTRAPOLATION_POSITIONS),
            head: 0,
            len: 0,
        }
    }

    /// Forgets every position.
    pub fn clear(&mut self) {
        self.head = 0;
        self.len = 0;
    }

    /// Records the position `(x, y)` at `t_micros`.
    pub fn push(&mut self, t_micros: i64, x: f32, y: f32) {
        self.samples[self.head] = (t_micros, x, y);
        self.head = (self.head + 1) % self.capacity;
        self.len = (self.len + 1).min(self.capacity);
    }

    /// The least-squares line through the positions, evaluated at `t_micros`, and its velocity
    /// (px/s). With one position, that position and zero velocity; with none, `None`. Positions
    /// that share one time give their mean.
    #[must_use]
    pub fn extrapolate(&self, t_micros: i64) -> Option<((f32, f32), (f32, f32))> {
        if self.len == 0 {
            return None;
        }
        let newest = self.samples[(self.head + self.capacity - 1) % self.capacity].0;
        let n = self.len as f64;
        let (mut st, mut sx, mut sy, mut stt, mut stx, mut sty) = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
        for &(t, x, y) in self.iter() {
            // Seconds before the newest position, so the sums stay well conditioned.
            let t = (t - newest) as f64 * 1e-6;
            let (x, y) = (f64::from(x), f64::from(y));
            st += t;
            sx += x;
            sy += y;
            stt += t * t;
            stx += t * x;
            sty += t * y;
        }
        let at = (t_micros - newest) as f64 * 1e-6;
        let var = stt - st * st / n;
        let (vx, vy) = if var > 1e-12 {
            ((stx - st * sx / n) / var, (sty - st * sy / n) / var)
        } else {
            (0.0, 0.0)
        };
        let (mx, my, mt) = (sx / n, sy / n, st / n);
        Some((
            ((mx + vx * (at - mt)) as f32, (my + vy * (at - mt)) as f32),
            (vx as f32, vy as f32),
        ))
    }

    fn iter(&self) -> impl Iterator<Item = &(i64, f32, f32)> {
        self.samples[..self.capacity]
            .iter()
            .cycle()
            .skip((self.head + self.capacity - self.len) % self.capacity)
            .take(self.len)
    }
}

/// The square ROI of side `side` px around `center`, clipped to the sensor.
#[must_use]
pub fn square_roi(center: (f32, f32), side: usize, sensor: SensorGeometry) -> PixelRegion {
    PixelRegion::around(center.0, center.1, side as f32 / 2.0, sensor)
}

/// The ROI side for a box of larger side `box_side_px` moving at `speed_px_per_s` over an
/// accumulation of `accumulation_secs`: `roi_scale · box_side + 2 · speed · accumulation`,
/// clamped to `range`.
#[must_use]
pub fn roi_side(
    box_side_px: f32,
    speed_px_per_s: f32,
    accumulation_secs: f32,
    roi_scale: f32,
    range: (usize, usize),
) -> usize {
    let side = roi_scale * box_side_px + 2.0 * speed_px_per_s.abs() * accumulation_secs;
    (side.ceil().max(0.0) as usize).clamp(range.0, range.1)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_straight_track_is_extrapolated_exactly() {
        let mut history = PositionHistory::new(8);
        assert!(history.extrapolate(0).is_none());
        for k in 0..20i64 {
            // 200 px/s along x, -100 px/s along y, 8 ms apart.
            let t = k * 8000;
            history.push(
                t,
                100.0 + 0.2 * (t as f32) * 1e-3,
                50.0 - 0.1 * (t as f32) * 1e-3,
            );
        }
        let ((x, y), (vx, vy)) = history.extrapolate(19 * 8000 + 10_000).unwrap();
        let t_ms = (19.0 * 8.0) + 10.0;
        assert!((x - (100.0 + 0.2 * t_ms)).abs() < 1e-3, "{x}");
        assert!((y - (50.0 - 0.1 * t_ms)).abs() < 1e-3, "{y}");
        assert!(
            (vx - 200.0).abs() < 0.05 && (vy + 100.0).abs() < 0.05,
            "{vx} {vy}"
        );
    }

    #[test]
    fn one_position_or_one_time_gives_no_velocity() {
        let mut history = PositionHistory::new(4);
        history.push(5, 10.0, 20.0);
        assert_eq!(
            history.extrapolate(1_000_000),
            Some(((10.0, 20.0), (0.0, 0.0)))
        );
        history.push(5, 12.0, 22.0);
        assert_eq!(history.extrapolate(9), Some(((11.0, 21.0), (0.0, 0.0))));
    }

    #[test]
    fn the_side_grows_with_speed_and_is_clamped() {
        assert_eq!(roi_side(20.0, 0.0, 0.02, 3.0, (48, 256)), 60);
        assert_eq!(roi_side(20.0, 500.0, 0.02, 3.0, (48, 256)), 80);
        assert_eq!(roi_side(5.0, 0.0, 0.02, 3.0, (48, 256)), 48);
        assert_eq!(roi_side(500.0, 0.0, 0.02, 3.0, (48, 256)), 256);
    }
}
