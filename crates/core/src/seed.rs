//! Seeding: every random stream of a run is a pure function of one seed.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// Derives the seed of sub-stream `stream` (an env index, a worker, a generation) from `seed`.
///
/// SplitMix64 finalisation of `seed` and `stream` combined: distinct streams of one seed are
/// statistically independent, and the result does not depend on thread or machine count.
#[must_use]
pub fn derive_seed(seed: u64, stream: u64) -> u64 {
    let mut z = seed ^ stream.wrapping_add(1).wrapping_mul(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The random stream an environment owns, re-seeded by `reset(Some(seed))`.
///
/// `reset(None)` continues the current stream, as in Gymnasium. An environment that was never
/// seeded uses seed 0, so an unseeded run is still reproducible (Gymnasium would draw OS entropy;
/// we prefer reproducibility).
#[derive(Debug, Clone)]
pub struct EnvRng {
    rng: ChaCha8Rng,
}

impl Default for EnvRng {
    fn default() -> Self {
        EnvRng { rng: ChaCha8Rng::seed_from_u64(0) }
    }
}

impl EnvRng {
    /// A stream seeded with `seed`.
    #[must_use]
    pub fn from_seed(seed: u64) -> Self {
        EnvRng { rng: ChaCha8Rng::seed_from_u64(seed) }
    }

    /// Re-seeds the stream when `seed` is given, keeps it otherwise.
    pub fn reseed(&mut self, seed: Option<u64>) {
        if let Some(seed) = seed {
            self.rng = ChaCha8Rng::seed_from_u64(seed);
        }
    }

    /// The generator itself.
    pub fn rng(&mut self) -> &mut ChaCha8Rng {
        &mut self.rng
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn derived_seeds_differ_and_are_stable() {
        let a: Vec<u64> = (0..100).map(|i| derive_seed(42, i)).collect();
        let mut b = a.clone();
        b.sort_unstable();
        b.dedup();
        assert_eq!(b.len(), 100);
        assert_eq!(derive_seed(42, 3), a[3]);
        assert_ne!(derive_seed(41, 3), a[3]);
    }
}
