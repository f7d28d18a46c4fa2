//! Paired comparison of two trackers over the same sequences: is a gap in the suite's mean a
//! gap a suite of this size can resolve?
//!
//! A suite's mean SR-AUC moves by points when a handful of sequences flip between kept and lost,
//! so two trackers' means alone cannot say which is better. Paired over the sequences both
//! scored, per-sequence differences `d_i = a_i − b_i` (percentage points) give:
//! - the mean difference and its 95 % interval by the paired bootstrap (resampling sequences
//!   with replacement, [`BOOTSTRAP_RESAMPLES`] times from a fixed seed, so a report is
//!   reproducible; percentile interval);
//! - wins, losses and ties (exactly equal scores: variants that behave alike on a sequence), and
//!   the two-sided exact sign test on wins against losses, which a few large losses cannot
//!   dominate the way they dominate a mean.
//!
//! A gap is resolved when the interval excludes zero.

use fsft_core::rng::XorShift64;
use serde::Serialize;

use crate::report::TrackerResult;

/// Bootstrap resamples of the mean difference.
pub const BOOTSTRAP_RESAMPLES: usize = 10_000;
/// Seed of the bootstrap's generator.
pub const BOOTSTRAP_SEED: u64 = 0x5EED_AE0A;

/// Tracker `a` against tracker `b` on SR-AUC, paired by sequence.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PairedComparison {
    /// Name of `a`.
    pub a: String,
    /// Name of `b`.
    pub b: String,
    /// Sequences both scored (by name).
    pub sequences: usize,
    /// Mean of `a − b` over those sequences, percentage points.
    pub mean_difference: f64,
    /// 95 % paired-bootstrap interval of the mean difference, percentage points.
    pub interval_95: (f64, f64),
    /// Sequences where `a` scored higher.
    pub wins: usize,
    /// Sequences where `a` scored lower.
    pub losses: usize,
    /// Sequences with equal scores.
    pub ties: usize,
    /// Two-sided exact sign test of wins against losses (ties left out).
    pub sign_test_p: f64,
}

impl PairedComparison {
    /// Whether the 95 % interval excludes zero.
    #[must_use]
    pub fn resolved(&self) -> bool {
        self.interval_95.0 > 0.0 || self.interval_95.1 < 0.0
    }
}

/// Compares `a` with `b` over the sequences both have (matched by name), on SR-AUC. `None` when
/// they share no sequence or a shared sequence has no finite score.
#[must_use]
pub fn compare(a: &TrackerResult, b: &TrackerResult) -> Option<PairedComparison> {
    let differences: Vec<f64> = a
        .sequences
        .iter()
        .filter_map(|sa| {
            let sb = b.sequences.iter().find(|sb| sb.name == sa.name)?;
            Some(sa.scores.curves.success_auc - sb.scores.curves.success_auc)
        })
        .collect();
    if differences.is_empty() || differences.iter().any(|d| !d.is_finite()) {
        return None;
    }
    let wins = differences.iter().filter(|&&d| d > 0.0).count();
    let losses = differences.iter().filter(|&&d| d < 0.0).count();
    Some(PairedComparison {
        a: a.name.clone(),
        b: b.name.clone(),
        sequences: differences.len(),
        mean_difference: mean(&differences),
        interval_95: bootstrap_interval(&differences),
        wins,
        losses,
        ties: differences.len() - wins - losses,
        sign_test_p: sign_test(wins, losses),
    })
}

/// A Markdown table of `comparisons`, one row each.
#[must_use]
pub fn paired_table(comparisons: &[PairedComparison]) -> String {
    use std::fmt::Write as _;
    let mut md = String::from(
        "| a − b | sequences | mean difference | 95 % interval | wins / losses / ties | sign test p | resolved |\n|---|---:|---:|---:|---:|---:|---|\n",
    );
    for c in comparisons {
        let _ = writeln!(
            md,
            "| {} − {} | {} | {:+.2} | {:+.2} to {:+.2} | {} / {} / {} | {:.3} | {} |",
            c.a,
            c.b,
            c.sequences,
            c.mean_difference,
            c.interval_95.0,
            c.interval_95.1,
            c.wins,
            c.losses,
            c.ties,
            c.sign_test_p,
            if c.resolved() { "yes" } else { "no" }
        );
    }
    md
}

fn mean(values: &[f64]) -> f64 {
    values.iter().sum::<f64>() / values.len() as f64
}

/// The 2.5 % and 97.5 % quantiles of the mean over [`BOOTSTRAP_RESAMPLES`] resamples.
fn bootstrap_interval(differences: &[f64]) -> (f64, f64) {
    let mut rng = XorShift64::new(BOOTSTRAP_SEED);
    let n = differences.len();
    let mut means: Vec<f64> = (0..BOOTSTRAP_RESAMPLES)
        .map(|_| {
            let sum: f64 = (0..n)
                .map(|_| differences[rng.below(n as u64) as usize])
                .sum();
            sum / n as f64
        })
        .collect();
    means.sort_by(f64::total_cmp);
    let at = |q: f64| means[((q * (means.len() - 1) as f64).round() as usize).min(means.len() - 1)];
    (at(0.025), at(0.975))
}

/// Two-sided exact binomial test of `wins` against `losses` under `p = 1/2`:
/// `min(1, 2·P(X ≤ min(wins, losses)))`, `X ~ Binomial(wins + losses, 1/2)`.
fn sign_test(wins: usize, losses: usize) -> f64 {
    let n = wins + losses;
    if n == 0 {
        return 1.0;
    }
    let k = wins.min(losses);
    // P(X = i) = C(n, i) / 2ⁿ, summed in logs so that n in the thousands stays finite.
    let log_half_n = n as f64 * 0.5_f64.ln();
    let mut log_choose = 0.0; // ln C(n, 0)
    let mut tail = 0.0;
    for i in 0..=k {
        if i > 0 {
            log_choose += ((n - i + 1) as f64).ln() - (i as f64).ln();
        }
        tail += (log_choose + log_half_n).exp();
    }
    (2.0 * tail).min(1.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_sign_test_matches_binomial_tables() {
        // n = 10: P(X ≤ 1) = 11/1024, two-sided 22/1024.
        assert!((sign_test(9, 1) - 22.0 / 1024.0).abs() < 1e-12);
        assert!((sign_test(1, 9) - 22.0 / 1024.0).abs() < 1e-12);
        assert!((sign_test(5, 5) - 1.0).abs() < 1e-12);
        assert!((sign_test(0, 0) - 1.0).abs() < 1e-12);
        // n = 68, 44 against 24: 2·Σ_{i≤24} C(68, i) / 2⁶⁸ = 0.020526934 (exact integers).
        assert!((sign_test(44, 24) - 0.020_526_934).abs() < 1e-8);
        assert!(sign_test(2000, 1900).is_finite());
    }

    #[test]
    fn the_bootstrap_interval_brackets_the_mean_and_narrows_with_agreement() {
        let spread: Vec<f64> = (0..24).map(|i| f64::from(i % 7) - 2.0).collect();
        let (lo, hi) = bootstrap_interval(&spread);
        let m = mean(&spread);
        assert!(lo < m && m < hi, "{lo} < {m} < {hi}");
        let constant = vec![1.5; 24];
        assert_eq!(bootstrap_interval(&constant), (1.5, 1.5));
        // The same input gives the same interval (fixed seed).
        assert_eq!(bootstrap_interval(&spread), (lo, hi));
    }
}
