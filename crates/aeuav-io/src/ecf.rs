//! Prophesee's ECF event codec (HDF5 filter 0x8ECF): one chunk of `/CD/events` is one
//! independent ECF buffer of at most 65,535 events.
//!
//! Written clean-room from the prose description in `shared/data/derived/hdf5/README.md`; the
//! reference codec's source was not consulted.
//!
//! # Bitstream
//! Every multi-byte field is little-endian and nothing is aligned.
//! 1. **Header**, u32: bits 31..2 the event count N, bit 1 flag P24, bit 0 flag P12 (P24 wins).
//! 2. **Time**: a u64 origin (the first timestamp's two's-complement pattern), then byte tokens
//!    until N events have a time. A byte with high nibble `h < 15` adds `h` to the running time
//!    and gives the next `l` events (low nibble; 15 means a u16 count follows) that time. A run
//!    of bytes with high nibble 15 is a jump: their low nibbles, least significant first, are
//!    the hexadecimal digits of a delta added to the running time.
//! 3. **P24**: `⌈N/4⌉` groups of three u32 words packing four 24-bit values `y·4096 + x·2 + p`.
//!    Otherwise a **y section** (u16 words `y << 5 | count`, count 31 escapes to a u16), then
//!    **P12** (`⌈N/4⌉` groups of three u16 words packing four 12-bit values `x·2 + p`) or
//!    **masked x** (u16 words `base << 5 | mask`: the event at `base`, then one at `base + k`
//!    for each set mask bit `5 − k`) followed by a **p section** (bytes `p << 7 | count`, count
//!    127 escapes to a u16).
//!
//! # Encoder
//! [`EcfEncoder`] makes the reference's mode choice from the first `S = N < 16 ? N : round(N/4)`
//! events: P24 when at most `round(0.2·S)` consecutive pairs share a row, else P12 when at most
//! `round(0.08·S)` sampled events would join a masked-x word, else masked x. Where the format
//! leaves bytes to the encoder (the unused slots of a last P24/P12 group, the mask bits past N)
//! it, like the reference, reads the values that the previous buffer left at those positions:
//! the encoder keeps them between calls, so re-encoding a file's chunks in order gives its bytes.
//!
//! Decoding is one pass per section with every read bounds-checked; a fault names the byte of
//! the buffer where it is. Timestamps are exact for non-decreasing input (the encoder clamps a
//! time below the running time to it, as the reference does).

use fsft_core::EventBuffer;

/// The HDF5 filter id of ECF.
pub const FILTER_ID: u16 = 0x8ECF;
/// The filter name OpenEB's writer stores in the pipeline message.
pub const FILTER_NAME: &str =
    "HDF ECF filter; see http://www.hdfgroup.org/services/contributions.html";
/// The largest event count one ECF buffer holds.
pub const MAX_EVENTS: usize = 65_535;
/// Size of one decoded event record (`x u16, y u16, p i16, t i64`), bytes.
pub const RECORD_BYTES: usize = 16;

const FLAG_P12: u32 = 1;
const FLAG_P24: u32 = 2;
/// Largest coordinate the packings keep (11 bits).
const MAX_COORDINATE: u16 = 0x7FF;

/// The packing of a buffer's y, x and p.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Mode {
    /// y, x and p packed in 24 bits per event.
    P24,
    /// Run-length y; x and p packed in 12 bits per event.
    P12,
    /// Run-length y, masked x words, run-length p.
    MaskedX,
}

impl Mode {
    /// The README's short name (`P24`, `P12`, `MASKED`).
    #[must_use]
    pub const fn name(self) -> &'static str {
        match self {
            Self::P24 => "P24",
            Self::P12 => "P12",
            Self::MaskedX => "MASKED",
        }
    }
}

/// A fault in an ECF buffer: the byte inside the buffer and what is wrong there.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{detail} at ECF byte {byte}")]
pub struct EcfError {
    /// Byte offset inside the buffer.
    pub byte: usize,
    /// What is wrong.
    pub detail: String,
}

/// What one buffer held.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ChunkSummary {
    /// Events decoded.
    pub events: usize,
    /// The packing mode.
    pub mode: Mode,
}

/// Reads the header of an ECF buffer: its event count and mode.
///
/// # Errors
/// A buffer shorter than its 12-byte header, or a count above [`MAX_EVENTS`].
pub fn peek(bytes: &[u8]) -> Result<ChunkSummary, EcfError> {
    let mut cursor = Cursor { bytes, at: 0 };
    let header = cursor.u32("header")?;
    let events = (header >> 2) as usize;
    if events > MAX_EVENTS {
        return Err(EcfError {
            byte: 0,
            detail: format!("header claims {events} events, more than ECF's {MAX_EVENTS}"),
        });
    }
    let mode = if header & FLAG_P24 != 0 {
        Mode::P24
    } else if header & FLAG_P12 != 0 {
        Mode::P12
    } else {
        Mode::MaskedX
    };
    Ok(ChunkSummary { events, mode })
}

/// Decodes one ECF buffer, appending its events to `out`. The whole buffer must be consumed.
///
/// `max_events` bounds the header's count (the dataset's chunk length). On error nothing is
/// appended.
///
/// # Errors
/// Any fault of the buffer, with its byte.
pub fn decode(
    bytes: &[u8],
    max_events: usize,
    out: &mut EventBuffer,
) -> Result<ChunkSummary, EcfError> {
    let base = out.len();
    let result = decode_into(bytes, max_events, out, base);
    if result.is_err() {
        out.truncate(base);
    }
    result
}

fn decode_into(
    bytes: &[u8],
    max_events: usize,
    out: &mut EventBuffer,
    base: usize,
) -> Result<ChunkSummary, EcfError> {
    let summary = peek(bytes)?;
    let n = summary.events;
    if n > max_events {
        return Err(EcfError {
            byte: 0,
            detail: format!("header claims {n} events, more than the chunk's {max_events}"),
        });
    }
    let mut cursor = Cursor { bytes, at: 4 };
    let origin = cursor.u64("time origin")?;
    out.x.resize(base + n, 0);
    out.y.resize(base + n, 0);
    out.polarity.resize(base + n, 0);
    out.timestamp_micros.reserve(n);
    decode_times(&mut cursor, origin, n, &mut out.timestamp_micros)?;
    let (x, y, p) = (
        &mut out.x[base..],
        &mut out.y[base..],
        &mut out.polarity[base..],
    );
    match summary.mode {
        Mode::P24 => decode_p24(&mut cursor, x, y, p)?,
        Mode::P12 => {
            decode_y(&mut cursor, y)?;
            decode_p12(&mut cursor, x, p)?;
        }
        Mode::MaskedX => {
            decode_y(&mut cursor, y)?;
            decode_masked_x(&mut cursor, x)?;
            decode_p(&mut cursor, p)?;
        }
    }
    if cursor.at != bytes.len() {
        return Err(EcfError {
            byte: cursor.at,
            detail: format!(
                "{} bytes follow the end of the {n}-event buffer",
                bytes.len() - cursor.at
            ),
        });
    }
    Ok(summary)
}

struct Cursor<'a> {
    bytes: &'a [u8],
    at: usize,
}

impl Cursor<'_> {
    fn take<const K: usize>(&mut self, what: &str) -> Result<[u8; K], EcfError> {
        let end = self.at + K;
        let Some(slice) = self.bytes.get(self.at..end) else {
            return Err(EcfError {
                byte: self.at,
                detail: format!(
                    "buffer of {} bytes ends inside the {what}",
                    self.bytes.len()
                ),
            });
        };
        let mut word = [0; K];
        word.copy_from_slice(slice);
        self.at = end;
        Ok(word)
    }

    fn u8(&mut self, what: &str) -> Result<u8, EcfError> {
        Ok(self.take::<1>(what)?[0])
    }

    fn u16(&mut self, what: &str) -> Result<u16, EcfError> {
        Ok(u16::from_le_bytes(self.take(what)?))
    }

    fn u32(&mut self, what: &str) -> Result<u32, EcfError> {
        Ok(u32::from_le_bytes(self.take(what)?))
    }

    fn u64(&mut self, what: &str) -> Result<u64, EcfError> {
        Ok(u64::from_le_bytes(self.take(what)?))
    }

    /// The next `len` bytes.
    fn slice(&mut self, len: usize, what: &str) -> Result<&[u8], EcfError> {
        let start = self.at;
        let Some(slice) = self.bytes.get(start..start + len) else {
            return Err(EcfError {
                byte: start,
                detail: format!(
                    "buffer of {} bytes ends inside the {what} ({len} bytes from here)",
                    self.bytes.len()
                ),
            });
        };
        self.at += len;
        Ok(slice)
    }
}

fn overrun(byte: usize, what: &str, count: usize, left: usize) -> EcfError {
    EcfError {
        byte,
        detail: format!("{what} of {count} events where only {left} remain"),
    }
}

fn decode_times(
    cursor: &mut Cursor<'_>,
    origin: u64,
    n: usize,
    times: &mut Vec<i64>,
) -> Result<(), EcfError> {
    let mut current = origin;
    let mut left = n;
    while left > 0 {
        let at = cursor.at;
        let byte = cursor.u8("time tokens")?;
        let (high, low) = (byte >> 4, byte & 15);
        if high == 15 {
            let mut delta = u64::from(low);
            let mut shift = 4;
            while cursor.bytes.get(cursor.at).is_some_and(|b| b >> 4 == 15) {
                if shift >= 64 {
                    return Err(EcfError {
                        byte: cursor.at,
                        detail: "time jump longer than 16 hexadecimal digits".into(),
                    });
                }
                delta |= u64::from(cursor.bytes[cursor.at] & 15) << shift;
                shift += 4;
                cursor.at += 1;
            }
            current = current.wrapping_add(delta);
            continue;
        }
        current = current.wrapping_add(u64::from(high));
        let count = if low == 15 {
            usize::from(cursor.u16("run length")?)
        } else {
            usize::from(low)
        };
        if count > left {
            return Err(overrun(at, "time run", count, left));
        }
        times.extend(std::iter::repeat_n(current as i64, count));
        left -= count;
    }
    Ok(())
}

#[inline]
fn unpack24(value: u32, x: &mut u16, y: &mut u16, p: &mut u8) {
    *y = ((value >> 12) & 0x7FF) as u16;
    *x = ((value >> 1) & 0x7FF) as u16;
    *p = (value & 1) as u8;
}

fn decode_p24(
    cursor: &mut Cursor<'_>,
    x: &mut [u16],
    y: &mut [u16],
    p: &mut [u8],
) -> Result<(), EcfError> {
    let n = x.len();
    let bytes = cursor.slice(n.div_ceil(4) * 12, "P24 section")?;
    let mut values = [0u32; 4];
    for (g, group) in bytes.chunks_exact(12).enumerate() {
        let word = |k: usize| {
            u32::from_le_bytes([
                group[4 * k],
                group[4 * k + 1],
                group[4 * k + 2],
                group[4 * k + 3],
            ])
        };
        let (w0, w1, w2) = (word(0), word(1), word(2));
        values[0] = w0 >> 8;
        values[1] = (w0 & 0xFF) | ((w1 >> 16) << 8);
        values[2] = (w1 & 0xFFFF) | ((w2 >> 24) << 16);
        values[3] = w2 & 0xFF_FFFF;
        let start = 4 * g;
        let end = (start + 4).min(n);
        for (k, i) in (start..end).enumerate() {
            unpack24(values[k], &mut x[i], &mut y[i], &mut p[i]);
        }
    }
    Ok(())
}

fn decode_y(cursor: &mut Cursor<'_>, y: &mut [u16]) -> Result<(), EcfError> {
    let n = y.len();
    let mut filled = 0;
    while filled < n {
        let at = cursor.at;
        let word = cursor.u16("y section")?;
        let row = word >> 5;
        let mut count = usize::from(word & 31);
        if count == 31 {
            count = usize::from(cursor.u16("y run length")?);
        }
        if count > n - filled {
            return Err(overrun(at, "y run", count, n - filled));
        }
        y[filled..filled + count].fill(row);
        filled += count;
    }
    Ok(())
}

fn decode_p12(cursor: &mut Cursor<'_>, x: &mut [u16], p: &mut [u8]) -> Result<(), EcfError> {
    let n = x.len();
    let bytes = cursor.slice(n.div_ceil(4) * 6, "P12 section")?;
    let mut values = [0u16; 4];
    for (g, group) in bytes.chunks_exact(6).enumerate() {
        let w0 = u16::from_le_bytes([group[0], group[1]]);
        let w1 = u16::from_le_bytes([group[2], group[3]]);
        let w2 = u16::from_le_bytes([group[4], group[5]]);
        values[0] = w0 >> 4;
        values[1] = (w0 & 0xF) | ((w1 >> 8) << 4);
        values[2] = (w1 & 0xFF) | ((w2 >> 12) << 8);
        values[3] = w2 & 0xFFF;
        let start = 4 * g;
        let end = (start + 4).min(n);
        for (k, i) in (start..end).enumerate() {
            x[i] = values[k] >> 1;
            p[i] = (values[k] & 1) as u8;
        }
    }
    Ok(())
}

fn decode_masked_x(cursor: &mut Cursor<'_>, x: &mut [u16]) -> Result<(), EcfError> {
    let n = x.len();
    let mut filled = 0;
    while filled < n {
        let word = cursor.u16("masked x section")?;
        let base = word >> 5;
        x[filled] = base;
        filled += 1;
        for k in 1..=5u16 {
            if filled == n {
                break;
            }
            if word & (1 << (5 - k)) != 0 {
                x[filled] = base + k;
                filled += 1;
            }
        }
    }
    Ok(())
}

fn decode_p(cursor: &mut Cursor<'_>, p: &mut [u8]) -> Result<(), EcfError> {
    let n = p.len();
    let mut filled = 0;
    while filled < n {
        let at = cursor.at;
        let byte = cursor.u8("p section")?;
        let mut count = usize::from(byte & 127);
        if count == 127 {
            count = usize::from(cursor.u16("p run length")?);
        }
        if count > n - filled {
            return Err(overrun(at, "p run", count, n - filled));
        }
        p[filled..filled + count].fill(byte >> 7);
        filled += count;
    }
    Ok(())
}

/// Encodes event buffers the way the reference encoder does, keeping between calls the values
/// it left past the end of the previous buffer (see the module doc).
#[derive(Clone, Debug, Default)]
pub struct EcfEncoder {
    /// Packed per-event values of the last P24 buffer, by position.
    packed24: Vec<u32>,
    /// Packed per-event values of the last P12 buffer, by position.
    packed12: Vec<u16>,
    /// x of the last masked-x buffer, by position.
    masked_x: Vec<u16>,
}

impl EcfEncoder {
    /// An encoder with nothing left over.
    #[must_use]
    pub fn new() -> Self {
        Self::default()
    }

    /// Appends the ECF buffer of the events to `out` and returns its mode.
    ///
    /// # Errors
    /// More than [`MAX_EVENTS`] events, columns of unequal length, a coordinate above 2047 or a
    /// polarity other than 0 or 1 (ECF keeps 11 bits of x and y and one of p).
    pub fn encode(
        &mut self,
        x: &[u16],
        y: &[u16],
        polarity: &[u8],
        timestamp_micros: &[i64],
        out: &mut Vec<u8>,
    ) -> Result<Mode, String> {
        let n = x.len();
        if y.len() != n || polarity.len() != n || timestamp_micros.len() != n {
            return Err("columns of unequal length".into());
        }
        if n > MAX_EVENTS {
            return Err(format!(
                "{n} events in one ECF buffer (at most {MAX_EVENTS})"
            ));
        }
        if let Some(i) = (0..n).find(|&i| x[i] > MAX_COORDINATE || y[i] > MAX_COORDINATE) {
            return Err(format!(
                "event {i} at ({}, {}): ECF keeps 11 bits of x and y",
                x[i], y[i]
            ));
        }
        if let Some(i) = polarity.iter().position(|&p| p > 1) {
            return Err(format!(
                "event {i} has polarity {}: ECF keeps one bit",
                polarity[i]
            ));
        }
        if n == 0 {
            out.extend_from_slice(&FLAG_P24.to_le_bytes());
            out.extend_from_slice(&0u64.to_le_bytes());
            return Ok(Mode::P24);
        }
        let mode = choose_mode(x, y);
        let flags = match mode {
            Mode::P24 => FLAG_P24,
            Mode::P12 => FLAG_P12,
            Mode::MaskedX => 0,
        };
        out.extend_from_slice(&(((n as u32) << 2) | flags).to_le_bytes());
        out.extend_from_slice(&(timestamp_micros[0] as u64).to_le_bytes());
        encode_times(timestamp_micros, out);
        match mode {
            Mode::P24 => self.encode_p24(x, y, polarity, out),
            Mode::P12 => {
                encode_y(y, out);
                self.encode_p12(x, polarity, out);
            }
            Mode::MaskedX => {
                encode_y(y, out);
                self.encode_masked_x(x, out);
                encode_p(polarity, out);
            }
        }
        Ok(mode)
    }

    fn encode_p24(&mut self, x: &[u16], y: &[u16], p: &[u8], out: &mut Vec<u8>) {
        let n = x.len();
        let groups = n.div_ceil(4);
        if self.packed24.len() < groups * 4 {
            self.packed24.resize(groups * 4, 0);
        }
        for i in 0..n {
            self.packed24[i] = (u32::from(y[i]) << 12) | (u32::from(x[i]) << 1) | u32::from(p[i]);
        }
        for v in self.packed24[..groups * 4].chunks_exact(4) {
            let w0 = (v[0] << 8) | (v[1] & 0xFF);
            let w1 = ((v[1] >> 8) << 16) | (v[2] & 0xFFFF);
            let w2 = ((v[2] >> 16) << 24) | (v[3] & 0xFF_FFFF);
            for w in [w0, w1, w2] {
                out.extend_from_slice(&w.to_le_bytes());
            }
        }
    }

    fn encode_p12(&mut self, x: &[u16], p: &[u8], out: &mut Vec<u8>) {
        let n = x.len();
        let groups = n.div_ceil(4);
        if self.packed12.len() < groups * 4 {
            self.packed12.resize(groups * 4, 0);
        }
        for i in 0..n {
            self.packed12[i] = (x[i] << 1) | u16::from(p[i]);
        }
        for v in self.packed12[..groups * 4].chunks_exact(4) {
            let w0 = (v[0] << 4) | (v[1] & 0xF);
            let w1 = ((v[1] >> 4) << 8) | (v[2] & 0xFF);
            let w2 = ((v[2] >> 8) << 12) | (v[3] & 0xFFF);
            for w in [w0, w1, w2] {
                out.extend_from_slice(&w.to_le_bytes());
            }
        }
    }

    fn encode_masked_x(&mut self, x: &[u16], out: &mut Vec<u8>) {
        let n = x.len();
        if self.masked_x.len() < n + 5 {
            self.masked_x.resize(n + 5, 0);
        }
        self.masked_x[..n].copy_from_slice(x);
        let values = &self.masked_x;
        let mut i = 0;
        while i < n {
            let base = values[i];
            let mut mask = 0u16;
            i += 1;
            for k in 1..=5u16 {
                if values[i] == base + k {
                    mask |= 1 << (5 - k);
                    i += 1;
                }
            }
            out.extend_from_slice(&((base << 5) | mask).to_le_bytes());
        }
    }
}

/// The sample size and thresholds of the reference's mode choice (see the module doc).
fn choose_mode(x: &[u16], y: &[u16]) -> Mode {
    let n = x.len();
    let sample = if n < 16 { n } else { (n + 2) / 4 };
    let round = |z: f64| (z + 0.5).floor() as usize;
    let same_row = (1..sample).filter(|&i| y[i] == y[i - 1]).count();
    if same_row <= round(0.20 * sample as f64) {
        return Mode::P24;
    }
    let mut group_base = x[0];
    let mut hits = 0;
    for i in 1..sample {
        if x[i] > x[i - 1] && x[i] <= group_base + 5 {
            hits += 1;
        } else {
            group_base = x[i];
        }
    }
    if hits <= round(0.08 * sample as f64) {
        Mode::P12
    } else {
        Mode::MaskedX
    }
}

fn encode_times(times: &[i64], out: &mut Vec<u8>) {
    let mut current = times[0];
    let mut i = 0;
    while i < times.len() {
        let run_time = times[i].max(current);
        let mut end = i + 1;
        while end < times.len() && times[end].max(run_time) == run_time {
            end += 1;
        }
        let delta = run_time.wrapping_sub(current) as u64;
        let high = if delta >= 15 {
            let mut rest = delta;
            loop {
                out.push(0xF0 | (rest & 15) as u8);
                rest >>= 4;
                if rest == 0 {
                    break;
                }
            }
            0
        } else {
            delta as u8
        };
        current = run_time;
        let count = end - i;
        if count < 15 {
            out.push((high << 4) | count as u8);
        } else {
            out.push((high << 4) | 15);
            out.extend_from_slice(&(count as u16).to_le_bytes());
        }
        i = end;
    }
}

fn encode_y(y: &[u16], out: &mut Vec<u8>) {
    let mut i = 0;
    while i < y.len() {
        let row = y[i];
        let end = i + y[i..].iter().take_while(|&&v| v == row).count();
        let count = end - i;
        if count < 31 {
            out.extend_from_slice(&((row << 5) | count as u16).to_le_bytes());
        } else {
            out.extend_from_slice(&((row << 5) | 31).to_le_bytes());
            out.extend_from_slice(&(count as u16).to_le_bytes());
        }
        i = end;
    }
}

fn encode_p(p: &[u8], out: &mut Vec<u8>) {
    let mut i = 0;
    while i < p.len() {
        let value = p[i];
        let end = i + p[i..].iter().take_while(|&&v| v == value).count();
        let count = end - i;
        if count < 127 {
            out.push((value << 7) | count as u8);
        } else {
            out.push((value << 7) | 127);
            out.extend_from_slice(&(count as u16).to_le_bytes());
        }
        i = end;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn round_trip(x: &[u16], y: &[u16], p: &[u8], t: &[i64]) -> (Mode, Vec<u8>) {
        let mut bytes = Vec::new();
        let mode = EcfEncoder::new().encode(x, y, p, t, &mut bytes).unwrap();
        let mut out = EventBuffer::default();
        let summary = decode(&bytes, MAX_EVENTS, &mut out).unwrap();
        assert_eq!(summary.mode, mode);
        assert_eq!(out.x, x);
        assert_eq!(out.y, y);
        assert_eq!(out.polarity, p);
        assert_eq!(out.timestamp_micros, t);
        (mode, bytes)
    }

    #[test]
    fn sparse_rows_pack_24_bits() {
        let x: Vec<u16> = (0..103).map(|i| (i * 37 % 1280) as u16).collect();
        let y: Vec<u16> = (0..103).map(|i| (i * 13 % 720) as u16).collect();
        let p: Vec<u8> = (0..103).map(|i| u8::from(i % 3 == 0)).collect();
        let t: Vec<i64> = (0..103).map(|i| 5_000 + i * i).collect();
        assert_eq!(round_trip(&x, &y, &p, &t).0, Mode::P24);
    }

    #[test]
    fn shared_rows_scattered_x_pack_12_bits() {
        let n = 1001;
        let x: Vec<u16> = (0..n).map(|i| (i * 97 % 640) as u16).collect();
        let y: Vec<u16> = (0..n).map(|i| (i / 40) as u16).collect();
        let p: Vec<u8> = (0..n).map(|i| (i % 2) as u8).collect();
        let t: Vec<i64> = (0..n).map(|i| i64::from(i / 20)).collect();
        assert_eq!(round_trip(&x, &y, &p, &t).0, Mode::P12);
    }

    #[test]
    fn dense_runs_use_masked_x_and_escapes() {
        let n = 3001;
        let x: Vec<u16> = (0..n).map(|i| (i % 600) as u16).collect();
        let y: Vec<u16> = (0..n).map(|i| (i / 600) as u16).collect();
        let p: Vec<u8> = (0..n).map(|i| u8::from(i < 200)).collect();
        let t: Vec<i64> = (0..n).map(|i| -40 + i64::from(i / 100) * 1000).collect();
        assert_eq!(round_trip(&x, &y, &p, &t).0, Mode::MaskedX);
    }

    #[test]
    fn empty_buffer_is_twelve_bytes() {
        let (mode, bytes) = round_trip(&[], &[], &[], &[]);
        assert_eq!((mode, bytes.len()), (Mode::P24, 12));
    }

    #[test]
    fn truncation_anywhere_is_an_error_with_its_byte() {
        let n = 500;
        let x: Vec<u16> = (0..n).map(|i| (i % 300) as u16).collect();
        let y: Vec<u16> = (0..n).map(|i| (i / 30) as u16).collect();
        let p = vec![1; n];
        let t: Vec<i64> = (0..n as i64).map(|i| i * 7).collect();
        let (_, bytes) = round_trip(&x, &y, &p, &t);
        for cut in 0..bytes.len() {
            let mut out = EventBuffer::default();
            let err = decode(&bytes[..cut], MAX_EVENTS, &mut out).unwrap_err();
            assert!(err.byte <= cut, "{err} for a cut at {cut}");
            assert!(out.is_empty());
        }
        let mut longer = bytes.clone();
        longer.push(0);
        let err = decode(&longer, MAX_EVENTS, &mut EventBuffer::default()).unwrap_err();
        assert_eq!(err.byte, bytes.len());
    }

    #[test]
    fn flipped_bytes_decode_or_fail_inside_the_buffer() {
        let n = 2000;
        let x: Vec<u16> = (0..n).map(|i| (i * 7 % 640) as u16).collect();
        let y: Vec<u16> = (0..n).map(|i| (i / 50) as u16).collect();
        let p: Vec<u8> = (0..n).map(|i| (i / 3 % 2) as u8).collect();
        let t: Vec<i64> = (0..n).map(|i| i64::from(i) / 4).collect();
        let mut state = 0x2545_F491_4F6C_DD1Du64;
        for (x, y) in [(&x, &y), (&x, &x), (&y, &y)] {
            let mut bytes = Vec::new();
            EcfEncoder::new().encode(x, y, &p, &t, &mut bytes).unwrap();
            for _ in 0..300 {
                let mut corrupt = bytes.clone();
                for _ in 0..3 {
                    state ^= state << 13;
                    state ^= state >> 7;
                    state ^= state << 17;
                    let at = (state % corrupt.len() as u64) as usize;
                    corrupt[at] ^= (state >> 32) as u8 | 1;
                }
                let mut out = EventBuffer::default();
                match decode(&corrupt, MAX_EVENTS, &mut out) {
                    Ok(s) => assert_eq!(out.len(), s.events),
                    Err(e) => assert!(e.byte <= corrupt.len() && out.is_empty()),
                }
            }
        }
    }

    #[test]
    fn count_above_the_chunk_is_refused() {
        let header = (100u32 << 2 | FLAG_P24).to_le_bytes();
        let err = decode(&header, 50, &mut EventBuffer::default()).unwrap_err();
        assert!(err.detail.contains("100 events"), "{err}");
    }

    #[test]
    fn out_of_range_values_are_refused_by_the_encoder() {
        let mut out = Vec::new();
        let mut encoder = EcfEncoder::new();
        assert!(encoder.encode(&[2048], &[0], &[0], &[0], &mut out).is_err());
        assert!(encoder.encode(&[0], &[0], &[2], &[0], &mut out).is_err());
    }
}
