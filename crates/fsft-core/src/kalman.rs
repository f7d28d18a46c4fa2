//! Constant-velocity Kalman filter (the paper's Eq. `kalman_predict`) with the adaptive search
//! radius of Eq. `adaptive_radius`: `r = r0 + α·tr(P_xy)`.
//!
//! State `[x, y, vx, vy]` in sensor pixels and px/s; the measurement is a position. Process
//! noise is the discrete white-noise-acceleration model (σ_a² times the usual `dt⁴/4, dt³/2,
//! dt²` blocks), so the prediction widens with the packet's real `dt`. The update uses the
//! Joseph form, which keeps `P` symmetric positive definite in `f32` (checked by a property
//! test). Matrices are `nalgebra` static, on the stack: nothing here allocates.

use nalgebra::{Matrix2, Matrix2x4, Matrix4, Vector2, Vector4};

/// The filter.
#[derive(Clone, Debug, PartialEq)]
pub struct ConstantVelocityKalman {
    state: Vector4<f32>,
    covariance: Matrix4<f32>,
    acceleration_std_px_per_s2: f32,
    measurement_std_px: f32,
}

impl ConstantVelocityKalman {
    /// A filter at `position_px` with zero velocity; the initial standard deviations are
    /// `position_std_px` and `velocity_std_px_per_s`.
    #[must_use]
    pub fn new(
        position_px: (f32, f32),
        position_std_px: f32,
        velocity_std_px_per_s: f32,
        acceleration_std_px_per_s2: f32,
        measurement_std_px: f32,
    ) -> Self {
        let (p, v) = (
            position_std_px * position_std_px,
            velocity_std_px_per_s * velocity_std_px_per_s,
        );
        Self {
            state: Vector4::new(position_px.0, position_px.1, 0.0, 0.0),
            covariance: Matrix4::from_diagonal(&Vector4::new(p, p, v, v)),
            acceleration_std_px_per_s2,
            measurement_std_px,
        }
    }

    /// Restarts at `position_px` with `velocity_px_per_s`, keeping the noise settings and
    /// resetting the covariance to the initial standard deviations given.
    pub fn reset(
        &mut self,
        position_px: (f32, f32),
        velocity_px_per_s: (f32, f32),
        position_std_px: f32,
        velocity_std_px_per_s: f32,
    ) {
        let (p, v) = (
            position_std_px * position_std_px,
            velocity_std_px_per_s * velocity_std_px_per_s,
        );
        self.state = Vector4::new(
            position_px.0,
            position_px.1,
            velocity_px_per_s.0,
            velocity_px_per_s.1,
        );
        self.covariance = Matrix4::from_diagonal(&Vector4::new(p, p, v, v));
    }

    /// State transition `F` for `dt_secs`.
    fn transition(dt: f32) -> Matrix4<f32> {
        let mut f = Matrix4::identity();
        f[(0, 2)] = dt;
        f[(1, 3)] = dt;
        f
    }

    /// Process noise `Q` for `dt_secs`.
    fn process_noise(&self, dt: f32) -> Matrix4<f32> {
        let q = self.acceleration_std_px_per_s2 * self.acceleration_std_px_per_s2;
        let (a, b, c) = (q * dt.powi(4) / 4.0, q * dt.powi(3) / 2.0, q * dt * dt);
        Matrix4::new(
            a, 0.0, b, 0.0, //
            0.0, a, 0.0, b, //
            b, 0.0, c, 0.0, //
            0.0, b, 0.0, c,
        )
    }

    fn measurement_from_state() -> Matrix2x4<f32> {
        Matrix2x4::new(1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0)
    }

    /// Predicts `dt_secs` ahead (negative or non-finite `dt` is treated as zero).
    pub fn predict(&mut self, dt_secs: f32) {
        let dt = if dt_secs.is_finite() {
            dt_secs.max(0.0)
        } else {
            0.0
        };
        let f = Self::transition(dt);
        self.state = f * self.state;
        self.covariance = f * self.covariance * f.transpose() + self.process_noise(dt);
        self.symmetrize();
    }

    /// Corrects with a measured position.
    pub fn update(&mut self, measured_px: (f32, f32)) {
        let h = Self::measurement_from_state();
        let r = Matrix2::from_diagonal_element(self.measurement_std_px * self.measurement_std_px);
        let innovation = Vector2::new(measured_px.0, measured_px.1) - h * self.state;
        let s = h * self.covariance * h.transpose() + r;
        let Some(s_inv) = s.try_inverse() else { return };
        let gain = self.covariance * h.transpose() * s_inv;
        self.state += gain * innovation;
        let i_kh = Matrix4::identity() - gain * h;
        self.covariance = i_kh * self.covariance * i_kh.transpose() + gain * r * gain.transpose();
        self.symmetrize();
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
    #[must_use]
    pub fn covariance(&self) -> &Matrix4<f32> {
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
    fn the_radius_grows_while_coasting() {
        let mut kf = ConstantVelocityKalman::new((0.0, 0.0), 1.0, 100.0, 200.0, 1.0);
        let r0 = kf.search_radius_px(4.0, 0.1, 1e9);
        kf.predict(0.05);
        kf.predict(0.05);
        assert!(kf.search_radius_px(4.0, 0.1, 1e9) > r0);
        assert!((kf.search_radius_px(4.0, 0.1, 10.0) - 10.0).abs() < f32::EPSILON);
    }

    proptest! {
        #[test]
        fn covariance_stays_symmetric_positive_definite(
            steps in proptest::collection::vec((0.0f32..0.05, -500.0f32..500.0, -500.0f32..500.0, any::<bool>()), 1..200)
        ) {
            let mut kf = ConstantVelocityKalman::new((10.0, 10.0), 2.0, 150.0, 300.0, 1.5);
            for (dt, x, y, measure) in steps {
                kf.predict(dt);
                if measure {
                    kf.update((x, y));
                }
                let p = kf.covariance();
                prop_assert!((p - p.transpose()).abs().max() <= 1e-3 * p.abs().max().max(1.0));
                let eig = p.symmetric_eigenvalues();
                prop_assert!(eig.iter().all(|&e| e > 0.0), "eigenvalues {eig:?}");
            }
        }
    }
}
