//! Errors of the rendering crate.

use std::path::PathBuf;

/// What can go wrong drawing or writing a picture.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum VizError {
    /// An option out of range.
    #[error("{name} must be {expected}, not {value}")]
    BadOption {
        /// The option.
        name: &'static str,
        /// What was given.
        value: f64,
        /// What is accepted.
        expected: &'static str,
    },
    /// A file or directory could not be created or written.
    #[error("{action} {}", path.display())]
    Io {
        /// What was being done: creating, writing.
        action: &'static str,
        /// The file or directory.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// An image could not be encoded or written.
    #[error("encoding {}", path.display())]
    Image {
        /// The file (or the stream the image goes into).
        path: PathBuf,
        /// The cause.
        source: image::ImageError,
    },
    /// An MP4 was asked for and `ffmpeg` is not on `PATH`.
    #[error(
        "writing {} needs ffmpeg, which is not installed (not on PATH); write a .gif or a directory of PNG frames instead",
        path.display()
    )]
    FfmpegMissing {
        /// The MP4 asked for.
        path: PathBuf,
    },
    /// `ffmpeg` could not be started, could not be fed, or failed.
    #[error("ffmpeg writing {}: {detail}", path.display())]
    Ffmpeg {
        /// The MP4 being written.
        path: PathBuf,
        /// What happened (its exit status, or the I/O fault).
        detail: String,
    },
    /// The events could not be read.
    #[error("reading the events")]
    Read {
        /// The reader's error (it names the file and the place), boxed: it is large.
        source: Box<aeuav_io::Error>,
    },
    /// The MCAP writer failed.
    #[error("writing {}", path.display())]
    Mcap {
        /// The MCAP file.
        path: PathBuf,
        /// The writer's error, boxed: it is large.
        source: Box<aeuav_io::Error>,
    },
    /// The embedded font could not be parsed (a build fault, never the input's).
    #[cfg(feature = "frames")]
    #[error("the embedded DejaVu Sans font")]
    Font {
        /// The parser's error.
        source: ab_glyph::InvalidFont,
    },
    /// A plot could not be drawn.
    #[error("drawing {}: {detail}", path.display())]
    Plot {
        /// The plot file.
        path: PathBuf,
        /// The backend's message.
        detail: String,
    },
}

/// Result with [`VizError`].
pub type Result<T, E = VizError> = std::result::Result<T, E>;

impl VizError {
    /// An I/O fault `action`ing `path`.
    #[cfg(feature = "frames")]
    pub(crate) fn io(
        action: &'static str,
        path: impl Into<PathBuf>,
    ) -> impl FnOnce(std::io::Error) -> Self {
        let path = path.into();
        move |source| Self::Io {
            action,
            path,
            source,
        }
    }

    /// An image fault writing `path`.
    #[cfg(feature = "frames")]
    pub(crate) fn image(path: impl Into<PathBuf>) -> impl FnOnce(image::ImageError) -> Self {
        let path = path.into();
        move |source| Self::Image { path, source }
    }
}
