//! The HDF5 filters applied to a stored chunk, in reverse pipeline order: deflate (1), shuffle
//! (2), Fletcher-32 (3), Blosc (32001, the LZ4, Zstd, Zlib and Snappy-free codecs), Zstd
//! (32015) and LZ4 (32004). ECF (0x8ECF) is not a byte filter here: its chunks decode straight
//! into event columns ([`crate::ecf`]).
//!
//! Every decompressor is bounded by the chunk's decoded size: a stored chunk that claims or
//! expands to more is an error, so memory stays within one chunk whatever the input says.

use std::io::Read as _;

/// The deflate filter id.
pub const DEFLATE: u16 = 1;
/// The byte-shuffle filter id.
pub const SHUFFLE: u16 = 2;
/// The Fletcher-32 checksum filter id.
pub const FLETCHER32: u16 = 3;
/// The LZ4 filter id (HDF Group registered).
pub const LZ4: u16 = 32004;
/// The Blosc filter id (hdf5plugin, DSEC).
pub const BLOSC: u16 = 32001;
/// The Zstandard filter id.
pub const ZSTD: u16 = 32015;

/// Whether this module decodes filter `id`.
#[must_use]
pub fn is_supported(id: u16) -> bool {
    matches!(id, DEFLATE | SHUFFLE | FLETCHER32 | LZ4 | BLOSC | ZSTD)
}

/// A filter's common name, for messages.
#[must_use]
pub fn name(id: u16) -> &'static str {
    match id {
        DEFLATE => "deflate",
        SHUFFLE => "shuffle",
        FLETCHER32 => "fletcher32",
        4 => "szip",
        5 => "nbit",
        6 => "scaleoffset",
        32000 => "lzf",
        BLOSC => "blosc",
        LZ4 => "lz4",
        ZSTD => "zstd",
        32008 => "bitshuffle",
        crate::ecf::FILTER_ID => "ecf",
        _ => "unregistered",
    }
}

/// Undoes filter `id` on `input` into `output`, which ends up at most `limit` bytes long.
///
/// # Errors
/// A corrupt or over-long stream, or an unsupported filter.
pub fn undo(
    id: u16,
    input: &[u8],
    element_bytes: usize,
    limit: usize,
    output: &mut Vec<u8>,
) -> Result<(), String> {
    output.clear();
    match id {
        DEFLATE => inflate(input, limit, output),
        SHUFFLE => {
            unshuffle(input, element_bytes, output);
            Ok(())
        }
        FLETCHER32 => {
            let Some(body) = input.len().checked_sub(4).map(|n| &input[..n]) else {
                return Err("fletcher32 chunk shorter than its checksum".into());
            };
            output.extend_from_slice(body);
            Ok(())
        }
        ZSTD => zstd_bounded(input, limit, output),
        LZ4 => lz4_hdf5(input, limit, output),
        BLOSC => blosc(input, limit, output),
        other => Err(format!("filter {other} ({}) is not supported", name(other))),
    }
}

fn inflate(input: &[u8], limit: usize, output: &mut Vec<u8>) -> Result<(), String> {
    let decoder = flate2::read::ZlibDecoder::new(input);
    read_bounded(decoder, limit, output).map_err(|e| format!("deflate: {e}"))
}

fn zstd_bounded(input: &[u8], limit: usize, output: &mut Vec<u8>) -> Result<(), String> {
    let decoder = zstd::stream::read::Decoder::with_buffer(input).map_err(|e| e.to_string())?;
    read_bounded(decoder, limit, output).map_err(|e| format!("zstd: {e}"))
}

/// Reads all of `reader` into `output`, refusing more than `limit` bytes.
fn read_bounded(
    reader: impl std::io::Read,
    limit: usize,
    output: &mut Vec<u8>,
) -> Result<(), String> {
    let mut bounded = reader.take(limit as u64 + 1);
    bounded.read_to_end(output).map_err(|e| e.to_string())?;
    if output.len() > limit {
        return Err(format!("expands past the chunk's {limit} bytes"));
    }
    Ok(())
}

/// Undoes HDF5's byte shuffle: byte `b` of element `i` sits at `b · n + i`.
fn unshuffle(input: &[u8], element_bytes: usize, output: &mut Vec<u8>) {
    let size = element_bytes.max(1);
    let n = input.len() / size;
    output.resize(input.len(), 0);
    for b in 0..size {
        let plane = &input[b * n..(b + 1) * n];
        for (i, &v) in plane.iter().enumerate() {
            output[i * size + b] = v;
        }
    }
    // Bytes past the last whole element are not shuffled.
    output[n * size..].copy_from_slice(&input[n * size..]);
}

/// The HDF5 LZ4 filter's framing: u64 BE total size, u32 BE block size, then per block a u32 BE
/// compressed size and the block (stored raw when it did not shrink).
fn lz4_hdf5(input: &[u8], limit: usize, output: &mut Vec<u8>) -> Result<(), String> {
    let be_u32 = |at: usize| -> Result<usize, String> {
        input
            .get(at..at + 4)
            .map(|b| u32::from_be_bytes([b[0], b[1], b[2], b[3]]) as usize)
            .ok_or_else(|| format!("lz4 stream ends at byte {at}"))
    };
    let total = be_u32(0)? << 32 | be_u32(4)?;
    let block = be_u32(8)?;
    if total > limit || block == 0 {
        return Err(format!(
            "lz4 header claims {total} bytes in blocks of {block} (chunk holds {limit})"
        ));
    }
    let mut at = 12;
    while output.len() < total {
        let stored = be_u32(at)?;
        at += 4;
        let want = block.min(total - output.len());
        let data = input
            .get(at..at + stored)
            .ok_or_else(|| format!("lz4 block at byte {at} runs past the chunk"))?;
        at += stored;
        if stored == want {
            output.extend_from_slice(data);
        } else {
            let start = output.len();
            output.resize(start + want, 0);
            let n = lz4_flex::block::decompress_into(data, &mut output[start..])
                .map_err(|e| format!("lz4 block at byte {}: {e}", at - stored))?;
            if n != want {
                return Err(format!("lz4 block gave {n} bytes, expected {want}"));
            }
        }
    }
    Ok(())
}

/// Blosc 1 frames (what hdf5plugin's Blosc filter stores): a 16-byte header (version, codec
/// version, flags, type size, decoded bytes, block size, stored bytes), the block offsets, then
/// each block, itself split into type-size streams when it was shuffled.
#[allow(clippy::too_many_lines)] // the frame's checks in the order of its bytes
fn blosc(input: &[u8], limit: usize, output: &mut Vec<u8>) -> Result<(), String> {
    const HEADER: usize = 16;
    const MEMCPYED: u8 = 0x02;
    const BYTE_SHUFFLE: u8 = 0x01;
    const BIT_SHUFFLE: u8 = 0x04;
    const DONT_SPLIT: u8 = 0x10;
    let le_u32 = |at: usize| -> Result<usize, String> {
        input
            .get(at..at + 4)
            .map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as usize)
            .ok_or_else(|| format!("blosc frame ends at byte {at}"))
    };
    if input.len() < HEADER {
        return Err(format!(
            "blosc frame of {} bytes, shorter than its header",
            input.len()
        ));
    }
    let flags = input[2];
    let type_size = usize::from(input[3]).max(1);
    let total = le_u32(4)?;
    let block = le_u32(8)?;
    let stored = le_u32(12)?;
    if total > limit {
        return Err(format!(
            "blosc header claims {total} bytes (chunk holds {limit})"
        ));
    }
    if stored > input.len() {
        return Err(format!(
            "blosc header claims {stored} stored bytes, the chunk has {}",
            input.len()
        ));
    }
    if flags & BIT_SHUFFLE != 0 {
        return Err("blosc bit-shuffle is not supported".into());
    }
    if flags & MEMCPYED != 0 {
        let data = input
            .get(HEADER..HEADER + total)
            .ok_or("blosc copied frame shorter than its size")?;
        output.extend_from_slice(data);
        return Ok(());
    }
    if block == 0 {
        return Err("blosc block size 0".into());
    }
    let codec = flags >> 5;
    let blocks = total.div_ceil(block);
    let mut scratch = Vec::new();
    for b in 0..blocks {
        let start = le_u32(HEADER + 4 * b)?;
        let want = block.min(total - b * block);
        let shuffled = flags & BYTE_SHUFFLE != 0 && type_size > 1;
        // A whole block of small elements is split into `type_size` streams unless the frame
        // says not to (flag 0x10); a last, shorter block never is.
        let split =
            flags & DONT_SPLIT == 0 && type_size <= 16 && want == block && want / type_size >= 128;
        let streams = if split { type_size } else { 1 };
        let stream_len = want / streams;
        scratch.clear();
        let mut at = start;
        for _ in 0..streams {
            let size = le_u32(at)?;
            at += 4;
            let data = input
                .get(at..at + size)
                .ok_or_else(|| format!("blosc stream at byte {at} runs past the frame"))?;
            at += size;
            if size == stream_len {
                scratch.extend_from_slice(data);
                continue;
            }
            let begin = scratch.len();
            match codec {
                1 => {
                    scratch.resize(begin + stream_len, 0);
                    let n = lz4_flex::block::decompress_into(data, &mut scratch[begin..])
                        .map_err(|e| format!("blosc lz4 stream: {e}"))?;
                    if n != stream_len {
                        return Err(format!(
                            "blosc lz4 stream gave {n} bytes, expected {stream_len}"
                        ));
                    }
                }
                3 => {
                    let mut part = Vec::new();
                    inflate(data, stream_len, &mut part)?;
                    scratch.extend_from_slice(&part);
                }
                4 => {
                    let mut part = Vec::new();
                    zstd_bounded(data, stream_len, &mut part)?;
                    scratch.extend_from_slice(&part);
                }
                other => {
                    let names = ["blosclz", "lz4", "snappy", "zlib", "zstd"];
                    let name = names.get(usize::from(other)).copied().unwrap_or("unknown");
                    return Err(format!("blosc codec {other} ({name}) is not supported"));
                }
            }
            if scratch.len() != begin + stream_len {
                return Err(format!(
                    "blosc stream gave {} bytes, expected {stream_len}",
                    scratch.len() - begin
                ));
            }
        }
        if shuffled {
            let mut plain = Vec::with_capacity(want);
            unshuffle(&scratch, type_size, &mut plain);
            output.extend_from_slice(&plain);
        } else {
            output.extend_from_slice(&scratch);
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unshuffle_inverts_the_byte_planes() {
        let plain: Vec<u8> = (0..24).collect();
        let plain_ref = &plain;
        let shuffled: Vec<u8> = (0..4)
            .flat_map(|b| (0..6).map(move |i| plain_ref[i * 4 + b]))
            .collect();
        let mut out = Vec::new();
        unshuffle(&shuffled, 4, &mut out);
        assert_eq!(out, plain);
    }

    #[test]
    fn deflate_past_the_chunk_is_refused() {
        use std::io::Write as _;
        let mut encoder = flate2::write::ZlibEncoder::new(Vec::new(), flate2::Compression::new(4));
        encoder.write_all(&vec![7u8; 10_000]).unwrap();
        let packed = encoder.finish().unwrap();
        let mut out = Vec::new();
        assert!(undo(DEFLATE, &packed, 1, 10_000, &mut out).is_ok());
        let err = undo(DEFLATE, &packed, 1, 9_999, &mut out).unwrap_err();
        assert!(err.contains("9999"), "{err}");
    }

    #[test]
    fn blosc_zstd_shuffled_frame_decodes() {
        // A frame built by hand as c-blosc lays it out: one block, 4 shuffled streams of zstd.
        let plain: Vec<u8> = (0..256u32).flat_map(|v| (v * 3).to_le_bytes()).collect();
        let n = plain.len() / 4;
        let mut frame = vec![2, 1, 0x01 | (4 << 5), 4];
        // 1024 bytes of 4-byte elements: 256 per stream, so the block is split.
        frame.extend_from_slice(&(plain.len() as u32).to_le_bytes());
        frame.extend_from_slice(&(plain.len() as u32).to_le_bytes());
        frame.extend_from_slice(&[0; 4]);
        frame.extend_from_slice(&20u32.to_le_bytes());
        for b in 0..4 {
            let stream: Vec<u8> = (0..n).map(|i| plain[i * 4 + b]).collect();
            let packed = zstd::bulk::compress(&stream, 3).unwrap();
            frame.extend_from_slice(&(packed.len() as u32).to_le_bytes());
            frame.extend_from_slice(&packed);
        }
        let stored = frame.len() as u32;
        frame[12..16].copy_from_slice(&stored.to_le_bytes());
        let mut out = Vec::new();
        undo(BLOSC, &frame, 4, plain.len(), &mut out).unwrap();
        assert_eq!(out, plain);
    }
}
