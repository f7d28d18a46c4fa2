//! `aeuav-annotate`: continuous-time annotation of event recordings, the AE-UAV paper's section
//! "Continuous-Time Annotation".
//!
//! Sparse keyframe boxes in ([`keyframes`]), a C²-continuous cubic B-spline trajectory out
//! ([`fit()`]: one spline for each of `cx, cy, w, h` from the regularised least squares
//! `Σ w_i (a(t_i) − a_i)² + λ ∫ a''² dt`, **t in seconds**, λ = 0.001 s³ by default, solved as a
//! banded system in O(N)), evaluated at any time with derivatives ([`SplineTrajectory`]),
//! ground truth at any frame rate ([`frames`]) and per-event labels ([`labels`]). The
//! piecewise-constant "linear temporal extension" of EV-UAV ([`PiecewiseConstant`]) is here as the
//! baseline; both are [`Trajectory`]s, so everything downstream takes either.
//!
//! ```
//! use aeuav_annotate::{fit, FitOptions, Keyframe, Trajectory};
//!
//! // Keyframes at 15 fps of a target moving right at 300 px/s.
//! let keyframes: Vec<Keyframe> = (0..16)
//!     .map(|i| {
//!         let t = i * 66_667;
//!         Keyframe::new(t, [100.0 + 300.0 * t as f64 * 1e-6, 200.0, 24.0, 16.0])
//!     })
//!     .collect();
//! let trajectory = fit(&keyframes, &FitOptions::default())?;
//! let [cx, ..] = trajectory.values_at(500_000)?;
//! assert!((cx - 250.0).abs() < 1e-6); // straight lines are not smoothed away
//! # Ok::<(), aeuav_annotate::AnnotateError>(())
//! ```

#![forbid(unsafe_code)] // unsafe lives only in aeuav-io (the EVT 3.0 AVX2 block loop)

pub mod banded;
pub mod bspline;
pub mod error;
pub mod fit;
pub mod frames;
pub mod keyframes;
pub mod labels;
pub mod text_table;
pub mod trajectory;

pub use error::{AnnotateError, Field, Result};
pub use fit::{DEFAULT_LAMBDA, FitOptions, Knots, fit};
pub use fsft_core::BoundingBox;
pub use keyframes::{AeuavLayout, BoxConvention, Column, Keyframe};
pub use labels::{LabelCounts, Labeller};
pub use trajectory::{
    Derivatives, EdgeBounds, Extrapolation, PiecewiseConstant, SplineTrajectory, Trajectory,
};
