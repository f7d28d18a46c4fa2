//! The common-word loop of the EVT 3.0 fast path, eight words at a time with AVX2.
//!
//! A block of eight 16-bit words is decoded without a branch on its content:
//!
//! 1. The word types of the block are looked up in one shuffle; a block holding a word this loop
//!    does not handle (vectors, triggers, undefined types) or a TIME_HIGH with a new value (one
//!    word in 1,780 of faery/evt3.raw, an EVK4 recording: 2,630 of its 673,000 TIME_HIGH words;
//!    a wrap is one of them) is left to the scalar loop.
//! 2. The row and TIME_LOW each word sees are "the last one set at or before this lane, else the
//!    carry from the previous block": each lane that sets one gets the key `(lane + 1) << 12 |
//!    value`, and a prefix maximum over the eight lanes (three shift-and-max steps) picks the
//!    latest, since the lane bits above the 12 value bits decide every comparison. The carry has
//!    lane bits zero, so any lane of the block beats it.
//! 3. Every lane forms a candidate event (`payload | y << 16` and `high << 12 | low`, the layout of
//!    the scratch block), and the ADDR_X lanes are packed to the front by one permutation from a
//!    256-entry table indexed by the ADDR_X lane mask; the slot count advances by its popcount.
//!
//! The scalar loop ([`Hot::run_common`]) decodes the same words to the same scratch contents (the
//! decoder's property tests run both).
//!
//! This is the crate's only `unsafe` code: calling the `avx2` function (allowed only through the
//! [`Blocks`] token, which exists only when the CPU reports AVX2), and the unaligned loads and
//! stores of 16 and 32 bytes from slices of exactly that length.

#![allow(unsafe_code)]

use core::arch::x86_64::{
    __m128i, _mm_and_si128, _mm_andnot_si128, _mm_cmpeq_epi16, _mm_extract_epi16, _mm_loadu_si128,
    _mm_max_epu16, _mm_movemask_epi8, _mm_or_si128, _mm_packs_epi16, _mm_set1_epi16, _mm_setr_epi8,
    _mm_setr_epi16, _mm_setzero_si128, _mm_shuffle_epi8, _mm_slli_si128, _mm_srli_epi16,
    _mm256_cvtepu16_epi32, _mm256_loadu_si256, _mm256_or_si256, _mm256_permutevar8x32_epi32,
    _mm256_set1_epi32, _mm256_slli_epi32, _mm256_storeu_si256,
};

use fsft_core::EventBuffer;

use super::{ADDR_X, ADDR_Y, Hot, RARE_TYPES, SCRATCH_SLOTS, Scratch, TIME_HIGH, TIME_LOW};

/// Words in a block.
pub(super) const LANES: usize = 8;

/// Proof that the CPU running this process has AVX2; only [`Blocks::detect`] makes one.
#[derive(Clone, Copy, Debug)]
pub(super) struct Blocks(());

// The methods take the token by value, unused: holding it is the proof that AVX2 is there.
#[allow(clippy::unused_self)]
impl Blocks {
    /// The token, when the CPU reports AVX2.
    pub(super) fn detect() -> Option<Self> {
        std::arch::is_x86_feature_detected!("avx2").then_some(Self(()))
    }

    /// Decodes whole blocks of common words from the start of `words` into the scratch slots from
    /// `hot.n` on, up to the first block it leaves to the scalar loop; returns the words consumed
    /// (a multiple of [`LANES`]).
    ///
    /// The caller guarantees `hot.n + words.len() / 2 <= SCRATCH_SLOTS` (the flush rule), so the
    /// eight slots a block writes always fit.
    #[inline]
    pub(super) fn run(self, hot: &mut Hot, words: &[u8], scratch: &mut Scratch) -> usize {
        // SAFETY: a `Blocks` exists only if `is_x86_feature_detected!("avx2")` returned true.
        unsafe { run_blocks(hot, words, scratch) }
    }

    /// [`Scratch::flush`], compiled for AVX2.
    #[inline]
    pub(super) fn flush(
        self,
        scratch: &Scratch,
        n: usize,
        time_base: i64,
        events: &mut EventBuffer,
    ) -> (u16, u16) {
        // SAFETY: a `Blocks` exists only if `is_x86_feature_detected!("avx2")` returned true.
        unsafe { flush_avx2(scratch, n, time_base, events) }
    }
}

/// [`Scratch::flush`] compiled for AVX2 (LLVM vectorizes its column copies 256 bits wide).
#[target_feature(enable = "avx2")]
fn flush_avx2(scratch: &Scratch, n: usize, time_base: i64, events: &mut EventBuffer) -> (u16, u16) {
    scratch.flush(n, time_base, events)
}

/// For each type code, `-1` (all bits set) when the block loop does not handle it.
const fn rare_byte(kind: u16) -> i8 {
    if RARE_TYPES >> kind & 1 != 0 { -1 } else { 0 }
}

/// For each 8-bit ADDR_X lane mask, the lanes of its set bits in order (the rest zero): the
/// permutation that packs those lanes to the front.
static COMPACT: [[u32; LANES]; 256] = {
    let mut table = [[0; LANES]; 256];
    let mut mask = 0;
    while mask < 256 {
        let (mut lane, mut next) = (0, 0);
        while lane < LANES {
            if mask >> lane & 1 != 0 {
                table[mask][next] = lane as u32;
                next += 1;
            }
            lane += 1;
        }
        mask += 1;
    }
    table
};

/// The prefix maximum of eight unsigned 16-bit lanes: lane i gets the maximum of lanes 0..=i.
#[inline]
#[target_feature(enable = "avx2")]
fn prefix_max(keys: __m128i) -> __m128i {
    let k = _mm_max_epu16(keys, _mm_slli_si128::<2>(keys));
    let k = _mm_max_epu16(k, _mm_slli_si128::<4>(k));
    _mm_max_epu16(k, _mm_slli_si128::<8>(k))
}

#[target_feature(enable = "avx2")]
fn run_blocks(hot: &mut Hot, words: &[u8], scratch: &mut Scratch) -> usize {
    let rare_table = _mm_setr_epi8(
        rare_byte(0),
        rare_byte(1),
        rare_byte(2),
        rare_byte(3),
        rare_byte(4),
        rare_byte(5),
        rare_byte(6),
        rare_byte(7),
        rare_byte(8),
        rare_byte(9),
        rare_byte(10),
        rare_byte(11),
        rare_byte(12),
        rare_byte(13),
        rare_byte(14),
        rare_byte(15),
    );
    // Lane bits above the 12-bit payload: lane i is i + 1, so a set lane beats the carry.
    let lane_keys = _mm_setr_epi16(
        0x1000,
        0x2000,
        0x3000,
        0x4000,
        0x5000,
        0x6000,
        0x7000,
        0x8000_u16 as i16,
    );
    // A shuffle that copies lane 7 (bytes 14 and 15) to every lane.
    let last_lane = _mm_set1_epi16(0x0F0E);
    let payload_mask = _mm_set1_epi16(0x0FFF);
    let y_mask = _mm_set1_epi16(0x07FF);
    let (kind_x, kind_y) = (_mm_set1_epi16(ADDR_X as i16), _mm_set1_epi16(ADDR_Y as i16));
    let (kind_low, kind_high) = (
        _mm_set1_epi16(TIME_LOW as i16),
        _mm_set1_epi16(TIME_HIGH as i16),
    );

    let mut y = _mm_set1_epi16(hot.y as i16);
    let mut low = _mm_set1_epi16(hot.time_low as i16);
    let high = _mm_set1_epi16(hot.time_high as i16);
    let high_bits = _mm256_set1_epi32((u32::from(hot.time_high) << 12) as i32);
    let mut n = hot.n;
    let (blocks, _) = words.as_chunks::<{ 2 * LANES }>();
    let mut consumed = 0;
    for block in blocks {
        // SAFETY: `block` is 16 bytes; the load is unaligned.
        let w = unsafe { _mm_loadu_si128(block.as_ptr().cast()) };
        let kind = _mm_srli_epi16::<12>(w);
        let payload = _mm_and_si128(w, payload_mask);
        // The high byte of each lane indexes entry 0 (ADDR_Y, not rare), so only low bytes count.
        let rare = _mm_shuffle_epi8(rare_table, kind);
        let new_high = _mm_andnot_si128(
            _mm_cmpeq_epi16(payload, high),
            _mm_cmpeq_epi16(kind, kind_high),
        );
        if _mm_movemask_epi8(_mm_or_si128(rare, new_high)) != 0 {
            break;
        }
        let keyed = _mm_or_si128(payload, lane_keys);
        let y_scan = prefix_max(_mm_and_si128(_mm_cmpeq_epi16(kind, kind_y), keyed));
        let low_scan = prefix_max(_mm_and_si128(_mm_cmpeq_epi16(kind, kind_low), keyed));
        let y_lanes = _mm_and_si128(_mm_max_epu16(y_scan, y), y_mask);
        let low_lanes = _mm_and_si128(_mm_max_epu16(low_scan, low), payload_mask);
        y = _mm_and_si128(
            _mm_max_epu16(_mm_shuffle_epi8(y_scan, last_lane), y),
            y_mask,
        );
        low = _mm_and_si128(
            _mm_max_epu16(_mm_shuffle_epi8(low_scan, last_lane), low),
            payload_mask,
        );

        let packed = _mm256_or_si256(
            _mm256_cvtepu16_epi32(payload),
            _mm256_slli_epi32::<16>(_mm256_cvtepu16_epi32(y_lanes)),
        );
        let times = _mm256_or_si256(_mm256_cvtepu16_epi32(low_lanes), high_bits);
        let is_x = _mm_cmpeq_epi16(kind, kind_x);
        let mask = _mm_movemask_epi8(_mm_packs_epi16(is_x, _mm_setzero_si128())) as usize;
        // SAFETY: each table row is 8 u32, 32 bytes; the load is unaligned.
        let order = unsafe { _mm256_loadu_si256(COMPACT[mask & 0xFF].as_ptr().cast()) };
        let packed = _mm256_permutevar8x32_epi32(packed, order);
        let times = _mm256_permutevar8x32_epi32(times, order);
        debug_assert!(n + LANES <= SCRATCH_SLOTS, "flush rule broken");
        let packed_slots = &mut scratch.packed[n..n + LANES];
        // SAFETY: `packed_slots` is 8 u32, 32 writable bytes; the store is unaligned.
        unsafe { _mm256_storeu_si256(packed_slots.as_mut_ptr().cast(), packed) };
        let time_slots = &mut scratch.t[n..n + LANES];
        // SAFETY: `time_slots` is 8 u32, 32 writable bytes; the store is unaligned.
        unsafe { _mm256_storeu_si256(time_slots.as_mut_ptr().cast(), times) };
        n += mask.count_ones() as usize;
        consumed += LANES;
    }
    hot.y = _mm_extract_epi16::<0>(y) as u16;
    hot.time_low = _mm_extract_epi16::<0>(low) as u16;
    hot.n = n;
    consumed
}
