//! The Prophesee/Metavision layout written as OpenEB 5.x writes it, in the HDF5 1.10 defaults
//! its files use: superblock 0, version-1 object headers, symbol-table groups (v1 B-tree and
//! local heap), chunked datasets indexed by version-1 B-trees (layout message 3), filter
//! pipeline message 1, variable-length string attributes in a global heap.
//!
//! ```text
//! /                 attributes version, geometry, format, integrator_name (vlen strings)
//! /CD/events        x u16, y u16, p i16, t i64; chunks of 16,384; ECF (0x8ECF) or deflate 4
//! /CD/indexes       id u64, ts i64; one entry per 2 ms bin (see below); attribute offset
//! /EXT_TRIGGER/events   p i16 @0, t i64 @8, id i16 @16 (24 bytes)
//! /EXT_TRIGGER/indexes  as /CD/indexes
//! /CD/labels        u8 per event, 1 on the target; deflate 4 (only with [`Hdf5Writer::with_labels`];
//!                   this workspace's addition, which OpenEB tools ignore)
//! ```
//!
//! Chunks are written as they fill (ECF chunks raw, as OpenEB's `H5Dwrite_chunk` does; the last
//! holds only the remaining events); every piece of metadata is written once, at
//! [`Hdf5Writer::finish`], after the chunks, and the superblock is rewritten last. Memory is
//! one chunk per dataset plus the chunk address lists.
//!
//! Index rule (OpenEB's): with `t_first` the first event's time and bins of 2,000 µs of
//! `t − t_first`, entry 0 is `(0, −1)` and entry `k ≥ 1` is the first event (id, `t − t_first`)
//! of the latest non-empty bin before `k`; the table ends at the last event's bin + 1, and the
//! `offset` attribute is `−t_first`.

use std::io::{Seek, SeekFrom, Write};

use fsft_core::{EventPacket, SensorGeometry};

use crate::ecf::{self, EcfEncoder};
use crate::error::{Error, ErrorKind, Location, Result};
use crate::source::Trigger;

const UNDEFINED: u64 = u64::MAX;
/// Events (and index entries) per chunk, as OpenEB writes.
pub const CHUNK_EVENTS: usize = 16_384;
/// OpenEB's seek-table period, µs.
pub const INDEX_PERIOD_MICROS: i64 = 2_000;
/// The deflate level OpenEB's gzip option uses.
pub const DEFLATE_LEVEL: u32 = 4;
const GROUP_LEAF_K: usize = 4;
const GROUP_INTERNAL_K: usize = 16;
const CHUNK_K: usize = 32;
/// HDF5's "no free block" in a local heap.
const HEAP_FREE_NULL: u64 = 1;

/// How `/CD/events` chunks are compressed.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Compression {
    /// Prophesee's ECF (what Metavision writes; needs the ECF plugin in other HDF5 tools).
    #[default]
    Ecf,
    /// Standard deflate, level 4 (any HDF5 tool reads it).
    Gzip,
    /// No filter.
    None,
}

impl std::str::FromStr for Compression {
    type Err = String;

    fn from_str(s: &str) -> std::result::Result<Self, String> {
        match s {
            "ecf" => Ok(Self::Ecf),
            "gzip" | "deflate" => Ok(Self::Gzip),
            "none" => Ok(Self::None),
            other => Err(format!(
                "HDF5 compression {other:?} is not ecf, gzip or none"
            )),
        }
    }
}

/// A chunk written: where, how long, and its first element.
#[derive(Clone, Copy, Debug)]
struct ChunkRecord {
    address: u64,
    size: u32,
}

/// One chunked dataset being written.
struct ChunkedDataset {
    record_bytes: usize,
    compression: Compression,
    /// Elements written so far.
    len: u64,
    chunks: Vec<ChunkRecord>,
    /// Records of the open chunk.
    pending: Vec<u8>,
}

impl ChunkedDataset {
    fn new(record_bytes: usize, compression: Compression) -> Self {
        Self {
            record_bytes,
            compression,
            len: 0,
            chunks: Vec::new(),
            pending: Vec::with_capacity(CHUNK_EVENTS * record_bytes),
        }
    }

    fn pending_records(&self) -> usize {
        self.pending.len() / self.record_bytes
    }
}

/// Index entries of one dataset, built as events arrive.
#[derive(Default)]
struct IndexBuilder {
    t_first: Option<i64>,
    /// Bin of the last entry emitted (entries 1..=bin+1 exist up to it).
    last_bin: i64,
    /// The latest non-empty bin's first event.
    latest: (u64, i64),
}

impl IndexBuilder {
    /// Feeds event `id` at time `t`, appending index records to `out` (via `emit`).
    fn push(&mut self, id: u64, t: i64, mut emit: impl FnMut(u64, i64)) {
        let Some(t_first) = self.t_first else {
            self.t_first = Some(t);
            emit(0, -1);
            self.latest = (id, 0);
            self.last_bin = 0;
            return;
        };
        let rel = t - t_first;
        let bin = rel.div_euclid(INDEX_PERIOD_MICROS).max(self.last_bin);
        if bin > self.last_bin {
            // Entries k = last_bin + 1 ..= bin point at the latest non-empty bin before k.
            for _ in self.last_bin..bin {
                emit(self.latest.0, self.latest.1);
            }
            self.latest = (id, rel);
            self.last_bin = bin;
        }
    }

    /// The final entry (the last bin's first event).
    fn finish(&self, mut emit: impl FnMut(u64, i64)) {
        if self.t_first.is_some() {
            emit(self.latest.0, self.latest.1);
        }
    }
}

/// Writes events in OpenEB's HDF5 layout.
pub struct Hdf5Writer<W: Write + Seek> {
    sink: W,
    geometry: SensorGeometry,
    /// Next free file offset.
    eof: u64,
    events: ChunkedDataset,
    indexes: ChunkedDataset,
    trigger_events: ChunkedDataset,
    trigger_indexes: ChunkedDataset,
    index: IndexBuilder,
    trigger_index: IndexBuilder,
    encoder: EcfEncoder,
    packed: Vec<u8>,
    last_time: i64,
    /// Attributes of the root group, beyond `version` and `geometry`.
    attributes: Vec<(String, String)>,
    /// `/CD/labels`, when asked for.
    labels: Option<ChunkedDataset>,
}

const SUPERBLOCK_BYTES: u64 = 96;

fn io(e: std::io::Error, events: u64) -> Error {
    Error::new(ErrorKind::Io(e), Location::Unknown, events)
}

impl<W: Write + Seek> Hdf5Writer<W> {
    /// A writer of a `geometry` sensor's events with `/CD/events` compressed as told.
    /// `attributes` are added to the root group (as OpenEB adds the RAW header).
    ///
    /// # Errors
    /// I/O faults.
    pub fn new(
        mut sink: W,
        geometry: SensorGeometry,
        compression: Compression,
        attributes: &[(String, String)],
    ) -> Result<Self> {
        // The superblock is rewritten at the end, once the root's address is known.
        sink.write_all(&[0; SUPERBLOCK_BYTES as usize])
            .map_err(|e| io(e, 0))?;
        Ok(Self {
            sink,
            geometry,
            eof: SUPERBLOCK_BYTES,
            events: ChunkedDataset::new(ecf::RECORD_BYTES, compression),
            indexes: ChunkedDataset::new(16, Compression::None),
            trigger_events: ChunkedDataset::new(24, Compression::None),
            trigger_indexes: ChunkedDataset::new(16, Compression::None),
            index: IndexBuilder::default(),
            trigger_index: IndexBuilder::default(),
            encoder: EcfEncoder::new(),
            packed: Vec::new(),
            last_time: i64::MIN,
            attributes: attributes.to_vec(),
            labels: None,
        })
    }

    /// Also writes `/CD/labels`: one `u8` per event ([`Self::write_labels`]), 1 on the target.
    #[must_use]
    pub fn with_labels(mut self) -> Self {
        self.labels = Some(ChunkedDataset::new(1, Compression::Gzip));
        self
    }

    /// Appends per-event labels (in event order; by [`Self::finish`] there must be one per
    /// event).
    ///
    /// # Errors
    /// A writer made without [`Self::with_labels`], I/O faults.
    pub fn write_labels(&mut self, labels: &[u8]) -> Result<()> {
        if self.labels.is_none() {
            let detail = "labels given to a writer made without labels".into();
            return Err(Error::new(
                ErrorKind::Unencodable { detail },
                Location::Unknown,
                self.events.len,
            ));
        }
        let mut rest = labels;
        while let Some(ds) = &mut self.labels
            && !rest.is_empty()
        {
            let room = CHUNK_EVENTS - ds.pending.len();
            let (now, later) = rest.split_at(room.min(rest.len()));
            ds.pending.extend_from_slice(now);
            ds.len += now.len() as u64;
            rest = later;
            if ds.pending.len() == CHUNK_EVENTS {
                self.flush_labels()?;
            }
        }
        Ok(())
    }

    /// `version`, `geometry`, `format` and the caller's attributes, sorted by name.
    fn root_attributes(&self) -> Vec<(String, String)> {
        let g = self.geometry;
        let mut root_attributes = vec![
            ("version".to_owned(), "1.0".to_owned()),
            ("geometry".to_owned(), format!("{}x{}", g.width, g.height)),
            (
                "format".to_owned(),
                format!("EVT3;height={};width={}", g.height, g.width),
            ),
        ];
        for (k, v) in &self.attributes {
            if !root_attributes.iter().any(|(n, _)| n == k) {
                root_attributes.push((k.clone(), v.clone()));
            }
        }
        root_attributes.sort();
        root_attributes
    }

    /// Checks there is one label per event and writes the last label chunk.
    fn finish_labels(&mut self) -> Result<()> {
        let written = self.events.len;
        if let Some(ds) = &self.labels
            && ds.len != written
        {
            let detail = format!("{} labels for {written} events", ds.len);
            return Err(Error::new(
                ErrorKind::Unencodable { detail },
                Location::Unknown,
                written,
            ));
        }
        self.flush_labels()
    }

    fn flush_labels(&mut self) -> Result<()> {
        let written = self.events.len;
        let Some(ds) = &mut self.labels else {
            return Ok(());
        };
        if ds.pending.is_empty() {
            return Ok(());
        }
        self.packed = deflate_full_chunk(&mut ds.pending, 1, std::mem::take(&mut self.packed))
            .map_err(|e| io(e, written))?;
        ds.pending.clear();
        let record = self.append_bytes_packed(written)?;
        if let Some(ds) = &mut self.labels {
            ds.chunks.push(record);
        }
        Ok(())
    }

    /// Appends events (in time order) and trigger edges.
    ///
    /// # Errors
    /// Events outside the geometry, times going back, values ECF cannot store, I/O faults.
    pub fn write(&mut self, events: &EventPacket<'_>, triggers: &[Trigger]) -> Result<()> {
        for e in events.iter() {
            let written = self.events.len;
            let fail = |detail: String| {
                Error::new(
                    ErrorKind::Unencodable { detail },
                    Location::Unknown,
                    written,
                )
            };
            if !self.geometry.contains(e.x, e.y) {
                let kind = ErrorKind::OutsideGeometry {
                    x: u32::from(e.x),
                    y: u32::from(e.y),
                    geometry: self.geometry,
                };
                return Err(Error::new(kind, Location::Unknown, written));
            }
            if e.timestamp_micros < self.last_time {
                return Err(fail(format!(
                    "event time {} before the previous {} (HDF5 indexes and ECF need time order)",
                    e.timestamp_micros, self.last_time
                )));
            }
            self.last_time = e.timestamp_micros;
            let mut record = [0u8; 16];
            record[0..2].copy_from_slice(&e.x.to_le_bytes());
            record[2..4].copy_from_slice(&e.y.to_le_bytes());
            record[4..6].copy_from_slice(&i16::from(e.polarity.as_byte()).to_le_bytes());
            record[8..16].copy_from_slice(&e.timestamp_micros.to_le_bytes());
            self.events.pending.extend_from_slice(&record);
            let indexes = &mut self.indexes;
            self.index.push(written, e.timestamp_micros, |id, ts| {
                push_index(indexes, id, ts);
            });
            self.events.len += 1;
            if self.events.pending_records() == CHUNK_EVENTS {
                self.flush_events()?;
            }
            self.flush_full(Which::Indexes)?;
        }
        for t in triggers {
            let id = self.trigger_events.len;
            let mut record = [0u8; 24];
            record[0..2].copy_from_slice(&i16::from(t.value).to_le_bytes());
            record[8..16].copy_from_slice(&t.timestamp_micros.to_le_bytes());
            record[16..18].copy_from_slice(&i16::from(t.channel).to_le_bytes());
            self.trigger_events.pending.extend_from_slice(&record);
            self.trigger_events.len += 1;
            let indexes = &mut self.trigger_indexes;
            self.trigger_index.push(id, t.timestamp_micros, |id, ts| {
                push_index(indexes, id, ts);
            });
            self.flush_full(Which::TriggerEvents)?;
            self.flush_full(Which::TriggerIndexes)?;
        }
        Ok(())
    }

    fn flush_events(&mut self) -> Result<()> {
        let n = self.events.pending_records();
        if n == 0 {
            return Ok(());
        }
        let written = self.events.len;
        self.packed.clear();
        match self.events.compression {
            Compression::Ecf => {
                let (mut x, mut y, mut p, mut t) = (
                    Vec::with_capacity(n),
                    Vec::with_capacity(n),
                    Vec::with_capacity(n),
                    Vec::with_capacity(n),
                );
                for r in self.events.pending.chunks_exact(16) {
                    x.push(u16::from_le_bytes([r[0], r[1]]));
                    y.push(u16::from_le_bytes([r[2], r[3]]));
                    p.push(r[4]);
                    t.push(i64::from_le_bytes([
                        r[8], r[9], r[10], r[11], r[12], r[13], r[14], r[15],
                    ]));
                }
                self.encoder
                    .encode(&x, &y, &p, &t, &mut self.packed)
                    .map_err(|detail| {
                        Error::new(
                            ErrorKind::Unencodable { detail },
                            Location::Unknown,
                            written,
                        )
                    })?;
            }
            Compression::Gzip => {
                self.packed = deflate_full_chunk(
                    &mut self.events.pending,
                    16,
                    std::mem::take(&mut self.packed),
                )
                .map_err(|e| io(e, written))?;
            }
            Compression::None => {
                self.events.pending.resize(CHUNK_EVENTS * 16, 0);
                self.packed.extend_from_slice(&self.events.pending);
            }
        }
        let record = self.append_bytes_packed(written)?;
        self.events.chunks.push(record);
        self.events.pending.clear();
        Ok(())
    }

    fn append_bytes_packed(&mut self, written: u64) -> Result<ChunkRecord> {
        let address = self.eof;
        self.sink
            .write_all(&self.packed)
            .map_err(|e| io(e, written))?;
        self.eof += self.packed.len() as u64;
        Ok(ChunkRecord {
            address,
            size: self.packed.len() as u32,
        })
    }

    fn dataset(&mut self, which: Which) -> &mut ChunkedDataset {
        match which {
            Which::Indexes => &mut self.indexes,
            Which::TriggerEvents => &mut self.trigger_events,
            Which::TriggerIndexes => &mut self.trigger_indexes,
        }
    }

    /// Writes the open chunk of an uncompressed dataset when it is full (or, `at_end`, when it
    /// holds anything), at full chunk size.
    fn flush_plain(&mut self, which: Which, at_end: bool) -> Result<()> {
        let written = self.events.len;
        let ds = self.dataset(which);
        let n = ds.pending_records();
        if n == 0 || (n < CHUNK_EVENTS && !at_end) {
            return Ok(());
        }
        let full = CHUNK_EVENTS * ds.record_bytes;
        ds.pending.resize(full, 0);
        let bytes = std::mem::take(&mut ds.pending);
        let address = self.eof;
        self.sink.write_all(&bytes).map_err(|e| io(e, written))?;
        self.eof += bytes.len() as u64;
        let ds = self.dataset(which);
        ds.chunks.push(ChunkRecord {
            address,
            size: full as u32,
        });
        ds.pending = bytes;
        ds.pending.clear();
        Ok(())
    }

    fn flush_full(&mut self, which: Which) -> Result<()> {
        self.flush_plain(which, false)
    }

    /// Writes the last chunks, the metadata and the superblock.
    ///
    /// # Errors
    /// I/O faults.
    pub fn finish(mut self) -> Result<W> {
        let written = self.events.len;
        let indexes = &mut self.indexes;
        self.index.finish(|id, ts| push_index(indexes, id, ts));
        let indexes = &mut self.trigger_indexes;
        self.trigger_index
            .finish(|id, ts| push_index(indexes, id, ts));
        self.flush_events()?;
        self.finish_labels()?;
        for which in [Which::Indexes, Which::TriggerEvents, Which::TriggerIndexes] {
            self.flush_plain(which, true)?;
        }
        let mut meta = Metadata {
            bytes: Vec::new(),
            base: self.eof,
        };
        let offset = self.index.t_first.map(|t| (-t).to_string());
        let trigger_offset = self.trigger_index.t_first.map(|t| (-t).to_string());
        let root_attributes = self.root_attributes();
        // One global heap collection holds every string attribute.
        let mut strings: Vec<&str> = root_attributes.iter().map(|(_, v)| v.as_str()).collect();
        strings.extend(offset.as_deref());
        strings.extend(trigger_offset.as_deref());
        let heap = meta.global_heap(&strings);
        let mut next_string = 1u32;
        let mut string_attr = |name: &str, value: &str| {
            let attr = attribute_vlen_string(name, value, heap, next_string);
            next_string += 1;
            attr
        };
        let root_attrs: Vec<Vec<u8>> = root_attributes
            .iter()
            .map(|(k, v)| string_attr(k, v))
            .collect();
        let events = meta.dataset(&self.events, &event_type(), self.events.compression, &[]);
        let cd_index_attrs: Vec<Vec<u8>> =
            offset.iter().map(|o| string_attr("offset", o)).collect();
        let cd_indexes = meta.dataset(
            &self.indexes,
            &index_type(),
            Compression::None,
            &cd_index_attrs,
        );
        let trigger_events = meta.dataset(
            &self.trigger_events,
            &trigger_type(),
            Compression::None,
            &[],
        );
        let trigger_index_attrs: Vec<Vec<u8>> = trigger_offset
            .iter()
            .map(|o| string_attr("offset", o))
            .collect();
        let trigger_indexes = meta.dataset(
            &self.trigger_indexes,
            &index_type(),
            Compression::None,
            &trigger_index_attrs,
        );
        let mut cd_children = vec![
            ("events", Child::Dataset(events)),
            ("indexes", Child::Dataset(cd_indexes)),
        ];
        if let Some(ds) = &self.labels {
            let labels = meta.dataset(ds, &integer(1, false), Compression::Gzip, &[]);
            cd_children.push(("labels", Child::Dataset(labels)));
        }
        let cd = meta.group(&cd_children, &[]);
        let ext = meta.group(
            &[
                ("events", Child::Dataset(trigger_events)),
                ("indexes", Child::Dataset(trigger_indexes)),
            ],
            &[],
        );
        let root = meta.group(
            &[("CD", Child::Group(cd)), ("EXT_TRIGGER", Child::Group(ext))],
            &root_attrs,
        );
        self.sink
            .write_all(&meta.bytes)
            .map_err(|e| io(e, written))?;
        let end = meta.base + meta.bytes.len() as u64;
        self.sink
            .seek(SeekFrom::Start(0))
            .and_then(|_| self.sink.write_all(&superblock(end, root)))
            .and_then(|()| self.sink.seek(SeekFrom::Start(end)).map(drop))
            .and_then(|()| self.sink.flush())
            .map_err(|e| io(e, written))?;
        Ok(self.sink)
    }
}

/// Deflates one chunk of `record_bytes`-byte records into `out` (cleared first): through the
/// normal pipeline the last chunk is whole, its tail zero.
fn deflate_full_chunk(
    pending: &mut Vec<u8>,
    record_bytes: usize,
    mut out: Vec<u8>,
) -> std::io::Result<Vec<u8>> {
    pending.resize(CHUNK_EVENTS * record_bytes, 0);
    out.clear();
    let mut z = flate2::write::ZlibEncoder::new(out, flate2::Compression::new(DEFLATE_LEVEL));
    z.write_all(pending)?;
    z.finish()
}

#[derive(Clone, Copy)]
enum Which {
    Indexes,
    TriggerEvents,
    TriggerIndexes,
}

fn push_index(indexes: &mut ChunkedDataset, id: u64, ts: i64) {
    indexes.pending.extend_from_slice(&id.to_le_bytes());
    indexes.pending.extend_from_slice(&ts.to_le_bytes());
    indexes.len += 1;
}

/// A group's object header and symbol table.
#[derive(Clone, Copy)]
struct GroupAddresses {
    header: u64,
    btree: u64,
    heap: u64,
}

enum Child {
    Group(GroupAddresses),
    Dataset(u64),
}

/// Metadata laid out after the chunks: `base` is the file offset of `bytes[0]`.
struct Metadata {
    bytes: Vec<u8>,
    base: u64,
}

fn pad8(v: &mut Vec<u8>) {
    while !v.len().is_multiple_of(8) {
        v.push(0);
    }
}

impl Metadata {
    fn here(&self) -> u64 {
        self.base + self.bytes.len() as u64
    }

    fn put(&mut self, block: &[u8]) -> u64 {
        let at = self.here();
        self.bytes.extend_from_slice(block);
        pad8(&mut self.bytes);
        at
    }

    /// A global heap collection of `strings` (object i + 1 is string i); returns its address.
    fn global_heap(&mut self, strings: &[&str]) -> u64 {
        let mut body = Vec::new();
        for (i, s) in strings.iter().enumerate() {
            body.extend_from_slice(&((i + 1) as u16).to_le_bytes());
            body.extend_from_slice(&1u16.to_le_bytes());
            body.extend_from_slice(&[0; 4]);
            body.extend_from_slice(&(s.len() as u64).to_le_bytes());
            body.extend_from_slice(s.as_bytes());
            pad8(&mut body);
        }
        let used = 16 + body.len();
        let size = used.max(4096).next_multiple_of(8);
        let mut block = Vec::with_capacity(size);
        block.extend_from_slice(b"GCOL");
        block.extend_from_slice(&[1, 0, 0, 0]);
        block.extend_from_slice(&(size as u64).to_le_bytes());
        block.extend_from_slice(&body);
        let free = size - used;
        if free >= 16 {
            // Object 0: the free space.
            block.extend_from_slice(&[0; 8]);
            block.extend_from_slice(&(free as u64).to_le_bytes());
        }
        block.resize(size, 0);
        self.put(&block)
    }

    /// A dataset's chunk B-tree and object header; returns the header's address.
    fn dataset(
        &mut self,
        ds: &ChunkedDataset,
        datatype: &[u8],
        compression: Compression,
        attributes: &[Vec<u8>],
    ) -> u64 {
        let btree = if ds.chunks.is_empty() {
            UNDEFINED
        } else {
            self.chunk_btree(&ds.chunks, ds.record_bytes)
        };
        let mut messages: Vec<(u16, Vec<u8>)> = vec![
            (0x0001, dataspace_1d(ds.len)),
            (0x0003, datatype.to_vec()),
            (0x0005, vec![2, 3, 2, 0]),
            (0x0008, layout_chunked(btree, ds.record_bytes)),
        ];
        match compression {
            Compression::Ecf => messages.push((
                0x000B,
                filter_pipeline(ecf::FILTER_ID, Some(ecf::FILTER_NAME), &[]),
            )),
            Compression::Gzip => messages.push((
                0x000B,
                filter_pipeline(1, Some("deflate"), &[DEFLATE_LEVEL]),
            )),
            Compression::None => {}
        }
        for a in attributes {
            messages.push((0x000C, a.clone()));
        }
        let header = object_header(&messages);
        self.put(&header)
    }

    /// A version-1 B-tree over `chunks` (chunk k at element k·16384), as many levels as needed.
    fn chunk_btree(&mut self, chunks: &[ChunkRecord], record_bytes: usize) -> u64 {
        // Leaves: (address, first key chunk index, key of the child after).
        let mut level: Vec<(u64, u64)> = Vec::new(); // (node address, first chunk index)
        let mut level_no = 0u8;
        let total = chunks.len() as u64;
        let key = |node: &mut Vec<u8>, size: u32, chunk: u64| {
            node.extend_from_slice(&size.to_le_bytes());
            node.extend_from_slice(&0u32.to_le_bytes());
            node.extend_from_slice(&(chunk * CHUNK_EVENTS as u64).to_le_bytes());
            node.extend_from_slice(&0u64.to_le_bytes());
        };
        let node_bytes = 24 + (2 * CHUNK_K + 1) * 24 + 2 * CHUNK_K * 8;
        // Children of the current level: (address, first chunk, size of that first chunk, last chunk).
        let mut children: Vec<(u64, u64, u32)> = chunks
            .iter()
            .enumerate()
            .map(|(k, c)| (c.address, k as u64, c.size))
            .collect();
        let _ = record_bytes;
        loop {
            level.clear();
            let groups: Vec<Vec<(u64, u64, u32)>> =
                children.chunks(2 * CHUNK_K).map(<[_]>::to_vec).collect();
            let mut next = Vec::new();
            for (g, group) in groups.iter().enumerate() {
                let end_chunk = groups.get(g + 1).map_or(total, |n| n[0].1);
                let mut node = Vec::with_capacity(node_bytes);
                node.extend_from_slice(b"TREE");
                node.push(1);
                node.push(level_no);
                node.extend_from_slice(&(group.len() as u16).to_le_bytes());
                node.extend_from_slice(&UNDEFINED.to_le_bytes());
                node.extend_from_slice(&UNDEFINED.to_le_bytes());
                for &(address, chunk, size) in group {
                    key(&mut node, if level_no == 0 { size } else { 0 }, chunk);
                    node.extend_from_slice(&address.to_le_bytes());
                }
                key(&mut node, 0, end_chunk);
                node.resize(node_bytes, 0);
                let at = self.put(&node);
                next.push((at, group[0].1, group[0].2));
                level.push((at, group[0].1));
            }
            if next.len() == 1 {
                return next[0].0;
            }
            children = next;
            level_no += 1;
        }
    }

    /// A symbol-table group: local heap, symbol node, B-tree, object header.
    fn group(&mut self, children: &[(&str, Child)], attributes: &[Vec<u8>]) -> GroupAddresses {
        debug_assert!(children.len() <= 2 * GROUP_LEAF_K);
        let mut names = vec![0u8; 8]; // offset 0: the empty name
        let mut entries = Vec::new();
        let mut sorted: Vec<&(&str, Child)> = children.iter().collect();
        sorted.sort_by_key(|(n, _)| *n);
        let mut last_offset = 0u64;
        for (name, child) in &sorted {
            let offset = names.len() as u64;
            names.extend_from_slice(name.as_bytes());
            names.push(0);
            pad8(&mut names);
            last_offset = offset;
            entries.push((offset, child));
        }
        let data_size = names.len() as u64;
        let heap_data = self.put(&names);
        let mut heap = Vec::new();
        heap.extend_from_slice(b"HEAP");
        heap.extend_from_slice(&[0, 0, 0, 0]);
        heap.extend_from_slice(&data_size.to_le_bytes());
        heap.extend_from_slice(&HEAP_FREE_NULL.to_le_bytes());
        heap.extend_from_slice(&heap_data.to_le_bytes());
        let heap_at = self.put(&heap);
        let mut snod = Vec::new();
        snod.extend_from_slice(b"SNOD");
        snod.extend_from_slice(&[1, 0]);
        snod.extend_from_slice(&(entries.len() as u16).to_le_bytes());
        for (offset, child) in &entries {
            snod.extend_from_slice(&offset.to_le_bytes());
            match child {
                Child::Dataset(header) => {
                    snod.extend_from_slice(&header.to_le_bytes());
                    snod.extend_from_slice(&[0; 24]);
                }
                Child::Group(g) => {
                    snod.extend_from_slice(&g.header.to_le_bytes());
                    snod.extend_from_slice(&1u32.to_le_bytes());
                    snod.extend_from_slice(&[0; 4]);
                    snod.extend_from_slice(&g.btree.to_le_bytes());
                    snod.extend_from_slice(&g.heap.to_le_bytes());
                }
            }
        }
        snod.resize(8 + 2 * GROUP_LEAF_K * 40, 0);
        let snod_at = self.put(&snod);
        let mut tree = Vec::new();
        tree.extend_from_slice(b"TREE");
        tree.extend_from_slice(&[0, 0]);
        tree.extend_from_slice(&1u16.to_le_bytes());
        tree.extend_from_slice(&UNDEFINED.to_le_bytes());
        tree.extend_from_slice(&UNDEFINED.to_le_bytes());
        tree.extend_from_slice(&0u64.to_le_bytes());
        tree.extend_from_slice(&snod_at.to_le_bytes());
        tree.extend_from_slice(&last_offset.to_le_bytes());
        tree.resize(
            24 + (2 * GROUP_INTERNAL_K + 1) * 8 + 2 * GROUP_INTERNAL_K * 8,
            0,
        );
        let btree = self.put(&tree);
        let mut symbol_table = Vec::new();
        symbol_table.extend_from_slice(&btree.to_le_bytes());
        symbol_table.extend_from_slice(&heap_at.to_le_bytes());
        let mut messages = vec![(0x0011, symbol_table)];
        for a in attributes {
            messages.push((0x000C, a.clone()));
        }
        let header = self.put(&object_header(&messages));
        GroupAddresses {
            header,
            btree,
            heap: heap_at,
        }
    }
}

fn object_header(messages: &[(u16, Vec<u8>)]) -> Vec<u8> {
    let mut body = Vec::new();
    for (kind, data) in messages {
        let mut data = data.clone();
        pad8(&mut data);
        body.extend_from_slice(&kind.to_le_bytes());
        body.extend_from_slice(&(data.len() as u16).to_le_bytes());
        body.extend_from_slice(&[0; 4]);
        body.extend_from_slice(&data);
    }
    let mut header = Vec::with_capacity(16 + body.len());
    header.extend_from_slice(&[1, 0]);
    header.extend_from_slice(&(messages.len() as u16).to_le_bytes());
    header.extend_from_slice(&1u32.to_le_bytes());
    header.extend_from_slice(&(body.len() as u32).to_le_bytes());
    header.extend_from_slice(&[0; 4]);
    header.extend_from_slice(&body);
    header
}

fn superblock(end: u64, root: GroupAddresses) -> Vec<u8> {
    let mut s = Vec::with_capacity(SUPERBLOCK_BYTES as usize);
    s.extend_from_slice(super::MAGIC);
    s.extend_from_slice(&[0, 0, 0, 0, 0, 8, 8, 0]);
    s.extend_from_slice(&(GROUP_LEAF_K as u16).to_le_bytes());
    s.extend_from_slice(&(GROUP_INTERNAL_K as u16).to_le_bytes());
    s.extend_from_slice(&0u32.to_le_bytes());
    s.extend_from_slice(&0u64.to_le_bytes());
    s.extend_from_slice(&UNDEFINED.to_le_bytes());
    s.extend_from_slice(&end.to_le_bytes());
    s.extend_from_slice(&UNDEFINED.to_le_bytes());
    s.extend_from_slice(&0u64.to_le_bytes());
    s.extend_from_slice(&root.header.to_le_bytes());
    s.extend_from_slice(&1u32.to_le_bytes());
    s.extend_from_slice(&0u32.to_le_bytes());
    s.extend_from_slice(&root.btree.to_le_bytes());
    s.extend_from_slice(&root.heap.to_le_bytes());
    s
}

fn dataspace_1d(len: u64) -> Vec<u8> {
    let mut d = vec![1, 1, 1, 0, 0, 0, 0, 0];
    d.extend_from_slice(&len.to_le_bytes());
    d.extend_from_slice(&UNDEFINED.to_le_bytes());
    d
}

fn layout_chunked(btree: u64, record_bytes: usize) -> Vec<u8> {
    let mut l = vec![3, 2, 2];
    l.extend_from_slice(&btree.to_le_bytes());
    l.extend_from_slice(&(CHUNK_EVENTS as u32).to_le_bytes());
    l.extend_from_slice(&(record_bytes as u32).to_le_bytes());
    l
}

fn filter_pipeline(id: u16, name: Option<&str>, values: &[u32]) -> Vec<u8> {
    let mut f = vec![1, 1, 0, 0, 0, 0, 0, 0];
    let name_bytes = name.map_or(0, |n| (n.len() + 1).next_multiple_of(8));
    f.extend_from_slice(&id.to_le_bytes());
    f.extend_from_slice(&(name_bytes as u16).to_le_bytes());
    f.extend_from_slice(&1u16.to_le_bytes());
    f.extend_from_slice(&(values.len() as u16).to_le_bytes());
    if let Some(n) = name {
        let start = f.len();
        f.extend_from_slice(n.as_bytes());
        f.resize(start + name_bytes, 0);
    }
    for v in values {
        f.extend_from_slice(&v.to_le_bytes());
    }
    if values.len() % 2 == 1 {
        f.extend_from_slice(&[0; 4]);
    }
    f
}

/// A little-endian integer type message of `bytes` bytes.
fn integer(bytes: u32, signed: bool) -> Vec<u8> {
    let mut t = vec![0x10, if signed { 0x08 } else { 0 }, 0, 0];
    t.extend_from_slice(&bytes.to_le_bytes());
    t.extend_from_slice(&0u16.to_le_bytes());
    t.extend_from_slice(&((bytes * 8) as u16).to_le_bytes());
    t
}

/// A version-1 compound type message.
fn compound(size: u32, members: &[(&str, u32, Vec<u8>)]) -> Vec<u8> {
    let mut t = vec![0x16];
    t.extend_from_slice(&(members.len() as u16).to_le_bytes());
    t.push(0);
    t.extend_from_slice(&size.to_le_bytes());
    for (name, offset, member) in members {
        let start = t.len();
        t.extend_from_slice(name.as_bytes());
        t.push(0);
        t.resize(start + (name.len() + 1).next_multiple_of(8), 0);
        t.extend_from_slice(&offset.to_le_bytes());
        t.extend_from_slice(&[0; 28]);
        t.extend_from_slice(member);
    }
    t
}

fn event_type() -> Vec<u8> {
    compound(
        16,
        &[
            ("x", 0, integer(2, false)),
            ("y", 2, integer(2, false)),
            ("p", 4, integer(2, true)),
            ("t", 8, integer(8, true)),
        ],
    )
}

fn index_type() -> Vec<u8> {
    compound(
        16,
        &[("id", 0, integer(8, false)), ("ts", 8, integer(8, true))],
    )
}

fn trigger_type() -> Vec<u8> {
    compound(
        24,
        &[
            ("p", 0, integer(2, true)),
            ("t", 8, integer(8, true)),
            ("id", 16, integer(2, true)),
        ],
    )
}

/// A scalar variable-length ASCII string attribute whose characters are object `index` of the
/// global heap collection at `heap`.
fn attribute_vlen_string(name: &str, value: &str, heap: u64, index: u32) -> Vec<u8> {
    let mut datatype = vec![0x19, 0x01, 0, 0];
    datatype.extend_from_slice(&16u32.to_le_bytes());
    datatype.extend_from_slice(&[0x13, 0, 0, 0]);
    datatype.extend_from_slice(&1u32.to_le_bytes());
    let dataspace = [1u8, 0, 0, 0, 0, 0, 0, 0];
    let mut a = vec![1, 0];
    a.extend_from_slice(&((name.len() + 1) as u16).to_le_bytes());
    a.extend_from_slice(&(datatype.len() as u16).to_le_bytes());
    a.extend_from_slice(&(dataspace.len() as u16).to_le_bytes());
    let start = a.len();
    a.extend_from_slice(name.as_bytes());
    a.push(0);
    a.resize(start + (name.len() + 1).next_multiple_of(8), 0);
    a.extend_from_slice(&datatype);
    a.extend_from_slice(&dataspace);
    a.extend_from_slice(&(value.len() as u32).to_le_bytes());
    a.extend_from_slice(&heap.to_le_bytes());
    a.extend_from_slice(&index.to_le_bytes());
    a
}
