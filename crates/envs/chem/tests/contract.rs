//! The Env contract for every registered chemistry id (house style §9), action validation, and
//! data-file validation that names the bad field.

use gomdp_chem::{Catalog, DataSet, Error, REACTION_BENCH_IDS};
use gomdp_core::{Action, Env, EnvOptions, Registry};

fn registry() -> Registry {
    let mut reg = Registry::new();
    gomdp_chem::register(&mut reg);
    reg
}

fn random_actions(env: &dyn Env, n: usize, seed: u64) -> Vec<Action> {
    use rand::SeedableRng;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    (0..n).map(|_| env.action_space().sample(&mut rng)).collect()
}

#[test]
fn seeded_episodes_are_deterministic_and_observations_stay_in_the_space() {
    let reg = registry();
    for id in REACTION_BENCH_IDS {
        let mut runs = Vec::new();
        for _ in 0..2 {
            let mut env = reg.make(id, &EnvOptions::new()).unwrap();
            let actions = random_actions(env.as_ref(), 20, 11);
            let (obs, _) = env.reset(Some(7)).unwrap();
            let mut record = vec![obs.clone()];
            let mut rewards = Vec::new();
            for action in &actions {
                let (obs, reward, terminated, truncated, _) = env.step(action).unwrap();
                assert!(env.observation_space().contains_flat(&obs), "{id}: observation outside the space");
                assert!(!(terminated && truncated), "{id}: terminated and truncated together");
                record.push(obs);
                rewards.push(reward);
                if terminated || truncated {
                    // Stepping after the end is an error, never a panic.
                    assert!(env.step(action).is_err(), "{id}: step after the end succeeded");
                    break;
                }
            }
            runs.push((record, rewards));
        }
        assert_eq!(runs[0], runs[1], "{id}: seeded runs differ");
    }
}

#[test]
fn episodes_last_twenty_steps_and_pay_only_at_the_end() {
    let reg = registry();
    let mut env = reg.make("gomdp/GenWurtzReact-v2", &EnvOptions::new()).unwrap();
    env.reset(Some(2)).unwrap();
    let action = Action::Continuous(vec![1.0, 1.0, 0.0, 0.0, 1.0]);
    for step in 1..=20 {
        let (_, reward, terminated, truncated, info) = env.step(&action).unwrap();
        assert!(!truncated);
        assert_eq!(terminated, step == 20);
        if step < 20 {
            assert_eq!(reward, 0.0);
        } else {
            assert!(reward > 0.4);
            assert_eq!(info.get("outcome"), Some(&gomdp_core::InfoValue::Text("success".into())));
        }
    }
}

#[test]
fn bad_actions_are_rejected_not_passed_through() {
    let reg = registry();
    let mut env = reg.make("gomdp/FictReact-v2", &EnvOptions::new()).unwrap();
    env.reset(Some(0)).unwrap();
    for bad in [vec![1.5, 0.0, 0.0, 0.0, 0.0], vec![f32::NAN, 0.0, 0.0, 0.0, 0.0], vec![0.5; 4], vec![-0.1, 0.0, 0.0, 0.0, 0.0]] {
        assert!(env.step(&Action::Continuous(bad.clone())).is_err(), "{bad:?} accepted");
    }
    assert!(env.step(&Action::Discrete(1)).is_err());
    // The raw bench (without the registry's wrapper) rejects them too.
    let mut raw = gomdp_chem::ReactionBench::new(gomdp_chem::ReactionBenchKind::FictV2, &gomdp_chem::ReactionBenchConfig::new(DataSet::ChemGymRL)).unwrap();
    raw.reset(Some(0)).unwrap();
    assert!(raw.step(&Action::Continuous(vec![2.0, 0.0, 0.0, 0.0, 0.0])).is_err());
    assert!(raw.step(&Action::Continuous(vec![0.0; 5])).is_ok());
}

#[test]
fn corrected_data_doubles_cross_coupling_and_fixes_the_listed_values() {
    let original = Catalog::builtin(DataSet::ChemGymRL).unwrap();
    let corrected = Catalog::builtin(DataSet::Corrected).unwrap();
    let a = |c: &Catalog| c.reaction_set("chloro_wurtz").unwrap().reactions.iter().map(|r| r.pre_exponential).collect::<Vec<_>>();
    assert_eq!(a(&original), vec![1.0; 6]);
    assert_eq!(a(&corrected), vec![1.0, 2.0, 2.0, 1.0, 2.0, 1.0]);
    assert_eq!(original.material("diethyl ether").unwrap().specific_heat, 119.46);
    assert!(corrected.material("diethyl ether").unwrap().specific_heat < 3.0);
    assert_eq!(original.material("HCl").unwrap().molar_mass, 88.106);
    let hcl = corrected.material("HCl").unwrap();
    assert!((hcl.molar_mass - hcl.formula.as_ref().unwrap().molar_mass().unwrap()).abs() < 0.01);
    assert!((corrected.material("ethoxyethane").unwrap().boiling_point - 307.75).abs() < 1e-9);
    // With the factor 2 a 1:1 mix of two chlorohexanes yields about half cross product instead of
    // a third: the 5-methylundecane heuristic's return rises.
    let ret = |data: DataSet| {
        let mut env = gomdp_chem::ReactionBench::new(gomdp_chem::ReactionBenchKind::GenWurtzV2, &gomdp_chem::ReactionBenchConfig::new(data)).unwrap();
        let (mut obs, _) = env.reset(Some(10)).unwrap();
        let mut total = 0.0;
        for _ in 0..20 {
            let action = Action::Continuous(gomdp_chem::wurtz_heuristic(&obs, 7).to_vec());
            let (next, r, _, _, _) = env.step(&action).unwrap();
            obs = next;
            total += r;
        }
        total
    };
    assert!(ret(DataSet::Corrected) > 1.4 * ret(DataSet::ChemGymRL));
}

fn load_error(materials: &str) -> String {
    let mut cat = Catalog::empty("test");
    match cat.add_materials(materials, "user.toml") {
        Err(e) => e.to_string(),
        Ok(()) => String::from("no error"),
    }
}

const GOOD: &str = r#"
format_version = 1
[[material]]
name = "benzene"
formula = "C6H6"
molar_mass = 78.11
density = { liquid = 0.8765 }
phase = "liquid"
solvent = true
boiling_point = 353.2
specific_heat = 1.74
"#;

#[test]
fn user_materials_load_and_bad_fields_are_named() {
    let mut cat = Catalog::builtin(DataSet::ChemGymRL).unwrap();
    cat.add_materials(GOOD, "user.toml").unwrap();
    let benzene = cat.material("benzene").unwrap();
    assert_eq!(benzene.formula.as_ref().unwrap().count("C"), 6);
    assert_eq!(benzene.melting_point, 1.0); // the original's default
    for (edit, field) in [
        (GOOD.replace("78.11", "-78.11"), "molar_mass"),
        (GOOD.replace("phase = \"liquid\"", "phase = \"plasma\""), "phase"),
        (GOOD.replace("density = { liquid = 0.8765 }", "density = { solid = 0.8765 }"), "density.liquid"),
        (GOOD.replace("C6H6", "c6h6"), "formula"),
        (GOOD.replace("specific_heat = 1.74", "specific_heat = 0.0"), "specific_heat"),
        (GOOD.replace("specific_heat", "specfic_heat"), "specfic_heat"),
        (GOOD.replace("format_version = 1", "format_version = 2"), "format_version"),
        (format!("{GOOD}peaks = [[0.5, -100.0, 0.01]]\n"), "wavenumber"),
    ] {
        let message = load_error(&edit);
        assert!(message.contains(field), "expected `{field}` in: {message}");
    }
}

#[test]
fn user_reactions_load_and_bad_fields_are_named() {
    let mut cat = Catalog::builtin(DataSet::ChemGymRL).unwrap();
    let reactions = r#"
format_version = 1
[[reaction_set]]
name = "my_decomp"
reactants = ["NaCl"]
products = ["Na", "Cl"]
[[reaction_set.reaction]]
pre_exponential = 2.0
activation_energy = 5000.0
orders = { NaCl = 1 }
change = { NaCl = -1, Na = 1, Cl = 1 }
"#;
    cat.add_reactions(reactions, "mine.toml").unwrap();
    let set = cat.reaction_set("my_decomp").unwrap();
    assert_eq!(set.atom_imbalances(), Some(vec![]));
    let bad = reactions.replace("orders = { NaCl = 1 }", "orders = { Na = 1 }");
    let err = cat.add_reactions(&bad, "mine.toml").unwrap_err();
    assert!(err.to_string().contains("orders.Na"), "{err}");
    let bad = reactions.replace("\"Cl\"]", "\"Chlorine\"]");
    let err = cat.add_reactions(&bad, "mine.toml").unwrap_err();
    assert!(matches!(err, Error::InvalidField { .. }) && err.to_string().contains("Chlorine"), "{err}");
    let unbalanced = reactions.replace("Cl = 1 }", "Cl = 2 }");
    cat.add_reactions(&unbalanced, "mine.toml").unwrap();
    let imbalance = cat.reaction_set("my_decomp").unwrap().atom_imbalances().unwrap();
    assert_eq!(imbalance.len(), 1);
    assert_eq!(imbalance[0].element, "Cl");
}

#[test]
fn shipped_data_directories_load_from_disk() {
    for name in ["chemgymrl", "corrected"] {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../data/chem").join(name);
        let cat = Catalog::from_dir(&dir).unwrap();
        assert_eq!(cat.materials().len(), 40);
        assert_eq!(cat.reaction_sets().len(), 5);
    }
}
