//! How the fast pathway follows the target's speed: the window's length, the Kalman filter's
//! process noise and the search's reach, from the measured speed and the packet rate instead of
//! constants.
//!
//! A target that crosses its own size in a couple of milliseconds (a close pass, a tight turn,
//! a spinning object) smears over several times its size in the 12 ms window, its centroid lags
//! by `speed × window / 2`, and its turns (10⁵–10⁶ px/s²) are far outside what a 1,500 px/s²
//! white-noise model expects. None of this is in the paper; each default is this project's,
//! chosen on the fast suite of seed 1 and reported on seed 2 (docs/BENCHMARKS.md, "Fast
//! targets").
//!
//! The speed `s` is the larger of the Kalman velocity's magnitude and the velocity of the
//! events near the target on the previous packet: the slope of their positions on their times
//! (every edge of a target of constant shape moves at its velocity, so the slope is the
//! target's velocity whatever the shape; noise pulls it towards zero; a slope within three
//! standard errors of zero is not used). It is there from the first packet, before the filter
//! has learnt the velocity (a target already fast then starts with the filter at that
//! velocity); once the template is built it counts up to `max_event_speed_ratio` times the
//! Kalman speed, so another object passing through the neighbourhood cannot pass for speed
//! (unless the last packet's neighbourhood held nothing but the target's blob: a lone target
//! that speeds up is measured by its own events). Then, per packet of length `dt`:
//! - window `W = clamp(blur · side / s, min_window, fast_path.window_micros)`, with `side` the
//!   box's larger side: the window holds at most `blur` box sides of motion;
//! - acceleration noise `σ_a = max(kalman.acceleration_std_px_per_s2, s² / R)`: a target at
//!   speed `s` turning on a radius down to `R` px accelerates by up to `s² / R` (with the
//!   default 100 px, targets below 390 px/s keep the base noise; `ω · s` with a turn rate was
//!   tried first and cost the plain suite 4 points of SR-AUC, every target's noise raised);
//! - with the window shortened, a search radius of at least `reach · s · dt` (the Kalman radius
//!   `r0 + α·tr(P_xy)` shrinks to a few px at a kHz whatever the speed), its cap raised to hold
//!   it, up to `max_reach_px` (which sizes the buffers).
//!
//! Before the template is first built, a target already fast enough for a shorter window gets
//! it, and the Kalman filter starts at the events' velocity. The slow pathway's accumulation and
//! time-surface decay shrink with the window (a 20 ms accumulation smears such a target over
//! ten times its size), and its ROI with them: it covers the motion over the accumulation used.
//!
//! The sizes measured from events (the extent of the window's events, the slow pathway's
//! detection box) grow with the motion over their span `T`: `|v_x|·T` more columns and
//! `|v_y|·T` more rows, up to half a box side at the window the speed gives. While the window
//! is shortened, the extent is measured over a window grown by that blur, and
//! `blur_correction` of it is taken off both
//! (`T` is the window for the extent, and for the detection the age of its recent events,
//! `τ·ln(1/binarize_threshold)` within the accumulation).
//!
//! A slow target (`blur · side / s` above the window and `s² / R` below the base noise) is
//! tracked as without this stage.

use super::check::{in_range, positive};
use crate::error::ConfigError;

/// The speed-adaptive window, process noise and reach.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(default, deny_unknown_fields)
)]
pub struct SpeedConfig {
    /// The window holds at most this many box sides (the larger side) of the target's motion.
    /// Default 0.5.
    pub window_blur_box_sides: f32,
    /// Shortest window, µs. Default 400.
    pub min_window_micros: i64,
    /// `R`: the tightest turn the process noise allows at the target's speed, px
    /// (`σ_a = max(base, s² / R)`). Default 100.
    pub min_turn_radius_px: f32,
    /// The search radius covers at least this many packets of motion at the target's speed.
    /// Default 1.
    pub reach_packets: f32,
    /// Largest search radius the speed can give, px (sizes the region buffers). Default 64.
    pub max_reach_px: f32,
    /// Once the template is built, the events' speed counts up to this many times the Kalman
    /// speed. Another object's events entering the target's neighbourhood during a packet
    /// shift the events' mean position with time, a slope of its offset over the packet
    /// (1,600 px/s for a look-alike 26 px away at 60 Hz), which would inflate the process noise
    /// and open the search and the identity gate to it. With the identity gate, not applied
    /// after a packet whose neighbourhood held nothing but the target's blob, no larger than
    /// its box and blur (a lone target that speeds up). Default 4.
    pub max_event_speed_ratio: f32,
    /// The share of the target's motion over their time span taken off the sizes measured
    /// from events (the extent of the window's events, the slow pathway's detection): a target
    /// moving at `v` smears over `|v_x|·T` more columns and `|v_y|·T` more rows in a span of
    /// `T`, so its box grew by that with the speed (by half its larger side at the window the
    /// speed gives). Only while the speed shortens the window. 0 keeps the measured sizes;
    /// 1 takes off all of it. Never below half the measured size. Default 0.5 (by day the box
    /// then follows the truth's size; a night target's lights spread less than its body's box
    /// and lose by it: docs/BENCHMARKS.md, "Fast targets").
    pub blur_correction: f32,
}

impl Default for SpeedConfig {
    fn default() -> Self {
        Self {
            window_blur_box_sides: 0.5,
            min_window_micros: 400,
            min_turn_radius_px: 100.0,
            reach_packets: 1.0,
            max_reach_px: 64.0,
            max_event_speed_ratio: 4.0,
            blur_correction: 0.5,
        }
    }
}

/// A size measured from events smeared by `blur` px along each axis, less `correction` of the
/// blur, and never below half the measured size.
#[must_use]
pub(crate) fn deblurred(size: (f32, f32), blur: (f32, f32), correction: f32) -> (f32, f32) {
    let less = |side: f32, blur: f32| {
        let blur = correction * blur.max(0.0);
        if blur.is_finite() {
            (side - blur).max(MIN_DEBLURRED_SHARE * side)
        } else {
            side
        }
    };
    (less(size.0, blur.0), less(size.1, blur.1))
}

/// The blur correction keeps at least this share of a measured size.
const MIN_DEBLURRED_SHARE: f32 = 0.5;

/// What the speed gives one packet (see the module docs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct SpeedAdapted {
    /// The window, µs.
    pub window_micros: i64,
    /// The acceleration (or jerk, for the constant-acceleration model: scaled alike) noise.
    pub noise_scale: f32,
    /// The search radius floor, px.
    pub min_radius_px: f32,
    /// The search radius cap, px.
    pub max_radius_px: f32,
}

impl SpeedConfig {
    /// The window, the process-noise scale (`σ_a / base`, at least 1) and the search radius's
    /// floor and cap
    /// for a target of larger side `side_px` moving at `speed_px_per_sec`, over a packet of
    /// `dt_secs`; `window_micros`, `base_noise` and `base_radius_px` are the constant ones.
    #[must_use]
    pub(crate) fn adapt(
        &self,
        speed_px_per_sec: f32,
        side_px: f32,
        dt_secs: f32,
        (window_micros, base_noise, base_radius_px): (i64, f32, f32),
    ) -> SpeedAdapted {
        let s = if speed_px_per_sec.is_finite() {
            speed_px_per_sec.max(0.0)
        } else {
            0.0
        };
        let blur_micros = f64::from(self.window_blur_box_sides * side_px) / f64::from(s) * 1e6;
        let lo = self.min_window_micros.min(window_micros);
        let window = if blur_micros.is_finite() && blur_micros < window_micros as f64 {
            (blur_micros as i64).clamp(lo, window_micros)
        } else {
            window_micros
        };
        let noise_scale = (s * s / self.min_turn_radius_px / base_noise).max(1.0);
        let reach = if window < window_micros {
            (self.reach_packets * s * dt_secs.max(0.0)).min(self.max_reach_px)
        } else {
            0.0
        };
        SpeedAdapted {
            window_micros: window,
            noise_scale: if noise_scale.is_finite() {
                noise_scale
            } else {
                1.0
            },
            min_radius_px: reach,
            max_radius_px: reach.max(base_radius_px),
        }
    }

    /// Checks every number.
    ///
    /// # Errors
    /// The first parameter out of range, named.
    pub fn validate(&self) -> Result<(), ConfigError> {
        positive("speed.window_blur_box_sides", self.window_blur_box_sides)?;
        positive("speed.min_turn_radius_px", self.min_turn_radius_px)?;
        positive("speed.reach_packets", self.reach_packets)?;
        positive("speed.max_reach_px", self.max_reach_px)?;
        positive("speed.max_event_speed_ratio", self.max_event_speed_ratio)?;
        in_range("speed.blur_correction", self.blur_correction, 0.0, 1.0)?;
        if self.max_reach_px > 512.0 {
            return Err(ConfigError::OutOfRange {
                name: "speed.max_reach_px",
                value: f64::from(self.max_reach_px),
                min: 0.0,
                max: 512.0,
            });
        }
        if self.min_window_micros <= 0 {
            return Err(ConfigError::OutOfRange {
                name: "speed.min_window_micros",
                value: self.min_window_micros as f64,
                min: 1.0,
                max: f64::INFINITY,
            });
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const BASE: (i64, f32, f32) = (12_000, 1500.0, 32.0);

    #[test]
    fn the_blur_comes_off_each_axis() {
        assert_eq!(deblurred((30.0, 12.0), (10.0, 2.0), 1.0), (20.0, 10.0));
        assert_eq!(deblurred((30.0, 12.0), (10.0, 2.0), 0.5), (25.0, 11.0));
        assert_eq!(deblurred((30.0, 12.0), (10.0, 2.0), 0.0), (30.0, 12.0));
        // Never below half the measured size; a non-finite blur changes nothing.
        assert_eq!(deblurred((30.0, 12.0), (1e6, 0.0), 1.0), (15.0, 12.0));
        assert_eq!(deblurred((30.0, 12.0), (f32::NAN, 0.0), 1.0), (30.0, 12.0));
    }

    #[test]
    fn a_slow_target_keeps_the_constants() {
        let a = SpeedConfig::default().adapt(300.0, 20.0, 1.0 / 60.0, BASE);
        assert_eq!(
            a,
            SpeedAdapted {
                window_micros: 12_000,
                noise_scale: 1.0,
                min_radius_px: 0.0,
                max_radius_px: 32.0
            }
        );
        let still = SpeedConfig::default().adapt(0.0, 20.0, 1.0 / 60.0, BASE);
        assert_eq!(still.window_micros, 12_000);
        let nan = SpeedConfig::default().adapt(f32::NAN, 20.0, 1.0 / 60.0, BASE);
        assert_eq!(nan, still);
    }

    #[test]
    fn a_fast_target_gets_a_short_window_more_noise_and_reach() {
        // 10,000 px/s, 12 px across, at 1 kHz: half a side of motion is 0.6 ms.
        let a = SpeedConfig::default().adapt(10_000.0, 12.0, 1e-3, BASE);
        assert_eq!(a.window_micros, 600);
        assert!((a.noise_scale - 10_000.0 * 10_000.0 / 100.0 / 1500.0).abs() < 1e-2);
        assert_eq!((a.min_radius_px, a.max_radius_px), (10.0, 32.0));
        let slow_rate = SpeedConfig::default().adapt(10_000.0, 12.0, 1.0 / 100.0, BASE);
        assert!(
            (slow_rate.max_radius_px - 64.0).abs() < 1e-6,
            "100 px capped at max_reach_px"
        );
        let faster = SpeedConfig::default().adapt(50_000.0, 12.0, 1e-3, BASE);
        assert_eq!(faster.window_micros, 400, "the shortest window");
    }

    #[test]
    fn bad_numbers_are_named() {
        let nan = SpeedConfig {
            min_turn_radius_px: f32::NAN,
            ..SpeedConfig::default()
        };
        assert!(
            nan.validate()
                .unwrap_err()
                .to_string()
                .contains("speed.min_turn_radius_px")
        );
        let far = SpeedConfig {
            max_reach_px: 1e9,
            ..SpeedConfig::default()
        };
        assert!(far.validate().is_err());
        let instant = SpeedConfig {
            min_window_micros: 0,
            ..SpeedConfig::default()
        };
        assert!(instant.validate().is_err());
    }
}
