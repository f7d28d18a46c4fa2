//! NumPy `.npy` structured arrays of events, read and written streaming.
//!
//! Reading accepts the layouts Python event libraries use (`../shared/notes/ecosystem.md`): one
//! record per event, fields found by name — time `t`/`ts`/`timestamp`, `x`, `y`, polarity
//! `p`/`pol`/`polarity`/`on` — each of any little-endian integer or `bool` type, at any offset
//! (padding fields allowed). Times are integer µs. Format versions 1, 2 and 3; C order only.
//!
//! Writing uses Prophesee's `EventCD` layout: x `<u2` at 0, y `<u2` at 2, p `<i2` at 4, t `<i8` at 8
//! (16 bytes, two padding bytes at 6), which Metavision, faery and `pyfsft.EVENTS_DTYPE` share. The header reserves room
//! for a 20-digit shape, so the count is patched in at the end of a streaming write.

use std::io::{BufRead, Seek, SeekFrom, Write};

use fsft_core::{EventBuffer, EventPacket, SensorGeometry};

use crate::error::{Error, ErrorKind, Location, Result};
use crate::format::{Format, NPY_MAGIC};
use crate::source::{EventSource, StreamInfo, Trigger};

/// Records decoded per chunk.
pub const RECORDS_PER_CHUNK: usize = 65_536;
/// The largest header accepted, bytes.
pub const MAX_HEADER_BYTES: usize = 64 * 1024;
/// The largest record accepted, bytes (event records are 8 to 40 bytes).
pub const MAX_RECORD_BYTES: usize = 4096;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Scalar {
    U8,
    I8,
    Bool,
    U16,
    I16,
    U32,
    I32,
    U64,
    I64,
}

impl Scalar {
    fn parse(descr: &str) -> Option<Self> {
        Some(match descr {
            "|u1" | "<u1" | "u1" => Self::U8,
            "|i1" | "<i1" | "i1" => Self::I8,
            "|b1" | "<b1" | "b1" | "?" => Self::Bool,
            "<u2" => Self::U16,
            "<i2" => Self::I16,
            "<u4" => Self::U32,
            "<i4" => Self::I32,
            "<u8" => Self::U64,
            "<i8" => Self::I64,
            _ => return None,
        })
    }

    fn size(self) -> usize {
        match self {
            Self::U8 | Self::I8 | Self::Bool => 1,
            Self::U16 | Self::I16 => 2,
            Self::U32 | Self::I32 => 4,
            Self::U64 | Self::I64 => 8,
        }
    }

    #[inline]
    fn read(self, b: &[u8]) -> i128 {
        match self {
            Self::U8 | Self::Bool => i128::from(b[0]),
            Self::I8 => i128::from(b[0] as i8),
            Self::U16 => i128::from(u16::from_le_bytes([b[0], b[1]])),
            Self::I16 => i128::from(i16::from_le_bytes([b[0], b[1]])),
            Self::U32 => i128::from(u32::from_le_bytes([b[0], b[1], b[2], b[3]])),
            Self::I32 => i128::from(i32::from_le_bytes([b[0], b[1], b[2], b[3]])),
            Self::U64 => i128::from(u64::from_le_bytes([
                b[0], b[1], b[2], b[3], b[4], b[5], b[6], b[7],
            ])),
            Self::I64 => i128::from(i64::from_le_bytes([
                b[0], b[1], b[2], b[3], b[4], b[5], b[6], b[7],
            ])),
        }
    }
}

/// One field of a record: offset and scalar type.
#[derive(Clone, Copy, Debug)]
struct Field {
    offset: usize,
    scalar: Scalar,
}

/// The record layout of an event `.npy` file.
#[derive(Clone, Debug)]
struct Layout {
    record_bytes: usize,
    t: Field,
    x: Field,
    y: Field,
    p: Field,
    count: u64,
}

/// A streaming reader of event `.npy` files.
pub struct NpyReader<R> {
    source: R,
    layout: Layout,
    buf: Vec<u8>,
    records_read: u64,
    data_start: u64,
    geometry: Option<SensorGeometry>,
    info: StreamInfo,
}

fn header_error(detail: impl Into<String>, at: u64) -> Error {
    Error::new(
        ErrorKind::BadHeader {
            detail: detail.into(),
        },
        Location::Byte(at),
        0,
    )
}

impl<R: BufRead + Send> NpyReader<R> {
    /// Reads the header.
    ///
    /// # Errors
    /// A bad or unsupported header (not structured, big-endian, Fortran order, missing field).
    pub fn new(mut source: R, geometry: Option<SensorGeometry>) -> Result<Self> {
        let mut preamble = [0u8; 8];
        source.read_exact(&mut preamble).map_err(|_| {
            Error::new(
                ErrorKind::Truncated {
                    detail: "file ends inside the NPY preamble".into(),
                },
                Location::Byte(0),
                0,
            )
        })?;
        if &preamble[..6] != NPY_MAGIC {
            return Err(header_error("not an NPY file (bad magic)", 0));
        }
        let truncated = || {
            let detail = "file ends inside the NPY preamble".into();
            Error::new(ErrorKind::Truncated { detail }, Location::Byte(8), 0)
        };
        let (header_len, header_start) = match preamble[6] {
            1 => {
                let mut len = [0u8; 2];
                source.read_exact(&mut len).map_err(|_| truncated())?;
                (usize::from(u16::from_le_bytes(len)), 10u64)
            }
            2 | 3 => {
                let mut len = [0u8; 4];
                source.read_exact(&mut len).map_err(|_| truncated())?;
                (u32::from_le_bytes(len) as usize, 12)
            }
            v => {
                return Err(header_error(
                    format!("NPY format version {v} is not 1, 2 or 3"),
                    6,
                ));
            }
        };
        if header_len > MAX_HEADER_BYTES {
            return Err(header_error(
                format!("NPY header of {header_len} bytes is implausibly long"),
                8,
            ));
        }
        let mut text = vec![0u8; header_len];
        source.read_exact(&mut text).map_err(|_| {
            Error::new(
                ErrorKind::Truncated {
                    detail: "file ends inside the NPY header".into(),
                },
                Location::Byte(header_start),
                0,
            )
        })?;
        let text = String::from_utf8_lossy(&text).into_owned();
        let layout = parse_header(&text).map_err(|detail| header_error(detail, header_start))?;
        let mut info = StreamInfo::new(Format::Npy);
        info.geometry = geometry;
        info.header = vec![
            ("header".into(), text.trim().to_owned()),
            ("shape".into(), layout.count.to_string()),
        ];
        let buf = vec![0; layout.record_bytes * RECORDS_PER_CHUNK];
        Ok(Self {
            source,
            layout,
            buf,
            records_read: 0,
            data_start: header_start + header_len as u64,
            geometry,
            info,
        })
    }
}

/// Parses the Python-literal header dict, e.g.
/// `{'descr': [('x', '<u2'), ('y', '<u2'), ('p', '<i2'), ('t', '<i8')], 'fortran_order': False, 'shape': (5,), }`.
#[allow(clippy::too_many_lines)] // one linear pass over the dict; splitting it hides the order of checks
fn parse_header(text: &str) -> std::result::Result<Layout, String> {
    let after = |key: &str| {
        let quoted = [format!("'{key}'"), format!("\"{key}\"")];
        quoted
            .iter()
            .find_map(|q| text.find(q.as_str()).map(|i| &text[i + q.len()..]))
    };
    let fortran = after("fortran_order").ok_or("header has no fortran_order")?;
    if fortran.trim_start_matches([':', ' ']).starts_with("True") {
        return Err("Fortran-ordered arrays are not supported".into());
    }
    let shape = after("shape").ok_or("header has no shape")?;
    let shape = shape
        .trim_start_matches([':', ' '])
        .strip_prefix('(')
        .ok_or("shape is not a tuple")?;
    let close = shape.find(')').ok_or("unreadable shape")?;
    let dims: Vec<&str> = shape[..close]
        .split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .collect();
    if dims.len() != 1 {
        return Err(format!(
            "shape ({}) is not one-dimensional",
            dims.join(", ")
        ));
    }
    let count: u64 = dims[0]
        .parse()
        .map_err(|_| format!("shape {:?} is not a count", dims[0]))?;
    let descr = after("descr").ok_or("header has no descr")?;
    let descr = descr.trim_start_matches([':', ' ']);
    if !descr.starts_with('[') {
        return Err("the array is not structured (descr is not a field list); event files need fields x, y, t, p".into());
    }
    // Fields: ('name', 'type') or ('name', 'type', (shape,)); nested structures are refused.
    let body = &descr[1..descr.find(']').ok_or("unterminated descr")?];
    let mut offset = 0;
    let mut found: [Option<Field>; 4] = [None; 4];
    for item in body.split('(').skip(1) {
        let parts: Vec<&str> = item
            .split(',')
            .map(|s| {
                s.trim()
                    .trim_end_matches(')')
                    .trim()
                    .trim_matches(['\'', '"'])
            })
            .collect();
        if parts.len() < 2 {
            continue;
        }
        let (name, ty) = (parts[0].to_ascii_lowercase(), parts[1]);
        let size = if let Some(scalar) = Scalar::parse(ty) {
            let slot = match name.as_str() {
                n if crate::columns::TIME_NAMES.contains(&n) => Some(0),
                "x" => Some(1),
                "y" => Some(2),
                "p" | "pol" | "polarity" | "on" => Some(3),
                _ => None,
            };
            if let Some(slot) = slot {
                found[slot] = Some(Field { offset, scalar });
            }
            scalar.size()
        } else if let Some(n) = ty.strip_prefix("|V").or_else(|| ty.strip_prefix("V")) {
            n.parse::<usize>()
                .map_err(|_| format!("padding field type {ty:?}"))?
        } else if ty.starts_with('>') {
            return Err(format!(
                "field {name:?} is big-endian ({ty}); only little-endian is supported"
            ));
        } else {
            let size: usize = ty
                .trim_start_matches(['<', '|', '='])
                .get(1..)
                .and_then(|n| n.parse().ok())
                .ok_or_else(|| format!("field {name:?} has unsupported type {ty:?}"))?;
            if ["t", "x", "y", "p"].contains(&name.as_str()) {
                return Err(format!(
                    "field {name:?} has type {ty:?}; event fields must be integers or bool (times in integer µs)"
                ));
            }
            size
        };
        offset += size;
    }
    let names = ["time (t)", "x", "y", "polarity (p)"];
    let mut fields = [Field {
        offset: 0,
        scalar: Scalar::U8,
    }; 4];
    for (i, f) in found.iter().enumerate() {
        fields[i] = f.ok_or_else(|| {
            format!(
                "no {} field in descr {}",
                names[i],
                &descr[..descr.find(']').map_or(descr.len(), |e| e + 1)]
            )
        })?;
    }
    if offset > MAX_RECORD_BYTES {
        return Err(format!(
            "records of {offset} bytes are not event records (at most {MAX_RECORD_BYTES})"
        ));
    }
    Ok(Layout {
        record_bytes: offset,
        t: fields[0],
        x: fields[1],
        y: fields[2],
        p: fields[3],
        count,
    })
}

impl<R: BufRead + Send> EventSource for NpyReader<R> {
    fn info(&self) -> &StreamInfo {
        &self.info
    }

    fn read_chunk(
        &mut self,
        events: &mut EventBuffer,
        _triggers: &mut Vec<Trigger>,
    ) -> Result<bool> {
        let remaining = self.layout.count - self.records_read;
        if remaining == 0 {
            return Ok(false);
        }
        let n = remaining.min(RECORDS_PER_CHUNK as u64) as usize;
        let bytes = n * self.layout.record_bytes;
        let at = self.bytes_read();
        let mut filled = 0;
        while filled < bytes {
            match self.source.read(&mut self.buf[filled..bytes]) {
                Ok(0) => break,
                Ok(k) => filled += k,
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
                Err(e) => {
                    return Err(Error::new(
                        ErrorKind::Io(e),
                        Location::Byte(at),
                        self.records_read,
                    ));
                }
            }
        }
        let whole = filled / self.layout.record_bytes;
        let Layout {
            t,
            x,
            y,
            p,
            record_bytes,
            ..
        } = self.layout;
        for (i, record) in self.buf[..whole * record_bytes]
            .chunks_exact(record_bytes)
            .enumerate()
        {
            let value = |f: Field| f.scalar.read(&record[f.offset..]);
            let (tv, xv, yv) = (value(t), value(x), value(y));
            let bad = |detail: String| {
                let at = Location::Byte(at + (i * record_bytes) as u64);
                Error::new(
                    ErrorKind::BadValue { detail },
                    at,
                    self.records_read + i as u64,
                )
            };
            let (Ok(xv), Ok(yv)) = (u16::try_from(xv), u16::try_from(yv)) else {
                return Err(bad(format!(
                    "coordinates ({xv}, {yv}) are not pixel indices"
                )));
            };
            let tv = i64::try_from(tv).map_err(|_| bad(format!("time {tv} overflows i64 µs")))?;
            if let Some(g) = self.geometry
                && !g.contains(xv, yv)
            {
                return Err(bad(format!(
                    "event at ({xv}, {yv}) lies outside the {g} sensor"
                )));
            }
            // Polarity: 0 is OFF; 1, -1→OFF convention: -1 and 0 are OFF, positive is ON.
            let pv = u8::from(value(p) > 0);
            events.push_raw(xv, yv, tv, pv);
        }
        self.records_read += whole as u64;
        if whole < n {
            let detail = format!(
                "the header promises {} records but the file ends after {}",
                self.layout.count, self.records_read
            );
            return Err(Error::new(
                ErrorKind::Truncated { detail },
                Location::Byte(self.bytes_read()),
                self.records_read,
            ));
        }
        Ok(true)
    }

    fn bytes_read(&self) -> u64 {
        self.data_start + self.records_read * self.layout.record_bytes as u64
    }
}

/// `EventCD` dtype descr written by [`NpyWriter`].
pub const EVENT_CD_DESCR: &str =
    "[('x', '<u2'), ('y', '<u2'), ('p', '<i2'), ('', '|V2'), ('t', '<i8')]";
/// Bytes per written record.
pub const EVENT_CD_BYTES: usize = 16;
const SHAPE_DIGITS: usize = 20;

/// Streams events into an `.npy` file in the `EventCD` layout.
pub struct NpyWriter<W: Write + Seek> {
    sink: W,
    count: u64,
    shape_at: u64,
    record: Vec<u8>,
}

impl<W: Write + Seek> NpyWriter<W> {
    /// Writes a header with room for the final count.
    ///
    /// # Errors
    /// I/O faults.
    pub fn new(mut sink: W) -> Result<Self> {
        let start = sink.stream_position()?;
        let (header, shape_offset) = npy_header(EVENT_CD_DESCR, 0);
        sink.write_all(&header)?;
        Ok(Self {
            sink,
            count: 0,
            shape_at: start + shape_offset as u64,
            record: Vec::new(),
        })
    }

    /// Appends the events of `packet`.
    ///
    /// # Errors
    /// I/O faults.
    pub fn write(&mut self, packet: &EventPacket<'_>) -> Result<()> {
        self.record.clear();
        for e in packet.iter() {
            self.record.extend_from_slice(&e.x.to_le_bytes());
            self.record.extend_from_slice(&e.y.to_le_bytes());
            self.record
                .extend_from_slice(&i16::from(e.polarity.as_byte()).to_le_bytes());
            self.record.extend_from_slice(&[0, 0]);
            self.record
                .extend_from_slice(&e.timestamp_micros.to_le_bytes());
        }
        self.sink.write_all(&self.record)?;
        self.count += packet.len() as u64;
        Ok(())
    }

    /// Patches the count into the header and returns the sink.
    ///
    /// # Errors
    /// I/O faults.
    pub fn finish(mut self) -> Result<W> {
        patch_count(&mut self.sink, self.shape_at, self.count)?;
        Ok(self.sink)
    }
}

/// A version-1 header for `count` records of `descr`, padded to 64 bytes; returns it and the
/// offset of the shape digits.
fn npy_header(descr: &str, count: u64) -> (Vec<u8>, usize) {
    let prefix = format!("{{'descr': {descr}, 'fortran_order': False, 'shape': (");
    let shape = format!("{:<width$}", format!("{count},)"), width = SHAPE_DIGITS + 2);
    let mut dict = format!("{prefix}{shape}, }}");
    let total = 10 + dict.len() + 1;
    let padded = total.div_ceil(64) * 64;
    dict.push_str(&" ".repeat(padded - total));
    dict.push('\n');
    let mut out = Vec::with_capacity(padded);
    out.extend_from_slice(NPY_MAGIC);
    out.extend_from_slice(&[1, 0]);
    out.extend_from_slice(&(dict.len() as u16).to_le_bytes());
    out.extend_from_slice(dict.as_bytes());
    (out, 10 + prefix.len())
}

/// Patches the record count into a header written by [`npy_header`].
fn patch_count<W: Write + Seek>(sink: &mut W, shape_at: u64, count: u64) -> Result<()> {
    let end = sink.stream_position()?;
    sink.seek(SeekFrom::Start(shape_at))?;
    write!(
        sink,
        "{:<width$}",
        format!("{count},)"),
        width = SHAPE_DIGITS + 2
    )?;
    sink.seek(SeekFrom::Start(end))?;
    sink.flush()?;
    Ok(())
}

/// Streams a one-dimensional `u8` array (`'|u1'`), e.g. per-event labels, into an `.npy` file.
pub struct NpyU8Writer<W: Write + Seek> {
    sink: W,
    count: u64,
    shape_at: u64,
}

impl<W: Write + Seek> NpyU8Writer<W> {
    /// Writes a header with room for the final count.
    ///
    /// # Errors
    /// I/O faults.
    pub fn new(mut sink: W) -> Result<Self> {
        let start = sink.stream_position()?;
        let (header, shape_offset) = npy_header("'|u1'", 0);
        sink.write_all(&header)?;
        Ok(Self {
            sink,
            count: 0,
            shape_at: start + shape_offset as u64,
        })
    }

    /// Appends `values`.
    ///
    /// # Errors
    /// I/O faults.
    pub fn write(&mut self, values: &[u8]) -> Result<()> {
        self.sink.write_all(values)?;
        self.count += values.len() as u64;
        Ok(())
    }

    /// Patches the count into the header and returns the sink.
    ///
    /// # Errors
    /// I/O faults.
    pub fn finish(mut self) -> Result<W> {
        patch_count(&mut self.sink, self.shape_at, self.count)?;
        Ok(self.sink)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn header_of_common_layouts_parses() {
        let cd = parse_header(&format!(
            "{{'descr': {EVENT_CD_DESCR}, 'fortran_order': False, 'shape': (7,), }}"
        ))
        .unwrap();
        assert_eq!(
            (cd.record_bytes, cd.count, cd.t.offset, cd.p.scalar),
            (16, 7, 8, Scalar::I16)
        );
        let tonic = parse_header("{'descr': [('t', '<i8'), ('x', '<i8'), ('y', '<i8'), ('p', '<i8')], 'fortran_order': False, 'shape': (3,), }").unwrap();
        assert_eq!((tonic.record_bytes, tonic.x.offset), (32, 8));
        let dv = parse_header("{'descr': [('timestamp', '<i8'), ('x', '<i2'), ('y', '<i2'), ('polarity', '|b1'), ('', '|V3')], 'fortran_order': False, 'shape': (0,), }").unwrap();
        assert_eq!((dv.record_bytes, dv.p.scalar), (16, Scalar::Bool));
        let faery = parse_header("{'descr': [('t', '<u8'), ('x', '<u2'), ('y', '<u2'), ('on', '?')], 'fortran_order': False, 'shape': (2,), }").unwrap();
        assert_eq!(faery.record_bytes, 13);
    }

    #[test]
    fn malformed_shapes_are_errors_not_panics() {
        // Found by the npy fuzz target: a multi-byte character where the shape tuple opens.
        for header in [
            "{'descr': [('t', '<i8')], 'fortran_order': False, 'shape': \u{fffd}2,), }",
            "{'descr': [('t', '<i8')], 'fortran_order': False, 'shape': )(, }",
            "{'descr': [('t', '<i8')], 'fortran_order': False, 'shape': ",
        ] {
            assert!(parse_header(header).is_err(), "{header}");
        }
    }

    #[test]
    fn oversized_records_refused() {
        let err = parse_header("{'descr': [('t', '<i8'), ('x', '<u2'), ('y', '<u2'), ('p', '<i2'), ('', '|V1000000')], 'fortran_order': False, 'shape': (2,), }").unwrap_err();
        assert!(err.contains("not event records"), "{err}");
    }

    #[test]
    fn unstructured_and_float_time_refused() {
        assert!(
            parse_header("{'descr': '<f8', 'fortran_order': False, 'shape': (3, 4), }").is_err()
        );
        let err = parse_header("{'descr': [('t', '<f8'), ('x', '<u2'), ('y', '<u2'), ('p', '<i2')], 'fortran_order': False, 'shape': (2,), }").unwrap_err();
        assert!(err.contains("integers"), "{err}");
    }

    #[test]
    fn written_file_reads_back() {
        let events: EventBuffer = (0..5u16)
            .map(|i| fsft_core::Event {
                x: i,
                y: 2 * i,
                timestamp_micros: 1_000_000_000_000 + i64::from(i),
                polarity: fsft_core::Polarity::from_byte((i % 2) as u8),
            })
            .collect();
        let mut writer = NpyWriter::new(std::io::Cursor::new(Vec::new())).unwrap();
        writer.write(&events.as_packet()).unwrap();
        let bytes = writer.finish().unwrap().into_inner();
        assert_eq!(
            (bytes.len() - 5 * 16) % 64,
            0,
            "header padded to 64 bytes, records of 16"
        );
        let mut reader = NpyReader::new(&bytes[..], None).unwrap();
        let mut back = EventBuffer::default();
        while reader.read_chunk(&mut back, &mut Vec::new()).unwrap() {}
        assert_eq!(back, events);
    }
}
