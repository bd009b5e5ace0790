//! numpy's `np.random.default_rng(seed)`: the PCG64 bit generator seeded through `SeedSequence`,
//! with the `Generator` draws gomdp needs bit for bit: `integers(n)` (which Gymnasium's
//! `Discrete.sample()` calls, so a port can replay an original's random actions) and
//! `uniform(low, high, size)` (which Gymnasium's classic-control `reset` calls to draw the
//! initial state, so a seeded port starts where Gymnasium starts).
//!
//! The generator is PCG64 (XSL-RR 128/64, `rand_pcg::Pcg64`, the same LCG and output function
//! as numpy's), seeded through numpy's `SeedSequence`, whose hashing is written out here.
//! The reference is numpy's `numpy/random/bit_generator.pyx` (`SeedSequence`),
//! `numpy/random/_generator.pyx` (`integers`, `uniform`) and
//! `numpy/random/src/distributions/distributions.c` (`random_uniform`, `next_double`).

use rand::Rng as _;
use rand_pcg::Pcg64;

use crate::error::{Error, Result};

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

    /// `Generator.random()`: a double in [0, 1) from the top 53 bits of one 64-bit output,
    /// `(next_u64 >> 11) * 2^-53` (numpy's `next_double`). It takes a fresh 64-bit output and
    /// leaves the buffered 32-bit half of [`NumpyGenerator::next_u32`] alone, as numpy does.
    pub fn next_double(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / 9_007_199_254_740_992.0)
    }

    /// `Generator.uniform(low, high)` for scalars: `low + (high - low) * next_double()`
    /// (numpy's `random_uniform`), one 64-bit output per draw.
    ///
    /// As numpy, a range `high - low` that is not finite or is negative is an error (numpy raises
    /// `OverflowError` and `ValueError`), and the generator is not advanced.
    pub fn uniform(&mut self, low: f64, high: f64) -> Result<f64> {
        let range = checked_range(low, high)?;
        Ok(low + range * self.next_double())
    }

    /// `Generator.uniform(low, high, size=n)` for scalar bounds: `n` draws in order.
    pub fn uniform_n(&mut self, low: f64, high: f64, n: usize) -> Result<Vec<f64>> {
        let range = checked_range(low, high)?;
        Ok((0..n).map(|_| low + range * self.next_double()).collect())
    }

    /// `Generator.uniform(low, high)` for array bounds of one length: component `i` is
    /// `low[i] + (high[i] - low[i]) * next_double()`, drawn in index order.
    ///
    /// Bounds of different lengths are an error (numpy would try to broadcast them; gomdp's
    /// callers never need broadcasting), and so is any component's range that
    /// [`NumpyGenerator::uniform`] rejects; either way the generator is not advanced.
    pub fn uniform_each(&mut self, low: &[f64], high: &[f64]) -> Result<Vec<f64>> {
        if low.len() != high.len() {
            return Err(Error::InvalidDistribution(format!(
                "uniform bounds have {} and {} components",
                low.len(),
                high.len()
            )));
        }
        let ranges = low.iter().zip(high).map(|(&l, &h)| checked_range(l, h)).collect::<Result<Vec<f64>>>()?;
        Ok(low.iter().zip(&ranges).map(|(&l, &r)| l + r * self.next_double()).collect())
    }
}

/// `high - low`, checked as numpy checks it: finite and non-negative.
fn checked_range(low: f64, high: f64) -> Result<f64> {
    let range = high - low;
    if !range.is_finite() {
        return Err(Error::InvalidDistribution(format!(
            "uniform range high - low = {high} - {low} is not finite"
        )));
    }
    if range < 0.0 {
        return Err(Error::InvalidDistribution(format!(
            "uniform range high - low = {high} - {low} is negative"
        )));
    }
    Ok(range)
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

    /// Hex floats as numpy 2.4.6 prints them with `float.hex`: `default_rng(seed)` then
    /// `uniform(-0.05, 0.05, size=4)`, `uniform([-pi, -1], [pi, 1])` and `uniform()`, in that order.
    #[test]
    fn uniform_matches_numpy() {
        let cases: [(u64, [&str; 4], [&str; 2], &str); 4] = [
            (0, ["0x1.c0cbca647ced0p-7", "-0x1.792e736320f47p-6", "-0x1.7808d4489d6d2p-5", "-0x1.8c0f80ec8f29dp-5"], ["0x1.f7e4ccda77c2cp+0", "0x1.a6a965e699006p-1"], "0x1.3698f6e301db6p-1"),
            (1, ["0x1.35e59496dac00p-10", "0x1.7105158c043bcp-5", "-0x1.2381235316a62p-5", "0x1.6f889bc9088e2p-5"], ["-0x1.2eab1281a7c5cp+0", "-0x1.3a0e0ba218790p-3"], "0x1.a7c8a2668bdcdp-1"),
            (123, ["0x1.2ac3ea39b2e5cp-6", "-0x1.6d8283a7b3db8p-5", "-0x1.ca299206fb5a4p-6", "-0x1.02900762623b2p-5"], ["-0x1.04a6e5887907cp+1", "0x1.3f95b3cd64264p-1"], "0x1.d8c0acf2e71cdp-1"),
            ((1 << 32) + 5, ["0x1.c14191ada5918p-6", "-0x1.7fbe5fa4f4660p-9", "0x1.40ee2bd26c4d4p-6", "0x1.034ec175ea346p-5"], ["0x1.e82bc7ecdc2c0p-3", "0x1.1b619de47ea40p-5"], "0x1.ae886c7cbae94p-3"),
        ];
        let pi = std::f64::consts::PI;
        for (seed, four, two, one) in cases {
            let mut r = NumpyGenerator::new(seed);
            let got = r.uniform_n(-0.05, 0.05, 4).unwrap();
            let want: Vec<f64> = four.iter().map(|h| parse_hex_f64(h)).collect();
            assert_eq!(got, want, "seed {seed}");
            let got = r.uniform_each(&[-pi, -1.0], &[pi, 1.0]).unwrap();
            let want: Vec<f64> = two.iter().map(|h| parse_hex_f64(h)).collect();
            assert_eq!(got, want, "seed {seed}");
            assert_eq!(r.uniform(0.0, 1.0).unwrap(), parse_hex_f64(one), "seed {seed}");
        }
    }

    #[test]
    fn uniform_draws_whole_words_between_buffered_halves() {
        // numpy 2.4.6: default_rng(7), then integers(5), uniform(), integers(5), integers(5)
        // gives 4, 0.8972138009695755, 3, 2: the second integers takes the high half of the
        // first word, because uniform draws a fresh 64-bit word.
        let mut r = NumpyGenerator::new(7);
        assert_eq!(r.integers(5), 4);
        assert_eq!(r.uniform(0.0, 1.0).unwrap(), 0.897_213_800_969_575_5);
        assert_eq!(r.integers(5), 3);
        assert_eq!(r.integers(5), 2);
    }

    #[test]
    fn bad_uniform_ranges_are_errors_that_do_not_advance_the_stream() {
        let mut r = NumpyGenerator::new(3);
        let msg = r.uniform(1.0, 0.0).unwrap_err().to_string();
        assert!(msg.contains("negative"), "{msg}");
        assert!(r.uniform(0.0, f64::INFINITY).unwrap_err().to_string().contains("not finite"));
        assert!(r.uniform(f64::NAN, 1.0).is_err());
        assert!(r.uniform_each(&[0.0, 0.0], &[1.0]).unwrap_err().to_string().contains("1 components"));
        assert!(r.uniform_each(&[0.0, 2.0], &[1.0, 1.0]).is_err());
        let mut fresh = NumpyGenerator::new(3);
        assert_eq!(r.next_u64(), fresh.next_u64());
        // A zero range is allowed and returns `low`, but still takes a draw.
        assert_eq!(r.uniform(2.5, 2.5).unwrap(), 2.5);
        fresh.next_u64();
        assert_eq!(r.next_u64(), fresh.next_u64());
    }

    /// Parses a C99 hex float such as `-0x1.8c0f80ec8f29dp-5` (Python's `float.hex`).
    fn parse_hex_f64(text: &str) -> f64 {
        let (sign, rest) = match text.strip_prefix('-') {
            Some(r) => (-1.0, r),
            None => (1.0, text),
        };
        let rest = rest.strip_prefix("0x").unwrap();
        let (mantissa, exponent) = rest.split_once('p').unwrap();
        let (int_part, frac_part) = mantissa.split_once('.').unwrap_or((mantissa, ""));
        let mut bits = u64::from_str_radix(int_part, 16).unwrap();
        for c in frac_part.chars() {
            bits = (bits << 4) | u64::from(c.to_digit(16).unwrap());
        }
        let exponent: i32 = exponent.parse().unwrap();
        // Exact: at most 53 significant bits, scaled by a power of two.
        sign * bits as f64 * 2f64.powi(exponent - 4 * frac_part.len() as i32)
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
