//! Prophesee EVT 3.0: a stream of 16-bit little-endian words, stateful across words and across
//! buffers (and across ROS `EventPacket` messages, which slice one stream).
//!
//! Reference: OpenEB `evt3_event_types.h` / `evt3_decoder.h` and Prophesee's "EVT 3.0 Format"
//! (`../shared/notes/formats.md` §4.1). Word type in bits `[15:12]`:
//!
//! | type | code | effect |
//! |---|---|---|
//! | ADDR_Y | 0x0 | y = bits `[10:0]` |
//! | ADDR_X | 0x2 | one event at (bits `[10:0]`, y, t), polarity bit 11 |
//! | VECT_BASE_X | 0x3 | base x = bits `[10:0]`, vector polarity = bit 11 |
//! | VECT_12 | 0x4 | an event at base x + i for each set bit i of `[11:0]`; base x += 12 |
//! | VECT_8 | 0x5 | the same for `[7:0]`; base x += 8 |
//! | TIME_LOW | 0x6 | t bits `[11:0]` |
//! | CONTINUED_4 | 0x7 | skipped |
//! | TIME_HIGH | 0x8 | t bits `[23:12]` |
//! | EXT_TRIGGER | 0xA | trigger: value bit 0, channel bits `[11:8]` |
//! | IMU | 0xD | skipped |
//! | OTHERS | 0xE | skipped (monitoring), with the CONTINUED words after it |
//! | CONTINUED_12 | 0xF | skipped |
//!
//! Types 0x1, 0x9, 0xB and 0xC are not defined; a stream holding one is corrupt.
//!
//! Time: `t = offset + loops·2²⁴ + (high << 12 | low)` µs. The 24-bit time base wraps every
//! 16.777216 s; as in OpenEB, a TIME_HIGH at least 2¹¹ below the previous one counts a wrap.
//! TIME_LOW is taken as given, even when it steps back a few µs after a repeated TIME_HIGH (seen
//! in real files; the specification defines the time as the concatenation). Words before the
//! first TIME_HIGH followed by a TIME_LOW are skipped: their time is unknown.
//!
//! `offset` is zero for camera files. Files this crate writes from streams that start past 2²⁴ µs
//! (Unix-epoch AEDAT4 times, say) carry a `% time_offset_us N` header entry, a multiple of 2²⁴, so
//! the 24-bit words stay what a sensor would emit and our reader gives back the exact times.

use fsft_core::{EventBuffer, SensorGeometry};

use crate::error::ErrorKind;
use crate::source::{Trigger, WordDecoder};

/// Width of the EVT 3.0 time base, bits.
pub const TIME_BITS: u32 = 24;
/// A TIME_HIGH this many units below the previous one is a wrap of the 24-bit time base.
pub const WRAP_THRESHOLD_HIGH_UNITS: u16 = 1 << 11;
/// Header key holding a time offset (µs, a multiple of 2²⁴) added to every decoded time.
pub const TIME_OFFSET_KEY: &str = "time_offset_us";

const ADDR_Y: u16 = 0x0;
const ADDR_X: u16 = 0x2;
const VECT_BASE_X: u16 = 0x3;
const VECT_12: u16 = 0x4;
const VECT_8: u16 = 0x5;
const TIME_LOW: u16 = 0x6;
const CONTINUED_4: u16 = 0x7;
const TIME_HIGH: u16 = 0x8;
const EXT_TRIGGER: u16 = 0xA;
const IMU: u16 = 0xD;
const OTHERS: u16 = 0xE;
const CONTINUED_12: u16 = 0xF;

/// The EVT 3.0 decoder state, carried across buffers.
#[derive(Clone, Debug)]
pub struct Evt3Decoder {
    width: u32,
    height: u32,
    geometry: Option<SensorGeometry>,
    y: u16,
    base_x: u16,
    vector_polarity: u8,
    time_high: u16,
    time_low: u16,
    loops: i64,
    offset_micros: i64,
    has_high: bool,
    has_time: bool,
    t: i64,
}

impl Evt3Decoder {
    /// A decoder that refuses events outside `geometry` (when given) and adds `offset_micros` to
    /// every time.
    #[must_use]
    pub fn new(geometry: Option<SensorGeometry>, offset_micros: i64) -> Self {
        let (width, height) = geometry.map_or((u32::MAX, u32::MAX), |g| {
            (u32::from(g.width), u32::from(g.height))
        });
        Self {
            width,
            height,
            geometry,
            y: 0,
            base_x: 0,
            vector_polarity: 0,
            time_high: 0,
            time_low: 0,
            loops: 0,
            offset_micros,
            has_high: false,
            has_time: false,
            t: 0,
        }
    }

    #[inline]
    fn update_time(&mut self) {
        let low = i64::from(self.time_high) << 12 | i64::from(self.time_low);
        self.t = self.offset_micros + (self.loops << TIME_BITS) + low;
    }

    #[inline]
    fn outside(&self, x: u32, i: usize) -> (usize, ErrorKind) {
        let geometry = self.geometry.unwrap_or(SensorGeometry {
            width: 0,
            height: 0,
        });
        (
            i,
            ErrorKind::OutsideGeometry {
                x,
                y: u32::from(self.y),
                geometry,
            },
        )
    }

    /// Emits the events of a vector mask of `bits` bits, then advances the base.
    #[inline]
    fn vector(
        &mut self,
        mask: u16,
        bits: u16,
        events: &mut EventBuffer,
        i: usize,
    ) -> Result<(), (usize, ErrorKind)> {
        if self.has_time && mask != 0 {
            let last = u32::from(self.base_x) + 15 - mask.leading_zeros();
            if last >= self.width || u32::from(self.y) >= self.height {
                return Err(self.outside(last.max(u32::from(self.base_x)), i));
            }
            let mut rest = mask;
            while rest != 0 {
                let bit = rest.trailing_zeros() as u16;
                events.push_raw(self.base_x + bit, self.y, self.t, self.vector_polarity);
                rest &= rest - 1;
            }
        }
        self.base_x = self.base_x.wrapping_add(bits);
        Ok(())
    }
}

impl WordDecoder for Evt3Decoder {
    const WORD_BYTES: usize = 2;

    fn decode(
        &mut self,
        bytes: &[u8],
        events: &mut EventBuffer,
        triggers: &mut Vec<Trigger>,
    ) -> Result<(), (usize, ErrorKind)> {
        for (i, pair) in bytes.chunks_exact(2).enumerate() {
            let word = u16::from_le_bytes([pair[0], pair[1]]);
            let payload = word & 0x0FFF;
            match word >> 12 {
                ADDR_Y => self.y = payload & 0x07FF,
                ADDR_X => {
                    if self.has_time {
                        let x = payload & 0x07FF;
                        if u32::from(x) >= self.width || u32::from(self.y) >= self.height {
                            return Err(self.outside(u32::from(x), i * 2));
                        }
                        events.push_raw(x, self.y, self.t, (payload >> 11) as u8);
                    }
                }
                VECT_BASE_X => {
                    self.base_x = payload & 0x07FF;
                    self.vector_polarity = (payload >> 11) as u8;
                }
                VECT_12 => self.vector(payload, 12, events, i * 2)?,
                VECT_8 => self.vector(payload & 0x00FF, 8, events, i * 2)?,
                TIME_LOW => {
                    self.time_low = payload;
                    self.has_time |= self.has_high;
                    self.update_time();
                }
                TIME_HIGH => {
                    if self.has_high && payload + WRAP_THRESHOLD_HIGH_UNITS <= self.time_high {
                        self.loops += 1;
                    }
                    self.time_high = payload;
                    self.has_high = true;
                    self.update_time();
                }
                EXT_TRIGGER => {
                    if self.has_time {
                        triggers.push(Trigger {
                            timestamp_micros: self.t,
                            channel: ((payload >> 8) & 0xF) as u8,
                            value: (payload & 1) as u8,
                        });
                    }
                }
                CONTINUED_4 | IMU | OTHERS | CONTINUED_12 => {}
                _ => {
                    let detail = "word type 0x1, 0x9, 0xB or 0xC is not defined by EVT 3.0";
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

/// Runs of at least this many events sharing (t, y, polarity) with increasing x are written as
/// vector words: a VECT_BASE_X plus one VECT_12 per 12 columns beats one ADDR_X per event from
/// three events on.
pub const MIN_VECTOR_RUN: usize = 3;

const fn word(kind: u16, payload: u16) -> u16 {
    kind << 12 | (payload & 0x0FFF)
}

/// The EVT 3.0 encoder: the inverse of [`Evt3Decoder`], stateful across calls so that a stream
/// may be cut into any number of buffers (or ROS messages).
///
/// It writes TIME_HIGH whenever bits `[23:12]` change (and a TIME_LOW after it, as OpenEB expects),
/// TIME_LOW when bits `[11:0]` change, ADDR_Y when the row changes, and vector words for runs of
/// [`MIN_VECTOR_RUN`] or more events in one row at one time with one polarity. Gaps longer than
/// half the 24-bit range are bridged with extra TIME_HIGH words, so the decoder counts every wrap.
#[derive(Clone, Debug)]
pub struct Evt3Encoder {
    offset_micros: i64,
    /// (loops, high) of the last TIME_HIGH written.
    high: Option<(i64, u16)>,
    low: Option<u16>,
    y: Option<u16>,
}

impl Evt3Encoder {
    /// An encoder whose times are written relative to `offset_micros` (a multiple of 2²⁴; see
    /// [`time_offset_for`]).
    #[must_use]
    pub fn new(offset_micros: i64) -> Self {
        Self {
            offset_micros,
            high: None,
            low: None,
            y: None,
        }
    }

    fn push(out: &mut Vec<u8>, w: u16) {
        out.extend_from_slice(&w.to_le_bytes());
    }

    fn set_time(&mut self, t: i64, out: &mut Vec<u8>) -> Result<(), String> {
        let rel = t - self.offset_micros;
        if rel < 0 {
            return Err(format!(
                "time {t} us precedes the stream's time offset {}",
                self.offset_micros
            ));
        }
        let loops = rel >> TIME_BITS;
        let high = ((rel >> 12) & 0x0FFF) as u16;
        let low = (rel & 0x0FFF) as u16;
        let (mut cur_loops, mut cur_high) = self.high.unwrap_or((0, 0));
        if self.high.is_none() {
            Self::push(out, word(TIME_HIGH, 0));
            cur_high = 0;
            self.low = None;
        }
        if (loops, high) != (cur_loops, cur_high) {
            let backwards = loops < cur_loops
                || (loops == cur_loops && high + WRAP_THRESHOLD_HIGH_UNITS <= cur_high);
            if backwards {
                return Err(format!(
                    "time {t} us goes back more than 8.4 s; sort the events first"
                ));
            }
            while cur_loops < loops {
                if cur_high != 0x0FFF {
                    Self::push(out, word(TIME_HIGH, 0x0FFF));
                }
                cur_loops += 1;
                cur_high = if cur_loops == loops && high < WRAP_THRESHOLD_HIGH_UNITS {
                    high
                } else {
                    0
                };
                Self::push(out, word(TIME_HIGH, cur_high));
            }
            if cur_high != high {
                Self::push(out, word(TIME_HIGH, high));
            }
            self.low = None;
        }
        self.high = Some((loops, high));
        if self.low != Some(low) {
            Self::push(out, word(TIME_LOW, low));
            self.low = Some(low);
        }
        Ok(())
    }

    /// Appends the words for `events` (time-ordered, small backward steps allowed) and
    /// `triggers` (merged in by time) to `out`.
    ///
    /// # Errors
    /// A coordinate above 2047, a trigger channel above 15, or a time that precedes the offset or
    /// steps back by more than half the 24-bit range; the message names the event.
    pub fn encode(
        &mut self,
        events: &fsft_core::EventPacket<'_>,
        triggers: &[Trigger],
        out: &mut Vec<u8>,
    ) -> Result<(), String> {
        let (xs, ys, ts, ps) = (
            events.x(),
            events.y(),
            events.timestamp_micros(),
            events.polarity(),
        );
        let mut next_trigger = 0;
        let mut i = 0;
        while i < xs.len() || next_trigger < triggers.len() {
            let trigger_first = next_trigger < triggers.len()
                && (i == xs.len() || triggers[next_trigger].timestamp_micros <= ts[i]);
            if trigger_first {
                let trigger = triggers[next_trigger];
                if trigger.channel > 15 {
                    return Err(format!(
                        "trigger channel {} does not fit EVT 3.0's 4 bits",
                        trigger.channel
                    ));
                }
                self.set_time(trigger.timestamp_micros, out)?;
                let payload = u16::from(trigger.channel) << 8 | u16::from(trigger.value & 1);
                Self::push(out, word(EXT_TRIGGER, payload));
                next_trigger += 1;
                continue;
            }
            let (x, y, t, p) = (xs[i], ys[i], ts[i], u16::from(ps[i] != 0));
            if x > 0x07FF || y > 0x07FF {
                return Err(format!(
                    "event {i} at ({x}, {y}) does not fit EVT 3.0's 11-bit coordinates"
                ));
            }
            self.set_time(t, out)?;
            if self.y != Some(y) {
                Self::push(out, word(ADDR_Y, y));
                self.y = Some(y);
            }
            let mut end = i + 1;
            while end < xs.len()
                && ts[end] == t
                && ys[end] == y
                && u16::from(ps[end] != 0) == p
                && xs[end] > xs[end - 1]
                && xs[end] <= 0x07FF
            {
                end += 1;
            }
            if end - i >= MIN_VECTOR_RUN {
                let mut base = x;
                Self::push(out, word(VECT_BASE_X, p << 11 | base));
                let mut k = i;
                while k < end {
                    if xs[k] >= base + 12 {
                        base = xs[k];
                        Self::push(out, word(VECT_BASE_X, p << 11 | base));
                    }
                    let mut mask = 0u16;
                    while k < end && xs[k] < base + 12 {
                        mask |= 1 << (xs[k] - base);
                        k += 1;
                    }
                    Self::push(out, word(VECT_12, mask));
                    base += 12;
                }
            } else {
                for &x in &xs[i..end] {
                    Self::push(out, word(ADDR_X, p << 11 | x));
                }
            }
            i = end;
        }
        Ok(())
    }
}

/// The time offset a writer uses for a stream whose first time is `first_micros`: the largest
/// multiple of 2²⁴ µs not above it (zero for camera streams, which start below 16.78 s... or
/// anywhere in their first wrap).
#[must_use]
pub fn time_offset_for(first_micros: i64) -> i64 {
    first_micros.div_euclid(1 << TIME_BITS) << TIME_BITS
}

#[cfg(test)]
mod tests {
    use super::*;
    use fsft_core::{Event, Polarity};

    fn decode_all(bytes: &[u8], offset: i64) -> (EventBuffer, Vec<Trigger>) {
        let mut decoder = Evt3Decoder::new(None, offset);
        let (mut events, mut triggers) = (EventBuffer::default(), Vec::new());
        decoder.decode(bytes, &mut events, &mut triggers).unwrap();
        (events, triggers)
    }

    #[test]
    fn vector_words_expand_to_consecutive_columns() {
        let words = [
            word(TIME_HIGH, 1),
            word(TIME_LOW, 5),
            word(ADDR_Y, 7),
            word(VECT_BASE_X, 1 << 11 | 0x064),
            word(VECT_12, 0b1000_0000_0101),
            word(VECT_8, 0b0000_0011),
        ];
        let bytes: Vec<u8> = words.iter().flat_map(|w| w.to_le_bytes()).collect();
        let (events, _) = decode_all(&bytes, 0);
        assert_eq!(events.x, vec![100, 102, 111, 112, 113]);
        assert!(events.y.iter().all(|&y| y == 7));
        assert!(events.timestamp_micros.iter().all(|&t| t == 4096 + 5));
        assert!(events.polarity.iter().all(|&p| p == 1));
    }

    #[test]
    fn words_before_the_first_time_are_skipped() {
        let words = [
            word(ADDR_Y, 3),
            word(ADDR_X, 4),
            word(TIME_HIGH, 0),
            word(ADDR_X, 5),
            word(TIME_LOW, 9),
            word(ADDR_X, 6),
        ];
        let bytes: Vec<u8> = words.iter().flat_map(|w| w.to_le_bytes()).collect();
        let (events, _) = decode_all(&bytes, 0);
        assert_eq!(events.x, vec![6]);
        assert_eq!(events.timestamp_micros, vec![9]);
    }

    #[test]
    fn time_high_wrap_counts_a_loop() {
        let words = [
            word(TIME_HIGH, 0xFFF),
            word(TIME_LOW, 0xFFF),
            word(ADDR_X, 1),
            word(TIME_HIGH, 0),
            word(TIME_LOW, 1),
            word(ADDR_X, 2),
        ];
        let bytes: Vec<u8> = words.iter().flat_map(|w| w.to_le_bytes()).collect();
        let (events, _) = decode_all(&bytes, 0);
        assert_eq!(events.timestamp_micros, vec![(1 << 24) - 1, (1 << 24) + 1]);
    }

    #[test]
    fn state_carries_across_buffers_cut_anywhere() {
        let events: EventBuffer = (0..200u16)
            .map(|i| Event {
                x: i % 40 + (i / 7),
                y: i / 9,
                timestamp_micros: i64::from(i) * 37_000,
                polarity: Polarity::from_byte(u8::from(i % 3 == 0)),
            })
            .collect();
        let mut bytes = Vec::new();
        Evt3Encoder::new(0)
            .encode(&events.as_packet(), &[], &mut bytes)
            .unwrap();
        for cut in [2, 4, 10, (bytes.len() / 2) & !1] {
            let mut decoder = Evt3Decoder::new(None, 0);
            let mut back = EventBuffer::default();
            decoder
                .decode(&bytes[..cut], &mut back, &mut Vec::new())
                .unwrap();
            decoder
                .decode(&bytes[cut..], &mut back, &mut Vec::new())
                .unwrap();
            assert_eq!(back, events, "cut at {cut}");
        }
    }

    #[test]
    fn long_gaps_and_offsets_round_trip() {
        let base = 1_589_163_147_368_868_i64;
        let times = [
            base,
            base + 5,
            base + 20_000_000,
            base + 200_000_000,
            base + 200_000_001,
        ];
        let events: EventBuffer = times
            .iter()
            .enumerate()
            .map(|(i, &t)| Event {
                x: i as u16,
                y: 1,
                timestamp_micros: t,
                polarity: Polarity::On,
            })
            .collect();
        let offset = time_offset_for(base);
        let mut bytes = Vec::new();
        let triggers = [Trigger {
            timestamp_micros: base + 7,
            channel: 6,
            value: 1,
        }];
        Evt3Encoder::new(offset)
            .encode(&events.as_packet(), &triggers, &mut bytes)
            .unwrap();
        let (back, back_triggers) = decode_all(&bytes, offset);
        assert_eq!(back, events);
        assert_eq!(back_triggers, triggers);
    }

    #[test]
    fn runs_become_vectors_and_decode_identically() {
        let events: EventBuffer = [10u16, 11, 12, 15, 30, 31, 60]
            .iter()
            .map(|&x| Event {
                x,
                y: 9,
                timestamp_micros: 100,
                polarity: Polarity::Off,
            })
            .collect();
        let mut bytes = Vec::new();
        Evt3Encoder::new(0)
            .encode(&events.as_packet(), &[], &mut bytes)
            .unwrap();
        assert!(
            bytes
                .chunks_exact(2)
                .any(|w| u16::from_le_bytes([w[0], w[1]]) >> 12 == VECT_12)
        );
        assert!(
            bytes.len() / 2 < 3 + events.len(),
            "vectors should save words"
        );
        assert_eq!(decode_all(&bytes, 0).0, events);
    }

    #[test]
    fn out_of_geometry_is_an_error_with_offset() {
        let words = [
            word(TIME_HIGH, 0),
            word(TIME_LOW, 0),
            word(ADDR_Y, 700),
            word(ADDR_X, 10),
            word(ADDR_Y, 800),
            word(ADDR_X, 10),
        ];
        let bytes: Vec<u8> = words.iter().flat_map(|w| w.to_le_bytes()).collect();
        let mut decoder = Evt3Decoder::new(Some(SensorGeometry::EVK4_HD), 0);
        let mut events = EventBuffer::default();
        let (at, kind) = decoder
            .decode(&bytes, &mut events, &mut Vec::new())
            .unwrap_err();
        assert_eq!(at, 10);
        assert_eq!(events.len(), 1);
        assert!(matches!(
            kind,
            ErrorKind::OutsideGeometry { x: 10, y: 800, .. }
        ));
    }
}
