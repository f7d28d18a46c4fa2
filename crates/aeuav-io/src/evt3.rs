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
use crate::source::{Bounds, Trigger, WordDecoder};

#[cfg(target_arch = "x86_64")]
mod avx2;
#[cfg(target_arch = "x86_64")]
use avx2::{Blocks, LANES};

/// Without AVX2 there is no block loop: the scalar loop decodes every common word.
#[cfg(not(target_arch = "x86_64"))]
#[derive(Clone, Copy, Debug)]
enum Blocks {}

#[cfg(not(target_arch = "x86_64"))]
const LANES: usize = 8;

#[cfg(not(target_arch = "x86_64"))]
impl Blocks {
    fn detect() -> Option<Self> {
        None
    }

    fn run(self, _: &mut Hot, _: &[u8], _: &mut Scratch) -> usize {
        match self {}
    }

    fn flush(self, _: &Scratch, _: usize, _: i64, _: &mut EventBuffer) -> (u16, u16) {
        match self {}
    }
}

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

/// The EVT 3.0 decoder state that carries across words and buffers.
#[derive(Clone, Copy, Debug, Default)]
struct State {
    y: u16,
    base_x: u16,
    vector_polarity: u8,
    time_high: u16,
    time_low: u16,
    loops: i64,
    has_high: bool,
    has_time: bool,
}

impl State {
    #[inline]
    fn time(&self, offset_micros: i64) -> i64 {
        offset_micros
            + (self.loops << TIME_BITS)
            + (i64::from(self.time_high) << 12 | i64::from(self.time_low))
    }
}

/// Word types the branch-free loop does not handle inline: vectors, triggers and the undefined
/// types (`0x1`, `0x9`, `0xB`, `0xC`).
const RARE_TYPES: u16 = 1 << VECT_BASE_X
    | 1 << VECT_12
    | 1 << VECT_8
    | 1 << EXT_TRIGGER
    | 1 << 0x1
    | 1 << 0x9
    | 1 << 0xB
    | 1 << 0xC;

const ROLE_Y: u16 = 1;
const ROLE_LOW: u16 = 2;
const ROLE_HIGH: u16 = 4;
const ROLE_X: u16 = 8;
/// What each word type does in the common-word loop (a table, so that no branch is derived).
const WORD_ROLES: [u16; 16] = {
    let mut roles = [0; 16];
    roles[ADDR_Y as usize] = ROLE_Y;
    roles[TIME_LOW as usize] = ROLE_LOW;
    roles[TIME_HIGH as usize] = ROLE_HIGH;
    roles[ADDR_X as usize] = ROLE_X;
    roles
};

/// Most events a single word can produce (VECT_12).
const MAX_EVENTS_PER_WORD: usize = 12;

/// Slots of the scratch block (a power of two: indices are masked, so the compiler needs no
/// bounds check, and the flush rule keeps every index below it, so the mask never wraps).
const SCRATCH_SLOTS: usize = 4096;
const SCRATCH_MASK: usize = SCRATCH_SLOTS - 1;
/// Words handed to the common-word loop at a time: their ADDR_X events always fit the block.
const BLOCK_WORDS: usize = 2048;

/// Decoded events of the fast path, before they are appended to the caller's columns: `packed`
/// holds `x | polarity << 11 | y << 16`, `t` the 24-bit time `high << 12 | low` (two 4-byte
/// stores a word). The slots filled between two flushes share one time base (`offset +
/// loops·2²⁴`): a wrap of the time base flushes first.
#[derive(Clone, Debug)]
struct Scratch {
    packed: Box<[u32; SCRATCH_SLOTS]>,
    t: Box<[u32; SCRATCH_SLOTS]>,
}

impl Default for Scratch {
    // 32 KB built on the stack once per decoder, then moved to the heap.
    #[allow(clippy::large_stack_arrays)]
    fn default() -> Self {
        Self {
            packed: Box::new([0; SCRATCH_SLOTS]),
            t: Box::new([0; SCRATCH_SLOTS]),
        }
    }
}

impl Scratch {
    #[inline]
    fn put(&mut self, n: usize, x: u16, y: u16, t: u32, polarity: u8) {
        debug_assert!(n < SCRATCH_SLOTS, "flush rule broken");
        self.packed[n & SCRATCH_MASK] =
            u32::from(x) | u32::from(polarity) << 11 | u32::from(y) << 16;
        self.t[n & SCRATCH_MASK] = t;
    }

    /// Appends the first `n` events to `events`, their times on `time_base`, returning the
    /// largest x and y seen (compiled for AVX2 too, through [`Blocks::flush`]).
    // Always inlined: the AVX2 copy exists only if this body is compiled inside that function.
    #[allow(clippy::inline_always)]
    #[inline(always)]
    fn flush(&self, n: usize, time_base: i64, events: &mut EventBuffer) -> (u16, u16) {
        let packed = &self.packed[..n];
        events.x.extend(packed.iter().map(|&v| (v & 0x07FF) as u16));
        events.y.extend(packed.iter().map(|&v| (v >> 16) as u16));
        events
            .polarity
            .extend(packed.iter().map(|&v| ((v >> 11) & 1) as u8));
        events
            .timestamp_micros
            .extend(self.t[..n].iter().map(|&t| time_base + i64::from(t)));
        let x_max = packed
            .iter()
            .map(|&v| (v & 0x07FF) as u16)
            .max()
            .unwrap_or(0);
        let y_max = packed.iter().map(|&v| (v >> 16) as u16).max().unwrap_or(0);
        (x_max, y_max)
    }
}

/// The EVT 3.0 decoder, stateful across buffers.
///
/// Two paths decode the same language. The fast path runs a loop with no
/// data-dependent branch for the common words (ADDR_Y, ADDR_X, TIME_LOW, TIME_HIGH, OTHERS and
/// CONTINUED): every word updates the state by selects and writes a candidate event into the next
/// scratch slot, which only an ADDR_X keeps (the slot index advances by `is_addr_x`). Vectors and
/// triggers branch out. Any fault (a coordinate outside the geometry, an undefined type) makes it
/// restore the state saved at the start of the buffer and decode the buffer again with the
/// branch-per-word reference, which stops at the exact faulty word. The two must agree on every
/// input (a property test checks it on random words).
#[derive(Clone, Debug)]
pub struct Evt3Decoder {
    bounds: Bounds,
    offset_micros: i64,
    state: State,
    scratch: Scratch,
    /// The eight-word block loop, when the CPU has AVX2.
    blocks: Option<Blocks>,
}

fn corrupt(word: u16) -> ErrorKind {
    let detail = "word type 0x1, 0x9, 0xB or 0xC is not defined by EVT 3.0";
    ErrorKind::CorruptWord {
        word: u32::from(word),
        width: 4,
        detail,
    }
}

impl Evt3Decoder {
    /// A decoder that refuses events outside `geometry` (when given) and adds `offset_micros` to
    /// every time.
    #[must_use]
    pub fn new(geometry: Option<SensorGeometry>, offset_micros: i64) -> Self {
        Self {
            bounds: Bounds::new(geometry),
            offset_micros,
            state: State::default(),
            scratch: Scratch::default(),
            blocks: Blocks::detect(),
        }
    }

    /// The reference decoder: one branch per word, and the exact offset of a fault (events before
    /// it are appended, as are the state changes).
    fn decode_checked(
        &mut self,
        bytes: &[u8],
        events: &mut EventBuffer,
        triggers: &mut Vec<Trigger>,
    ) -> Result<(), (usize, ErrorKind)> {
        let offset = self.offset_micros;
        let bounds = self.bounds;
        let s = &mut self.state;
        for (i, pair) in bytes.chunks_exact(2).enumerate() {
            let word = u16::from_le_bytes([pair[0], pair[1]]);
            let payload = word & 0x0FFF;
            match word >> 12 {
                ADDR_Y => s.y = payload & 0x07FF,
                ADDR_X => {
                    if s.has_time {
                        let x = payload & 0x07FF;
                        if bounds.excludes(u32::from(x), u32::from(s.y)) {
                            return Err((i * 2, bounds.outside(u32::from(x), u32::from(s.y))));
                        }
                        events.push_raw(x, s.y, s.time(offset), (payload >> 11) as u8);
                    }
                }
                VECT_BASE_X => {
                    s.base_x = payload & 0x07FF;
                    s.vector_polarity = (payload >> 11) as u8;
                }
                kind @ (VECT_12 | VECT_8) => {
                    let (mask, bits) = if kind == VECT_12 {
                        (payload, 12)
                    } else {
                        (payload & 0x00FF, 8)
                    };
                    if s.has_time {
                        let mut rest = mask;
                        while rest != 0 {
                            let x = s.base_x + rest.trailing_zeros() as u16;
                            if bounds.excludes(u32::from(x), u32::from(s.y)) {
                                return Err((i * 2, bounds.outside(u32::from(x), u32::from(s.y))));
                            }
                            events.push_raw(x, s.y, s.time(offset), s.vector_polarity);
                            rest &= rest - 1;
                        }
                    }
                    s.base_x = s.base_x.wrapping_add(bits);
                }
                TIME_LOW => {
                    s.time_low = payload;
                    s.has_time |= s.has_high;
                }
                TIME_HIGH => {
                    if s.has_high && payload + WRAP_THRESHOLD_HIGH_UNITS <= s.time_high {
                        s.loops += 1;
                    }
                    s.time_high = payload;
                    s.has_high = true;
                }
                EXT_TRIGGER => {
                    if s.has_time {
                        triggers.push(Trigger {
                            timestamp_micros: s.time(offset),
                            channel: ((payload >> 8) & 0xF) as u8,
                            value: (payload & 1) as u8,
                        });
                    }
                }
                CONTINUED_4 | IMU | OTHERS | CONTINUED_12 => {}
                _ => return Err((i * 2, corrupt(word))),
            }
        }
        Ok(())
    }

    /// The fast path over a buffer that starts with a valid time. `Err(())` means "a fault
    /// somewhere": the caller decodes the buffer again with [`Self::decode_checked`].
    fn decode_fast(
        &mut self,
        words: &[u8],
        events: &mut EventBuffer,
        triggers: &mut Vec<Trigger>,
    ) -> Result<(), ()> {
        let offset = self.offset_micros;
        let mut hot = Hot::from_state(&self.state);
        let mut loops = self.state.loops;
        let (mut base_x, mut vector_polarity) = (self.state.base_x, self.state.vector_polarity);
        let (mut x_max, mut y_max) = (0u16, 0u16);
        let blocks = self.blocks;
        // What the 24-bit times count from after `loops` wraps, µs.
        let time_base = |loops: i64| offset + (loops << TIME_BITS);
        let mut flush = |scratch: &Scratch, n: &mut usize, loops: i64, events: &mut EventBuffer| {
            let time_base = time_base(loops);
            let (x, y) = match blocks {
                Some(blocks) => blocks.flush(scratch, *n, time_base, events),
                None => scratch.flush(*n, time_base, events),
            };
            (x_max, y_max) = (x_max.max(x), y_max.max(y));
            *n = 0;
        };
        for block in words.chunks(2 * BLOCK_WORDS) {
            let count = block.len() / 2;
            // Flush rule, part 1: room for an ADDR_X event from every word of the block.
            if hot.n + count > SCRATCH_SLOTS {
                flush(&self.scratch, &mut hot.n, loops, events);
            }
            let mut at = 0;
            while at < count {
                // Common words: by blocks of eight where the CPU allows, then one by one through
                // the eight the block loop left (or, without it, up to the first rare word). Both
                // loops would stop at once on a rare word, so a rare word next (a run of vector
                // words) skips them.
                if RARE_TYPES >> (block[at * 2 + 1] >> 4) & 1 == 0 {
                    let end = match self.blocks {
                        Some(blocks) => {
                            at += blocks.run(&mut hot, &block[at * 2..], &mut self.scratch);
                            (at + LANES).min(count)
                        }
                        None => count,
                    };
                    at += hot.run_common(&block[at * 2..end * 2], &mut self.scratch);
                    if at == end {
                        continue;
                    }
                }
                // A rare word (vectors, triggers or an undefined type) or a wrapping TIME_HIGH.
                let word = u16::from_le_bytes([block[at * 2], block[at * 2 + 1]]);
                let (kind, payload) = (word >> 12, word & 0x0FFF);
                // Flush rule, part 2: room for one vector plus an ADDR_X event from every word
                // still to come in the block.
                if hot.n + MAX_EVENTS_PER_WORD + (count - at) > SCRATCH_SLOTS {
                    flush(&self.scratch, &mut hot.n, loops, events);
                }
                match kind {
                    TIME_HIGH => {
                        // The slots filled so far are on the old time base.
                        flush(&self.scratch, &mut hot.n, loops, events);
                        loops += 1;
                        hot.time_high = payload;
                    }
                    VECT_BASE_X => {
                        base_x = payload & 0x07FF;
                        vector_polarity = (payload >> 11) as u8;
                    }
                    VECT_12 | VECT_8 => {
                        let (mut rest, bits) = if kind == VECT_12 {
                            (payload, 12)
                        } else {
                            (payload & 0x00FF, 8)
                        };
                        let t = hot.time();
                        while rest != 0 {
                            let x = base_x + rest.trailing_zeros() as u16;
                            if x > 0x07FF {
                                // Past 11 bits (a base advanced beyond the row): the packed
                                // layout cannot hold it; the reference path decides.
                                return Err(());
                            }
                            self.scratch.put(hot.n, x, hot.y, t, vector_polarity);
                            hot.n += 1;
                            rest &= rest - 1;
                        }
                        base_x = base_x.wrapping_add(bits);
                    }
                    EXT_TRIGGER => triggers.push(Trigger {
                        timestamp_micros: time_base(loops) + i64::from(hot.time()),
                        channel: ((payload >> 8) & 0xF) as u8,
                        value: (payload & 1) as u8,
                    }),
                    _ => return Err(()),
                }
                at += 1;
            }
        }
        flush(&self.scratch, &mut hot.n, loops, events);
        // Bounds, checked on the maxima of each flush rather than per word.
        if self.bounds.excludes(u32::from(x_max), u32::from(y_max)) {
            return Err(());
        }
        self.state = hot.into_state(loops, base_x, vector_polarity);
        Ok(())
    }
}

/// The state the common words touch, kept in registers by [`Hot::run_common`].
#[derive(Clone, Copy, Debug)]
struct Hot {
    y: u16,
    time_high: u16,
    time_low: u16,
    /// Scratch slots filled.
    n: usize,
}

impl Hot {
    fn from_state(s: &State) -> Self {
        Self {
            y: s.y,
            time_high: s.time_high,
            time_low: s.time_low,
            n: 0,
        }
    }

    /// The 24-bit time, `high << 12 | low`.
    #[inline]
    fn time(&self) -> u32 {
        u32::from(self.time_high) << 12 | u32::from(self.time_low)
    }

    fn into_state(self, loops: i64, base_x: u16, vector_polarity: u8) -> State {
        State {
            y: self.y,
            base_x,
            vector_polarity,
            time_high: self.time_high,
            time_low: self.time_low,
            loops,
            has_high: true,
            has_time: true,
        }
    }

    /// Decodes common words (ADDR_Y, ADDR_X, TIME_LOW, TIME_HIGH, OTHERS, CONTINUED) until a
    /// rare one, a wrapping TIME_HIGH or the end; returns how many words it consumed. No
    /// data-dependent branch but TIME_HIGH's: every word writes a candidate event into slot `n`,
    /// and only an ADDR_X advances `n`.
    ///
    /// The caller guarantees `n + words.len() / 2 <= SCRATCH_SLOTS` (the flush rule).
    #[inline(never)]
    fn run_common(&mut self, words: &[u8], scratch: &mut Scratch) -> usize {
        let Self {
            mut y,
            mut time_high,
            mut time_low,
            mut n,
        } = *self;
        let mut high_bits = u32::from(time_high) << 12;
        let packed = &mut *scratch.packed;
        let times = &mut *scratch.t;
        let (pairs, _) = words.as_chunks::<2>();
        let mut consumed = pairs.len();
        for (i, pair) in pairs.iter().enumerate() {
            let word = u16::from_le_bytes(*pair);
            let kind = usize::from(word >> 12);
            if RARE_TYPES >> kind & 1 != 0 {
                consumed = i;
                break;
            }
            let payload = word & 0x0FFF;
            // Selects on role bits from a table: written as `if` on `kind`, LLVM turns the
            // selects into a switch, whose branches mispredict on the irregular word sequence.
            let roles = WORD_ROLES[kind];
            if roles & ROLE_HIGH != 0 {
                // TIME_HIGH is about one word in seven; its branch is cheaper than the selects.
                if payload + WRAP_THRESHOLD_HIGH_UNITS <= time_high {
                    // A wrap: the caller moves the scratch to a new time base.
                    consumed = i;
                    break;
                }
                time_high = payload;
                high_bits = u32::from(payload) << 12;
            }
            time_low = if roles & ROLE_LOW != 0 {
                payload
            } else {
                time_low
            };
            y = if roles & ROLE_Y != 0 {
                payload & 0x07FF
            } else {
                y
            };
            // The payload keeps x in bits [10:0] and the polarity in bit 11; y goes above it.
            packed[n & SCRATCH_MASK] = u32::from(payload) | u32::from(y) << 16;
            times[n & SCRATCH_MASK] = high_bits | u32::from(time_low);
            n += usize::from(roles & ROLE_X != 0);
        }
        *self = Self {
            y,
            time_high,
            time_low,
            n,
        };
        consumed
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
        let saved = self.state;
        let (events_before, triggers_before) = (events.len(), triggers.len());
        // Words before the first valid time go through the reference path.
        let mut start = 0;
        while !self.state.has_time && start < bytes.len() {
            self.decode_checked(&bytes[start..start + 2], events, triggers)
                .map_err(|(at, kind)| (start + at, kind))?;
            start += 2;
        }
        if !self.state.has_time || self.decode_fast(&bytes[start..], events, triggers).is_ok() {
            return Ok(());
        }
        self.state = saved;
        events.truncate(events_before);
        triggers.truncate(triggers_before);
        self.decode_checked(bytes, events, triggers)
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

/// Events, triggers and the first fault (offset, message) of one decode.
#[cfg(any(test, feature = "fuzzing"))]
type Decoded = (EventBuffer, Vec<Trigger>, Option<(usize, String)>);

/// Decodes the EVT 3.0 words `bytes`, cut at the byte offsets `cuts` (rounded down to a word),
/// on each path: the fast path with the block loop (when the CPU has it), the fast path one word
/// at a time, and the reference.
#[cfg(any(test, feature = "fuzzing"))]
fn decode_on_every_path(
    bytes: &[u8],
    cuts: &[usize],
    geometry: Option<SensorGeometry>,
) -> [Decoded; 3] {
    #[derive(Clone, Copy)]
    enum Path {
        Blocks,
        Scalar,
        Reference,
    }
    let bytes = &bytes[..bytes.len() & !1];
    let mut ends: Vec<usize> = cuts.iter().map(|&c| c.min(bytes.len()) & !1).collect();
    ends.push(bytes.len());
    ends.sort_unstable();
    let run = |path: Path| {
        let mut decoder = Evt3Decoder::new(geometry, 0);
        if matches!(path, Path::Scalar) {
            decoder.blocks = None;
        }
        let (mut events, mut triggers) = (EventBuffer::default(), Vec::new());
        let mut start = 0;
        for &end in &ends {
            let chunk = &bytes[start..end];
            let result = if matches!(path, Path::Reference) {
                decoder.decode_checked(chunk, &mut events, &mut triggers)
            } else {
                decoder.decode(chunk, &mut events, &mut triggers)
            };
            if let Err((at, kind)) = result {
                return (events, triggers, Some((start + at, kind.to_string())));
            }
            start = end;
        }
        (events, triggers, None)
    };
    [run(Path::Blocks), run(Path::Scalar), run(Path::Reference)]
}

/// For the differential fuzz target: panics unless the three decoding paths give the same events,
/// triggers and first fault on `bytes` cut at `cuts`.
#[cfg(feature = "fuzzing")]
#[doc(hidden)]
pub fn assert_every_path_agrees(bytes: &[u8], cuts: &[usize], geometry: Option<SensorGeometry>) {
    let [blocks, scalar, reference] = decode_on_every_path(bytes, cuts, geometry);
    assert_eq!(blocks, reference, "block loop and reference differ");
    assert_eq!(scalar, reference, "scalar loop and reference differ");
}

#[cfg(test)]
mod tests {
    use super::*;
    use fsft_core::{Event, Polarity};
    use proptest::strategy::Strategy;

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

    /// The block loop, the scalar loop and the reference agree on `words` cut at `cuts` (word
    /// indices), with the EVK4 geometry check when `bounded`.
    fn paths_agree(
        words: &[u16],
        cuts: &[usize],
        bounded: bool,
    ) -> Result<(), proptest::test_runner::TestCaseError> {
        let bytes: Vec<u8> = words.iter().flat_map(|w| w.to_le_bytes()).collect();
        let cuts: Vec<usize> = cuts.iter().map(|c| c * 2).collect();
        let geometry = bounded.then_some(SensorGeometry::EVK4_HD);
        let [blocks, scalar, reference] = decode_on_every_path(&bytes, &cuts, geometry);
        proptest::prop_assert_eq!(&blocks, &reference);
        proptest::prop_assert_eq!(&scalar, &reference);
        Ok(())
    }

    /// A TIME_HIGH payload from a few values, so that repeats (most TIME_HIGH words of a camera
    /// file), steps and wraps (a step back of at least 2¹¹) all occur.
    fn time_high_word() -> impl Strategy<Value = u16> {
        proptest::sample::select(vec![0u16, 1, 2, 0x7FF, 0x800, 0xFFE, 0xFFF])
            .prop_map(|p| word(TIME_HIGH, p))
    }

    proptest::proptest! {
        /// Random word streams (mostly valid words, a few arbitrary ones; ADDR_X up to 2047 so
        /// that a 1280x720 geometry is sometimes violated): both paths give the same events,
        /// triggers and first fault, wherever the stream is cut.
        #[test]
        fn fast_and_reference_paths_agree(
            words in proptest::collection::vec(
                proptest::prop_oneof![
                    200 => (0u16..0x1000).prop_map(|p| word(ADDR_Y, p & 0x3FF)),
                    200 => (0u16..0x1000).prop_map(|p| word(ADDR_X, p)),
                    200 => (0u16..0x1000).prop_map(|p| word(TIME_LOW, p)),
                    200 => (0u16..0x1000).prop_map(|p| word(TIME_HIGH, p)),
                    200 => (0u16..0x1000).prop_map(|p| word(VECT_BASE_X, p)),
                    200 => (0u16..0x1000).prop_map(|p| word(VECT_12, p)),
                    200 => (0u16..0x1000).prop_map(|p| word(VECT_8, p)),
                    200 => (0u16..0x1000).prop_map(|p| word(EXT_TRIGGER, p)),
                    200 => (0u16..0x1000).prop_map(|p| word(OTHERS, p)),
                    1 => proptest::prelude::any::<u16>(),
                ],
                0..3000,
            ),
            cuts in proptest::collection::vec(0usize..3000, 0..4),
            bounded in proptest::prelude::any::<bool>(),
        ) {
            paths_agree(&words, &cuts, bounded)?;
        }

        /// Streams like a camera's: mostly ADDR_Y, ADDR_X (alone or in bursts along a row),
        /// TIME_LOW and monitoring words, TIME_HIGH repeated, stepping and wrapping, vectors and
        /// triggers rare, an undefined word now and then. Whole blocks of eight common words
        /// (some all ADDR_X) reach the block loop, and all three paths agree on events, triggers
        /// and the first fault, wherever the stream is cut.
        #[test]
        fn block_loop_agrees_on_camera_like_streams(
            words in proptest::collection::vec(
                proptest::prop_oneof![
                    300 => (0u16..0x1000).prop_map(|p| vec![word(ADDR_Y, p & 0x3FF)]),
                    300 => (0u16..0x1000).prop_map(|p| vec![word(ADDR_X, p)]),
                    20 => proptest::collection::vec((0u16..0x1000).prop_map(|p| word(ADDR_X, p)), 2..24),
                    300 => (0u16..0x1000).prop_map(|p| vec![word(TIME_LOW, p)]),
                    150 => time_high_word().prop_map(|w| vec![w]),
                    60 => (0u16..0x1000).prop_map(|p| vec![word(OTHERS, p)]),
                    30 => (0u16..0x1000).prop_map(|p| vec![word(CONTINUED_12, p)]),
                    30 => (0u16..0x1000).prop_map(|p| vec![word(CONTINUED_4, p)]),
                    10 => (0u16..0x1000).prop_map(|p| vec![word(IMU, p)]),
                    5 => (0u16..0x1000).prop_map(|p| vec![word(VECT_BASE_X, p & 0x3FF)]),
                    5 => (0u16..0x1000).prop_map(|p| vec![word(VECT_12, p)]),
                    3 => (0u16..0x1000).prop_map(|p| vec![word(EXT_TRIGGER, p)]),
                    1 => proptest::prelude::any::<u16>().prop_map(|w| vec![w]),
                ],
                0..5000,
            ).prop_map(|runs| runs.concat()),
            cuts in proptest::collection::vec(0usize..8000, 0..4),
            bounded in proptest::prelude::any::<bool>(),
        ) {
            paths_agree(&words, &cuts, bounded)?;
        }
    }
}
