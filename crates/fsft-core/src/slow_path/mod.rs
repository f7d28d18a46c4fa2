//! The slow pathway (the paper's "Periodic Detection-Based Correction"): every `N` packets a
//! detector runs inside a predictive ROI over the events of the last `accumulation_micros`;
//! a valid detection resets the shared Kalman state and updates the target scale.
//!
//! Pipeline stages, each in its own file, over the stateless operators of [`crate::imgproc`]:
//! - [`history`]: the events kept for the pathway (a fixed ring);
//! - [`roi`]: recent positions, their linear extrapolation and the ROI;
//! - [`detector`]: features, fusion, components, validation;
//! - [`acquire`]: the detector over the whole view, to start without a given box.
//!
//! The tracker ([`crate::tracker`]) owns one of each, allocated by `Tracker::new`.

pub mod acquire;
pub mod detector;
pub mod history;
pub mod roi;

pub use acquire::Acquirer;
pub use detector::{ActivationStats, Detection, Detector, Expectation};
pub use history::EventHistory;
pub use roi::{PositionHistory, roi_side, square_roi};
