//! Prophesee DAT (legacy `.dat`, e.g. N-CARS and the Gen1/Gen4 automotive datasets).
//!
//! Reference: prophesee-automotive-dataset-toolbox `dat_events_tools.py`
//! (`../shared/notes/formats.md` §4.4). After the `% ` header lines come one byte of event type
//! and one byte of event size (both only when there is a header), then 8-byte records: `u32` t
//! (µs) and `u32` data with x in bits `[13:0]`, y in `[27:14]` and polarity in bit 28. The `u32` time
//! wraps after 71.6 min; a step back of more than half its range counts a wrap.

use fsft_core::{EventBuffer, SensorGeometry};

use crate::error::ErrorKind;
use crate::source::{Bounds, Trigger, WordDecoder};

/// Bytes of one DAT CD record.
pub const RECORD_BYTES: usize = 8;

/// The DAT decoder state.
#[derive(Clone, Debug)]
pub struct DatDecoder {
    bounds: Bounds,
    last_raw: Option<u32>,
    loops: i64,
}

impl DatDecoder {
    /// A decoder that refuses events outside `geometry`, when given.
    #[must_use]
    pub fn new(geometry: Option<SensorGeometry>) -> Self {
        Self {
            bounds: Bounds::new(geometry),
            last_raw: None,
            loops: 0,
        }
    }
}

impl WordDecoder for DatDecoder {
    const WORD_BYTES: usize = RECORD_BYTES;

    fn decode(
        &mut self,
        bytes: &[u8],
        events: &mut EventBuffer,
        _triggers: &mut Vec<Trigger>,
    ) -> Result<(), (usize, ErrorKind)> {
        for (i, record) in bytes.chunks_exact(RECORD_BYTES).enumerate() {
            let t = u32::from_le_bytes([record[0], record[1], record[2], record[3]]);
            let data = u32::from_le_bytes([record[4], record[5], record[6], record[7]]);
            let x = data & 0x3FFF;
            let y = (data >> 14) & 0x3FFF;
            if self.bounds.excludes(x, y) {
                return Err((i * RECORD_BYTES, self.bounds.outside(x, y)));
            }
            if self
                .last_raw
                .is_some_and(|last| last > t && last - t > 1 << 31)
            {
                self.loops += 1;
            }
            self.last_raw = Some(t);
            let polarity = ((data >> 28) & 1) as u8;
            events.push_raw(
                x as u16,
                y as u16,
                (self.loops << 32) + i64::from(t),
                polarity,
            );
        }
        Ok(())
    }
}
