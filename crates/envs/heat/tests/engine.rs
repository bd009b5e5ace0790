//! The heat engines against the thesis's closed forms, the first law and the env contract.

use gomdp_core::{Action, Env, EnvOptions, Registry};
use gomdp_heat::{
    CycleKind, Engine, EngineConfig, GridStart, HeatEngine, HeatEngineConfig, HeatEngineMdp,
    HeatEngineMdpConfig, ObservationScale, Process, ReferenceCycle, Rejection, StepRecord,
    THESIS_HEAT_BUDGET, ThermoLedger, best_grid_cycle, carnot_heat_in, discretised_carnot,
    mdp_stirling_work, mdp_work_ceiling, otto_max_ratio, run_on_grid, stirling_efficiency,
};
use proptest::prelude::*;

fn engine(dv: f64) -> Engine {
    EngineConfig::thesis(dv).check().unwrap()
}

/// First law on one step, ΔU = ΔQ - ΔW with U = C_v T (heat to every bath counted).
fn assert_first_law(engine: &Engine, record: &StepRecord) {
    let du = engine.internal_energy(record.after) - engine.internal_energy(record.before);
    assert!(
        (du - (record.heat - record.work)).abs() <= 1e-15,
        "first law broken on {record:?}: ΔU = {du}, ΔQ - ΔW = {}",
        record.heat - record.work
    );
}

fn assert_first_law_everywhere(engine: &Engine, ledger: &ThermoLedger) {
    for record in ledger.steps() {
        assert_first_law(engine, record);
        assert!(record.heat_in >= 0.0 && record.heat_in <= record.heat.max(0.0));
    }
}

/// A Stirling cycle over the engine's whole volume range from (V_max, T_c): isothermal
/// compression at T_c to V_min, isochoric heating to T_h, isothermal expansion back to V_max.
fn full_range_stirling(engine: &Engine) -> Vec<Process> {
    let n = engine.n_volume_steps();
    [
        vec![Process::ColdIsothermalCompression; n],
        vec![Process::IsochoricHeating],
        vec![Process::HotIsothermalExpansion; n],
    ]
    .concat()
}

fn check_cycle(kind: CycleKind, ratio: Option<f64>, dv: f64, expect: f64) {
    let e = engine(dv);
    let cycle = match (kind, ratio) {
        (CycleKind::Stirling, Some(r)) => ReferenceCycle::stirling(&e, r).unwrap(),
        (CycleKind::Otto, Some(r)) => ReferenceCycle::otto(&e, r).unwrap(),
        _ => ReferenceCycle::figure_4_2(&e, kind).unwrap(),
    };
    let closed = cycle.closed_form_efficiency(&e);
    assert!(
        (closed - expect).abs() < 5e-7,
        "{kind:?}: closed form {closed} vs thesis {expect}"
    );
    let one = cycle.simulate(&e, 1, dv);
    let eta = one.efficiency().unwrap();
    assert!(
        (eta - closed).abs() < 1e-9,
        "{kind:?} dV {dv}: simulated {eta} vs closed form {closed}"
    );
    assert!((one.total_heat_in() - cycle.closed_form_heat_in(&e)).abs() < 1e-12);
    // The cycle closes: back at (V_max, T_c).
    let end = one.steps().last().unwrap().after;
    assert_eq!(end, e.initial_state(), "{kind:?} does not close");
    assert_first_law_everywhere(&e, &one);
    // Figure 4.2 d-f: repeating the cycle leaves η unchanged.
    let many = cycle.simulate(&e, 7, dv);
    let per_cycle = one.len();
    let curve = many.efficiency_curve();
    for k in 1..=7 {
        let eta_k = curve[k * per_cycle - 1].unwrap();
        assert!(
            (eta_k - closed).abs() < 1e-9,
            "{kind:?}: η after {k} cycles is {eta_k}"
        );
    }
    assert_first_law_everywhere(&e, &many);
}

#[test]
fn reference_cycles_match_their_closed_forms() {
    for dv in [2e-4, 2e-5, 7e-5] {
        check_cycle(CycleKind::Carnot, None, dv, 0.4);
        check_cycle(CycleKind::Stirling, None, dv, 0.291375);
        check_cycle(CycleKind::Stirling, Some(2.0), dv, 0.214406);
        check_cycle(CycleKind::Stirling, Some(4.0), dv, 0.279172);
        check_cycle(CycleKind::Otto, None, dv, 0.370039);
    }
    // The ideal Carnot cycle's heat intake (docs/heat.md, "Reference cycles and closed forms").
    let e = engine(2e-5);
    assert!((carnot_heat_in(&e) - 0.15648992).abs() < 5e-9);
    // The authors' Q_0^* is 5 Q_in(Carnot) up to their rounding of the constants (1.7e-11 kJ).
    assert!((5.0 * carnot_heat_in(&e) - THESIS_HEAT_BUDGET).abs() < 1e-10);
}

#[test]
fn otto_is_feasible_only_up_to_its_limit() {
    let e = engine(2e-5);
    let limit = otto_max_ratio(300.0, 500.0);
    assert!((limit - 2.151657).abs() < 1e-6);
    for r in [4.0, 5.0, 2.2] {
        assert!(
            matches!(
                ReferenceCycle::otto(&e, r),
                Err(gomdp_heat::Error::InfeasibleCycle { .. })
            ),
            "r = {r}"
        );
    }
    // At the limit the cycle is feasible, η -> η_C = 0.4 and W -> 0.
    let at_limit = ReferenceCycle::otto(&e, limit).unwrap();
    let ledger = at_limit.simulate(&e, 1, 2e-5);
    assert!(ledger.total_work().abs() < 1e-12);
    assert!((at_limit.closed_form_efficiency(&e) - 0.4).abs() < 1e-12);
    // Max-work Otto: r = (T_h/T_c)^(3/4), η = 1 - sqrt(T_c/T_h), W = C_v (sqrt T_h - sqrt T_c)^2.
    let best = ReferenceCycle::otto(&e, (500.0f64 / 300.0).powf(0.75)).unwrap();
    let ledger = best.simulate(&e, 1, 2e-5);
    assert!((ledger.efficiency().unwrap() - 0.225403).abs() < 5e-7);
    assert!(
        (ledger.total_work() - e.heat_capacity() * (500f64.sqrt() - 300f64.sqrt()).powi(2)).abs()
            < 1e-12
    );
    // The environment rejects the infeasible adiabat (Otto r = 4 from V_max would reach 756 K).
    let mut env = HeatEngine::new(&HeatEngineConfig::thesis(2e-4)).unwrap();
    env.reset(None).unwrap();
    for _ in 0..2 {
        env.step(&Action::Discrete(Process::AdiabaticCompression.index()))
            .unwrap();
    }
    let before = env.state();
    env.step(&Action::Discrete(Process::AdiabaticCompression.index()))
        .unwrap();
    assert_eq!(env.state(), before);
    assert_eq!(
        env.ledger().steps().last().unwrap().rejection,
        Some(Rejection::TemperatureBound)
    );
}

fn check_grid_optimum(dv: f64, expect: f64) {
    let e = engine(dv);
    let best = best_grid_cycle(&e, GridStart::Anywhere).unwrap();
    assert!(
        (best.efficiency - expect).abs() < 5e-7,
        "dV {dv}: grid optimum {} vs {expect}",
        best.efficiency
    );
    // Second method: run the cycle's actions through the physics twice; the second repetition
    // starts hot and includes the isochoric cooling the grid forces.
    let start = e.grid_volume(best.start);
    let two = [best.actions(), best.actions()].concat();
    let ledger = run_on_grid(
        &e,
        best.start,
        gomdp_heat::ThermoState {
            volume: start,
            temperature: 300.0,
        },
        &two,
    );
    assert!(ledger.steps().iter().all(|s| s.rejection.is_none()));
    let per_cycle = best.actions().len();
    let eta = ledger.efficiency_curve()[per_cycle - 1].unwrap();
    assert!(
        (eta - best.efficiency).abs() < 1e-12,
        "simulated {eta} vs formula {}",
        best.efficiency
    );
    assert!((ledger.efficiency().unwrap() - best.efficiency).abs() < 1e-12);
    assert_first_law_everywhere(&e, &ledger);
}

#[test]
fn grid_optimum_matches_the_spec() {
    check_grid_optimum(2e-4, 0.397204);
    check_grid_optimum(1e-4, 0.397836);
    check_grid_optimum(5e-5, 0.399749);
    check_grid_optimum(2e-5, 0.399990);
    // The coarse optimum is the cycle 0.8 -> 0.4 -> 0.2 -> 0.4 L.
    let e = engine(2e-4);
    let best = best_grid_cycle(&e, GridStart::Anywhere).unwrap();
    let litres: Vec<f64> = [best.start, best.cold_end, best.hot_start, best.hot_end]
        .iter()
        .map(|&i| (e.grid_volume(i) * 1e4).round() / 10.0)
        .collect();
    assert_eq!(litres, vec![0.8, 0.4, 0.2, 0.4]);
    // From V_max (no transient) the best is lower.
    let from_start = best_grid_cycle(&engine(2e-5), GridStart::MaxVolume).unwrap();
    assert!(
        (from_start.efficiency - 0.399636).abs() < 5e-7,
        "{}",
        from_start.efficiency
    );
}

#[test]
fn discretised_carnot_matches_the_authors_code() {
    for (dv, expect) in [(2e-4, 0.347827), (1e-4, 0.381999), (2e-5, 0.398519)] {
        let e = engine(dv);
        let cycle = discretised_carnot(&e).unwrap();
        assert!(
            (cycle.efficiency - expect).abs() < 5e-7,
            "dV {dv}: {} vs {expect}",
            cycle.efficiency
        );
        // Through the environment: every cycle has the same η.
        let mut env = HeatEngine::new(&HeatEngineConfig::thesis(dv)).unwrap();
        env.reset(None).unwrap();
        let per_cycle = cycle.actions().len();
        for process in cycle.trajectory(3) {
            env.step(&Action::Discrete(process.index())).unwrap();
        }
        let curve = env.ledger().efficiency_curve();
        for k in 1..=3 {
            assert!((curve[k * per_cycle - 1].unwrap() - expect).abs() < 5e-7);
        }
        assert_first_law_everywhere(env.engine(), env.ledger());
    }
    let strokes = discretised_carnot(&engine(2e-4)).unwrap();
    assert_eq!(
        (
            strokes.cold_end,
            strokes.hot_start - strokes.cold_end,
            strokes.hot_start - strokes.hot_end,
            strokes.hot_end
        ),
        (2, 1, 1, 2)
    );
}

#[test]
fn pomdp_engine_scores_the_best_efficiency() {
    let e = engine(2e-5);
    let best = best_grid_cycle(&e, GridStart::MaxVolume).unwrap();
    let mut env = HeatEngine::new(&HeatEngineConfig::thesis(2e-5)).unwrap();
    let (obs, _) = env.reset(Some(3)).unwrap();
    assert_eq!(obs, vec![1.0, -1.0]);
    let actions = best.trajectory(3);
    let mut total = 0.0;
    let mut steps = 0;
    for process in actions.iter().cycle() {
        let (obs, reward, terminated, truncated, info) =
            env.step(&Action::Discrete(process.index())).unwrap();
        assert!(env.observation_space().contains_flat(&obs));
        assert!(!truncated);
        total += reward;
        steps += 1;
        if terminated {
            assert_eq!(info.get_f64("efficiency"), Some(reward));
            break;
        }
        assert_eq!(reward, 0.0);
    }
    assert_eq!(steps, 200);
    assert!(
        (total - best.efficiency).abs() < 1e-12,
        "score {total} vs cycle {}",
        best.efficiency
    );
    assert!((env.score() - 0.399636).abs() < 5e-7);
}

#[test]
fn mdp_engine_budgets_and_numbers() {
    let e = engine(2e-5);
    assert!((mdp_work_ceiling(&e, THESIS_HEAT_BUDGET) - 0.312980).abs() < 5e-7);
    // η_S Q_0^* = 0.2279863; the tolerance also admits 0.227985, a value 1.3e-6 lower once quoted for it.
    assert!((mdp_stirling_work(&e, THESIS_HEAT_BUDGET) - 0.227985).abs() < 2e-6);
    // Five exact Carnot cycles spend Q_0^* exactly and make the ceiling.
    let five = ReferenceCycle::carnot(&e).unwrap().simulate(&e, 5, 2e-5);
    assert!((five.total_heat_in() - THESIS_HEAT_BUDGET).abs() < 1e-10);
    assert!((five.total_work() - 0.4 * five.total_heat_in()).abs() < 1e-12);
    assert!((five.total_work() - mdp_work_ceiling(&e, THESIS_HEAT_BUDGET)).abs() < 1e-10);

    // A full-range Stirling trajectory in the MDP engine: the second cycle runs out of heat.
    let mut env = HeatEngineMdp::new(&HeatEngineMdpConfig::thesis(2e-5)).unwrap();
    env.reset(None).unwrap();
    let n = e.n_volume_steps();
    let stirling = full_range_stirling(&e);
    for process in stirling.iter().chain(stirling.iter()) {
        let (_, reward, terminated, _, _) = env.step(&Action::Discrete(process.index())).unwrap();
        assert!(!terminated && reward == 0.0);
        let (w, q) = env.budgets();
        assert!(w >= 0.0 && q >= 0.0);
    }
    let (_, reward, terminated, _, info) = env.step(&Action::Discrete(8)).unwrap();
    assert!(terminated);
    // Closed form: cycle 1 fully, cycle 2 until the heat budget stops the hot expansion.
    let (nr, cv) = (e.nr(), e.heat_capacity());
    let w1 = nr * 200.0 * 5f64.ln();
    let q1 = cv * 200.0 + nr * 500.0 * 5f64.ln();
    let mut left = THESIS_HEAT_BUDGET - q1 - cv * 200.0;
    let mut k = 0;
    loop {
        let dq = nr * 500.0 * (e.grid_volume(n - k - 1) / e.grid_volume(n - k)).ln();
        if dq > left {
            break;
        }
        left -= dq;
        k += 1;
    }
    let expect =
        w1 - nr * 300.0 * 5f64.ln() + nr * 500.0 * (e.grid_volume(n - k) / e.min_volume()).ln();
    assert!(
        (reward - expect).abs() < 1e-12,
        "ΔW {reward} vs closed form {expect}"
    );
    assert!(reward < mdp_stirling_work(&e, THESIS_HEAT_BUDGET));
    assert_eq!(info.get_f64("work"), Some(reward));
    let rejected = env
        .ledger()
        .steps()
        .iter()
        .filter(|s| s.rejection == Some(Rejection::HeatBudget))
        .count();
    assert_eq!(rejected, n - k);
    assert_first_law_everywhere(&e, env.ledger());
}

#[test]
fn mdp_engine_rejects_work_it_cannot_pay() {
    let mut config = HeatEngineMdpConfig::thesis(2e-4);
    config.work_budget = 0.01;
    let mut env = HeatEngineMdp::new(&config).unwrap();
    env.reset(None).unwrap();
    // Isothermal compression at T_c from 1 L to 0.8 L costs N R T_c ln(1.25) = 0.0248 kJ > 0.01.
    env.step(&Action::Discrete(
        Process::ColdIsothermalCompression.index(),
    ))
    .unwrap();
    assert_eq!(
        env.ledger().steps()[0].rejection,
        Some(Rejection::WorkBudget)
    );
    assert_eq!(env.state(), env.engine().initial_state());
    assert_eq!(env.budgets(), (0.01, THESIS_HEAT_BUDGET));
    // The discretised Carnot cycle at coarse dV: η per cycle, ΔW at the horizon.
    let mut env = HeatEngineMdp::new(&HeatEngineMdpConfig::thesis(2e-4)).unwrap();
    env.reset(None).unwrap();
    let cycle = discretised_carnot(env.engine()).unwrap();
    let full_cycles = (THESIS_HEAT_BUDGET / cycle.heat_in).floor() as usize;
    assert_eq!(full_cycles, 5);
    for process in cycle.trajectory(full_cycles) {
        let (_, reward, terminated, ..) = env.step(&Action::Discrete(process.index())).unwrap();
        assert!(!terminated && reward == 0.0);
    }
    let (_, reward, terminated, ..) = env.step(&Action::Discrete(8)).unwrap();
    assert!(terminated);
    assert!(
        (reward - full_cycles as f64 * cycle.work).abs() < 1e-12,
        "{reward}"
    );
    assert!(reward <= mdp_work_ceiling(env.engine(), THESIS_HEAT_BUDGET));
    // A sixth cycle does not fit: its hot isotherm is refused for lack of heat.
    let mut env = HeatEngineMdp::new(&HeatEngineMdpConfig::thesis(2e-4)).unwrap();
    env.reset(None).unwrap();
    for process in cycle.trajectory(full_cycles + 1) {
        env.step(&Action::Discrete(process.index())).unwrap();
    }
    assert!(
        env.ledger()
            .steps()
            .iter()
            .any(|s| s.rejection == Some(Rejection::HeatBudget))
    );
}

fn all_configs() -> Vec<(&'static str, EnvOptions)> {
    let mut out = Vec::new();
    for id in [gomdp_heat::HEAT_ENGINE_ID, gomdp_heat::HEAT_ENGINE_MDP_ID] {
        for dv in [2e-5, 2e-4] {
            for scale in ["normalized", "raw"] {
                out.push((
                    id,
                    EnvOptions::new().with("dv", dv).with("observation", scale),
                ));
            }
        }
    }
    out
}

/// Style §9: seeded reset and step are deterministic, observations stay in the space,
/// terminated and truncated are apart, stepping after the end errors.
#[test]
fn check_env_on_every_registered_id() {
    let mut reg = Registry::new();
    gomdp_heat::register(&mut reg);
    assert_eq!(reg.specs().len(), 2);
    for (id, opts) in all_configs() {
        let run = |seed: u64| {
            let mut env = reg.make(id, &opts).unwrap();
            let (obs0, _) = env.reset(Some(seed)).unwrap();
            let mut trace = vec![obs0.clone()];
            assert!(env.observation_space().contains_flat(&obs0));
            let n_actions = match env.action_space() {
                gomdp_core::Space::Discrete { n } => *n as usize,
                _ => unreachable!(),
            };
            let mut rng = 0x2545_f491_4f6c_dd1du64 ^ seed;
            let mut rewards = Vec::new();
            loop {
                rng ^= rng << 13;
                rng ^= rng >> 7;
                rng ^= rng << 17;
                // Rarely pick the MDP's ending no-op so episodes run long.
                let mut a = (rng % n_actions as u64) as usize;
                if a == 8 && !rng.is_multiple_of(97) {
                    a = 0;
                }
                let (obs, reward, terminated, truncated, _) =
                    env.step(&Action::Discrete(a)).unwrap();
                assert!(
                    env.observation_space().contains_flat(&obs),
                    "{id} {opts:?}: {obs:?}"
                );
                assert!(!(terminated && truncated));
                trace.push(obs);
                rewards.push(reward);
                if terminated || truncated {
                    break;
                }
            }
            assert!(
                env.step(&Action::Discrete(0)).is_err(),
                "step after the end must error"
            );
            (trace, rewards)
        };
        assert_eq!(run(5), run(5));
        let bad = reg.make(id, &opts).unwrap().step(&Action::Discrete(0));
        assert!(bad.is_err());
        let mut env = reg.make(id, &opts).unwrap();
        env.reset(None).unwrap();
        assert!(env.step(&Action::Discrete(9)).is_err());
        assert!(env.step(&Action::Continuous(vec![f32::NAN])).is_err());
    }
    // Misspelt or ill-typed options are errors naming the option.
    for opts in [
        EnvOptions::new().with("dV", 2e-5),
        EnvOptions::new().with("dv", -1.0),
        EnvOptions::new().with("observation", "kelvin"),
        EnvOptions::new().with("episode_steps", 0),
    ] {
        let err = reg
            .make(gomdp_heat::HEAT_ENGINE_ID, &opts)
            .err()
            .unwrap()
            .to_string();
        assert!(!err.is_empty());
    }
}

#[test]
fn raw_and_normalized_observations_agree() {
    let mut raw = HeatEngineMdp::new(&HeatEngineMdpConfig {
        observation: ObservationScale::Raw,
        ..HeatEngineMdpConfig::thesis(2e-4)
    })
    .unwrap();
    let mut norm = HeatEngineMdp::new(&HeatEngineMdpConfig::thesis(2e-4)).unwrap();
    let (r, _) = raw.reset(None).unwrap();
    norm.reset(None).unwrap();
    assert_eq!(r, vec![1e-3f32, 300.0, 0.3, THESIS_HEAT_BUDGET as f32]);
    for a in [4, 4, 0, 3, 1, 1, 6, 5] {
        let (r, ..) = raw.step(&Action::Discrete(a)).unwrap();
        let (n, ..) = norm.step(&Action::Discrete(a)).unwrap();
        let (v, t) = (f64::from(r[0]), f64::from(r[1]));
        assert!((2.0 * (v - 2e-4) / 8e-4 - 1.0 - f64::from(n[0])).abs() < 1e-6);
        assert!((2.0 * (t - 300.0) / 200.0 - 1.0 - f64::from(n[1])).abs() < 1e-6);
        assert!((2.0 * f64::from(r[3]) / THESIS_HEAT_BUDGET - 1.0 - f64::from(n[3])).abs() < 1e-6);
        let w_max = 0.3 + 0.4 * THESIS_HEAT_BUDGET;
        assert!((2.0 * f64::from(r[2]) / w_max - 1.0 - f64::from(n[2])).abs() < 1e-6);
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// The first law holds on every step of random trajectories of both engines, the state
    /// stays within its bounds, and no trajectory from (V_max, T_c) beats Carnot (Appendix 8.3).
    #[test]
    fn first_law_and_carnot_bound_on_random_trajectories(
        actions in proptest::collection::vec(0usize..9, 1..300),
        coarse in any::<bool>(),
    ) {
        let dv = if coarse { 2e-4 } else { 2e-5 };
        let mut pomdp = HeatEngine::new(&HeatEngineConfig { episode_steps: 400, ..HeatEngineConfig::thesis(dv) }).unwrap();
        let mut mdp = HeatEngineMdp::new(&HeatEngineMdpConfig { episode_steps: 400, ..HeatEngineMdpConfig::thesis(dv) }).unwrap();
        pomdp.reset(None).unwrap();
        mdp.reset(None).unwrap();
        for &a in &actions {
            pomdp.step(&Action::Discrete(a.min(7))).unwrap();
            if a != 8 {
                mdp.step(&Action::Discrete(a)).unwrap();
            }
        }
        for ledger in [pomdp.ledger(), mdp.ledger()] {
            let e = pomdp.engine();
            for s in ledger.steps() {
                let du = e.internal_energy(s.after) - e.internal_energy(s.before);
                prop_assert!((du - (s.heat - s.work)).abs() <= 1e-15);
                prop_assert!(s.after.temperature >= 300.0 && s.after.temperature <= 500.0);
                prop_assert!(s.after.volume >= 2e-4 && s.after.volume <= 1e-3);
            }
            for eta in ledger.efficiency_curve().into_iter().flatten() {
                prop_assert!(eta <= 0.4 + 1e-12, "η = {eta}");
            }
        }
        let (w, q) = mdp.budgets();
        prop_assert!(w >= 0.0 && q >= 0.0);
        prop_assert!(w <= 0.3 + 0.4 * THESIS_HEAT_BUDGET + 1e-12);
    }
}

#[test]
fn stirling_is_exact_for_any_step() {
    // Isothermal work telescopes, so the discretised Stirling cycle is exact on any grid.
    for dv in [2e-4, 1e-4, 3e-5, 2e-5] {
        let e = engine(dv);
        let cycle = full_range_stirling(&e);
        let ledger = run_on_grid(&e, 0, e.initial_state(), &[cycle.clone(), cycle].concat());
        let eta = ledger.efficiency().unwrap();
        assert!(
            (eta - stirling_efficiency(300.0, 500.0, 5.0)).abs() < 1e-12,
            "dV {dv}: {eta}"
        );
    }
}

/// Style §3: every source file starts with a `//!` doc.
#[test]
fn tidy_every_file_has_a_module_doc() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    for dir in ["src", "tests", "benches"] {
        let Ok(entries) = std::fs::read_dir(root.join(dir)) else {
            continue;
        };
        for entry in entries {
            let path = entry.unwrap().path();
            if path.extension().is_some_and(|x| x == "rs") {
                let text = std::fs::read_to_string(&path).unwrap();
                assert!(
                    text.starts_with("//!"),
                    "{} lacks a //! doc",
                    path.display()
                );
            }
        }
    }
}
