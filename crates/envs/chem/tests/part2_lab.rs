//! The lab (RxN → ExT → DiT, RxN → DiT), the lab manager, and the environment contract of the
//! part-2 environments.

use gomdp_chem::{
    DataSet, Driver, ExtractBench, ExtractConfig, ExtractKind, LAB_ENV_IDS, LabConfig, LabManager, ManagerAction, ManagerConfig, SLOT_FEATURES, Workflow, register, run_extraction,
    run_reaction, run_workflow,
};
use gomdp_core::{Action, Env, EnvOptions, Registry, check_env};

#[test]
fn reaction_stage_hands_on_the_original_heuristic_product() {
    let cfg = LabConfig::new(DataSet::ChemGymRL);
    let (vessel, report) = run_reaction(&cfg, &mut Driver::Heuristic { level: 2 }, 0).unwrap();
    // docs/chemgymrl-reference.md §9: the dodecane heuristic ends with these amounts.
    let v = &vessel.vessel;
    for (name, mol) in [("dodecane", 0.449358), ("1-chlorohexane", 0.101284), ("Na", 2.101284), ("NaCl", 0.898716), ("diethyl ether", 4.0)] {
        assert!((v.mol(name) - mol).abs() < 2e-5, "{name}: {}", v.mol(name));
    }
    assert!((report.episode_return - 0.449358).abs() < 2e-5);
    assert_eq!(report.steps, 20);
    assert!(!v.ignore_layout);
    assert_eq!(v.solvents(), ["diethyl ether".to_owned()]);
}

#[test]
fn the_output_vessel_of_one_bench_is_the_input_of_the_next_unchanged() {
    let cfg = LabConfig::new(DataSet::ChemGymRL);
    let (vessel, _) = run_reaction(&cfg, &mut Driver::Heuristic { level: 2 }, 0).unwrap();
    let mut ext = ExtractBench::new(ExtractKind::WurtzV2, &ExtractConfig::new(DataSet::ChemGymRL)).unwrap();
    ext.reset_with(vessel.clone(), "dodecane", Some(1)).unwrap();
    assert_eq!(ext.vessels()[0], vessel);
    // A policy that ends at once hands the vessel on with its contents unchanged.
    let (out, report) = run_extraction(&cfg, vessel.clone(), &mut Driver::Policy(Box::new(|_| Action::Discrete(40))), 1).unwrap();
    assert_eq!(report.steps, 1);
    assert_eq!(report.actions, vec!["40".to_owned()]);
    assert!(report.episode_return.abs() < 1e-12);
    for p in vessel.vessel.portions() {
        assert!((out.vessel.mol(&p.material.name) - p.mol).abs() < 1e-12, "{}", p.material.name);
    }
}

#[test]
fn workflows_conserve_the_product_and_report_each_bench() {
    for data in [DataSet::ChemGymRL, DataSet::Corrected] {
        for wf in [Workflow::Full, Workflow::Shortcut] {
            let r = run_workflow(&LabConfig::new(data), wf, Vec::new()).unwrap();
            assert_eq!(r.stages.len(), wf.benches().len());
            let made = r.stages[0].output.target_mol;
            for s in &r.stages {
                assert!(s.output.target_mol <= made + 1e-12, "{wf:?} {data:?}: {s:?}");
                assert!((0.0..=1.0).contains(&s.output.purity));
            }
            assert_eq!(r.product, r.stages.last().unwrap().output);
            // Fixed seed, fixed result.
            let again = run_workflow(&LabConfig::new(data), wf, Vec::new()).unwrap();
            assert_eq!(again.product, r.product);
        }
    }
    // With the corrected data (ether's heat capacity fixed) distillation purifies the product.
    let r = run_workflow(&LabConfig::new(DataSet::Corrected), Workflow::Shortcut, Vec::new()).unwrap();
    assert!(r.product.purity > 5.0 * r.stages[0].output.purity, "{:?}", r.product);
}

#[test]
fn manager_pays_for_benches_and_measurements_and_is_rewarded_with_the_product() {
    let cfg = ManagerConfig::new(DataSet::ChemGymRL);
    let mut env = LabManager::new(&cfg).unwrap();
    let (obs, _) = env.reset(Some(4)).unwrap();
    assert_eq!(obs.len(), SLOT_FEATURES * 3 + 1);
    assert!(obs.iter().all(|x| *x == 0.0));
    // Measuring an empty slot is illegal.
    let (_, r, _, _, _) = env.step(&Action::Discrete(ManagerAction::Measure(0).index())).unwrap();
    assert!((r + 0.1).abs() < 1e-12);
    let (obs, r, _, _, _) = env.step(&Action::Discrete(ManagerAction::React.index())).unwrap();
    assert!((r + cfg.bench_cost).abs() < 1e-12);
    assert_eq!(obs[0], 1.0);
    assert_eq!(obs[4], 0.0, "purity unknown before a measurement");
    let (obs, r, _, _, _) = env.step(&Action::Discrete(ManagerAction::Measure(0).index())).unwrap();
    assert!((r + cfg.measure_cost).abs() < 1e-12);
    let v = &env.vessel(0).unwrap().vessel;
    let purity = v.mol("dodecane") / v.total_mol();
    assert_eq!(obs[4], 1.0);
    assert!((f64::from(obs[5]) - purity).abs() < 1e-6);
    let value = v.mol("dodecane").powi(2) / v.total_mol();
    let (_, r, done, truncated, info) = env.step(&Action::Discrete(ManagerAction::Submit(0).index())).unwrap();
    assert!(done && !truncated);
    assert!((r - value).abs() < 1e-12, "{r} vs {value}");
    assert!(info.get("outcome").is_some());
    assert!(env.step(&Action::Discrete(0)).is_err());
}

#[test]
fn manager_times_out_without_a_product() {
    let cfg = ManagerConfig { max_steps: 3, ..ManagerConfig::new(DataSet::ChemGymRL) };
    let mut env = LabManager::new(&cfg).unwrap();
    env.reset(Some(0)).unwrap();
    let mut last = (false, false);
    for _ in 0..3 {
        let (_, _, d, t, _) = env.step(&Action::Discrete(ManagerAction::Measure(2).index())).unwrap();
        last = (d, t);
    }
    assert_eq!(last, (false, true));
    assert!(LabManager::new(&ManagerConfig { slots: 0, ..ManagerConfig::new(DataSet::ChemGymRL) }).is_err());
}

#[test]
fn part_two_environments_pass_the_contract_checks() {
    let mut reg = Registry::new();
    register(&mut reg);
    for id in LAB_ENV_IDS {
        let make = || reg.make(id, &EnvOptions::new());
        let report = check_env(&make, 3, 2, 12).unwrap();
        assert!(report.is_ok(), "{id}: {:?}", report.problems);
    }
    assert!(reg.make("gomdp/GenWurtzExtract-v2", &EnvOptions::new().with("data", "corrected")).is_ok());
    assert!(reg.make("gomdp/GenWurtzDistill-v2", &EnvOptions::new().with("target", "water")).is_err());
    assert!(reg.make("gomdp/LabManager-v0", &EnvOptions::new().with("colour", "red")).is_err());
}
