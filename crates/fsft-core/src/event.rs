//! The event model: one change detection of one pixel of an event camera.
//!
//! Sensor pixels have x to the right, y down, and the origin at the top-left pixel. Times are
//! integer microseconds of the sensor clock (`timestamp_micros`); they are converted to seconds
//! only where a filter needs them.

/// The sign of a brightness change.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[repr(u8)]
pub enum Polarity {
    /// Log intensity fell by at least the contrast threshold (OFF, 0).
    Off = 0,
    /// Log intensity rose by at least the contrast threshold (ON, 1).
    On = 1,
}

impl Polarity {
    /// The polarity a stored byte stands for: zero is [`Polarity::Off`], anything else
    /// [`Polarity::On`] (so `0/1`, `bool` and `±1` stores all read correctly).
    #[must_use]
    pub const fn from_byte(byte: u8) -> Self {
        if byte == 0 { Self::Off } else { Self::On }
    }

    /// `0` for OFF, `1` for ON: the byte a [`crate::EventPacket`] stores.
    #[must_use]
    pub const fn as_byte(self) -> u8 {
        self as u8
    }
}

/// One CD (contrast detection) event.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Event {
    /// Column in sensor pixels, `0..width`.
    pub x: u16,
    /// Row in sensor pixels, `0..height`, counted downwards.
    pub y: u16,
    /// Sensor time in microseconds.
    pub timestamp_micros: i64,
    /// Sign of the brightness change.
    pub polarity: Polarity,
}
