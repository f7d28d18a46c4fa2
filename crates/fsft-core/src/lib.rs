//! `fsft-core`: the FSFT tracker (Fast-Slow Frequency-domain Tracking) for event cameras on UAVs,
//! and the event model every other crate of the workspace shares. No I/O: file formats live in
//! `aeuav-io`, the command line in `aeuav-cli`, Python in `pyfsft`.
//!
//! # Quick start
//! Track the synthetic moving square from its first box, one packet per 1/120 s:
//! ```
//! use fsft_core::synthetic::MovingSquare;
//! use fsft_core::{EventBuffer, TrackStatus, Tracker, TrackerConfig};
//!
//! let scene = MovingSquare::default(); // 24 px, 300 px/s right, 120 px/s up, with noise
//! let mut events = EventBuffer::default();
//! scene.render(1_000_000, &mut events); // 1 s of events
//! let mut tracker = Tracker::new(TrackerConfig::default(), scene.sensor, scene.truth_at(0))?;
//! for packet in events.packets_at_rate(120.0, 0, 1_000_000) {
//!     let estimate = tracker.process(&packet);
//!     let truth = scene.truth_at(estimate.timestamp_micros);
//!     if estimate.timestamp_micros > 100_000 {
//!         assert_eq!(estimate.status, TrackStatus::Tracking);
//!         assert!(estimate.bbox.iou(&truth) > 0.5, "{estimate:?} vs {truth:?}");
//!     }
//! }
//! # Ok::<(), fsft_core::ConfigError>(())
//! ```
//! A live sensor feeds [`StreamingTracker`] instead (`push` events as the driver delivers them,
//! `poll` on a clock), which cuts the same packets and adds bearings for a controller.
//!
//! # The API
//! - The tracker: [`Tracker`] (`new`, `process`, `reset`), its [`TrackerConfig`] (sections
//!   [`KalmanConfig`], [`FastPathConfig`], [`SlowPathConfig`], [`EgoMotionConfig`],
//!   [`EvidenceConfig`], the [`Variant`] ablations and [`TrackerConfig::paper`]), what it
//!   returns ([`Estimate`], [`TrackStatus`], [`PacketDiagnostics`]), and [`Acquirer`], which
//!   finds a target to start from without a given box.
//! - The observer's IMU: [`ImuSample`], [`CameraFromImu`], [`ImuCalibration`]; a tracker given
//!   a calibration ([`Tracker::set_imu_calibration`]) and samples ([`Tracker::push_imu`])
//!   takes the background's image motion from the gyro ([`image_velocity`]) instead of
//!   estimating it from the events.
//! - The streaming front: [`StreamingTracker`], [`StreamConfig`], [`ControlEstimate`],
//!   [`CameraIntrinsics`] (the workspace's one pinhole camera).
//! - The event model: [`Event`], [`Polarity`], [`EventPacket`] (a borrowed, validated
//!   structure-of-arrays view and its time window), [`EventBuffer`] (the owned, reusable store),
//!   and [`packet`]'s rate windows.
//! - Geometry: [`SensorGeometry`], [`BoundingBox`] (centre and size), [`Point2`], [`Velocity`],
//!   [`PixelRegion`], and the one IoU rule, [`iou_cxcywh`].
//! - Operators: [`imgproc`] (stateless, caller-owned scratch) over [`image::Image`] planes.
//! - [`synthetic`] (the toy scene above) and [`rng`] (the workspace's reproducible generator).
//! - Errors: [`ConfigError`], [`GeometryError`], [`PacketError`] (validation at the boundary;
//!   after `new`, processing is infallible).
//!
//! Everything else is plumbing: the pipeline stages are crate-private. The benches reach a few
//! of them through [`internals`](crate#features), a feature-gated module that is not an API.
//!
//! # The pipeline, per packet
//! 1. **Predict**: the Kalman state over the packet's `dt`; search radius `r = r0 + α·tr(P_xy)`.
//! 2. **Scan**: one branch-free pass over the packet finds the events near the prediction and
//!    feeds both pathways: the fast pathway's sliding window (repeated and reactivated events
//!    removed) and plane fit, the slow pathway's event history.
//! 3. **Fast step** (the paper's "Per-Packet Frequency-Domain Localization"): the motion
//!    direction, candidates in the forward cone of the search disc, the FFT magnitude spectrum
//!    of each candidate's patch correlated with the template's, mean-shift refinement of the
//!    best; above `τ_match` it is the Kalman measurement, above `τ_conf` the template learns it.
//! 4. **Maybe correct** (the paper's "Periodic Detection-Based Correction"): every `N` packets
//!    the detector (density or contour features, fused, segmented, validated) runs in a ROI
//!    extrapolated from recent positions; a valid detection resets the position and the scale.
//! 5. **Estimate**: box, velocity, confidence and status at the packet's end.
//!
//! # Allocation contract
//! [`Tracker::new`] and [`StreamingTracker::new`] validate and allocate everything (planes over
//! the sensor, the planned FFT, patches, the candidate list at its capacity, the event ring, the
//! detector's planes for the largest ROI); `process`, `reset`, `push` and `poll` never allocate
//! and never panic, whatever the events. Building a packet never allocates ([`EventPacket`] only
//! borrows) and [`EventBuffer::clear`] keeps its capacity. `aeuav-tests`' `no_alloc` test counts
//! allocations to prove it.
//!
//! # Units and coordinate spaces
//! - Sensor pixels: x to the right, y down, origin at the top-left corner of the top-left pixel;
//!   pixel `(x, y)` covers `[x, x + 1) × [y, y + 1)`. Boxes are centre and size in sensor px.
//! - Times: integer microseconds of the sensor clock (`timestamp_micros`, i64); a packet's
//!   window is `[start_micros, end_micros)` and its estimate stands for `end_micros`.
//! - Velocities in px/s, Kalman noises in the unit their name gives, bearings in rad.
//!
//! # Features
//! - `serde`: derives on the configurations, geometry, events and estimates.
//! - `internals`: **unstable** access to the pipeline stages the benches time alone
//!   (`fsft_core::internals`); only `benches/` enables it.
//!
//! Dependencies: nalgebra, rustfft and thiserror; serde only with its feature. No unsafe code.

#![forbid(unsafe_code)] // unsafe lives only in aeuav-io (the EVT 3.0 AVX2 block loop)

pub(crate) mod camera;
pub(crate) mod config;
pub(crate) mod ego_motion;
pub(crate) mod error;
pub(crate) mod estimate;
pub(crate) mod event;
pub(crate) mod fast_path;
pub(crate) mod geometry;
pub mod image;
pub mod imgproc;
pub mod imu;
#[cfg(feature = "internals")]
pub mod internals;
pub(crate) mod kalman;
pub mod packet;
pub(crate) mod region;
pub mod rng;
pub(crate) mod slow_path;
pub(crate) mod stream;
pub mod synthetic;
pub(crate) mod tracker;

pub use camera::{CameraIntrinsics, IMX636_PIXEL_PITCH_M};
pub use config::{
    Ablation, DetectionMode, DirectionMethod, EgoMotionConfig, EgoMotionSource, EvidenceConfig,
    FastPathConfig, IdentityConfig, KalmanConfig, MAX_EXTRAPOLATION_POSITIONS, MotionModel,
    Refinement, SECTION_SOURCES, SlowPathConfig, SpectralWindow, SpeedConfig, TemplateReseed,
    TrackerConfig, UnknownVariant, Variant,
};
pub use ego_motion::{EgoMotionDiagnostics, image_velocity};
pub use error::{ConfigError, GeometryError, PacketError};
pub use estimate::{
    Estimate, EvidenceDiagnostics, IdentityDiagnostics, PacketDiagnostics, TrackStatus,
    UnknownStatus,
};
pub use event::{Event, Polarity};
pub use fast_path::event_filter::FilterStats;
pub use geometry::{BoundingBox, MAX_SENSOR_SIDE_PX, Point2, SensorGeometry, Velocity, iou_cxcywh};
pub use imu::{CameraFromImu, ImuCalibration, ImuFrameError, ImuRejected, ImuSample};
pub use packet::{EventBuffer, EventPacket, RatePackets};
pub use region::PixelRegion;
pub use slow_path::{Acquirer, ActivationStats, CorrectionDiagnostics, Detection};
pub use stream::{ControlEstimate, Overflow, StreamConfig, StreamStats, StreamingTracker};
pub use tracker::Tracker;
