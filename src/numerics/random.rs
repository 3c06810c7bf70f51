//! A small seeded random number generator for the optimiser ([`super::cmaes`]): the same seed
//! gives the same numbers on every machine and every run, which is what makes an optimisation
//! reproducible and resumable. Not for cryptography.

/// splitmix64 (Steele, Lea & Flood 2014, "Fast splittable pseudorandom number generators"):
/// a 64-bit state advanced by a Weyl sequence and scrambled. It passes BigCrush, and its
/// whole state is one `u64`, so a generator is cheap to copy and to record.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SplitMix64 {
    state: u64,
}

impl SplitMix64 {
    /// The generator of `seed`.
    pub fn new(seed: u64) -> SplitMix64 {
        SplitMix64 { state: seed }
    }

    pub fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1): the top 53 bits.
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// Standard normal, by the Box–Muller transform (one of its pair; the other is dropped
    /// so that the stream depends on nothing but the count of draws).
    pub fn normal(&mut self) -> f64 {
        // 1 − u in (0, 1]: the logarithm stays finite
        let r = (-2.0 * (1.0 - self.uniform()).ln()).sqrt();
        r * (std::f64::consts::TAU * self.uniform()).cos()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_first_outputs_of_seed_zero_are_the_reference_implementations() {
        // splitmix64.c (Vigna, prng.di.unimi.it) from state 0
        let mut g = SplitMix64::new(0);
        assert_eq!(g.next_u64(), 0xE220_A839_7B1D_CDAF);
        assert_eq!(g.next_u64(), 0x6E78_9E6A_A1B9_65F4);
    }

    #[test]
    fn normal_draws_have_zero_mean_and_unit_variance() {
        let mut g = SplitMix64::new(42);
        let n = 200_000;
        let x: Vec<f64> = (0..n).map(|_| g.normal()).collect();
        let mean = x.iter().sum::<f64>() / n as f64;
        let var = x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n as f64;
        // the standard errors are 1/√n = 2.2e-3 and √(2/n) = 3.2e-3: five of them
        assert!(mean.abs() < 0.011, "{mean}");
        assert!((var - 1.0).abs() < 0.016, "{var}");
        let tail = x.iter().filter(|v| v.abs() > 1.96).count() as f64 / n as f64;
        assert!((tail - 0.05).abs() < 0.003, "{tail}");
    }
}
