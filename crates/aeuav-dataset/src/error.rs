//! What can go wrong reading a dataset tree.

use std::path::PathBuf;

/// Everything that can go wrong reading, checking or writing a dataset tree.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum DatasetError {
    /// A file or folder could not be read or written.
    #[error("{action} {}", path.display())]
    Io {
        /// Reading, listing, writing.
        action: &'static str,
        /// The file or folder.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// The tree is not laid out as the dataset publishes it (a record without its events, a
    /// split that names no record, an unusable option).
    #[error("{}: {message}", path.display())]
    Layout {
        /// Where.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// A line of a split list or metadata file could not be read.
    #[error("{}:{line}: {message}", path.display())]
    Parse {
        /// The file.
        path: PathBuf,
        /// 1-based line (0: the file as a whole).
        line: usize,
        /// What is wrong.
        message: String,
    },
    /// An event file's fault.
    #[error(transparent)]
    Events(#[from] aeuav_io::Error),
    /// Keyframes that cannot be read or fitted.
    #[error("keyframes {}", path.display())]
    Keyframes {
        /// The keyframe file.
        path: PathBuf,
        /// The annotator's error.
        source: aeuav_annotate::AnnotateError,
    },
    /// The simulator's fault (writing the miniature tree).
    #[error(transparent)]
    Sim(#[from] aeuav_sim::SimError),
}

/// Result with [`DatasetError`].
pub type Result<T, E = DatasetError> = std::result::Result<T, E>;

pub(crate) fn io(
    action: &'static str,
    path: &std::path::Path,
) -> impl Fn(std::io::Error) -> DatasetError {
    move |source| DatasetError::Io {
        action,
        path: path.to_path_buf(),
        source,
    }
}

pub(crate) fn layout(path: &std::path::Path, message: impl Into<String>) -> DatasetError {
    DatasetError::Layout {
        path: path.to_path_buf(),
        message: message.into(),
    }
}
