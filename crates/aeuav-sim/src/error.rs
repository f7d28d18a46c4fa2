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
    /// The OS refused a file. The reason is the `source()`, not displayed: an error chain
    /// prints it once.
    #[error("{path}")]
    File {
        /// The file.
        path: String,
        /// The cause.
        source: std::io::Error,
    },
    /// The preview image could not be written.
    #[error("writing preview {path}")]
    Image {
        /// The file.
        path: String,
        /// The cause.
        source: image::ImageError,
    },
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_file_error_prints_its_reason_once() {
        let e = SimError::File {
            path: "out/scene.raw".into(),
            source: std::io::Error::from(std::io::ErrorKind::NotFound),
        };
        let text = format!("{:#}", anyhow::Error::from(e));
        assert_eq!(text, "out/scene.raw: entity not found");
    }
}
