//! Every parameter of the tracker, with its unit and default, and the ablation switches of the
//! paper's Table "Ablation" (without Kalman, without direction estimation, without correction,
//! and "Origin": plain FFT matching with none of the three).
//!
//! The paper gives `λ` for the annotator but no number for most tracker thresholds; the defaults
//! here are this project's choices, measured on the synthetic suite (see the closing notes).

use crate::error::ConfigError;

/// The constant-velocity Kalman filter.
#[derive(Clone, Debug, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(default, deny_unknown_fields)
)]
pub struct KalmanConfig {
    /// Initial position standard deviation, px. Default 2.
    pub initial_position_std_px: f32,
    /// Initial velocity standard deviation, px/s. Default 150.
    pub initial_velocity_std_px_per_s: f32,
    /// White-noise acceleration standard deviation, px/s². Default 1500.
    pub acceleration_std_px_per_s2: f32,
    /// Measurement standard deviation, px. Default 2.
    pub measurement_std_px: f32,
}

impl Default for KalmanConfig {
    fn default() -> Self {
        Self {
            initial_position_std_px: 2.0,
            initial_velocity_std_px_per_s: 150.0,
            acceleration_std_px_per_s2: 1500.0,
            measurement_std_px: 2.0,
        }
    }
}

/// Apodisation of patches before the FFT.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(rename_all = "kebab-case")
)]
pub enum SpectralWindow {
    /// No window: the magnitude spectrum is blind to where the target sits in the patch, so
    /// candidates differ only by what enters and leaves the patch.
    None,
    /// Separable Hann window: content at the patch centre weighs most, so the candidate centred on
    /// the target correlates best (this project's choice; the paper names no window).
    Hann,
}

/// How the best candidate's position is refined into the measurement.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(rename_all = "kebab-case")
)]
pub enum Refinement {
    /// The best candidate's centre is the measurement (the paper as written). Magnitude spectra
    /// carry no position, so the measurement is only as fine as the candidate grid and drifts.
    None,
    /// Mean shift from the best candidate: the centroid of the window's on pixels inside a
    /// box-sized window, re-centred a few times. This project's addition; it keeps the fast path
    /// locked. The centroid stands for the middle of the sliding window, so it lags the target by
    /// about `speed × window / 2` (moving it forward by the Kalman velocity was tried: the lead
    /// feeds back into the velocity and overshoots).
    EventCentroid,
}

/// The fast pathway (per-packet frequency-domain localization).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(default, deny_unknown_fields)
)]
pub struct FastPathConfig {
    /// `r0` of `r = r0 + α·tr(P_xy)`, px. Default 4.
    pub search_radius_base_px: f32,
    /// `α`, px per px² of position variance. Default 0.05.
    pub search_radius_gain_per_px: f32,
    /// Largest search radius, px. Default 32.
    pub max_search_radius_px: f32,
    /// Search radius without the Kalman filter (its variance is unknown), px. Default 10.
    pub fixed_search_radius_px: f32,
    /// Cone half-angle `θ` around the motion direction, degrees (90: the forward half disc).
    /// Default 90.
    pub cone_half_angle_deg: f32,
    /// Candidate grid spacing, px (coarsened when the disc would hold more than
    /// `max_candidates`). Default 2.
    pub candidate_step_px: f32,
    /// Most candidates per packet. Default 48.
    pub max_candidates: usize,
    /// Plane-fit confidence below which the Kalman velocity (or no direction) is used. Default 0.3.
    pub min_direction_confidence: f32,
    /// Sliding window of the event representation, µs. Default 12 000.
    pub window_micros: i64,
    /// Patch side over the box's larger side (the patch is then rounded up to a fast FFT size).
    /// Default 1.5.
    pub patch_scale: f32,
    /// Smallest and largest patch side, px. Defaults 16 and 96.
    pub patch_px_range: (usize, usize),
    /// Apodisation. Default Hann.
    pub spectral_window: SpectralWindow,
    /// Measurement refinement. Default event centroid.
    pub refinement: Refinement,
    /// `τ_match`: the best correlation must reach this to count as a measurement. Default 0.3.
    pub match_threshold: f32,
    /// `τ_conf`: above this the template is updated. Default 0.6.
    pub confidence_threshold: f32,
    /// `η`: template learning rate. Default 0.1.
    pub learning_rate: f32,
    /// Events the initial template needs before tracking starts. Default 8.
    pub min_template_events: usize,
    /// Packets without a match after which the target is reported lost. Default 60.
    pub lost_after_packets: u32,
}

impl Default for FastPathConfig {
    fn default() -> Self {
        Self {
            search_radius_base_px: 4.0,
            search_radius_gain_per_px: 0.05,
            max_search_radius_px: 32.0,
            fixed_search_radius_px: 10.0,
            cone_half_angle_deg: 90.0,
            candidate_step_px: 2.0,
            max_candidates: 48,
            min_direction_confidence: 0.3,
            window_micros: 12_000,
            patch_scale: 1.5,
            patch_px_range: (16, 96),
            spectral_window: SpectralWindow::Hann,
            refinement: Refinement::EventCentroid,
            match_threshold: 0.3,
            confidence_threshold: 0.6,
            learning_rate: 0.1,
            min_template_events: 8,
            lost_after_packets: 60,
        }
    }
}

/// Which components run (the paper's ablation).
#[allow(clippy::struct_excessive_bools)] // independent switches, one per component the paper ablates
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(default, deny_unknown_fields)
)]
pub struct Ablation {
    /// Kalman prediction and the adaptive radius. Default on.
    pub kalman: bool,
    /// Normal-flow direction and the forward cone. Default on.
    pub direction: bool,
    /// Periodic detection-based correction (the slow pathway). Default on; the slow pathway
    /// arrives with its issue, until then this switch has no effect.
    pub correction: bool,
    /// Event filtering (repeated and reactivated events). Default on.
    pub event_filter: bool,
}

impl Default for Ablation {
    fn default() -> Self {
        Self {
            kalman: true,
            direction: true,
            correction: true,
            event_filter: true,
        }
    }
}

/// The whole configuration.
#[derive(Clone, Debug, Default, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(default, deny_unknown_fields)
)]
pub struct TrackerConfig {
    /// The Kalman filter.
    pub kalman: KalmanConfig,
    /// The fast pathway.
    pub fast_path: FastPathConfig,
    /// Component switches.
    pub ablation: Ablation,
}

/// The paper's ablation variants, by name.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(rename_all = "kebab-case")
)]
pub enum Variant {
    /// Everything on.
    Full,
    /// No Kalman filter.
    WithoutKalman,
    /// No direction estimation.
    WithoutDirection,
    /// No correction.
    WithoutCorrection,
    /// Plain FFT matching: none of the three.
    Origin,
}

impl Variant {
    /// Every variant, in the paper's table order.
    pub const ALL: [Self; 5] = [
        Self::Full,
        Self::WithoutDirection,
        Self::WithoutKalman,
        Self::WithoutCorrection,
        Self::Origin,
    ];

    /// Kebab-case name.
    #[must_use]
    pub const fn name(self) -> &'static str {
        match self {
            Self::Full => "full",
            Self::WithoutKalman => "without-kalman",
            Self::WithoutDirection => "without-direction",
            Self::WithoutCorrection => "without-correction",
            Self::Origin => "origin",
        }
    }
}

impl TrackerConfig {
    /// The defaults with the components of `variant` switched off.
    #[must_use]
    pub fn variant(variant: Variant) -> Self {
        let mut config = Self::default();
        let a = &mut config.ablation;
        match variant {
            Variant::Full => {}
            Variant::WithoutKalman => a.kalman = false,
            Variant::WithoutDirection => a.direction = false,
            Variant::WithoutCorrection => a.correction = false,
            Variant::Origin => (a.kalman, a.direction, a.correction) = (false, false, false),
        }
        config
    }

    /// Checks every number.
    ///
    /// # Errors
    /// The first parameter that is not finite or out of its range, named.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let k = &self.kalman;
        let f = &self.fast_path;
        positive("kalman.initial_position_std_px", k.initial_position_std_px)?;
        positive(
            "kalman.initial_velocity_std_px_per_s",
            k.initial_velocity_std_px_per_s,
        )?;
        positive(
            "kalman.acceleration_std_px_per_s2",
            k.acceleration_std_px_per_s2,
        )?;
        positive("kalman.measurement_std_px", k.measurement_std_px)?;
        positive("fast_path.search_radius_base_px", f.search_radius_base_px)?;
        non_negative(
            "fast_path.search_radius_gain_per_px",
            f.search_radius_gain_per_px,
        )?;
        positive("fast_path.max_search_radius_px", f.max_search_radius_px)?;
        positive("fast_path.fixed_search_radius_px", f.fixed_search_radius_px)?;
        positive("fast_path.candidate_step_px", f.candidate_step_px)?;
        positive("fast_path.patch_scale", f.patch_scale)?;
        in_range(
            "fast_path.cone_half_angle_deg",
            f.cone_half_angle_deg,
            0.0,
            180.0,
        )?;
        in_range(
            "fast_path.min_direction_confidence",
            f.min_direction_confidence,
            0.0,
            1.0,
        )?;
        in_range("fast_path.match_threshold", f.match_threshold, -1.0, 1.0)?;
        in_range(
            "fast_path.confidence_threshold",
            f.confidence_threshold,
            -1.0,
            1.0,
        )?;
        if !(f.learning_rate.is_finite() && f.learning_rate > 0.0 && f.learning_rate <= 1.0) {
            return Err(ConfigError::OutOfRange {
                name: "fast_path.learning_rate",
                value: f64::from(f.learning_rate),
                min: 0.0,
                max: 1.0,
            });
        }
        if f.max_search_radius_px < f.search_radius_base_px {
            return Err(ConfigError::Inconsistent {
                detail: "fast_path.max_search_radius_px is below fast_path.search_radius_base_px",
            });
        }
        if f.max_candidates == 0 || f.max_candidates > 4096 {
            return Err(ConfigError::OutOfRange {
                name: "fast_path.max_candidates",
                value: f.max_candidates as f64,
                min: 1.0,
                max: 4096.0,
            });
        }
        if f.window_micros <= 0 {
            return Err(ConfigError::OutOfRange {
                name: "fast_path.window_micros",
                value: f.window_micros as f64,
                min: 1.0,
                max: f64::INFINITY,
            });
        }
        let (lo, hi) = f.patch_px_range;
        if lo < 4 || hi < lo || hi > 512 {
            return Err(ConfigError::Inconsistent {
                detail: "fast_path.patch_px_range must satisfy 4 <= min <= max <= 512",
            });
        }
        Ok(())
    }
}

fn positive(name: &'static str, value: f32) -> Result<(), ConfigError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(ConfigError::OutOfRange {
            name,
            value: f64::from(value),
            min: 0.0,
            max: f64::INFINITY,
        })
    }
}

fn non_negative(name: &'static str, value: f32) -> Result<(), ConfigError> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(ConfigError::OutOfRange {
            name,
            value: f64::from(value),
            min: 0.0,
            max: f64::INFINITY,
        })
    }
}

fn in_range(name: &'static str, value: f32, min: f64, max: f64) -> Result<(), ConfigError> {
    let v = f64::from(value);
    if value.is_finite() && v >= min && v <= max {
        Ok(())
    } else {
        Err(ConfigError::OutOfRange {
            name,
            value: v,
            min,
            max,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_validate_and_nan_is_refused() {
        assert!(TrackerConfig::default().validate().is_ok());
        let mut c = TrackerConfig::default();
        c.fast_path.match_threshold = f32::NAN;
        let err = c.validate().unwrap_err();
        assert!(
            err.to_string().contains("fast_path.match_threshold"),
            "{err}"
        );
        let mut c = TrackerConfig::default();
        c.fast_path.max_search_radius_px = 1.0;
        assert!(matches!(
            c.validate(),
            Err(ConfigError::Inconsistent { .. })
        ));
    }

    #[test]
    fn origin_switches_off_the_three_components() {
        let a = TrackerConfig::variant(Variant::Origin).ablation;
        assert!(!a.kalman && !a.direction && !a.correction && a.event_filter);
    }
}
