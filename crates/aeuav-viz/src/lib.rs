//! `aeuav-viz`: pictures of event-camera tracking, with one palette. Boxes in status colours
//! (tracking red, coasting yellow, lost magenta, truth green), an inset zoom on the target and the
//! simulator's preview; with feature `frames`, event frames and time surfaces, a line of text,
//! sinks for GIF, PNG frames and MP4, a Foxglove-ready MCAP writer and `Video`; with feature
//! `plots`, the success, precision, normalized precision and IoU-over-time plots of the
//! evaluator.
//!
//! | module | feature | what |
//! |---|---|---|
//! | [`palette`] | | every colour: polarities, background, statuses, truth, plot series |
//! | [`draw`] | | a box's outline, the inset zoom |
//! | [`preview`] | | a scene's preview image |
//! | `text` | `frames` | one line of text on a dark band (DejaVu Sans, embedded) |
//! | `frame` | `frames` | `FrameRenderer`: event frames and time surfaces with their overlay; `scaled` |
//! | `sink` | `frames` | `FrameSink`: GIF, numbered PNGs, MP4 through `ffmpeg` |
//! | `foxglove` | `frames` | `FoxgloveMcap`: events, frames, box annotations and estimates in one MCAP |
//! | `video` | `frames` | `Video`: a recording with its track and truth, packet by packet, into any of them |
//! | `plot` | `plots` | OTB-style plots and IoU over time, PNG and SVG (pulls `plotters`) |
//!
//! The features keep the simulator's build light: it needs only the preview.
//!
//! Pictures are in sensor pixels (x right, y down, origin top-left) until `frame::scaled` resizes
//! them; times are µs of the sensor clock. Every output is deterministic: the same inputs give
//! the same bytes.
//!
//! # Examples
//! The preview of a synthetic scene's first 20 ms, the truth outlined and magnified (with feature
//! `frames`, `video::Video` draws a whole recording with its track the same way):
//! ```
//! use aeuav_viz::palette::TRUTH;
//! use aeuav_viz::preview::preview;
//! use fsft_core::EventBuffer;
//! use fsft_core::synthetic::MovingSquare;
//!
//! let scene = MovingSquare::default();
//! let mut events = EventBuffer::default();
//! scene.render(20_000, &mut events);
//! let truth = scene.truth_at(10_000);
//! let img = preview(scene.sensor, &events.as_packet(), &truth);
//! let left = (truth.cx - truth.w / 2.0).floor() as u32 - 1;
//! assert_eq!(img.get_pixel(left, truth.cy as u32).0, TRUTH);
//! ```

#![forbid(unsafe_code)] // unsafe lives only in aeuav-io (the EVT 3.0 AVX2 block loop)

pub mod draw;
pub mod error;
#[cfg(feature = "frames")]
pub mod foxglove;
#[cfg(feature = "frames")]
pub mod frame;
pub mod palette;
#[cfg(feature = "plots")]
pub mod plot;
pub mod preview;
#[cfg(feature = "frames")]
pub mod sink;
#[cfg(feature = "frames")]
pub mod text;
#[cfg(feature = "frames")]
pub mod video;

pub use error::VizError;
#[cfg(feature = "frames")]
pub use foxglove::{FoxgloveMcap, McapCounts};
#[cfg(feature = "frames")]
pub use frame::{FrameRenderer, FrameStyle, Overlay, TrackedBox, scaled};
#[cfg(feature = "frames")]
pub use sink::{FrameSink, OutputKind};
#[cfg(feature = "frames")]
pub use video::{Progress, Video, VideoOptions, VideoSummary};
