//! Prophesee EVT 2.0: a stream of 32-bit little-endian words.
//!
//! Reference: OpenEB `evt2_event_types.h` (`../shared/notes/formats.md` §4.2). Type in bits
//! `[31:28]`:
//!
//! | type | code | layout |
//! |---|---|---|
//! | CD_OFF / CD_ON | 0x0 / 0x1 | y `[10:0]`, x `[21:11]`, t bits `[5:0]` in `[27:22]`; polarity = type |
//! | TIME_HIGH | 0x8 | t bits `[33:6]` in `[27:0]` |
//! | EXT_TRIGGER | 0xA | value `[0]`, channel `[12:8]`, t bits `[5:0]` in `[27:22]` |
//! | IMU, OTHER, CONTINUED | 0xD, 0xE, 0xF | skipped |
//!
//! Other types are corrupt. `t = loops·2³⁴ + (high << 6 | low6)` µs; a TIME_HIGH more than half
//! its range below the previous one counts a wrap (every 4.77 h). Words before the first
//! TIME_HIGH are skipped: their time is unknown.

use fsft_core::{EventBuffer, SensorGeometry};

use crate::error::ErrorKind;
use crate::source::{Bounds, Trigger, WordDecoder};

const CD_OFF: u32 = 0x0;
const CD_ON: u32 = 0x1;
const TIME_HIGH: u32 = 0x8;
const EXT_TRIGGER: u32 = 0xA;
const IMU: u32 = 0xD;
const OTHER: u32 = 0xE;
const CONTINUED: u32 = 0xF;
/// TIME_HIGH holds 28 bits.
const HIGH_RANGE: u32 = 1 << 28;

/// The EVT 2.0 decoder state.
#[derive(Clone, Debug)]
pub struct Evt2Decoder {
    bounds: Bounds,
    time_high: u32,
    loops: i64,
    has_high: bool,
    base_micros: i64,
}

impl Evt2Decoder {
    /// A decoder that refuses events outside `geometry`, when given.
    #[must_use]
    pub fn new(geometry: Option<SensorGeometry>) -> Self {
        Self {
            bounds: Bounds::new(geometry),
            time_high: 0,
            loops: 0,
            has_high: false,
            base_micros: 0,
        }
    }
}

impl WordDecoder for Evt2Decoder {
    const WORD_BYTES: usize = 4;

    fn decode(
        &mut self,
        bytes: &[u8],
        events: &mut EventBuffer,
        triggers: &mut Vec<Trigger>,
    ) -> Result<(), (usize, ErrorKind)> {
        for (i, quad) in bytes.chunks_exact(4).enumerate() {
            let word = u32::from_le_bytes([quad[0], quad[1], quad[2], quad[3]]);
            let low6 = i64::from((word >> 22) & 0x3F);
            match word >> 28 {
                kind @ (CD_OFF | CD_ON) => {
                    if self.has_high {
                        let y = word & 0x7FF;
                        let x = (word >> 11) & 0x7FF;
                        if self.bounds.excludes(x, y) {
                            return Err((i * 4, self.bounds.outside(x, y)));
                        }
                        events.push_raw(x as u16, y as u16, self.base_micros | low6, kind as u8);
                    }
                }
                TIME_HIGH => {
                    let high = word & 0x0FFF_FFFF;
                    if self.has_high && high + HIGH_RANGE / 2 <= self.time_high {
                        self.loops += 1;
                    }
                    self.time_high = high;
                    self.has_high = true;
                    self.base_micros = (self.loops << 34) + (i64::from(high) << 6);
                }
                EXT_TRIGGER => {
                    if self.has_high {
                        triggers.push(Trigger {
                            timestamp_micros: self.base_micros | low6,
                            channel: ((word >> 8) & 0x1F) as u8,
                            value: (word & 1) as u8,
                        });
                    }
                }
                IMU | OTHER | CONTINUED => {}
                _ => {
                    let detail = "word type not defined by EVT 2.0";
                    return Err((
                        i * 4,
                        ErrorKind::CorruptWord {
                            word,
                            width: 8,
                            detail,
                        },
                    ));
                }
            }
        }
        Ok(())
    }
}
