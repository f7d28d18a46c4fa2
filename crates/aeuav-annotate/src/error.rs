//! The one error type of the annotator: what is wrong and where (keyframe index, file line).

use std::path::PathBuf;

/// Which value of a keyframe is meant.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Field {
    /// The time.
    Time,
    /// Centre x.
    Cx,
    /// Centre y.
    Cy,
    /// Width.
    W,
    /// Height.
    H,
    /// The keyframe's weight.
    Weight,
}

impl std::fmt::Display for Field {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Self::Time => "t",
            Self::Cx => "cx",
            Self::Cy => "cy",
            Self::W => "w",
            Self::H => "h",
            Self::Weight => "weight",
        })
    }
}

/// Everything that can go wrong when fitting, evaluating or reading annotations.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum AnnotateError {
    /// A cubic spline needs at least four keyframes.
    #[error("{found} keyframes: a cubic B-spline fit needs at least 4")]
    TooFewKeyframes {
        /// Keyframes given.
        found: usize,
    },
    /// Keyframe times must increase.
    #[error("keyframe {index} at {t_micros} µs is not after keyframe {} at {previous_micros} µs (times must be strictly increasing)", index - 1)]
    NotIncreasing {
        /// Index of the offending keyframe.
        index: usize,
        /// Its time, µs.
        t_micros: i64,
        /// The previous keyframe's time, µs.
        previous_micros: i64,
    },
    /// A keyframe value is NaN or infinite.
    #[error("keyframe {index}: {field} is {value}, not a finite number")]
    NotFinite {
        /// Index of the keyframe.
        index: usize,
        /// Which value.
        field: Field,
        /// The value.
        value: f64,
    },
    /// A keyframe box has a width or height that is not positive.
    #[error("keyframe {index}: {field} = {value} px; box sides must be positive")]
    BadSize {
        /// Index of the keyframe.
        index: usize,
        /// [`Field::W`] or [`Field::H`].
        field: Field,
        /// The value.
        value: f64,
    },
    /// A keyframe weight is not positive.
    #[error("keyframe {index}: weight {value} must be positive and finite")]
    BadWeight {
        /// Index of the keyframe.
        index: usize,
        /// The weight.
        value: f64,
    },
    /// A fit option is out of range.
    #[error("fit option {name} = {value}: {reason}")]
    BadOption {
        /// The option.
        name: &'static str,
        /// Its value.
        value: f64,
        /// What it must be.
        reason: &'static str,
    },
    /// The normal equations are not positive definite (the data do not determine the spline).
    #[error(
        "the fit is underdetermined: the normal matrix is not positive definite at control point {row} of {size} ({hint})"
    )]
    Underdetermined {
        /// Row where the Cholesky factorisation failed.
        row: usize,
        /// Number of control points.
        size: usize,
        /// What to change.
        hint: &'static str,
    },
    /// A box was asked for outside the annotated span under [`crate::Extrapolation::Refuse`].
    #[error(
        "{t_micros} µs is outside the annotated span [{start_micros}, {end_micros}] µs (use clamping to hold the end boxes)"
    )]
    OutsideSpan {
        /// The time asked for, µs.
        t_micros: i64,
        /// First keyframe time, µs.
        start_micros: i64,
        /// Last keyframe time, µs.
        end_micros: i64,
    },
    /// A keyframe file could not be parsed.
    #[error("{}:{line}: {message}", path.display())]
    Parse {
        /// The file (or `<input>`).
        path: PathBuf,
        /// 1-based line number.
        line: usize,
        /// What is wrong.
        message: String,
    },
    /// Reading a keyframe file failed.
    #[error("reading {}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
}

/// Result with [`AnnotateError`].
pub type Result<T, E = AnnotateError> = std::result::Result<T, E>;
