//! Plain text events: a header line naming the columns, then one event per line.
//!
//! Separators: comma, semicolon, tab or spaces. Column names (case-insensitive, an `@N` suffix as
//! in faery's `x@320,y@240` gives the geometry): time `t`, `ts`, `t_us`, `timestamp`; `x`; `y`;
//! polarity `p`, `pol`, `polarity`, `on`. Times are integer µs; polarity is `0/1`, `-1/1` or
//! `true/false`. Lines starting with `#` are comments; a UTF-8 byte-order mark before the
//! header is read past. Times must not decrease from one event to the next: an event earlier
//! than the one before it is an error at its line (a sorted copy is the user's to make, since
//! the tracker and packetizer read events in time order).
//!
//! No line may be longer than [`MAX_LINE_BYTES`] (real lines are under 40 bytes): a longer one,
//! or a file without line breaks such as `/dev/zero`, is refused at its line and byte.
//!
//! The writer emits `t,x@W,y@H,p` (the sensor geometry in faery's `x@W,y@H` header, which this
//! reader takes back) with `p` as `0/1`.

use std::io::{BufRead, Read, Write};

use fsft_core::{EventBuffer, EventPacket, SensorGeometry};

use crate::columns::{P_NAMES, TIME_NAMES, X_NAMES, Y_NAMES};
use crate::error::{Error, ErrorKind, Limit, Location, Result};
use crate::format::Format;
use crate::source::{EventSource, StreamInfo, Trigger};

/// Lines decoded per [`EventSource::read_chunk`] call.
pub const LINES_PER_CHUNK: usize = 65_536;
/// Longest line accepted, bytes (with its line break).
pub const MAX_LINE_BYTES: usize = 64 * 1024;

/// A streaming reader of text events.
pub struct CsvReader<R> {
    source: R,
    columns: [usize; 4],
    separator: Separator,
    line: String,
    line_number: u64,
    bytes: u64,
    events_total: u64,
    last_micros: i64,
    geometry: Option<SensorGeometry>,
    info: StreamInfo,
    finished: bool,
}

#[derive(Clone, Copy, Debug)]
enum Separator {
    Char(char),
    Whitespace,
}

impl Separator {
    /// The fields of `line`, trimmed (no allocation).
    fn split(self, line: &str) -> impl Iterator<Item = &str> {
        let (by_char, by_space) = match self {
            Self::Char(c) => (Some(line.split(c).map(str::trim)), None),
            Self::Whitespace => (None, Some(line.split_whitespace())),
        };
        by_char
            .into_iter()
            .flatten()
            .chain(by_space.into_iter().flatten())
    }
}

impl<R: BufRead + Send> CsvReader<R> {
    /// Reads the header line and prepares to stream the rows. `geometry` (from the caller) wins
    /// over an `x@W,y@H` header.
    ///
    /// # Errors
    /// [`ErrorKind::BadHeader`] when a column is missing, I/O faults.
    pub fn new(mut source: R, geometry: Option<SensorGeometry>) -> Result<Self> {
        let mut line = String::new();
        let mut line_number = 0;
        let mut bytes = 0;
        loop {
            let n = read_line(&mut source, &mut line, line_number + 1, bytes)?;
            line_number += 1;
            bytes += n as u64;
            if n == 0 {
                let detail = "no header line naming the columns t,x,y,p".into();
                return Err(Error::new(
                    ErrorKind::BadHeader { detail },
                    Location::Line(line_number),
                    0,
                ));
            }
            if line_number == 1 && line.starts_with(crate::columns::BOM) {
                line.drain(..crate::columns::BOM.len());
            }
            if !line.trim().is_empty() && !line.trim_start().starts_with('#') {
                break;
            }
        }
        let header = line.trim();
        let separator = [',', ';', '\t']
            .into_iter()
            .find(|&c| header.contains(c))
            .map_or(Separator::Whitespace, Separator::Char);
        let names: Vec<String> = separator
            .split(header)
            .map(str::to_ascii_lowercase)
            .collect();
        let find = |candidates: &[&str], what: &str| {
            names
                .iter()
                .position(|n| candidates.contains(&n.split('@').next().unwrap_or(n)))
                .ok_or_else(|| {
                    let detail =
                        format!("no {what} column (one of {candidates:?}) in header {header:?}");
                    Error::new(
                        ErrorKind::BadHeader { detail },
                        Location::Line(line_number),
                        0,
                    )
                })
        };
        let columns = [
            find(TIME_NAMES, "time")?,
            find(X_NAMES, "x")?,
            find(Y_NAMES, "y")?,
            find(P_NAMES, "polarity")?,
        ];
        let size_of = |i: usize| {
            names[i]
                .split_once('@')
                .and_then(|(_, n)| n.parse::<u16>().ok())
        };
        let header_geometry = match (size_of(columns[1]), size_of(columns[2])) {
            (Some(w), Some(h)) => SensorGeometry::new(w, h).ok(),
            _ => None,
        };
        let geometry = geometry.or(header_geometry);
        let mut info = StreamInfo::new(Format::Csv);
        info.geometry = geometry;
        info.header = vec![("columns".into(), names.join(","))];
        Ok(Self {
            source,
            columns,
            separator,
            line,
            line_number,
            bytes,
            events_total: 0,
            last_micros: i64::MIN,
            geometry,
            info,
            finished: false,
        })
    }

    fn parse_line(&mut self, events: &mut EventBuffer) -> std::result::Result<(), String> {
        let mut fields = [""; 4];
        let mut seen = 0;
        for (i, field) in self.separator.split(self.line.trim()).enumerate() {
            for (slot, &column) in self.columns.iter().enumerate() {
                if column == i {
                    fields[slot] = field;
                    seen += 1;
                }
            }
        }
        if seen < 4 {
            return Err(format!(
                "expected at least {} columns",
                self.columns.iter().max().unwrap_or(&0) + 1
            ));
        }
        let t: i64 = fields[0].parse().map_err(|_| {
            format!(
                "time {:?} is not an integer number of microseconds",
                fields[0]
            )
        })?;
        let x: u16 = fields[1]
            .parse()
            .map_err(|_| format!("x {:?} is not a pixel column 0..65535", fields[1]))?;
        let y: u16 = fields[2]
            .parse()
            .map_err(|_| format!("y {:?} is not a pixel row 0..65535", fields[2]))?;
        let p = match fields[3].to_ascii_lowercase().as_str() {
            "0" | "-1" | "false" | "off" => 0,
            "1" | "true" | "on" => 1,
            other => return Err(format!("polarity {other:?} is not 0/1, -1/1 or true/false")),
        };
        if let Some(g) = self.geometry
            && !g.contains(x, y)
        {
            return Err(format!("event at ({x}, {y}) lies outside the {g} sensor"));
        }
        if t < self.last_micros {
            return Err(format!(
                "time {t} µs is before the previous event's {} µs: events must be in time order (sort the file by its time column)",
                self.last_micros
            ));
        }
        self.last_micros = t;
        events.push_raw(x, y, t, p);
        Ok(())
    }
}

pub(crate) fn bad_text(e: std::io::Error, line: u64) -> Error {
    let kind = if e.kind() == std::io::ErrorKind::InvalidData {
        ErrorKind::BadValue {
            detail: "line is not UTF-8 text".into(),
        }
    } else {
        ErrorKind::Io(e)
    };
    Error::new(kind, Location::Line(line), 0)
}

/// Reads line `number` (starting at file byte `at`) into `line`, cleared first, taking at most
/// [`MAX_LINE_BYTES`]; returns its length (0 at the end of the input).
pub(crate) fn read_line<R: BufRead>(
    source: &mut R,
    line: &mut String,
    number: u64,
    at: u64,
) -> Result<usize> {
    line.clear();
    let n = Read::by_ref(source)
        .take(MAX_LINE_BYTES as u64 + 1)
        .read_line(line)
        .map_err(|e| bad_text(e, number))?;
    if n > MAX_LINE_BYTES {
        let kind = ErrorKind::OverLimit(Box::new(Limit {
            what: format!("CSV line {number} (no line break within the limit)"),
            claimed: n as u64,
            limit: MAX_LINE_BYTES as u64,
            unit: "bytes",
            limit_name: "aeuav_io::csv::MAX_LINE_BYTES",
        }));
        return Err(Error::new(kind, Location::Byte(at), 0));
    }
    Ok(n)
}

impl<R: BufRead + Send> EventSource for CsvReader<R> {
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
        let mut any = false;
        for _ in 0..LINES_PER_CHUNK {
            let n = read_line(
                &mut self.source,
                &mut self.line,
                self.line_number + 1,
                self.bytes,
            )
            .map_err(|mut err| {
                self.finished = true;
                err.events_before = self.events_total;
                err
            })?;
            if n == 0 {
                self.finished = true;
                break;
            }
            self.line_number += 1;
            self.bytes += n as u64;
            let text = self.line.trim();
            if text.is_empty() || text.starts_with('#') {
                continue;
            }
            if let Err(detail) = self.parse_line(events) {
                self.finished = true;
                let at = Location::Line(self.line_number);
                return Err(Error::new(
                    ErrorKind::BadValue { detail },
                    at,
                    self.events_total,
                ));
            }
            self.events_total += 1;
            any = true;
        }
        Ok(any || !self.finished)
    }

    fn bytes_read(&self) -> u64 {
        self.bytes
    }
}

/// Writes `t,x@W,y@H,p` lines.
pub struct CsvWriter<W: Write> {
    sink: W,
}

impl<W: Write> CsvWriter<W> {
    /// Writes the header line, the sensor's size in it (`t,x@1280,y@720,p`).
    ///
    /// # Errors
    /// I/O faults.
    pub fn new(mut sink: W, geometry: SensorGeometry) -> Result<Self> {
        writeln!(sink, "t,x@{},y@{},p", geometry.width, geometry.height)?;
        Ok(Self { sink })
    }

    /// Appends the events of `packet`.
    ///
    /// # Errors
    /// I/O faults.
    pub fn write(&mut self, packet: &EventPacket<'_>) -> Result<()> {
        for e in packet.iter() {
            writeln!(
                self.sink,
                "{},{},{},{}",
                e.timestamp_micros,
                e.x,
                e.y,
                e.polarity.as_byte()
            )?;
        }
        Ok(())
    }

    /// Flushes and returns the sink.
    ///
    /// # Errors
    /// I/O faults.
    pub fn finish(mut self) -> Result<W> {
        self.sink.flush()?;
        Ok(self.sink)
    }
}
