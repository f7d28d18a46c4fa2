//! Identity through a crossing (config `identity`, switch `ablation.identity`): the fast
//! pathway's measurement, and while tracking the slow pathway's detection, must be one the
//! motion model can explain.

use super::Tracker;
use crate::config::TrackerConfig;
use crate::estimate::IdentityDiagnostics;
use crate::fast_path::{Measurement, Prior};
use crate::kalman::MotionFilter;

/// The gate around one position: within `identity.gate_floor_box_sides` of it (the box's
/// larger side), or within `identity.gate_sigmas` of the filter's innovation.
pub(super) struct Gate<'a> {
    kalman: &'a MotionFilter,
    center: (f32, f32),
    floor_px: f32,
    sigmas: f32,
}

impl<'a> Gate<'a> {
    /// The gate around `center` for a box of `box_size`, when the identity gate runs (it needs
    /// the Kalman filter's prediction).
    pub(super) fn new(
        config: &TrackerConfig,
        kalman: &'a MotionFilter,
        center: (f32, f32),
        box_size: (f32, f32),
    ) -> Option<Self> {
        (config.ablation.identity && config.ablation.kalman).then(|| Self {
            kalman,
            center,
            floor_px: config.identity.gate_floor_box_sides * box_size.0.max(box_size.1),
            sigmas: config.identity.gate_sigmas,
        })
    }

    /// Whether `at` lies within the gate.
    pub(super) fn admits(&self, at: (f32, f32)) -> bool {
        (at.0 - self.center.0).hypot(at.1 - self.center.1) <= self.floor_px
            || self
                .kalman
                .innovation_sigmas(at)
                .is_some_and(|d| d <= self.sigmas)
    }
}

impl Tracker {
    /// Keeps `m` when it lies within the gate of the prediction; beyond it, seeks the target
    /// again from the prediction with a window of `identity.reseek_window_box_sides` and keeps
    /// that when it lies within the gate (the template does not learn from it); otherwise
    /// refuses the packet's measurement. Without the gate (or without the Kalman filter, which
    /// makes the prediction it tests against), and for a target whose Kalman speed is enough
    /// for the speed adaptation to shorten the window (it turns faster than any gate the model
    /// gives would allow, and no look-alike crosses that fast), every measurement is kept.
    pub(super) fn keep_identity(&mut self, m: Measurement, prior: &Prior) -> Option<Measurement> {
        let p = prior.predicted;
        let gate = Gate::new(&self.config, &self.kalman, p, prior.box_size);
        let Some(gate) = gate.filter(|_| !self.kalman_says_fast()) else {
            return Some(m);
        };
        // Tested as the filter will see it: with the speed adaptation's lead.
        let (dx, dy) = self.lead_px(prior);
        let led = |at: (f32, f32)| (at.0 + dx, at.1 + dy);
        let mut diagnostics = IdentityDiagnostics {
            innovation_sigmas: self
                .kalman
                .innovation_sigmas(led(m.position))
                .unwrap_or(0.0),
            ..IdentityDiagnostics::default()
        };
        if gate.admits(led(m.position)) {
            self.diagnostics.identity = diagnostics;
            return Some(m);
        }
        let half = 0.5 * self.config.identity.reseek_window_box_sides;
        let reseek = self
            .fast
            .refine_from(p, p, (half * prior.box_size.0, half * prior.box_size.1))
            .filter(|&at| gate.admits(led(at)));
        diagnostics.reseeked = reseek.is_some();
        diagnostics.refused = reseek.is_none();
        self.diagnostics.identity = diagnostics;
        reseek.map(|position| Measurement {
            position,
            learnable: false,
            ..m
        })
    }
}
