//! Kalman filters of the target's image motion (the paper's Eq. `kalman_predict`) with the
//! adaptive search radius of Eq. `adaptive_radius`: `r = r0 + α·tr(P_xy)`.
//!
//! [`Kalman<N>`] holds `N / 2` derivative orders per axis, interleaved by order:
//! - [`ConstantVelocityKalman`] (`N = 4`, the paper's): `[x, y, vx, vy]`, driven by white
//!   acceleration noise;
//! - [`ConstantAccelerationKalman`] (`N = 6`, this project's second motion model, for evasive
//!   manoeuvres): `[x, y, vx, vy, ax, ay]`, driven by white jerk noise.
//!
//! Units: px, px/s, px/s². The process noise is the discrete piecewise-constant model of the
//! highest order: per axis `Q = σ² g gᵀ` with `g_k = dt^(m−k)/(m−k)!` for order `k` of `m`
//! (for constant velocity this is the usual `dt⁴/4, dt³/2, dt²` block), so the prediction widens
//! with the packet's real `dt`. The measurement is a position; the update uses the Joseph form,
//! which keeps `P` symmetric positive definite in `f32` (checked by property tests). Matrices
//! are `nalgebra` static, on the stack: nothing here allocates. [`MotionFilter`] chooses one of
//! the two at run time.

use nalgebra::{Matrix2, SMatrix, SVector, Vector2};

/// A linear Kalman filter over `N / 2` derivative orders of an image position.
#[derive(Clone, Debug, PartialEq)]
pub struct Kalman<const N: usize> {
    state: SVector<f32, N>,
    covariance: SMatrix<f32, N, N>,
    /// Standard deviation of the white noise on the highest order (px/s² or px/s³).
    noise_std: f32,
    measurement_std_px: f32,
}

/// Constant velocity, `[x, y, vx, vy]`.
pub type ConstantVelocityKalman = Kalman<4>;
/// Constant acceleration, `[x, y, vx, vy, ax, ay]`.
pub type ConstantAccelerationKalman = Kalman<6>;

impl ConstantVelocityKalman {
    /// A filter at `position_px` with zero velocity; the initial standard deviations are
    /// `position_std_px` and `velocity_std_px_per_s`; `acceleration_std_px_per_s2` drives it.
    #[cfg(test)]
    #[must_use]
    pub fn new(
        position_px: (f32, f32),
        position_std_px: f32,
        velocity_std_px_per_s: f32,
        acceleration_std_px_per_s2: f32,
        measurement_std_px: f32,
    ) -> Self {
        Self::with_stds(
            position_px,
            &[position_std_px, velocity_std_px_per_s],
            acceleration_std_px_per_s2,
            measurement_std_px,
        )
    }
}

impl<const N: usize> Kalman<N> {
    /// Derivative orders per axis.
    const ORDERS: usize = N / 2;

    /// A filter at `position_px`, every higher order zero, with initial standard deviations
    /// `stds[k]` for order `k` (missing ones repeat the last), driven by `noise_std` on the
    /// highest order.
    ///
    /// # Panics
    /// When `N` is odd or below 4, or `stds` is empty (programming errors).
    #[must_use]
    pub fn with_stds(
        position_px: (f32, f32),
        stds: &[f32],
        noise_std: f32,
        measurement_std_px: f32,
    ) -> Self {
        assert!(
            N >= 4 && N.is_multiple_of(2),
            "Kalman<{N}>: two axes of at least two orders"
        );
        let mut filter = Self {
            state: SVector::zeros(),
            covariance: SMatrix::zeros(),
            noise_std,
            measurement_std_px,
        };
        filter.reset(position_px, (0.0, 0.0), stds);
        filter
    }

    /// Restarts at `position_px` with `velocity_px_per_s` (higher orders zero) and the initial
    /// standard deviations `stds` (as in [`Kalman::with_stds`]).
    ///
    /// # Panics
    /// When `stds` is empty.
    pub fn reset(&mut self, position_px: (f32, f32), velocity_px_per_s: (f32, f32), stds: &[f32]) {
        assert!(!stds.is_empty(), "Kalman::reset: no standard deviation");
        self.state = SVector::zeros();
        self.state[0] = position_px.0;
        self.state[1] = position_px.1;
        self.state[2] = velocity_px_per_s.0;
        self.state[3] = velocity_px_per_s.1;
        self.covariance = SMatrix::zeros();
        for k in 0..Self::ORDERS {
            let s = stds[k.min(stds.len() - 1)];
            self.covariance[(2 * k, 2 * k)] = s * s;
            self.covariance[(2 * k + 1, 2 * k + 1)] = s * s;
        }
    }

    /// Moves the position to `position_px` with standard deviation `position_std_px`, keeping
    /// the higher orders and their variances (a detection resets where the target is, not how
    /// it moves).
    pub fn reset_position(&mut self, position_px: (f32, f32), position_std_px: f32) {
        self.state[0] = position_px.0;
        self.state[1] = position_px.1;
        let p = position_std_px * position_std_px;
        for i in 0..2 {
            for j in 0..N {
                self.covariance[(i, j)] = 0.0;
                self.covariance[(j, i)] = 0.0;
            }
            self.covariance[(i, i)] = p;
        }
    }

    /// Multiplies every order above the position by `factor` (`v ← f·v`, `P_vv ← f²·P_vv`,
    /// `P_xv ← f·P_xv`): how a coasting filter forgets a motion it no longer observes.
    pub fn damp_velocity(&mut self, factor: f32) {
        for i in 2..N {
            self.state[i] *= factor;
            for j in 0..N {
                self.covariance[(i, j)] *= factor;
                self.covariance[(j, i)] *= factor;
            }
        }
    }

    /// Moves the position by a known displacement, px (a control input: the background's motion
    /// over the packet), leaving the covariance.
    pub fn shift_position(&mut self, (dx, dy): (f32, f32)) {
        self.state[0] += dx;
        self.state[1] += dy;
    }

    /// Adds a known change to the velocity, px/s, leaving the covariance.
    pub fn shift_velocity(&mut self, (dvx, dvy): (f32, f32)) {
        self.state[2] += dvx;
        self.state[3] += dvy;
    }

    /// Clamps the position into `[x0, x1] × [y0, y1]`, leaving the covariance.
    pub fn clamp_position(&mut self, (x0, x1): (f32, f32), (y0, y1): (f32, f32)) {
        self.state[0] = self.state[0].clamp(x0, x1);
        self.state[1] = self.state[1].clamp(y0, y1);
    }

    /// State transition `F` for `dt`: order `k` gains `dt^j / j!` of order `k + j`.
    fn transition(dt: f32) -> SMatrix<f32, N, N> {
        let mut f = SMatrix::identity();
        for k in 0..Self::ORDERS {
            let mut coefficient = 1.0;
            for j in 1..Self::ORDERS - k {
                coefficient *= dt / j as f32;
                for axis in 0..2 {
                    f[(2 * k + axis, 2 * (k + j) + axis)] = coefficient;
                }
            }
        }
        f
    }

    /// Process noise `Q` for `dt` (see the module docs).
    fn process_noise(&self, dt: f32, noise_scale: f32) -> SMatrix<f32, N, N> {
        let m = Self::ORDERS;
        let mut g = [0.0f32; 8];
        for (k, gk) in g.iter_mut().enumerate().take(m) {
            let power = m - k;
            let factorial: f32 = (1..=power).map(|i| i as f32).product();
            *gk = dt.powi(power as i32) / factorial;
        }
        let std = self.noise_std * noise_scale;
        let q = std * std;
        let mut out = SMatrix::zeros();
        for a in 0..m {
            for b in 0..m {
                for axis in 0..2 {
                    out[(2 * a + axis, 2 * b + axis)] = q * g[a] * g[b];
                }
            }
        }
        out
    }

    /// Predicts `dt_secs` ahead (negative or non-finite `dt` is treated as zero).
    #[cfg(test)]
    pub fn predict(&mut self, dt_secs: f32) {
        self.predict_scaled(dt_secs, 1.0);
    }

    /// Predicts `dt_secs` ahead (negative or non-finite `dt` is treated as zero) with the
    /// process noise's standard deviation multiplied by `noise_scale` for this step (a target
    /// that moves faster may turn harder).
    pub fn predict_scaled(&mut self, dt_secs: f32, noise_scale: f32) {
        let dt = if dt_secs.is_finite() {
            dt_secs.max(0.0)
        } else {
            0.0
        };
        let f = Self::transition(dt);
        self.state = f * self.state;
        self.covariance = f * self.covariance * f.transpose() + self.process_noise(dt, noise_scale);
        self.symmetrize();
    }

    /// Corrects with a measured position.
    pub fn update(&mut self, measured_px: (f32, f32)) {
        let mut h = SMatrix::<f32, 2, N>::zeros();
        h[(0, 0)] = 1.0;
        h[(1, 1)] = 1.0;
        let r = Matrix2::from_diagonal_element(self.measurement_std_px * self.measurement_std_px);
        let innovation = Vector2::new(measured_px.0, measured_px.1) - h * self.state;
        let s = h * self.covariance * h.transpose() + r;
        let Some(s_inv) = s.try_inverse() else { return };
        let gain = self.covariance * h.transpose() * s_inv;
        self.state += gain * innovation;
        let i_kh = SMatrix::<f32, N, N>::identity() - gain * h;
        self.covariance = i_kh * self.covariance * i_kh.transpose() + gain * r * gain.transpose();
        self.symmetrize();
    }

    /// The distance of `measured_px` from the predicted position in standard deviations of the
    /// innovation, `√(νᵀ S⁻¹ ν)` with `S = H P Hᵀ + R` (the Mahalanobis distance an update would
    /// see); `None` when `S` is singular.
    #[must_use]
    pub fn innovation_sigmas(&self, measured_px: (f32, f32)) -> Option<f32> {
        let r = self.measurement_std_px * self.measurement_std_px;
        let s = Matrix2::new(
            self.covariance[(0, 0)] + r,
            self.covariance[(0, 1)],
            self.covariance[(1, 0)],
            self.covariance[(1, 1)] + r,
        );
        let s_inv = s.try_inverse()?;
        let nu = Vector2::new(measured_px.0 - self.state[0], measured_px.1 - self.state[1]);
        Some((nu.transpose() * s_inv * nu)[(0, 0)].max(0.0).sqrt())
    }

    fn symmetrize(&mut self) {
        self.covariance = (self.covariance + self.covariance.transpose()) * 0.5;
    }

    /// Position, px.
    #[must_use]
    pub fn position_px(&self) -> (f32, f32) {
        (self.state[0], self.state[1])
    }

    /// Velocity, px/s.
    #[must_use]
    pub fn velocity_px_per_sec(&self) -> (f32, f32) {
        (self.state[2], self.state[3])
    }

    /// The covariance.
    #[cfg(test)]
    #[must_use]
    pub fn covariance(&self) -> &SMatrix<f32, N, N> {
        &self.covariance
    }

    /// `tr(P_xy)`, px².
    #[must_use]
    pub fn position_variance_trace_px2(&self) -> f32 {
        self.covariance[(0, 0)] + self.covariance[(1, 1)]
    }

    /// The adaptive search radius `r0 + α·tr(P_xy)`, px, capped at `max_px`.
    #[must_use]
    pub fn search_radius_px(&self, r0_px: f32, alpha_per_px: f32, max_px: f32) -> f32 {
        (r0_px + alpha_per_px * self.position_variance_trace_px2()).min(max_px)
    }
}

/// One of the two motion models, chosen by the configuration.
#[derive(Clone, Debug, PartialEq)]
pub enum MotionFilter {
    /// Constant velocity.
    Velocity(ConstantVelocityKalman),
    /// Constant acceleration.
    Acceleration(ConstantAccelerationKalman),
}

/// Forwards a method to whichever filter is inside.
macro_rules! both {
    ($self:expr, $f:ident => $body:expr) => {
        match $self {
            MotionFilter::Velocity($f) => $body,
            MotionFilter::Acceleration($f) => $body,
        }
    };
}

impl MotionFilter {
    /// Restarts at `position_px`, at rest, with the initial standard deviations `stds`.
    pub fn reset(&mut self, position_px: (f32, f32), stds: &[f32]) {
        both!(self, k => k.reset(position_px, (0.0, 0.0), stds));
    }

    /// Restarts at `position_px` moving at `velocity_px_per_s`, with the initial standard
    /// deviations `stds`.
    pub fn reset_moving(
        &mut self,
        position_px: (f32, f32),
        velocity_px_per_s: (f32, f32),
        stds: &[f32],
    ) {
        both!(self, k => k.reset(position_px, velocity_px_per_s, stds));
    }

    /// See [`Kalman::innovation_sigmas`].
    #[must_use]
    pub fn innovation_sigmas(&self, measured_px: (f32, f32)) -> Option<f32> {
        both!(self, k => k.innovation_sigmas(measured_px))
    }

    /// See [`Kalman::reset_position`].
    pub fn reset_position(&mut self, position_px: (f32, f32), position_std_px: f32) {
        both!(self, k => k.reset_position(position_px, position_std_px));
    }

    /// See [`Kalman::damp_velocity`].
    pub fn damp_velocity(&mut self, factor: f32) {
        both!(self, k => k.damp_velocity(factor));
    }

    /// See [`Kalman::shift_position`].
    pub fn shift_position(&mut self, delta_px: (f32, f32)) {
        both!(self, k => k.shift_position(delta_px));
    }

    /// See [`Kalman::shift_velocity`].
    pub fn shift_velocity(&mut self, delta_px_per_sec: (f32, f32)) {
        both!(self, k => k.shift_velocity(delta_px_per_sec));
    }

    /// See [`Kalman::clamp_position`].
    pub fn clamp_position(&mut self, x: (f32, f32), y: (f32, f32)) {
        both!(self, k => k.clamp_position(x, y));
    }

    /// See [`Kalman::predict_scaled`].
    pub fn predict_scaled(&mut self, dt_secs: f32, noise_scale: f32) {
        both!(self, k => k.predict_scaled(dt_secs, noise_scale));
    }

    /// See [`Kalman::update`].
    pub fn update(&mut self, measured_px: (f32, f32)) {
        both!(self, k => k.update(measured_px));
    }

    /// Position, px.
    #[must_use]
    pub fn position_px(&self) -> (f32, f32) {
        both!(self, k => k.position_px())
    }

    /// Velocity, px/s.
    #[must_use]
    pub fn velocity_px_per_sec(&self) -> (f32, f32) {
        both!(self, k => k.velocity_px_per_sec())
    }

    /// See [`Kalman::search_radius_px`].
    #[must_use]
    pub fn search_radius_px(&self, r0_px: f32, alpha_per_px: f32, max_px: f32) -> f32 {
        both!(self, k => k.search_radius_px(r0_px, alpha_per_px, max_px))
    }

    /// `tr(P_xy)`, px².
    #[must_use]
    pub fn position_variance_trace_px2(&self) -> f32 {
        both!(self, k => k.position_variance_trace_px2())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn constant_velocity_is_followed() {
        let mut kf = ConstantVelocityKalman::new((100.0, 50.0), 2.0, 200.0, 100.0, 1.0);
        for k in 1..=100 {
            kf.predict(0.01);
            let t = k as f32 * 0.01;
            kf.update((100.0 + 300.0 * t, 50.0 - 100.0 * t));
        }
        let (vx, vy) = kf.velocity_px_per_sec();
        assert!(
            (vx - 300.0).abs() < 5.0 && (vy + 100.0).abs() < 5.0,
            "({vx}, {vy})"
        );
    }

    #[test]
    fn the_noise_matches_the_textbook_blocks() {
        // Constant velocity: σ²·[dt⁴/4, dt³/2; dt³/2, dt²] per axis.
        let kf = ConstantVelocityKalman::new((0.0, 0.0), 1.0, 1.0, 2.0, 1.0);
        let q = kf.process_noise(0.1, 1.0);
        let close = |a: f32, b: f32| (a - b).abs() < 1e-7;
        assert!(close(q[(0, 0)], 4.0 * 1e-4 / 4.0) && close(q[(0, 2)], 4.0 * 1e-3 / 2.0));
        assert!(close(q[(2, 2)], 4.0 * 1e-2) && close(q[(1, 3)], q[(0, 2)]));
        assert!(close(q[(0, 1)], 0.0));
        // Constant acceleration: F has dt and dt²/2.
        let f = ConstantAccelerationKalman::transition(0.1);
        assert!(close(f[(0, 2)], 0.1) && close(f[(0, 4)], 0.005) && close(f[(2, 4)], 0.1));
        assert!(close(f[(1, 5)], 0.005) && close(f[(0, 5)], 0.0));
    }

    #[test]
    fn constant_acceleration_follows_a_parabola_that_velocity_lags() {
        let accel = 2000.0; // px/s², an evasive turn
        let mut ca =
            ConstantAccelerationKalman::with_stds((0.0, 0.0), &[2.0, 150.0, 500.0], 2e4, 1.0);
        let mut cv = ConstantVelocityKalman::new((0.0, 0.0), 2.0, 150.0, 1500.0, 1.0);
        let (mut accelerating_error, mut steady_error) = (0.0f32, 0.0f32);
        for k in 1..=120 {
            let t = k as f32 / 120.0;
            let x = 0.5 * accel * t * t;
            ca.predict(1.0 / 120.0);
            cv.predict(1.0 / 120.0);
            if k > 60 {
                accelerating_error += (ca.position_px().0 - x).abs();
                steady_error += (cv.position_px().0 - x).abs();
            }
            ca.update((x, 0.0));
            cv.update((x, 0.0));
        }
        assert!(
            accelerating_error < 0.5 * steady_error,
            "prediction error CA {accelerating_error}, CV {steady_error}"
        );
    }

    #[test]
    fn the_radius_grows_while_coasting() {
        let mut kf = ConstantVelocityKalman::new((0.0, 0.0), 1.0, 100.0, 200.0, 1.0);
        let r0 = kf.search_radius_px(4.0, 0.1, 1e9);
        kf.predict(0.05);
        kf.predict(0.05);
        assert!(kf.search_radius_px(4.0, 0.1, 1e9) > r0);
        assert!((kf.search_radius_px(4.0, 0.1, 10.0) - 10.0).abs() < f32::EPSILON);
    }

    #[test]
    fn the_innovation_is_measured_in_its_own_standard_deviations() {
        // Position std 3 px and measurement std 4 px: S = 25 px² per axis, σ = 5 px.
        let kf = ConstantVelocityKalman::new((10.0, 20.0), 3.0, 100.0, 200.0, 4.0);
        let at = |dx: f32, dy: f32| kf.innovation_sigmas((10.0 + dx, 20.0 + dy)).unwrap();
        assert!(at(0.0, 0.0).abs() < 1e-6);
        assert!((at(15.0, 0.0) - 3.0).abs() < 1e-4, "{}", at(15.0, 0.0));
        assert!((at(-3.0, 4.0) - 1.0).abs() < 1e-4);
        // Coasting widens it: the same offset is fewer standard deviations away.
        let mut coasting = kf.clone();
        coasting.predict(0.1);
        assert!(coasting.innovation_sigmas((25.0, 20.0)).unwrap() < at(15.0, 0.0));
    }

    fn stays_spd<const N: usize>(
        mut kf: Kalman<N>,
        steps: Vec<(f32, f32, f32, bool, bool)>,
    ) -> Result<(), TestCaseError> {
        for (dt, x, y, measure, reset) in steps {
            kf.predict(dt);
            if measure {
                kf.update((x, y));
            }
            if reset {
                kf.reset_position((x, y), 2.0);
                kf.damp_velocity(0.8);
            }
            let p = kf.covariance();
            prop_assert!((p - p.transpose()).abs().max() <= 1e-3 * p.abs().max().max(1.0));
            let eig =
                nalgebra::DMatrix::from_column_slice(N, N, p.as_slice()).symmetric_eigenvalues();
            prop_assert!(eig.iter().all(|&e| e > 0.0), "eigenvalues {eig:?}");
        }
        Ok(())
    }

    proptest! {
        #[test]
        fn covariance_stays_symmetric_positive_definite(
            steps in proptest::collection::vec((0.0f32..0.05, -500.0f32..500.0, -500.0f32..500.0, any::<bool>(), proptest::bool::weighted(0.05)), 1..200)
        ) {
            stays_spd(ConstantVelocityKalman::new((10.0, 10.0), 2.0, 150.0, 300.0, 1.5), steps.clone())?;
            stays_spd(ConstantAccelerationKalman::with_stds((10.0, 10.0), &[2.0, 150.0, 500.0], 2e4, 1.5), steps)?;
        }
    }
}
