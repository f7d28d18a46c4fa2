//! The binding's exceptions and the one conversion into each. Each also derives from the
//! builtin a Python caller would catch: `FormatError`, `ConfigError` and `AnnotationError` are
//! `ValueError`s, a failing read is a `ReadError` (an `OSError`), a missing file a
//! `MissingFileError` (a `FileNotFoundError`); an array of the wrong dtype (or not an array) where
//! events are expected is a `DtypeError` (a `TypeError`); all are `PyfsftError`s. Arrays of the
//! right type but the wrong shape or layout (not contiguous, lengths that differ) are plain
//! `ValueError`s.
//!
//! Multiple bases cannot be declared with `create_exception!`, so the classes are made once,
//! with `type(name, bases, namespace)`, the first time the module or an error needs them.

use pyo3::create_exception;
use pyo3::exceptions::{PyException, PyFileNotFoundError, PyOSError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyDict, PyTuple, PyType};

create_exception!(
    _pyfsft,
    PyfsftError,
    PyException,
    "Base of every pyfsft error."
);

/// One exception class made with `type()`: its cell, name, doc, and bases.
struct Class {
    cell: PyOnceLock<Py<PyType>>,
    name: &'static str,
    doc: &'static str,
    bases: fn(Python<'_>) -> Vec<Bound<'_, PyType>>,
}

impl Class {
    fn get<'py>(&'static self, py: Python<'py>) -> PyResult<Bound<'py, PyType>> {
        let class = self.cell.get_or_try_init(py, || -> PyResult<Py<PyType>> {
            let namespace = PyDict::new(py);
            namespace.set_item("__doc__", self.doc)?;
            namespace.set_item("__module__", "pyfsft")?;
            let bases = PyTuple::new(py, (self.bases)(py))?;
            let made = py
                .get_type::<PyType>()
                .call1((self.name, bases, namespace))?;
            Ok(made.cast_into::<PyType>()?.unbind())
        })?;
        Ok(class.bind(py).clone())
    }

    fn err(&'static self, message: String) -> PyErr {
        Python::attach(|py| match self.get(py) {
            Ok(class) => PyErr::from_type(class, message),
            Err(e) => e,
        })
    }
}

static FORMAT: Class = Class {
    cell: PyOnceLock::new(),
    name: "FormatError",
    doc: "A file that cannot be read: unknown format, truncated or corrupt (the message says \
          where). Also a ValueError.",
    bases: |py| vec![py.get_type::<PyfsftError>(), py.get_type::<PyValueError>()],
};

static READ: Class = Class {
    cell: PyOnceLock::new(),
    name: "ReadError",
    doc: "A file that cannot be opened or read (the operating system's reason). Also an OSError.",
    bases: |py| {
        let format = FORMAT
            .get(py)
            .unwrap_or_else(|_| py.get_type::<PyfsftError>());
        vec![format, py.get_type::<PyOSError>()]
    },
};

static MISSING: Class = Class {
    cell: PyOnceLock::new(),
    name: "MissingFileError",
    doc: "A file that does not exist. Also a FileNotFoundError.",
    bases: |py| {
        let read = READ
            .get(py)
            .unwrap_or_else(|_| py.get_type::<PyfsftError>());
        vec![read, py.get_type::<PyFileNotFoundError>()]
    },
};

static CONFIG: Class = Class {
    cell: PyOnceLock::new(),
    name: "ConfigError",
    doc: "An invalid tracker configuration or initial box (the message names the parameter). \
          Also a ValueError.",
    bases: |py| vec![py.get_type::<PyfsftError>(), py.get_type::<PyValueError>()],
};

static ANNOTATION: Class = Class {
    cell: PyOnceLock::new(),
    name: "AnnotationError",
    doc: "Keyframes that cannot be fitted, or a time outside the annotated span (the message \
          says which). Also a ValueError.",
    bases: |py| vec![py.get_type::<PyfsftError>(), py.get_type::<PyValueError>()],
};

static DTYPE: Class = Class {
    cell: PyOnceLock::new(),
    name: "DtypeError",
    doc: "An array of the wrong dtype, or something else than an array, where events are \
          expected (the message names the argument, the dtype wanted and the one given). Also a \
          TypeError.",
    bases: |py| vec![py.get_type::<PyfsftError>(), py.get_type::<PyTypeError>()],
};

/// Adds every exception class to the module.
pub(crate) fn add_to(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("PyfsftError", py.get_type::<PyfsftError>())?;
    for class in [&FORMAT, &READ, &MISSING, &CONFIG, &ANNOTATION, &DTYPE] {
        m.add(class.name, class.get(py)?)?;
    }
    Ok(())
}

/// `pyfsft.FormatError`, with `new_err` as `create_exception!`'s types have it.
pub(crate) struct FormatError;

impl FormatError {
    pub(crate) fn new_err(message: impl Into<String>) -> PyErr {
        FORMAT.err(message.into())
    }
}

/// `pyfsft.ConfigError`.
pub(crate) struct ConfigError;

impl ConfigError {
    pub(crate) fn new_err(message: impl Into<String>) -> PyErr {
        CONFIG.err(message.into())
    }
}

/// `pyfsft.AnnotationError`.
pub(crate) struct AnnotationError;

impl AnnotationError {
    pub(crate) fn new_err(message: impl Into<String>) -> PyErr {
        ANNOTATION.err(message.into())
    }
}

/// `pyfsft.DtypeError`.
pub(crate) struct DtypeError;

impl DtypeError {
    pub(crate) fn new_err(message: impl Into<String>) -> PyErr {
        DTYPE.err(message.into())
    }
}

/// An I/O fault as the matching class: `MissingFileError` for a file that is not there, else
/// `ReadError`.
pub(crate) fn io_error(message: String, e: &std::io::Error) -> PyErr {
    if e.kind() == std::io::ErrorKind::NotFound {
        MISSING.err(message)
    } else {
        READ.err(message)
    }
}

pub(crate) fn config_error(e: impl std::fmt::Display) -> PyErr {
    ConfigError::new_err(e.to_string())
}

pub(crate) fn format_error(e: &aeuav_io::Error) -> PyErr {
    match &e.kind {
        aeuav_io::ErrorKind::Io(io) => io_error(format!("{e:#}"), io),
        _ => FormatError::new_err(format!("{e:#}")),
    }
}

pub(crate) fn value_error(e: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(e.to_string())
}
