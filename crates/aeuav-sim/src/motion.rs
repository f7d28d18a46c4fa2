//! Where the target is and where the camera looks, at any time.
//!
//! The target's direction from the observer, `a(t) = (X/Z, Y/Z)` (radians, small angles), follows
//! the scenario's trajectory over a world-frame excursion of several hundred pixels; its range
//! `Z(t)` follows the motion geometry. The camera operator keeps the target in view: the camera
//! points along the target's direction of `TRACKING_LAG_S` ago, plus a slow tracking error and the
//! airframe's vibration. So the background streams past as the camera turns (ego-motion), while
//! the target stays within a few hundred pixels of the centre, offset by the lag and the error.

use std::f64::consts::{PI, TAU};

use serde::{Deserialize, Serialize};

use crate::rng::{Distributions, stream};
use crate::scenario::{MotionGeometry, Scenario, Trajectory};
use fsft_core::CameraIntrinsics;

/// How far behind the target the camera operator points, seconds.
pub const TRACKING_LAG_S: f64 = 0.35;
/// Closest and farthest ranges the simulator uses, metres (the paper: 15 to 100 m; closer for
/// the large class).
pub const RANGE_LIMITS_M: (f64, f64) = (8.0, 150.0);
/// Airframe vibration: frequencies (Hz) and amplitudes (pixels of image shift at the EVK4's
/// focal length) of its three components.
pub const VIBRATION: [(f64, f64); 3] = [(47.0, 0.12), (83.0, 0.07), (131.0, 0.04)];

/// The state of the scene at one instant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MotionState {
    /// Target centre in the camera frame, metres.
    pub target_m: (f64, f64, f64),
    /// Camera yaw and pitch, radians.
    pub yaw_pitch_rad: (f64, f64),
    /// Target bank (roll) angle in the image, radians.
    pub roll_rad: f64,
    /// Angle under which the camera sees the target's rotor plane, radians (0: edge-on).
    pub elevation_rad: f64,
}

/// The trajectory of one scene, drawn from the scenario and the seed.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct MotionPlan {
    /// Scene length, seconds.
    pub duration_s: f64,
    /// Range at the start, metres.
    pub range_start_m: f64,
    /// The box side `sqrt(w·h)` the plan aims for at the start, pixels.
    pub start_side_px: f64,
    geometry: MotionGeometry,
    trajectory: Trajectory,
    /// World-frame angular excursion of the target over the scene, radians.
    excursion_rad: f64,
    heading_rad: f64,
    period_s: f64,
    turn_sign: f64,
    offset_px: (f64, f64),
    error_px: [(f64, f64, f64); 2],
    vibration_phase: [(f64, f64); 3],
    elevation_rad: f64,
    focal_px: f64,
}

impl MotionPlan {
    /// The plan for `scenario` over `duration_s` seconds, for a target whose box is
    /// `side_at_1m_px` pixels across (`sqrt(w·h)`) at 1 m range.
    #[must_use]
    pub fn new(
        scenario: &Scenario,
        camera: &CameraIntrinsics,
        duration_s: f64,
        side_at_1m_px: f64,
        seed: u64,
    ) -> Self {
        let mut rng = stream(seed, "motion");
        let side = scenario.size.typical_side_px() * rng.uniform(0.85, 1.15);
        let range_start_m = (side_at_1m_px / side).clamp(RANGE_LIMITS_M.0, RANGE_LIMITS_M.1);
        let f = camera.focal_px;
        Self {
            duration_s,
            range_start_m,
            start_side_px: side,
            geometry: scenario.geometry,
            trajectory: scenario.trajectory,
            excursion_rad: rng.uniform(350.0, 800.0) / f * (duration_s / 8.0).clamp(0.25, 1.0),
            heading_rad: rng.uniform(-0.35, 0.35) + if rng.next_u64() & 1 == 0 { 0.0 } else { PI },
            period_s: rng.uniform(2.5, 4.0),
            turn_sign: if rng.next_u64() & 1 == 0 { 1.0 } else { -1.0 },
            offset_px: (rng.uniform(-140.0, 140.0), rng.uniform(-150.0, 40.0)),
            error_px: [
                (
                    rng.uniform(30.0, 60.0),
                    rng.uniform(3.0, 5.0),
                    rng.uniform(0.0, TAU),
                ),
                (
                    rng.uniform(15.0, 35.0),
                    rng.uniform(5.5, 7.5),
                    rng.uniform(0.0, TAU),
                ),
            ],
            vibration_phase: [
                (rng.uniform(0.0, TAU), rng.uniform(0.0, TAU)),
                (rng.uniform(0.0, TAU), rng.uniform(0.0, TAU)),
                (rng.uniform(0.0, TAU), rng.uniform(0.0, TAU)),
            ],
            elevation_rad: rng.uniform(8.0, 20.0).to_radians()
                * if rng.next_u64() & 1 == 0 { 1.0 } else { -1.0 },
            focal_px: f,
        }
    }

    /// Rescales the start range so that the box side measured at the start, `measured_side_px`
    /// (which depends on the view elevation and bank that the estimate from 1 m could not know),
    /// becomes [`Self::start_side_px`]. Sizes scale as `1/Z`, so one correction suffices.
    pub fn calibrate(&mut self, measured_side_px: f64) {
        if measured_side_px > 0.0 && measured_side_px.is_finite() {
            self.range_start_m = (self.range_start_m * measured_side_px / self.start_side_px)
                .clamp(RANGE_LIMITS_M.0 * 0.75, RANGE_LIMITS_M.1 * 2.5);
        }
    }

    /// Range at `t` seconds, metres.
    #[must_use]
    pub fn range_m(&self, t: f64) -> f64 {
        let s = (t / self.duration_s).clamp(0.0, 1.0);
        let z0 = self.range_start_m;
        let z = match self.geometry {
            MotionGeometry::Pursuit => z0 * (1.0 + 0.08 * (TAU * t / 5.0).sin()),
            // The target draws away to 2.5 times the range (smoothstep).
            MotionGeometry::Evasion => z0 * (1.0 + 1.5 * s * s * (3.0 - 2.0 * s)),
            // Closing: the range falls to a third, accelerating.
            MotionGeometry::HeadOn => z0 * (1.0 - 0.66 * s.powf(1.4)),
        };
        z.clamp(RANGE_LIMITS_M.0 * 0.75, RANGE_LIMITS_M.1 * 2.5)
    }

    /// The target's world-frame direction at `t` (radians, relative to its start) and bank angle.
    fn direction(&self, t: f64) -> ((f64, f64), f64) {
        let s = (t / self.duration_s).clamp(0.0, 1.0);
        let (c, d) = (self.heading_rad.cos(), self.heading_rad.sin());
        let e = self.excursion_rad;
        let omega = TAU / self.period_s;
        match self.trajectory {
            Trajectory::Straight => ((e * s * c, 0.25 * e * s * d), 0.0),
            Trajectory::Turning => {
                // A quarter to half circle in angle space; the target banks into the turn.
                let phi = 1.6 * s;
                let r = e / 1.6;
                let along = r * phi.sin();
                let across = self.turn_sign * r * (1.0 - phi.cos());
                (
                    (
                        along * c - 0.3 * across * d,
                        0.3 * along * d + across * 0.35,
                    ),
                    self.turn_sign * 25f64.to_radians(),
                )
            }
            Trajectory::Lateral => {
                let x = 0.3 * e * (omega * t).sin();
                // Bank with the lateral acceleration.
                let bank = -18f64.to_radians() * (omega * t).sin();
                ((x * c, 0.1 * e * s), bank)
            }
            Trajectory::Vertical => ((0.3 * e * s * c, 0.25 * e * (omega * t).sin()), 0.0),
        }
    }

    /// The scene at `t` seconds.
    #[must_use]
    pub fn state(&self, t: f64) -> MotionState {
        let z = self.range_m(t);
        let ((ax, ay), roll_rad) = self.direction(t);
        let ((lx, ly), _) = self.direction((t - TRACKING_LAG_S).max(0.0));
        let f = self.focal_px;
        let mut err = (self.offset_px.0, self.offset_px.1);
        for (k, &(amp, period, phase)) in self.error_px.iter().enumerate() {
            let wave = amp * (TAU * t / period + phase).sin();
            if k == 0 {
                err.0 += wave;
            } else {
                err.1 += wave * 0.6;
            }
        }
        let mut vib = (0.0, 0.0);
        for (&(hz, amp), &(px, py)) in VIBRATION.iter().zip(&self.vibration_phase) {
            vib.0 += amp * (TAU * hz * t + px).sin();
            vib.1 += amp * (TAU * hz * t + py).sin();
        }
        // Camera: aims at the lagged direction, off by the tracking error and the vibration
        // (image offset = −f·(camera angle − target angle)).
        let yaw = lx - (err.0 - vib.0) / f;
        let pitch = ly - (err.1 - vib.1) / f;
        MotionState {
            target_m: (ax * z, ay * z, z),
            yaw_pitch_rad: (yaw, pitch),
            roll_rad,
            elevation_rad: self.elevation_rad,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::{Background, Illumination, SizeClass};

    fn scenario(geometry: MotionGeometry, trajectory: Trajectory) -> Scenario {
        Scenario {
            geometry,
            trajectory,
            illumination: Illumination::Day,
            background: Background::Sky,
            size: SizeClass::Small,
        }
    }

    #[test]
    fn evasion_draws_away_and_head_on_closes() {
        let camera = CameraIntrinsics::EVK4_HD_12MM;
        let away = MotionPlan::new(
            &scenario(MotionGeometry::Evasion, Trajectory::Straight),
            &camera,
            8.0,
            800.0,
            1,
        );
        assert!(away.range_m(8.0) > 2.0 * away.range_m(0.0));
        let close = MotionPlan::new(
            &scenario(MotionGeometry::HeadOn, Trajectory::Straight),
            &camera,
            8.0,
            800.0,
            1,
        );
        assert!(close.range_m(8.0) < 0.5 * close.range_m(0.0));
    }

    #[test]
    fn the_target_stays_in_view_while_the_camera_turns() {
        let camera = CameraIntrinsics::EVK4_HD_12MM;
        for geometry in MotionGeometry::ALL {
            for trajectory in Trajectory::ALL {
                for seed in 0..8 {
                    let plan = MotionPlan::new(
                        &scenario(*geometry, *trajectory),
                        &camera,
                        8.0,
                        800.0,
                        seed,
                    );
                    let mut turned: f64 = 0.0;
                    for k in 0..=80 {
                        let s = plan.state(f64::from(k) * 0.1);
                        let (u, v) = camera.project(s.target_m, s.yaw_pitch_rad);
                        assert!(
                            (60.0..1220.0).contains(&u) && (40.0..680.0).contains(&v),
                            "{geometry:?} {trajectory:?} seed {seed}: ({u}, {v})"
                        );
                        let start = plan.state(0.0).yaw_pitch_rad;
                        let moved =
                            (s.yaw_pitch_rad.0 - start.0).hypot(s.yaw_pitch_rad.1 - start.1);
                        turned = turned.max(moved * camera.focal_px);
                    }
                    assert!(turned > 100.0, "the camera should pan: {turned} px");
                }
            }
        }
    }
}
