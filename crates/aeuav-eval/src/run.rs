//! The one loop that runs trackers over a recording, as `aeuav-cli track`, `bench` and `demo`
//! and pyfsft's `Tracker.track` do: packets from a [`PacketStream`] (a file's
//! [`Packetizer`] or events in memory cut at a rate), the observer's IMU fed ahead of each packet
//! ([`ImuInput`]), every tracker given the same packet, and the times the speed figures are made
//! of: each `process` call (Test FPS) and the reading and packetizing (the rest of Actual FPS;
//! see [`crate::report::Speed`]).
//!
//! It lives beside the evaluator because those timing rules are the evaluator's definitions;
//! the loop holds no policy of its own: what to do with a refused IMU sample is the feed's, what
//! to do with each estimate the [`Observer`]'s.

use std::convert::Infallible;
use std::ops::DerefMut;
use std::time::{Duration, Instant};

use aeuav_io::{EventSource, Packetizer};
use fsft_core::{Estimate, EventPacket, ImuRejected, ImuSample, RatePackets, Tracker};

use crate::results::SpeedRecord;

/// Packets handed out one at a time, each borrowing the stream until the next call.
pub trait PacketStream {
    /// What reading a packet can fail with.
    type Error;

    /// The next packet; `None` at the end.
    ///
    /// # Errors
    /// As the stream's source.
    fn next_packet(&mut self) -> Result<Option<EventPacket<'_>>, Self::Error>;

    /// Bytes of the source consumed so far, for progress bars (`None`: not a file).
    fn bytes_read(&self) -> Option<u64> {
        None
    }
}

impl<S> PacketStream for Packetizer<S>
where
    S: DerefMut,
    S::Target: EventSource,
{
    type Error = aeuav_io::Error;

    fn next_packet(&mut self) -> Result<Option<EventPacket<'_>>, Self::Error> {
        Packetizer::next_packet(self)
    }

    fn bytes_read(&self) -> Option<u64> {
        Some(self.source().bytes_read())
    }
}

impl PacketStream for RatePackets<'_> {
    type Error = Infallible;

    fn next_packet(&mut self) -> Result<Option<EventPacket<'_>>, Infallible> {
        Ok(self.next())
    }
}

/// The observer's IMU samples, handed to the trackers ahead of each packet.
pub trait ImuInput<E> {
    /// Pushes (through `push`, which gives every tracker the sample) the samples up to
    /// `end_micros` on the events' clock that have not been pushed yet.
    ///
    /// # Errors
    /// As the feed's source, or a refusal the feed does not take.
    fn feed_until(
        &mut self,
        end_micros: i64,
        push: &mut dyn FnMut(&ImuSample) -> Result<(), ImuRejected>,
    ) -> Result<(), E>;
}

/// One packet as the trackers saw it.
pub struct Step<'a, 'p> {
    /// The packet.
    pub packet: &'a EventPacket<'p>,
    /// The trackers, after the packet (their diagnostics are the packet's).
    pub trackers: &'a [Tracker],
    /// Each tracker's estimate for the packet.
    pub estimates: &'a [Estimate],
    /// Each tracker's time on the packet, ns.
    pub latencies_ns: &'a [u64],
}

/// What a caller does with each packet of a run.
pub trait Observer<E> {
    /// Called after every tracker has processed `step.packet`.
    ///
    /// # Errors
    /// The caller's own; it ends the run.
    fn packet(&mut self, step: &Step<'_, '_>) -> Result<(), E>;

    /// Called every [`PROGRESS_EVERY_PACKETS`] packets with the source's bytes read so far.
    fn progress(&mut self, bytes_read: u64) {
        let _ = bytes_read;
    }
}

/// Nothing to do per packet.
impl<E> Observer<E> for () {
    fn packet(&mut self, _: &Step<'_, '_>) -> Result<(), E> {
        Ok(())
    }
}

/// How often [`Observer::progress`] is called, packets.
pub const PROGRESS_EVERY_PACKETS: usize = 256;

/// One tracker's output over a run.
#[derive(Clone, Debug, Default)]
pub struct TrackerRun {
    /// One estimate per packet.
    pub estimates: Vec<Estimate>,
    /// The time of each packet's `process` call, ns.
    pub latencies_ns: Vec<u64>,
}

impl TrackerRun {
    /// Time inside `process`, seconds.
    #[must_use]
    pub fn busy_secs(&self) -> f64 {
        self.latencies_ns.iter().sum::<u64>() as f64 * 1e-9
    }

    /// Packets per second of tracker time (Test FPS).
    #[must_use]
    pub fn test_fps(&self) -> f64 {
        self.estimates.len() as f64 / self.busy_secs().max(1e-12)
    }
}

/// What a run did.
#[derive(Clone, Debug)]
pub struct RunOutcome {
    /// Per tracker, in the order given.
    pub trackers: Vec<TrackerRun>,
    /// Events in the packets.
    pub events: u64,
    /// Time spent reading and packetizing (inside [`PacketStream::next_packet`]).
    pub read: Duration,
    /// Time of the whole loop.
    pub wall: Duration,
}

impl RunOutcome {
    /// Tracker `i`'s speed record: Test FPS, Actual FPS (its tracker time plus the reading),
    /// packets.
    #[must_use]
    pub fn speed(&self, i: usize) -> SpeedRecord {
        let run = &self.trackers[i];
        let n = run.estimates.len() as f64;
        let busy_s = run.busy_secs();
        SpeedRecord {
            actual_fps: Some(n / (busy_s + self.read.as_secs_f64()).max(1e-12)),
            packets: Some(run.estimates.len() as u64),
            test_fps: Some(n / busy_s.max(1e-12)),
        }
    }
}

/// Runs `trackers` over every packet of `packets`: feeds `imu` up to each packet's end, gives
/// the packet to each tracker in turn (timing each call), then shows it to `observer`.
///
/// # Errors
/// The first error of the stream, the feed or the observer; the run stops there.
pub fn run_tracker<P, E>(
    packets: &mut P,
    trackers: &mut [Tracker],
    mut imu: Option<&mut dyn ImuInput<E>>,
    observer: &mut dyn Observer<E>,
) -> Result<RunOutcome, E>
where
    P: PacketStream + ?Sized,
    E: From<P::Error>,
{
    let mut runs = vec![TrackerRun::default(); trackers.len()];
    let mut estimates = Vec::with_capacity(trackers.len());
    let mut latencies_ns = Vec::with_capacity(trackers.len());
    let (mut events, mut read, mut count) = (0u64, Duration::ZERO, 0usize);
    let started = Instant::now();
    loop {
        let t0 = Instant::now();
        let packet = packets.next_packet()?;
        read += t0.elapsed();
        let Some(packet) = packet else { break };
        if let Some(imu) = imu.as_deref_mut() {
            imu.feed_until(packet.end_micros(), &mut |sample| {
                trackers.iter_mut().try_for_each(|t| t.push_imu(sample))
            })?;
        }
        estimates.clear();
        latencies_ns.clear();
        for (tracker, run) in trackers.iter_mut().zip(&mut runs) {
            let t0 = Instant::now();
            let estimate = tracker.process(&packet);
            let ns = t0.elapsed().as_nanos() as u64;
            run.latencies_ns.push(ns);
            run.estimates.push(estimate);
            estimates.push(estimate);
            latencies_ns.push(ns);
        }
        events += packet.len() as u64;
        observer.packet(&Step {
            packet: &packet,
            trackers,
            estimates: &estimates,
            latencies_ns: &latencies_ns,
        })?;
        count += 1;
        if count.is_multiple_of(PROGRESS_EVERY_PACKETS)
            && let Some(bytes) = packets.bytes_read()
        {
            observer.progress(bytes);
        }
    }
    Ok(RunOutcome {
        trackers: runs,
        events,
        read,
        wall: started.elapsed(),
    })
}

#[cfg(test)]
mod tests {
    use fsft_core::TrackerConfig;
    use fsft_core::synthetic::MovingSquare;

    use super::*;

    struct Count(usize);

    impl Observer<Infallible> for Count {
        fn packet(&mut self, step: &Step<'_, '_>) -> Result<(), Infallible> {
            assert_eq!(step.estimates.len(), step.trackers.len());
            self.0 += 1;
            Ok(())
        }
    }

    #[test]
    fn every_tracker_sees_every_packet() {
        let scene = MovingSquare::default();
        let mut events = fsft_core::EventBuffer::default();
        scene.render(200_000, &mut events);
        let init = scene.truth_at(0);
        let mut trackers: Vec<Tracker> = (0..2)
            .map(|_| Tracker::new(TrackerConfig::default(), scene.sensor, init).unwrap())
            .collect();
        let end = 200_000;
        let mut packets = events.packets_at_rate(200.0, 0, end);
        let mut count = Count(0);
        let outcome = run_tracker(&mut packets, &mut trackers, None, &mut count).unwrap();
        assert!(count.0 > 0);
        assert_eq!(outcome.trackers[0].estimates.len(), count.0);
        assert_eq!(outcome.trackers[0].estimates, outcome.trackers[1].estimates);
        assert_eq!(outcome.events, events.len() as u64);
        assert_eq!(outcome.speed(0).packets, Some(count.0 as u64));
    }
}
