//! Deterministic random numbers for the simulator: the core's xorshift64* plus the
//! distributions a sensor model needs. One generator per purpose (texture, noise, annotator),
//! each seeded from the scene seed and a purpose tag, so changing one stream leaves the others.

pub use fsft_core::rng::XorShift64;

/// Distributions over a [`XorShift64`].
pub trait Distributions {
    /// A standard normal deviate (Box–Muller).
    fn gaussian(&mut self) -> f64;
    /// A Poisson count of mean `lambda` (Knuth's product method below 30, a rounded normal
    /// above it).
    fn poisson(&mut self, lambda: f64) -> u64;
    /// A uniform number in `[lo, hi)`.
    fn uniform(&mut self, lo: f64, hi: f64) -> f64;
}

impl Distributions for XorShift64 {
    fn gaussian(&mut self) -> f64 {
        let u1 = self.next_f64().max(f64::MIN_POSITIVE);
        let u2 = self.next_f64();
        (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
    }

    fn poisson(&mut self, lambda: f64) -> u64 {
        if lambda <= 0.0 {
            return 0;
        }
        if lambda > 30.0 {
            return (lambda + lambda.sqrt() * self.gaussian()).round().max(0.0) as u64;
        }
        let limit = (-lambda).exp();
        let mut product = self.next_f64();
        let mut count = 0;
        while product > limit {
            product *= self.next_f64();
            count += 1;
        }
        count
    }

    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next_f64()
    }
}

/// A generator for `purpose` within the scene of `seed`.
#[must_use]
pub fn stream(seed: u64, purpose: &str) -> XorShift64 {
    // FNV-1a of the purpose, mixed with the seed (splitmix64 finaliser).
    let mut h: u64 = 0xCBF2_9CE4_8422_2325;
    for b in purpose.bytes() {
        h = (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01B3);
    }
    let mut z = seed ^ h;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    XorShift64::new(z ^ (z >> 31))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn poisson_and_gaussian_have_their_moments() {
        let mut rng = stream(3, "test");
        for lambda in [0.5, 4.0, 80.0] {
            let n = 20_000;
            let mean = (0..n).map(|_| rng.poisson(lambda) as f64).sum::<f64>() / f64::from(n);
            assert!(
                (mean - lambda).abs() < 0.05 * lambda + 0.05,
                "lambda {lambda}: mean {mean}"
            );
        }
        let samples: Vec<f64> = (0..20_000).map(|_| rng.gaussian()).collect();
        let mean = samples.iter().sum::<f64>() / samples.len() as f64;
        let var = samples.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / samples.len() as f64;
        assert!(
            mean.abs() < 0.03 && (var - 1.0).abs() < 0.05,
            "{mean} {var}"
        );
    }

    #[test]
    fn streams_differ_by_purpose() {
        assert_ne!(
            stream(1, "noise").next_u64(),
            stream(1, "texture").next_u64()
        );
        assert_eq!(stream(1, "noise").next_u64(), stream(1, "noise").next_u64());
    }
}
