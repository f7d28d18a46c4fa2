//! Errors raised at the boundary of the core: building packets and describing geometry.

use crate::geometry::SensorGeometry;

/// A sensor geometry or a box that cannot be used.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum GeometryError {
    /// A sensor side is zero.
    #[error("sensor geometry {width}x{height} has no pixels")]
    Empty {
        /// Width given.
        width: u16,
        /// Height given.
        height: u16,
    },
    /// Not of the form `WIDTHxHEIGHT`.
    #[error("cannot read {text:?} as a sensor geometry WIDTHxHEIGHT (e.g. 1280x720)")]
    Unparsable {
        /// The text given.
        text: String,
    },
    /// A box coordinate is NaN or infinite.
    #[error("box (cx {cx}, cy {cy}, w {w}, h {h}) has a non-finite coordinate")]
    BoxNotFinite {
        /// Centre x.
        cx: f32,
        /// Centre y.
        cy: f32,
        /// Width.
        w: f32,
        /// Height.
        h: f32,
    },
    /// A box side is zero or negative.
    #[error("box size {w}x{h} is not positive")]
    BoxEmpty {
        /// Width.
        w: f32,
        /// Height.
        h: f32,
    },
    /// A box does not overlap the sensor at all.
    #[error("box (cx {cx}, cy {cy}, w {w}, h {h}) lies outside the {sensor} sensor")]
    BoxOutsideSensor {
        /// Centre x.
        cx: f32,
        /// Centre y.
        cy: f32,
        /// Width.
        w: f32,
        /// Height.
        h: f32,
        /// The sensor.
        sensor: SensorGeometry,
    },
}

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
    /// The initial box.
    #[error("initial box: {0}")]
    InitialBox(#[from] GeometryError),
}
