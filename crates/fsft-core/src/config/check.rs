//! The range checks every section's `validate` uses; each names the parameter it refuses.

use crate::error::ConfigError;

pub(crate) fn count_in(
    name: &'static str,
    value: usize,
    min: usize,
    max: usize,
) -> Result<(), ConfigError> {
    if (min..=max).contains(&value) {
        Ok(())
    } else {
        Err(ConfigError::OutOfRange {
            name,
            value: value as f64,
            min: min as f64,
            max: max as f64,
        })
    }
}

pub(crate) fn positive(name: &'static str, value: f32) -> Result<(), ConfigError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(ConfigError::OutOfRange {
            name,
            value: f64::from(value),
            min: 0.0,
            max: f64::INFINITY,
        })
    }
}

pub(crate) fn non_negative(name: &'static str, value: f32) -> Result<(), ConfigError> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(ConfigError::OutOfRange {
            name,
            value: f64::from(value),
            min: 0.0,
            max: f64::INFINITY,
        })
    }
}

pub(crate) fn in_range(
    name: &'static str,
    value: f32,
    min: f64,
    max: f64,
) -> Result<(), ConfigError> {
    let v = f64::from(value);
    if value.is_finite() && v >= min && v <= max {
        Ok(())
    } else {
        Err(ConfigError::OutOfRange {
            name,
            value: v,
            min,
            max,
        })
    }
}

/// A span of time that is 0 (off) up to an hour, µs.
pub(crate) fn span_micros(name: &'static str, value: i64) -> Result<(), ConfigError> {
    const HOUR_MICROS: i64 = 3_600_000_000;
    if (0..=HOUR_MICROS).contains(&value) {
        Ok(())
    } else {
        Err(ConfigError::OutOfRange {
            name,
            value: value as f64,
            min: 0.0,
            max: HOUR_MICROS as f64,
        })
    }
}
