//! Distillation bench against the original's reference returns (docs/chemgymrl-reference.md §9), the initial-reward
//! bug of the `chemgymrl` mode and its fix.

use gomdp_chem::{DataSet, DistillBench, DistillConfig, wurtz_distill_heuristic};
use gomdp_core::{Action, Env};

/// Runs `actions` (or the heuristic of `level` when empty) from `reset(seed)`.
fn episode(data: DataSet, seed: u64, level: u8, actions: &[usize]) -> (String, bool, f64) {
    let mut env = DistillBench::new(&DistillConfig::new(data)).unwrap();
    env.reset(Some(seed)).unwrap();
    let salt = env.has_salt();
    let target = env.target().to_owned();
    let seq = if actions.is_empty() { wurtz_distill_heuristic(level, salt) } else { actions.to_vec() };
    let mut ret = 0.0;
    for a in seq {
        let (_, r, done, _, _) = env.step(&Action::Discrete(a)).unwrap();
        ret += r;
        if done {
            break;
        }
    }
    (target, salt, ret)
}

#[test]
fn heuristics_match_the_original_with_and_without_salt() {
    // Seeds 3 (4-ethyldecane, no salt) and 2 (dodecane, with NaCl) of the original.
    let (t, salt, l2) = episode(DataSet::ChemGymRL, 3, 2, &[]);
    assert_eq!((t.as_str(), salt), ("4-ethyldecane", false));
    assert!((l2 - 0.8).abs() < 1e-6, "{l2}");
    let (_, _, l3) = episode(DataSet::ChemGymRL, 3, 3, &[]);
    assert!((l3 - 0.8).abs() < 1e-6, "{l3}");
    let (t, salt, l2) = episode(DataSet::ChemGymRL, 2, 2, &[]);
    assert_eq!((t.as_str(), salt), ("dodecane", true));
    assert!((l2 - 0.3331).abs() < 1e-4, "{l2}");
    let (_, _, l3) = episode(DataSet::ChemGymRL, 2, 3, &[]);
    assert!((l3 - 5.0 / 6.0).abs() < 1e-6, "{l3}");
}

#[test]
fn heuristic_means_over_two_hundred_seeds_match_the_original() {
    let mean = |level| (0..200).map(|s| episode(DataSet::ChemGymRL, s, level, &[]).2).sum::<f64>() / 200.0;
    let (l2, l3) = (mean(2), mean(3));
    assert!((l2 - 0.5666).abs() < 1e-4, "{l2}");
    assert!((l3 - 0.8167).abs() < 1e-4, "{l3}");
}

#[test]
fn docs_lesson_matches_the_original() {
    // docs/chemgymrl-reference.md §9: the docs' lesson with dodecane + NaCl (seed 2) returns 0.5070838.
    let (_, salt, r) = episode(DataSet::ChemGymRL, 2, 2, &[9, 9, 9, 9, 28, 9, 9, 9, 9, 30]);
    assert!(salt);
    assert!((r - 0.5070838).abs() < 1e-6, "{r}");
}

#[test]
fn initial_reward_bug_is_kept_in_chemgymrl_mode_and_fixed_when_corrected() {
    // Ending at once with salt: the original's initial reward predates dissolution (-0.0202).
    let (_, _, r) = episode(DataSet::ChemGymRL, 2, 2, &[30]);
    assert!((r + 0.0202).abs() < 1e-4, "{r}");
    let (_, _, r) = episode(DataSet::Corrected, 2, 2, &[30]);
    assert!(r.abs() < 1e-3, "corrected no-op return {r}");
    // Without salt there is nothing to dissolve: both modes return exactly 0.
    let (_, _, r) = episode(DataSet::ChemGymRL, 3, 2, &[30]);
    assert!(r.abs() < 1e-12, "{r}");
}

#[test]
fn boiling_conserves_material_and_heating_an_empty_vessel_is_penalised() {
    let mut env = DistillBench::new(&DistillConfig::new(DataSet::ChemGymRL)).unwrap();
    env.reset(Some(3)).unwrap();
    let total = |env: &DistillBench, m: &str| env.vessels().iter().map(|v| v.vessel.mol(m)).sum::<f64>();
    let target = env.target().to_owned();
    for _ in 0..4 {
        env.step(&Action::Discrete(9)).unwrap();
        assert!((total(&env, "C6H14") - 4.0).abs() < 1e-9);
        assert!((total(&env, &target) - 1.0).abs() < 1e-9);
    }
    // All hexane has condensed into Beaker 1; the target stayed behind.
    assert!(env.vessels()[0].vessel.mol("C6H14") < 1e-9);
    assert!((env.vessels()[1].vessel.mol("C6H14") - 4.0).abs() < 1e-9);
    // Pour everything out of the boil vessel, then heat the empty vessel on the burner.
    env.step(&Action::Discrete(19)).unwrap();
    let (_, r, _, _, _) = env.step(&Action::Discrete(9)).unwrap();
    assert!((r + 0.1).abs() < 1e-12, "{r}");
}

#[test]
fn observation_has_layers_pvt_and_target() {
    let mut env = DistillBench::new(&DistillConfig::new(DataSet::ChemGymRL)).unwrap();
    let (obs, _) = env.reset(Some(2)).unwrap();
    assert_eq!(obs.len(), 330);
    // Boil vessel PVT: 297 K, 0.78 L of 1 L (hexane + dodecane + NaCl), pressure 0.
    assert!((obs[100] - 0.297).abs() < 1e-6);
    assert!((obs[101] - 0.780374).abs() < 1e-3, "{}", obs[101]);
    assert_eq!(obs[102], 0.0);
    assert_eq!(obs[103], 1.0);
}
