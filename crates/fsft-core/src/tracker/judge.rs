//! Drift awareness: what a fast-pathway measurement must show before the tracker believes it
//! (config `evidence`, switch `ablation.drift_awareness`).

use super::Tracker;
use crate::config::deblurred;
use crate::estimate::EvidenceDiagnostics;
use crate::fast_path::{Measurement, Prior};

impl Tracker {
    /// Drift awareness: keeps the measurement when its contrast reaches `min_contrast` (and,
    /// until the track is established, its density ratio `establishing_min_density_ratio`);
    /// the box then takes its centre and size from the extent of its events when the view is
    /// clean.
    /// Returns the measurement and its calibrated confidence (`ρ` without drift awareness).
    pub(super) fn judge(&mut self, m: Measurement, prior: &Prior) -> Option<(Measurement, f32)> {
        if !self.config.ablation.drift_awareness {
            self.diagnostics.evidence.rho = m.rho;
            return Some((m, m.rho.max(0.0)));
        }
        let e = self.config.evidence;
        let shown = self
            .fast
            .box_evidence(prior.predicted, m.position, self.box_size);
        let contrast = shown.contrast;
        // Until the track of a slow target is established the box must also stand out from the
        // clutter around it (a ring without on pixels passes). A fast target's smear fills its
        // ring; its start is the speed adaptation's.
        let establishing = self.updates < super::ESTABLISHED_AFTER_UPDATES
            && e.establishing_min_density_ratio > 0.0
            && !self.window_shortened();
        let cluttered = establishing && shown.density_ratio < e.establishing_min_density_ratio;
        let mut evidence = EvidenceDiagnostics {
            rho: m.rho,
            contrast,
            refused: contrast < e.min_contrast || cluttered,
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
        // The window is sized on the extent the box stands for, not on the box: a calibrated
        // ratio above 1 would otherwise widen the window the extent is read in by as much,
        // and a wider extent widen the box again.
        let (rw, rh) = self.extent_calibration.ratio();
        let grown = (self.box_size.0 / rw + blur.0, self.box_size.1 / rh + blur.1);
        if contrast >= e.extent_min_contrast
            && let Some((center, size)) = self.fast.extent(prior.predicted, m.position, grown, &e)
        {
            m.position = center;
            let size = deblurred(size, blur, self.config.speed.blur_correction);
            // The ratio is learnt from the extents of the sequence's start (its first
            // `extent_calibration_micros`, or `extent_calibration_min_packets` packets when
            // longer), once the tracker has taken three measurements (the speed measured), and
            // only at a speed that leaves the extent unblurred (how much blur the correction
            // takes off a fast target's first extents depends on a speed still being measured).
            let since_start = self
                .initial
                .map(|(start, _)| prior.now_micros.saturating_sub(start));
            let within = since_start.is_some_and(|t| t <= e.extent_calibration_micros)
                || (self.packets as usize) <= e.extent_calibration_min_packets;
            let learn = e.extent_calibration_micros > 0
                && within
                && self.updates >= super::ESTABLISHED_AFTER_UPDATES
                && !self.window_shortened()
                && !self.kalman_says_fast();
            let size = self
                .extent_calibration
                .calibrated(size, learn, e.max_extent_ratio);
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

/// How the extent of a target's events relates to its box (`evidence.extent_calibration_micros`):
/// the geometric mean, per axis, of the initial box over each of the first extents.
#[derive(Clone, Copy, Debug)]
pub(super) struct ExtentCalibration {
    /// The initial box's size, px.
    initial: (f32, f32),
    /// Sum of `ln(initial / extent)` per axis, each clamped to `±ln max_extent_ratio`.
    log_sum: (f32, f32),
    samples: u32,
}

impl ExtentCalibration {
    /// Nothing learnt yet of a target whose initial box is `initial` (w, h) px.
    pub(super) fn new(initial: (f32, f32)) -> Self {
        Self {
            initial,
            log_sum: (0.0, 0.0),
            samples: 0,
        }
    }

    /// The box an `extent` stands for: the extent times the ratio, after the extent joined the
    /// ratio (each of its axes clamped to `[1/max_ratio, max_ratio]`) when `learn` says it is
    /// one of the sequence's first.
    pub(super) fn calibrated(
        &mut self,
        extent: (f32, f32),
        learn: bool,
        max_ratio: f32,
    ) -> (f32, f32) {
        if learn {
            let limit = max_ratio.ln();
            let log_ratio = |i: f32, x: f32| (i / x).ln().clamp(-limit, limit);
            self.log_sum.0 += log_ratio(self.initial.0, extent.0);
            self.log_sum.1 += log_ratio(self.initial.1, extent.1);
            self.samples = self.samples.saturating_add(1);
        }
        let (rw, rh) = self.ratio();
        (extent.0 * rw, extent.1 * rh)
    }

    /// The box over the extent, per axis (1 before the first extent).
    pub(super) fn ratio(&self) -> (f32, f32) {
        if self.samples == 0 {
            return (1.0, 1.0);
        }
        let n = self.samples as f32;
        ((self.log_sum.0 / n).exp(), (self.log_sum.1 / n).exp())
    }
}

#[cfg(test)]
mod tests {
    use super::ExtentCalibration;

    #[test]
    fn the_ratio_is_learnt_from_the_first_extents_then_kept() {
        let mut c = ExtentCalibration::new((30.0, 20.0));
        assert_eq!(c.ratio(), (1.0, 1.0));
        // The first extent gives the initial box back.
        let first = c.calibrated((20.0, 20.0), true, 1.5);
        assert!((first.0 - 30.0).abs() < 1e-4 && (first.1 - 20.0).abs() < 1e-4);
        // The second: ratios 1.5 and 30/25 = 1.2 in x (geometric mean √1.8), 1 and 1 in y.
        c.calibrated((25.0, 20.0), true, 1.5);
        let (rw, rh) = c.ratio();
        assert!((rw - 1.8f32.sqrt()).abs() < 1e-4 && (rh - 1.0).abs() < 1e-4);
        // After the start the ratio is kept: the box follows the extent's changes of size.
        let grown = c.calibrated((40.0, 30.0), false, 1.5);
        assert!((grown.0 - 40.0 * rw).abs() < 1e-3 && (grown.1 - 30.0).abs() < 1e-3);
        assert_eq!(c.ratio(), (rw, rh));
    }

    #[test]
    fn each_ratio_is_clamped_and_nothing_learnt_takes_the_extent_as_the_box() {
        let mut c = ExtentCalibration::new((30.0, 20.0));
        // A stray extent (a tenth of the box, or ten times it) moves the ratio by 1.5 at most.
        c.calibrated((3.0, 200.0), true, 1.5);
        let (rw, rh) = c.ratio();
        assert!((rw - 1.5).abs() < 1e-4 && (rh - 1.0 / 1.5).abs() < 1e-4);
        let mut c = ExtentCalibration::new((30.0, 20.0));
        assert_eq!(c.calibrated((3.0, 200.0), false, 1.5), (3.0, 200.0));
    }
}
