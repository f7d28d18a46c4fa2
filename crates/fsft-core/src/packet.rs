//! Event packets: a borrowed structure-of-arrays view, and the owned buffer it usually borrows.
//!
//! The tracker consumes [`EventPacket`]s without copying: four parallel columns (x, y, time,
//! polarity) and the time window the packet stands for. A window may hold no events (a quiet
//! sky): time still advances, and the tracker's filter still predicts.
//!
//! Ordering: events are expected in non-decreasing time, as cameras emit them; small backward
//! steps (EVT 3.0 repeats TIME_HIGH and may step TIME_LOW back a few µs) are tolerated by every
//! consumer, so they are not checked here.

use crate::error::PacketError;
use crate::event::{Event, Polarity};

/// A borrowed packet of events: parallel columns plus the window `[start, end)` in µs.
///
/// Built once at the boundary by [`EventPacket::new`], which checks the column lengths; after that
/// every consumer may index the columns together without further checks.
#[derive(Clone, Copy, Debug)]
pub struct EventPacket<'a> {
    x: &'a [u16],
    y: &'a [u16],
    timestamp_micros: &'a [i64],
    polarity: &'a [u8],
    start_micros: i64,
    end_micros: i64,
}

impl<'a> EventPacket<'a> {
    /// A packet over the window `[start_micros, end_micros)`.
    ///
    /// `polarity` holds one byte per event, `0` for OFF and anything else for ON.
    ///
    /// # Errors
    /// [`PacketError::LengthMismatch`] when the columns differ in length,
    /// [`PacketError::WindowReversed`] when `end_micros < start_micros`.
    ///
    /// # Examples
    /// ```
    /// use fsft_core::{EventPacket, PacketError};
    ///
    /// let (x, y, t, p) = ([10u16, 11], [20u16, 20], [100i64, 140], [1u8, 0]);
    /// let packet = EventPacket::new(&x, &y, &t, &p, 0, 1_000)?;
    /// assert_eq!((packet.len(), packet.end_micros()), (2, 1_000));
    ///
    /// let short = EventPacket::new(&x, &y[..1], &t, &p, 0, 1_000);
    /// assert!(matches!(short, Err(PacketError::LengthMismatch { .. })));
    /// # Ok::<(), PacketError>(())
    /// ```
    pub fn new(
        x: &'a [u16],
        y: &'a [u16],
        timestamp_micros: &'a [i64],
        polarity: &'a [u8],
        start_micros: i64,
        end_micros: i64,
    ) -> Result<Self, PacketError> {
        let n = x.len();
        if y.len() != n || timestamp_micros.len() != n || polarity.len() != n {
            return Err(PacketError::LengthMismatch {
                x: n,
                y: y.len(),
                t: timestamp_micros.len(),
                p: polarity.len(),
            });
        }
        if end_micros < start_micros {
            return Err(PacketError::WindowReversed {
                start_micros,
                end_micros,
            });
        }
        Ok(Self {
            x,
            y,
            timestamp_micros,
            polarity,
            start_micros,
            end_micros,
        })
    }

    /// A packet whose window runs from its first to just past its last event (`[t0, tn + 1)`), or
    /// the empty window `[0, 0)` when there are no events.
    ///
    /// # Errors
    /// [`PacketError::LengthMismatch`] when the columns differ in length.
    pub fn spanning(
        x: &'a [u16],
        y: &'a [u16],
        timestamp_micros: &'a [i64],
        polarity: &'a [u8],
    ) -> Result<Self, PacketError> {
        let (start, end) = match (timestamp_micros.first(), timestamp_micros.last()) {
            (Some(&a), Some(&b)) => (a.min(b), a.max(b) + 1),
            _ => (0, 0),
        };
        Self::new(x, y, timestamp_micros, polarity, start, end)
    }

    /// Number of events.
    #[must_use]
    #[inline]
    pub fn len(&self) -> usize {
        self.x.len()
    }

    /// Whether the packet holds no events.
    #[must_use]
    #[inline]
    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }

    /// Column of x coordinates, sensor pixels.
    #[must_use]
    #[inline]
    pub fn x(&self) -> &'a [u16] {
        self.x
    }

    /// Column of y coordinates, sensor pixels.
    #[must_use]
    #[inline]
    pub fn y(&self) -> &'a [u16] {
        self.y
    }

    /// Column of timestamps, µs.
    #[must_use]
    #[inline]
    pub fn timestamp_micros(&self) -> &'a [i64] {
        self.timestamp_micros
    }

    /// Column of polarity bytes (`0` OFF, otherwise ON).
    #[must_use]
    #[inline]
    pub fn polarity(&self) -> &'a [u8] {
        self.polarity
    }

    /// Start of the window the packet covers, µs (inclusive).
    #[must_use]
    #[inline]
    pub fn start_micros(&self) -> i64 {
        self.start_micros
    }

    /// End of the window the packet covers, µs (exclusive).
    #[must_use]
    #[inline]
    pub fn end_micros(&self) -> i64 {
        self.end_micros
    }

    /// Event `i`.
    ///
    /// # Panics
    /// When `i >= self.len()`.
    #[must_use]
    #[inline]
    pub fn event(&self, i: usize) -> Event {
        Event {
            x: self.x[i],
            y: self.y[i],
            timestamp_micros: self.timestamp_micros[i],
            polarity: Polarity::from_byte(self.polarity[i]),
        }
    }

    /// The events one by one.
    #[must_use]
    pub fn iter(&self) -> impl ExactSizeIterator<Item = Event> + 'a {
        let packet = *self;
        (0..packet.len()).map(move |i| packet.event(i))
    }
}

/// An owned, growable structure-of-arrays event store, reused across reads.
///
/// Readers append into it; [`EventBuffer::clear`] keeps the capacity, so a loop that clears and
/// refills it stops allocating once it has seen its largest batch.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct EventBuffer {
    /// x coordinates, sensor pixels.
    pub x: Vec<u16>,
    /// y coordinates, sensor pixels.
    pub y: Vec<u16>,
    /// Timestamps, µs.
    pub timestamp_micros: Vec<i64>,
    /// Polarity bytes, `0` OFF and `1` ON.
    pub polarity: Vec<u8>,
}

impl EventBuffer {
    /// An empty buffer with room for `capacity` events.
    #[must_use]
    pub fn with_capacity(capacity: usize) -> Self {
        Self {
            x: Vec::with_capacity(capacity),
            y: Vec::with_capacity(capacity),
            timestamp_micros: Vec::with_capacity(capacity),
            polarity: Vec::with_capacity(capacity),
        }
    }

    /// Number of events held.
    #[must_use]
    #[inline]
    pub fn len(&self) -> usize {
        self.x.len()
    }

    /// Whether no events are held.
    #[must_use]
    #[inline]
    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }

    /// Removes every event, keeping the capacity.
    pub fn clear(&mut self) {
        self.x.clear();
        self.y.clear();
        self.timestamp_micros.clear();
        self.polarity.clear();
    }

    /// Reserves room for `additional` more events.
    pub fn reserve(&mut self, additional: usize) {
        self.x.reserve(additional);
        self.y.reserve(additional);
        self.timestamp_micros.reserve(additional);
        self.polarity.reserve(additional);
    }

    /// Appends one event given by its fields.
    #[inline]
    pub fn push_raw(&mut self, x: u16, y: u16, timestamp_micros: i64, polarity: u8) {
        self.x.push(x);
        self.y.push(y);
        self.timestamp_micros.push(timestamp_micros);
        self.polarity.push(polarity);
    }

    /// Appends one event.
    #[inline]
    pub fn push(&mut self, event: Event) {
        self.push_raw(
            event.x,
            event.y,
            event.timestamp_micros,
            event.polarity.as_byte(),
        );
    }

    /// Appends events `range` of `other`.
    ///
    /// # Panics
    /// When `range` is out of bounds of `other`.
    pub fn extend_from_range(&mut self, other: &EventBuffer, range: std::ops::Range<usize>) {
        self.x.extend_from_slice(&other.x[range.clone()]);
        self.y.extend_from_slice(&other.y[range.clone()]);
        self.timestamp_micros
            .extend_from_slice(&other.timestamp_micros[range.clone()]);
        self.polarity.extend_from_slice(&other.polarity[range]);
    }

    /// Drops the first `n` events, moving the rest to the front (no allocation).
    pub fn drain_front(&mut self, n: usize) {
        let n = n.min(self.len());
        self.x.drain(..n);
        self.y.drain(..n);
        self.timestamp_micros.drain(..n);
        self.polarity.drain(..n);
    }

    /// Keeps the first `n` events.
    pub fn truncate(&mut self, n: usize) {
        self.x.truncate(n);
        self.y.truncate(n);
        self.timestamp_micros.truncate(n);
        self.polarity.truncate(n);
    }

    /// Event `i`.
    ///
    /// # Panics
    /// When `i >= self.len()`.
    #[must_use]
    pub fn event(&self, i: usize) -> Event {
        Event {
            x: self.x[i],
            y: self.y[i],
            timestamp_micros: self.timestamp_micros[i],
            polarity: Polarity::from_byte(self.polarity[i]),
        }
    }

    /// A packet over events `range`, with the window `[start_micros, end_micros)`.
    ///
    /// # Panics
    /// When `range` is out of bounds or the window is reversed (caller bugs: the columns of an
    /// `EventBuffer` always have equal lengths).
    #[must_use]
    pub fn packet(
        &self,
        range: std::ops::Range<usize>,
        start_micros: i64,
        end_micros: i64,
    ) -> EventPacket<'_> {
        assert!(end_micros >= start_micros, "packet window reversed");
        EventPacket {
            x: &self.x[range.clone()],
            y: &self.y[range.clone()],
            timestamp_micros: &self.timestamp_micros[range.clone()],
            polarity: &self.polarity[range],
            start_micros,
            end_micros,
        }
    }

    /// A packet over every event held, spanning first to last event.
    #[must_use]
    pub fn as_packet(&self) -> EventPacket<'_> {
        self.spanning(0..self.len())
    }

    /// The events in consecutive chunks of `n` (the last may hold fewer; `n = 0` counts as 1),
    /// each spanning its own first to last event: what a camera driver hands a streaming
    /// consumer.
    pub fn chunks(&self, n: usize) -> impl Iterator<Item = EventPacket<'_>> {
        let n = n.max(1);
        (0..self.len())
            .step_by(n)
            .map(move |i| self.spanning(i..(i + n).min(self.len())))
    }

    /// The packet of `range`, spanning its first to last event (empty: `[0, 0)`).
    fn spanning(&self, range: std::ops::Range<usize>) -> EventPacket<'_> {
        let ts = &self.timestamp_micros[range.clone()];
        let (start, end) = match (ts.first(), ts.last()) {
            (Some(&a), Some(&b)) => (a.min(b), a.max(b) + 1),
            _ => (0, 0),
        };
        self.packet(range, start, end)
    }
}

/// Window `k` of packets at `hz` from `origin_micros`: `[origin + ⌊k·10⁶/hz⌋, origin +
/// ⌊(k+1)·10⁶/hz⌋)`. The one definition of rate packets: [`RatePackets`] and `aeuav-io`'s
/// packetizer both cut with it, so a recording cut in memory and one cut while streaming give
/// the same packets.
#[must_use]
pub fn rate_window(origin_micros: i64, hz: f64, k: u64) -> (i64, i64) {
    let at = |k: u64| origin_micros + (k as f64 * 1e6 / hz).floor() as i64;
    (at(k), at(k + 1))
}

/// The window starts of [`rate_window`] from `origin_micros` up to `end_micros` (inclusive):
/// `origin + ⌊k·10⁶/hz⌋` for `k = 0, 1, …` (empty for a rate that is not positive and finite).
/// Frame-level ground truth and the evaluator's frame grid are these times, so truth at 120 Hz
/// falls on the boundaries of 120 Hz packets cut from the same origin.
pub fn rate_times(origin_micros: i64, end_micros: i64, hz: f64) -> impl Iterator<Item = i64> {
    let last = if hz.is_finite() && hz > 0.0 && end_micros >= origin_micros {
        // One past the last whole window: the times are floored, so window k can start at
        // `end` while k / hz is a hair beyond it.
        ((end_micros - origin_micros) as f64 * hz * 1e-6).ceil() as u64 + 1
    } else {
        0
    };
    (0..last)
        .map(move |k| rate_window(origin_micros, hz, k).0)
        .take_while(move |&t| t <= end_micros)
}

impl EventBuffer {
    /// The events cut into windows of `1/hz` seconds from `start_micros` until `end_micros`
    /// (exclusive), as [`EventPacket::packets_at_rate`] does.
    #[must_use]
    pub fn packets_at_rate(&self, hz: f64, start_micros: i64, end_micros: i64) -> RatePackets<'_> {
        self.packet(0..self.len(), start_micros, end_micros)
            .packets_at_rate(hz, start_micros, end_micros)
    }
}

impl<'a> EventPacket<'a> {
    /// This packet's events cut into windows of `1/hz` seconds from `start_micros` until
    /// `end_micros` (exclusive), window `k` being [`rate_window`]`(start_micros, hz, k)`.
    /// Events must be in time order; windows with no events are yielded too. Nothing allocates.
    #[must_use]
    pub fn packets_at_rate(&self, hz: f64, start_micros: i64, end_micros: i64) -> RatePackets<'a> {
        RatePackets {
            events: *self,
            hz,
            start_micros,
            end_micros,
            k: 0,
            next: 0,
        }
    }
}

/// Iterator of [`EventPacket::packets_at_rate`].
#[derive(Clone, Debug)]
pub struct RatePackets<'a> {
    events: EventPacket<'a>,
    hz: f64,
    start_micros: i64,
    end_micros: i64,
    k: u64,
    next: usize,
}

impl<'a> Iterator for RatePackets<'a> {
    type Item = EventPacket<'a>;

    fn next(&mut self) -> Option<EventPacket<'a>> {
        if !(self.hz.is_finite() && self.hz > 0.0) {
            return None;
        }
        let (t0, t1) = rate_window(self.start_micros, self.hz, self.k);
        if t0 >= self.end_micros {
            return None;
        }
        let e = &self.events;
        let rest = &e.timestamp_micros[self.next..];
        let end = self.next + rest.partition_point(|&t| t < t1);
        let range = self.next..end;
        let packet = EventPacket {
            x: &e.x[range.clone()],
            y: &e.y[range.clone()],
            timestamp_micros: &e.timestamp_micros[range.clone()],
            polarity: &e.polarity[range],
            start_micros: t0,
            end_micros: t1.max(t0),
        };
        self.next = end;
        self.k += 1;
        Some(packet)
    }
}

impl FromIterator<Event> for EventBuffer {
    fn from_iter<I: IntoIterator<Item = Event>>(iter: I) -> Self {
        let mut buffer = Self::default();
        for event in iter {
            buffer.push(event);
        }
        buffer
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mismatched_columns_rejected() {
        let err = EventPacket::new(&[1, 2], &[1], &[0, 1], &[0, 1], 0, 2).unwrap_err();
        assert_eq!(
            err,
            PacketError::LengthMismatch {
                x: 2,
                y: 1,
                t: 2,
                p: 2
            }
        );
    }

    #[test]
    fn reversed_window_rejected() {
        let err = EventPacket::new(&[], &[], &[], &[], 5, 4).unwrap_err();
        assert!(matches!(err, PacketError::WindowReversed { .. }));
    }

    #[test]
    fn rate_packets_partition_the_events() {
        let events: EventBuffer = [0i64, 10, 999, 1000, 2500, 2999]
            .iter()
            .map(|&t| Event {
                x: 0,
                y: 0,
                timestamp_micros: t,
                polarity: Polarity::On,
            })
            .collect();
        let packets: Vec<(i64, i64, usize)> = events
            .packets_at_rate(1000.0, 0, 3000)
            .map(|p| (p.start_micros(), p.end_micros(), p.len()))
            .collect();
        assert_eq!(
            packets,
            vec![(0, 1000, 3), (1000, 2000, 1), (2000, 3000, 2)]
        );
    }

    #[test]
    fn buffer_views_and_drains_without_losing_order() {
        let mut buffer = EventBuffer::default();
        for i in 0..10u16 {
            buffer.push_raw(i, i * 2, i64::from(i) * 100, u8::from(i % 2 == 0));
        }
        let packet = buffer.packet(2..5, 200, 500);
        assert_eq!(packet.x(), &[2, 3, 4]);
        assert_eq!(packet.event(1).polarity, Polarity::Off);
        buffer.drain_front(7);
        assert_eq!(buffer.x, vec![7, 8, 9]);
        assert_eq!(buffer.as_packet().start_micros(), 700);
        assert_eq!(buffer.as_packet().end_micros(), 901);
    }

    #[test]
    fn chunks_cover_every_event_once_each_spanning_its_own_times() {
        let mut buffer = EventBuffer::default();
        for i in 0..10u16 {
            buffer.push_raw(i, 0, i64::from(i) * 100, 1);
        }
        let chunks: Vec<(Vec<u16>, i64, i64)> = buffer
            .chunks(4)
            .map(|p| (p.x().to_vec(), p.start_micros(), p.end_micros()))
            .collect();
        assert_eq!(
            chunks,
            vec![
                (vec![0, 1, 2, 3], 0, 301),
                (vec![4, 5, 6, 7], 400, 701),
                (vec![8, 9], 800, 901)
            ]
        );
        assert_eq!(buffer.chunks(0).count(), 10, "0 counts as 1");
        assert_eq!(EventBuffer::default().chunks(3).count(), 0);
    }
}
