//! NumPy `.npy` structured arrays of events, read and written streaming.
//!
//! Reading accepts the layouts Python event libraries use (`../shared/notes/ecosystem.md` §4.1):
//! one record per event, fields found by name or title (see [`crate::columns`]) — time
//! `t`/`ts`/`timestamp`, `x`, `y`, polarity `p`/`pol`/`polarity`/`on` — each of any integer or
//! `bool` type of either byte order, at any offset; other fields (padding, floats, subarrays,
//! nested structures) are read past. The header is parsed as the Python literal it is (strings,
//! numbers, tuples, lists, dicts, `True`/`False`/`None`), so titled fields
//! (`(('on', 'p'), '|b1')`, as faery's `p`/`on` is saved) are read. Times are integer µs.
//! Format versions 1, 2 and 3; C order only.
//!
//! | writer | descr | record |
//! |---|---|---|
//! | Metavision `EventCD`, `pyfsft.EVENTS_DTYPE`, this writer | `('x','<u2'),('y','<u2'),('p','<i2'),('','\|V2'),('t','<i8')` | 16 |
//! | faery / aedat | `('t','<u8'),('x','<u2'),('y','<u2'),(('on','p'),'\|b1')` (or title `p`, name `on`) | 13 |
//! | tonic | `('x','<i2'),('y','<i2'),('t','<i8'),('p','\|b1')` | 13 |
//! | dv-processing | `('timestamp','<i8'),('x','<i2'),('y','<i2'),('polarity','\|i1'),('','\|V3')` | 16 |
//! | event_camera_py | `('x','<u2'),('y','<u2'),('p','\|i1'),('t','<i4')` | 12 |
//!
//! The records must fill the file exactly: a file shorter than its shape claims is an error
//! naming both sizes, and bytes past the last record are an error (a write cut off before its
//! count was patched in, or a shape too small), never ignored.
//!
//! Writing uses Prophesee's `EventCD` layout: x `<u2` at 0, y `<u2` at 2, p `<i2` at 4, t `<i8` at 8
//! (16 bytes, two padding bytes at 6), which Metavision, faery and `pyfsft.EVENTS_DTYPE` share. The header reserves room
//! for a 20-digit shape, so the count is patched in at the end of a streaming write. The sensor
//! geometry follows the dict as a comment, `# aeuav: sensor 1280x720` (`np.load` reads the
//! header as a Python literal and skips it); this reader takes it back.

use std::io::{BufRead, Seek, SeekFrom, Write};

use fsft_core::{EventBuffer, EventPacket, SensorGeometry};

use crate::error::{Error, ErrorKind, Limit, Location, Result};
use crate::format::{Format, NPY_MAGIC};
use crate::source::{EventSource, StreamInfo, Trigger};

/// Records decoded per chunk (fewer when records are long: a chunk is at most
/// [`CHUNK_BYTES`]).
pub const RECORDS_PER_CHUNK: usize = 65_536;
/// Bytes of records read per chunk, at most.
pub const CHUNK_BYTES: usize = 1 << 20;
/// How the writer marks the sensor geometry in the header's padding.
pub const GEOMETRY_COMMENT: &str = "# aeuav: sensor ";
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

/// The byte order of a field.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum ByteOrder {
    Little,
    Big,
}

impl Scalar {
    fn size(self) -> usize {
        match self {
            Self::U8 | Self::I8 | Self::Bool => 1,
            Self::U16 | Self::I16 => 2,
            Self::U32 | Self::I32 => 4,
            Self::U64 | Self::I64 => 8,
        }
    }

    #[inline]
    fn read(self, b: &[u8], order: ByteOrder) -> i128 {
        let n = self.size();
        let mut bytes = [0u8; 8];
        bytes[..n].copy_from_slice(&b[..n]);
        if order == ByteOrder::Big {
            bytes[..n].reverse();
        }
        let unsigned = u64::from_le_bytes(bytes);
        match self {
            Self::U8 | Self::Bool | Self::U16 | Self::U32 | Self::U64 => i128::from(unsigned),
            Self::I8 => i128::from(unsigned as u8 as i8),
            Self::I16 => i128::from(unsigned as u16 as i16),
            Self::I32 => i128::from(unsigned as u32 as i32),
            Self::I64 => i128::from(unsigned as i64),
        }
    }
}

/// One field of a record: offset, scalar type and byte order.
#[derive(Clone, Copy, Debug)]
struct Field {
    offset: usize,
    scalar: Scalar,
    order: ByteOrder,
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
    /// The geometry the writer left in the header's padding.
    geometry: Option<SensorGeometry>,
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
    finished: bool,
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
            let kind = ErrorKind::OverLimit(Box::new(Limit {
                what: "the NPY header".into(),
                claimed: header_len as u64,
                limit: MAX_HEADER_BYTES as u64,
                unit: "bytes",
                limit_name: "aeuav_io::npy::MAX_HEADER_BYTES",
            }));
            return Err(Error::new(kind, Location::Byte(8), 0));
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
        let geometry = geometry.or(layout.geometry);
        let mut info = StreamInfo::new(Format::Npy);
        info.geometry = geometry;
        info.header = vec![
            ("header".into(), text.trim().to_owned()),
            ("shape".into(), layout.count.to_string()),
        ];
        // One chunk's records, and no more than the shape claims (which may lie).
        let records = (CHUNK_BYTES / layout.record_bytes)
            .clamp(1, RECORDS_PER_CHUNK)
            .min(usize::try_from(layout.count).unwrap_or(usize::MAX));
        let buf = vec![0; layout.record_bytes * records];
        Ok(Self {
            source,
            layout,
            buf,
            records_read: 0,
            data_start: header_start + header_len as u64,
            geometry,
            info,
            finished: false,
        })
    }
}

/// A value of the Python literal the NPY header is: the subset `np.save` writes.
#[derive(Clone, Debug, PartialEq)]
enum Literal {
    Str(String),
    Int(i128),
    Bool(bool),
    None,
    Tuple(Vec<Literal>),
    List(Vec<Literal>),
    Dict(Vec<(Literal, Literal)>),
}

/// Deepest nesting of brackets accepted in a header (real ones nest 4 deep).
const MAX_LITERAL_DEPTH: usize = 32;

/// A recursive-descent reader of Python literals over the header text.
struct LiteralParser<'a> {
    text: &'a str,
    pos: usize,
}

impl<'a> LiteralParser<'a> {
    fn new(text: &'a str) -> Self {
        Self { text, pos: 0 }
    }

    fn rest(&self) -> &'a str {
        &self.text[self.pos..]
    }

    fn skip_space(&mut self) {
        let rest = self.rest();
        self.pos += rest.len() - rest.trim_start().len();
    }

    fn peek(&mut self) -> Option<char> {
        self.skip_space();
        self.rest().chars().next()
    }

    fn expect(&mut self, c: char) -> std::result::Result<(), String> {
        if self.peek() == Some(c) {
            self.pos += c.len_utf8();
            Ok(())
        } else {
            Err(format!(
                "expected {c:?} at header character {} ({:?})",
                self.pos,
                self.rest().chars().take(12).collect::<String>()
            ))
        }
    }

    fn value(&mut self, depth: usize) -> std::result::Result<Literal, String> {
        if depth > MAX_LITERAL_DEPTH {
            return Err(format!(
                "header nests deeper than {MAX_LITERAL_DEPTH} brackets"
            ));
        }
        match self.peek() {
            Some(q @ ('\'' | '"')) => self.string(q),
            Some('(') => {
                let (items, single) = self.sequence('(', ')', depth)?;
                // `(x)` is x in Python; `(x,)` and `()` are tuples.
                Ok(if single {
                    items.into_iter().next().unwrap_or(Literal::None)
                } else {
                    Literal::Tuple(items)
                })
            }
            Some('[') => Ok(Literal::List(self.sequence('[', ']', depth)?.0)),
            Some('{') => self.dict(depth),
            Some(c) if c.is_ascii_digit() || c == '-' => self.int(),
            Some(_) => {
                let word: String = self
                    .rest()
                    .chars()
                    .take_while(char::is_ascii_alphanumeric)
                    .collect();
                self.pos += word.len();
                match word.as_str() {
                    "True" => Ok(Literal::Bool(true)),
                    "False" => Ok(Literal::Bool(false)),
                    "None" => Ok(Literal::None),
                    _ => Err(format!(
                        "unexpected {:?} at header character {}",
                        self.rest().chars().take(12).collect::<String>(),
                        self.pos - word.len()
                    )),
                }
            }
            None => Err("header ends inside a value".into()),
        }
    }

    fn string(&mut self, quote: char) -> std::result::Result<Literal, String> {
        self.pos += 1;
        let mut out = String::new();
        let mut chars = self.rest().char_indices();
        while let Some((i, c)) = chars.next() {
            match c {
                '\\' => match chars.next() {
                    Some((_, e)) => out.push(e),
                    None => break,
                },
                c if c == quote => {
                    self.pos += i + 1;
                    return Ok(Literal::Str(out));
                }
                c => out.push(c),
            }
        }
        Err("unterminated string in the header".into())
    }

    fn int(&mut self) -> std::result::Result<Literal, String> {
        let rest = self.rest();
        let len = rest
            .char_indices()
            .find(|&(i, c)| !(c.is_ascii_digit() || (i == 0 && c == '-')))
            .map_or(rest.len(), |(i, _)| i);
        // Python 2's long suffix, which old numpy wrote in shapes.
        let digits = &rest[..len];
        self.pos += len;
        if self.rest().starts_with('L') {
            self.pos += 1;
        }
        digits
            .parse()
            .map(Literal::Int)
            .map_err(|_| format!("{digits:?} is not an integer"))
    }

    /// Items up to `close`, and whether there was exactly one without a trailing comma.
    fn sequence(
        &mut self,
        open: char,
        close: char,
        depth: usize,
    ) -> std::result::Result<(Vec<Literal>, bool), String> {
        self.expect(open)?;
        let mut items = Vec::new();
        let mut trailing_comma = false;
        while self.peek() != Some(close) {
            items.push(self.value(depth + 1)?);
            trailing_comma = false;
            if self.peek() == Some(',') {
                self.pos += 1;
                trailing_comma = true;
            } else {
                break;
            }
        }
        self.expect(close)?;
        let single = items.len() == 1 && !trailing_comma;
        Ok((items, single))
    }

    fn dict(&mut self, depth: usize) -> std::result::Result<Literal, String> {
        self.expect('{')?;
        let mut items = Vec::new();
        while self.peek() != Some('}') {
            let key = self.value(depth + 1)?;
            self.expect(':')?;
            let value = self.value(depth + 1)?;
            items.push((key, value));
            if self.peek() == Some(',') {
                self.pos += 1;
            } else {
                break;
            }
        }
        self.expect('}')?;
        Ok(Literal::Dict(items))
    }
}

/// What a numpy type string (`'<u2'`, `'|b1'`, `'?'`, `'>i8'`, `'|V3'`, `'<f8'`, `'<M8[us]'`)
/// describes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum TypeCode {
    /// An integer or bool this reader decodes.
    Scalar(Scalar, ByteOrder),
    /// Anything else of known size (floats, void padding, strings, datetimes): skipped, and
    /// refused as an event field.
    Other(usize),
}

fn type_code(text: &str) -> std::result::Result<TypeCode, String> {
    let (order, rest) = match text.chars().next() {
        Some('>') => (ByteOrder::Big, &text[1..]),
        Some('<' | '=' | '|') => (ByteOrder::Little, &text[1..]),
        _ => (ByteOrder::Little, text),
    };
    let mut chars = rest.chars();
    let kind = chars.next().ok_or_else(|| format!("empty type {text:?}"))?;
    let digits: String = chars.take_while(char::is_ascii_digit).collect();
    let size: Option<usize> = digits.parse().ok();
    let bad = || format!("unsupported type {text:?}");
    let scalar = match (kind, size) {
        ('?', None) | ('b', Some(1)) => Some(Scalar::Bool),
        ('u', Some(1)) | ('B', None) => Some(Scalar::U8),
        ('i', Some(1)) => Some(Scalar::I8),
        ('u', Some(2)) | ('H', None) => Some(Scalar::U16),
        ('i', Some(2)) | ('h', None) => Some(Scalar::I16),
        ('u', Some(4)) | ('I', None) => Some(Scalar::U32),
        ('i', Some(4)) => Some(Scalar::I32),
        ('u', Some(8)) | ('Q', None) => Some(Scalar::U64),
        ('i', Some(8)) | ('q', None) => Some(Scalar::I64),
        _ => None,
    };
    if let Some(scalar) = scalar {
        return Ok(TypeCode::Scalar(scalar, order));
    }
    let size = match (kind, size) {
        ('f' | 'c' | 'V' | 'S' | 'a' | 'M' | 'm' | 'i' | 'u', Some(n)) => n,
        ('U', Some(n)) => n.checked_mul(4).ok_or_else(bad)?,
        ('e', None) => 2,
        ('f', None) => 4,
        ('d', None) => 8,
        _ => return Err(bad()),
    };
    Ok(TypeCode::Other(size))
}

/// Bytes of a (sub)array or nested structure described by `ty`, with an optional `shape`.
fn field_size(ty: &Literal, shape: Option<&Literal>) -> std::result::Result<usize, String> {
    let one = match ty {
        Literal::Str(code) => match type_code(code)? {
            TypeCode::Scalar(s, _) => s.size(),
            TypeCode::Other(n) => n,
        },
        Literal::List(fields) => {
            let mut total = 0usize;
            for f in fields {
                let Literal::Tuple(parts) = f else {
                    return Err("a nested field is not a (name, type) tuple".into());
                };
                let size = field_size(
                    parts.get(1).ok_or("a nested field has no type")?,
                    parts.get(2),
                )?;
                total = total.checked_add(size).ok_or("record size overflows")?;
            }
            total
        }
        other => {
            return Err(format!(
                "a field type {other:?} is neither a string nor a field list"
            ));
        }
    };
    let count = match shape {
        None => 1,
        Some(Literal::Int(n)) => usize::try_from(*n).map_err(|_| format!("subarray shape {n}"))?,
        Some(Literal::Tuple(dims)) => dims.iter().try_fold(1usize, |acc, d| match d {
            Literal::Int(n) => usize::try_from(*n)
                .ok()
                .and_then(|n| acc.checked_mul(n))
                .ok_or_else(|| format!("subarray shape {dims:?}")),
            _ => Err(format!("subarray shape {dims:?}")),
        })?,
        Some(other) => return Err(format!("subarray shape {other:?}")),
    };
    one.checked_mul(count)
        .filter(|&n| n <= MAX_RECORD_BYTES)
        .ok_or_else(|| {
            format!("a field of more than {MAX_RECORD_BYTES} bytes: records that long are not event records")
        })
}

/// The names a field answers to: its name, and its title when it has one
/// (`(('on', 'p'), '|b1')`: title `on`, name `p`).
fn field_names(name: &Literal) -> std::result::Result<Vec<String>, String> {
    match name {
        Literal::Str(n) => Ok(vec![n.to_ascii_lowercase()]),
        Literal::Tuple(pair) if pair.len() == 2 => pair
            .iter()
            .map(|p| match p {
                Literal::Str(n) => Ok(n.to_ascii_lowercase()),
                other => Err(format!("field title {other:?} is not a string")),
            })
            .collect(),
        other => Err(format!(
            "field name {other:?} is neither a string nor (title, name)"
        )),
    }
}

/// The sensor geometry written in the header's padding as `# aeuav: sensor WxH` (numpy
/// reads the header as a Python literal, so a comment after the dict is invisible to it).
fn geometry_comment(text: &str) -> Option<SensorGeometry> {
    let after = &text[text.find(GEOMETRY_COMMENT)? + GEOMETRY_COMMENT.len()..];
    after.split_whitespace().next()?.parse().ok()
}

/// Parses the Python-literal header dict, e.g.
/// `{'descr': [('x', '<u2'), ('y', '<u2'), ('p', '<i2'), ('t', '<i8')], 'fortran_order': False, 'shape': (5,), }`.
#[allow(clippy::too_many_lines)] // one linear pass over the dict; splitting it hides the order of checks
fn parse_header(text: &str) -> std::result::Result<Layout, String> {
    let mut parser = LiteralParser::new(text);
    let Literal::Dict(items) = parser.value(0)? else {
        return Err("the header is not a dict".into());
    };
    let rest = parser.rest().trim();
    if !(rest.is_empty() || rest.starts_with('#')) {
        return Err(format!(
            "unexpected {:?} after the header dict",
            rest.chars().take(12).collect::<String>()
        ));
    }
    let get = |key: &str| {
        items
            .iter()
            .find(|(k, _)| *k == Literal::Str(key.to_owned()))
            .map(|(_, v)| v)
            .ok_or_else(|| format!("header has no {key}"))
    };
    match get("fortran_order")? {
        Literal::Bool(false) => {}
        Literal::Bool(true) => return Err("Fortran-ordered arrays are not supported".into()),
        other => return Err(format!("fortran_order {other:?} is not True or False")),
    }
    let count = match get("shape")? {
        Literal::Tuple(dims) => match dims.as_slice() {
            [Literal::Int(n)] => {
                u64::try_from(*n).map_err(|_| format!("shape ({n},) is not a count"))?
            }
            _ => {
                return Err(format!(
                    "shape {dims:?} is not one-dimensional (one record per event)"
                ));
            }
        },
        other => return Err(format!("shape {other:?} is not a tuple")),
    };
    let Literal::List(fields) = get("descr")? else {
        return Err("the array is not structured (descr is not a field list); event files need fields x, y, t, p".into());
    };
    let mut offset = 0usize;
    let mut found: [Option<Field>; 4] = [None; 4];
    for field in fields {
        let Literal::Tuple(parts) = field else {
            return Err(format!("descr entry {field:?} is not a (name, type) tuple"));
        };
        let (Some(name), Some(ty)) = (parts.first(), parts.get(1)) else {
            return Err(format!("descr entry {parts:?} has no type"));
        };
        let names = field_names(name)?;
        let slot = names.iter().find_map(|n| crate::columns::slot_of(n));
        let size = field_size(ty, parts.get(2))?;
        if let Some(slot) = slot {
            let shown = names.join("/");
            let (Literal::Str(code), None) = (ty, parts.get(2)) else {
                return Err(format!(
                    "field {shown:?} is not one scalar ({ty:?}{}); event fields must be integers or bool",
                    parts
                        .get(2)
                        .map_or(String::new(), |s| format!(", shape {s:?}"))
                ));
            };
            match type_code(code)? {
                TypeCode::Scalar(scalar, order) => {
                    found[slot] = Some(Field {
                        offset,
                        scalar,
                        order,
                    });
                }
                TypeCode::Other(_) => {
                    return Err(format!(
                        "field {shown:?} has type {code:?}; event fields must be integers or bool (times in integer µs)"
                    ));
                }
            }
        }
        offset = offset
            .checked_add(size)
            .filter(|&n| n <= MAX_RECORD_BYTES)
            .ok_or_else(|| {
                format!("records of more than {MAX_RECORD_BYTES} bytes are not event records")
            })?;
    }
    let wanted = ["time (t)", "x", "y", "polarity (p)"];
    let mut resolved = [Field {
        offset: 0,
        scalar: Scalar::U8,
        order: ByteOrder::Little,
    }; 4];
    for (i, f) in found.iter().enumerate() {
        resolved[i] = f.ok_or_else(|| {
            let present: Vec<String> = fields
                .iter()
                .filter_map(|f| match f {
                    Literal::Tuple(p) => p.first().and_then(|n| field_names(n).ok()),
                    _ => None,
                })
                .map(|n| n.join("/"))
                .collect();
            format!("no {} field among [{}]", wanted[i], present.join(", "))
        })?;
    }
    if offset == 0 {
        return Err("records of 0 bytes".into());
    }
    Ok(Layout {
        record_bytes: offset,
        t: resolved[0],
        x: resolved[1],
        y: resolved[2],
        p: resolved[3],
        count,
        geometry: geometry_comment(rest),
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
        if self.finished {
            return Ok(false);
        }
        let remaining = self.layout.count - self.records_read;
        if remaining == 0 {
            self.finished = true;
            return self.check_end();
        }
        let n = remaining.min((self.buf.len() / self.layout.record_bytes) as u64) as usize;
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
            let value = |f: Field| f.scalar.read(&record[f.offset..], f.order);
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
            self.finished = true;
            let record_bytes = self.layout.record_bytes as u64;
            let present =
                self.records_read * record_bytes + (filled % record_bytes as usize) as u64;
            let detail = format!(
                "the header's shape declares {} records of {record_bytes} bytes ({} bytes of data) but the file ends after {} records ({present} bytes of data)",
                self.layout.count,
                u128::from(self.layout.count) * u128::from(record_bytes),
                self.records_read,
            );
            return Err(Error::new(
                ErrorKind::Truncated { detail },
                Location::Byte(self.data_start + present),
                self.records_read,
            ));
        }
        Ok(true)
    }

    fn bytes_read(&self) -> u64 {
        self.data_start + self.records_read * self.layout.record_bytes as u64
    }
}

impl<R: BufRead + Send> NpyReader<R> {
    /// After the last record the shape declares: the end of the file, or an error counting
    /// the bytes that follow.
    fn check_end(&mut self) -> Result<bool> {
        let end = self.bytes_read();
        let extra = std::io::copy(&mut self.source, &mut std::io::sink())
            .map_err(|e| Error::new(ErrorKind::Io(e), Location::Byte(end), self.records_read))?;
        if extra == 0 {
            return Ok(false);
        }
        let detail = format!(
            "the header's shape declares {} records, which end at byte {end}, but {extra} more bytes follow them (a write cut off before its count was patched in, or a shape too small)",
            self.layout.count
        );
        Err(Error::new(
            ErrorKind::BadValue { detail },
            Location::Byte(end),
            self.records_read,
        ))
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
    /// Writes a header with room for the final count, and the sensor's geometry.
    ///
    /// # Errors
    /// I/O faults.
    pub fn new(mut sink: W, geometry: SensorGeometry) -> Result<Self> {
        let start = sink.stream_position()?;
        let comment = format!("{GEOMETRY_COMMENT}{geometry}");
        let (header, shape_offset) = npy_header(EVENT_CD_DESCR, &comment);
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

/// A version-1 header for 0 records of `descr`, `comment` after the dict (empty for none),
/// padded to 64 bytes; returns it and the offset of the shape digits.
fn npy_header(descr: &str, comment: &str) -> (Vec<u8>, usize) {
    let prefix = format!("{{'descr': {descr}, 'fortran_order': False, 'shape': (");
    let shape = format!("{:<width$}", "0,)", width = SHAPE_DIGITS + 2);
    let mut dict = format!("{prefix}{shape}, }} {comment}");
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
        let (header, shape_offset) = npy_header("'|u1'", "");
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
        let geometry = SensorGeometry::new(1280, 720).unwrap();
        let mut writer = NpyWriter::new(std::io::Cursor::new(Vec::new()), geometry).unwrap();
        writer.write(&events.as_packet()).unwrap();
        let bytes = writer.finish().unwrap().into_inner();
        assert_eq!(
            (bytes.len() - 5 * 16) % 64,
            0,
            "header padded to 64 bytes, records of 16"
        );
        let mut reader = NpyReader::new(&bytes[..], None).unwrap();
        assert_eq!(
            reader.info().geometry,
            Some(geometry),
            "the geometry comes back"
        );
        let mut back = EventBuffer::default();
        while reader.read_chunk(&mut back, &mut Vec::new()).unwrap() {}
        assert_eq!(back, events);
    }

    /// The headers `np.save` writes (numpy 2.4) for the dtypes of the libraries users bring
    /// (`../shared/notes/ecosystem.md` §4.1), as (who, descr, record bytes, t, x, y, p offsets).
    const SAVED_LAYOUTS: &[(&str, &str, usize, [usize; 4])] = &[
        (
            "Metavision EventCD / pyfsft.EVENTS_DTYPE",
            "[('x', '<u2'), ('y', '<u2'), ('p', '<i2'), ('', '|V2'), ('t', '<i8')]",
            16,
            [8, 0, 2, 4],
        ),
        (
            "faery, p titled on",
            "[('t', '<u8'), ('x', '<u2'), ('y', '<u2'), (('on', 'p'), '|b1')]",
            13,
            [0, 8, 10, 12],
        ),
        (
            "faery / aedat, on titled p",
            "[('t', '<u8'), ('x', '<u2'), ('y', '<u2'), (('p', 'on'), '|b1')]",
            13,
            [0, 8, 10, 12],
        ),
        (
            "tonic events_struct",
            "[('x', '<i2'), ('y', '<i2'), ('t', '<i8'), ('p', '|b1')]",
            13,
            [4, 0, 2, 12],
        ),
        (
            "dv-processing EventStore.numpy()",
            "[('timestamp', '<i8'), ('x', '<i2'), ('y', '<i2'), ('polarity', '|i1'), ('', '|V3')]",
            16,
            [0, 8, 10, 12],
        ),
        (
            "event_camera_py",
            "[('x', '<u2'), ('y', '<u2'), ('p', '|i1'), ('t', '<i4')]",
            9,
            [5, 0, 2, 4],
        ),
        (
            "expelliarmus, aligned",
            "[('t', '<i8'), ('x', '<i2'), ('y', '<i2'), ('p', '|u1'), ('', '|V3')]",
            16,
            [0, 8, 10, 12],
        ),
        (
            "a byte-swapped EventCD",
            "[('x', '>u2'), ('y', '>u2'), ('p', '>i2'), ('', '|V2'), ('t', '>i8')]",
            16,
            [8, 0, 2, 4],
        ),
        (
            "with a subarray and a nested structure read past",
            "[('t', '<i8'), ('xy', '<u2', (2,)), ('s', [('a', '<f4'), ('b', '|u1')]), ('x', '<u2'), ('y', '<u2'), ('p', '|u1')]",
            22,
            [0, 17, 19, 21],
        ),
    ];

    #[test]
    fn every_layout_np_save_writes_for_the_ecosystem_parses() {
        for &(who, descr, record_bytes, [t, x, y, p]) in SAVED_LAYOUTS {
            let header = format!("{{'descr': {descr}, 'fortran_order': False, 'shape': (2,), }}");
            let layout = parse_header(&header).unwrap_or_else(|e| panic!("{who}: {e}"));
            let offsets = [
                layout.t.offset,
                layout.x.offset,
                layout.y.offset,
                layout.p.offset,
            ];
            assert_eq!(
                (layout.record_bytes, offsets),
                (record_bytes, [t, x, y, p]),
                "{who}"
            );
        }
    }

    #[test]
    fn a_titled_faery_file_reads_its_polarity() {
        let header = "{'descr': [('t', '<u8'), ('x', '<u2'), ('y', '<u2'), (('on', 'p'), '|b1')], 'fortran_order': False, 'shape': (2,), }";
        let mut bytes = npy_bytes(header);
        for (t, x, y, on) in [(5u64, 3u16, 4u16, 1u8), (9, 7, 8, 0)] {
            bytes.extend_from_slice(&t.to_le_bytes());
            bytes.extend_from_slice(&x.to_le_bytes());
            bytes.extend_from_slice(&y.to_le_bytes());
            bytes.push(on);
        }
        let mut reader = NpyReader::new(&bytes[..], None).unwrap();
        let mut events = EventBuffer::default();
        while reader.read_chunk(&mut events, &mut Vec::new()).unwrap() {}
        let got: Vec<_> = events
            .as_packet()
            .iter()
            .map(|e| (e.timestamp_micros, e.x, e.y, e.polarity.as_byte()))
            .collect();
        assert_eq!(got, [(5, 3, 4, 1), (9, 7, 8, 0)]);
    }

    #[test]
    fn big_endian_fields_read_as_their_values() {
        let header = "{'descr': [('x', '>u2'), ('y', '>u2'), ('p', '>i2'), ('', '|V2'), ('t', '>i8')], 'fortran_order': False, 'shape': (1,), }";
        let mut bytes = npy_bytes(header);
        bytes.extend_from_slice(&640u16.to_be_bytes());
        bytes.extend_from_slice(&480u16.to_be_bytes());
        bytes.extend_from_slice(&1i16.to_be_bytes());
        bytes.extend_from_slice(&[0, 0]);
        bytes.extend_from_slice(&1_234_567i64.to_be_bytes());
        let mut reader = NpyReader::new(&bytes[..], None).unwrap();
        let mut events = EventBuffer::default();
        while reader.read_chunk(&mut events, &mut Vec::new()).unwrap() {}
        let e = events.event(0);
        assert_eq!(
            (e.x, e.y, e.timestamp_micros, e.polarity.as_byte()),
            (640, 480, 1_234_567, 1)
        );
    }

    #[test]
    fn fields_that_are_not_one_integer_are_refused_by_name() {
        for (descr, wanted) in [
            (
                "[('t', '<i8'), ('x', '<u2', (2,)), ('y', '<u2'), ('p', '|u1')]",
                "\"x\" is not one scalar",
            ),
            (
                "[('t', '<M8[us]'), ('x', '<u2'), ('y', '<u2'), ('p', '|u1')]",
                "\"t\" has type \"<M8[us]\"",
            ),
            (
                "[('t', '|O'), ('x', '<u2'), ('y', '<u2'), ('p', '|u1')]",
                "unsupported type \"|O\"",
            ),
            (
                "[('t', '<i8'), ('x', '<u2'), ('y', '<u2')]",
                "no polarity (p) field among [t, x, y]",
            ),
        ] {
            let header = format!("{{'descr': {descr}, 'fortran_order': False, 'shape': (2,), }}");
            let err = parse_header(&header).unwrap_err();
            assert!(err.contains(wanted), "{descr}: {err}");
        }
    }

    #[test]
    fn deep_nesting_is_refused_not_a_stack_overflow() {
        let header = format!(
            "{{'descr': {}, 'fortran_order': False, 'shape': (2,), }}",
            "[".repeat(100_000)
        );
        let err = parse_header(&header).unwrap_err();
        assert!(err.contains("deeper than"), "{err}");
    }

    /// A version-1 file of `header` (padded as numpy pads it), no records yet.
    fn npy_bytes(header: &str) -> Vec<u8> {
        let total = 10 + header.len() + 1;
        let padded = format!("{header}{}\n", " ".repeat(total.div_ceil(64) * 64 - total));
        let mut bytes = NPY_MAGIC.to_vec();
        bytes.extend_from_slice(&[1, 0]);
        bytes.extend_from_slice(&(padded.len() as u16).to_le_bytes());
        bytes.extend_from_slice(padded.as_bytes());
        bytes
    }

    #[test]
    fn bytes_past_the_shape_are_an_error_naming_them() {
        let header = "{'descr': [('t', '<i8'), ('x', '<u2'), ('y', '<u2'), ('p', '|u1')], 'fortran_order': False, 'shape': (1,), }";
        let mut bytes = npy_bytes(header);
        let data_start = bytes.len() as u64;
        bytes.extend_from_slice(&[0; 13 * 3]);
        let mut reader = NpyReader::new(&bytes[..], None).unwrap();
        let mut events = EventBuffer::default();
        assert!(reader.read_chunk(&mut events, &mut Vec::new()).unwrap());
        let err = reader.read_chunk(&mut events, &mut Vec::new()).unwrap_err();
        assert_eq!(err.location, Location::Byte(data_start + 13));
        assert!(err.to_string().contains("26 more bytes follow"), "{err}");
    }

    #[test]
    fn a_file_shorter_than_its_shape_names_both_sizes() {
        let header = "{'descr': [('t', '<i8'), ('x', '<u2'), ('y', '<u2'), ('p', '|u1')], 'fortran_order': False, 'shape': (1000000000000,), }";
        let mut bytes = npy_bytes(header);
        bytes.extend_from_slice(&[0; 13 * 2 + 5]);
        let mut reader = NpyReader::new(&bytes[..], None).unwrap();
        let mut events = EventBuffer::default();
        let err = reader.read_chunk(&mut events, &mut Vec::new()).unwrap_err();
        let text = err.to_string();
        assert!(
            text.contains("1000000000000 records of 13 bytes (13000000000000 bytes of data)")
                && text.contains("ends after 2 records (31 bytes of data)"),
            "{text}"
        );
        assert_eq!(events.len(), 2);
    }
}
