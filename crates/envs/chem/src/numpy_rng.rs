//! numpy's `np.random.default_rng(seed)` and its `integers(n)`, so that the original's random
//! actions can be replayed: gymnasium's `Discrete.sample()` is `integers(n)` on such a generator,
//! seeded by `action_space.seed(seed)`, which the original's `GenBench.reset(seed)` calls. So
//! `env.action_space.sample()` after `env.reset(seed=s)` plays a fixed action sequence per seed,
//! and spec §9's random-policy returns are means over those sequences.
//!
//! The generator is PCG64 (XSL-RR 128/64, `rand_pcg::Pcg64`, the same LCG and output function
//! as numpy's), seeded through numpy's `SeedSequence`, whose hashing is written out here.

use rand::Rng as _;
use rand_pcg::Pcg64;

/// `np.random.default_rng(seed)`: `Generator(PCG64(SeedSequence(seed)))`.
#[derive(Debug, Clone)]
pub struct NumpyGenerator {
    pcg: Pcg64,
    /// The high half of the last 64-bit output, which numpy's next 32-bit draw returns
    /// (`buffered_uint32`).
    half: Option<u32>,
}

/// `SeedSequence`'s hash constants (numpy/random/bit_generator.pyx).
const INIT_A: u32 = 0x43b0_d7e5;
const MULT_A: u32 = 0x931e_8875;
const INIT_B: u32 = 0x8b51_f9dd;
const MULT_B: u32 = 0x58f3_8ded;
const MIX_MULT_L: u32 = 0xca01_f9dd;
const MIX_MULT_R: u32 = 0x4973_f715;
/// `SeedSequence`'s pool size in 32-bit words.
const POOL: usize = 4;

impl NumpyGenerator {
    /// numpy's `default_rng(seed)` for a non-negative integer seed.
    #[must_use]
    pub fn new(seed: u64) -> NumpyGenerator {
        // The seed as little-endian 32-bit words, at least one.
        let entropy: Vec<u32> = if seed >> 32 == 0 { vec![seed as u32] } else { vec![seed as u32, (seed >> 32) as u32] };
        let mut hash_const = INIT_A;
        let mut hashmix = |value: u32| {
            let mut v = value ^ hash_const;
            hash_const = hash_const.wrapping_mul(MULT_A);
            v = v.wrapping_mul(hash_const);
            v ^ (v >> 16)
        };
        let mix = |x: u32, y: u32| {
            let r = MIX_MULT_L.wrapping_mul(x).wrapping_sub(MIX_MULT_R.wrapping_mul(y));
            r ^ (r >> 16)
        };
        let mut pool = [0u32; POOL];
        for (i, p) in pool.iter_mut().enumerate() {
            *p = hashmix(entropy.get(i).copied().unwrap_or(0));
        }
        for src in 0..POOL {
            for dst in 0..POOL {
                if src != dst {
                    let h = hashmix(pool[src]);
                    pool[dst] = mix(pool[dst], h);
                }
            }
        }
        for &e in entropy.iter().skip(POOL) {
            for p in &mut pool {
                let h = hashmix(e);
                *p = mix(*p, h);
            }
        }
        // generate_state(4, uint64): eight 32-bit words, paired little-endian into four 64-bit
        // ones; PCG64 takes (w0, w1) as its state and (w2, w3) as its stream, high word first.
        let mut hash_const = INIT_B;
        let words: Vec<u32> = (0..2 * POOL)
            .map(|i| {
                let mut v = pool[i % POOL] ^ hash_const;
                hash_const = hash_const.wrapping_mul(MULT_B);
                v = v.wrapping_mul(hash_const);
                v ^ (v >> 16)
            })
            .collect();
        let w = |k: usize| u64::from(words[2 * k]) | (u64::from(words[2 * k + 1]) << 32);
        let state = (u128::from(w(0)) << 64) | u128::from(w(1));
        let stream = (u128::from(w(2)) << 64) | u128::from(w(3));
        // numpy's pcg64_set_seed: inc = stream·2 + 1, state = 0, step, state += seed, step;
        // rand_pcg's new(state, stream) does the same.
        NumpyGenerator { pcg: Pcg64::new(state, stream), half: None }
    }

    /// The next 64-bit output (`random_raw()`).
    pub fn next_u64(&mut self) -> u64 {
        self.pcg.next_u64()
    }

    /// The next 32-bit draw as numpy's `Generator` takes it: the low half of a fresh 64-bit
    /// output, then its high half.
    pub fn next_u32(&mut self) -> u32 {
        if let Some(h) = self.half.take() {
            return h;
        }
        let next = self.pcg.next_u64();
        self.half = Some((next >> 32) as u32);
        next as u32
    }

    /// `Generator.integers(n)` for a scalar `n` ≥ 1: a value in 0..n by Lemire's bounded method on
    /// 32-bit draws (numpy's `buffered_bounded_lemire_uint32`). `n` ≤ 1 returns 0 without a
    /// draw, as numpy does for a one-value range (it raises for `n = 0`).
    pub fn integers(&mut self, n: u32) -> u32 {
        if n <= 1 {
            return 0;
        }
        let mut m = u64::from(self.next_u32()) * u64::from(n);
        if (m as u32) < n {
            let threshold = n.wrapping_neg() % n;
            while (m as u32) < threshold {
                m = u64::from(self.next_u32()) * u64::from(n);
            }
        }
        (m >> 32) as u32
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn outputs_match_numpy() {
        // Printed by numpy 2.4.6: PCG64(seed).random_raw(3) and default_rng(seed).integers(41).
        let cases: [(u64, [u64; 3], [u32; 20]); 4] = [
            (0, [0xa30f_ebcf_d9c2_825f, 0x4510_bdf8_82d9_d721, 0x0a7d_3da9_4ecd_e8b8], [34, 26, 20, 11, 12, 1, 3, 0, 7, 33, 26, 37, 20, 24, 39, 29, 25, 22, 22, 38]),
            (1, [0x8306_bdf3_7922_e4ff, 0xf351_96bb_c152_a866, 0x24e7_a4f6_08ec_18cd], [19, 20, 30, 38, 1, 5, 33, 38, 10, 12, 35, 17, 11, 33, 10, 16, 26, 22, 3, 1]),
            (99, [0x818b_39ed_f54a_e299, 0x90a9_d85d_c1f5_7127, 0x830c_eca1_2d85_6e0a], [39, 20, 31, 23, 7, 20, 38, 39, 39, 25, 12, 23, 26, 11, 39, 22, 14, 19, 4, 25]),
            ((1 << 32) + 5, [0xc632_3ec3_21de_b8d1, 0x7881_4821_c73a_0583, 0xb225_36d8_e0ec_17c0], [5, 31, 31, 19, 36, 28, 34, 33, 33, 22, 23, 21, 24, 8, 36, 2, 11, 19, 1, 40]),
        ];
        for (seed, raw, ints) in cases {
            let mut r = NumpyGenerator::new(seed);
            assert_eq!([r.next_u64(), r.next_u64(), r.next_u64()], raw, "seed {seed}");
            let mut r = NumpyGenerator::new(seed);
            let got: Vec<u32> = (0..20).map(|_| r.integers(41)).collect();
            assert_eq!(got, ints, "seed {seed}");
        }
    }

    #[test]
    fn integers_stay_in_range_and_are_uniform() {
        let mut r = NumpyGenerator::new(7);
        let mut counts = [0u32; 31];
        for _ in 0..31_000 {
            counts[r.integers(31) as usize] += 1;
        }
        // 1000 expected per value; 5 standard deviations is ±158.
        assert!(counts.iter().all(|&c| (842..=1158).contains(&c)), "{counts:?}");
        assert_eq!(r.integers(1), 0);
        assert_eq!(r.integers(0), 0);
    }
}
