//! `aeuav-dataset`: the AE-UAV dataset on disk, as its README publishes it, read by the
//! benchmark runner (`aeuav-cli dataset info`, `bench --dataset`, `eval --dataset`).
//!
//! ```text
//! DIR/<MMDD-HHMMSS flight>/<record>/{<record>.h5, <record>.txt, <record>_interpolation_functions.pkl}
//! DIR/{train,val,test}_dataset.txt
//! ```
//!
//! - [`layout`]: finding flights and records, reading split lists and record names.
//! - [`record`]: one record under the [`Assumptions`]: facts from its HDF5 metadata (first and
//!   last chunk only), keyframes on the event clock, the evaluator's truth (the annotator's
//!   B-spline of the keyframes, as the paper's protocol), and how far the file's own per-event
//!   labels agree with ours (the check that the assumptions hold).
//! - [`miniature`]: a small tree in the same layout, rendered by the simulator, for tests.
//!
//! # What is assumed
//!
//! The dataset does not publish its files' internals. Each assumption below is a field of
//! [`Assumptions`] and a command-line option:
//!
//! | detail | assumed | override |
//! |---|---|---|
//! | `.h5` layout | guessed from the datasets (OpenEB `/CD/events`, DSEC `/events/…`, x/y/t/p columns) | `--hdf5-layout` |
//! | `.txt` columns | `frame x y w h`, top-left corner box | `--keyframe-columns` |
//! | keyframe rate | 15 fps (the README) | `--keyframe-fps` |
//! | frame indices count from | the segment start (the name's `(Fstart-Fend)` brackets them) | `--keyframe-frames annotated` |
//! | time of frame 0 | the record's first event | `--time-origin segment-start\|µs` |
//! | split list line | first field a record name (or path), the rest a description | `--split PATH` for another list |
//! | attributes | `attributes.json` (`{record: [tags]}`), when present | — |
//!
//! `dataset info` checks what it can: keyframe frames inside the name's range, keyframes
//! inside the events' span, and (`--labels`) the file's labels against ours.
//!
//! The `.pkl` splines are Python pickles and are never opened here: unpickling runs arbitrary
//! code. The truth is re-fitted from the `.txt` keyframes (λ = 0.001 s³, as AE-UAV); `pyfsft`
//! can load a pickle only when told `trust_pickle=True`, and compares it with our fit.

#![forbid(unsafe_code)] // unsafe lives only in aeuav-io (the EVT 3.0 AVX2 block loop)

pub mod error;
pub mod layout;
pub mod miniature;
pub mod record;

pub use error::{DatasetError, Result};
pub use layout::{Dataset, Record, RecordName, Selection, SplitList};
pub use miniature::{MiniatureOptions, write_miniature};
pub use record::{Assumptions, FrameBase, LabelAgreement, RecordFacts, TimeOrigin};
