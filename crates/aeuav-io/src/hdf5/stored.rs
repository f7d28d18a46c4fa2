//! One dataset's storage as this crate reads it: where each chunk lies, its filters, and its
//! element type, taken from the container's metadata once at open. Chunks are then read one at
//! a time with plain seeks, so memory is one chunk whatever the dataset's size.

use std::io::{Read, Seek, SeekFrom};

use hdf5_pure::{Datatype, DatatypeByteOrder, Layout};

use super::filters;
use crate::ecf;

/// Largest decoded chunk this reader accepts, bytes (OpenEB's chunks are 256 KiB).
pub const MAX_CHUNK_BYTES: u64 = 64 << 20;
/// Elements per slice when a contiguous dataset is read piecewise.
const CONTIGUOUS_SLICE_ELEMENTS: u64 = 1 << 16;

/// A seekable byte source (a file, or bytes in memory).
pub trait ReadSeek: Read + Seek + Send {}

impl<T: Read + Seek + Send> ReadSeek for T {}

/// A fault of one dataset, before the reader adds the file.
#[derive(Debug)]
pub struct StoredError {
    /// The dataset.
    pub dataset: String,
    /// The chunk, when one is at fault.
    pub chunk: Option<ChunkAt>,
    /// What is wrong.
    pub detail: String,
}

/// Where a chunk is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ChunkAt {
    /// 0-based chunk index, in element order.
    pub index: u64,
    /// Its file offset.
    pub file_byte: u64,
}

/// An integer or float element (or a field of a compound one), little- or big-endian.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Scalar {
    /// Byte offset inside the element.
    pub offset: usize,
    /// Bytes (1, 2, 4 or 8).
    pub size: usize,
    /// What the bytes mean.
    pub kind: ScalarKind,
    /// Byte order.
    pub big_endian: bool,
}

/// Integer signedness or float.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ScalarKind {
    /// Unsigned integer.
    Unsigned,
    /// Two's-complement integer.
    Signed,
    /// IEEE float (4 or 8 bytes).
    Float,
}

impl Scalar {
    /// The scalar of a plain (non-compound) type, or why it is not one.
    pub fn of(datatype: &Datatype, offset: usize) -> Result<Self, String> {
        let (size, order, kind) = match datatype {
            Datatype::FixedPoint {
                size,
                byte_order,
                layout,
            } => (
                *size,
                *byte_order,
                if layout.signed {
                    ScalarKind::Signed
                } else {
                    ScalarKind::Unsigned
                },
            ),
            Datatype::FloatingPoint {
                size, byte_order, ..
            } if matches!(size, 4 | 8) => (*size, *byte_order, ScalarKind::Float),
            Datatype::Enumeration { base_type, .. } => return Self::of(base_type, offset),
            other => return Err(format!("{} is not a number", describe(other))),
        };
        if !matches!(size, 1 | 2 | 4 | 8) {
            return Err(format!("{size}-byte integers are not supported"));
        }
        Ok(Self {
            offset,
            size: size as usize,
            kind,
            big_endian: matches!(order, DatatypeByteOrder::BigEndian),
        })
    }

    /// The value of element `record` (its bytes), as i64 (floats are not converted: see
    /// [`Self::read_f64`]).
    #[inline(always)] // measured: out of line it was a fifth of a deflate read's profile
    #[allow(clippy::inline_always)]
    #[must_use]
    pub fn read_i64(&self, record: &[u8]) -> i64 {
        let b = &record[self.offset..self.offset + self.size];
        // One arm per width, each a fixed-size load: called once per field per event, so the
        // variable-length copy of the general case (a `memcpy` call) was most of a plain read.
        let signed = self.kind == ScalarKind::Signed;
        let be = self.big_endian;
        // A fixed-width load of `$u` (its signed twin `$i`), widened to i64.
        macro_rules! load {
            ($u:ty, $n:literal) => {{
                let w: [u8; $n] = std::array::from_fn(|i| b[i]);
                let u = if be {
                    <$u>::from_be_bytes(w)
                } else {
                    <$u>::from_le_bytes(w)
                };
                if signed {
                    i64::from(u.cast_signed())
                } else {
                    i64::from(u)
                }
            }};
        }
        match (self.kind, self.size) {
            (ScalarKind::Float, _) => self.read_f64(record) as i64,
            (_, 1) => load!(u8, 1),
            (_, 2) => load!(u16, 2),
            (_, 4) => load!(u32, 4),
            (_, 8) => {
                let w: [u8; 8] = std::array::from_fn(|i| b[i]);
                // Unsigned wraps as before; signed is the same bits.
                (if be {
                    u64::from_be_bytes(w)
                } else {
                    u64::from_le_bytes(w)
                })
                .cast_signed()
            }
            _ => self.read_i64_any_width(b),
        }
    }

    /// [`Self::read_i64`] for a width other than 1, 2, 4 or 8 bytes.
    fn read_i64_any_width(&self, b: &[u8]) -> i64 {
        let mut w = [0u8; 8];
        if self.big_endian {
            for (i, &v) in b.iter().rev().enumerate() {
                w[i] = v;
            }
        } else {
            w[..self.size].copy_from_slice(b);
        }
        let raw = u64::from_le_bytes(w);
        match self.kind {
            ScalarKind::Signed => {
                let shift = 64 - 8 * self.size as u32;
                ((raw << shift) as i64) >> shift
            }
            _ => raw as i64,
        }
    }

    /// The value of element `record` as f64.
    #[inline]
    #[must_use]
    pub fn read_f64(&self, record: &[u8]) -> f64 {
        let b = &record[self.offset..self.offset + self.size];
        match (self.kind, self.size) {
            (ScalarKind::Float, 4) => {
                let w = [b[0], b[1], b[2], b[3]];
                f64::from(if self.big_endian {
                    f32::from_be_bytes(w)
                } else {
                    f32::from_le_bytes(w)
                })
            }
            (ScalarKind::Float, _) => {
                let mut w = [0u8; 8];
                w.copy_from_slice(b);
                if self.big_endian {
                    f64::from_be_bytes(w)
                } else {
                    f64::from_le_bytes(w)
                }
            }
            _ => self.read_i64(record) as f64,
        }
    }
}

/// A short description of an HDF5 type (`u16`, `f64`, `compound{x:u16,…}`, `string`).
#[must_use]
pub fn describe(datatype: &Datatype) -> String {
    match datatype {
        Datatype::FixedPoint {
            size,
            byte_order,
            layout,
        } => format!(
            "{}{}{}",
            if layout.signed { "i" } else { "u" },
            // In u64: a corrupt type message can claim any u32 size (a fuzzed file's overflowed).
            u64::from(*size) * 8,
            if matches!(byte_order, DatatypeByteOrder::BigEndian) {
                " BE"
            } else {
                ""
            }
        ),
        Datatype::FloatingPoint { size, .. } => format!("f{}", u64::from(*size) * 8),
        Datatype::Compound { size, members } => {
            let fields: Vec<String> = members
                .iter()
                .map(|m| format!("{}@{}:{}", m.name, m.byte_offset, describe(&m.datatype)))
                .collect();
            format!("compound[{size} B]{{{}}}", fields.join(", "))
        }
        Datatype::String { size, .. } => format!("string[{size}]"),
        Datatype::VariableLength { is_string, .. } => {
            if *is_string {
                "vlen string".into()
            } else {
                "vlen sequence".into()
            }
        }
        Datatype::Enumeration { base_type, .. } => format!("enum({})", describe(base_type)),
        Datatype::Array {
            base_type,
            dimensions,
        } => format!("array{dimensions:?} of {}", describe(base_type)),
        Datatype::Opaque { size, .. } => format!("opaque[{size}]"),
        Datatype::BitField { size, .. } => format!("bitfield[{size}]"),
        Datatype::Reference { .. } => "reference".into(),
        Datatype::Time { .. } => "time".into(),
        _ => "unknown type".into(),
    }
}

/// One stored chunk.
#[derive(Clone, Copy, Debug)]
struct ChunkLocation {
    address: u64,
    size: u64,
    filter_mask: u32,
}

/// How the bytes are laid out in the file.
#[derive(Debug)]
enum Storage {
    /// Chunk `k` holds elements `[k·chunk, (k+1)·chunk)`; `None` is an unallocated chunk.
    Chunked(Vec<Option<ChunkLocation>>),
    /// One run of bytes at an address (read in slices).
    Contiguous(u64),
    /// Bytes inside the object header.
    Compact(Vec<u8>),
    /// Nothing allocated (an empty dataset).
    Empty,
}

/// A filter of the pipeline.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct PipelineFilter {
    /// Its id.
    pub id: u16,
    /// The stored name, if any.
    pub name: Option<String>,
}

/// A 1-D dataset ready to be read chunk by chunk.
#[derive(Debug)]
pub struct Stored {
    /// Its path in the file.
    pub path: String,
    /// Elements in its extent.
    pub len: u64,
    /// Bytes per element.
    pub element_bytes: usize,
    /// Elements per chunk (per slice when contiguous).
    pub chunk_len: u64,
    /// The element type.
    pub datatype: Datatype,
    /// The filter pipeline, in write order.
    pub filters: Vec<PipelineFilter>,
    storage: Storage,
}

impl Stored {
    /// Reads the metadata of dataset `path`. `file_len` bounds every stored extent.
    #[allow(clippy::too_many_lines)] // one check per layout kind, in the order they are read
    pub fn open(file: &hdf5_pure::File, path: &str, file_len: u64) -> Result<Self, StoredError> {
        let fail = |detail: String| StoredError {
            dataset: path.to_owned(),
            chunk: None,
            detail,
        };
        let dataset = file
            .dataset(path)
            .map_err(|e| fail(format!("cannot open the dataset: {e}")))?;
        let shape = dataset
            .shape()
            .map_err(|e| fail(format!("bad dataspace: {e}")))?;
        let len = match shape.as_slice() {
            [] => 1,
            [n] => *n,
            other => {
                return Err(fail(format!(
                    "shape {other:?}: event columns are one-dimensional"
                )));
            }
        };
        let datatype = dataset
            .datatype()
            .map_err(|e| fail(format!("bad datatype: {e}")))?;
        let element_bytes = datatype.type_size() as usize;
        if element_bytes == 0 || element_bytes > 1024 {
            return Err(fail(format!("{element_bytes}-byte elements")));
        }
        let filters: Vec<PipelineFilter> = dataset
            .filter_pipeline()
            .into_iter()
            .map(|f| PipelineFilter {
                id: f.id,
                name: f.name,
            })
            .collect();
        let layout = dataset
            .layout()
            .map_err(|e| fail(format!("bad layout: {e}")))?;
        let (chunk_len, storage) = match layout {
            Layout::Chunked { chunk_shape, .. } => {
                let chunk_len = chunk_shape.first().copied().unwrap_or(0);
                let chunk_bytes = chunk_len.saturating_mul(element_bytes as u64);
                if chunk_len == 0 || chunk_bytes > MAX_CHUNK_BYTES {
                    return Err(fail(format!(
                        "chunks of {chunk_len} elements ({chunk_bytes} bytes; at most {MAX_CHUNK_BYTES})"
                    )));
                }
                let chunks = len.div_ceil(chunk_len);
                let listed = dataset
                    .chunks()
                    .map_err(|e| fail(format!("cannot read the chunk index: {e}")))?;
                // Every listed chunk takes index space in the file, so `chunks` allocated here
                // is bounded by the file, not by the claimed extent.
                if chunks > file_len {
                    return Err(fail(format!(
                        "{len} elements in chunks of {chunk_len} cannot fit a {file_len}-byte file"
                    )));
                }
                let mut table = vec![None; chunks as usize];
                for c in listed {
                    let start = c.offset.first().copied().unwrap_or(0);
                    if start % chunk_len != 0 {
                        return Err(fail(format!(
                            "a chunk starts at element {start}, not a multiple of {chunk_len}"
                        )));
                    }
                    let k = start / chunk_len;
                    if k >= chunks {
                        continue; // past the extent (a dataset shrunk after writing)
                    }
                    let end = c.address.checked_add(c.storage_size);
                    if end.is_none_or(|e| e > file_len) {
                        return Err(StoredError {
                            dataset: path.to_owned(),
                            chunk: Some(ChunkAt {
                                index: k,
                                file_byte: c.address,
                            }),
                            detail: format!(
                                "{} stored bytes run past the end of the {file_len}-byte file",
                                c.storage_size
                            ),
                        });
                    }
                    table[k as usize] = Some(ChunkLocation {
                        address: c.address,
                        size: c.storage_size,
                        filter_mask: c.filter_mask,
                    });
                }
                (chunk_len, Storage::Chunked(table))
            }
            Layout::Contiguous { address, size } => {
                let needed = len.saturating_mul(element_bytes as u64);
                match address {
                    None if len == 0 => (CONTIGUOUS_SLICE_ELEMENTS, Storage::Empty),
                    None => return Err(fail("storage was never allocated".into())),
                    Some(a) => {
                        if size < needed || a.saturating_add(needed) > file_len {
                            return Err(fail(format!(
                                "{needed} bytes at file byte {a} do not fit the {file_len}-byte file"
                            )));
                        }
                        (CONTIGUOUS_SLICE_ELEMENTS, Storage::Contiguous(a))
                    }
                }
            }
            Layout::Compact { .. } => {
                let bytes = dataset
                    .read_raw()
                    .map_err(|e| fail(format!("cannot read compact data: {e}")))?;
                if (bytes.len() as u64) < len.saturating_mul(element_bytes as u64) {
                    return Err(fail("compact data shorter than its extent".into()));
                }
                (len.max(1), Storage::Compact(bytes))
            }
            _ => return Err(fail("virtual datasets are not supported".into())),
        };
        Ok(Self {
            path: path.to_owned(),
            len,
            element_bytes,
            chunk_len,
            datatype,
            filters,
            storage,
        })
    }

    /// Number of chunks (slices) covering the extent.
    #[must_use]
    pub fn chunks(&self) -> u64 {
        self.len.div_ceil(self.chunk_len)
    }

    /// Elements of chunk `k` inside the extent.
    #[must_use]
    pub fn elements_in(&self, k: u64) -> usize {
        (self.len - k * self.chunk_len).min(self.chunk_len) as usize
    }

    /// Whether the pipeline ends (on write) with ECF.
    #[must_use]
    pub fn is_ecf(&self) -> bool {
        self.filters.iter().any(|f| f.id == ecf::FILTER_ID)
    }

    fn error(&self, k: u64, file_byte: u64, detail: String) -> StoredError {
        StoredError {
            dataset: self.path.clone(),
            chunk: Some(ChunkAt {
                index: k,
                file_byte,
            }),
            detail,
        }
    }

    /// Reads chunk `k` as stored (no filter undone) into `raw`; returns its filter mask and the
    /// chunk's place.
    pub fn read_stored(
        &self,
        file: &mut dyn ReadSeek,
        k: u64,
        raw: &mut Vec<u8>,
    ) -> Result<(u32, ChunkAt), StoredError> {
        let (address, size, mask) = match &self.storage {
            Storage::Chunked(table) => match table.get(k as usize).copied().flatten() {
                Some(c) => (c.address, c.size, c.filter_mask),
                None => {
                    return Err(self.error(
                        k,
                        0,
                        "chunk is not allocated (no events were written there)".into(),
                    ));
                }
            },
            Storage::Contiguous(a) => {
                let start = k * self.chunk_len * self.element_bytes as u64;
                let bytes = self.elements_in(k) as u64 * self.element_bytes as u64;
                (a + start, bytes, u32::MAX)
            }
            Storage::Compact(bytes) => {
                raw.clear();
                let n = self.len as usize * self.element_bytes;
                raw.extend_from_slice(&bytes[..n]);
                return Ok((
                    u32::MAX,
                    ChunkAt {
                        index: k,
                        file_byte: 0,
                    },
                ));
            }
            Storage::Empty => return Err(self.error(k, 0, "dataset has no storage".into())),
        };
        let at = ChunkAt {
            index: k,
            file_byte: address,
        };
        let bound = MAX_CHUNK_BYTES * 2;
        if size > bound {
            return Err(self.error(k, address, format!("{size} stored bytes (at most {bound})")));
        }
        raw.resize(size as usize, 0);
        file.seek(SeekFrom::Start(address))
            .and_then(|_| file.read_exact(raw))
            .map_err(|e| self.error(k, address, format!("reading {size} bytes: {e}")))?;
        Ok((mask, at))
    }

    /// Reads chunk `k` with every byte filter undone into `out` (at least the extent's
    /// elements of the chunk); `scratch` is reused between calls. ECF datasets go through
    /// [`Self::read_stored`] and [`crate::ecf::decode`] instead.
    pub fn read_decoded(
        &self,
        file: &mut dyn ReadSeek,
        k: u64,
        scratch: &mut Vec<u8>,
        out: &mut Vec<u8>,
    ) -> Result<ChunkAt, StoredError> {
        let (mask, at) = self.read_stored(file, k, out)?;
        let limit = (self.chunk_len as usize) * self.element_bytes;
        if mask != u32::MAX {
            for (i, filter) in self.filters.iter().enumerate().rev() {
                if mask & (1 << i) != 0 {
                    continue;
                }
                if !filters::is_supported(filter.id) {
                    return Err(self.error(k, at.file_byte, unknown_filter(filter)));
                }
                std::mem::swap(scratch, out);
                filters::undo(filter.id, scratch, self.element_bytes, limit, out)
                    .map_err(|e| self.error(k, at.file_byte, e))?;
            }
        }
        let needed = self.elements_in(k) * self.element_bytes;
        if out.len() < needed {
            return Err(self.error(
                k,
                at.file_byte,
                format!(
                    "chunk decodes to {} bytes; its {} elements need {needed}",
                    out.len(),
                    self.elements_in(k)
                ),
            ));
        }
        Ok(at)
    }
}

/// The message for a filter this crate does not decode.
#[must_use]
pub fn unknown_filter(filter: &PipelineFilter) -> String {
    let name = filter
        .name
        .as_deref()
        .map_or_else(|| filters::name(filter.id).to_owned(), |n| format!("{n:?}"));
    format!(
        "filter {} ({name}) is not supported (this reader decodes deflate, shuffle, fletcher32, lz4, zstd, blosc and ECF)",
        filter.id
    )
}

#[cfg(test)]
mod scalar_tests {
    use super::{Scalar, ScalarKind};

    #[test]
    fn a_type_claiming_any_size_is_described_not_overflowed() {
        // A fuzzed datatype message: an integer of 0x2000_0000 bytes (its bits overflow u32).
        let huge = hdf5_pure::Datatype::FixedPoint {
            size: 0x2000_0000,
            byte_order: hdf5_pure::DatatypeByteOrder::LittleEndian,
            layout: hdf5_pure::FixedPointLayout {
                signed: false,
                bit_offset: 0,
                bit_precision: 0,
            },
        };
        assert_eq!(super::describe(&huge), "u4294967296");
        assert!(
            Scalar::of(&huge, 0)
                .unwrap_err()
                .contains("536870912-byte integers")
        );
    }

    #[test]
    fn fixed_width_reads_equal_the_any_width_rule() {
        let mut state = 0x2545_F491_4F6C_DD1Du64;
        for round in 0..2000 {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            // Every byte value at the sign bit's place turns up across the rounds.
            let record = [state.to_le_bytes(), (state ^ round).to_be_bytes()].concat();
            for size in 1..=8 {
                for kind in [ScalarKind::Unsigned, ScalarKind::Signed] {
                    for big_endian in [false, true] {
                        let scalar = Scalar {
                            offset: 3,
                            size,
                            kind,
                            big_endian,
                        };
                        let bytes = &record[3..3 + size];
                        assert_eq!(
                            scalar.read_i64(&record),
                            scalar.read_i64_any_width(bytes),
                            "{scalar:?} of {bytes:02x?}"
                        );
                    }
                }
            }
        }
    }
}
