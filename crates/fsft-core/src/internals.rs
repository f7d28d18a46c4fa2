//! **Unstable.** Pipeline stages the benches time on their own; not part of the API, and may
//! change or vanish in any release. Behind the `internals` cargo feature, which only
//! `benches/` enables.

pub use crate::slow_path::detector::{Detector, Expectation};
pub use crate::slow_path::history::EventHistory;
pub use crate::slow_path::roi::{roi_side, square_roi};
