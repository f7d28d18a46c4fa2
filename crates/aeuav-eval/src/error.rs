//! The evaluator's one error type: files that cannot be read or written, lines that cannot be
//! parsed, files with nothing to evaluate, plots, rates, truth the annotator refuses.

use std::path::PathBuf;

/// What can go wrong reading results and truth.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum EvalError {
    /// A file could not be read or written.
    #[error("{action} {}", path.display())]
    Io {
        /// Reading or writing.
        action: &'static str,
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// A line could not be parsed.
    #[error("{}:{line}: {message}", path.display())]
    Parse {
        /// The file.
        path: PathBuf,
        /// 1-based line.
        line: usize,
        /// What is wrong.
        message: String,
    },
    /// A file holds nothing to evaluate.
    #[error("{}: {message}", path.display())]
    Unusable {
        /// The file.
        path: PathBuf,
        /// What is missing.
        message: String,
    },
    /// A plot could not be drawn or written.
    #[error("drawing the plots")]
    Plot {
        /// The renderer's error (it names the file).
        #[from]
        source: aeuav_viz::VizError,
    },
    /// An evaluation rate that is not in `(0, MAX_EVAL_HZ]`.
    #[error("evaluation rate {hz} Hz is not in (0, {max}] Hz")]
    RateOutOfRange {
        /// The rate asked for.
        hz: f64,
        /// [`crate::suite::MAX_EVAL_HZ`].
        max: f64,
    },
    /// Keyframes the annotator cannot fit, or truth rows out of time order.
    #[error("the ground truth of {}", path.display())]
    Annotate {
        /// The keyframe file.
        path: PathBuf,
        /// The annotator's error.
        source: aeuav_annotate::AnnotateError,
    },
}

/// Result with [`EvalError`].
pub type Result<T, E = EvalError> = std::result::Result<T, E>;
