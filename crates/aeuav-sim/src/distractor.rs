//! Other things in the air near the target: a second drone of the same model, a bird, a distant
//! aircraft's anti-collision strobe.
//!
//! The AE-UAV paper names the case among its limitations (the correction "may lock onto the wrong
//! UAV when several targets enter the field of view"), and its direction-guided candidate cone is
//! meant to keep the fast path off things that do not move with the target. A scene rendered
//! with `distractors = n` holds `n` passes spread over the sequence after its first second. In
//! each, one distractor crosses near the target:
//! - its closest approach is [`PASS_MISS_SIDES`] target box sides from the target's centre (centre
//!   to centre);
//! - its image velocity relative to the target, at that moment, has a random direction and a
//!   speed in [`PASS_SPEED_PX_PER_S`], so it stays within a few box sides for about a second.
//!
//! Distractors live in the world frame like the target (a direction `(X/Z, Y/Z)` in radians and a
//! range), so the camera's pan, tracking error and vibration move them as they move the target.
//! They are not part of the truth: the truth box, the keyframes and the labels remain the
//! target's, and the sidecar lists each pass ([`Pass`]).

use std::f64::consts::TAU;

use serde::Serialize;

use crate::rng::{Distributions, stream};
use crate::scenario::Illumination;
use crate::target::{Coverage, Silhouette, V2, capsule, ellipse, len, sub};
use fsft_core::CameraIntrinsics;

/// Closest approach of a pass, in target box sides `sqrt(w·h)`, centre to centre: drawn
/// uniformly in this range.
pub const PASS_MISS_SIDES: (f64, f64) = (0.8, 2.5);
/// Image speed of a distractor relative to the target at its pass, px/s: drawn uniformly in this
/// range (1.3 to 5 px per packet at 60 Hz).
pub const PASS_SPEED_PX_PER_S: (f64, f64) = (80.0, 300.0);
/// No pass before this time, seconds: the tracker is initialised at 0 and has a second to settle.
pub const FIRST_PASS_S: f64 = 1.0;
/// No pass in the last half second.
const LAST_PASS_BEFORE_END_S: f64 = 0.5;
/// A second drone's range relative to the target's at the pass (so its size is similar).
const DRONE_RANGE_RATIO: (f64, f64) = (0.7, 1.4);
/// Bird wingspan, metres (sparrow to gull).
const BIRD_SPAN_M: (f64, f64) = (0.25, 0.9);
/// A bird's span in the image relative to the target's box side at the pass.
const BIRD_SPAN_SIDES: (f64, f64) = (0.8, 1.6);
/// Wing-beat frequency, Hz.
const BIRD_FLAP_HZ: (f64, f64) = (3.0, 8.0);
/// Wing-beat amplitude: the wing's angle from horizontal swings by this much either way, radians.
const BIRD_FLAP_AMPLITUDE_RAD: f64 = 0.7;
/// A bird's body (ellipse semi-axes) and wing half-thickness, in wingspans.
const BIRD_BODY_SPANS: (f64, f64) = (0.16, 0.045);
const BIRD_WING_RADIUS_SPANS: f64 = 0.035;
/// Strobe period (seconds, drawn uniformly) and flash length (seconds).
const STROBE_PERIOD_S: (f64, f64) = (0.9, 1.6);
const STROBE_FLASH_S: f64 = 0.05;
/// Strobe and steady navigation light: Gaussian spot width (px) and peaks (linear intensity, as
/// the target's LEDs).
const STROBE_SIGMA_PX: f64 = 0.9;
const STROBE_PEAK: f64 = 0.8;
const NAV_LIGHT_PEAK: f64 = 0.25;
/// A strobe is on a distant aircraft: this many times the target's range.
const STROBE_RANGE_RATIO: f64 = 20.0;

/// What a distractor is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum DistractorKind {
    /// Another quadcopter of the target's model (lit like the target at night).
    Drone,
    /// A flapping bird: a dark body and two beating wings (day scenes).
    Bird,
    /// A distant aircraft at night: a dim steady navigation light and a flashing strobe.
    Strobe,
}

impl DistractorKind {
    /// The kebab-case name the sidecar and the box file use.
    #[must_use]
    pub const fn name(self) -> &'static str {
        match self {
            Self::Drone => "drone",
            Self::Bird => "bird",
            Self::Strobe => "strobe",
        }
    }

    /// The two kinds a scene of `illumination` alternates between: birds by day, lights at night.
    #[must_use]
    pub fn pair_for(illumination: Illumination) -> [Self; 2] {
        match illumination {
            Illumination::Day | Illumination::Backlit => [Self::Drone, Self::Bird],
            Illumination::NightLightsOn | Illumination::NightLightsOff => {
                [Self::Drone, Self::Strobe]
            }
        }
    }
}

/// One pass as the sidecar records it.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Pass {
    /// What passes.
    pub kind: DistractorKind,
    /// Time of the closest approach, seconds.
    pub time_s: f64,
    /// Distance from the centre of the target's truth box then, px.
    pub miss_px: f64,
    /// Speed relative to the target in the image then, px/s.
    pub speed_px_per_s: f64,
    /// Direction of that motion in the image, degrees (0: +x, 90: +y, which is down).
    pub heading_deg: f64,
    /// Range, metres.
    pub range_m: f64,
}

/// Where the target is at one instant, as the plan of the passes needs it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TargetAt {
    /// World-frame direction `(X/Z, Y/Z)` of the truth box's centre, radians.
    pub direction_rad: V2,
    /// Range, metres.
    pub range_m: f64,
    /// Box side `sqrt(w·h)`, px.
    pub side_px: f64,
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Body {
    Drone {
        sin_elevation: f64,
        rotor_phase: [f64; 4],
    },
    Bird {
        span_m: f64,
        flap_hz: f64,
        flap_phase: f64,
    },
    Strobe {
        period_s: f64,
        phase_s: f64,
    },
}

/// One distractor and its straight pass through the world frame.
#[derive(Clone, Debug, PartialEq)]
pub struct Distractor {
    /// The pass, as recorded.
    pub pass: Pass,
    at_pass_rad: V2,
    rate_rad_per_s: V2,
    body: Body,
}

/// A distractor at one instant, in sensor pixels.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Drawn {
    /// A drone: the target's silhouette model.
    Drone(Silhouette),
    /// A bird: centre (px), pixels per metre, span (m), wing angle (rad, up positive).
    Bird {
        /// Centre, px.
        center_px: V2,
        /// Pixels per metre.
        scale_px_per_m: f64,
        /// Wingspan, metres.
        span_m: f64,
        /// Wing angle from horizontal, radians (positive: tips up).
        wing_rad: f64,
    },
    /// A light: centre (px) and peak intensity.
    Light {
        /// Centre, px.
        center_px: V2,
        /// Peak linear intensity.
        peak: f64,
    },
}

/// The passes of a scene: `count` of them, the `k`-th near `FIRST_PASS_S + (k + u)·span/count`
/// with `u` uniform in `[0.25, 0.75)`, kinds alternating between [`DistractorKind::pair_for`]
/// (which comes first is drawn). `target` gives the target at a time in seconds. Draws from the
/// scene seed's own `"distractors"` stream, so a scene without distractors is unchanged.
#[must_use]
pub fn plan_passes(
    count: u32,
    illumination: Illumination,
    duration_s: f64,
    camera: &CameraIntrinsics,
    seed: u64,
    target: impl Fn(f64) -> TargetAt,
) -> Vec<Distractor> {
    let mut rng = stream(seed, "distractors");
    let kinds = DistractorKind::pair_for(illumination);
    let first_kind = usize::from(rng.next_u64() & 1 == 1);
    let f = camera.focal_px;
    let start = FIRST_PASS_S.min(0.3 * duration_s);
    let span = (duration_s - LAST_PASS_BEFORE_END_S - start).max(0.0);
    (0..count)
        .map(|k| {
            let kind = kinds[(first_kind + k as usize) % 2];
            let time_s = start + span * (f64::from(k) + rng.uniform(0.25, 0.75)) / f64::from(count);
            let at = target(time_s);
            // The target's world-frame angular rate at the pass (central difference over 20 ms).
            let (before, after) = (target(time_s - 0.01), target(time_s + 0.01));
            let target_rate = (
                (after.direction_rad.0 - before.direction_rad.0) / 0.02,
                (after.direction_rad.1 - before.direction_rad.1) / 0.02,
            );
            let miss_px = at.side_px * rng.uniform(PASS_MISS_SIDES.0, PASS_MISS_SIDES.1);
            let speed_px = rng.uniform(PASS_SPEED_PX_PER_S.0, PASS_SPEED_PX_PER_S.1);
            let heading = rng.uniform(0.0, TAU);
            let side = if rng.next_u64() & 1 == 0 { 1.0 } else { -1.0 };
            let (sn, cs) = heading.sin_cos();
            // Closest approach: the offset is perpendicular to the relative motion.
            let offset = (-sn * side * miss_px / f, cs * side * miss_px / f);
            let (body, range_m) = match kind {
                DistractorKind::Drone => {
                    let elevation = rng.uniform(5.0, 25.0).to_radians();
                    (
                        Body::Drone {
                            sin_elevation: elevation.sin(),
                            rotor_phase: [(); 4].map(|()| rng.uniform(0.0, TAU)),
                        },
                        at.range_m * rng.uniform(DRONE_RANGE_RATIO.0, DRONE_RANGE_RATIO.1),
                    )
                }
                DistractorKind::Bird => {
                    let span_m = rng.uniform(BIRD_SPAN_M.0, BIRD_SPAN_M.1);
                    let span_px = at.side_px * rng.uniform(BIRD_SPAN_SIDES.0, BIRD_SPAN_SIDES.1);
                    (
                        Body::Bird {
                            span_m,
                            flap_hz: rng.uniform(BIRD_FLAP_HZ.0, BIRD_FLAP_HZ.1),
                            flap_phase: rng.uniform(0.0, TAU),
                        },
                        f * span_m / span_px.max(1.0),
                    )
                }
                DistractorKind::Strobe => (
                    Body::Strobe {
                        period_s: rng.uniform(STROBE_PERIOD_S.0, STROBE_PERIOD_S.1),
                        phase_s: rng.uniform(0.0, STROBE_PERIOD_S.1),
                    },
                    at.range_m * STROBE_RANGE_RATIO,
                ),
            };
            Distractor {
                pass: Pass {
                    kind,
                    time_s,
                    miss_px,
                    speed_px_per_s: speed_px,
                    heading_deg: heading.to_degrees(),
                    range_m,
                },
                at_pass_rad: (at.direction_rad.0 + offset.0, at.direction_rad.1 + offset.1),
                rate_rad_per_s: (
                    target_rate.0 + speed_px * cs / f,
                    target_rate.1 + speed_px * sn / f,
                ),
                body,
            }
        })
        .collect()
}

impl Distractor {
    /// The distractor at `t` seconds, through `camera` turned by `yaw_pitch_rad`.
    #[must_use]
    pub fn at(&self, t: f64, camera: &CameraIntrinsics, yaw_pitch_rad: V2) -> Drawn {
        let dt = t - self.pass.time_s;
        let z = self.pass.range_m;
        let a = (
            self.at_pass_rad.0 + self.rate_rad_per_s.0 * dt,
            self.at_pass_rad.1 + self.rate_rad_per_s.1 * dt,
        );
        let center_px = camera.project((a.0 * z, a.1 * z, z), yaw_pitch_rad);
        let scale_px_per_m = camera.px_per_m(z);
        match self.body {
            Body::Drone {
                sin_elevation,
                rotor_phase,
            } => Drawn::Drone(Silhouette {
                center_px,
                scale_px_per_m,
                roll_rad: 0.0,
                sin_elevation,
                time_s: t,
                rotor_phase,
            }),
            Body::Bird {
                span_m,
                flap_hz,
                flap_phase,
            } => Drawn::Bird {
                center_px,
                scale_px_per_m,
                span_m,
                wing_rad: BIRD_FLAP_AMPLITUDE_RAD * (TAU * flap_hz * t + flap_phase).sin(),
            },
            Body::Strobe { period_s, phase_s } => Drawn::Light {
                center_px,
                peak: if (t + phase_s).rem_euclid(period_s) < STROBE_FLASH_S {
                    STROBE_PEAK
                } else {
                    NAV_LIGHT_PEAK
                },
            },
        }
    }
}

/// A bird's right wing tip relative to its centre (metres; tips up is −y, as image y points
/// down) and the wing's half thickness (metres, at least half a pixel at `px_per_m`).
fn bird_wing(span_m: f64, wing_rad: f64, px_per_m: f64) -> (V2, f64) {
    let half = 0.5 * span_m;
    (
        (half * wing_rad.cos(), -half * wing_rad.sin()),
        (BIRD_WING_RADIUS_SPANS * span_m).max(0.5 / px_per_m),
    )
}

impl Drawn {
    /// The centre, sensor px.
    #[must_use]
    pub fn center_px(&self) -> V2 {
        match *self {
            Self::Drone(s) => s.center_px,
            Self::Bird { center_px, .. } | Self::Light { center_px, .. } => center_px,
        }
    }

    /// The pixels the distractor can touch: `(x0, y0, x1, y1)`, sensor px (unclipped): its box
    /// grown by what reaches past the outline (a drone's LED glow, 3 px; a bird's anti-aliased
    /// body, whose approximate ellipse distance reaches up to `0.5·a/b` = 1.8 px past its ends;
    /// a light's spot out to `±4σ`).
    #[must_use]
    pub fn bounds(&self) -> (f64, f64, f64, f64) {
        let (cx, cy, w, h) = self.bounding_box();
        let margin = match self {
            Self::Drone(_) => 3.0,
            Self::Bird { .. } => 2.0,
            Self::Light { .. } => 2.0 * STROBE_SIGMA_PX + 1.0,
        };
        let (hw, hh) = (w / 2.0 + margin, h / 2.0 + margin);
        (cx - hw, cy - hh, cx + hw, cy + hh)
    }

    /// The outline's box `(cx, cy, w, h)`, sensor px: exact for a drone (the target's rule), the
    /// union of body and wing capsules for a bird, the spot's `±2σ` for a light.
    #[must_use]
    pub fn bounding_box(&self) -> (f64, f64, f64, f64) {
        match *self {
            Self::Drone(s) => s.bounding_box(),
            Self::Bird {
                center_px,
                scale_px_per_m,
                span_m,
                wing_rad,
            } => {
                let px = scale_px_per_m;
                let (tip, r) = bird_wing(span_m, wing_rad, px);
                let half_w = (tip.0.abs() + r).max(BIRD_BODY_SPANS.0 * span_m);
                let top = (tip.1 - r).min(-r).min(-BIRD_BODY_SPANS.1 * span_m);
                let bottom = (tip.1 + r).max(r).max(BIRD_BODY_SPANS.1 * span_m);
                (
                    center_px.0,
                    center_px.1 + px * top.midpoint(bottom),
                    2.0 * px * half_w,
                    px * (bottom - top),
                )
            }
            Self::Light { center_px, .. } => (
                center_px.0,
                center_px.1,
                4.0 * STROBE_SIGMA_PX,
                4.0 * STROBE_SIGMA_PX,
            ),
        }
    }

    /// What the pixel whose centre is `p_px` sees of the distractor. `lights` lights a drone's
    /// LEDs; a bird is never lit; a light's `light` is in linear intensity (not in units of an
    /// LED's peak).
    #[must_use]
    pub fn coverage(&self, p_px: V2, lights: bool) -> Coverage {
        match *self {
            Self::Drone(s) => s.coverage(p_px, lights),
            Self::Bird {
                center_px,
                scale_px_per_m,
                span_m,
                wing_rad,
            } => {
                let px = scale_px_per_m;
                let d = sub(p_px, center_px);
                let q = (d.0 / px, d.1 / px);
                let cover = |d_m: f64| (0.5 - d_m * px).clamp(0.0, 1.0);
                let mut solid = cover(ellipse(
                    q,
                    (0.0, 0.0),
                    BIRD_BODY_SPANS.0 * span_m,
                    BIRD_BODY_SPANS.1 * span_m,
                ));
                let (tip, r) = bird_wing(span_m, wing_rad, px);
                for s in [-1.0, 1.0] {
                    let shoulder = (s * 0.04 * span_m, 0.0);
                    solid = solid.max(cover(capsule(q, shoulder, (s * tip.0, tip.1), r)));
                }
                Coverage {
                    opacity: solid,
                    shape: solid,
                    light: 0.0,
                }
            }
            Self::Light { center_px, peak } => {
                let r = len(sub(p_px, center_px));
                Coverage {
                    opacity: 0.0,
                    shape: 0.0,
                    light: peak * (-(r * r) / (2.0 * STROBE_SIGMA_PX * STROBE_SIGMA_PX)).exp(),
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn still_target(_t: f64) -> TargetAt {
        TargetAt {
            direction_rad: (0.0, 0.0),
            range_m: 30.0,
            side_px: 24.0,
        }
    }

    #[test]
    fn each_pass_comes_as_close_as_it_says_at_the_time_it_says() {
        let camera = CameraIntrinsics::EVK4_HD_12MM;
        let passes = plan_passes(6, Illumination::Day, 8.0, &camera, 3, still_target);
        assert_eq!(passes.len(), 6);
        let target_px = camera.project((0.0, 0.0, 1.0), (0.0, 0.0));
        for d in &passes {
            let p = d.pass;
            assert!((FIRST_PASS_S..7.5).contains(&p.time_s), "{p:?}");
            let distance = |t: f64| len(sub(d.at(t, &camera, (0.0, 0.0)).center_px(), target_px));
            assert!((distance(p.time_s) - p.miss_px).abs() < 1e-6, "{p:?}");
            assert!(distance(p.time_s - 0.2) > p.miss_px && distance(p.time_s + 0.2) > p.miss_px);
            let moved = distance(p.time_s + 1.0);
            let expected = p.miss_px.hypot(p.speed_px_per_s);
            assert!((moved - expected).abs() < 1e-6, "{moved} vs {expected}");
            assert!(
                (p.miss_px / 24.0) >= PASS_MISS_SIDES.0 && (p.miss_px / 24.0) < PASS_MISS_SIDES.1
            );
        }
        // Kinds alternate: three drones and three birds by day.
        let drones = passes
            .iter()
            .filter(|d| d.pass.kind == DistractorKind::Drone)
            .count();
        assert_eq!(drones, 3);
    }

    fn first(passes: &[Distractor], kind: DistractorKind) -> &Distractor {
        passes
            .iter()
            .find(|d| d.pass.kind == kind)
            .unwrap_or_else(|| panic!("no {kind:?} among {passes:?}"))
    }

    /// `f` of the distractor drawn at `n` times `dt` seconds apart, from 0.
    fn sample<T>(d: &Distractor, n: u32, dt: f64, f: impl Fn(Drawn) -> T) -> Vec<T> {
        let camera = CameraIntrinsics::EVK4_HD_12MM;
        (0..n)
            .map(|k| f(d.at(f64::from(k) * dt, &camera, (0.0, 0.0))))
            .collect()
    }

    #[test]
    fn a_bird_beats_its_wings_and_a_strobe_flashes() {
        let camera = CameraIntrinsics::EVK4_HD_12MM;
        let passes = plan_passes(8, Illumination::Day, 8.0, &camera, 5, still_target);
        let bird = first(&passes, DistractorKind::Bird);
        let angles = sample(bird, 50, 0.01, |drawn| match drawn {
            Drawn::Bird { wing_rad, .. } => wing_rad,
            other => panic!("{other:?}"),
        });
        let (lo, hi) = angles
            .iter()
            .fold((f64::MAX, f64::MIN), |(lo, hi), &a| (lo.min(a), hi.max(a)));
        assert!(lo < -0.3 && hi > 0.3, "{lo}..{hi}");
        // The bird covers its own centre and nothing far outside its bounds.
        let drawn = bird.at(bird.pass.time_s, &camera, (0.0, 0.0));
        assert!(drawn.coverage(drawn.center_px(), false).opacity > 0.9);
        // Its box holds every pixel it covers by half or more, at every wing angle.
        for k in 0..20 {
            let drawn = bird.at(f64::from(k) * 0.013, &camera, (0.0, 0.0));
            let (cx, cy, w, h) = drawn.bounding_box();
            let (x0, y0, x1, y1) = drawn.bounds();
            for y in y0.floor() as i32..y1.ceil() as i32 {
                for x in x0.floor() as i32..x1.ceil() as i32 {
                    let p = (f64::from(x) + 0.5, f64::from(y) + 0.5);
                    if drawn.coverage(p, false).shape >= 0.5 {
                        assert!(
                            (p.0 - cx).abs() <= w / 2.0 + 0.5 && (p.1 - cy).abs() <= h / 2.0 + 0.5,
                            "{p:?} outside {:?}",
                            (cx, cy, w, h)
                        );
                    }
                }
            }
        }
        let (x0, y0, _, _) = drawn.bounds();
        assert!(drawn.coverage((x0 - 1.0, y0 - 1.0), false).opacity <= 0.0);

        let night = plan_passes(
            8,
            Illumination::NightLightsOff,
            8.0,
            &camera,
            5,
            still_target,
        );
        let strobe = first(&night, DistractorKind::Strobe);
        let peaks = sample(strobe, 400, 0.005, |drawn| match drawn {
            Drawn::Light { peak, .. } => peak,
            other => panic!("{other:?}"),
        });
        let flashes = peaks.iter().filter(|&&p| p == STROBE_PEAK).count();
        assert!(
            flashes > 0 && flashes < 60,
            "{flashes} of 400 samples flash"
        );
        assert!(night.iter().all(|d| d.pass.kind != DistractorKind::Bird));
    }

    #[test]
    fn no_pass_is_planned_for_zero_and_the_stream_is_its_own() {
        let camera = CameraIntrinsics::EVK4_HD_12MM;
        assert!(plan_passes(0, Illumination::Day, 8.0, &camera, 1, still_target).is_empty());
        let a = plan_passes(3, Illumination::Day, 8.0, &camera, 1, still_target);
        let b = plan_passes(3, Illumination::Day, 8.0, &camera, 1, still_target);
        assert_eq!(a, b);
    }
}
