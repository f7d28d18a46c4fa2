//! `fsft-core`: the FSFT tracker (Fast-Slow Frequency-domain Tracking) for event cameras on UAVs,
//! and the event model every other crate of the workspace shares.
//!
//! This crate has no I/O: file formats live in `aeuav-io`, the command line in `aeuav-cli`.
//!
//! # Event model
//! - [`Event`]: one CD event, `x`, `y` (sensor pixels), `timestamp_micros` (sensor µs),
//!   [`Polarity`].
//! - [`EventPacket`]: a borrowed structure-of-arrays view (four columns and a time window) that
//!   the tracker consumes without copying; [`EventBuffer`] is the owned, reusable store it
//!   usually borrows from.
//! - [`SensorGeometry`] and [`BoundingBox`] (centre and size in sensor pixels).
//!
//! # Coordinate spaces and units
//! Sensor pixels: x to the right, y down, origin at the top-left. Times are integer µs.
//!
//! # Allocation contract
//! Building a packet never allocates: [`EventPacket`] only borrows. [`EventBuffer::clear`]
//! keeps its capacity, so a read loop that reuses one buffer stops allocating once warm.
//! [`Tracker::new`] and [`StreamingTracker::new`] allocate everything; `process`, `push`,
//! `poll` and `reset` never allocate and never panic (the real-time contract of [`stream`]).
//!
//! # Dependencies
//! nalgebra, rustfft and thiserror; serde only with the `serde` feature. No I/O, no unsafe
//! code (`unsafe_code = "forbid"` for the whole workspace).
//!
//! # Quick start
//! ```
//! use fsft_core::{EventBuffer, Event, Polarity, SensorGeometry};
//!
//! let sensor = SensorGeometry::EVK4_HD;
//! let mut events = EventBuffer::with_capacity(4);
//! events.push(Event { x: 640, y: 360, timestamp_micros: 10, polarity: Polarity::On });
//! events.push(Event { x: 641, y: 360, timestamp_micros: 12, polarity: Polarity::Off });
//! let packet = events.as_packet();
//! assert_eq!(packet.len(), 2);
//! assert!(packet.iter().all(|e| sensor.contains(e.x, e.y)));
//! ```

#![forbid(unsafe_code)] // unsafe lives only in aeuav-io (the EVT 3.0 AVX2 block loop)

pub mod config;
pub mod error;
pub mod event;
pub mod fast_path;
pub mod geometry;
pub mod image;
pub mod imgproc;
pub mod imu;
pub mod kalman;
pub mod packet;
pub mod slow_path;
pub mod stream;
pub mod synthetic;
pub mod tracker;

pub use config::{
    Ablation, DetectionMode, DirectionMethod, FastPathConfig, KalmanConfig, MotionModel,
    Refinement, SlowPathConfig, SpectralWindow, TrackerConfig, Variant,
};
pub use error::{ConfigError, GeometryError, PacketError};
pub use event::{Event, Polarity};
pub use geometry::{BoundingBox, SensorGeometry};
pub use imu::{CameraFromImu, ImuFrameError, ImuSample};
pub use packet::{EventBuffer, EventPacket, RatePackets};
pub use stream::{
    CameraIntrinsics, ControlEstimate, Overflow, StreamConfig, StreamStats, StreamingTracker,
};
pub use tracker::{CorrectionDiagnostics, Estimate, PacketDiagnostics, TrackStatus, Tracker};
