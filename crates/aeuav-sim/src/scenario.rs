//! What a scene is: the factors of the AE-UAV paper's Table "Scenario Distribution" (motion
//! geometry, illumination, trajectory), a background, a target size class, and the challenge tags
//! the evaluation reports by.

use serde::{Deserialize, Serialize};

/// Relative motion of observer and target (the paper's Fig. "Motion geometry patterns").
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum MotionGeometry {
    /// The observer follows the target at a roughly constant range.
    Pursuit,
    /// The target draws away: the range grows and the target shrinks.
    Evasion,
    /// The target approaches: the range falls fast and the target grows.
    HeadOn,
    /// Fast family: repeated close passes, straight legs at high image speed joined by tight
    /// turns (a stadium-shaped image path), while the gimbal slews.
    ClosePass,
    /// Fast family: a tight orbit (an ellipse of a few hundred pixels, nearer on one side), while
    /// the gimbal slews.
    Orbit,
    /// Fast family: a tumbling object spinning on a circle, like the rotating dot of
    /// `expelliarmus/evt2_sample.raw` (≈107 px radius, ≈19 rev/s), while the gimbal slews.
    Tumble,
}

impl MotionGeometry {
    /// The geometries of the standard suite (the paper's three).
    pub const PLAIN: &'static [Self] = &[Self::Pursuit, Self::Evasion, Self::HeadOn];
    /// The fast family ([`crate::motion`]: image speeds of 5,000–15,000 px/s).
    pub const FAST: &'static [Self] = &[Self::ClosePass, Self::Orbit, Self::Tumble];

    /// Whether this is a geometry of the fast family.
    #[must_use]
    pub const fn is_fast(self) -> bool {
        matches!(self, Self::ClosePass | Self::Orbit | Self::Tumble)
    }
}

/// Lighting of the scene.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Illumination {
    /// A dark target on a bright sky.
    Day,
    /// The sun behind the target: a very bright, uneven sky and a black silhouette.
    Backlit,
    /// Night with the target's navigation lights on (small bright LEDs, a strobe).
    NightLightsOn,
    /// Night with the lights off: weak contrast and more sensor noise.
    NightLightsOff,
}

/// What lies behind the target.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Background {
    /// Clear sky: few events besides the target and the sensor's noise.
    Sky,
    /// A skyline of textured buildings with windows and ground: dense ego-motion events.
    Urban,
}

/// The target's manoeuvre.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Trajectory {
    /// A straight line across the view.
    Straight,
    /// A banked turn (the silhouette rolls).
    Turning,
    /// Side-to-side weaving.
    Lateral,
    /// Climbing and descending.
    Vertical,
}

/// Target size classes by `sqrt(w·h)` of the box, in pixels (the paper's statistics section).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SizeClass {
    /// Below 16 px.
    Tiny,
    /// `[16, 32)` px: the most common class in AE-UAV (57.3 %).
    Small,
    /// `[32, 64)` px (40.1 %).
    Medium,
    /// 64 px and above.
    Large,
}

impl SizeClass {
    /// The class of a box of `w × h` pixels.
    #[must_use]
    pub fn of_box(w: f64, h: f64) -> Self {
        let side = (w.max(0.0) * h.max(0.0)).sqrt();
        if side < 16.0 {
            Self::Tiny
        } else if side < 32.0 {
            Self::Small
        } else if side < 64.0 {
            Self::Medium
        } else {
            Self::Large
        }
    }

    /// A representative `sqrt(w·h)` in pixels for the class (its geometric middle; 12 px for tiny,
    /// 80 px for large).
    #[must_use]
    pub fn typical_side_px(self) -> f64 {
        match self {
            Self::Tiny => 12.0,
            Self::Small => 22.6,
            Self::Medium => 45.3,
            Self::Large => 80.0,
        }
    }
}

macro_rules! names {
    ($ty:ty { $($variant:ident => $name:literal),* $(,)? }) => {
        impl $ty {
            /// Every value, in declaration order.
            pub const ALL: &'static [Self] = &[$(Self::$variant),*];

            /// The kebab-case name used on the command line and in files.
            #[must_use]
            pub const fn name(self) -> &'static str {
                match self { $(Self::$variant => $name),* }
            }
        }

        impl std::str::FromStr for $ty {
            type Err = String;

            fn from_str(text: &str) -> Result<Self, String> {
                Self::ALL.iter().copied().find(|v| v.name() == text).ok_or_else(|| {
                    let names: Vec<_> = Self::ALL.iter().map(|v| v.name()).collect();
                    format!("{text:?} is not one of {}", names.join(", "))
                })
            }
        }

        impl std::fmt::Display for $ty {
            fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str(self.name())
            }
        }
    };
}

names!(MotionGeometry {
    Pursuit => "pursuit",
    Evasion => "evasion",
    HeadOn => "head-on",
    ClosePass => "close-pass",
    Orbit => "orbit",
    Tumble => "tumble",
});
names!(Illumination { Day => "day", Backlit => "backlit", NightLightsOn => "night-on", NightLightsOff => "night-off" });
names!(Background { Sky => "sky", Urban => "urban" });
names!(Trajectory { Straight => "straight", Turning => "turning", Lateral => "lateral", Vertical => "vertical" });
names!(SizeClass { Tiny => "tiny", Small => "small", Medium => "medium", Large => "large" });

/// The factors that define one scene.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Scenario {
    /// Relative motion.
    pub geometry: MotionGeometry,
    /// Lighting.
    pub illumination: Illumination,
    /// Background.
    pub background: Background,
    /// Manoeuvre.
    pub trajectory: Trajectory,
    /// The size class at the start of the sequence (evasion shrinks it, head-on grows it).
    pub size: SizeClass,
}

impl Default for Scenario {
    /// Pursuit of a small target in daylight against the sky, turning.
    fn default() -> Self {
        Self {
            geometry: MotionGeometry::Pursuit,
            illumination: Illumination::Day,
            background: Background::Sky,
            trajectory: Trajectory::Turning,
            size: SizeClass::Small,
        }
    }
}
