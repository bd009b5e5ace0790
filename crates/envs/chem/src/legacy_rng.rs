//! numpy's legacy global generator (`np.random.seed` + `np.random.choice`), so that `reset(seed)`
//! draws the same target as the original for the same seed (spec §1).

use rand_mt::Mt;

/// MT19937 seeded with `init_genrand(seed)`, as `numpy.random.seed(seed)` does for an integer.
#[derive(Debug, Clone)]
pub struct LegacyRng {
    mt: Mt,
}

impl LegacyRng {
    /// `np.random.seed(seed)`; numpy accepts seeds below 2³², larger seeds use their low 32 bits.
    #[must_use]
    pub fn new(seed: u64) -> LegacyRng {
        LegacyRng { mt: Mt::new(seed as u32) }
    }

    /// `np.random.choice(n)` (legacy `randint(0, n)`): masked rejection sampling on 32-bit draws.
    pub fn choice(&mut self, n: usize) -> usize {
        if n <= 1 {
            return 0;
        }
        let rng = (n - 1) as u32;
        let mask = u32::MAX >> rng.leading_zeros();
        loop {
            let value = self.mt.next_u32() & mask;
            if value <= rng {
                return value as usize;
            }
        }
    }

    /// `np.random.rand()`: a 53-bit float in [0, 1).
    pub fn rand(&mut self) -> f64 {
        let a = self.mt.next_u32() >> 5;
        let b = self.mt.next_u32() >> 6;
        (f64::from(a) * 67_108_864.0 + f64::from(b)) / 9_007_199_254_740_992.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mt19937_reference_output() {
        // The reference MT19937 with init_genrand(5489) starts 3499211612, 581869302.
        let mut rng = LegacyRng::new(5489);
        assert_eq!(rng.mt.next_u32(), 3_499_211_612);
        assert_eq!(rng.mt.next_u32(), 581_869_302);
    }
}
