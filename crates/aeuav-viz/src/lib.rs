//! `aeuav-viz`: pictures of event-camera tracking, with one palette. Event frames and time
//! surfaces, boxes in status colours (tracking red, coasting yellow, lost magenta, truth green),
//! an inset zoom on the target, a line of text, sinks for GIF, PNG frames and MP4, a
//! Foxglove-ready MCAP writer, the simulator's preview, and (feature `plots`) the success,
//! precision, normalized precision and IoU-over-time plots of the evaluator.
//!
//! | module | what |
//! |---|---|
//! | [`palette`] | every colour: polarities, background, statuses, truth, plot series |
//! | [`draw`] | a box's outline, the inset zoom |
//! | [`text`] | one line of text on a dark band (DejaVu Sans, embedded) |
//! | [`frame`] | [`FrameRenderer`]: event frames and time surfaces with their overlay; [`scaled`] |
//! | [`sink`] | [`FrameSink`]: GIF, numbered PNGs, MP4 through `ffmpeg` |
//! | [`foxglove`] | [`FoxgloveMcap`]: events, frames, box annotations and estimates in one MCAP |
//! | [`video`] | [`Video`]: a recording with its track and truth, packet by packet, into any of them |
//! | [`preview`] | a scene's preview image |
//! | `plot` | OTB-style plots and IoU over time, PNG and SVG (feature `plots`, pulls `plotters`) |
//!
//! Pictures are in sensor pixels (x right, y down, origin top-left) until [`scaled`] resizes
//! them; times are µs of the sensor clock. Every output is deterministic: the same inputs give
//! the same bytes.
//!
//! # Examples
//! A recording's packets at 30 Hz, drawn with its track into a directory of PNG frames:
//! ```
//! use aeuav_viz::{Video, VideoOptions};
//! use fsft_core::synthetic::MovingSquare;
//! use fsft_core::{Estimate, EventBuffer, TrackStatus};
//!
//! let scene = MovingSquare::default();
//! let mut events = EventBuffer::default();
//! scene.render(100_000, &mut events);
//! let track: Vec<Estimate> = (1..=3)
//!     .map(|k| Estimate {
//!         timestamp_micros: k * 33_333,
//!         bbox: scene.truth_at(k * 33_333),
//!         velocity_px_per_sec: (0.0, 0.0),
//!         confidence: 0.9,
//!         status: TrackStatus::Tracking,
//!     })
//!     .collect();
//! let dir = tempfile::tempdir()?;
//! let options = VideoOptions { hz: 30.0, ..VideoOptions::default() };
//! let frames = dir.path().join("frames");
//! let mut video = Video::create(&frames, scene.sensor, &options, &track, None)?;
//! for packet in events.packets_at_rate(30.0, 0, 100_000) {
//!     video.push(&packet)?;
//! }
//! assert_eq!(video.finish()?.frames, 3);
//! assert!(frames.join("000002.png").exists());
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

#![forbid(unsafe_code)] // unsafe lives only in aeuav-io (the EVT 3.0 AVX2 block loop)

pub mod draw;
pub mod error;
pub mod foxglove;
pub mod frame;
pub mod palette;
#[cfg(feature = "plots")]
pub mod plot;
pub mod preview;
pub mod sink;
pub mod text;
pub mod video;

pub use error::VizError;
pub use foxglove::{FoxgloveMcap, McapCounts};
pub use frame::{FrameRenderer, FrameStyle, Overlay, TrackedBox, scaled};
pub use sink::{FrameSink, OutputKind};
pub use video::{Progress, Video, VideoOptions, VideoSummary};
