//! iniVation AEDAT 4.0: polarity events of the event streams (`EVTS`); frames, IMU and trigger
//! streams are skipped.
//!
//! Layout (dv-processing / the AEDAT 4.0 specification): the 14-byte line `#!AER-DAT4.0\r\n`; an
//! `i32` size and an `IOHeader` flatbuffer (compression: 0 none, 1–2 LZ4 frame, 3–4 zstd; the
//! byte position of the data table; an XML info node naming each stream's type and size); then
//! packets, each an `i32` stream id, an `i32` size and that many (compressed) bytes of a
//! (size-prefixed) flatbuffer. An `EVTS` packet's root table holds a vector of 16-byte `Event` structs:
//! `i64` timestamp (µs), `i16` x, `i16` y, `u8` polarity, 3 padding bytes. Packets end where the
//! data table starts (or at end of file).
//!
//! Flatbuffer reading is done here by hand on the few offsets needed: root `u32` offset, the
//! table's `i32` vtable offset, the vtable's first field offset, the vector's `u32` length. Every
//! offset is bounds-checked; a bad one is a corrupt packet, never a panic.

use std::io::{BufRead, Read};

use fsft_core::{EventBuffer, SensorGeometry};

use crate::error::{Error, ErrorKind, Location, Result};
use crate::format::{AEDAT4_MAGIC, Format};
use crate::source::{EventSource, StreamInfo, Trigger};

/// Largest packet accepted, bytes (real packets are under 1 MiB).
pub const MAX_PACKET_BYTES: usize = 256 << 20;
const EVENT_BYTES: usize = 16;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Compression {
    None,
    Lz4,
    Zstd,
}

/// A streaming AEDAT 4.0 reader.
pub struct Aedat4Reader<R> {
    source: R,
    compression: Compression,
    event_streams: Vec<i32>,
    data_table_at: Option<u64>,
    offset: u64,
    events_total: u64,
    packet: Vec<u8>,
    plain: Vec<u8>,
    geometry: Option<SensorGeometry>,
    info: StreamInfo,
    finished: bool,
}

fn corrupt(detail: impl Into<String>, at: u64, events: u64) -> Error {
    Error::new(
        ErrorKind::BadValue {
            detail: detail.into(),
        },
        Location::Byte(at),
        events,
    )
}

/// Bounds-checked little-endian reads from a flatbuffer.
fn u32_at(buf: &[u8], at: usize) -> Option<u32> {
    buf.get(at..at + 4)
        .map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
}

fn u16_at(buf: &[u8], at: usize) -> Option<u16> {
    buf.get(at..at + 2)
        .map(|b| u16::from_le_bytes([b[0], b[1]]))
}

/// Position of field `index` of the table at `table`, if present.
fn field(buf: &[u8], table: usize, index: usize) -> Option<usize> {
    let soffset = i64::from(u32_at(buf, table)? as i32);
    let vtable = usize::try_from(table as i64 - soffset).ok()?;
    let vtable_len = usize::from(u16_at(buf, vtable)?);
    let slot = 4 + 2 * index;
    if slot + 2 > vtable_len {
        return None;
    }
    let offset = usize::from(u16_at(buf, vtable + slot)?);
    (offset != 0).then_some(table + offset)
}

/// The table or vector an offset field at `at` points to.
fn follow(buf: &[u8], at: usize) -> Option<usize> {
    at.checked_add(u32_at(buf, at)? as usize)
}

impl<R: BufRead + Send> Aedat4Reader<R> {
    /// Reads the magic line and the `IOHeader`.
    ///
    /// # Errors
    /// A bad magic, a truncated or corrupt header, an unsupported compression.
    pub fn new(mut source: R, geometry: Option<SensorGeometry>) -> Result<Self> {
        let mut magic = [0u8; 14];
        source
            .read_exact(&mut magic)
            .map_err(|_| corrupt("file ends inside the AEDAT4 magic", 0, 0))?;
        if &magic[..12] != AEDAT4_MAGIC {
            return Err(corrupt("not an AEDAT 4.0 file (bad magic)", 0, 0));
        }
        let mut size = [0u8; 4];
        source
            .read_exact(&mut size)
            .map_err(|_| corrupt("file ends before the IOHeader size", 14, 0))?;
        let size = i32::from_le_bytes(size);
        let size = usize::try_from(size)
            .ok()
            .filter(|&s| s <= MAX_PACKET_BYTES)
            .ok_or_else(|| corrupt(format!("IOHeader size {size}"), 14, 0))?;
        let mut header = vec![0u8; size];
        source.read_exact(&mut header).map_err(|_| {
            Error::new(
                ErrorKind::Truncated {
                    detail: "file ends inside the IOHeader".into(),
                },
                Location::Byte(18),
                0,
            )
        })?;
        let bad_header = || corrupt("IOHeader flatbuffer is corrupt", 18, 0);
        let root = follow(&header, 0).ok_or_else(bad_header)?;
        let compression = match field(&header, root, 0)
            .and_then(|f| u32_at(&header, f))
            .unwrap_or(0)
        {
            0 => Compression::None,
            1 | 2 => Compression::Lz4,
            3 | 4 => Compression::Zstd,
            other => {
                return Err(corrupt(
                    format!("unknown AEDAT4 compression {other}"),
                    18,
                    0,
                ));
            }
        };
        let data_table_at = field(&header, root, 1)
            .and_then(|f| header.get(f..f + 8))
            .map(|b| i64::from_le_bytes([b[0], b[1], b[2], b[3], b[4], b[5], b[6], b[7]]))
            .and_then(|p| u64::try_from(p).ok());
        let info_xml = field(&header, root, 2)
            .and_then(|f| follow(&header, f))
            .and_then(|s| {
                let len = u32_at(&header, s)? as usize;
                header.get(s + 4..s + 4 + len)
            })
            .map(|b| String::from_utf8_lossy(b).into_owned())
            .unwrap_or_default();
        let streams = parse_streams(&info_xml);
        let event_streams: Vec<i32> = streams
            .iter()
            .filter(|s| s.kind == "EVTS")
            .map(|s| s.id)
            .collect();
        let stream_geometry = streams
            .iter()
            .find(|s| s.kind == "EVTS")
            .and_then(|s| s.geometry);
        let geometry = geometry.or(stream_geometry);
        let mut info = StreamInfo::new(Format::Aedat4);
        info.geometry = geometry;
        info.header = streams
            .iter()
            .map(|s| (format!("stream {}", s.id), s.kind.clone()))
            .collect();
        info.header
            .push(("compression".into(), format!("{compression:?}")));
        Ok(Self {
            source,
            compression,
            event_streams,
            data_table_at,
            offset: 18 + size as u64,
            events_total: 0,
            packet: Vec::new(),
            plain: Vec::new(),
            geometry,
            info,
            finished: false,
        })
    }
}

struct StreamDecl {
    id: i32,
    kind: String,
    geometry: Option<SensorGeometry>,
}

/// Finds the stream nodes of the info XML: nodes named by an integer (the stream id), as in
/// `<node name="0" path="/mainloop/Recorder/outInfo/0/">`, with their `typeIdentifier` and the
/// `sizeX` / `sizeY` attributes of their `info` child.
fn parse_streams(xml: &str) -> Vec<StreamDecl> {
    let attr = |block: &str, key: &str| -> Option<String> {
        let rest = &block[block.find(&format!("key=\"{key}\""))?..];
        let open = rest.find('>')? + 1;
        let close = rest[open..].find('<')?;
        Some(rest[open..open + close].trim().to_owned())
    };
    let mut starts: Vec<(usize, i32)> = Vec::new();
    for (at, _) in xml.match_indices("<node name=\"") {
        let name = &xml[at + 12..];
        let id = name
            .find('"')
            .and_then(|end| name[..end].parse::<i32>().ok());
        if let Some(id) = id {
            starts.push((at, id));
        }
    }
    let mut streams = Vec::new();
    for (k, &(at, id)) in starts.iter().enumerate() {
        let end = starts.get(k + 1).map_or(xml.len(), |&(next, _)| next);
        let block = &xml[at..end];
        let Some(kind) = attr(block, "typeIdentifier") else {
            continue;
        };
        let size = |key| attr(block, key).and_then(|v| v.parse::<u16>().ok());
        let geometry = match (size("sizeX"), size("sizeY")) {
            (Some(w), Some(h)) => SensorGeometry::new(w, h).ok(),
            _ => None,
        };
        streams.push(StreamDecl { id, kind, geometry });
    }
    streams
}

impl<R: BufRead + Send> EventSource for Aedat4Reader<R> {
    fn info(&self) -> &StreamInfo {
        &self.info
    }

    fn read_chunk(
        &mut self,
        events: &mut EventBuffer,
        _triggers: &mut Vec<Trigger>,
    ) -> Result<bool> {
        loop {
            if self.finished || self.data_table_at.is_some_and(|at| self.offset >= at) {
                self.finished = true;
                return Ok(false);
            }
            let at = self.offset;
            let mut head = [0u8; 8];
            match read_full(&mut self.source, &mut head)? {
                0 => {
                    self.finished = true;
                    return Ok(false);
                }
                8 => {}
                n => {
                    self.finished = true;
                    let detail = format!("file ends {n} bytes into a packet header");
                    return Err(Error::new(
                        ErrorKind::Truncated { detail },
                        Location::Byte(at),
                        self.events_total,
                    ));
                }
            }
            let stream = i32::from_le_bytes([head[0], head[1], head[2], head[3]]);
            let size = i32::from_le_bytes([head[4], head[5], head[6], head[7]]);
            let Some(size) = usize::try_from(size)
                .ok()
                .filter(|&s| s <= MAX_PACKET_BYTES)
            else {
                self.finished = true;
                return Err(corrupt(
                    format!("packet size {size} of stream {stream}"),
                    at + 4,
                    self.events_total,
                ));
            };
            self.packet.resize(size, 0);
            if read_full(&mut self.source, &mut self.packet)? < size {
                self.finished = true;
                let detail = format!("file ends inside a {size}-byte packet of stream {stream}");
                return Err(Error::new(
                    ErrorKind::Truncated { detail },
                    Location::Byte(at),
                    self.events_total,
                ));
            }
            self.offset += 8 + size as u64;
            if !self.event_streams.contains(&stream) {
                continue;
            }
            let before = events.len();
            let result = self.decode_events(events);
            self.events_total += (events.len() - before) as u64;
            return match result {
                Ok(()) => Ok(true),
                Err(detail) => {
                    self.finished = true;
                    Err(corrupt(detail, at, self.events_total))
                }
            };
        }
    }

    fn bytes_read(&self) -> u64 {
        self.offset
    }
}

impl<R> Aedat4Reader<R> {
    fn decode_events(&mut self, events: &mut EventBuffer) -> std::result::Result<(), String> {
        let buf: &[u8] = match self.compression {
            Compression::None => &self.packet,
            Compression::Lz4 => {
                self.plain.clear();
                lz4_flex::frame::FrameDecoder::new(&self.packet[..])
                    .take(MAX_PACKET_BYTES as u64 + 1)
                    .read_to_end(&mut self.plain)
                    .map_err(|e| format!("LZ4 packet does not decompress: {e}"))?;
                &self.plain
            }
            Compression::Zstd => {
                self.plain.clear();
                zstd::stream::read::Decoder::new(&self.packet[..])
                    .and_then(|d| {
                        d.take(MAX_PACKET_BYTES as u64 + 1)
                            .read_to_end(&mut self.plain)
                    })
                    .map_err(|e| format!("zstd packet does not decompress: {e}"))?;
                &self.plain
            }
        };
        // dv-processing writes size-prefixed flatbuffers: a u32 length before the root offset.
        let buf = match u32_at(buf, 0) {
            Some(len) if len as usize == buf.len() - 4 => &buf[4..],
            _ => buf,
        };
        if buf.len() > MAX_PACKET_BYTES {
            return Err(format!(
                "a packet decompresses to more than {MAX_PACKET_BYTES} bytes"
            ));
        }
        let bad = || "EVTS flatbuffer is corrupt".to_owned();
        let root = follow(buf, 0).ok_or_else(bad)?;
        let Some(elements) = field(buf, root, 0) else {
            return Ok(());
        };
        let vector = follow(buf, elements).ok_or_else(bad)?;
        let count = u32_at(buf, vector).ok_or_else(bad)? as usize;
        let start = vector + 4;
        let bytes = buf
            .get(start..start + count * EVENT_BYTES)
            .ok_or_else(bad)?;
        for record in bytes.chunks_exact(EVENT_BYTES) {
            let t = i64::from_le_bytes([
                record[0], record[1], record[2], record[3], record[4], record[5], record[6],
                record[7],
            ]);
            let x = i16::from_le_bytes([record[8], record[9]]);
            let y = i16::from_le_bytes([record[10], record[11]]);
            let (Ok(xu), Ok(yu)) = (u16::try_from(x), u16::try_from(y)) else {
                return Err(format!("event at ({x}, {y}) has a negative coordinate"));
            };
            if let Some(g) = self.geometry
                && !g.contains(xu, yu)
            {
                return Err(format!(
                    "event at ({x}, {y}) lies outside the {g} sensor the stream declares"
                ));
            }
            events.push_raw(xu, yu, t, u8::from(record[12] != 0));
        }
        Ok(())
    }
}

fn read_full(source: &mut impl Read, buf: &mut [u8]) -> Result<usize> {
    let mut filled = 0;
    while filled < buf.len() {
        match source.read(&mut buf[filled..]) {
            Ok(0) => break,
            Ok(n) => filled += n,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
            Err(e) => return Err(e.into()),
        }
    }
    Ok(filled)
}
