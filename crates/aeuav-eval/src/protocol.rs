//! The conventions of each reference toolkit, made explicit (`../shared/notes/metrics.md` §1.6):
//! whether the first frame's prediction is the truth, which truth is valid, what an invalid truth
//! frame counts as in each curve, and what becomes of NaN or zero-size predictions.

use serde::{Deserialize, Serialize};

/// Which toolkit's conventions to reproduce.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Compat {
    /// Ours: pytracking's truth-validity rules, every sequence weighs the same, the first
    /// frame's prediction is the initial box, and NaN or zero-size predictions are failures
    /// (pytracking raises on NaN and reuses the previous box for zero sizes).
    #[default]
    Aeuav,
    /// got10k's OTB experiment (PyPI 0.1.3): no truth masking; normalized precision as its
    /// LaSOT experiment (truth size clamped to ≥ 1 px, invalid truth excluded).
    Got10k,
    /// pytracking's `extract_results`: truth valid when all four corner values are > 0; invalid
    /// frames miss in success and precision and hit in normalized precision; a zero-size
    /// prediction is replaced by the previous one.
    Pytracking,
    /// pysot-toolkit's OPE benchmark: no first-frame override; invalid truth misses in success
    /// and hits in precision and normalized precision; predictions used as they are.
    Pysot,
}

impl Compat {
    /// Every mode, in order.
    pub const ALL: [Self; 4] = [Self::Aeuav, Self::Got10k, Self::Pytracking, Self::Pysot];

    /// The mode's name on the command line.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::Aeuav => "aeuav",
            Self::Got10k => "got10k",
            Self::Pytracking => "pytracking",
            Self::Pysot => "pysot",
        }
    }
}

impl std::str::FromStr for Compat {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Self::ALL
            .into_iter()
            .find(|c| c.name() == s)
            .ok_or_else(|| format!("unknown compat {s:?} (aeuav, got10k, pytracking, pysot)"))
    }
}

/// When a truth box counts as valid.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub enum Validity {
    /// Always.
    Any,
    /// No NaN.
    Finite,
    /// All four corner values `x, y, w, h` are > 0.
    AllPositive,
    /// Both centre coordinates are > 0.
    CentrePositive,
}

/// What an invalid truth frame counts as in a curve.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub enum OnInvalid {
    /// Scored like any other frame.
    Score,
    /// A failure at every threshold (stays in the denominator).
    Miss,
    /// A success at every threshold (stays in the denominator).
    Hit,
    /// Left out of the curve and its denominator.
    Exclude,
}

/// One curve's truth rule.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub struct TruthRule {
    /// Which truth is valid.
    pub validity: Validity,
    /// What an invalid one counts as.
    pub on_invalid: OnInvalid,
}

/// What happens to a NaN or zero-size prediction.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub enum BadPrediction {
    /// A failure in every curve.
    Failure,
    /// Scored as it is (NaN fails every comparison; a zero-size box has IoU 0 but a centre).
    AsIs,
    /// A zero-size box is replaced by the previous prediction; NaN is a failure.
    Previous,
}

/// The conventions of one evaluation.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub struct Protocol {
    /// The toolkit these conventions come from.
    pub compat: Compat,
    /// The first frame's prediction is replaced by the truth (the tracker was given it).
    pub first_frame_is_truth: bool,
    /// The success curve's truth rule.
    pub success: TruthRule,
    /// The precision curve's truth rule.
    pub precision: TruthRule,
    /// The normalized precision curve's truth rule.
    pub norm_precision: TruthRule,
    /// NaN and zero-size predictions.
    pub bad_prediction: BadPrediction,
    /// Normalise centre errors by the truth size clamped to ≥ 1 px.
    pub clamp_norm_size: bool,
}

impl Protocol {
    /// The conventions of `compat`.
    #[must_use]
    pub fn of(compat: Compat) -> Self {
        let rule = |validity, on_invalid| TruthRule {
            validity,
            on_invalid,
        };
        match compat {
            Compat::Aeuav | Compat::Pytracking => Self {
                compat,
                first_frame_is_truth: true,
                success: rule(Validity::AllPositive, OnInvalid::Miss),
                precision: rule(Validity::AllPositive, OnInvalid::Miss),
                norm_precision: rule(Validity::AllPositive, OnInvalid::Hit),
                bad_prediction: if compat == Compat::Aeuav {
                    BadPrediction::Failure
                } else {
                    BadPrediction::Previous
                },
                clamp_norm_size: false,
            },
            Compat::Got10k => Self {
                compat,
                first_frame_is_truth: true,
                success: rule(Validity::Any, OnInvalid::Score),
                precision: rule(Validity::Any, OnInvalid::Score),
                norm_precision: rule(Validity::Finite, OnInvalid::Exclude),
                bad_prediction: BadPrediction::AsIs,
                clamp_norm_size: true,
            },
            Compat::Pysot => Self {
                compat,
                first_frame_is_truth: false,
                success: rule(Validity::AllPositive, OnInvalid::Miss),
                precision: rule(Validity::CentrePositive, OnInvalid::Hit),
                norm_precision: rule(Validity::CentrePositive, OnInvalid::Hit),
                bad_prediction: BadPrediction::AsIs,
                clamp_norm_size: false,
            },
        }
    }
}

impl Validity {
    /// Whether `truth` is valid under this rule.
    #[must_use]
    pub fn holds(self, truth: &crate::Rect) -> bool {
        let [x, y, w, h] = truth.corner();
        match self {
            Self::Any => true,
            Self::Finite => !truth.has_non_finite(),
            Self::AllPositive => x > 0.0 && y > 0.0 && w > 0.0 && h > 0.0,
            // The toolkits' centre is `x + (w − 1)/2`, half a pixel left of ours.
            Self::CentrePositive => truth.cx - 0.5 > 0.0 && truth.cy - 0.5 > 0.0,
        }
    }
}
