//! Every parameter of the tracker, with its unit and default, and the ablation switches of the
//! paper's Table "Ablation" (without Kalman, without direction estimation, without correction,
//! and "Origin": plain FFT matching with none of the three).
//!
//! The paper gives `λ` for the annotator but no number for most tracker thresholds; the defaults
//! here are this project's choices, measured on the synthetic suite (see the closing notes).

mod check;
mod ego_motion;
mod evidence;
mod fast_path;
mod identity;
mod kalman;
mod slow_path;
mod speed;

pub use ego_motion::{EgoMotionConfig, EgoMotionSource};
pub use evidence::EvidenceConfig;
pub use fast_path::{DirectionMethod, FastPathConfig, Refinement, SpectralWindow};
pub use identity::IdentityConfig;
pub use kalman::{KalmanConfig, MotionModel};
pub use slow_path::{DetectionMode, MAX_EXTRAPOLATION_POSITIONS, SlowPathConfig, TemplateReseed};
pub use speed::SpeedConfig;
pub(crate) use speed::{SpeedAdapted, deblurred};

use crate::error::ConfigError;

/// The source text of each configuration type, by TOML section of [`TrackerConfig`]:
/// `(section, type name, the source file that defines the type)`, the root (`""`,
/// `TrackerConfig`) first. Tools that print the defaults with every field's doc comment read
/// the comments from here (`aeuav-cli config defaults`), so the text is the types' own and
/// cannot drift from them; it lives in this crate because `cargo publish` packages each crate
/// alone (another crate cannot `include_str!` these files).
pub const SECTION_SOURCES: [(&str, &str, &str); 9] = [
    ("", "TrackerConfig", include_str!("mod.rs")),
    ("kalman", "KalmanConfig", include_str!("kalman.rs")),
    ("fast_path", "FastPathConfig", include_str!("fast_path.rs")),
    ("slow_path", "SlowPathConfig", include_str!("slow_path.rs")),
    (
        "ego_motion",
        "EgoMotionConfig",
        include_str!("ego_motion.rs"),
    ),
    ("evidence", "EvidenceConfig", include_str!("evidence.rs")),
    ("speed", "SpeedConfig", include_str!("speed.rs")),
    ("identity", "IdentityConfig", include_str!("identity.rs")),
    ("ablation", "Ablation", include_str!("mod.rs")),
];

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
    /// Periodic detection-based correction (the slow pathway). Default on.
    pub correction: bool,
    /// Event filtering (repeated and reactivated events). Default on.
    pub event_filter: bool,
    /// Ego-motion: events that move with the background set aside (the ego-motion stage).
    /// This project's addition. Default on.
    pub ego_motion: bool,
    /// Drift awareness: measurements refused below the contrast (and, until the track is
    /// established, below the density ratio), the calibrated confidence,
    /// the box from the target's events, the widening search while not tracking (the evidence
    /// stage). This project's addition. Default on.
    pub drift_awareness: bool,
    /// Speed adaptation: the window, the process noise and the search reach follow the
    /// target's measured speed (the `speed` section). This project's addition. Default on.
    pub speed_adaptation: bool,
    /// Identity: a fast-pathway measurement the motion model cannot explain is sought again
    /// from the prediction or refused (the `identity` section). This project's addition.
    /// Default on.
    pub identity: bool,
}

impl Default for Ablation {
    fn default() -> Self {
        Self {
            kalman: true,
            direction: true,
            correction: true,
            event_filter: true,
            ego_motion: true,
            drift_awareness: true,
            speed_adaptation: true,
            identity: true,
        }
    }
}

/// The whole configuration: one section per stage and the ablation switches. Every number has
/// a unit in its name or doc and a default; [`TrackerConfig::validate`] (which
/// [`crate::Tracker::new`] calls) names the first one out of range.
///
/// # Examples
/// ```
/// use fsft_core::{ConfigError, TrackerConfig, Variant};
///
/// let mut config = TrackerConfig::variant(Variant::WithoutCorrection);
/// config.fast_path.window_micros = 20_000;
/// assert!(config.validate().is_ok() && !config.ablation.correction);
///
/// config.fast_path.match_threshold = 2.0;
/// let Err(ConfigError::OutOfRange { name, .. }) = config.validate() else { panic!() };
/// assert_eq!(name, "fast_path.match_threshold");
/// ```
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
    /// The slow pathway.
    pub slow_path: SlowPathConfig,
    /// The ego-motion stage.
    pub ego_motion: EgoMotionConfig,
    /// Drift awareness and the box from the target's events.
    pub evidence: EvidenceConfig,
    /// The window, process noise and reach that follow the target's speed.
    pub speed: SpeedConfig,
    /// The gate that keeps the target's identity through a crossing.
    pub identity: IdentityConfig,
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
    /// No ego-motion stage.
    WithoutEgoMotion,
    /// No drift awareness.
    WithoutDriftAwareness,
    /// No speed adaptation (the constant window, process noise and reach).
    WithoutSpeedAdaptation,
    /// No identity gate.
    WithoutIdentity,
    /// The paper's method as its text gives it: every departure of this project off (see
    /// [`TrackerConfig::paper`]).
    Paper,
}

impl Variant {
    /// Every variant: the paper's table order, then this project's components.
    pub const ALL: [Self; 10] = [
        Self::Full,
        Self::WithoutDirection,
        Self::WithoutKalman,
        Self::WithoutCorrection,
        Self::Origin,
        Self::WithoutEgoMotion,
        Self::WithoutDriftAwareness,
        Self::WithoutSpeedAdaptation,
        Self::WithoutIdentity,
        Self::Paper,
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
            Self::WithoutEgoMotion => "without-ego-motion",
            Self::WithoutDriftAwareness => "without-drift-awareness",
            Self::WithoutSpeedAdaptation => "without-speed-adaptation",
            Self::WithoutIdentity => "without-identity",
            Self::Paper => "paper",
        }
    }
}

impl std::fmt::Display for Variant {
    /// The variant's [`name`](Self::name).
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// A name that is not a [`Variant`]; its message lists the valid names.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("unknown variant {name:?} (the variants are {})", variant_names())]
pub struct UnknownVariant {
    /// The name given.
    pub name: String,
}

/// Every [`Variant::name`], comma-separated, in [`Variant::ALL`]'s order.
fn variant_names() -> String {
    Variant::ALL.map(Variant::name).join(", ")
}

impl std::str::FromStr for Variant {
    type Err = UnknownVariant;

    /// The variant of its [`name`](Self::name) (exactly: kebab-case, lower case). The one
    /// lookup of a variant by name: the CLI's `--variant` and pyfsft's `TrackerConfig(name)`.
    ///
    /// # Examples
    ///
    /// ```
    /// use fsft_core::Variant;
    /// assert_eq!("without-kalman".parse(), Ok(Variant::WithoutKalman));
    /// let err = "no-kalman".parse::<Variant>().unwrap_err();
    /// assert!(err.to_string().contains("full, without-direction, without-kalman"));
    /// ```
    fn from_str(name: &str) -> Result<Self, Self::Err> {
        Self::ALL
            .into_iter()
            .find(|v| v.name() == name)
            .ok_or_else(|| UnknownVariant {
                name: name.to_owned(),
            })
    }
}

impl TrackerConfig {
    /// The defaults with the components of `variant` switched off.
    #[must_use]
    pub fn variant(variant: Variant) -> Self {
        Self::default().with_variant(variant)
    }

    /// The paper's FSFT as its text describes it: the one-plane normal-flow direction, a cone
    /// of half the disc (90° half-angle: "reduces the search area by approximately 50 %"), the
    /// plain magnitude spectrum (no Hann window) and no mean-shift refinement; a valid
    /// detection resets the Kalman state, sets the target's scale and rebuilds the template
    /// ("reset the localization state"); no ego-motion stage, no drift awareness, no speed
    /// adaptation and no identity gate. What stays of this project: the event filter
    /// (the paper's, after eFFT), the adaptive search radius, and the detection mode chosen
    /// over the first two activations (the paper chooses it "based on initial template
    /// characteristics" and does not say how).
    #[must_use]
    pub fn paper() -> Self {
        Self::default().with_variant(Variant::Paper)
    }

    /// This configuration with `variant` applied: its component switched off (the others
    /// stay as they are), or for [`Variant::Paper`] every departure from the paper undone.
    #[must_use]
    pub fn with_variant(mut self, variant: Variant) -> Self {
        let a = &mut self.ablation;
        match variant {
            Variant::Full => {}
            Variant::WithoutKalman => a.kalman = false,
            Variant::WithoutDirection => a.direction = false,
            Variant::WithoutCorrection => a.correction = false,
            Variant::Origin => (a.kalman, a.direction, a.correction) = (false, false, false),
            Variant::WithoutEgoMotion => a.ego_motion = false,
            Variant::WithoutDriftAwareness => a.drift_awareness = false,
            Variant::WithoutSpeedAdaptation => a.speed_adaptation = false,
            Variant::WithoutIdentity => a.identity = false,
            Variant::Paper => {
                a.ego_motion = false;
                a.drift_awareness = false;
                a.speed_adaptation = false;
                a.identity = false;
                let f = &mut self.fast_path;
                f.direction_method = DirectionMethod::Plane;
                f.cone_half_angle_deg = 90.0;
                f.spectral_window = SpectralWindow::None;
                f.refinement = Refinement::None;
                self.slow_path.reset_velocity = true;
                self.slow_path.reseed_template = TemplateReseed::Always;
                self.slow_path.scale_learning_rate = 1.0;
            }
        }
        self
    }

    /// The largest search radius the fast pathway can use, px: `fast_path.max_search_radius_px`,
    /// or `speed.max_reach_px` when the speed adaptation runs and reaches further.
    #[must_use]
    pub fn max_search_radius_px(&self) -> f32 {
        let base = self.fast_path.max_search_radius_px;
        if self.ablation.speed_adaptation {
            base.max(self.speed.max_reach_px)
        } else {
            base
        }
    }

    /// Checks every number.
    ///
    /// # Errors
    /// The first parameter that is not finite or out of its range, named.
    pub fn validate(&self) -> Result<(), ConfigError> {
        self.kalman.validate()?;
        self.fast_path.validate()?;
        self.slow_path.validate()?;
        self.ego_motion.validate()?;
        self.evidence.validate()?;
        self.speed.validate()?;
        self.identity.validate()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_variant_parses_from_its_display_name() {
        for v in Variant::ALL {
            assert_eq!(v.to_string(), v.name());
            assert_eq!(v.to_string().parse::<Variant>(), Ok(v));
        }
    }

    #[test]
    fn an_unknown_variant_name_is_an_error_listing_every_name() {
        let err = "Without-Kalman".parse::<Variant>().unwrap_err();
        assert_eq!(err.name, "Without-Kalman");
        let message = err.to_string();
        for v in Variant::ALL {
            assert!(message.contains(v.name()), "{message}");
        }
        assert!(
            message.starts_with("unknown variant \"Without-Kalman\""),
            "{message}"
        );
    }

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
