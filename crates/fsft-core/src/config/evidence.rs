//! What a measurement must show before the tracker believes it (drift awareness), and how the
//! box follows the target's own events.
//!
//! The magnitude-spectrum correlation `ρ` says little about whether the box is on the target:
//! over a textured background or an empty sky the best candidate correlates at 0.6 to 0.97
//! whatever it holds (on the training suites, the share of `tracking` packets that overlapped
//! the truth was 65 to 78 % in every bin of `ρ`). What does say it is the *contrast*: the
//! density of on pixels in the box over the density in the ring around it. Neither number is
//! in the paper; each default is this project's, measured on the training suites (seeds 1
//! and 3) and reported on suites it was not chosen on (docs/BENCHMARKS.md, "Drift awareness").

use super::check::{in_range, positive};
use crate::error::ConfigError;

/// Drift awareness and the box from the target's events.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(default, deny_unknown_fields)
)]
pub struct EvidenceConfig {
    /// A measurement whose contrast (on-pixel density in the box over the density in the ring
    /// out to twice the box) is below this is refused: the packet coasts, as without a match.
    /// Default 2.
    pub min_contrast: f32,
    /// Until the track of a slow target is established (its first three accepted measurements,
    /// while the window is not shortened for speed: a fast target's smear fills its ring), a
    /// measurement whose box is less than this many times as dense in on pixels as its ring is
    /// refused too (the density ratio: no pixel's worth added, and a ring without on pixels
    /// passes, so a night target's few lights alone in the sky are kept). Over a daylight city
    /// the first match can lie 7–10 px off a target at rest, on the texture around it, at a
    /// contrast of 2.2–2.9, and the filter then learns that offset as a velocity. Default 3: 3
    /// and 4 alike with the IMU, 4 refused more good first matches from the events only (plain
    /// seed 2 58.67 against 60.14 at 3), 6 refused night targets; 0: off.
    pub establishing_min_density_ratio: f32,
    /// The reported confidence is `1 / (1 + exp(−(c₀ + c₁·ln contrast + c₂·ρ)))`, the
    /// probability that a `tracking` box overlaps the target. Default (−1.16, 1.41, 2.69): a
    /// logistic fit on the training suites' `tracking` packets (docs/BENCHMARKS.md has the
    /// reliability table on the suites it was not fitted on).
    pub confidence_logistic: [f32; 3],
    /// The box takes its centre and size from the trimmed extent of its on pixels only when the
    /// contrast reaches this (a clean view of the target). Default 10.
    pub extent_min_contrast: f32,
    /// ... and the extent holds at least this many on pixels. Default 60.
    pub extent_min_pixels: usize,
    /// The window the extent is measured in: the extent the box stands for (the box over the
    /// calibrated ratio, `extent_calibration_micros`) grown by this factor. Default 1.5.
    pub extent_scale: f32,
    /// Share of the on pixels trimmed from each end of each axis before the extent is read.
    /// Default 0.03.
    pub extent_trim: f32,
    /// Rate at which the box size moves towards the extent's, per second (the EMA's weight per
    /// packet is `1 − exp(−rate·dt)`; a time constant of `1/rate` s). Default 8: a head-on
    /// target grows by 20 to 50 % a second, and at 2 the box lagged it by a tenth of its size.
    pub extent_rate_per_sec: f32,
    /// The box is the extent times the ratio of the initial box to the target's extents over
    /// this long from the first packet's start, µs (per axis, their geometric mean; only
    /// extents measured after the tracker's third accepted measurement and at a speed that
    /// leaves the window unshortened count, since a fast target's first extents are blurred by
    /// a speed still being measured; with none the ratio is 1). What the events show of a
    /// target is not its box (a night target's lights span less than its body), so the extent
    /// measures the box's changes of size and the initial box its size: an initial box with a
    /// margin around the target keeps it (up to `max_extent_ratio`), as trackers that estimate
    /// a scale relative to the first frame do. 0 takes the extent as the box, which also brings
    /// a wrong initial size to the target's. Default 100 000.
    pub extent_calibration_micros: i64,
    /// The calibration's span also covers the first this many packets, however slow the
    /// packet rate. At 30 Hz the third measurement ends at 100 ms, so a span in time alone
    /// learnt nothing and left the ratio at 1. Default 6: at 60 Hz the same 100 ms, which
    /// hold two extents after the third measurement; at 30 Hz 200 ms. 0: the span in time
    /// alone. Nothing is learnt with `extent_calibration_micros = 0`, whatever this is.
    pub extent_calibration_min_packets: usize,
    /// Each ratio of the initial box to an extent that `extent_calibration_micros` learns from
    /// is clamped to `[1/r, r]`. Default 1.2: the extent is not all in proportion to the
    /// target (a night target's lights keep a size of their own as it recedes), and a larger
    /// ratio multiplies that part too. 1 takes the extent as the box.
    pub max_extent_ratio: f32,
    /// While the target is not tracked, the slow pathway's ROI grows by twice this for every
    /// second without a measurement (up to the largest ROI), px/s. Default 300.
    pub lost_search_px_per_sec: f32,
}

impl Default for EvidenceConfig {
    fn default() -> Self {
        Self {
            min_contrast: 2.0,
            establishing_min_density_ratio: 3.0,
            confidence_logistic: [-1.16, 1.41, 2.69],
            extent_min_contrast: 10.0,
            extent_min_pixels: 60,
            extent_scale: 1.5,
            extent_trim: 0.03,
            extent_rate_per_sec: 8.0,
            extent_calibration_micros: 100_000,
            extent_calibration_min_packets: 6,
            max_extent_ratio: 1.2,
            lost_search_px_per_sec: 300.0,
        }
    }
}

impl EvidenceConfig {
    /// The calibrated confidence of a measurement of contrast `contrast` and correlation `rho`.
    #[must_use]
    pub fn confidence(&self, contrast: f32, rho: f32) -> f32 {
        let [c0, c1, c2] = self.confidence_logistic;
        let z = c0 + c1 * contrast.max(1e-3).ln() + c2 * rho;
        1.0 / (1.0 + (-z).exp())
    }

    /// Checks every number.
    ///
    /// # Errors
    /// The first parameter out of range, named.
    pub fn validate(&self) -> Result<(), ConfigError> {
        in_range("evidence.min_contrast", self.min_contrast, 0.0, 1e6)?;
        in_range(
            "evidence.establishing_min_density_ratio",
            self.establishing_min_density_ratio,
            0.0,
            1e6,
        )?;
        for (c, name) in self.confidence_logistic.iter().zip([
            "evidence.confidence_logistic[0]",
            "evidence.confidence_logistic[1]",
            "evidence.confidence_logistic[2]",
        ]) {
            in_range(name, *c, -1e3, 1e3)?;
        }
        in_range(
            "evidence.extent_min_contrast",
            self.extent_min_contrast,
            0.0,
            1e6,
        )?;
        super::check::count_in(
            "evidence.extent_min_pixels",
            self.extent_min_pixels,
            1,
            1 << 20,
        )?;
        in_range("evidence.extent_scale", self.extent_scale, 1.0, 8.0)?;
        in_range("evidence.extent_trim", self.extent_trim, 0.0, 0.25)?;
        positive("evidence.extent_rate_per_sec", self.extent_rate_per_sec)?;
        super::check::span_micros(
            "evidence.extent_calibration_micros",
            self.extent_calibration_micros,
        )?;
        super::check::count_in(
            "evidence.extent_calibration_min_packets",
            self.extent_calibration_min_packets,
            0,
            1 << 20,
        )?;
        in_range(
            "evidence.max_extent_ratio",
            self.max_extent_ratio,
            1.0,
            100.0,
        )?;
        in_range(
            "evidence.lost_search_px_per_sec",
            self.lost_search_px_per_sec,
            0.0,
            1e6,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::EvidenceConfig;

    #[test]
    fn confidence_rises_with_contrast_and_rho() {
        let c = EvidenceConfig::default();
        assert!(c.confidence(2.0, 0.5) < c.confidence(10.0, 0.5));
        assert!(c.confidence(10.0, 0.3) < c.confidence(10.0, 0.9));
        let p = c.confidence(1e9, 1.0);
        assert!(p > 0.99 && p <= 1.0);
        assert!(c.confidence(0.0, 0.0).is_finite());
    }
}
