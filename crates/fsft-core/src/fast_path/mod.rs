//! The fast pathway of FSFT (the paper's section "Per-Packet Frequency-Domain Localization"):
//! components that run on every packet. [`crate::Tracker`] wires them together.
//!
//! - [`event_filter`]: repeated- and reactivated-event removal, the sliding occupancy window.
//! - [`direction`]: the normal-flow plane fit.
//! - [`candidates`]: candidate positions in the forward cone of the Kalman disc.
//! - [`spectrum`]: planned 2-D FFT magnitude spectra and their normalized correlation.

pub mod candidates;
pub mod direction;
pub mod event_filter;
pub mod spectrum;

/// Rounds `n` up to the next size of the form `2^a·3^b` (the sizes RustFFT is fastest at).
#[must_use]
pub fn fast_fft_size(n: usize) -> usize {
    let n = n.max(1);
    let mut best = usize::MAX;
    let mut p2 = 1usize;
    while p2 < 2 * n {
        let mut size = p2;
        while size < n {
            size *= 3;
        }
        best = best.min(size);
        p2 *= 2;
    }
    best
}

#[cfg(test)]
mod tests {
    #[test]
    fn fast_sizes_are_smooth_and_not_smaller() {
        for (n, want) in [
            (1, 1),
            (5, 6),
            (17, 18),
            (30, 32),
            (33, 36),
            (50, 54),
            (97, 108),
        ] {
            assert_eq!(super::fast_fft_size(n), want, "{n}");
        }
    }
}
