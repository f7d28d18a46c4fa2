//! Drift awareness: what a fast-pathway measurement must show before the tracker believes it
//! (config `evidence`, switch `ablation.drift_awareness`).

use super::Tracker;
use crate::config::deblurred;
use crate::estimate::EvidenceDiagnostics;
use crate::fast_path::{Measurement, Prior};

impl Tracker {
    /// Drift awareness: keeps the measurement when its contrast reaches `min_contrast`; the box
    /// then takes its centre and size from the extent of its events when the view is clean.
    /// Returns the measurement and its calibrated confidence (`ρ` without drift awareness).
    pub(super) fn judge(&mut self, m: Measurement, prior: &Prior) -> Option<(Measurement, f32)> {
        if !self.config.ablation.drift_awareness {
            self.diagnostics.evidence.rho = m.rho;
            return Some((m, m.rho.max(0.0)));
        }
        let e = self.config.evidence;
        let contrast = self
            .fast
            .contrast(prior.predicted, m.position, self.box_size);
        let mut evidence = EvidenceDiagnostics {
            rho: m.rho,
            contrast,
            refused: contrast < e.min_contrast,
            extent: false,
        };
        if evidence.refused {
            self.diagnostics.evidence = evidence;
            return None;
        }
        let mut m = m;
        // A fast target's events smear along its motion: the extent is measured over a window
        // grown by the blur, and the blur taken off the size it gives.
        let blur = self.blur_px(self.fast.window_micros());
        let grown = (self.box_size.0 + blur.0, self.box_size.1 + blur.1);
        if contrast >= e.extent_min_contrast
            && let Some((center, size)) = self.fast.extent(prior.predicted, m.position, grown, &e)
        {
            m.position = center;
            let size = deblurred(size, blur, self.config.speed.blur_correction);
            let rate = 1.0 - (-prior.dt_secs * e.extent_rate_per_sec).exp();
            self.box_size = (
                (1.0 - rate) * self.box_size.0 + rate * size.0,
                (1.0 - rate) * self.box_size.1 + rate * size.1,
            );
            evidence.extent = true;
        }
        self.diagnostics.evidence = evidence;
        Some((m, e.confidence(contrast, m.rho)))
    }
}
