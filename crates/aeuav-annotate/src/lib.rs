//! `aeuav-annotate`: continuous-time annotation of event recordings (the AE-UAV paper's section
//! "Continuous-Time Annotation").
//!
//! Not built yet: the cubic B-spline fit of sparse keyframe boxes, per-event labels and frame-level
//! ground truth arrive with the annotation issue. The crate exists so the workspace has its final
//! shape; it re-exports the box type the annotator will produce.

pub use fsft_core::BoundingBox;
