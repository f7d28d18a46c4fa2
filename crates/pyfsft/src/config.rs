//! `pyfsft.TrackerConfig`: every tracker parameter, from a variant name, a dict, JSON or TOML.

use fsft_core::TrackerConfig;
use pyo3::exceptions::PyAttributeError;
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

    /// The `kalman` section: its fields read and set in place.
    #[getter]
    fn kalman(slf: Bound<'_, Self>) -> PyConfigSection {
        section(slf, "kalman")
    }

    /// The `fast_path` section: its fields read and set in place.
    #[getter]
    fn fast_path(slf: Bound<'_, Self>) -> PyConfigSection {
        section(slf, "fast_path")
    }

    /// The `slow_path` section: its fields read and set in place.
    #[getter]
    fn slow_path(slf: Bound<'_, Self>) -> PyConfigSection {
        section(slf, "slow_path")
    }

    /// The `ego_motion` section: its fields read and set in place.
    #[getter]
    fn ego_motion(slf: Bound<'_, Self>) -> PyConfigSection {
        section(slf, "ego_motion")
    }

    /// The `evidence` section: its fields read and set in place.
    #[getter]
    fn evidence(slf: Bound<'_, Self>) -> PyConfigSection {
        section(slf, "evidence")
    }

    /// The `speed` section: its fields read and set in place.
    #[getter]
    fn speed(slf: Bound<'_, Self>) -> PyConfigSection {
        section(slf, "speed")
    }

    /// The `identity` section: its fields read and set in place.
    #[getter]
    fn identity(slf: Bound<'_, Self>) -> PyConfigSection {
        section(slf, "identity")
    }

    /// The `ablation` section: its fields read and set in place.
    #[getter]
    fn ablation(slf: Bound<'_, Self>) -> PyConfigSection {
        section(slf, "ablation")
    }

    /// What differs from the defaults, by dotted name: `TrackerConfig()` for the defaults,
    /// `TrackerConfig(ablation.kalman=False, fast_path.window_micros=20000)` otherwise.
    fn __repr__(&self) -> String {
        let (Ok(this), Ok(defaults)) = (
            serde_json::to_value(&self.inner),
            serde_json::to_value(TrackerConfig::default()),
        ) else {
            return format!("TrackerConfig({:?})", self.inner);
        };
        let mut changes = Vec::new();
        differences("", &this, &defaults, &mut changes);
        format!("TrackerConfig({})", changes.join(", "))
    }
}

/// The section `name` of `config`.
fn section(config: Bound<'_, PyTrackerConfig>, name: &str) -> PyConfigSection {
    PyConfigSection {
        owner: config.unbind(),
        section: name.to_owned(),
    }
}

/// One section of a `TrackerConfig` (`config.kalman`): its fields as attributes. Setting one
/// validates the whole configuration first (a `ConfigError` names the parameter) and changes
/// the configuration it came from.
#[pyclass(module = "pyfsft", name = "ConfigSection")]
pub(crate) struct PyConfigSection {
    owner: Py<PyTrackerConfig>,
    section: String,
}

impl PyConfigSection {
    fn fields(&self, py: Python<'_>) -> PyResult<serde_json::Map<String, serde_json::Value>> {
        let all = serde_json::to_value(&self.owner.borrow(py).inner).map_err(value_error)?;
        Ok(all
            .get(&self.section)
            .and_then(serde_json::Value::as_object)
            .cloned()
            .unwrap_or_default())
    }
}

#[pymethods]
impl PyConfigSection {
    fn __getattr__<'py>(&self, py: Python<'py>, name: &str) -> PyResult<Bound<'py, PyAny>> {
        let fields = self.fields(py)?;
        let value = fields.get(name).ok_or_else(|| {
            PyAttributeError::new_err(format!("{} has no field {name:?}", self.section))
        })?;
        py.import("json")?
            .call_method1("loads", (value.to_string(),))
    }

    fn __setattr__(&self, py: Python<'_>, name: &str, value: Bound<'_, PyAny>) -> PyResult<()> {
        if !self.fields(py)?.contains_key(name) {
            return Err(PyAttributeError::new_err(format!(
                "{} has no field {name:?}",
                self.section
            )));
        }
        let text: String = py
            .import("json")?
            .call_method1("dumps", (value,))?
            .extract()?;
        let new: serde_json::Value = serde_json::from_str(&text)
            .map_err(|e| config_error(format!("{}.{name}: {e}", self.section)))?;
        let mut owner = self.owner.borrow_mut(py);
        let mut all = serde_json::to_value(&owner.inner).map_err(value_error)?;
        if let Some(section) = all
            .get_mut(&self.section)
            .and_then(serde_json::Value::as_object_mut)
        {
            section.insert(name.to_owned(), new);
        }
        let inner: TrackerConfig = serde_json::from_value(all)
            .map_err(|e| config_error(format!("{}.{name}: {e}", self.section)))?;
        inner.validate().map_err(config_error)?;
        owner.inner = inner;
        Ok(())
    }

    fn __dir__(&self, py: Python<'_>) -> PyResult<Vec<String>> {
        Ok(self.fields(py)?.keys().cloned().collect())
    }

    fn __repr__(&self, py: Python<'_>) -> PyResult<String> {
        let fields = self.fields(py)?;
        let items: Vec<String> = fields.iter().map(|(k, v)| format!("{k}={v}")).collect();
        Ok(format!("{}({})", self.section, items.join(", ")))
    }
}

/// `name=value` (in Python's spelling) for each leaf of `this` that differs from `defaults`.
fn differences(
    prefix: &str,
    this: &serde_json::Value,
    defaults: &serde_json::Value,
    out: &mut Vec<String>,
) {
    use serde_json::Value;
    match (this, defaults) {
        (Value::Object(a), Value::Object(b)) => {
            for (key, value) in a {
                let name = if prefix.is_empty() {
                    key.clone()
                } else {
                    format!("{prefix}.{key}")
                };
                differences(&name, value, b.get(key).unwrap_or(&Value::Null), out);
            }
        }
        (a, b) if a == b => {}
        (a, _) => {
            let value = match a {
                Value::Bool(true) => "True".to_owned(),
                Value::Bool(false) => "False".to_owned(),
                Value::Null => "None".to_owned(),
                Value::String(s) => format!("{s:?}"),
                other => other.to_string(),
            };
            out.push(format!("{prefix}={value}"));
        }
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
