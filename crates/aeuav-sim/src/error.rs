//! Errors of the simulator.

/// What can go wrong making a scene.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SimError {
    /// A parameter out of range.
    #[error("{name} = {value} is not {expected}")]
    BadValue {
        /// The parameter.
        name: &'static str,
        /// What was given.
        value: String,
        /// What is accepted.
        expected: &'static str,
    },
    /// Writing an output failed.
    #[error(transparent)]
    Io(#[from] aeuav_io::Error),
    /// The OS refused a file.
    #[error("{path}: {source}")]
    File {
        /// The file.
        path: String,
        /// The cause.
        source: std::io::Error,
    },
    /// The preview image could not be written.
    #[error("writing preview {path}: {source}")]
    Image {
        /// The file.
        path: String,
        /// The cause.
        source: image::ImageError,
    },
}
