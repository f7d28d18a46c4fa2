//! Errors raised at the boundary of the core: building packets and configuring the tracker.
//! [`GeometryError`] (a sensor or a box) lives with the geometry it checks.

pub use crate::geometry::GeometryError;

/// Slices that cannot form an [`crate::EventPacket`].
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum PacketError {
    /// The x, y, timestamp and polarity slices differ in length.
    #[error("packet columns differ in length: x {x}, y {y}, timestamps {t}, polarities {p}")]
    LengthMismatch {
        /// Length of the x column.
        x: usize,
        /// Length of the y column.
        y: usize,
        /// Length of the timestamp column.
        t: usize,
        /// Length of the polarity column.
        p: usize,
    },
    /// The packet window ends before it starts.
    #[error("packet window [{start_micros}, {end_micros}) us ends before it starts")]
    WindowReversed {
        /// Window start, µs.
        start_micros: i64,
        /// Window end, µs.
        end_micros: i64,
    },
}

/// A tracker configuration, sensor or initial box that cannot be used.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ConfigError {
    /// A number outside its range (or NaN).
    #[error("{name} = {value} is outside [{min}, {max}]")]
    OutOfRange {
        /// The parameter.
        name: &'static str,
        /// Its value.
        value: f64,
        /// Lowest accepted.
        min: f64,
        /// Highest accepted.
        max: f64,
    },
    /// Parameters that contradict each other.
    #[error("inconsistent configuration: {detail}")]
    Inconsistent {
        /// Which ones.
        detail: &'static str,
    },
    /// The initial box. The reason is displayed, not a `source()`, so an error chain prints it
    /// once.
    #[error("initial box: {0}")]
    InitialBox(GeometryError),
    /// The sensor geometry (too large for the tracker's planes).
    #[error("sensor: {0}")]
    Sensor(GeometryError),
}

impl From<GeometryError> for ConfigError {
    fn from(e: GeometryError) -> Self {
        Self::InitialBox(e)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_initial_box_error_prints_its_reason_once() {
        let e = ConfigError::from(GeometryError::BoxEmpty { w: 0.0, h: 5.0 });
        let text = format!("{:#}", anyhow::Error::from(e));
        assert_eq!(text, "initial box: box size 0x5 is not positive");
    }
}
