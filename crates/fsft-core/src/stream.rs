//! The streaming front for an autopilot: events arrive in whatever chunks the camera driver
//! delivers, the tracker runs once per packet period, and every estimate carries what a
//! controller needs (box, velocity, uncertainty, status, and the target's bearing in the camera
//! frame).
//!
//! The real-time contract is on [`StreamingTracker`].

use crate::camera::CameraIntrinsics;
use crate::config::TrackerConfig;
use crate::error::ConfigError;
use crate::estimate::Estimate;
use crate::geometry::{BoundingBox, SensorGeometry};
use crate::packet::{EventPacket, rate_window};
use crate::tracker::Tracker;

/// What to drop when a packet is full.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "kebab-case"))]
pub enum Overflow {
    /// Keep the newest events: the oldest of the packet are overwritten.
    #[default]
    DropOldest,
    /// Keep every second event so far, then every second of the rest (and so on): the whole
    /// packet's time span stays represented, thinned.
    Subsample,
}

/// How the stream is cut and bounded.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default))]
pub struct StreamConfig {
    /// Packets per second of sensor time, Hz. Default 120.
    pub packet_hz: f64,
    /// Most events one packet holds. Default 2¹⁸ (about 31 Mev/s at 120 Hz).
    pub max_events_per_packet: usize,
    /// What to drop beyond that. Default [`Overflow::DropOldest`].
    pub overflow: Overflow,
    /// The camera, for bearings. Default [`CameraIntrinsics::EVK4_HD_12MM`].
    pub camera: CameraIntrinsics,
    /// Run the slow pathway's activation in the two calls after the one that closed its packet,
    /// half in each, so that one call does a packet or half an activation, not both. The packet's estimate is then the
    /// fast pathway's, and an activation that corrects the state emits the corrected estimate
    /// of the same packet (same time) when it runs.
    /// Default true; false runs [`Tracker::process`], one estimate per packet.
    pub defer_correction: bool,
}

impl Default for StreamConfig {
    fn default() -> Self {
        Self {
            packet_hz: 120.0,
            max_events_per_packet: 1 << 18,
            overflow: Overflow::DropOldest,
            camera: CameraIntrinsics::EVK4_HD_12MM,
            defer_correction: true,
        }
    }
}

impl StreamConfig {
    /// Checks every value.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let range = |name, value: f64, min, max| {
            if value.is_finite() && (min..=max).contains(&value) {
                Ok(())
            } else {
                Err(ConfigError::OutOfRange {
                    name,
                    value,
                    min,
                    max,
                })
            }
        };
        range("stream.packet_hz", self.packet_hz, 1.0, 100_000.0)?;
        range(
            "stream.max_events_per_packet",
            self.max_events_per_packet as f64,
            16.0,
            1e8,
        )?;
        range("stream.camera.focal_px", self.camera.focal_px, 1.0, 1e6)?;
        range(
            "stream.camera.principal_px.0",
            self.camera.principal_px.0,
            -1e5,
            1e5,
        )?;
        range(
            "stream.camera.principal_px.1",
            self.camera.principal_px.1,
            -1e5,
            1e5,
        )
    }
}

/// An estimate for control.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ControlEstimate {
    /// The tracker's estimate: time (end of the packet), box, velocity (px/s), confidence,
    /// status.
    pub estimate: Estimate,
    /// Position uncertainty per axis, px (the Kalman covariance; NaN without the filter).
    pub position_std_px: f32,
    /// Azimuth of the box centre, rad, positive right.
    pub azimuth_rad: f32,
    /// Elevation of the box centre, rad, positive up.
    pub elevation_rad: f32,
    /// Azimuth rate, rad/s.
    pub azimuth_rate_rad_per_s: f32,
    /// Elevation rate, rad/s.
    pub elevation_rate_rad_per_s: f32,
}

/// What the stream saw, counted since construction.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct StreamStats {
    /// Events in the packets the tracker got (or the open one).
    pub accepted: u64,
    /// Events earlier than the last accepted one, dropped.
    pub out_of_order: u64,
    /// Events earlier than the open packet, dropped.
    pub too_old: u64,
    /// Events outside the sensor, dropped.
    pub outside_sensor: u64,
    /// Events dropped because a packet was full.
    pub overflow_dropped: u64,
    /// Packets processed.
    pub packets: u64,
    /// Of which empty.
    pub empty_packets: u64,
}

/// The tracker behind a streaming front.
///
/// # Real-time contract
/// - [`StreamingTracker::new`] allocates everything (the tracker's buffers and one packet of
///   [`StreamConfig::max_events_per_packet`] events); [`push`](StreamingTracker::push),
///   [`poll`](StreamingTracker::poll) and [`reset`](StreamingTracker::reset) never allocate and
///   never panic, whatever the input.
/// - Events must come in time order. An event earlier than the last accepted one is dropped and
///   counted ([`StreamStats::out_of_order`]); so is one earlier than the open packet (after a
///   `poll` closed it: [`StreamStats::too_old`]) and one outside the sensor
///   ([`StreamStats::outside_sensor`]).
/// - A packet holds at most `max_events_per_packet` events; beyond that [`Overflow`] says what
///   is dropped (counted in [`StreamStats::overflow_dropped`]). The tracker's work per packet is
///   linear in its events plus a fixed part, so this bounds the time of one packet; a call that
///   closes `n` packet periods does `n` packets' work (a chunk spanning a long gap closes the
///   empty periods in between, each cheap).
/// - The slow pathway's activation (every `slow_path.interval_packets` packets) runs in the two
///   calls after the one that closed its packet, half in each
///   ([`StreamConfig::defer_correction`], on by default), so a call pays for a packet's fast
///   step or half an activation, rather than both; a packet that closes first runs what is
///   left. When the activation corrects the state it emits that packet's estimate again,
///   corrected, at the same time; the state the next packet starts from is the one
///   [`Tracker::process`] leaves.
/// - Packet windows are `origin + ⌊k·10⁶/hz⌋` (the first event's time is the origin), the same
///   windows as `EventBuffer::packets_at_rate` and the file packetizer, so the estimates do not
///   depend on how the events were chunked.
///
/// # Examples
/// Events in 1 ms chunks as a driver would deliver them, then a clock tick past the end:
/// ```
/// use fsft_core::synthetic::MovingSquare;
/// use fsft_core::{EventBuffer, StreamConfig, StreamingTracker, TrackerConfig};
///
/// let scene = MovingSquare::default();
/// let mut events = EventBuffer::default();
/// scene.render(300_000, &mut events);
/// let mut stream = StreamingTracker::new(
///     TrackerConfig::default(),
///     StreamConfig::default(), // 120 Hz packets
///     scene.sensor,
///     scene.truth_at(0),
/// )?;
/// let mut estimates = Vec::new();
/// for chunk in events.packets_at_rate(1_000.0, 0, 300_000) {
///     stream.push(&chunk, |e| estimates.push(*e));
/// }
/// stream.poll(400_000, |e| estimates.push(*e)); // closes the packets up to 0.4 s
/// let last = estimates.last().expect("estimates");
/// assert!(last.estimate.timestamp_micros <= 400_000);
/// assert!(last.position_std_px.is_finite());
/// # Ok::<(), fsft_core::ConfigError>(())
/// ```
pub struct StreamingTracker {
    tracker: Tracker,
    config: StreamConfig,
    sensor: SensorGeometry,
    x: Vec<u16>,
    y: Vec<u16>,
    t: Vec<i64>,
    p: Vec<u8>,
    len: usize,
    /// Oldest event in the ring (drop-oldest overflow).
    head: usize,
    /// Subsampling: keep one event in `stride`; `seen` counts events since it grew.
    stride: u64,
    seen: u64,
    origin: Option<i64>,
    window_index: u64,
    window: (i64, i64),
    last_accepted: i64,
    last: Option<ControlEstimate>,
    stats: StreamStats,
}

impl StreamingTracker {
    /// A tracker of `config` over `sensor` starting at `init`, cut as `stream` says. Allocates
    /// everything it will use.
    pub fn new(
        config: TrackerConfig,
        stream: StreamConfig,
        sensor: SensorGeometry,
        init: BoundingBox,
    ) -> Result<Self, ConfigError> {
        stream.validate()?;
        let tracker = Tracker::new(config, sensor, init)?;
        let n = stream.max_events_per_packet;
        Ok(Self {
            tracker,
            config: stream,
            sensor,
            x: vec![0; n],
            y: vec![0; n],
            t: vec![0; n],
            p: vec![0; n],
            len: 0,
            head: 0,
            stride: 1,
            seen: 0,
            origin: None,
            window_index: 0,
            window: (0, 0),
            last_accepted: i64::MIN,
            last: None,
            stats: StreamStats::default(),
        })
    }

    /// Restarts tracking from `init` (the buffers are reused; the stream's clock goes on).
    pub fn reset(&mut self, init: BoundingBox) -> Result<(), ConfigError> {
        self.tracker.reset(init)?;
        self.last = None;
        Ok(())
    }

    /// The stream's counters.
    #[must_use]
    pub fn stats(&self) -> StreamStats {
        self.stats
    }

    /// The last estimate emitted.
    #[must_use]
    pub fn last(&self) -> Option<&ControlEstimate> {
        self.last.as_ref()
    }

    /// The tracker.
    #[must_use]
    pub fn tracker(&self) -> &Tracker {
        &self.tracker
    }

    /// Events waiting in the open packet (at most `max_events_per_packet`).
    #[must_use]
    pub fn pending_events(&self) -> usize {
        self.len
    }

    /// The open packet window `[start, end)`, µs, once the stream has a clock.
    #[must_use]
    pub fn window(&self) -> Option<(i64, i64)> {
        self.origin.map(|_| self.window)
    }

    /// Takes a chunk of events (any size; columns of equal length, time-ordered), closing every
    /// packet period the chunk passes and calling `emit` with each estimate. Returns how many
    /// estimates were emitted.
    pub fn push(
        &mut self,
        chunk: &EventPacket<'_>,
        mut emit: impl FnMut(&ControlEstimate),
    ) -> usize {
        let (xs, ys, ts, ps) = (
            chunk.x(),
            chunk.y(),
            chunk.timestamp_micros(),
            chunk.polarity(),
        );
        let mut emitted = self.run_deferred(&mut emit, false);
        for i in 0..xs.len() {
            let (x, y, t) = (xs[i], ys[i], ts[i]);
            if !self.sensor.contains(x, y) {
                self.stats.outside_sensor += 1;
                continue;
            }
            if t < self.last_accepted {
                self.stats.out_of_order += 1;
                continue;
            }
            if self.origin.is_none() {
                self.start_clock(t);
            }
            if t < self.window.0 {
                self.stats.too_old += 1;
                continue;
            }
            while t >= self.window.1 {
                emitted += self.close_window(&mut emit);
            }
            self.last_accepted = t;
            self.append(x, y, t, u8::from(ps[i] != 0));
        }
        emitted
    }

    /// Closes every packet period that ends at or before `now_micros` (empty ones too: the
    /// tracker coasts), calling `emit` with each estimate. Before any event, `now_micros` starts
    /// the stream's clock. Returns how many estimates were emitted.
    pub fn poll(&mut self, now_micros: i64, mut emit: impl FnMut(&ControlEstimate)) -> usize {
        if self.origin.is_none() {
            self.start_clock(now_micros);
            return 0;
        }
        let mut emitted = self.run_deferred(&mut emit, false);
        while self.window.1 <= now_micros {
            emitted += self.close_window(&mut emit);
        }
        emitted
    }

    // Cold and out of line: inlined into `push`'s loop, LLVM speculates the window's two `floor`s
    // out of this branch onto every event, and without SSE4.1 each is a library call.
    #[cold]
    #[inline(never)]
    fn start_clock(&mut self, t: i64) {
        self.origin = Some(t);
        self.window_index = 0;
        self.window = rate_window(t, self.config.packet_hz, 0);
    }

    fn append(&mut self, x: u16, y: u16, t: i64, p: u8) {
        let capacity = self.x.len();
        match self.config.overflow {
            Overflow::DropOldest if self.len == capacity => {
                let k = self.head;
                (self.x[k], self.y[k], self.t[k], self.p[k]) = (x, y, t, p);
                self.head = (self.head + 1) % capacity;
                // The new event replaces the oldest: one more dropped, as many kept.
                self.stats.overflow_dropped += 1;
                return;
            }
            Overflow::Subsample => {
                self.seen += 1;
                if !self.seen.is_multiple_of(self.stride) {
                    self.stats.overflow_dropped += 1;
                    return;
                }
                if self.len == capacity {
                    // Keep every second event, then take one in twice as many.
                    let kept = self.len.div_ceil(2);
                    for j in 0..kept {
                        let src = 2 * j;
                        (self.x[j], self.y[j], self.t[j], self.p[j]) =
                            (self.x[src], self.y[src], self.t[src], self.p[src]);
                    }
                    self.stats.overflow_dropped += (self.len - kept) as u64;
                    self.stats.accepted -= (self.len - kept) as u64;
                    self.len = kept;
                    self.stride *= 2;
                    self.seen = 0;
                }
            }
            Overflow::DropOldest => {}
        }
        let k = self.len;
        (self.x[k], self.y[k], self.t[k], self.p[k]) = (x, y, t, p);
        self.len += 1;
        self.stats.accepted += 1;
    }

    /// Runs the next half of the activation the last closed packet left (`all`: what remains of
    /// it), emitting the corrected estimate if it corrected the state; returns the estimates
    /// emitted (0 or 1).
    fn run_deferred(&mut self, emit: &mut impl FnMut(&ControlEstimate), all: bool) -> usize {
        let corrected = if all {
            self.tracker.run_deferred()
        } else {
            self.tracker.run_deferred_half()
        };
        let Some(estimate) = corrected else {
            return 0;
        };
        let control = self.control(estimate);
        self.last = Some(control);
        emit(&control);
        1
    }

    /// Closes the open packet period; returns the estimates emitted (a deferred activation's
    /// correction first, then the packet's).
    fn close_window(&mut self, emit: &mut impl FnMut(&ControlEstimate)) -> usize {
        let emitted = self.run_deferred(emit, true);
        if self.head != 0 {
            // The ring wrapped (drop-oldest): make the packet contiguous and in time order.
            self.x.rotate_left(self.head);
            self.y.rotate_left(self.head);
            self.t.rotate_left(self.head);
            self.p.rotate_left(self.head);
            self.head = 0;
        }
        let n = self.len;
        let (start, end) = self.window;
        // Events are checked into the window as they arrive, so the packet is valid; were it
        // not, the estimate is the tracker's state marked lost rather than a panic.
        let estimate = if let Ok(packet) = EventPacket::new(
            &self.x[..n],
            &self.y[..n],
            &self.t[..n],
            &self.p[..n],
            start,
            end,
        ) {
            if self.config.defer_correction {
                self.tracker.process_deferred(&packet)
            } else {
                self.tracker.process(&packet)
            }
        } else {
            self.tracker
                .estimate(end, 0.0, crate::estimate::TrackStatus::Lost)
        };
        self.stats.packets += 1;
        self.stats.empty_packets += u64::from(n == 0);
        let control = self.control(estimate);
        self.last = Some(control);
        emit(&control);
        self.len = 0;
        self.stride = 1;
        self.seen = 0;
        self.window_index += 1;
        let origin = self.origin.unwrap_or(start);
        self.window = rate_window(origin, self.config.packet_hz, self.window_index);
        emitted + 1
    }

    fn control(&self, estimate: Estimate) -> ControlEstimate {
        let b = estimate.bbox;
        let camera = &self.config.camera;
        let centre = (f64::from(b.cx), f64::from(b.cy));
        let (az, el) = camera.bearing(centre.0, centre.1);
        let v = estimate.velocity_px_per_sec;
        let (daz, del) = camera.bearing_rate(centre, (f64::from(v.x), f64::from(v.y)));
        ControlEstimate {
            estimate,
            position_std_px: self.tracker.position_std_px(),
            azimuth_rad: az as f32,
            elevation_rad: el as f32,
            azimuth_rate_rad_per_s: daz as f32,
            elevation_rate_rad_per_s: del as f32,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::SensorGeometry;
    use crate::packet::EventBuffer;
    use crate::synthetic::MovingSquare;

    fn square_events() -> (EventBuffer, MovingSquare) {
        let square = MovingSquare::default();
        let mut events = EventBuffer::default();
        square.render(400_000, &mut events);
        (events, square)
    }

    fn run(
        events: &EventBuffer,
        square: &MovingSquare,
        chunk: usize,
        config: StreamConfig,
    ) -> (Vec<Estimate>, StreamStats) {
        let mut stream = StreamingTracker::new(
            TrackerConfig::default(),
            config,
            square.sensor,
            square.truth_at(0),
        )
        .expect("valid");
        let mut out = Vec::new();
        for packet in events.chunks(chunk) {
            stream.push(&packet, |e| out.push(e.estimate));
        }
        (out, stream.stats())
    }

    #[test]
    fn estimates_do_not_depend_on_the_chunking() {
        let (events, square) = square_events();
        let config = StreamConfig {
            camera: CameraIntrinsics {
                focal_px: 500.0,
                principal_px: (320.0, 240.0),
                ..CameraIntrinsics::EVK4_HD_12MM
            },
            ..StreamConfig::default()
        };
        let (whole, stats) = run(&events, &square, events.len(), config);
        assert!(whole.len() > 40, "{} estimates", whole.len());
        assert_eq!(stats.accepted, events.len() as u64);
        for chunk in [1, 7, 1000] {
            let (chunked, _) = run(&events, &square, chunk, config);
            assert_eq!(chunked, whole, "chunks of {chunk}");
        }
        // The same packets as cutting the recording at 120 Hz from its first event.
        let mut tracker = Tracker::new(TrackerConfig::default(), square.sensor, square.truth_at(0))
            .expect("valid");
        let t0 = events.timestamp_micros[0];
        let batch: Vec<Estimate> = events
            .packets_at_rate(120.0, t0, events.timestamp_micros[events.len() - 1] + 1)
            .map(|p| tracker.process(&p))
            .collect();
        // Deferred activations: a correction follows its packet's fast estimate, at the same
        // time; keeping the later of each pair gives the batch estimates.
        let corrections = whole
            .windows(2)
            .filter(|w| w[0].timestamp_micros == w[1].timestamp_micros)
            .count();
        assert!(corrections >= 3, "{corrections} corrections");
        let mut superseded = whole.clone();
        superseded.dedup_by(|later, earlier| {
            let same = later.timestamp_micros == earlier.timestamp_micros;
            if same {
                *earlier = *later;
            }
            same
        });
        assert_eq!(superseded, batch[..superseded.len()]);
        // Without deferral, one estimate per packet: the batch's, whatever the chunks.
        let direct = StreamConfig {
            defer_correction: false,
            ..config
        };
        for chunk in [7, events.len()] {
            let (chunked, _) = run(&events, &square, chunk, direct);
            assert_eq!(chunked, batch[..chunked.len()], "chunks of {chunk}");
        }
    }

    #[test]
    fn bad_events_are_dropped_and_counted() {
        let square = MovingSquare::default();
        let mut stream = StreamingTracker::new(
            TrackerConfig::default(),
            StreamConfig::default(),
            square.sensor,
            square.truth_at(0),
        )
        .expect("valid");
        let sensor = square.sensor;
        let (x, y, t, p) = (
            [5u16, sensor.width, 6, 7],
            [5u16, 5, sensor.height, 8],
            [1_000i64, 1_001, 1_002, 900],
            [1u8, 1, 0, 0],
        );
        let bad = EventPacket::spanning(&x, &y, &t, &p).expect("columns agree");
        stream.push(&bad, |_| {});
        let s = stream.stats();
        assert_eq!((s.accepted, s.outside_sensor, s.out_of_order), (1, 2, 1));
        // A poll far ahead closes the empty periods; an event from before them is too old.
        let n = stream.poll(1_000 + 100_000, |_| {});
        assert_eq!(n, 12);
        let late = EventPacket::spanning(&[9], &[9], &[50_000], &[1]).expect("one event");
        stream.push(&late, |_| {});
        let s = stream.stats();
        assert_eq!((s.too_old, s.out_of_order, s.accepted), (1, 1, 1));
        assert_eq!(s.empty_packets, 11);
    }

    #[test]
    fn full_packets_keep_their_bound_by_either_policy() {
        let (events, square) = square_events();
        for overflow in [Overflow::DropOldest, Overflow::Subsample] {
            let config = StreamConfig {
                max_events_per_packet: 64,
                overflow,
                ..StreamConfig::default()
            };
            let (estimates, stats) = run(&events, &square, 333, config);
            assert!(!estimates.is_empty());
            assert!(stats.overflow_dropped > 0, "{overflow:?}: {stats:?}");
            assert!(
                stats.accepted <= stats.packets * 64 + 64,
                "{overflow:?}: {stats:?}"
            );
            assert_eq!(
                stats.accepted + stats.overflow_dropped,
                events.len() as u64,
                "{overflow:?}: nothing lost uncounted"
            );
        }
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(32))]
        /// Random streams: coordinates in and out of the sensor, random gaps (to seconds),
        /// bursts, steps back in time, random chunks and polls. Nothing panics, the open packet
        /// stays within its capacity, and every event is counted once.
        #[test]
        fn random_streams_never_panic_and_stay_bounded(
            steps in proptest::collection::vec((0u16..700, 0u16..500, 0i64..3_000, 0u8..2, 0u8..20), 1..3000),
            chunk in 1usize..300,
            capacity in 16usize..256,
            subsample in proptest::bool::ANY,
        ) {
            let sensor = SensorGeometry { width: 640, height: 480 };
            let overflow = if subsample { Overflow::Subsample } else { Overflow::DropOldest };
            let config = StreamConfig { max_events_per_packet: capacity, overflow, ..StreamConfig::default() };
            let init = BoundingBox { cx: 320.0, cy: 240.0, w: 30.0, h: 30.0 };
            let mut stream = StreamingTracker::new(TrackerConfig::default(), config, sensor, init).expect("valid");
            let mut events = EventBuffer::default();
            let mut t = 1_000i64;
            for &(x, y, dt, p, kind) in &steps {
                t += match kind {
                    0 => dt * 1000,      // a gap of up to 3 s
                    1 => -dt,            // a step back
                    2..=9 => 0,          // a burst at one time
                    _ => dt / 100,
                };
                events.x.push(x);
                events.y.push(y);
                events.timestamp_micros.push(t);
                events.polarity.push(p);
            }
            let mut i = 0;
            while i < events.len() {
                let j = (i + chunk).min(events.len());
                let packet = EventPacket::new(&events.x[i..j], &events.y[i..j], &events.timestamp_micros[i..j], &events.polarity[i..j], i64::MIN, i64::MAX);
                if let Ok(packet) = packet {
                    stream.push(&packet, |e| { std::hint::black_box(e); });
                }
                proptest::prop_assert!(stream.pending_events() <= capacity);
                if j % 5 == 0 {
                    stream.poll(events.timestamp_micros[j - 1] + 2_000, |_| {});
                }
                i = j;
            }
            let s = stream.stats();
            proptest::prop_assert_eq!(s.accepted + s.overflow_dropped + s.out_of_order + s.too_old + s.outside_sensor, events.len() as u64);
        }
    }
}
