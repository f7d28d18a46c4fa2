//! `pyfsft`: the Python binding of the FSFT tracker, the readers and the image operators.
//!
//! The compiled module is `pyfsft._pyfsft`; the Python package `pyfsft` (in `python/`) re-exports
//! it and adds the pure-Python conveniences (the `EVENTS_DTYPE` record layout, structured arrays).
//!
//! - `Tracker.process(x, y, t, p)` borrows the numpy arrays (contiguous `uint16`, `uint16`,
//!   `int64`, `uint8`) without copying; a polarity of another integer or bool type is converted
//!   into a buffer the tracker keeps.
//! - Errors are typed and derive from the builtin a caller would catch: `pyfsft.FormatError`
//!   (bad or unknown files; a `ValueError`), `ReadError` (an `OSError`) and `MissingFileError`
//!   (a `FileNotFoundError`) under it, `pyfsft.ConfigError` (invalid configuration or box; a
//!   `ValueError`), `AnnotationError` (a `ValueError`), `DtypeError` (an array of the wrong dtype,
//!   or no array, where events are expected; a `TypeError`), all `pyfsft.PyfsftError`; arrays of
//!   the wrong shape or layout are `ValueError`s.
//! - Long work (reading files, tracking a whole recording) releases the GIL.

#![forbid(unsafe_code)]
// unsafe lives only in aeuav-io (the EVT 3.0 AVX2 block loop)

// pyo3 extracts `#[pyfunction]` arguments (numpy views, paths) by value.
#![allow(clippy::needless_pass_by_value)]

mod annotate;
mod config;
mod convert;
mod error;
mod eval;
mod hdf5;
mod imgproc;
mod io;
mod render;
mod tracker;

use fsft_core::SensorGeometry;
use pyo3::prelude::*;

/// The compiled module `pyfsft._pyfsft`.
#[pymodule]
fn _pyfsft(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    let evk4 = SensorGeometry::EVK4_HD;
    m.add("EVK4_HD", (evk4.width, evk4.height))?;
    m.add(
        "STATUSES",
        convert::STATUSES
            .iter()
            .map(|s| s.name())
            .collect::<Vec<_>>(),
    )?;
    error::add_to(m)?;
    m.add_class::<annotate::PyAnnotation>()?;
    m.add_function(wrap_pyfunction!(annotate::annotate_fit, m)?)?;
    m.add_function(wrap_pyfunction!(annotate::annotate_linear, m)?)?;
    m.add_function(wrap_pyfunction!(annotate::read_keyframes, m)?)?;
    m.add_class::<eval::PyScores>()?;
    m.add_function(wrap_pyfunction!(eval::eval_scores, m)?)?;
    m.add_function(wrap_pyfunction!(eval::eval_write_report, m)?)?;
    m.add_function(wrap_pyfunction!(render::render_video, m)?)?;
    m.add_class::<config::PyTrackerConfig>()?;
    m.add_class::<config::PyConfigSection>()?;
    m.add_class::<tracker::PyEstimate>()?;
    m.add_class::<tracker::PyTracker>()?;
    m.add_class::<io::PyPacketReader>()?;
    m.add_function(wrap_pyfunction!(io::read_columns, m)?)?;
    m.add_function(wrap_pyfunction!(io::read_events, m)?)?;
    m.add_function(wrap_pyfunction!(io::info_json, m)?)?;
    m.add_function(wrap_pyfunction!(io::write_columns, m)?)?;
    m.add_function(wrap_pyfunction!(io::read_track, m)?)?;
    m.add_function(wrap_pyfunction!(hdf5::read_hdf5, m)?)?;
    m.add_function(wrap_pyfunction!(hdf5::write_hdf5, m)?)?;
    m.add_function(wrap_pyfunction!(imgproc::scharr, m)?)?;
    m.add_function(wrap_pyfunction!(imgproc::canny, m)?)?;
    m.add_function(wrap_pyfunction!(imgproc::skeletonize, m)?)?;
    Ok(())
}
