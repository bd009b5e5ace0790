//! Extraction bench against the original's reference returns (spec §9, `chemgymrl` data set),
//! and its penalty, end action and corrected mode.

use gomdp_chem::{DataSet, ExtractBench, ExtractConfig, ExtractKind, water_oil_heuristic, wurtz_extract_heuristic};
use gomdp_core::{Action, Env};

/// Runs `actions` from `reset(seed)`; returns the target and the return (and the step rewards).
fn episode(kind: ExtractKind, data: DataSet, seed: u64, actions: &[usize]) -> (String, f64, Vec<f64>) {
    let mut env = ExtractBench::new(kind, &ExtractConfig::new(data)).unwrap();
    env.reset(Some(seed)).unwrap();
    let target = env.target().to_owned();
    let mut rewards = Vec::new();
    for &a in actions {
        let (_, r, done, _, _) = env.step(&Action::Discrete(a)).unwrap();
        rewards.push(r);
        if done {
            break;
        }
    }
    (target, rewards.iter().sum(), rewards)
}

#[test]
fn wurtz_extract_heuristics_match_the_original() {
    // Spec §9: seeds 2, 10, 5, 1, 9 draw dodecane, 5-MU, 5,6-DMD, 4,5-DEO, NaCl.
    let cases = [
        (2u64, "dodecane", 0.510567, 0.654272),
        (10, "5-methylundecane", 0.510567, 0.654272),
        (5, "5,6-dimethyldecane", 0.510629, 0.654273),
        (1, "4,5-diethyloctane", 0.510723, 0.654273),
        (9, "NaCl", 0.411101, 0.493511),
    ];
    for (seed, name, l2, l3) in cases {
        let (t, r2, _) = episode(ExtractKind::WurtzV2, DataSet::ChemGymRL, seed, &wurtz_extract_heuristic(2));
        assert_eq!(t, name);
        // The reference values are printed to 6 decimals: allow the rounding plus 1e-6.
        assert!((r2 - l2).abs() < 1.5e-6, "{name} level 2: {r2}");
        let (_, r3, _) = episode(ExtractKind::WurtzV2, DataSet::ChemGymRL, seed, &wurtz_extract_heuristic(3));
        assert!((r3 - l3).abs() < 1.5e-6, "{name} level 3: {r3}");
    }
}

#[test]
fn water_oil_lesson_and_heuristics_match_the_original() {
    let lesson = [33, 39, 39, 9, 39, 39, 4, 4, 4, 4, 24, 40];
    for seq in [lesson.to_vec(), water_oil_heuristic(2)] {
        let (t, r, _) = episode(ExtractKind::WaterOilV0, DataSet::ChemGymRL, 0, &seq);
        assert_eq!(t, "NaCl");
        assert!((r - 0.8213018800367559).abs() < 1e-6, "{seq:?}: {r}");
    }
    let (_, r3, _) = episode(ExtractKind::WaterOilV0, DataSet::ChemGymRL, 0, &water_oil_heuristic(3));
    assert!((r3 - 0.968067).abs() < 1.5e-6, "{r3}");
}

#[test]
fn level_two_does_not_depend_on_the_layer_seed() {
    // Spec §9: the L2 return is independent of the layer image's random stream.
    let (_, a, _) = episode(ExtractKind::WurtzV2, DataSet::ChemGymRL, 2, &wurtz_extract_heuristic(2));
    let (_, b, _) = episode(ExtractKind::WurtzV2, DataSet::ChemGymRL, 16, &wurtz_extract_heuristic(2));
    assert!((a - b).abs() < 1e-9);
}

#[test]
fn ending_at_once_and_pouring_everything_out_return_zero() {
    let (_, r, rewards) = episode(ExtractKind::WurtzV2, DataSet::ChemGymRL, 2, &[40]);
    assert_eq!(rewards.len(), 1);
    assert!(r.abs() < 1e-12, "{r}");
    // A proportional split leaves the purity reward unchanged (spec §4).
    let (_, r, _) = episode(ExtractKind::WurtzV2, DataSet::ChemGymRL, 2, &[24, 40]);
    assert!(r.abs() < 1e-9, "{r}");
}

#[test]
fn overflow_costs_a_tenth_and_episodes_last_fifty_steps() {
    // A 0.1 L pour fits into the 0.69 L extraction vessel; each 0.5 L pour then overflows.
    let (_, _, rewards) = episode(ExtractKind::WurtzV2, DataSet::ChemGymRL, 2, &[25, 29, 29]);
    assert_eq!(rewards[0], 0.0);
    assert!((rewards[1] + 0.1).abs() < 1e-12 && (rewards[2] + 0.1).abs() < 1e-12, "{rewards:?}");
    let mut env = ExtractBench::new(ExtractKind::WurtzV2, &ExtractConfig::new(DataSet::ChemGymRL)).unwrap();
    env.reset(Some(3)).unwrap();
    for k in 0..50 {
        let (_, _, done, truncated, _) = env.step(&Action::Discrete(37)).unwrap();
        assert!(!truncated);
        assert_eq!(done, k == 49);
    }
    assert!(env.step(&Action::Discrete(37)).is_err());

}

#[test]
fn observations_are_layer_images_and_targets() {
    let mut env = ExtractBench::new(ExtractKind::WurtzV2, &ExtractConfig::new(DataSet::ChemGymRL)).unwrap();
    let (obs, _) = env.reset(Some(2)).unwrap();
    assert_eq!(obs.len(), 321);
    assert!(env.observation_space().contains(&Action::Continuous(obs.clone())));
    // Beaker 1 is empty: all air (0.65); targets one-hot for dodecane (index 0).
    assert!(obs[107..207].iter().all(|x| (*x - 0.65).abs() < 1e-7));
    assert_eq!(&obs[207..214], &[1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
    let mut wo = ExtractBench::new(ExtractKind::WaterOilV0, &ExtractConfig::new(DataSet::ChemGymRL)).unwrap();
    let (obs, _) = wo.reset(Some(0)).unwrap();
    assert_eq!(obs.len(), 202);
}

#[test]
fn corrected_mode_runs_the_same_heuristics_and_is_reproducible() {
    for kind in [ExtractKind::WurtzV2, ExtractKind::WaterOilV0] {
        let seq = if kind == ExtractKind::WurtzV2 { wurtz_extract_heuristic(3) } else { water_oil_heuristic(3) };
        let (_, a, _) = episode(kind, DataSet::Corrected, 4, &seq);
        let (_, b, _) = episode(kind, DataSet::Corrected, 4, &seq);
        assert!(a.is_finite() && a == b, "{a} {b}");
        assert!(a > 0.0, "{kind:?} corrected return {a}");
    }
}

/// numpy's `np.random.default_rng(seed)`: `SeedSequence(seed)` hashed into a `PCG64`
/// (XSL-RR 128/64), and `Generator.integers(n)` for a scalar (Lemire's bounded method on
/// 32-bit draws, each 64-bit output giving its low then its high half). gymnasium's
/// `Discrete.sample()` is `integers(n)` on such a generator, seeded by `action_space.seed(seed)`,
/// which the original's `GenBench.reset(seed)` calls: so `env.action_space.sample()` after
/// `env.reset(seed=s)` plays these actions.
struct NumpyRng {
    state: u128,
    inc: u128,
    half: Option<u32>,
}

impl NumpyRng {
    const MULT: u128 = 0x2360_ed05_1fc6_5da4_4385_df64_9fcc_f645;

    fn new(seed: u64) -> NumpyRng {
        // SeedSequence: the seed's 32-bit words (at least one) mixed into a pool of 4.
        const MULT_A: u32 = 0x931e_8875;
        const MULT_B: u32 = 0x58f3_8ded;
        let entropy: Vec<u32> = if seed >> 32 == 0 { vec![seed as u32] } else { vec![seed as u32, (seed >> 32) as u32] };
        let mut hash_const = 0x43b0_d7e5u32;
        let mut hashmix = |value: u32| {
            let mut v = value ^ hash_const;
            hash_const = hash_const.wrapping_mul(MULT_A);
            v = v.wrapping_mul(hash_const);
            v ^ (v >> 16)
        };
        let mix = |x: u32, y: u32| {
            let r = 0xca01_f9ddu32.wrapping_mul(x).wrapping_sub(0x4973_f715u32.wrapping_mul(y));
            r ^ (r >> 16)
        };
        let mut pool = [0u32; 4];
        for (i, p) in pool.iter_mut().enumerate() {
            *p = hashmix(entropy.get(i).copied().unwrap_or(0));
        }
        for src in 0..4 {
            for dst in 0..4 {
                if src != dst {
                    let h = hashmix(pool[src]);
                    pool[dst] = mix(pool[dst], h);
                }
            }
        }
        for &e in entropy.iter().skip(4) {
            for p in &mut pool {
                let h = hashmix(e);
                *p = mix(*p, h);
            }
        }
        // generate_state(4, uint64): 8 words, pairs read little-endian.
        let mut hash_const = 0x8b51_f9ddu32;
        let words: Vec<u32> = (0..8)
            .map(|i| {
                let mut v = pool[i % 4] ^ hash_const;
                hash_const = hash_const.wrapping_mul(MULT_B);
                v = v.wrapping_mul(hash_const);
                v ^ (v >> 16)
            })
            .collect();
        let w = |k: usize| u64::from(words[2 * k]) | (u64::from(words[2 * k + 1]) << 32);
        let (seed128, inc128) = ((u128::from(w(0)) << 64) | u128::from(w(1)), (u128::from(w(2)) << 64) | u128::from(w(3)));
        let mut rng = NumpyRng { state: 0, inc: (inc128 << 1) | 1, half: None };
        rng.step();
        rng.state = rng.state.wrapping_add(seed128);
        rng.step();
        rng
    }

    fn step(&mut self) {
        self.state = self.state.wrapping_mul(Self::MULT).wrapping_add(self.inc);
    }

    fn next_u64(&mut self) -> u64 {
        self.step();
        let (hi, lo) = ((self.state >> 64) as u64, self.state as u64);
        (hi ^ lo).rotate_right((self.state >> 122) as u32)
    }

    fn next_u32(&mut self) -> u32 {
        if let Some(h) = self.half.take() {
            return h;
        }
        let next = self.next_u64();
        self.half = Some((next >> 32) as u32);
        next as u32
    }

    /// `Generator.integers(n)` (0 ≤ value < n).
    fn integers(&mut self, n: u32) -> usize {
        let bound = u64::from(n);
        let mut m = u64::from(self.next_u32()) * bound;
        if (m as u32) < n {
            let threshold = (u32::MAX - (n - 1)) % n;
            while (m as u32) < threshold {
                m = u64::from(self.next_u32()) * bound;
            }
        }
        (m >> 32) as usize
    }
}

#[test]
fn the_numpy_generator_matches_numpy() {
    // Values printed by numpy 2.4.6: PCG64(seed).random_raw(3) and default_rng(seed).integers(41).
    let cases: [(u64, [u64; 3], [usize; 20]); 4] = [
        (0, [0xa30f_ebcf_d9c2_825f, 0x4510_bdf8_82d9_d721, 0x0a7d_3da9_4ecd_e8b8], [34, 26, 20, 11, 12, 1, 3, 0, 7, 33, 26, 37, 20, 24, 39, 29, 25, 22, 22, 38]),
        (1, [0x8306_bdf3_7922_e4ff, 0xf351_96bb_c152_a866, 0x24e7_a4f6_08ec_18cd], [19, 20, 30, 38, 1, 5, 33, 38, 10, 12, 35, 17, 11, 33, 10, 16, 26, 22, 3, 1]),
        (99, [0x818b_39ed_f54a_e299, 0x90a9_d85d_c1f5_7127, 0x830c_eca1_2d85_6e0a], [39, 20, 31, 23, 7, 20, 38, 39, 39, 25, 12, 23, 26, 11, 39, 22, 14, 19, 4, 25]),
        ((1 << 32) + 5, [0xc632_3ec3_21de_b8d1, 0x7881_4821_c73a_0583, 0xb225_36d8_e0ec_17c0], [5, 31, 31, 19, 36, 28, 34, 33, 33, 22, 23, 21, 24, 8, 36, 2, 11, 19, 1, 40]),
    ];
    for (seed, raw, ints) in cases {
        let mut r = NumpyRng::new(seed);
        assert_eq!([r.next_u64(), r.next_u64(), r.next_u64()], raw, "seed {seed}");
        let mut r = NumpyRng::new(seed);
        let got: Vec<usize> = (0..20).map(|_| r.integers(41)).collect();
        assert_eq!(got, ints, "seed {seed}");
    }
}

/// Mean return of episodes `seeds`, each reset with its seed and played with the actions that
/// the original's `env.action_space.sample()` gives after `env.reset(seed=s)` (50 at most).
fn gymnasium_random_mean(kind: ExtractKind, seeds: std::ops::Range<u64>) -> (f64, f64) {
    let mut env = ExtractBench::new(kind, &ExtractConfig::new(DataSet::ChemGymRL)).unwrap();
    let n = (seeds.end - seeds.start) as f64;
    let returns: Vec<f64> = seeds
        .map(|s| {
            env.reset(Some(s)).unwrap();
            let mut rng = NumpyRng::new(s);
            let mut ret = 0.0;
            loop {
                let (_, r, done, _, _) = env.step(&Action::Discrete(rng.integers(41))).unwrap();
                ret += r;
                if done {
                    return ret;
                }
            }
        })
        .collect();
    let mean = returns.iter().sum::<f64>() / n;
    let sd = (returns.iter().map(|r| (r - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
    (mean, sd / n.sqrt())
}

#[test]
fn random_returns_match_the_original_on_its_own_action_sequences() {
    // Spec §9's random-policy numbers are `env.action_space.sample()` after `env.reset(seed=s)`:
    // ExT over seeds 0-199 (-0.821 ± 0.043, the ± the standard error) and water/oil over seeds
    // 0-99 (-3.23, printed without an error). Replaying those action sequences reproduces both:
    // the water/oil number is a low draw of 100 episodes (their s.e. is 0.19), not a different
    // behaviour, while gomdp's `--policy random` (other sequences) averages about -2.7.
    // Tolerances: the printed rounding plus what the original's unseeded layer-image stream
    // moves (water/oil: 0.003 over three numba seeds of a transcription of the original).
    let (oil, oil_se) = gymnasium_random_mean(ExtractKind::WaterOilV0, 0..100);
    assert!((oil + 3.23).abs() < 0.01, "water/oil seeds 0-99: {oil} ± {oil_se}");
    assert!((oil_se - 0.19).abs() < 0.01, "{oil_se}");
    let (ext, ext_se) = gymnasium_random_mean(ExtractKind::WurtzV2, 0..200);
    assert!((ext + 0.821).abs() < 0.02, "ExT seeds 0-199: {ext} ± {ext_se}");
    assert!((ext_se - 0.043).abs() < 0.002, "{ext_se}");
}

#[test]
fn pouring_everything_out_and_back_keeps_its_volume() {
    // The waste vessel lacks every material, so the original's ration() re-creates each one:
    // the dissolved Na⁺ keeps its liquid phase (0.856 g/cm³, the class's solid is 0.968), so the
    // 0.181 L of the extraction vessel stay 0.181 L in the waste and come back whole.
    let mut env = ExtractBench::new(ExtractKind::WaterOilV0, &ExtractConfig::new(DataSet::ChemGymRL)).unwrap();
    env.reset(Some(0)).unwrap();
    let full = env.vessels()[0].vessel.filled_volume();
    assert!((full - 0.181178).abs() < 1e-6, "{full}");
    let (_, r, _, _, _) = env.step(&Action::Discrete(24)).unwrap();
    assert_eq!(r, 0.0);
    let waste = env.vessels()[2].vessel.filled_volume();
    assert!((waste - full).abs() < 1e-12, "waste {waste} of {full}");
    assert_eq!(env.vessels()[2].vessel.portion("Na").unwrap().material.phase, gomdp_chem::Phase::Liquid);
    env.step(&Action::Discrete(19)).unwrap();
    assert!((env.vessels()[0].vessel.filled_volume() - full).abs() < 1e-12);
    let (_, r, done, _, _) = env.step(&Action::Discrete(40)).unwrap();
    assert!(done && r.abs() < 1e-12, "{r}");
}

#[test]
fn a_full_vessel_takes_back_what_it_poured_out() {
    // Seed 503's `action_space.sample()` actions, which never drain (so the layer images do not
    // matter): two overflows leave the extraction vessel at exactly 1 L, 0.4 L go to the waste
    // and come back at step 9 without an overflow, as in the original, whose code (transcribed;
    // it returns the spec's 0.8213018800367559 for the docs lesson) gives -4.699377508010289.
    let actions = [10, 16, 29, 10, 11, 28, 27, 21, 16, 36, 30, 6, 12, 33, 35, 14, 17, 40];
    let mut rng = NumpyRng::new(503);
    assert_eq!(actions.to_vec(), (0..actions.len()).map(|_| rng.integers(41)).collect::<Vec<_>>());
    let (_, ret, rewards) = episode(ExtractKind::WaterOilV0, DataSet::ChemGymRL, 503, &actions);
    let penalties: Vec<usize> = (0..rewards.len() - 1).filter(|&k| rewards[k] != 0.0).map(|k| k + 1).collect();
    assert_eq!(penalties, vec![6, 7, 11, 14], "{rewards:?}");
    assert!((ret + 4.699377508010289).abs() < 1e-9, "{ret}");
}
