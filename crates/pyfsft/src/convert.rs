//! numpy arrays and Python values as the core's types: contiguous columns borrowed, polarity
//! converted once into a reused buffer, structured arrays through `pyfsft.columns`, the sensor
//! tuple, the status names.

use fsft_core::{SensorGeometry, TrackStatus};
use numpy::{PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray1};
use pyo3::prelude::*;
use pyo3::types::PyTuple;

use crate::error::{DtypeError, config_error, value_error};

/// A numpy column as Python receives it.
pub(crate) type Column<'py, T> = Bound<'py, PyArray1<T>>;
/// The four columns `x, y, t, p` of some events.
pub(crate) type Columns<'py> = (
    Column<'py, u16>,
    Column<'py, u16>,
    Column<'py, i64>,
    Column<'py, u8>,
);
/// A numpy plane as Python receives it.
pub(crate) type Plane<'py, T> = Bound<'py, PyArray2<T>>;

/// Owned event columns handed to numpy without a copy.
pub(crate) fn columns_of(py: Python<'_>, events: fsft_core::EventBuffer) -> Columns<'_> {
    (
        PyArray1::from_vec(py, events.x),
        PyArray1::from_vec(py, events.y),
        PyArray1::from_vec(py, events.timestamp_micros),
        PyArray1::from_vec(py, events.polarity),
    )
}

/// A 1-D numpy array of `T`, or a `DtypeError` naming the argument, the dtype wanted and what
/// was given (`x must be an array of dtype uint16, not float32`; `… not a list`); a numpy
/// array of the right dtype with another number of dimensions is a `ValueError`. Never
/// converts: a silent cast would wrap negative or fractional coordinates.
pub(crate) fn column<'py, T: numpy::Element>(
    value: &Bound<'py, PyAny>,
    name: &str,
) -> PyResult<numpy::PyReadonlyArray1<'py, T>> {
    if let Ok(array) = value.cast::<PyArray1<T>>() {
        return array
            .try_readonly()
            .map_err(|e| value_error(format!("{name}: {e}")));
    }
    let wanted = numpy::dtype::<T>(value.py()).str()?;
    if let Ok(array) = value.cast::<numpy::PyUntypedArray>() {
        use numpy::{PyArrayDescrMethods as _, PyUntypedArrayMethods as _};
        let dtype = array.dtype();
        if dtype.is_equiv_to(&numpy::dtype::<T>(value.py())) {
            return Err(value_error(format!(
                "{name} must be 1-D, not {}-D",
                array.ndim()
            )));
        }
        return Err(DtypeError::new_err(format!(
            "{name} must be an array of dtype {wanted}, not {} (convert it with \
             .astype(np.{wanted}) if its values fit)",
            dtype.str()?
        )));
    }
    Err(DtypeError::new_err(format!(
        "{name} must be a numpy array of dtype {wanted}, not a {}",
        value.get_type().name()?
    )))
}

/// Borrows a 1-D contiguous array, or says which argument is wrong and why.
pub(crate) fn contiguous<'a, T: numpy::Element>(
    array: &'a PyReadonlyArray1<'_, T>,
    name: &str,
) -> PyResult<&'a [T]> {
    array
        .as_slice()
        .map_err(|_| value_error(format!("{name} must be a contiguous 1-D array")))
}

/// Polarity that is not `uint8`, converted into `buffer` as `1[p > 0]` (0/1, ±1 and bool
/// conventions alike).
pub(crate) fn convert_polarity(
    p: &Bound<'_, PyAny>,
    buffer: &mut Vec<u8>,
    n: usize,
) -> PyResult<()> {
    let np = p.py().import("numpy")?;
    let converted = np.call_method1("asarray", (p,))?;
    let kind: String = converted.getattr("dtype")?.getattr("kind")?.extract()?;
    if !matches!(kind.as_str(), "b" | "i" | "u") {
        return Err(value_error(format!(
            "p must hold integers or bools (0/1, -1/+1), not dtype kind {kind:?}"
        )));
    }
    let on = converted
        .call_method1("__gt__", (0,))?
        .call_method1("astype", ("uint8",))?;
    let on = on
        .cast::<PyArray1<u8>>()
        .map_err(|_| value_error("p must be 1-D"))?;
    let ro = on.readonly();
    buffer.clear();
    buffer.extend_from_slice(contiguous(&ro, "p")?);
    if buffer.len() != n {
        return Err(value_error(format!(
            "p has {} values, x has {n}",
            buffer.len()
        )));
    }
    Ok(())
}

/// Calls `f` with the polarity as a `uint8` slice: borrowed when it is a contiguous `uint8`
/// array, else converted into `buffer`.
pub(crate) fn with_polarity<R>(
    p: &Bound<'_, PyAny>,
    buffer: &mut Vec<u8>,
    n: usize,
    f: impl FnOnce(&[u8]) -> PyResult<R>,
) -> PyResult<R> {
    if let Ok(a) = p.cast::<PyArray1<u8>>() {
        let ro = a.readonly();
        let slice = contiguous(&ro, "p")?;
        if slice.len() != n {
            return Err(value_error(format!(
                "p has {} values, x has {n}",
                slice.len()
            )));
        }
        return f(slice);
    }
    convert_polarity(p, buffer, n)?;
    f(buffer)
}

pub(crate) fn parse_sensor(sensor: (u16, u16)) -> PyResult<SensorGeometry> {
    SensorGeometry::new(sensor.0, sensor.1).map_err(config_error)
}

/// Statuses the tracker reports, in order.
pub(crate) const STATUSES: [TrackStatus; 4] = TrackStatus::ALL;

/// The columns a `*events` argument holds: the columns themselves (as many as `names` lists), or
/// the columns `pyfsft.columns` makes of one structured array (`x, y, t, p`; callers taking
/// fewer use the first ones).
pub(crate) fn event_columns<'py>(
    py: Python<'py>,
    events: &Bound<'py, PyTuple>,
    method: &str,
    names: &str,
) -> PyResult<Bound<'py, PyTuple>> {
    let wanted = names.split(',').count();
    match events.len() {
        1 => py
            .import("pyfsft")?
            .call_method1("columns", (events.get_item(0)?,))?
            .cast_into::<PyTuple>()
            .map_err(Into::into),
        n if n == wanted => Ok(events.clone()),
        n => Err(value_error(format!(
            "{method} takes {names} or one structured array, not {n} arguments"
        ))),
    }
}
