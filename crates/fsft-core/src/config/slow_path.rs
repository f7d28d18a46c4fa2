//! The slow pathway's parameters (the paper's "Periodic Detection-Based Correction").

use super::check::{count_in, in_range, non_negative, positive};
use crate::error::ConfigError;

/// Most positions the ROI's extrapolation can keep (the bound of
/// [`SlowPathConfig::extrapolation_positions`]).
pub const MAX_EXTRAPOLATION_POSITIONS: usize = 64;

/// Which feature set the slow pathway fuses (the paper's "Weighted Feature Fusion").
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(rename_all = "kebab-case")
)]
pub enum DetectionMode {
    /// Chosen over the first two activations: contour mode at the first, density at the
    /// second, and the one whose detection overlapped the box most wins (one detection per
    /// activation, so no packet pays for both); after repeated failures the other mode takes
    /// over.
    Auto,
    /// Night with the target's lights on: density, direction consistency, compactness, gradient.
    Density,
    /// Day, or night with lights off: edge density, contour coherence, gradient, density.
    Contour,
}

/// Whether a valid detection also rebuilds the fast pathway's template at the detected position
/// ([`SlowPathConfig::reseed_template`]).
///
/// In a TOML or JSON configuration: `"always"`, `"fast-targets"` or `"never"`; `true` and
/// `false` (this field's type before it had three values) read as `"always"` and `"never"`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize),
    serde(rename_all = "kebab-case")
)]
pub enum TemplateReseed {
    /// At every valid detection.
    Always,
    /// At a valid detection of a fast target: one whose Kalman speed alone shortens the event
    /// window (see the `speed` section), the test the identity gate and the detection's weight
    /// use. Its appearance changes within milliseconds (a tumble, a close pass), and the
    /// template it learnt is already stale. A slow target keeps the template its matches taught
    /// it; only the Kalman position and the box size take the detection. The Kalman velocity
    /// decays while the target goes unobserved, so a fast target found again after a long coast
    /// may count as slow; without the speed adaptation or the Kalman filter every target counts
    /// as slow (the `w/o speed adaptation`, `w/o Kalman` and `Origin` variants never rebuild).
    FastTargets,
    /// Never: detections move the box and size it, the template learns only from matches.
    Never,
}

#[cfg(feature = "serde")]
impl<'de> serde::Deserialize<'de> for TemplateReseed {
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        struct Visitor;
        impl serde::de::Visitor<'_> for Visitor {
            type Value = TemplateReseed;

            fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str(r#""always", "fast-targets", "never", or a boolean"#)
            }

            fn visit_bool<E: serde::de::Error>(self, v: bool) -> Result<Self::Value, E> {
                Ok(if v {
                    TemplateReseed::Always
                } else {
                    TemplateReseed::Never
                })
            }

            fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<Self::Value, E> {
                match v {
                    "always" => Ok(TemplateReseed::Always),
                    "fast-targets" => Ok(TemplateReseed::FastTargets),
                    "never" => Ok(TemplateReseed::Never),
                    other => Err(E::unknown_variant(
                        other,
                        &["always", "fast-targets", "never"],
                    )),
                }
            }
        }
        deserializer.deserialize_any(Visitor)
    }
}

/// The slow pathway: periodic detection-based drift correction inside a predictive ROI.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(default, deny_unknown_fields)
)]
pub struct SlowPathConfig {
    /// `N`: the pathway runs every this many packets. Default 6 (20 Hz at 120 Hz packets).
    pub interval_packets: u32,
    /// Events younger than this feed the density map and the time surface, µs. Default 20 000.
    pub accumulation_micros: i64,
    /// Events kept for the pathway (a ring over the events near the target), events. Default
    /// 262 144; when a burst overflows it, the accumulation is shorter than asked.
    pub history_capacity: usize,
    /// Most events inside the ROI one activation accumulates, newest first, events. Default
    /// 32 768; past it (a burst, or a large target in a dense scene) the accumulation is
    /// shorter than `accumulation_micros`, and the activation's cost stays bounded.
    pub max_accumulated_events: usize,
    /// Positions the ROI's linear extrapolation fits. Default 8 (2 to 64).
    pub extrapolation_positions: usize,
    /// ROI side over the box's larger side. Default 3.
    pub roi_scale: f32,
    /// Smallest and largest ROI side, px. Defaults 48 and 256.
    pub roi_px_range: (usize, usize),
    /// Largest ROI side an activation works on at one sample per pixel, px. A wider ROI (a
    /// large target, a fast one, or a lost one searched in the largest ROI) is accumulated into
    /// `b × b` pixel blocks, `b = ⌈side / max_roi_samples⌉`, so that one activation's cost is
    /// bounded; the sizes of its operators below (σ, windows) are then in samples. Default 128.
    pub max_roi_samples: usize,
    /// `σ` of the density map's Gaussian, px. Default 1.5.
    pub density_sigma_px: f32,
    /// Decay constant of the time surface `S = exp(−(now − t)/τ)`, µs. Default 10 000.
    pub time_surface_tau_micros: f32,
    /// `τ_g`: gradient confidence mask threshold on `‖∇S‖` (Scharr units: a unit step of `S`
    /// gives 16). Default 2.
    pub gradient_threshold: f32,
    /// `W`: window of the direction consistency's local average, px. Default 5.
    pub consistency_window_px: usize,
    /// Side of the neighbourhood `N` of the spatial compactness's local maximum, px. Default 9.
    pub compactness_window_px: usize,
    /// `ε` of the spatial compactness (density units: smoothed events per pixel). Default 0.01.
    pub compactness_epsilon: f32,
    /// `σ_e` of the edge density's Gaussian, px. Default 1.5.
    pub edge_sigma_px: f32,
    /// Canny thresholds `τ_l`, `τ_h` as fractions of the Scharr response (16·m) to a step of
    /// the median `m` of the time surface over the pixels with events. Defaults 0.15 and 0.35.
    pub canny_fractions: (f32, f32),
    /// The time surface is binarised at this value for the skeleton. Default 0.3.
    pub binarize_threshold: f32,
    /// `λ_c` of the contour coherence `exp(−λ_c |n_nb − 2|)`. Default 0.7.
    pub coherence_decay: f32,
    /// Density-mode weights: density, direction consistency, compactness, gradient.
    /// Default 0.4, 0.3, 0.2, 0.1.
    pub density_weights: [f32; 4],
    /// Contour-mode weights: edge density, contour coherence, gradient, density.
    /// Default 0.4, 0.3, 0.2, 0.1.
    pub contour_weights: [f32; 4],
    /// The fused score is thresholded at this quantile of its ROI values at least. Default 0.9.
    pub score_quantile: f32,
    /// With an expected box, the quantile is raised so that about this many times the box's
    /// area stays above the threshold. Default 1.5.
    pub score_area_factor: f32,
    /// `σ` of the prior on the distance of a component from the ROI centre, box sides.
    /// Default 1.5.
    pub center_prior_box_sides: f32,
    /// A detection's aspect ratio may differ from the box's by at most this factor. Default 2.
    pub max_aspect_change: f32,
    /// A detection's size may be this fraction of the box's to its inverse. Default 0.67.
    pub min_scale_change: f32,
    /// Least compactness (component area over its bounding box area). Default 0.15.
    pub min_compactness: f32,
    /// Rate at which the box size moves towards a valid detection's: the detection's weight
    /// per `scale_learning_reference_micros` of time since the previous activation (per
    /// activation for a fast target). Default 0.15.
    pub scale_learning_rate: f32,
    /// The time `scale_learning_rate` is the weight for, µs. An activation due `t` after the
    /// previous one (or after the first packet's start) gives a slow target's detection the
    /// weight `1 − (1 − scale_learning_rate)^(t / scale_learning_reference_micros)`, so the
    /// box learns a size as fast at every packet rate (activations come every
    /// `interval_packets` packets: twice as often at 120 Hz as at 60). A fast target's
    /// detections (while its Kalman speed shortens the window) keep `scale_learning_rate` per
    /// activation: its size changes with its geometry within milliseconds (a close pass), and
    /// a weight per time left its box behind at 1 kHz. Without the speed adaptation every
    /// target counts as slow here. The weight is therefore not continuous where a target
    /// turns fast (at 1 kHz, 0.02 slow against 0.15 fast; at 30 Hz, 0.48 against 0.15).
    /// 0: `scale_learning_rate` per activation for every target. Default 50 000: the six
    /// packets of 120 Hz, where the weight stays what it was; 0.28 per activation at 60 Hz,
    /// which scored higher than 0.15 on the tuning seed, not resolved (docs/BENCHMARKS.md,
    /// "The packet rate").
    pub scale_learning_reference_micros: i64,
    /// A detection farther than this many box sides from the fast path's estimate is only
    /// taken when the fast path has no match. Default 1.
    pub max_jump_box_sides: f32,
    /// Whether a valid detection also rebuilds the fast path's template at the detected
    /// position: `always`, `fast-targets` or `never` (see [`TemplateReseed`]). Default
    /// `fast-targets`. The paper's detections "reset the localization state"; its preset reads
    /// that as `always`. Measured in docs/BENCHMARKS.md, "The template at a detection".
    pub reseed_template: TemplateReseed,
    /// Whether a valid detection resets the Kalman filter's whole state (velocity to zero, the
    /// initial uncertainties), as the paper says, instead of its position only (the velocity
    /// the fast pathway measured is kept). Default off.
    pub reset_velocity: bool,
    /// Feature set. Default auto.
    pub mode: DetectionMode,
    /// In auto mode, after this many activations in a row without an accepted detection the
    /// pathway switches to the other mode (and back after as many more). Default 5.
    pub mode_recheck_after: u32,
}

impl Default for SlowPathConfig {
    fn default() -> Self {
        Self {
            interval_packets: 6,
            accumulation_micros: 20_000,
            history_capacity: 1 << 18,
            max_accumulated_events: 1 << 15,
            extrapolation_positions: 8,
            roi_scale: 3.0,
            roi_px_range: (48, 256),
            max_roi_samples: 128,
            density_sigma_px: 1.5,
            time_surface_tau_micros: 10_000.0,
            gradient_threshold: 2.0,
            consistency_window_px: 5,
            compactness_window_px: 9,
            compactness_epsilon: 0.01,
            edge_sigma_px: 1.5,
            canny_fractions: (0.15, 0.35),
            binarize_threshold: 0.3,
            coherence_decay: 0.7,
            density_weights: [0.4, 0.3, 0.2, 0.1],
            contour_weights: [0.4, 0.3, 0.2, 0.1],
            score_quantile: 0.9,
            score_area_factor: 1.5,
            center_prior_box_sides: 1.5,
            max_aspect_change: 2.0,
            min_scale_change: 0.67,
            min_compactness: 0.15,
            scale_learning_rate: 0.15,
            scale_learning_reference_micros: 50_000,
            max_jump_box_sides: 1.0,
            reseed_template: TemplateReseed::FastTargets,
            reset_velocity: false,
            mode: DetectionMode::Auto,
            mode_recheck_after: 5,
        }
    }
}

impl SlowPathConfig {
    /// The weight an accepted detection's size takes in the box, `since_micros` after the
    /// previous activation was due: `1 − (1 − scale_learning_rate)^(since / reference)` when
    /// `per_time` (a slow target), `scale_learning_rate` otherwise, with a reference of 0, or
    /// when `since_micros` is not positive. Always within `[0, 1]`.
    #[must_use]
    pub fn detection_weight(&self, since_micros: i64, per_time: bool) -> f32 {
        let rate = self.scale_learning_rate;
        if !per_time || self.scale_learning_reference_micros == 0 || since_micros <= 0 {
            return rate;
        }
        let periods = since_micros as f64 / self.scale_learning_reference_micros as f64;
        let kept = f64::from(1.0 - rate).powf(periods);
        (1.0 - kept).clamp(0.0, 1.0) as f32
    }

    /// Checks every number.
    ///
    /// # Errors
    /// The first parameter out of range, named.
    pub fn validate(&self) -> Result<(), ConfigError> {
        count_in(
            "slow_path.interval_packets",
            self.interval_packets as usize,
            1,
            1 << 20,
        )?;
        if self.accumulation_micros <= 0 {
            return Err(ConfigError::OutOfRange {
                name: "slow_path.accumulation_micros",
                value: self.accumulation_micros as f64,
                min: 1.0,
                max: f64::INFINITY,
            });
        }
        count_in(
            "slow_path.history_capacity",
            self.history_capacity,
            1024,
            1 << 26,
        )?;
        count_in(
            "slow_path.max_accumulated_events",
            self.max_accumulated_events,
            256,
            1 << 26,
        )?;
        count_in(
            "slow_path.extrapolation_positions",
            self.extrapolation_positions,
            2,
            MAX_EXTRAPOLATION_POSITIONS,
        )?;
        positive("slow_path.roi_scale", self.roi_scale)?;
        let (lo, hi) = self.roi_px_range;
        if lo < 16 || hi < lo || hi > 1024 {
            return Err(ConfigError::Inconsistent {
                detail: "slow_path.roi_px_range must satisfy 16 <= min <= max <= 1024",
            });
        }
        count_in("slow_path.max_roi_samples", self.max_roi_samples, 16, 1024)?;
        self.validate_features()
    }

    fn validate_features(&self) -> Result<(), ConfigError> {
        let max_sigma = crate::imgproc::gaussian::MAX_RADIUS as f64 / 3.0;
        in_range(
            "slow_path.density_sigma_px",
            self.density_sigma_px,
            0.0,
            max_sigma,
        )?;
        in_range(
            "slow_path.edge_sigma_px",
            self.edge_sigma_px,
            0.0,
            max_sigma,
        )?;
        positive(
            "slow_path.time_surface_tau_micros",
            self.time_surface_tau_micros,
        )?;
        non_negative("slow_path.gradient_threshold", self.gradient_threshold)?;
        count_in(
            "slow_path.consistency_window_px",
            self.consistency_window_px,
            1,
            63,
        )?;
        count_in(
            "slow_path.compactness_window_px",
            self.compactness_window_px,
            1,
            63,
        )?;
        positive("slow_path.compactness_epsilon", self.compactness_epsilon)?;
        let (low, high) = self.canny_fractions;
        in_range("slow_path.canny_fractions.0", low, 0.0, 1.0)?;
        in_range("slow_path.canny_fractions.1", high, f64::from(low), 1.0)?;
        in_range(
            "slow_path.binarize_threshold",
            self.binarize_threshold,
            0.0,
            1.0,
        )?;
        non_negative("slow_path.coherence_decay", self.coherence_decay)?;
        for (name, weights) in [
            ("slow_path.density_weights", self.density_weights),
            ("slow_path.contour_weights", self.contour_weights),
        ] {
            if weights.iter().any(|w| !w.is_finite() || *w < 0.0)
                || weights.iter().sum::<f32>() <= 0.0
            {
                return Err(ConfigError::Inconsistent {
                    detail: if name.contains("density") {
                        "slow_path.density_weights must be finite, non-negative, not all zero"
                    } else {
                        "slow_path.contour_weights must be finite, non-negative, not all zero"
                    },
                });
            }
        }
        self.validate_selection()
    }

    fn validate_selection(&self) -> Result<(), ConfigError> {
        in_range("slow_path.score_quantile", self.score_quantile, 0.0, 1.0)?;
        positive("slow_path.score_area_factor", self.score_area_factor)?;
        positive(
            "slow_path.center_prior_box_sides",
            self.center_prior_box_sides,
        )?;
        in_range(
            "slow_path.max_aspect_change",
            self.max_aspect_change,
            1.0,
            100.0,
        )?;
        in_range(
            "slow_path.min_scale_change",
            self.min_scale_change,
            0.01,
            1.0,
        )?;
        in_range("slow_path.min_compactness", self.min_compactness, 0.0, 1.0)?;
        in_range(
            "slow_path.scale_learning_rate",
            self.scale_learning_rate,
            0.0,
            1.0,
        )?;
        super::check::span_micros(
            "slow_path.scale_learning_reference_micros",
            self.scale_learning_reference_micros,
        )?;
        positive("slow_path.max_jump_box_sides", self.max_jump_box_sides)?;
        count_in(
            "slow_path.mode_recheck_after",
            self.mode_recheck_after as usize,
            1,
            u32::MAX as usize,
        )?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::SlowPathConfig;

    #[cfg(feature = "serde")]
    #[test]
    fn the_template_reseed_reads_its_names_and_the_booleans_it_once_was() {
        use super::TemplateReseed;
        use serde::Deserialize;
        use serde::de::value::{BoolDeserializer, Error, StrDeserializer, U64Deserializer};
        let name = |v: &str| TemplateReseed::deserialize(StrDeserializer::<Error>::new(v));
        let flag = |v: bool| TemplateReseed::deserialize(BoolDeserializer::<Error>::new(v));
        assert_eq!(name("always").unwrap(), TemplateReseed::Always);
        assert_eq!(name("fast-targets").unwrap(), TemplateReseed::FastTargets);
        assert_eq!(name("never").unwrap(), TemplateReseed::Never);
        assert_eq!(flag(true).unwrap(), TemplateReseed::Always);
        assert_eq!(flag(false).unwrap(), TemplateReseed::Never);
        let err = name("sometimes").unwrap_err().to_string();
        assert!(
            err.contains("sometimes") && err.contains("fast-targets"),
            "{err}"
        );
        let err = TemplateReseed::deserialize(U64Deserializer::<Error>::new(1))
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("invalid type") && err.contains("a boolean"),
            "{err}"
        );
    }

    #[test]
    fn a_detection_weighs_as_much_per_second_at_every_packet_rate() {
        let c = SlowPathConfig::default();
        // At 120 Hz the six packets between activations are the 50 ms reference.
        let at_120 = c.detection_weight(50_000, true);
        assert!((at_120 - c.scale_learning_rate).abs() < 1e-6, "{at_120}");
        // Two activations at 120 Hz leave as much of the old size as one at 60 Hz.
        let at_60 = c.detection_weight(100_000, true);
        let left = (1.0 - at_120) * (1.0 - at_120);
        assert!((left - (1.0 - at_60)).abs() < 1e-6, "{at_60}");
        // Per activation (a fast target, a reference of 0, or no time since the previous
        // activation): the rate itself.
        for (since, per_time, reference) in [
            (50_000, false, 50_000),
            (1_000, true, 0),
            (0, true, 50_000),
            (-5_000, true, 50_000),
        ] {
            let c = SlowPathConfig {
                scale_learning_reference_micros: reference,
                ..c
            };
            let w = c.detection_weight(since, per_time);
            assert!(
                (w - c.scale_learning_rate).abs() < 1e-7,
                "{since} {per_time}: {w}"
            );
        }
        // A rate of 1 (the paper's reset of the scale) stays 1, however long the gap.
        let reset = SlowPathConfig {
            scale_learning_rate: 1.0,
            ..c
        };
        for since in [1, 1_000, i64::MAX] {
            let w = reset.detection_weight(since, true);
            assert!((w - 1.0).abs() < 1e-7, "{since}: {w}");
        }
        // A gap of an hour gives the detection's size, never more.
        let w = c.detection_weight(3_600_000_000, true);
        assert!(w <= 1.0 && w > 0.999, "{w}");
    }
}
