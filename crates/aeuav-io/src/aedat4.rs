//! iniVation AEDAT 4.0: polarity events of the event streams (`EVTS`) and IMU samples of the IMU
//! streams (`IMUS`, [`Aedat4ImuReader`]); frames and triggers are skipped.
//!
//! Layout (dv-processing / the AEDAT 4.0 specification): the 14-byte line `#!AER-DAT4.0\r\n`; an
//! `i32` size and an `IOHeader` flatbuffer (compression: 0 none, 1–2 LZ4 frame, 3–4 zstd; the
//! byte position of the data table; an XML info node naming each stream's type and size); then
//! packets, each an `i32` stream id, an `i32` size and that many (compressed) bytes of a
//! (size-prefixed) flatbuffer. An `EVTS` packet's root table holds a vector of 16-byte `Event` structs:
//! `i64` timestamp (µs), `i16` x, `i16` y, `u8` polarity, 3 padding bytes. An `IMUS` packet's root
//! table holds a vector of offsets to `IMU` tables (dv-processing `imu.fbs`; the aedat crate's
//! `imus.fbs`): field 0 `i64` timestamp (µs), 1 temperature (°C), 2–4 accelerometer x, y, z (g),
//! 5–7 gyroscope x, y, z (°/s), 8–10 magnetometer x, y, z (µT), all `f32`, absent fields 0.
//! Packets end where the data table starts (or at end of file).
//!
//! Flatbuffer reading is done here by hand on the few offsets needed: root `u32` offset, the
//! table's `i32` vtable offset, the vtable's first field offset, the vector's `u32` length. Every
//! offset is bounds-checked; a bad one is a corrupt packet, never a panic.

use std::io::{BufRead, Read};

use fsft_core::{EventBuffer, ImuSample, SensorGeometry};

use crate::error::{Error, ErrorKind, Limit, Location, Result};
use crate::format::{AEDAT4_MAGIC, Format};
use crate::imu::{
    ImuChecker, ImuChecks, ImuReadOptions, ImuSource, ImuStreamInfo, STANDARD_GRAVITY_M_PER_SEC2,
};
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

/// The packets of an AEDAT 4.0 file after its header, read in order; packets of streams nobody
/// asked for are read past.
struct Packets<R> {
    source: R,
    compression: Compression,
    data_table_at: Option<u64>,
    offset: u64,
    packet: Vec<u8>,
    plain: Vec<u8>,
    finished: bool,
}

/// A stream the info XML declares.
struct StreamDecl {
    id: i32,
    kind: String,
    geometry: Option<SensorGeometry>,
}

/// A streaming AEDAT 4.0 reader of the polarity events.
pub struct Aedat4Reader<R> {
    packets: Packets<R>,
    event_streams: Vec<i32>,
    events_total: u64,
    geometry: Option<SensorGeometry>,
    info: StreamInfo,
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

/// Reads the magic line and the `IOHeader`: the packets that follow, and the declared streams.
fn open_packets<R: BufRead>(mut source: R) -> Result<(Packets<R>, Vec<StreamDecl>)> {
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
    let size = checked_size(size, "the AEDAT4 IOHeader", 14, 0)?;
    let mut header = Vec::new();
    if read_at_most(&mut source, size, &mut header)? < size {
        let detail = format!("file ends inside the {size}-byte IOHeader");
        return Err(Error::new(
            ErrorKind::Truncated { detail },
            Location::Byte(18),
            0,
        ));
    }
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
    let packets = Packets {
        source,
        compression,
        data_table_at,
        offset: 18 + size as u64,
        packet: Vec::new(),
        plain: Vec::new(),
        finished: false,
    };
    Ok((packets, streams))
}

/// Header facts for a [`StreamInfo`] or [`ImuStreamInfo`]: each stream and the compression.
fn header_facts(streams: &[StreamDecl], compression: Compression) -> Vec<(String, String)> {
    let mut header: Vec<(String, String)> = streams
        .iter()
        .map(|s| (format!("stream {}", s.id), s.kind.clone()))
        .collect();
    header.push(("compression".into(), format!("{compression:?}")));
    header
}

impl<R: BufRead + Send> Aedat4Reader<R> {
    /// Reads the magic line and the `IOHeader`.
    ///
    /// # Errors
    /// A bad magic, a truncated or corrupt header, an unsupported compression.
    pub fn new(source: R, geometry: Option<SensorGeometry>) -> Result<Self> {
        let (packets, streams) = open_packets(source)?;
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
        info.header = header_facts(&streams, packets.compression);
        Ok(Self {
            packets,
            event_streams,
            events_total: 0,
            geometry,
            info,
        })
    }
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

impl<R: BufRead> Packets<R> {
    /// Reads up to the next packet of one of `wanted` streams; returns its stream id and the
    /// file offset of its header, `None` at the data table or the end of the file. Errors count
    /// `items_before` as the number of items decoded before them.
    fn next(&mut self, wanted: &[i32], items_before: u64) -> Result<Option<(i32, u64)>> {
        loop {
            if self.finished || self.data_table_at.is_some_and(|at| self.offset >= at) {
                self.finished = true;
                return Ok(None);
            }
            let at = self.offset;
            let mut head = [0u8; 8];
            match read_full(&mut self.source, &mut head)? {
                0 => {
                    self.finished = true;
                    return Ok(None);
                }
                8 => {}
                n => {
                    self.finished = true;
                    let detail = format!("file ends {n} bytes into a packet header");
                    return Err(Error::new(
                        ErrorKind::Truncated { detail },
                        Location::Byte(at),
                        items_before,
                    ));
                }
            }
            let stream = i32::from_le_bytes([head[0], head[1], head[2], head[3]]);
            let size = i32::from_le_bytes([head[4], head[5], head[6], head[7]]);
            let what = format!("the AEDAT4 packet of stream {stream}");
            let size = checked_size(size, &what, at + 4, items_before).inspect_err(|_| {
                self.finished = true;
            })?;
            if read_at_most(&mut self.source, size, &mut self.packet)? < size {
                self.finished = true;
                let detail = format!("file ends inside a {size}-byte packet of stream {stream}");
                return Err(Error::new(
                    ErrorKind::Truncated { detail },
                    Location::Byte(at),
                    items_before,
                ));
            }
            self.offset += 8 + size as u64;
            if wanted.contains(&stream) {
                return Ok(Some((stream, at)));
            }
        }
    }
}

impl<R> Packets<R> {
    /// The flatbuffer of the packet [`Packets::next`] returned: decompressed, its size prefix
    /// removed.
    fn flatbuffer(&mut self) -> std::result::Result<&[u8], String> {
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
        Ok(buf)
    }
}

/// The element vector (field 0 of the root table) of a packet: its position after the length
/// and its length; `None` for a packet without one.
fn elements(buf: &[u8], what: &str) -> std::result::Result<Option<(usize, usize)>, String> {
    let bad = || format!("{what} flatbuffer is corrupt");
    let root = follow(buf, 0).ok_or_else(bad)?;
    let Some(elements) = field(buf, root, 0) else {
        return Ok(None);
    };
    let vector = follow(buf, elements).ok_or_else(bad)?;
    let count = u32_at(buf, vector).ok_or_else(bad)? as usize;
    Ok(Some((vector + 4, count)))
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
        let Some((_, at)) = self.packets.next(&self.event_streams, self.events_total)? else {
            return Ok(false);
        };
        let before = events.len();
        let result = self.decode_events(events);
        self.events_total += (events.len() - before) as u64;
        match result {
            Ok(()) => Ok(true),
            Err(detail) => {
                self.packets.finished = true;
                Err(corrupt(detail, at, self.events_total))
            }
        }
    }

    fn bytes_read(&self) -> u64 {
        self.packets.offset
    }
}

impl<R> Aedat4Reader<R> {
    fn decode_events(&mut self, events: &mut EventBuffer) -> std::result::Result<(), String> {
        let geometry = self.geometry;
        let buf = self.packets.flatbuffer()?;
        let Some((start, count)) = elements(buf, "EVTS")? else {
            return Ok(());
        };
        let bytes = start
            .checked_add(count.saturating_mul(EVENT_BYTES))
            .and_then(|end| buf.get(start..end))
            .ok_or_else(|| "EVTS flatbuffer is corrupt".to_owned())?;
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
            if let Some(g) = geometry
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

/// One sample of an AEDAT4 `IMU` table, as stored (dv-processing units).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Aedat4Imu {
    /// Time, µs.
    pub timestamp_micros: i64,
    /// Temperature, °C.
    pub temperature_celsius: f32,
    /// Accelerometer x, y, z, g.
    pub accelerometer_g: [f32; 3],
    /// Gyroscope x, y, z, °/s.
    pub gyroscope_deg_per_sec: [f32; 3],
    /// Magnetometer x, y, z, µT (0 on DAVIS and DVXplorer cameras, which have none).
    pub magnetometer_micro_tesla: [f32; 3],
}

impl Aedat4Imu {
    /// The sample in SI units (rad/s, m/s² with [`STANDARD_GRAVITY_M_PER_SEC2`]), in the IMU's
    /// axes as the camera reports them.
    #[must_use]
    pub fn to_sample(&self) -> ImuSample {
        ImuSample {
            timestamp_micros: self.timestamp_micros,
            gyro_rad_per_sec: self
                .gyroscope_deg_per_sec
                .map(|v| f64::from(v).to_radians() as f32),
            accel_m_per_sec2: self
                .accelerometer_g
                .map(|v| (f64::from(v) * STANDARD_GRAVITY_M_PER_SEC2) as f32),
        }
    }
}

/// A streaming reader of the `IMUS` streams of an AEDAT 4.0 file (every IMU stream the header
/// declares, in file order; cameras have one).
pub struct Aedat4ImuReader<R> {
    packets: Packets<R>,
    imu_streams: Vec<i32>,
    records: Vec<Aedat4Imu>,
    read: u64,
    checker: ImuChecker,
    info: ImuStreamInfo,
}

impl<R: BufRead + Send> Aedat4ImuReader<R> {
    /// Reads the header; `Ok(None)` when the file declares no `IMUS` stream.
    ///
    /// # Errors
    /// As [`Aedat4Reader::new`].
    pub fn new(source: R, options: &ImuReadOptions) -> Result<Option<Self>> {
        let (packets, streams) = open_packets(source)?;
        let imu_streams: Vec<i32> = streams
            .iter()
            .filter(|s| s.kind == "IMUS")
            .map(|s| s.id)
            .collect();
        if imu_streams.is_empty() {
            return Ok(None);
        }
        let info = ImuStreamInfo {
            format: Some(Format::Aedat4),
            stream: Some(
                imu_streams
                    .iter()
                    .map(|id| format!("stream {id} (IMUS)"))
                    .collect::<Vec<_>>()
                    .join(", "),
            ),
            header: header_facts(&streams, packets.compression),
            ..ImuStreamInfo::default()
        };
        Ok(Some(Self {
            packets,
            imu_streams,
            records: Vec::new(),
            read: 0,
            checker: ImuChecker::new(options),
            info,
        }))
    }

    /// Appends the next packet's samples as stored, unchecked (use either this or
    /// [`ImuSource::read_chunk`] on one reader, not both). Returns the file offset of the
    /// packet, `None` at the end.
    ///
    /// # Errors
    /// A truncated or corrupt packet, at its byte offset.
    pub fn read_records(&mut self, out: &mut Vec<Aedat4Imu>) -> Result<Option<u64>> {
        let Some((_, at)) = self.packets.next(&self.imu_streams, self.read)? else {
            return Ok(None);
        };
        let before = out.len();
        let result = self
            .packets
            .flatbuffer()
            .and_then(|buf| decode_imus(buf, out));
        self.read += (out.len() - before) as u64;
        match result {
            Ok(()) => Ok(Some(at)),
            Err(detail) => {
                self.packets.finished = true;
                Err(corrupt(detail, at, self.read))
            }
        }
    }
}

/// Appends the `IMU` tables of an `IMUS` flatbuffer.
fn decode_imus(buf: &[u8], out: &mut Vec<Aedat4Imu>) -> std::result::Result<(), String> {
    let Some((start, count)) = elements(buf, "IMUS")? else {
        return Ok(());
    };
    let bad = |i: usize| format!("IMUS flatbuffer is corrupt at sample {i} of {count}");
    // Each element is a 4-byte offset: the count cannot claim more than the buffer holds.
    if count > buf.len().saturating_sub(start) / 4 {
        return Err(bad(0));
    }
    out.reserve(count);
    for i in 0..count {
        let table = follow(buf, start + 4 * i).ok_or_else(|| bad(i))?;
        let f32_field = |index: usize| -> std::result::Result<f32, String> {
            match field(buf, table, index) {
                None => Ok(0.0),
                Some(at) => u32_at(buf, at).map(f32::from_bits).ok_or_else(|| bad(i)),
            }
        };
        let timestamp_micros = match field(buf, table, 0) {
            None => 0,
            Some(at) => buf
                .get(at..at + 8)
                .map(|b| i64::from_le_bytes([b[0], b[1], b[2], b[3], b[4], b[5], b[6], b[7]]))
                .ok_or_else(|| bad(i))?,
        };
        let triple = |first: usize| -> std::result::Result<[f32; 3], String> {
            Ok([
                f32_field(first)?,
                f32_field(first + 1)?,
                f32_field(first + 2)?,
            ])
        };
        out.push(Aedat4Imu {
            timestamp_micros,
            temperature_celsius: f32_field(1)?,
            accelerometer_g: triple(2)?,
            gyroscope_deg_per_sec: triple(5)?,
            magnetometer_micro_tesla: triple(8)?,
        });
    }
    Ok(())
}

impl<R: BufRead + Send> ImuSource for Aedat4ImuReader<R> {
    fn info(&self) -> &ImuStreamInfo {
        &self.info
    }

    fn read_chunk(&mut self, samples: &mut Vec<ImuSample>) -> Result<bool> {
        let mut records = std::mem::take(&mut self.records);
        records.clear();
        let packet = self.read_records(&mut records);
        let result = match packet {
            Ok(Some(at)) => records
                .iter()
                .try_for_each(|r| {
                    self.checker
                        .push(r.to_sample(), || Location::Byte(at), samples)
                })
                .map(|()| true),
            Ok(None) => {
                self.checker.finish();
                Ok(false)
            }
            Err(e) => Err(e),
        };
        self.records = records;
        if result.is_err() {
            self.packets.finished = true;
        }
        result
    }

    fn checks(&self) -> &ImuChecks {
        self.checker.checks()
    }
}

/// A size field at file byte `at`: not negative, and within [`MAX_PACKET_BYTES`].
fn checked_size(size: i32, what: &str, at: u64, items_before: u64) -> Result<usize> {
    let Ok(bytes) = usize::try_from(size) else {
        return Err(corrupt(
            format!("{what} has a negative size {size}"),
            at,
            items_before,
        ));
    };
    if bytes > MAX_PACKET_BYTES {
        let kind = ErrorKind::OverLimit(Box::new(Limit {
            what: what.to_owned(),
            claimed: bytes as u64,
            limit: MAX_PACKET_BYTES as u64,
            unit: "bytes",
            limit_name: "aeuav_io::aedat4::MAX_PACKET_BYTES",
        }));
        return Err(Error::new(kind, Location::Byte(at), items_before));
    }
    Ok(bytes)
}

/// Replaces `buf` with up to `size` bytes of `source`; returns how many there were. The buffer
/// grows with the bytes that arrive, not with `size`: a packet claiming more than the file holds
/// costs what the file holds.
fn read_at_most(source: &mut impl Read, size: usize, buf: &mut Vec<u8>) -> Result<usize> {
    buf.clear();
    Read::by_ref(source).take(size as u64).read_to_end(buf)?;
    Ok(buf.len())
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
