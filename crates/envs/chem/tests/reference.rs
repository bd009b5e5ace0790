//! Alignment with the original ChemGymRL (docs/chemgymrl-reference.md §9 reference runs, chemgymrl/chemgymrl@ab8227b):
//! heuristic returns per target and over seeds, target draws per seed, initial vessels.

use gomdp_chem::{DataSet, ReactionBench, ReactionBenchConfig, ReactionBenchKind, ReactionPolicy};
use gomdp_core::{Env, EnvOptions, Registry};

/// Runs one episode of `kind` from `seed` with `policy`; returns (target, return, bench).
fn episode(kind: ReactionBenchKind, data: DataSet, seed: u64, policy: &mut ReactionPolicy) -> (String, f64, ReactionBench) {
    let mut env = ReactionBench::new(kind, &ReactionBenchConfig::new(data)).unwrap();
    let (mut obs, _) = env.reset(Some(seed)).unwrap();
    let mut ret = 0.0;
    loop {
        let action = policy.act(&obs);
        let (next, reward, terminated, truncated, _) = env.step(&action).unwrap();
        ret += reward;
        obs = next;
        if terminated || truncated {
            break;
        }
    }
    (env.target().to_owned(), ret, env)
}

fn check(kind: ReactionBenchKind, policy: ReactionPolicy, seed: u64, target: &str, expect: f64, tol: f64) {
    let (got_target, ret, _) = episode(kind, DataSet::ChemGymRL, seed, &mut policy.clone());
    assert_eq!(got_target, target, "seed {seed}");
    assert!((ret - expect).abs() <= tol, "{target} (seed {seed}): return {ret:.7}, reference {expect} ± {tol}");
}

/// docs/chemgymrl-reference.md §9 requires agreement within 2e-5 (the original's own scipy versions differ by ≤ 1e-7).
const TOL: f64 = 2e-5;

#[test]
fn wurtz_heuristic_returns_match_the_original_per_target() {
    let wurtz = ReactionPolicy::WurtzHeuristic { n_targets: 7 };
    for (seed, target, expect) in [
        (2, "dodecane", 0.449358),
        (10, "5-methylundecane", 0.270060),
        (3, "4-ethyldecane", 0.270394),
        (5, "5,6-dimethyldecane", 0.449440),
        (0, "4-ethyl-5-methylnonane", 0.270388),
        (1, "4,5-diethyloctane", 0.449917),
        (9, "NaCl", 2.079276),
    ] {
        check(ReactionBenchKind::GenWurtzV2, wurtz.clone(), seed, target, expect, TOL);
    }
}

#[test]
fn wurtz_dodecane_final_amounts_match_the_original() {
    let (_, _, env) = episode(ReactionBenchKind::GenWurtzV2, DataSet::ChemGymRL, 2, &mut ReactionPolicy::WurtzHeuristic { n_targets: 7 });
    let rv = &env.vessels()[0];
    for (name, expect) in [("1-chlorohexane", 0.101284), ("Na", 2.101284), ("dodecane", 0.449358), ("NaCl", 0.898716), ("diethyl ether", 4.0)] {
        assert!((rv.mol(name) - expect).abs() < TOL, "{name}: {} vs {expect}", rv.mol(name));
    }
    assert!((rv.temperature - 299.443).abs() < 1e-3, "{}", rv.temperature);
}

#[test]
fn fict_heuristic_returns_match_the_original_per_target() {
    let seeds = target_seeds("FictReact-v2");
    for (target, expect) in [("fict_E", 0.855762), ("fict_F", 0.996951), ("fict_G", 0.997040), ("fict_H", 0.997040), ("fict_I", 0.286320)] {
        let seed = seeds.iter().find(|(_, t)| t == target).map(|(s, _)| *s).unwrap();
        check(ReactionBenchKind::FictV2, ReactionPolicy::FictHeuristic, seed, target, expect, TOL);
    }
}

fn seed_to_target() -> serde_json::Value {
    let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/seed_to_target.json")).unwrap();
    serde_json::from_str(&text).unwrap()
}

fn target_seeds(env: &str) -> Vec<(u64, String)> {
    seed_to_target()[env].as_array().unwrap().iter().enumerate().map(|(s, t)| (s as u64, t.as_str().unwrap().to_owned())).collect()
}

#[test]
fn reset_seed_draws_the_original_target_for_seeds_0_to_39() {
    for (id, kind) in [("GenWurtzReact-v2", ReactionBenchKind::GenWurtzV2), ("GenWurtzReact-v0", ReactionBenchKind::GenWurtzV0), ("FictReact-v2", ReactionBenchKind::FictV2)] {
        let mut env = ReactionBench::new(kind, &ReactionBenchConfig::new(DataSet::ChemGymRL)).unwrap();
        for (seed, target) in target_seeds(id) {
            env.reset(Some(seed)).unwrap();
            assert_eq!(env.target(), target, "{id} seed {seed}");
        }
    }
}

fn mean_heuristic_return(kind: ReactionBenchKind, mut policy: ReactionPolicy, seeds: std::ops::Range<u64>) -> f64 {
    let n = (seeds.end - seeds.start) as f64;
    seeds.map(|seed| episode(kind, DataSet::ChemGymRL, seed, &mut policy).1).sum::<f64>() / n
}

#[test]
fn heuristic_means_over_seeds_0_to_199_match_the_original() {
    // docs/chemgymrl-reference.md §9: 0.6187 (Wurtz) and 0.8366 (fictitious), quoted to 4 decimals.
    let wurtz = mean_heuristic_return(ReactionBenchKind::GenWurtzV2, ReactionPolicy::WurtzHeuristic { n_targets: 7 }, 0..200);
    assert!((wurtz - 0.6187).abs() < 5e-5, "{wurtz}");
    let fict = mean_heuristic_return(ReactionBenchKind::FictV2, ReactionPolicy::FictHeuristic, 0..200);
    assert!((fict - 0.8366).abs() < 5e-5, "{fict}");
}

#[test]
fn every_registered_id_builds_and_runs_through_the_registry() {
    let mut reg = Registry::new();
    gomdp_chem::register(&mut reg);
    for id in gomdp_chem::REACTION_BENCH_IDS {
        let mut env = reg.make(id, &EnvOptions::new()).unwrap();
        let (obs, _) = env.reset(Some(3)).unwrap();
        assert_eq!(obs.len(), env.observation_space().flat_dim());
        assert!(env.observation_space().contains_flat(&obs));
    }
    assert!(reg.make("gomdp/GenWurtzReact-v2", &EnvOptions::new().with("data", "nonsense")).is_err());
    assert!(reg.make("gomdp/GenWurtzReact-v2", &EnvOptions::new().with("rtl", 1e-3)).is_err());
}

/// Runs FictReact-v2 / GenWurtzReact-v2 from `seed` with the same action every step.
fn constant_action_return(kind: ReactionBenchKind, seed: u64, action: [f32; 5]) -> (String, f64, ReactionBench) {
    let mut env = ReactionBench::new(kind, &ReactionBenchConfig::new(DataSet::ChemGymRL)).unwrap();
    env.reset(Some(seed)).unwrap();
    let mut ret = 0.0;
    for _ in 0..20 {
        ret += env.step(&gomdp_core::Action::Continuous(action.to_vec())).unwrap().1;
    }
    (env.target().to_owned(), ret, env)
}

#[test]
fn cold_reservoir_changes_the_wurtz_return_by_only_1e_6() {
    // docs/chemgymrl-reference.md §9: the dodecane mask with a 156 K reservoir gives 0.449357 (T -> 262.56 K); E_a = 1 J/mol.
    let (target, ret, env) = constant_action_return(ReactionBenchKind::GenWurtzV2, 2, [0.0, 1.0, 0.0, 0.0, 1.0]);
    assert_eq!(target, "dodecane");
    assert!((ret - 0.449357).abs() < TOL, "{ret}");
    assert!((env.vessels()[0].temperature - 262.56).abs() < 0.01, "{}", env.vessels()[0].temperature);
}

#[test]
fn fict_all_reactants_hot_every_step_matches_the_original() {
    // docs/chemgymrl-reference.md §9: "all reactants hot every step": E 0.354983, F/G/H 0.026511, I -0.105478.
    let seeds = target_seeds("FictReact-v2");
    for (target, expect) in [("fict_E", 0.354983), ("fict_F", 0.026511), ("fict_G", 0.026511), ("fict_H", 0.026511), ("fict_I", -0.105478)] {
        let seed = seeds.iter().find(|(_, t)| t == target).map(|(s, _)| *s).unwrap();
        let (_, ret, _) = constant_action_return(ReactionBenchKind::FictV2, seed, [1.0; 5]);
        assert!((ret - expect).abs() < TOL, "{target}: {ret} vs {expect}");
    }
    // A static mask for fict_I ([1, 0, 0, 0, 0], no reagent) gives exactly 0.
    let seed = seeds.iter().find(|(_, t)| t == "fict_I").map(|(s, _)| *s).unwrap();
    assert_eq!(constant_action_return(ReactionBenchKind::FictV2, seed, [1.0, 0.0, 0.0, 0.0, 0.0]).1, 0.0);
}

#[test]
fn uniform_target_means_match_the_original() {
    // docs/chemgymrl-reference.md §9: heuristic mean 0.6055 uniform over the 7 Wurtz targets, v0 0.3599 over its 6,
    // FictReact 0.8266 over its 5.
    let wurtz = ReactionPolicy::WurtzHeuristic { n_targets: 7 };
    let mut returns = Vec::new();
    for seed in [2, 10, 3, 5, 0, 1, 9] {
        returns.push(episode(ReactionBenchKind::GenWurtzV2, DataSet::ChemGymRL, seed, &mut wurtz.clone()).1);
    }
    assert!((returns.iter().sum::<f64>() / 7.0 - 0.6055).abs() < 5e-5);
    let v0 = ReactionPolicy::WurtzHeuristic { n_targets: 6 };
    let mut seen = Vec::new();
    let mut total = 0.0;
    for (seed, target) in target_seeds("GenWurtzReact-v0") {
        if !seen.contains(&target) {
            let (got, ret, _) = episode(ReactionBenchKind::GenWurtzV0, DataSet::ChemGymRL, seed, &mut v0.clone());
            assert_eq!(got, target);
            seen.push(target);
            total += ret;
        }
    }
    assert_eq!(seen.len(), 6);
    assert!((total / 6.0 - 0.3599).abs() < 5e-5, "{}", total / 6.0);
    let mut fict = 0.0;
    for seed in [2, 10, 3, 1, 0] {
        fict += episode(ReactionBenchKind::FictV2, DataSet::ChemGymRL, seed, &mut ReactionPolicy::FictHeuristic).1 / 5.0;
    }
    assert!((fict - 0.8266).abs() < 5e-5, "{fict}");
}
