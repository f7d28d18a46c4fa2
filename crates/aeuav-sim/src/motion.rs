//! Where the target is and where the camera looks, at any time.
//!
//! The target's direction from the observer, `a(t) = (X/Z, Y/Z)` (radians, small angles), follows
//! the scenario's trajectory over a world-frame excursion of several hundred pixels; its range
//! `Z(t)` follows the motion geometry. The camera operator keeps the target in view: the camera
//! points along the target's direction of `TRACKING_LAG_S` ago, plus a slow tracking error and the
//! airframe's vibration. So the background streams past as the camera turns (ego-motion), while
//! the target stays within a few hundred pixels of the centre, offset by the lag and the error.
//!
//! # The fast family
//! [`MotionGeometry::ClosePass`], [`MotionGeometry::Orbit`] and [`MotionGeometry::Tumble`] are
//! built in image units. The target runs a fast pattern around a centre: a stadium (straight legs
//! joined by semicircular turns), an ellipse, or a circle, at 5,000–15,000 px/s (a nominal speed
//! with a slow ±5–12 % wobble), the turns' radius capping the acceleration near 10⁶ px/s². The
//! pattern's centre moves in the world: a pan of 150–450 px/s plus the scenario's trajectory
//! (straight drift, arc, side-to-side, up-and-down). The gimbal is step-stare: it holds still
//! until the centre has drifted 120 px (60 px vertically) off the camera's axis, then slews to
//! where the centre will be a little later (a smoothstep move of 0.12–0.3 s, so the whole image,
//! background and target, streams at up to ≈5,000 px/s while it slews), plus the airframe's
//! vibration. The target's world direction is the centre's plus the pattern's, independent of the
//! camera, so the gyro sees the slews and a rotation-compensated frame sees the pattern alone.
//! The range swings by 10–20 % along the path (nearer on one side of the orbit or one leg of the
//! passes); a tumbling target spins (3–8 rev/s) and rocks its view elevation. Image kinematics, not
//! airframe physics: a 0.58 m quadcopter 12–32 px across crossing the view at these speeds stands
//! for a smaller object much closer (sizes and angular rates scale together).

use std::f64::consts::{PI, TAU};

use serde::{Deserialize, Serialize};

use crate::rng::{Distributions, XorShift64, stream};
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
    /// The fast family's image path and gimbal, for its geometries.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    fast: Option<FastPlan>,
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
            fast: scenario
                .geometry
                .is_fast()
                .then(|| FastPlan::new(*scenario, duration_s, seed)),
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
        if let Some(fast) = &self.fast {
            return (z0 * fast.range_factor(t))
                .clamp(RANGE_LIMITS_M.0 * 0.75, RANGE_LIMITS_M.1 * 2.5);
        }
        let z = match self.geometry {
            MotionGeometry::Pursuit => z0 * (1.0 + 0.08 * (TAU * t / 5.0).sin()),
            // The target draws away to 2.5 times the range (smoothstep).
            MotionGeometry::Evasion => z0 * (1.0 + 1.5 * s * s * (3.0 - 2.0 * s)),
            // Closing: the range falls to a third, accelerating.
            MotionGeometry::HeadOn => z0 * (1.0 - 0.66 * s.powf(1.4)),
            // Handled above.
            MotionGeometry::ClosePass | MotionGeometry::Orbit | MotionGeometry::Tumble => z0,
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
        if let Some(fast) = &self.fast {
            return fast.state(t, self.range_m(t), self.focal_px, self.elevation_rad);
        }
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

/// Largest acceleration a fast plan's turns are built to reach, px/s² (the "≈10⁶").
pub const FAST_MAX_ACCEL_PX_PER_SEC2: f64 = 1.1e6;
/// Half-extent of the image region a fast path may use around the principal point, px (x, y):
/// a target box of up to ~40 px stays on the 1280×720 sensor with a margin.
const FAST_HALF_EXTENT_PX: (f64, f64) = (560.0, 300.0);

/// Hold threshold of the fast family's step-stare gimbal: it slews once the pattern's centre is
/// this far off its axis, px (x, y).
const FAST_HOLD_PX: (f64, f64) = (120.0, 60.0);

/// A smoothstep move of the gimbal from `from_px` to `to_px` (image shift, yaw and pitch) over
/// `[start_s, start_s + len_s]`.
#[derive(Clone, Copy, Debug, Serialize, Deserialize)]
struct Slew {
    start_s: f64,
    len_s: f64,
    from_px: (f64, f64),
    to_px: (f64, f64),
}

impl Slew {
    fn at(&self, t: f64) -> (f64, f64) {
        let u = ((t - self.start_s) / self.len_s).clamp(0.0, 1.0);
        let k = u * u * (3.0 - 2.0 * u);
        (
            self.from_px.0 + k * (self.to_px.0 - self.from_px.0),
            self.from_px.1 + k * (self.to_px.1 - self.from_px.1),
        )
    }
}

/// The image path and the gimbal of a fast-family scene (see the module docs).
#[derive(Clone, Debug, Serialize, Deserialize)]
struct FastPlan {
    geometry: MotionGeometry,
    trajectory: Trajectory,
    duration_s: f64,
    /// Nominal speed along the pattern, px/s.
    speed_px_per_sec: f64,
    /// Relative speed wobble, its period (s) and phase.
    wobble: (f64, f64, f64),
    /// Major radius (orbit, tumble) or turn radius (close pass), px.
    radius_px: f64,
    /// Minor over major radius (orbit; 1 for the others).
    aspect: f64,
    /// Straight leg length of the close passes, px (0 for the others).
    leg_px: f64,
    /// Rotation of the pattern in the image, radians; direction of travel ±1.
    tilt_rad: f64,
    direction: f64,
    /// The pattern centre's world pan, px/s; the trajectory's drift amplitude (px) and period (s).
    pan_px_per_sec: (f64, f64),
    drift_px: (f64, f64),
    drift_period_s: f64,
    /// Relative range swing along the path and its phase.
    range_swing: f64,
    range_phase: f64,
    /// Bank amplitude (rad), spin rate (rev/s, tumble) and elevation rocking (rad).
    bank_rad: f64,
    spin_hz: f64,
    rock_rad: f64,
    /// Where the gimbal points before its first slew, px; its slews in time order.
    rest_px: (f64, f64),
    slews: Vec<Slew>,
    vibration_phase: [(f64, f64); 3],
}

/// ±1 at random.
fn random_sign(rng: &mut XorShift64) -> f64 {
    if rng.next_u64() & 1 == 0 { 1.0 } else { -1.0 }
}

impl FastPlan {
    fn new(scenario: Scenario, duration_s: f64, scene_seed: u64) -> Self {
        let mut rng = stream(scene_seed, "fast-motion");
        let accel_cap = rng.uniform(0.6e6, FAST_MAX_ACCEL_PX_PER_SEC2);
        let wobble = (
            rng.uniform(0.05, 0.12),
            rng.uniform(1.3, 2.4),
            rng.uniform(0.0, TAU),
        );
        // Peak speed over the nominal speed, from the wobble.
        let peak = 1.0 + wobble.0;
        let (speed, radius, aspect, leg) = match scenario.geometry {
            MotionGeometry::Orbit => {
                // Speed on an ellipse runs from 2a/(1+a) to 2/(1+a) of the nominal speed; the
                // acceleration peaks at the major axis' ends: ω²R with ω = 2v/((1+a)R).
                let aspect = rng.uniform(0.6, 0.8);
                let speed = rng.uniform(7600.0, 9800.0);
                let fastest = 2.0 * speed * peak / (1.0 + aspect);
                let radius = rng.uniform(150.0, 220.0).max(fastest * fastest / accel_cap);
                (speed, radius.min(220.0), aspect, 0.0)
            }
            MotionGeometry::Tumble => {
                let speed = rng.uniform(6000.0, 13_000.0);
                let fastest = speed * peak;
                let radius = rng.uniform(100.0, 200.0).max(fastest * fastest / accel_cap);
                (speed, radius.min(200.0), 1.0, 0.0)
            }
            _ => {
                let speed = rng.uniform(6000.0, 12_500.0);
                let fastest = speed * peak;
                let radius = rng.uniform(90.0, 130.0).max(fastest * fastest / accel_cap);
                (speed, radius.min(140.0), 1.0, rng.uniform(220.0, 380.0))
            }
        };
        // What a capped radius allows, so that the turns stay under the cap.
        let allowed = (accel_cap * radius).sqrt() / peak
            * if scenario.geometry == MotionGeometry::Orbit {
                f64::midpoint(1.0, aspect)
            } else {
                1.0
            };
        let mut plan = Self {
            geometry: scenario.geometry,
            trajectory: scenario.trajectory,
            duration_s,
            speed_px_per_sec: speed.min(allowed),
            wobble,
            radius_px: radius,
            aspect,
            leg_px: leg,
            tilt_rad: rng.uniform(-0.25, 0.25),
            direction: random_sign(&mut rng),
            pan_px_per_sec: (
                rng.uniform(150.0, 450.0) * random_sign(&mut rng),
                rng.uniform(-20.0, 20.0),
            ),
            drift_px: (rng.uniform(30.0, 70.0), rng.uniform(15.0, 35.0)),
            drift_period_s: rng.uniform(3.5, 5.0),
            range_swing: rng.uniform(0.1, 0.2),
            range_phase: rng.uniform(0.0, TAU),
            bank_rad: rng.uniform(20.0, 35.0).to_radians(),
            spin_hz: rng.uniform(3.0, 8.0) * random_sign(&mut rng),
            rock_rad: rng.uniform(0.3, 0.6),
            rest_px: (0.0, 0.0),
            slews: Vec::new(),
            vibration_phase: [(); 3].map(|()| (rng.uniform(0.0, TAU), rng.uniform(0.0, TAU))),
        };
        plan.plan_slews(&mut rng);
        plan
    }

    /// The step-stare gimbal: walks the scene in 5 ms steps and slews whenever the pattern's
    /// centre is [`FAST_HOLD_PX`] off the axis, aiming where it will be shortly after the slew.
    fn plan_slews(&mut self, rng: &mut XorShift64) {
        let aim_error = |rng: &mut XorShift64| (rng.uniform(-25.0, 25.0), rng.uniform(-12.0, 12.0));
        let start = self.centre_px(0.0);
        let error = aim_error(rng);
        self.rest_px = (start.0 + error.0, start.1 + error.1);
        let mut free_at = 0.0;
        let steps = (self.duration_s / 0.005).ceil() as i64;
        for k in 0..=steps {
            let t = k as f64 * 0.005;
            if t < free_at {
                continue;
            }
            let (centre, axis) = (self.centre_px(t), self.gimbal_px(t));
            let off = (centre.0 - axis.0, centre.1 - axis.1);
            if off.0.abs() > FAST_HOLD_PX.0 || off.1.abs() > FAST_HOLD_PX.1 {
                let len_s = rng.uniform(0.12, 0.3);
                let lead_s = rng.uniform(0.2, 0.5);
                let aim = self.centre_px(t + len_s + lead_s);
                let error = aim_error(rng);
                self.slews.push(Slew {
                    start_s: t,
                    len_s,
                    from_px: axis,
                    to_px: (aim.0 + error.0, aim.1 + error.1),
                });
                free_at = t + len_s;
            }
        }
    }

    /// Distance travelled along the pattern by `t`, px: `∫ v0·(1 + m·sin(2πt/T + ψ)) dt`.
    fn travelled_px(&self, t: f64) -> f64 {
        let (m, period, phase) = self.wobble;
        let w = TAU / period;
        self.speed_px_per_sec * (t - m / w * ((w * t + phase).cos() - phase.cos()))
    }

    /// The pattern's point (px, relative to its centre, before the tilt) after travelling `d` px,
    /// and the fraction of a lap done.
    fn on_pattern(&self, d: f64) -> ((f64, f64), f64) {
        let r = self.radius_px;
        if self.geometry == MotionGeometry::ClosePass {
            // A stadium: top leg left to right, right turn, bottom leg right to left, left turn.
            let l = self.leg_px;
            let lap = 2.0 * l + TAU * r;
            let u = d.rem_euclid(lap);
            let half_turn = PI * r;
            let point = if u < l {
                (-l / 2.0 + u, -r)
            } else if u < l + half_turn {
                let a = -PI / 2.0 + (u - l) / r;
                (l / 2.0 + r * a.cos(), r * a.sin())
            } else if u < 2.0 * l + half_turn {
                (l / 2.0 - (u - l - half_turn), r)
            } else {
                let a = PI / 2.0 + (u - 2.0 * l - half_turn) / r;
                (-l / 2.0 + r * a.cos(), r * a.sin())
            };
            (point, u / lap)
        } else {
            // An ellipse by angle: the nominal speed is its mean (see `new`).
            let a = self.aspect;
            let phi = 2.0 * d / ((1.0 + a) * r);
            (
                (r * phi.cos(), a * r * phi.sin()),
                (phi / TAU).rem_euclid(1.0),
            )
        }
    }

    /// The pattern at `t`, px relative to its centre (tilted), and the lap fraction.
    fn pattern_px(&self, t: f64) -> ((f64, f64), f64) {
        let ((x, y), lap) = self.on_pattern(self.direction * self.travelled_px(t));
        let (s, c) = self.tilt_rad.sin_cos();
        ((c * x - s * y, s * x + c * y), lap)
    }

    /// The pattern centre's world direction, px of image shift: the pan plus the trajectory's
    /// slow motion.
    fn centre_px(&self, t: f64) -> (f64, f64) {
        let s = (t / self.duration_s).clamp(0.0, 1.0);
        let w = TAU * t / self.drift_period_s;
        let (dx, dy) = self.drift_px;
        let drift = match self.trajectory {
            Trajectory::Straight => (dx * (2.0 * s - 1.0), 0.5 * dy * (2.0 * s - 1.0)),
            Trajectory::Turning => (dx * (PI * s).cos(), dy * (PI * s).sin()),
            Trajectory::Lateral => (dx * w.sin(), 0.0),
            Trajectory::Vertical => (0.0, dy * w.sin()),
        };
        (
            self.pan_px_per_sec.0 * t + drift.0,
            self.pan_px_per_sec.1 * t + drift.1,
        )
    }

    /// Where the gimbal points at `t` (slews only), px.
    fn gimbal_px(&self, t: f64) -> (f64, f64) {
        let started = self.slews.partition_point(|s| s.start_s <= t);
        match started.checked_sub(1) {
            Some(i) => self.slews[i].at(t),
            None => self.rest_px,
        }
    }

    /// Range relative to the start range: nearer on one side of the pattern.
    fn range_factor(&self, t: f64) -> f64 {
        let g = |t: f64| {
            let lap = self.pattern_px(t).1;
            self.range_swing * (TAU * lap + self.range_phase).cos()
        };
        // Tumbling objects barely change range.
        let swing = if self.geometry == MotionGeometry::Tumble {
            0.25
        } else {
            1.0
        };
        1.0 + swing * (g(t) - g(0.0))
    }

    fn state(&self, t: f64, z: f64, f: f64, elevation_rad: f64) -> MotionState {
        let ((px, py), lap) = self.pattern_px(t);
        let centre = self.centre_px(t);
        let mut camera = self.gimbal_px(t);
        for (&(hz, amp), &(phase_x, phase_y)) in VIBRATION.iter().zip(&self.vibration_phase) {
            camera.0 += amp * (TAU * hz * t + phase_x).sin();
            camera.1 += amp * (TAU * hz * t + phase_y).sin();
        }
        // The target's image offset, kept on the sensor (a safety: the gimbal keeps it well
        // inside); its world direction is the camera's plus that offset.
        let offset = (
            (centre.0 + px - camera.0).clamp(-FAST_HALF_EXTENT_PX.0, FAST_HALF_EXTENT_PX.0),
            (centre.1 + py - camera.1).clamp(-FAST_HALF_EXTENT_PX.1, FAST_HALF_EXTENT_PX.1),
        );
        let (yaw, pitch) = (camera.0 / f, camera.1 / f);
        let (roll_rad, elevation_rad) = match self.geometry {
            MotionGeometry::Tumble => (
                TAU * self.spin_hz * t,
                elevation_rad + self.rock_rad * (TAU * 0.37 * self.spin_hz * t).sin(),
            ),
            // Banked into the turn, towards the pattern's centre.
            MotionGeometry::Orbit => (self.direction * self.bank_rad, elevation_rad),
            _ => (
                self.direction * self.bank_rad * (TAU * lap).sin(),
                elevation_rad,
            ),
        };
        MotionState {
            target_m: ((yaw + offset.0 / f) * z, (pitch + offset.1 / f) * z, z),
            yaw_pitch_rad: (yaw, pitch),
            roll_rad,
            elevation_rad,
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

    #[test]
    fn fast_paths_keep_their_speed_band_and_acceleration_cap() {
        let camera = CameraIntrinsics::EVK4_HD_12MM;
        let f = camera.focal_px;
        for geometry in MotionGeometry::FAST {
            for (k, trajectory) in Trajectory::ALL.iter().enumerate() {
                for seed in 0..6 {
                    let plan = MotionPlan::new(
                        &scenario(*geometry, *trajectory),
                        &camera,
                        8.0,
                        800.0,
                        seed * 7 + k as u64,
                    );
                    // On the sensor, and in the world (the camera's turning removed).
                    let image = |t: f64| {
                        let s = plan.state(t);
                        camera.project(s.target_m, s.yaw_pitch_rad)
                    };
                    let world = |t: f64| {
                        let s = plan.state(t);
                        (
                            f * s.target_m.0 / s.target_m.2,
                            f * s.target_m.1 / s.target_m.2,
                        )
                    };
                    let h = 1e-4;
                    let kinematics = |at: &dyn Fn(f64) -> (f64, f64), t: f64| {
                        let (a, b, c) = (at(t - h), at(t), at(t + h));
                        (
                            (c.0 - a.0).hypot(c.1 - a.1) / (2.0 * h),
                            (c.0 - 2.0 * b.0 + a.0).hypot(c.1 - 2.0 * b.1 + a.1) / (h * h),
                        )
                    };
                    let band = 5000.0..=15_000.0;
                    let (mut on_sensor, mut in_world, mut worst_accel) = (0, 0, 0f64);
                    let n = 8000;
                    for step in 1..=n {
                        let t = f64::from(step) * 1e-3 - 0.5e-3;
                        let (speed, accel) = kinematics(&image, t);
                        on_sensor += i32::from(band.contains(&speed));
                        in_world += i32::from(band.contains(&kinematics(&world, t).0));
                        worst_accel = worst_accel.max(accel);
                        let (u, v) = image(t);
                        assert!(
                            (100.0..1180.0).contains(&u) && (70.0..650.0).contains(&v),
                            "{geometry} {trajectory} seed {seed}: ({u}, {v}) at {t} s"
                        );
                    }
                    let share = |count: i32| f64::from(count) / f64::from(n);
                    // The gimbal's slews (≈4 % of the time) take the image speed out of the
                    // band; without them the pattern stays in it.
                    assert!(
                        share(on_sensor) > 0.9 && share(in_world) > 0.995,
                        "{geometry} {trajectory} seed {seed}: in band {} on the sensor, {} in the world",
                        share(on_sensor),
                        share(in_world)
                    );
                    // The cap, plus the slews' and the vibration's small share.
                    assert!(
                        worst_accel < 1.3 * FAST_MAX_ACCEL_PX_PER_SEC2,
                        "{geometry} {trajectory} seed {seed}: {worst_accel} px/s²"
                    );
                }
            }
        }
    }
}
