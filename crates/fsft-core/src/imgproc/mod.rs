//! Stateless image operators over caller-provided buffers: nothing here allocates per call.
//! Each operator is one function in its own file, with its reference and border policy in the
//! module docs. The slow pathway (drift correction) builds on them.

pub mod canny;
pub mod components;
pub mod morphology;
pub mod percentile;
pub mod scharr;
pub mod skeleton;

pub use canny::{CannyScratch, canny};
pub use components::{Component, ComponentScratch, connected_components};
pub use morphology::{close, dilate, erode, open};
pub use percentile::percentile;
pub use scharr::{gradient_magnitude, scharr};
pub use skeleton::{SkeletonScratch, skeletonize};
