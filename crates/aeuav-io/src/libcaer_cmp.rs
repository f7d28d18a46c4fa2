//! `libcaer_cmp`: the compressed 16-bit event encoding of ros-event-camera's libcaer driver
//! (DAVIS/DVXplorer), as found in ROS 2 `EventPacket` messages.
//!
//! Reference: event_camera_codecs `libcaer_cmp_types.h` and `libcaer_cmp_decoder.h`. Code in
//! bits `[15:12]`:
//!
//! | code | name | effect |
//! |---|---|---|
//! | 0 | TIME_HIGH | t bits `[23:12]` = `[11:0]` |
//! | 1 | TIME_LOW | t bits `[11:0]` = `[11:0]` |
//! | 2 | ADDR_X | x = `[10:0]` |
//! | 3 | ADDR_Y | one event at (x, `[10:0]`), polarity bit 11 |
//! | 4 | VECT_BASE_Y | base y = `[10:0]`, polarity bit 11 |
//! | 5 | VECT_8 | an event at (x, base y + i) per set bit i of `[7:0]`; base y += 8 |
//!
//! Time, in µs: `time_base / 1000 + (high | low)`, where `time_base` is the message's sensor
//! time in ns. Unlike EVT 3.0, the time state restarts with each message; x, the vector base
//! and the vector polarity carry over (as in the reference decoder). Other codes are refused.

use fsft_core::{EventBuffer, SensorGeometry};

use crate::error::ErrorKind;

/// The `libcaer_cmp` decoder state that persists across messages.
#[derive(Clone, Debug, Default)]
pub struct LibcaerCmpDecoder {
    x: u16,
    base_y: u16,
    polarity: u8,
}

impl LibcaerCmpDecoder {
    /// A fresh decoder.
    #[must_use]
    pub fn new() -> Self {
        Self::default()
    }

    /// Decodes one message payload with its `time_base` (ns), refusing events outside `geometry`.
    /// On a fault returns the payload byte offset and the problem.
    pub fn decode_message(
        &mut self,
        payload: &[u8],
        time_base_nanos: u64,
        geometry: SensorGeometry,
        events: &mut EventBuffer,
    ) -> Result<(), (usize, ErrorKind)> {
        let base_micros = (time_base_nanos / 1000) as i64;
        let (mut high, mut low) = (0i64, 0i64);
        let outside = |x: u16, y: u16| ErrorKind::OutsideGeometry {
            x: u32::from(x),
            y: u32::from(y),
            geometry,
        };
        if !payload.len().is_multiple_of(2) {
            let detail = format!(
                "libcaer_cmp payload of {} bytes is not whole 16-bit words",
                payload.len()
            );
            return Err((payload.len() - 1, ErrorKind::Truncated { detail }));
        }
        for (i, pair) in payload.chunks_exact(2).enumerate() {
            let word = u16::from_le_bytes([pair[0], pair[1]]);
            let rest = word & 0x0FFF;
            let t = base_micros + (high | low);
            match word >> 12 {
                0 => high = i64::from(rest) << 12,
                1 => low = i64::from(rest),
                2 => self.x = rest & 0x07FF,
                3 => {
                    let y = rest & 0x07FF;
                    if !geometry.contains(self.x, y) {
                        return Err((i * 2, outside(self.x, y)));
                    }
                    events.push_raw(self.x, y, t, (rest >> 11) as u8);
                }
                4 => {
                    self.base_y = rest & 0x07FF;
                    self.polarity = (rest >> 11) as u8;
                }
                5 => {
                    let mut mask = rest & 0x00FF;
                    while mask != 0 {
                        let y = self.base_y + mask.trailing_zeros() as u16;
                        if !geometry.contains(self.x, y) {
                            return Err((i * 2, outside(self.x, y)));
                        }
                        events.push_raw(self.x, y, t, self.polarity);
                        mask &= mask - 1;
                    }
                    self.base_y = self.base_y.wrapping_add(8);
                }
                _ => {
                    let detail = "libcaer_cmp code above 5 (VECT_12 and beyond are not produced by the driver)";
                    return Err((
                        i * 2,
                        ErrorKind::CorruptWord {
                            word: u32::from(word),
                            width: 4,
                            detail,
                        },
                    ));
                }
            }
        }
        Ok(())
    }
}
