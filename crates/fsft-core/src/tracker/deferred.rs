//! The deferred halves: an activation due after a packet's fast step can run later, in two
//! halves (the accumulation and the features every mode shares; then the mode's features, the
//! segmentation and the correction). [`Tracker::process`] runs both at once; the streaming front
//! runs one per call after the packet's; a packet that comes first runs whatever is left before
//! its own step, so every packet starts from the same state in all three ways.

use super::Tracker;
use super::identity::Gate;
use crate::estimate::{Estimate, TrackStatus};

/// An activation due after a packet's fast step: what its halves need from that packet.
#[derive(Clone, Copy, Debug)]
pub(super) struct Deferred {
    pub(super) now: i64,
    pub(super) predicted: (f32, f32),
    /// Time since the previous activation was due (or since the first packet's start), µs.
    pub(super) since_activation_micros: i64,
    pub(super) confidence: f32,
    pub(super) status: TrackStatus,
    /// The ROI side, once the first half has run.
    pub(super) begun: Option<usize>,
}

impl Tracker {
    /// Runs the activation [`Self::process_deferred`] left, if any (both its halves). Returns
    /// the packet's estimate again, corrected, when the activation's detection reset the state
    /// (`None` when nothing was pending or nothing was detected: the fast estimate stands).
    pub(crate) fn run_deferred(&mut self) -> Option<Estimate> {
        while self.deferred.is_some() {
            if let Some(corrected) = self.run_deferred_half() {
                return Some(corrected);
            }
        }
        None
    }

    /// Runs the next half of the deferred activation: first the accumulation and the features
    /// every mode shares, then the mode's features, the segmentation and the correction (which
    /// returns as [`Self::run_deferred`] does).
    pub(crate) fn run_deferred_half(&mut self) -> Option<Estimate> {
        let deferred = self.deferred?;
        let target = self.target_state();
        let Some(side) = deferred.begun else {
            let side = self.slow.begin(deferred.now, &target);
            self.deferred = Some(Deferred {
                begun: Some(side),
                ..deferred
            });
            return None;
        };
        self.deferred = None;
        let tracking = deferred.status == TrackStatus::Tracking;
        // Until the target is lost, the detection must keep its identity: its centre within the
        // gate of the current estimate (which widens with the filter's uncertainty while the
        // target is not observed). A lost target's detection is a re-acquisition; a fast
        // target's is not gated (see `keep_identity`).
        let fast_target = self.kalman_says_fast();
        let gate = Gate::new(&self.config, &self.kalman, self.position, self.box_size)
            .filter(|_| deferred.status != TrackStatus::Lost && !fast_target);
        let (detection, diagnostics) = self.slow.finish(
            deferred.now,
            &target,
            side,
            |d| gate.as_ref().is_none_or(|g| g.admits((d.cx, d.cy))),
            tracking,
        );
        self.diagnostics.correction = Some(diagnostics);
        let d = detection?;
        self.correct(d, deferred.predicted, deferred.since_activation_micros);
        Some(self.estimate(deferred.now, deferred.confidence, TrackStatus::Tracking))
    }
}
