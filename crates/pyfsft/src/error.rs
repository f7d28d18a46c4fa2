//! The binding's exceptions (all `PyfsftError`s but the `ValueError`s of wrong arrays) and the
//! one conversion into each.

use pyo3::create_exception;
use pyo3::exceptions::{PyException, PyValueError};
use pyo3::prelude::*;

create_exception!(
    _pyfsft,
    PyfsftError,
    PyException,
    "Base of every pyfsft error."
);
create_exception!(
    _pyfsft,
    FormatError,
    PyfsftError,
    "A file that cannot be read: unknown format, truncated or corrupt (the message says where)."
);
create_exception!(
    _pyfsft,
    ConfigError,
    PyfsftError,
    "An invalid tracker configuration or initial box (the message names the parameter)."
);

create_exception!(
    _pyfsft,
    AnnotationError,
    PyfsftError,
    "Keyframes that cannot be fitted, or a time outside the annotated span (the message says which)."
);

pub(crate) fn config_error(e: impl std::fmt::Display) -> PyErr {
    ConfigError::new_err(e.to_string())
}

pub(crate) fn format_error(e: &aeuav_io::Error) -> PyErr {
    FormatError::new_err(format!("{e:#}"))
}

pub(crate) fn value_error(e: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(e.to_string())
}
