//! `pyfsft`: the Python binding. For now it exposes the package version and the EVK4 HD geometry;
//! the tracker, readers, annotator and evaluator are bound as their issues land.

use pyo3::prelude::*;

/// The compiled module `pyfsft._pyfsft`.
#[pymodule]
fn _pyfsft(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    let evk4 = fsft_core::SensorGeometry::EVK4_HD;
    m.add("EVK4_HD", (evk4.width, evk4.height))?;
    Ok(())
}
