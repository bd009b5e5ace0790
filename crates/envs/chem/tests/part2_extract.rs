//! Extraction bench against the original's reference returns (docs/chemgymrl-reference.md §9, `chemgymrl` data set),
//! and its penalty, end action and corrected mode.

use gomdp_chem::{DataSet, ExtractBench, ExtractConfig, ExtractKind, NumpyGenerator, water_oil_heuristic, wurtz_extract_heuristic};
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
    // docs/chemgymrl-reference.md §9: seeds 2, 10, 5, 1, 9 draw dodecane, 5-MU, 5,6-DMD, 4,5-DEO, NaCl.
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
    // Bit for bit: `LayerState::mix` follows the original's float32/float64 arithmetic (numba's
    // types), so the docs lesson's reference value and the transcription's L3 value are exact. With
    // the arithmetic in f64 they differ by 1.2e-8.
    let lesson = [33, 39, 39, 9, 39, 39, 4, 4, 4, 4, 24, 40];
    for seq in [lesson.to_vec(), water_oil_heuristic(2)] {
        let (t, r, _) = episode(ExtractKind::WaterOilV0, DataSet::ChemGymRL, 0, &seq);
        assert_eq!(t, "NaCl");
        assert_eq!(r.to_bits(), 0.8213018800367559f64.to_bits(), "{seq:?}: {r}");
    }
    let (_, r3, _) = episode(ExtractKind::WaterOilV0, DataSet::ChemGymRL, 0, &water_oil_heuristic(3));
    assert!((r3 - 0.968067).abs() < 1.5e-6, "{r3}");
    assert_eq!(r3.to_bits(), 0.9680668679727984f64.to_bits(), "{r3}");
}

#[test]
fn level_two_does_not_depend_on_the_layer_seed() {
    // docs/chemgymrl-reference.md §9: the L2 return is independent of the layer image's random stream.
    let (_, a, _) = episode(ExtractKind::WurtzV2, DataSet::ChemGymRL, 2, &wurtz_extract_heuristic(2));
    let (_, b, _) = episode(ExtractKind::WurtzV2, DataSet::ChemGymRL, 16, &wurtz_extract_heuristic(2));
    assert!((a - b).abs() < 1e-9);
}

#[test]
fn ending_at_once_and_pouring_everything_out_return_zero() {
    let (_, r, rewards) = episode(ExtractKind::WurtzV2, DataSet::ChemGymRL, 2, &[40]);
    assert_eq!(rewards.len(), 1);
    assert!(r.abs() < 1e-12, "{r}");
    // A proportional split leaves the purity reward unchanged (docs/chemgymrl-reference.md §4).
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

/// Mean return of episodes `seeds`, each reset with its seed and played with the actions that
/// the original's `env.action_space.sample()` gives after `env.reset(seed=s)` (50 at most).
fn gymnasium_random_mean(kind: ExtractKind, seeds: std::ops::Range<u64>) -> (f64, f64) {
    let mut env = ExtractBench::new(kind, &ExtractConfig::new(DataSet::ChemGymRL)).unwrap();
    let n = (seeds.end - seeds.start) as f64;
    let returns: Vec<f64> = seeds
        .map(|s| {
            env.reset(Some(s)).unwrap();
            let mut rng = NumpyGenerator::new(s);
            let mut ret = 0.0;
            loop {
                let (_, r, done, _, _) = env.step(&Action::Discrete(rng.integers(41) as usize)).unwrap();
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
    // docs/chemgymrl-reference.md §9's random-policy numbers are `env.action_space.sample()` after `env.reset(seed=s)`:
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
    // it returns the reference 0.8213018800367559 of docs/chemgymrl-reference.md §9 for the docs lesson) gives -4.699377508010289.
    let actions = [10, 16, 29, 10, 11, 28, 27, 21, 16, 36, 30, 6, 12, 33, 35, 14, 17, 40];
    let mut rng = NumpyGenerator::new(503);
    assert_eq!(actions.to_vec(), (0..actions.len()).map(|_| rng.integers(41) as usize).collect::<Vec<_>>());
    let (_, ret, rewards) = episode(ExtractKind::WaterOilV0, DataSet::ChemGymRL, 503, &actions);
    let penalties: Vec<usize> = (0..rewards.len() - 1).filter(|&k| rewards[k] != 0.0).map(|k| k + 1).collect();
    assert_eq!(penalties, vec![6, 7, 11, 14], "{rewards:?}");
    assert!((ret + 4.699377508010289).abs() < 1e-9, "{ret}");
}

#[test]
fn pouring_from_a_stock_vessel_takes_no_layer_draws() {
    // Seed 5's `action_space.sample()` actions pour hexane (27) and water (33) from the stock
    // vessels, then drain 2 pixels (0). The original's stock vessels have an air-only image, which
    // takes no draws, so the drain reads an image drawn from the same stream position as the
    // original's: the transcription of the original's code (numba's stream seeded as here) returns
    // -1.9448974981644167. Drawing the stock vessels' images (100 draws each) gave -1.96974.
    let actions = [27, 33, 0, 33, 19, 21, 25, 11, 40];
    let mut rng = NumpyGenerator::new(5);
    assert_eq!(actions.to_vec(), (0..actions.len()).map(|_| rng.integers(41) as usize).collect::<Vec<_>>());
    let (_, ret, _) = episode(ExtractKind::WaterOilV0, DataSet::ChemGymRL, 5, &actions);
    assert!((ret + 1.9448974981644167).abs() < 1e-12, "{ret}");
}
