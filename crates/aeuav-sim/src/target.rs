//! The target: a quadcopter silhouette (DJI Mavic 3-like, 0.58 m across the rotors) seen nearly
//! side-on from another UAV, rendered with anti-aliased edges at sub-pixel positions.
//!
//! Parts, in metres in the target frame (x right, y down, origin at the body centre): a rounded
//! body, four arms (front and rear pairs separated vertically by the view elevation ε), four
//! rotor discs seen as ellipses of semi-axes `(R, R·|sin ε|)` whose two blades spin (the blades
//! flicker: each blade's projected length follows its angle), two landing legs, and for night
//! scenes navigation LEDs and a strobe.
//!
//! Anti-aliasing: each part's coverage of a pixel is `clamp(0.5 − d, 0, 1)` with `d` the signed
//! distance from the pixel centre to the part's outline, in pixels (a one-pixel box filter of the
//! edge). The ground-truth box is the exact union of the parts' extents (capsules, rounded box,
//! rotated ellipses) after rotation by the bank angle, so it is known analytically at every time.

use std::f64::consts::TAU;

/// Half extents of the body (rounded box), metres.
const BODY_HALF_M: (f64, f64) = (0.10, 0.04);
/// Corner radius of the body, metres.
const BODY_RADIUS_M: f64 = 0.025;
/// Arm root and tip x, metres.
const ARM_ROOT_X_M: f64 = 0.06;
const ARM_TIP_X_M: f64 = 0.16;
/// Half depth between the front and rear arm pairs, metres (seen as `· sin ε` in the image).
const ARM_DEPTH_M: f64 = 0.10;
const ARM_RADIUS_M: f64 = 0.011;
/// Rotor hub height above the arm tip, metres.
const HUB_RISE_M: f64 = 0.02;
/// Rotor (blade) radius, metres.
pub const ROTOR_RADIUS_M: f64 = 0.12;
const BLADE_RADIUS_M: f64 = 0.006;
/// Rotor speed, revolutions per second (6600 rpm).
pub const ROTOR_HZ: f64 = 110.0;
const LEG_TOP_M: (f64, f64) = (0.06, 0.035);
const LEG_FOOT_M: (f64, f64) = (0.075, 0.085);
const LEG_RADIUS_M: f64 = 0.005;
/// LED radius, metres.
const LED_RADIUS_M: f64 = 0.012;
/// Opacity of the blurred rotor disc and of a blade (motion blur within a render step).
const DISC_OPACITY: f64 = 0.12;
const BLADE_OPACITY: f64 = 0.55;
/// Anti-collision strobe: period and flash length, seconds.
pub const STROBE_PERIOD_S: f64 = 1.0;
const STROBE_FLASH_S: f64 = 0.06;

/// A 2-D point or vector.
pub(crate) type V2 = (f64, f64);

pub(crate) fn sub(a: V2, b: V2) -> V2 {
    (a.0 - b.0, a.1 - b.1)
}

pub(crate) fn len(a: V2) -> f64 {
    a.0.hypot(a.1)
}

/// Signed distance from `p` to the capsule `a`–`b` of radius `r`.
pub(crate) fn capsule(p: V2, a: V2, b: V2, r: f64) -> f64 {
    let (pa, ba) = (sub(p, a), sub(b, a));
    let h = ((pa.0 * ba.0 + pa.1 * ba.1) / (ba.0 * ba.0 + ba.1 * ba.1).max(1e-12)).clamp(0.0, 1.0);
    len((pa.0 - ba.0 * h, pa.1 - ba.1 * h)) - r
}

/// Signed distance from `p` to a box of half extents `half` with corners rounded by `r`.
fn rounded_box(p: V2, half: V2, r: f64) -> f64 {
    let q = (p.0.abs() - half.0 + r, p.1.abs() - half.1 + r);
    len((q.0.max(0.0), q.1.max(0.0))) + q.0.max(q.1).min(0.0) - r
}

/// Approximate signed distance to an axis-aligned ellipse of semi-axes `(a, b)` centred at `c`
/// (exact on the axes; enough for a one-pixel edge filter).
pub(crate) fn ellipse(p: V2, c: V2, a: f64, b: f64) -> f64 {
    let d = sub(p, c);
    let k = len((d.0 / a, d.1 / b));
    (k - 1.0) * a.min(b)
}

/// One blade's far end relative to its hub, for rotor angle `phi`, seen at elevation `s = sin ε`.
fn blade_tip(phi: f64, s: f64) -> V2 {
    (ROTOR_RADIUS_M * phi.cos(), ROTOR_RADIUS_M * phi.sin() * s)
}

/// The silhouette at one instant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Silhouette {
    /// Centre in sensor pixels.
    pub center_px: V2,
    /// Pixels per metre at the target's range.
    pub scale_px_per_m: f64,
    /// Bank angle, radians.
    pub roll_rad: f64,
    /// `sin` of the view elevation.
    pub sin_elevation: f64,
    /// Time, seconds (spins the rotors, flashes the strobe).
    pub time_s: f64,
    /// Per-rotor phase offsets, radians.
    pub rotor_phase: [f64; 4],
}

/// What a pixel sees of the target.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Coverage {
    /// Opacity of the target over the background, `0..=1`.
    pub opacity: f64,
    /// Geometric coverage of the outline (body, arms, legs, discs, blades), `0..=1`: the mask the
    /// ground-truth box bounds.
    pub shape: f64,
    /// LED light added, in units of the LED's peak intensity.
    pub light: f64,
}

impl Silhouette {
    /// Rotor hubs: above the arm tips.
    fn hubs(&self) -> [V2; 4] {
        self.arm_tips().map(|(x, y)| (x, y - HUB_RISE_M))
    }

    fn arm_tips(&self) -> [V2; 4] {
        let dy = ARM_DEPTH_M * self.sin_elevation;
        [
            (-ARM_TIP_X_M, dy),
            (ARM_TIP_X_M, dy),
            (-ARM_TIP_X_M, -dy),
            (ARM_TIP_X_M, -dy),
        ]
    }

    fn disc_minor_m(&self) -> f64 {
        (ROTOR_RADIUS_M * self.sin_elevation.abs()).max(0.006)
    }

    fn blade_angle(&self, rotor: usize) -> f64 {
        TAU * ROTOR_HZ * self.time_s + self.rotor_phase[rotor]
    }

    /// From sensor pixels to the target frame, metres.
    fn to_target(self, p_px: V2) -> V2 {
        let d = sub(p_px, self.center_px);
        let (sn, cs) = (-self.roll_rad).sin_cos();
        (
            (d.0 * cs - d.1 * sn) / self.scale_px_per_m,
            (d.0 * sn + d.1 * cs) / self.scale_px_per_m,
        )
    }

    /// From the target frame (metres) to sensor pixels.
    fn to_sensor(self, p_m: V2) -> V2 {
        let (sn, cs) = self.roll_rad.sin_cos();
        let s = self.scale_px_per_m;
        (
            self.center_px.0 + s * (p_m.0 * cs - p_m.1 * sn),
            self.center_px.1 + s * (p_m.0 * sn + p_m.1 * cs),
        )
    }

    /// What the pixel whose centre is `p_px` sees. `lights` adds the LEDs (and the strobe when it
    /// flashes).
    #[must_use]
    pub fn coverage(&self, p_px: V2, lights: bool) -> Coverage {
        let p = self.to_target(p_px);
        let px = self.scale_px_per_m;
        let cover = |d_m: f64| (0.5 - d_m * px).clamp(0.0, 1.0);
        // Thin parts are at least half a pixel wide, as a real lens's blur would make them.
        let min_r = 0.5 / px;
        let mut solid = cover(rounded_box(p, BODY_HALF_M, BODY_RADIUS_M));
        for (k, tip) in self.arm_tips().iter().enumerate() {
            let root = (
                if k % 2 == 0 {
                    -ARM_ROOT_X_M
                } else {
                    ARM_ROOT_X_M
                },
                0.0,
            );
            solid = solid.max(cover(capsule(p, root, *tip, ARM_RADIUS_M.max(min_r))));
        }
        for side in [-1.0, 1.0] {
            let top = (side * LEG_TOP_M.0, LEG_TOP_M.1);
            let foot = (side * LEG_FOOT_M.0, LEG_FOOT_M.1);
            solid = solid.max(cover(capsule(p, top, foot, LEG_RADIUS_M.max(min_r))));
        }
        let (mut disc, mut blade) = (0.0f64, 0.0f64);
        let disc_half_height = self.disc_minor_m();
        for (k, hub) in self.hubs().iter().enumerate() {
            disc = disc.max(cover(ellipse(p, *hub, ROTOR_RADIUS_M, disc_half_height)));
            let phi = self.blade_angle(k);
            for half_turn in [0.0, std::f64::consts::PI] {
                let tip = blade_tip(phi + half_turn, self.sin_elevation);
                let end = (hub.0 + tip.0, hub.1 + tip.1);
                blade = blade.max(cover(capsule(p, *hub, end, BLADE_RADIUS_M.max(min_r))));
            }
        }
        let mut light = 0.0;
        if lights {
            let sigma = (LED_RADIUS_M * px).max(0.6);
            let mut spot = |c: V2| {
                let d = len(sub(p, c)) * px;
                light += (-(d * d) / (2.0 * sigma * sigma)).exp();
            };
            let [front_left, front_right, ..] = self.arm_tips();
            spot((front_left.0, front_left.1 + 0.015));
            spot((front_right.0, front_right.1 + 0.015));
            if self.time_s.rem_euclid(STROBE_PERIOD_S) < STROBE_FLASH_S {
                spot((0.0, -BODY_HALF_M.1));
            }
        }
        Coverage {
            opacity: solid.max(BLADE_OPACITY * blade).max(DISC_OPACITY * disc),
            shape: solid.max(blade).max(disc),
            light,
        }
    }

    /// The exact box of the outline: `(cx, cy, w, h)` in sensor pixels.
    #[must_use]
    pub fn bounding_box(&self) -> (f64, f64, f64, f64) {
        let px = self.scale_px_per_m;
        let min_r = 0.5 / px;
        let mut extent = Extent::default();
        // A capsule's extent: its two end circles.
        let capsule = |extent: &mut Extent, a: V2, b: V2, r: f64| {
            for end in [a, b] {
                extent.add(self.to_sensor(end), (r * px, r * px));
            }
        };
        // Body: the inner box's corners, grown by the corner radius.
        let inner = (BODY_HALF_M.0 - BODY_RADIUS_M, BODY_HALF_M.1 - BODY_RADIUS_M);
        for (sx, sy) in [(-1.0, -1.0), (1.0, -1.0), (-1.0, 1.0), (1.0, 1.0)] {
            let corner = (sx * inner.0, sy * inner.1);
            capsule(&mut extent, corner, corner, BODY_RADIUS_M);
        }
        for (k, tip) in self.arm_tips().iter().enumerate() {
            let root = (
                if k % 2 == 0 {
                    -ARM_ROOT_X_M
                } else {
                    ARM_ROOT_X_M
                },
                0.0,
            );
            capsule(&mut extent, root, *tip, ARM_RADIUS_M.max(min_r));
        }
        for side in [-1.0, 1.0] {
            capsule(
                &mut extent,
                (side * LEG_TOP_M.0, LEG_TOP_M.1),
                (side * LEG_FOOT_M.0, LEG_FOOT_M.1),
                LEG_RADIUS_M.max(min_r),
            );
        }
        let disc_half_height = self.disc_minor_m();
        let (sn, cs) = self.roll_rad.sin_cos();
        for (k, hub) in self.hubs().iter().enumerate() {
            // A rotated ellipse's half extents.
            let (a, b) = (ROTOR_RADIUS_M * px, disc_half_height * px);
            extent.add(
                self.to_sensor(*hub),
                ((a * cs).hypot(b * sn), (a * sn).hypot(b * cs)),
            );
            let phi = self.blade_angle(k);
            for half_turn in [0.0, std::f64::consts::PI] {
                let tip = blade_tip(phi + half_turn, self.sin_elevation);
                capsule(
                    &mut extent,
                    *hub,
                    (hub.0 + tip.0, hub.1 + tip.1),
                    BLADE_RADIUS_M.max(min_r),
                );
            }
        }
        extent.center_size()
    }
}

/// A growing axis-aligned box.
struct Extent {
    lo: V2,
    hi: V2,
}

impl Default for Extent {
    fn default() -> Self {
        Self {
            lo: (f64::INFINITY, f64::INFINITY),
            hi: (f64::NEG_INFINITY, f64::NEG_INFINITY),
        }
    }
}

impl Extent {
    fn add(&mut self, c: V2, half: V2) {
        self.lo = (self.lo.0.min(c.0 - half.0), self.lo.1.min(c.1 - half.1));
        self.hi = (self.hi.0.max(c.0 + half.0), self.hi.1.max(c.1 + half.1));
    }

    fn center_size(&self) -> (f64, f64, f64, f64) {
        (
            self.lo.0.midpoint(self.hi.0),
            self.lo.1.midpoint(self.hi.1),
            self.hi.0 - self.lo.0,
            self.hi.1 - self.lo.1,
        )
    }
}

/// `sqrt(w·h)` of the silhouette's box at 1 m range with the EVK4's 12 mm lens, for a typical
/// elevation: what [`crate::motion::MotionPlan`] uses to choose ranges for a size class.
#[must_use]
pub fn side_at_1m_px(focal_px: f64) -> f64 {
    let s = Silhouette {
        center_px: (0.0, 0.0),
        scale_px_per_m: focal_px,
        roll_rad: 0.0,
        sin_elevation: 14f64.to_radians().sin(),
        time_s: 0.0,
        rotor_phase: [0.0; 4],
    };
    let (_, _, w, h) = s.bounding_box();
    (w * h).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn silhouette(scale: f64, roll: f64, t: f64) -> Silhouette {
        Silhouette {
            center_px: (400.3, 250.7),
            scale_px_per_m: scale,
            roll_rad: roll,
            sin_elevation: 0.25,
            time_s: t,
            rotor_phase: [0.1, 1.0, 2.0, 3.0],
        }
    }

    /// The box of pixels whose geometric coverage reaches one half.
    fn mask_box(s: &Silhouette) -> (f64, f64, f64, f64) {
        let (cx, cy, w, h) = s.bounding_box();
        let (mut lo, mut hi) = (
            (f64::INFINITY, f64::INFINITY),
            (f64::NEG_INFINITY, f64::NEG_INFINITY),
        );
        for y in (cy - h).floor() as i64..(cy + h).ceil() as i64 {
            for x in (cx - w).floor() as i64..(cx + w).ceil() as i64 {
                let c = s.coverage((x as f64 + 0.5, y as f64 + 0.5), false);
                if c.shape >= 0.5 {
                    lo = (lo.0.min(x as f64), lo.1.min(y as f64));
                    hi = (hi.0.max(x as f64 + 1.0), hi.1.max(y as f64 + 1.0));
                }
            }
        }
        (
            lo.0.midpoint(hi.0),
            lo.1.midpoint(hi.1),
            hi.0 - lo.0,
            hi.1 - lo.1,
        )
    }

    #[test]
    fn analytic_box_matches_the_rendered_mask() {
        for (scale, roll, t) in [
            (150.0, 0.0, 0.0),
            (80.0, 0.3, 0.0013),
            (300.0, -0.4, 0.0071),
            (40.0, 0.1, 0.5),
        ] {
            let s = silhouette(scale, roll, t);
            let truth = s.bounding_box();
            let mask = mask_box(&s);
            for (a, b) in [
                (truth.0, mask.0),
                (truth.1, mask.1),
                (truth.2, mask.2),
                (truth.3, mask.3),
            ] {
                assert!(
                    (a - b).abs() <= 1.0,
                    "scale {scale} roll {roll}: truth {truth:?} mask {mask:?}"
                );
            }
        }
    }

    #[test]
    fn blades_flicker_within_a_rotation() {
        // Over one revolution, a point on the blade circle is covered by a blade at some render
        // times and only by the faint blurred disc at others.
        let hub_px = silhouette(200.0, 0.0, 0.0).to_sensor(silhouette(200.0, 0.0, 0.0).hubs()[1]);
        let probe = (hub_px.0 + 0.08 * 200.0, hub_px.1);
        let opacities: Vec<f64> = (0..20)
            .map(|k| {
                silhouette(200.0, 0.0, f64::from(k) / (20.0 * ROTOR_HZ))
                    .coverage(probe, false)
                    .opacity
            })
            .collect();
        let (lo, hi) = opacities
            .iter()
            .fold((1.0f64, 0.0f64), |(lo, hi), &o| (lo.min(o), hi.max(o)));
        assert!(hi - lo > 0.3, "opacities {opacities:?}");
        assert!(lo >= DISC_OPACITY - 1e-9, "the disc stays faintly visible");
    }

    #[test]
    fn typical_side_is_about_a_third_of_a_metre() {
        let side = side_at_1m_px(2469.0) / 2469.0;
        assert!((0.2..0.45).contains(&side), "{side} m");
    }
}
