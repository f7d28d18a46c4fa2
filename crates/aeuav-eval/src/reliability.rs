//! Whether a tracker's `tracking` can be believed: a reliability table (of the estimates that
//! say `tracking`, the fraction whose box overlaps the truth at all, by confidence bin) and the
//! longest stretch a sequence keeps saying `tracking` with the box off the target (IoU 0).
//!
//! A calibrated confidence puts a bin's overlap fraction near its confidence; a tracker that
//! drifts off and keeps saying `tracking` shows as a long false-tracking stretch.

use std::fmt::Write as _;

use crate::metrics::Rect;
use crate::sequence::Truth;

/// Confidence bins of the table: `[k/10, (k+1)/10)`, the last one closed.
pub const BINS: usize = 10;

/// One estimate as the table reads it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Claim {
    /// The time the box is for, µs.
    pub t_micros: i64,
    /// The box.
    pub rect: Rect,
    /// The tracker's confidence, 0 to 1.
    pub confidence: f64,
    /// Whether the tracker said `tracking`.
    pub tracking: bool,
}

/// The table over one or more sequences.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Reliability {
    /// `tracking` estimates with a truth box, per confidence bin.
    pub tracking: [u64; BINS],
    /// Of those, the ones whose box overlaps the truth (IoU > 0).
    pub overlapping: [u64; BINS],
    /// Sum of the confidences per bin (for the bin's mean).
    pub confidence_sum: [f64; BINS],
    /// Per sequence: its name and its longest false-tracking stretch, s.
    pub false_tracking_secs: Vec<(String, f64)>,
}

impl Reliability {
    /// Adds a sequence's estimates (in time order) against its truth.
    pub fn add(&mut self, name: &str, truth: &dyn Truth, claims: &[Claim]) {
        let (mut longest, mut run_start) = (0i64, None::<i64>);
        for claim in claims {
            let Some(truth) = truth.at(claim.t_micros) else {
                continue;
            };
            let overlaps = claim.rect.iou(&truth) > 0.0;
            if claim.tracking {
                let c = if claim.confidence.is_finite() {
                    claim.confidence.clamp(0.0, 1.0)
                } else {
                    0.0
                };
                let bin = ((c * BINS as f64) as usize).min(BINS - 1);
                self.tracking[bin] += 1;
                self.overlapping[bin] += u64::from(overlaps);
                self.confidence_sum[bin] += c;
            }
            if claim.tracking && !overlaps {
                let start = *run_start.get_or_insert(claim.t_micros);
                longest = longest.max(claim.t_micros - start);
            } else {
                run_start = None;
            }
        }
        self.false_tracking_secs
            .push((name.to_string(), longest as f64 * 1e-6));
    }

    /// Of all `tracking` estimates with a truth box, the fraction that overlaps it.
    #[must_use]
    pub fn overlap_fraction(&self) -> f64 {
        let n: u64 = self.tracking.iter().sum();
        self.overlapping.iter().sum::<u64>() as f64 / n.max(1) as f64
    }

    /// The sequences whose longest false-tracking stretch exceeds `secs`.
    #[must_use]
    pub fn sequences_over(&self, secs: f64) -> Vec<&(String, f64)> {
        self.false_tracking_secs
            .iter()
            .filter(|(_, s)| *s > secs)
            .collect()
    }

    /// The table in Markdown: per bin the count, mean confidence and overlap fraction.
    #[must_use]
    pub fn to_markdown(&self) -> String {
        let mut out = String::from(
            "| confidence | tracking estimates | mean confidence | overlapping the truth |\n|---|---|---|---|\n",
        );
        for k in 0..BINS {
            let n = self.tracking[k];
            if n == 0 {
                continue;
            }
            let _ = writeln!(
                out,
                "| {:.1}–{:.1} | {n} | {:.3} | {:.1} % |",
                k as f64 / BINS as f64,
                (k + 1) as f64 / BINS as f64,
                self.confidence_sum[k] / n as f64,
                100.0 * self.overlapping[k] as f64 / n as f64
            );
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    struct Still(Rect);

    impl Truth for Still {
        fn span_micros(&self) -> (i64, i64) {
            (0, 10_000_000)
        }
        fn at(&self, _: i64) -> Option<Rect> {
            Some(self.0)
        }
    }

    #[test]
    fn bins_overlaps_and_the_longest_false_tracking_stretch() {
        let truth = Still(Rect::from_corner([100.0, 100.0, 20.0, 20.0]));
        let on = Rect::from_corner([105.0, 100.0, 20.0, 20.0]);
        let off = Rect::from_corner([300.0, 100.0, 20.0, 20.0]);
        let claim = |k: i64, rect, confidence, tracking| Claim {
            t_micros: k * 100_000,
            rect,
            confidence,
            tracking,
        };
        // 0-4 on at 0.95; 5-11 off while tracking at 0.15 (0.6 s); 12 coasting off; 13-14 off
        // tracking again (0.1 s); 15 tracking with NaN confidence.
        let mut claims: Vec<Claim> = (0..5).map(|k| claim(k, on, 0.95, true)).collect();
        claims.extend((5..12).map(|k| claim(k, off, 0.15, true)));
        claims.push(claim(12, off, 0.0, false));
        claims.extend((13..15).map(|k| claim(k, off, 0.15, true)));
        claims.push(claim(15, on, f64::NAN, true));
        let mut table = Reliability::default();
        table.add("a", &truth, &claims);
        assert_eq!(table.tracking[9], 5);
        assert_eq!(table.overlapping[9], 5);
        assert_eq!(table.tracking[1], 9);
        assert_eq!(table.overlapping[1], 0);
        assert_eq!((table.tracking[0], table.overlapping[0]), (1, 1));
        let (name, secs) = &table.false_tracking_secs[0];
        assert_eq!(name, "a");
        assert!((secs - 0.6).abs() < 1e-9, "{secs}");
        assert_eq!(table.sequences_over(0.5).len(), 1);
        assert!((table.overlap_fraction() - 6.0 / 15.0).abs() < 1e-12);
        let md = table.to_markdown();
        assert!(md.contains("| 0.9–1.0 | 5 | 0.950 | 100.0 % |"), "{md}");
    }
}
