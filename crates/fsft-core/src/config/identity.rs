//! Identity through a crossing: the fast pathway's measurement must be one the motion model can
//! explain, so a look-alike that comes close does not take the track.
//!
//! The refinement (a mean shift over the on pixels in a window of `patch_scale` box sides)
//! follows whatever mass enters its window. When another drone or a bird passes within a box
//! side of the target, its events join the window; it usually holds more of them than the
//! target (it crosses the sensor while the camera follows the target), and within one packet
//! the measurement jumps onto it. At 60 Hz such a jump is tens of px against a prediction good
//! to a few: far outside what the constant-velocity model's acceleration noise allows.
//!
//! So each measurement is tested against the Kalman prediction: its innovation `ν` (measured
//! minus predicted position) in units of its covariance `S = P_xy + R`, `√(νᵀ S⁻¹ ν)`. Within
//! `gate_sigmas`, or within `gate_floor_box_sides` of the prediction (a floor, so a filter that
//! has grown confident cannot refuse a target's own wobble), it is kept. Beyond it the
//! refinement runs again from the prediction with a window of `reseek_window_box_sides`: the
//! target's own events are there if the prediction holds. Kept when that lands within the
//! gate (the template then does not learn from the packet: its best patch may be the other
//! object's); otherwise the packet coasts. The gate widens by itself while the target is
//! unobserved (`P` grows). Until the target is lost, the slow pathway's detections pass through
//! the same gate around the current estimate; a lost target's detection is a re-acquisition.
//! A target whose Kalman speed alone makes the speed adaptation shorten the window is not
//! gated (the events' speed is not asked: another object entering the neighbourhood during a
//! packet shifts the events' mean position with time, a slope that can pass for speed): it turns
//! faster (10⁵–10⁶ px/s²) than any gate the model gives would allow, and the look-alikes that
//! cross near a target move at hundreds of px/s relative to it.
//!
//! The refinement itself counts only the target's blob: the on pixels connected (over cells of
//! about a sixth of the box side) to the predicted box, so a separate object inside the
//! refinement's window does not pull it; one that touches the target is part of it.
//!
//! Two objects that touch are one blob, and its centroid lies between them. So the nearest
//! other object within `neighbour_reach_box_sides` is followed while it is apart (its position
//! and velocity); when it joins the target's blob, the cells nearer its predicted centre than
//! the target's are not the target's (the fast pathway's `neighbour` module). 0 turns this off.
//!
//! None of this is in the paper; the defaults are this project's, chosen on the crowded suite
//! of seed 1 and reported on seed 2 (docs/BENCHMARKS.md, "Distractors").

use super::check::{non_negative, positive};
use crate::error::ConfigError;

/// The gate on the fast pathway's measurement.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(default, deny_unknown_fields)
)]
pub struct IdentityConfig {
    /// A measurement within this many standard deviations of the innovation is kept
    /// (Mahalanobis distance). Default 4.
    pub gate_sigmas: f32,
    /// A measurement within this many box sides (the larger side) of the prediction is kept
    /// whatever the filter's confidence. Default 0.25.
    pub gate_floor_box_sides: f32,
    /// Window of the refinement run again from the prediction, box sides. Default 1.
    pub reseek_window_box_sides: f32,
    /// How far from the target another object is followed, so the two can be parted when they
    /// touch, box sides (the larger side); 0: not followed. Default 2.
    pub neighbour_reach_box_sides: f32,
}

impl Default for IdentityConfig {
    fn default() -> Self {
        Self {
            gate_sigmas: 4.0,
            gate_floor_box_sides: 0.25,
            reseek_window_box_sides: 1.0,
            neighbour_reach_box_sides: 2.0,
        }
    }
}

impl IdentityConfig {
    pub(crate) fn validate(&self) -> Result<(), ConfigError> {
        positive("identity.gate_sigmas", self.gate_sigmas)?;
        positive("identity.gate_floor_box_sides", self.gate_floor_box_sides)?;
        positive(
            "identity.reseek_window_box_sides",
            self.reseek_window_box_sides,
        )?;
        non_negative(
            "identity.neighbour_reach_box_sides",
            self.neighbour_reach_box_sides,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid_and_each_number_is_checked() {
        assert!(IdentityConfig::default().validate().is_ok());
        for bad in [0.0, -1.0, f32::NAN, f32::INFINITY] {
            let c = IdentityConfig {
                gate_sigmas: bad,
                ..IdentityConfig::default()
            };
            let err = c.validate().unwrap_err().to_string();
            assert!(err.contains("identity.gate_sigmas"), "{err}");
        }
        for bad in [-1.0, f32::NAN, f32::INFINITY] {
            let c = IdentityConfig {
                neighbour_reach_box_sides: bad,
                ..IdentityConfig::default()
            };
            let err = c.validate().unwrap_err().to_string();
            assert!(err.contains("identity.neighbour_reach_box_sides"), "{err}");
        }
        let off = IdentityConfig {
            neighbour_reach_box_sides: 0.0,
            ..IdentityConfig::default()
        };
        assert!(off.validate().is_ok(), "0 turns the following off");
    }
}
