//! The one palette of every picture the workspace draws: event polarities on a neutral
//! background, boxes by tracking status, the ground truth, the inset's frame, and the plot
//! series.
//!
//! Colours are sRGB `[r, g, b]`, 8 bits a channel. The plot series are matplotlib's `tab10`
//! colours (those OTB- and LaSOT-style plots are usually read in) with red first, so the best
//! tracker is red.

use fsft_core::TrackStatus;

/// An sRGB colour, `[r, g, b]`.
pub type Colour = [u8; 3];

/// The neutral background of event frames: mid grey, so ON and OFF both stand out.
pub const BACKGROUND: Colour = [96, 96, 96];
/// ON events (brightness up): warm white.
pub const ON: Colour = [255, 240, 200];
/// OFF events (brightness down): blue.
pub const OFF: Colour = [40, 110, 255];
/// The ground-truth box.
pub const TRUTH: Colour = [0, 230, 0];
/// A box while the tracker is [`TrackStatus::Tracking`].
pub const TRACKING: Colour = [255, 70, 40];
/// A box while the tracker is [`TrackStatus::Coasting`].
pub const COASTING: Colour = [255, 210, 0];
/// A box once the tracker is [`TrackStatus::Lost`].
pub const LOST: Colour = [255, 0, 255];
/// A box while the tracker is [`TrackStatus::Initializing`] (and any later status).
pub const INITIALIZING: Colour = [0, 200, 255];
/// Text, and the inset's frame.
pub const WHITE: Colour = [255, 255, 255];
/// Where the inset samples outside the sensor.
pub const OUTSIDE: Colour = [0, 0, 0];

/// The colour of an event of `polarity` (non-zero is ON).
#[must_use]
pub const fn polarity_colour(polarity: u8) -> Colour {
    if polarity != 0 { ON } else { OFF }
}

/// The colour of a tracked box in `status`: tracking red, coasting yellow, lost magenta,
/// initializing cyan.
///
/// # Examples
/// ```
/// use aeuav_viz::palette::{TRACKING, status_colour};
/// use fsft_core::TrackStatus;
///
/// assert_eq!(status_colour(TrackStatus::Tracking), TRACKING);
/// ```
#[must_use]
pub const fn status_colour(status: TrackStatus) -> Colour {
    match status {
        TrackStatus::Tracking => TRACKING,
        TrackStatus::Coasting => COASTING,
        TrackStatus::Lost => LOST,
        _ => INITIALIZING,
    }
}

/// The plot series colours, best score first (matplotlib's `tab10`, red and blue swapped).
pub const SERIES: [Colour; 10] = [
    [214, 39, 40],
    [31, 119, 180],
    [44, 160, 44],
    [255, 127, 14],
    [148, 103, 189],
    [140, 86, 75],
    [227, 119, 194],
    [127, 127, 127],
    [188, 189, 34],
    [23, 190, 207],
];

/// The colour of the plot series ranked `rank` (0 is the best score; the ten colours repeat).
#[must_use]
pub const fn series_colour(rank: usize) -> Colour {
    SERIES[rank % SERIES.len()]
}
