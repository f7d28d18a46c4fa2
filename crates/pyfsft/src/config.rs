//! `pyfsft.TrackerConfig`: every tracker parameter, from a variant name, a dict, JSON or TOML.

use fsft_core::TrackerConfig;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::error::{config_error, value_error};

/// Every tracker parameter, with its unit and default (see `fsft_core::TrackerConfig`).
#[pyclass(module = "pyfsft", name = "TrackerConfig")]
#[derive(Clone, Debug, Default)]
pub(crate) struct PyTrackerConfig {
    pub(crate) inner: TrackerConfig,
}

#[pymethods]
impl PyTrackerConfig {
    /// The defaults, or the named ablation variant (`fsft_core::Variant`'s names: `full`,
    /// `without-kalman`, `without-direction`, `without-correction`, `origin`, …).
    #[new]
    #[pyo3(signature = (variant = "full"))]
    fn new(variant: &str) -> PyResult<Self> {
        let v: fsft_core::Variant = variant
            .parse()
            .map_err(|e: fsft_core::UnknownVariant| config_error(e.to_string()))?;
        Ok(Self {
            inner: TrackerConfig::variant(v),
        })
    }

    /// From a nested dict (missing keys take their defaults; unknown keys are errors).
    #[staticmethod]
    fn from_dict(py: Python<'_>, values: &Bound<'_, PyDict>) -> PyResult<Self> {
        reject_non_finite(values, "")?;
        let json = py.import("json")?.call_method1("dumps", (values,))?;
        Self::from_json(&json.extract::<String>()?)
    }

    /// From JSON text.
    #[staticmethod]
    fn from_json(text: &str) -> PyResult<Self> {
        let inner: TrackerConfig = serde_json::from_str(text).map_err(config_error)?;
        inner.validate().map_err(config_error)?;
        Ok(Self { inner })
    }

    /// From TOML text (the CLI's `--config` format).
    #[staticmethod]
    fn from_toml(text: &str) -> PyResult<Self> {
        let inner: TrackerConfig = toml::from_str(text).map_err(config_error)?;
        inner.validate().map_err(config_error)?;
        Ok(Self { inner })
    }

    /// As a nested dict.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let text = serde_json::to_string(&self.inner).map_err(value_error)?;
        py.import("json")?.call_method1("loads", (text,))
    }

    /// As TOML text.
    fn to_toml(&self) -> PyResult<String> {
        toml::to_string(&self.inner).map_err(value_error)
    }

    fn __repr__(&self) -> String {
        format!("TrackerConfig({:?})", self.inner)
    }
}

/// A NaN or infinite value anywhere in a config dict is a `ConfigError` naming its key (JSON,
/// the route into the config, cannot carry it).
fn reject_non_finite(values: &Bound<'_, PyDict>, prefix: &str) -> PyResult<()> {
    for (key, value) in values.iter() {
        let name = format!("{prefix}{}", key.str()?);
        if let Ok(inner) = value.cast::<PyDict>() {
            reject_non_finite(inner, &format!("{name}."))?;
        } else if let Ok(v) = value.extract::<f64>()
            && !v.is_finite()
        {
            return Err(config_error(format!("{name} is {v}, not a finite number")));
        }
    }
    Ok(())
}
