//! The ego-motion stage's parameters: where the background's image motion comes from (the
//! observer's IMU, or the events themselves) and how events that move with it are set aside.
//!
//! None of these numbers is in the paper (it names dense ego-motion events as the low
//! signal-to-noise case and leaves it there); each default is this project's, measured on the
//! training suites (seeds 1 and 3) and reported on suites it was not chosen on
//! (docs/BENCHMARKS.md, "Ego-motion").

use super::check::{count_in, in_range, positive};
use crate::error::ConfigError;

/// Where the background's image velocity comes from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(rename_all = "kebab-case")
)]
pub enum EgoMotionSource {
    /// The IMU's rotation when its samples cover the packet, else the events.
    Auto,
    /// Only the IMU's rotation (no compensation on packets it does not cover).
    Imu,
    /// Only the events' own estimate (an IMU, when given, is ignored).
    Events,
}

/// The ego-motion stage.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(default, deny_unknown_fields)
)]
pub struct EgoMotionConfig {
    /// Where the background's image velocity comes from. Default auto.
    pub source: EgoMotionSource,
    /// How far upstream along the background's motion the consistency test looks, px: an event
    /// moves with the background when the pixel this far upstream fired about
    /// `upstream_px / speed` earlier. Default 2.
    pub upstream_px: f32,
    /// The range of that age, in units of `upstream_px / speed`, that counts as moving with the
    /// background: `[lo, hi)`. Default (0.5, 2).
    pub age_ratio_range: (f32, f32),
    /// Below this background speed no event is set aside (the camera barely turns; the
    /// background then makes few events), px/s. Default 20.
    pub min_speed_px_per_sec: f32,
    /// Events are set aside only where the background makes them: when the events around the
    /// target that move with it (outside the box grown by `exclusion_box_scale`) reached this
    /// density on the previous packet, events per px per second. Over an open sky the target's
    /// own events can move with the background (a target the camera follows); they are kept.
    /// Default 0.5.
    pub min_clutter_events_per_px_per_sec: f32,
    /// The box grown by this factor is left out of the event-only estimate and of the clutter
    /// density. Default 1.5.
    pub exclusion_box_scale: f32,
    /// Time-surface gradient samples the event-only estimate takes per packet at most (an even
    /// subsample past it). Default 4096.
    pub max_samples: usize,
    /// Samples below which the event-only estimate is not made (the previous one is dropped).
    /// Default 200.
    pub min_samples: usize,
    /// A neighbour's latest event older than this does not enter a gradient, µs. Default 30 000.
    pub max_gradient_age_micros: i64,
    /// Residual of `g·v = 1` past which a sample's weight falls off (Huber), dimensionless.
    /// Default 0.5.
    pub huber_threshold: f32,
    /// Reweighted least-squares iterations of the event-only estimate. Default 4.
    pub iterations: usize,
    /// Estimates faster than this are refused, px/s. Default 5000.
    pub max_speed_px_per_sec: f32,
    /// Whether the Kalman prediction moves with the background (its velocity is then the
    /// target's relative to the background, and a coasting target keeps its place on the
    /// sensor). Default off (measured: docs/BENCHMARKS.md).
    pub compensate_prediction: bool,
}

impl Default for EgoMotionConfig {
    fn default() -> Self {
        Self {
            source: EgoMotionSource::Auto,
            upstream_px: 2.0,
            age_ratio_range: (0.5, 2.0),
            min_speed_px_per_sec: 20.0,
            min_clutter_events_per_px_per_sec: 0.5,
            exclusion_box_scale: 1.5,
            max_samples: 4096,
            min_samples: 200,
            max_gradient_age_micros: 30_000,
            huber_threshold: 0.5,
            iterations: 4,
            max_speed_px_per_sec: 5000.0,
            compensate_prediction: false,
        }
    }
}

impl EgoMotionConfig {
    /// Checks every number.
    ///
    /// # Errors
    /// The first parameter out of range, named.
    pub fn validate(&self) -> Result<(), ConfigError> {
        in_range("ego_motion.upstream_px", self.upstream_px, 1.0, 16.0)?;
        let (lo, hi) = self.age_ratio_range;
        in_range("ego_motion.age_ratio_range.0", lo, 0.0, 100.0)?;
        in_range("ego_motion.age_ratio_range.1", hi, 0.0, 100.0)?;
        if lo >= hi {
            return Err(ConfigError::Inconsistent {
                detail: "ego_motion.age_ratio_range must be increasing",
            });
        }
        positive("ego_motion.min_speed_px_per_sec", self.min_speed_px_per_sec)?;
        in_range(
            "ego_motion.min_clutter_events_per_px_per_sec",
            self.min_clutter_events_per_px_per_sec,
            0.0,
            1e6,
        )?;
        in_range(
            "ego_motion.exclusion_box_scale",
            self.exclusion_box_scale,
            1.0,
            16.0,
        )?;
        count_in("ego_motion.max_samples", self.max_samples, 16, 1 << 20)?;
        count_in(
            "ego_motion.min_samples",
            self.min_samples,
            3,
            self.max_samples,
        )?;
        count_in(
            "ego_motion.max_gradient_age_micros",
            usize::try_from(self.max_gradient_age_micros).unwrap_or(0),
            100,
            10_000_000,
        )?;
        positive("ego_motion.huber_threshold", self.huber_threshold)?;
        count_in("ego_motion.iterations", self.iterations, 1, 32)?;
        in_range(
            "ego_motion.max_speed_px_per_sec",
            self.max_speed_px_per_sec,
            f64::from(self.min_speed_px_per_sec),
            1e6,
        )
    }
}
