//! Cuts any event stream into tracker packets: fixed-duration windows aligned to a start time, or
//! fixed event counts.
//!
//! Packets are [`EventPacket`] views into one staging buffer that is compacted and refilled in
//! place, so once the buffer has grown to its working size no packet allocates.
//!
//! Duration packets: packet `k` covers `[t0 + ⌊k·10⁶/hz⌋, t0 + ⌊(k+1)·10⁶/hz⌋)` µs, so rates that
//! do not divide a second (120 Hz) do not drift. Windows with no events are still emitted (time
//! passes for the tracker's filter). An event that arrives after a later one (EVT 3.0's small
//! TIME_LOW steps back) joins the packet being cut, never an earlier one.
//!
//! Gaps are bounded work: after [`MAX_EMPTY_PACKETS_PER_GAP`] empty windows in a row the
//! packetizer jumps, in one step, to the window holding the next event, so a timestamp that
//! leaps by hours or years (a corrupt file) costs no more than a short gap. The windows skipped
//! are counted ([`Packetizer::skipped_packets`]); the next packet starts where its window does,
//! so the tracker sees the time pass as after any real gap.

use fsft_core::{EventBuffer, EventPacket};

use crate::error::{Error, ErrorKind, Result};
use std::ops::DerefMut;

use crate::source::{EventSource, Trigger};

/// Empty rate packets emitted for one gap before the packetizer jumps to the next event's
/// window. Well above the tracker's default `fast_path.lost_after_packets` (60), so a long gap
/// still takes the tracker through coasting to lost as a real one does; small enough that a
/// corrupt time costs microseconds.
pub const MAX_EMPTY_PACKETS_PER_GAP: u64 = 256;

/// How packets are cut.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum PacketSpan {
    /// Windows of `1/hz` seconds.
    Rate {
        /// Packets per second of sensor time (30, 60, 120, 200, ...).
        hz: f64,
        /// Start of window 0, µs; `None` takes the first event's time.
        start_micros: Option<i64>,
    },
    /// Packets of this many events (the last may hold fewer).
    Count(usize),
}

impl PacketSpan {
    /// Windows at `hz`, starting at the first event.
    #[must_use]
    pub fn rate(hz: f64) -> Self {
        Self::Rate {
            hz,
            start_micros: None,
        }
    }

    fn validate(self) -> Result<Self> {
        let bad = |detail: String| Err(Error::bare(ErrorKind::BadValue { detail }));
        match self {
            Self::Rate { hz, .. } if !(hz.is_finite() && hz > 0.0 && hz <= 1e6) => {
                bad(format!("packet rate {hz} Hz is not in (0, 1e6]"))
            }
            Self::Count(0) => bad("packets of 0 events".into()),
            _ => Ok(self),
        }
    }
}

/// Pulls chunks from a source and hands out packets. `S` is how it holds the source: borrowed
/// (`&mut dyn EventSource`) or owned (`Box<dyn EventSource>`, for callers that keep the
/// packetizer, such as the Python iterator).
pub struct Packetizer<S>
where
    S: DerefMut,
    S::Target: EventSource,
{
    source: S,
    span: PacketSpan,
    staging: EventBuffer,
    triggers: Vec<Trigger>,
    trigger_count: u64,
    /// Staging events before this index have been handed out.
    consumed: usize,
    index: u64,
    origin_micros: Option<i64>,
    exhausted: bool,
    /// Empty rate packets emitted in a row.
    empty_run: u64,
    /// Rate windows skipped over gaps.
    skipped: u64,
}

impl<S> Packetizer<S>
where
    S: DerefMut,
    S::Target: EventSource,
{
    /// A packetizer over `source`.
    ///
    /// # Errors
    /// A rate that is not positive and finite, or a count of zero.
    pub fn new(source: S, span: PacketSpan) -> Result<Self> {
        let span = span.validate()?;
        let origin_micros = match span {
            PacketSpan::Rate { start_micros, .. } => start_micros,
            PacketSpan::Count(_) => None,
        };
        Ok(Self {
            source,
            span,
            staging: EventBuffer::with_capacity(1 << 16),
            triggers: Vec::new(),
            trigger_count: 0,
            consumed: 0,
            index: 0,
            origin_micros,
            exhausted: false,
            empty_run: 0,
            skipped: 0,
        })
    }

    /// Trigger edges met so far (they are counted, not packetized).
    #[must_use]
    pub fn trigger_count(&self) -> u64 {
        self.trigger_count
    }

    /// Empty rate windows skipped, not emitted, over long gaps (see [`MAX_EMPTY_PACKETS_PER_GAP`]).
    #[must_use]
    pub fn skipped_packets(&self) -> u64 {
        self.skipped
    }

    /// The source being read.
    #[must_use]
    pub fn source(&self) -> &S::Target {
        &self.source
    }

    /// Reads one more chunk into the staging buffer; false once the source is exhausted.
    fn refill(&mut self) -> Result<bool> {
        if self.exhausted {
            return Ok(false);
        }
        if self.consumed > 0 {
            self.staging.drain_front(self.consumed);
            self.consumed = 0;
        }
        let more = self
            .source
            .read_chunk(&mut self.staging, &mut self.triggers)?;
        self.trigger_count += self.triggers.len() as u64;
        self.triggers.clear();
        if !more {
            self.exhausted = true;
        }
        Ok(more)
    }

    /// The next packet, or `None` at the end of the stream.
    ///
    /// # Errors
    /// Any fault of the source.
    pub fn next_packet(&mut self) -> Result<Option<EventPacket<'_>>> {
        match self.span {
            PacketSpan::Count(n) => {
                while self.staging.len() - self.consumed < n && self.refill()? {}
                let available = self.staging.len() - self.consumed;
                if available == 0 {
                    return Ok(None);
                }
                let range = self.consumed..self.consumed + available.min(n);
                self.consumed = range.end;
                let ts = &self.staging.timestamp_micros[range.clone()];
                let (first, last) = (ts[0], ts[ts.len() - 1]);
                Ok(Some(self.staging.packet(
                    range,
                    first.min(last),
                    first.max(last) + 1,
                )))
            }
            PacketSpan::Rate { hz, .. } => {
                if self.origin_micros.is_none() {
                    while self.staging.len() == self.consumed && self.refill()? {}
                    match self.staging.timestamp_micros.get(self.consumed) {
                        Some(&t) => self.origin_micros = Some(t),
                        None => return Ok(None),
                    }
                }
                let origin = self.origin_micros.unwrap_or_default();
                let (mut start, mut end) = fsft_core::packet::rate_window(origin, hz, self.index);
                // Make sure the staging buffer reaches past the window end (or the stream ends).
                while self
                    .staging
                    .timestamp_micros
                    .last()
                    .is_none_or(|&t| t < end)
                    && self.refill()?
                {}
                let tail = &self.staging.timestamp_micros[self.consumed..];
                if tail.is_empty() && self.exhausted {
                    return Ok(None);
                }
                match tail.first() {
                    Some(&next) if next >= end => {
                        self.empty_run += 1;
                        if self.empty_run > MAX_EMPTY_PACKETS_PER_GAP {
                            let k = window_of(origin, hz, next).max(self.index);
                            self.skipped += k - self.index;
                            self.index = k;
                            self.empty_run = 0;
                            (start, end) = fsft_core::packet::rate_window(origin, hz, k);
                        }
                    }
                    _ => self.empty_run = 0,
                }
                let count = tail.iter().position(|&t| t >= end).unwrap_or(tail.len());
                let range = self.consumed..self.consumed + count;
                self.consumed = range.end;
                self.index += 1;
                Ok(Some(self.staging.packet(range, start, end)))
            }
        }
    }
}

/// The index of the rate window holding `t_micros` (at or after `origin_micros`), in O(1).
fn window_of(origin_micros: i64, hz: f64, t_micros: i64) -> u64 {
    let mut k = ((t_micros - origin_micros).max(0) as f64 * hz * 1e-6).floor() as u64;
    // The float estimate can be one off either way of the floored boundaries.
    while k > 0 && fsft_core::packet::rate_window(origin_micros, hz, k).0 > t_micros {
        k -= 1;
    }
    while fsft_core::packet::rate_window(origin_micros, hz, k).1 <= t_micros {
        k += 1;
    }
    k
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::format::Format;
    use crate::source::StreamInfo;

    /// A source that hands out a fixed buffer in chunks of `chunk` events.
    struct Chunks {
        events: EventBuffer,
        chunk: usize,
        at: usize,
        info: StreamInfo,
    }

    impl EventSource for Chunks {
        fn info(&self) -> &StreamInfo {
            &self.info
        }
        fn read_chunk(&mut self, events: &mut EventBuffer, _: &mut Vec<Trigger>) -> Result<bool> {
            if self.at == self.events.len() {
                return Ok(false);
            }
            let end = (self.at + self.chunk).min(self.events.len());
            events.extend_from_range(&self.events, self.at..end);
            self.at = end;
            Ok(true)
        }
        fn bytes_read(&self) -> u64 {
            self.at as u64
        }
    }

    fn scene(times: &[i64]) -> EventBuffer {
        times
            .iter()
            .map(|&t| fsft_core::Event {
                x: 1,
                y: 2,
                timestamp_micros: t,
                polarity: fsft_core::Polarity::On,
            })
            .collect()
    }

    #[test]
    fn rate_windows_partition_the_stream_and_include_empty_ones() {
        let times: Vec<i64> = vec![100, 5000, 8000, 8433, 30_000, 30_001, 41_000];
        for chunk in [1, 2, 3, 100] {
            let mut source = Chunks {
                events: scene(&times),
                chunk,
                at: 0,
                info: StreamInfo::new(Format::Csv),
            };
            let mut packets = Packetizer::new(&mut source, PacketSpan::rate(120.0)).unwrap();
            let mut seen = Vec::new();
            let mut windows = Vec::new();
            while let Some(p) = packets.next_packet().unwrap() {
                seen.extend_from_slice(p.timestamp_micros());
                windows.push((p.start_micros(), p.end_micros(), p.len()));
                assert!(
                    p.timestamp_micros()
                        .iter()
                        .all(|&t| t >= p.start_micros() && t < p.end_micros())
                );
            }
            assert_eq!(seen, times, "chunk {chunk}");
            assert_eq!(windows[0], (100, 8433, 3));
            assert_eq!(windows[1], (8433, 16766, 1));
            assert_eq!(windows[2].2, 0, "an empty window is still a packet");
            assert_eq!(windows.len(), 5);
        }
    }

    #[test]
    fn a_gap_of_years_costs_a_bounded_number_of_empty_packets() {
        let year_micros = 365 * 24 * 3_600 * 1_000_000_i64;
        let times: Vec<i64> = vec![0, 10, year_micros, year_micros + 5, 3 * year_micros];
        let mut source = Chunks {
            events: scene(&times),
            chunk: 2,
            at: 0,
            info: StreamInfo::new(Format::Csv),
        };
        let mut packets = Packetizer::new(&mut source, PacketSpan::rate(1000.0)).unwrap();
        let (mut seen, mut empty, mut last_end) = (Vec::new(), 0u64, i64::MIN);
        while let Some(p) = packets.next_packet().unwrap() {
            assert!(p.start_micros() >= last_end, "windows stay in order");
            last_end = p.end_micros();
            seen.extend_from_slice(p.timestamp_micros());
            empty += u64::from(p.is_empty());
            assert!(
                p.timestamp_micros()
                    .iter()
                    .all(|&t| t >= p.start_micros() && t < p.end_micros())
            );
        }
        assert_eq!(seen, times);
        assert_eq!(empty, 2 * MAX_EMPTY_PACKETS_PER_GAP, "two gaps");
        let windows = 3 * year_micros as u64 / 1000 + 1;
        assert_eq!(packets.skipped_packets() + empty + 3, windows);
    }

    #[test]
    fn window_of_agrees_with_rate_window() {
        for hz in [120.0, 1000.0, 7.0, 333.3] {
            for t in [0, 1, 8333, 8334, 999_999, 10_000_000_007] {
                let k = window_of(5, hz, t + 5);
                let (start, end) = fsft_core::packet::rate_window(5, hz, k);
                assert!(start <= t + 5 && t + 5 < end, "hz {hz} t {t}");
            }
        }
    }

    #[test]
    fn count_packets_hold_n_events() {
        let times: Vec<i64> = (0..10).collect();
        let mut source = Chunks {
            events: scene(&times),
            chunk: 3,
            at: 0,
            info: StreamInfo::new(Format::Csv),
        };
        let mut packets = Packetizer::new(&mut source, PacketSpan::Count(4)).unwrap();
        let mut sizes = Vec::new();
        while let Some(p) = packets.next_packet().unwrap() {
            sizes.push(p.len());
        }
        assert_eq!(sizes, vec![4, 4, 2]);
    }

    #[test]
    fn bad_spans_rejected() {
        let mut source = Chunks {
            events: scene(&[]),
            chunk: 1,
            at: 0,
            info: StreamInfo::new(Format::Csv),
        };
        assert!(Packetizer::new(&mut source, PacketSpan::rate(f64::NAN)).is_err());
        assert!(Packetizer::new(&mut source, PacketSpan::rate(0.0)).is_err());
        assert!(Packetizer::new(&mut source, PacketSpan::Count(0)).is_err());
    }
}
