//! Chapter 4 in the report, gradient-based part: PPO on the fully observed (MDP) heat engine
//! (thesis §4.3.3) beside evolutionary learning scored by ΔW (§4.4): the efficiency learning curve
//! (figure 4.3 b), the best trajectory over the P-V diagram (4.3 a), ΔW against ΔQ (4.3 c-d), and
//! the best trajectories' cycles classified by the processes they use, which says whether the
//! Stirling trap of §4.3.3 appears.
//!
//! Cycles are found by loop erasure on the (V, T) path: each time the gas returns to a state
//! visited since the last cycle closed, the steps between form one cycle. A cycle is classified by
//! the processes chosen in it: *Carnot-like* when it uses isothermal and adiabatic processes and
//! no isochoric one (a discretised Carnot cycle whose truncated adiabats miss the bath temperature
//! still counts: the engine closes the gap by the isochoric part of the next isothermal step),
//! *Stirling-like* when it uses isothermal processes, no adiabatic one, and changes temperature
//! isochorically (by an isochoric process or the isochoric part of an isothermal step), and
//! *other* otherwise (Otto-like cycles of adiabats and isochores, back-and-forth moves along one
//! isotherm, mixtures of all three).

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use gomdp_agents::{EvolutionConfig, Preset, episodic_return, evolve, rollout_greedy};
use gomdp_core::{Action, Env};
use gomdp_heat::{
    EngineConfig, GridStart, HEAT_ENGINE_MDP_ID, HeatEngineMdp, HeatEngineMdpConfig, Process, THESIS_HEAT_BUDGET, THESIS_VOLUME_STEP,
    ThermoLedger, best_grid_cycle, carnot_efficiency, carnot_heat_in, discretised_carnot, run_on_grid, stirling_efficiency,
};

use crate::error::{Error, Result};
use crate::heat::{plot_pv, pv_series, stirling_trajectory};
use crate::learn::{Algo, EvalEpisode, RunRecord, RunSpec, ShardSelection, read_record, run_specs};
use crate::plot::{Axes, Series};
use crate::plot_learn::band_plot;
use crate::report::{Figure, ReproduceContext, Scale, Section, Table};

/// How a closed cycle of the engine is classified.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CycleClass {
    /// Isothermal and adiabatic processes, no isochoric process.
    CarnotLike,
    /// Isothermal processes and isochoric temperature changes, no adiabatic process.
    StirlingLike,
    /// Anything else.
    Other,
}

impl CycleClass {
    /// Lower-case name for tables.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            CycleClass::CarnotLike => "Carnot-like",
            CycleClass::StirlingLike => "Stirling-like",
            CycleClass::Other => "other",
        }
    }
}

/// One closed cycle inside a trajectory.
#[derive(Debug, Clone, PartialEq)]
pub struct Cycle {
    /// Indices (into the ledger) of the steps that make the cycle, in order.
    pub steps: Vec<usize>,
    /// Its class.
    pub class: CycleClass,
    /// Net work ΔW of the cycle in kJ.
    pub work: f64,
    /// Heat drawn from the hot bath in kJ.
    pub heat_in: f64,
    /// Total isochoric temperature change |ΔT| in K (explicit isochoric steps and the isochoric
    /// parts before isothermal steps).
    pub isochoric_dt: f64,
    /// Whether an adiabatic process is part of it.
    pub adiabatic: bool,
    /// Whether an isothermal process is part of it.
    pub isothermal: bool,
    /// Whether an isochoric process (heating or cooling) is part of it.
    pub isochoric: bool,
}

fn same_state(a: gomdp_heat::ThermoState, b: gomdp_heat::ThermoState) -> bool {
    (a.volume - b.volume).abs() <= 1e-9 * a.volume.abs().max(1e-12) && (a.temperature - b.temperature).abs() <= 1e-6
}

/// The closed cycles of `ledger` by loop erasure on its (V, T) path (see the module doc).
#[must_use]
pub fn find_cycles(ledger: &ThermoLedger) -> Vec<Cycle> {
    let steps = ledger.steps();
    let Some(first) = steps.first() else {
        return Vec::new();
    };
    // The path since the last closed cycle: (state, index of the step that reached it).
    let mut path: Vec<(gomdp_heat::ThermoState, Option<usize>)> = vec![(first.before, None)];
    let mut cycles = Vec::new();
    for (i, s) in steps.iter().enumerate() {
        if s.rejection.is_some() || s.process.is_none() || same_state(s.before, s.after) {
            continue;
        }
        if let Some(j) = path.iter().position(|(state, _)| same_state(*state, s.after)) {
            let mut idx: Vec<usize> = path[j + 1..].iter().filter_map(|(_, k)| *k).collect();
            idx.push(i);
            path.truncate(j + 1);
            let (mut work, mut heat_in, mut dt) = (0.0, 0.0, 0.0);
            let (mut adiabatic, mut isothermal, mut isochoric) = (false, false, false);
            for &k in &idx {
                let r = &steps[k];
                work += r.work;
                heat_in += r.heat_in;
                match r.process {
                    Some(Process::AdiabaticCompression | Process::AdiabaticExpansion) => adiabatic = true,
                    Some(Process::IsochoricHeating | Process::IsochoricCooling) => {
                        isochoric = true;
                        dt += (r.after.temperature - r.before.temperature).abs();
                    }
                    _ => {
                        isothermal = true;
                        dt += (r.isochoric_temperature - r.before.temperature).abs();
                    }
                }
            }
            let class = if adiabatic && isothermal && !isochoric {
                CycleClass::CarnotLike
            } else if isothermal && !adiabatic && dt > 1e-9 {
                CycleClass::StirlingLike
            } else {
                CycleClass::Other
            };
            cycles.push(Cycle { steps: idx, class, work, heat_in, isochoric_dt: dt, adiabatic, isothermal, isochoric });
        } else {
            path.push((s.after, Some(i)));
        }
    }
    cycles
}

/// Whether a trajectory's cycles show the Stirling trap: its work-producing cycles include a
/// Stirling-like one and no Carnot-like one.
#[must_use]
pub fn stirling_trap(cycles: &[Cycle]) -> bool {
    let producing: Vec<&Cycle> = cycles.iter().filter(|c| c.work > 1e-9).collect();
    producing.iter().any(|c| c.class == CycleClass::StirlingLike) && !producing.iter().any(|c| c.class == CycleClass::CarnotLike)
}

/// The thesis's PPO run on the MDP engine at `scale`: gamma 0.99, clip 0.2, c1 0.5, c2 0.01,
/// minibatch 128, learning rate 2.5e-4 (the `thesis` preset), SB3's one environment with 2048 steps
/// per update, the evolutionary search's network (one hidden layer of 256 tanh units) for policy
/// and value each; the greedy policy is evaluated every `eval_every` updates.
#[must_use]
pub fn ppo_spec(scale: Scale, seed: u64) -> RunSpec {
    let (steps, eval_every) = match scale {
        Scale::Quick => (8 * 2048, 2),
        Scale::Thesis => (2_000_000, 5),
    };
    RunSpec {
        env_id: HEAT_ENGINE_MDP_ID.into(),
        env_options: serde_json::Value::Null,
        algo: Algo::Ppo,
        preset: Preset::Thesis,
        seed,
        steps,
        num_envs: 1,
        num_steps: 2048,
        hidden: vec![256],
        eval_seeds: vec![0],
        eval_every: Some(eval_every),
    }
}

/// One greedy trajectory replayed on the engine.
#[derive(Debug, Clone)]
pub struct Trajectory {
    /// Every step.
    pub ledger: ThermoLedger,
    /// ΔW in kJ.
    pub work: f64,
    /// ΔQ in kJ.
    pub heat: f64,
}

impl Trajectory {
    /// ΔW / ΔQ, 0 when no heat was drawn.
    #[must_use]
    pub fn efficiency(&self) -> f64 {
        if self.heat > 0.0 { self.work / self.heat } else { 0.0 }
    }
}

/// Replays discrete `actions` on the registered MDP engine's default configuration.
pub fn replay(actions: &[Vec<f32>]) -> Result<Trajectory> {
    let mut env = HeatEngineMdp::new(&HeatEngineMdpConfig::thesis(THESIS_VOLUME_STEP))?;
    env.reset(Some(0))?;
    for a in actions {
        let index = a.first().copied().ok_or_else(|| Error::Config("empty heat-engine action".into()))?;
        let (_, _, terminated, truncated, _) = env.step(&Action::Discrete(index as usize))?;
        if terminated || truncated {
            break;
        }
    }
    Ok(Trajectory { ledger: env.ledger().clone(), work: env.net_work(), heat: env.heat_used() })
}

/// The evolutionary search on the MDP engine with a per-generation replay of its best network.
#[derive(Debug, Clone)]
pub struct EvolutionCurve {
    /// (environment steps so far, η of the generation's best network).
    pub efficiency: Vec<(f64, f64)>,
    /// The best network's trajectory at the end.
    pub best: Trajectory,
}

/// Runs evolution on the MDP engine for `generations` (thesis §4.4: fitness ΔW).
pub fn evolution_curve(generations: usize, seed: u64) -> Result<EvolutionCurve> {
    let env_config = HeatEngineMdpConfig::thesis(THESIS_VOLUME_STEP);
    let mut config = EvolutionConfig::thesis(seed);
    config.generations = generations;
    let steps = AtomicU64::new(0);
    let make = || HeatEngineMdp::new(&env_config).map_err(gomdp_core::Error::from);
    let fitness = |env: &mut HeatEngineMdp, net: &gomdp_agents::Mlp, s: u64| {
        let r = episodic_return(env, net, s, 1_000_000);
        steps.fetch_add(env.ledger().len() as u64, Ordering::Relaxed);
        r
    };
    let mut curve = Vec::new();
    let mut replay_err = None;
    let mut on_generation = |_: &gomdp_agents::GenerationRecord, net: &gomdp_agents::Mlp| match greedy(&env_config, net) {
        Ok(t) => curve.push((steps.load(Ordering::Relaxed) as f64, t.efficiency())),
        Err(e) => replay_err = Some(e),
    };
    let result = evolve(&config, make, fitness, &mut on_generation).map_err(|e| Error::Config(e.to_string()))?;
    if let Some(e) = replay_err {
        return Err(e);
    }
    Ok(EvolutionCurve { efficiency: curve, best: greedy(&env_config, &result.best)? })
}

fn greedy(config: &HeatEngineMdpConfig, net: &gomdp_agents::Mlp) -> Result<Trajectory> {
    let mut env = HeatEngineMdp::new(config)?;
    rollout_greedy(&mut env, net, 0, 1_000_000, &mut |_, _| {})?;
    Ok(Trajectory { ledger: env.ledger().clone(), work: env.net_work(), heat: env.heat_used() })
}

/// The η of each evaluation of a PPO run, by environment step.
#[must_use]
pub fn ppo_efficiency_curve(record: &RunRecord) -> Vec<(f64, f64)> {
    record
        .evals
        .iter()
        .filter_map(|p| p.episodes.first().map(|e| (p.global_step as f64, episode_efficiency(e))))
        .collect()
}

fn episode_efficiency(e: &EvalEpisode) -> f64 {
    let (w, q) = (e.final_info.get("work").copied().unwrap_or(0.0), e.final_info.get("heat_in").copied().unwrap_or(0.0));
    if q > 0.0 { w / q } else { 0.0 }
}

/// The most efficient evaluated trajectory of a PPO run (ties: more work), and its step.
pub fn best_ppo_trajectory(record: &RunRecord) -> Result<Option<(u64, Trajectory)>> {
    let mut best: Option<(u64, Trajectory)> = None;
    for p in &record.evals {
        let Some(e) = p.episodes.first() else { continue };
        let t = replay(&e.actions)?;
        let better = best.as_ref().is_none_or(|(_, b)| (t.efficiency(), t.work) > (b.efficiency(), b.work));
        if better {
            best = Some((p.global_step, t));
        }
    }
    Ok(best)
}

fn cycle_rows(who: &str, cycles: &[Cycle]) -> Vec<Vec<String>> {
    if cycles.is_empty() {
        return vec![vec![who.to_owned(), "-".into(), "no closed cycle".into(), "-".into(), "-".into(), "-".into(), "-".into()]];
    }
    cycles
        .iter()
        .enumerate()
        .map(|(k, c)| {
            vec![
                who.to_owned(),
                (k + 1).to_string(),
                c.class.name().to_owned(),
                c.steps.len().to_string(),
                format!("{:.6}", c.work),
                format!("{:.6}", c.heat_in),
                if c.heat_in > 0.0 { format!("{:.4}", c.work / c.heat_in) } else { "-".into() },
            ]
        })
        .collect()
}

fn summary(cycles: &[Cycle]) -> String {
    let count = |k: CycleClass| cycles.iter().filter(|c| c.class == k && c.work > 1e-9).count();
    format!(
        "{} work-producing cycles ({} Carnot-like, {} Stirling-like, {} other)",
        cycles.iter().filter(|c| c.work > 1e-9).count(),
        count(CycleClass::CarnotLike),
        count(CycleClass::StirlingLike),
        count(CycleClass::Other)
    )
}

/// Runs the section (`heat-ppo`) at the sizes of `ctx.scale`.
pub fn reproduce(ctx: &ReproduceContext) -> Result<Section> {
    let generations = match ctx.scale {
        Scale::Quick => 15,
        Scale::Thesis => 300,
    };
    reproduce_with(ctx, &ppo_spec(ctx.scale, gomdp_core::derive_seed(ctx.seed, 40)), generations)
}

/// Runs the section with PPO run `spec` and `generations` of evolution.
pub fn reproduce_with(ctx: &ReproduceContext, spec: &RunSpec, generations: usize) -> Result<Section> {
    let spec = spec.clone();
    let dir = ctx.subdir("heat-ppo")?;
    let rel = |p: &Path| PathBuf::from("heat-ppo").join(p.file_name().unwrap_or_default());
    let engine = EngineConfig::thesis(THESIS_VOLUME_STEP).check()?;
    let runs = dir.join("runs");
    run_specs(std::slice::from_ref(&spec), &runs, ShardSelection::all(), true, ctx.progress)?;
    let record = read_record(&runs, &spec).ok_or_else(|| Error::Config("the PPO heat-engine run left no record".into()))?;
    let evo = evolution_curve(generations, gomdp_core::derive_seed(ctx.seed, 41))?;
    (ctx.progress)("heat-ppo evolution", 1, 1);

    let ppo_curve = ppo_efficiency_curve(&record);
    let (best_step, best) = best_ppo_trajectory(&record)?.ok_or_else(|| Error::Config("the PPO run has no evaluation".into()))?;
    let final_ppo = record.final_eval().and_then(|p| p.episodes.first()).map(|e| replay(&e.actions)).transpose()?;
    let eta_stirling = stirling_efficiency(engine.cold_temp(), engine.hot_temp(), 5.0);
    let coarse = EngineConfig::thesis(2e-4).check()?;
    let best_coarse = best_grid_cycle(&coarse, GridStart::Anywhere).map_or(f64::NAN, |c| c.efficiency);
    let best_fine = best_grid_cycle(&engine, GridStart::Anywhere).map_or(f64::NAN, |c| c.efficiency);
    let eta_carnot = carnot_efficiency(engine.cold_temp(), engine.hot_temp());

    // Figure 4.3 b: η of the greedy policy through training, PPO and evolution.
    let curve_png = dir.join("efficiency_curve.png");
    let x_max = ppo_curve.iter().chain(&evo.efficiency).map(|p| p.0).fold(1.0, f64::max);
    let flat = |y: f64| vec![(0.0, y), (x_max, y)];
    band_plot(
        &curve_png,
        &Axes::new("thermal efficiency of the greedy trajectory while learning ΔW", "environment steps", "η = ΔW / ΔQ").with_x_range(0.0, x_max).with_y_range(-0.05, 0.45),
        &[],
        &[
            Series::new("PPO (greedy policy)", ppo_curve.clone(), 0),
            Series::new("evolution (best of generation)", evo.efficiency.clone(), 1),
            Series::new("Carnot limit 0.4", flat(eta_carnot), 7),
            Series::new("Stirling, r = 5", flat(eta_stirling), 2),
        ],
    )?;

    // Figure 4.3 a: best PPO trajectory over the discretised Carnot cycle.
    let carnot = discretised_carnot(&engine)?;
    let carnot_ledger = run_on_grid(&engine, 0, engine.initial_state(), &carnot.actions());
    let pv_png = dir.join("ppo_best_pv.png");
    plot_pv(
        &pv_png,
        &format!("best PPO trajectory (step {best_step}, η = {:.4}) over the discretised Carnot cycle", best.efficiency()),
        &engine,
        &best.ledger,
        vec![pv_series("discretised Carnot cycle", &engine, &carnot_ledger, 7)],
    )?;

    // Figure 4.3 c-d: ΔW against ΔQ (ΔQ in analytic Carnot cycles).
    let unit = carnot_heat_in(&engine);
    let normalise = |ledger: &ThermoLedger| -> Vec<(f64, f64)> {
        std::iter::once((0.0, 0.0)).chain(ledger.work_against_heat().into_iter().map(|(q, w)| (q / unit, w))).collect()
    };
    let n_fit = (THESIS_HEAT_BUDGET / carnot.heat_in).floor() as usize;
    let ideal = run_on_grid(&engine, 0, engine.initial_state(), &carnot.trajectory(n_fit.max(1)));
    let wq_png = dir.join("work_heat.png");
    band_plot(
        &wq_png,
        &Axes::new("ΔW against ΔQ: best PPO and evolved trajectories, references", "ΔQ (analytic Carnot cycles)", "ΔW (kJ)"),
        &[],
        &[
            Series::new("best PPO", normalise(&best.ledger), 0),
            Series::new("best evolved", normalise(&evo.best.ledger), 1),
            Series::new("discretised Carnot cycles", normalise(&ideal), 7),
            Series::new("full-range Stirling cycles", normalise(&stirling_trajectory(&engine, 2)), 2),
        ],
    )?;

    let ppo_cycles = find_cycles(&best.ledger);
    let evo_cycles = find_cycles(&evo.best.ledger);
    let mut rows = cycle_rows("best PPO", &ppo_cycles);
    rows.extend(cycle_rows("best evolved", &evo_cycles));
    let cycles_table = Table {
        caption: "Closed cycles of the best trajectories, classified by the processes they use (Carnot-like: isotherms and adiabats, no isochore; Stirling-like: isotherms and isochoric temperature changes, no adiabat; other: the rest)".into(),
        header: ["trajectory", "cycle", "class", "steps", "ΔW (kJ)", "ΔQ_in (kJ)", "η"].map(String::from).to_vec(),
        rows,
    };
    let closed = Table {
        caption: "Closed forms beside the learned trajectories".into(),
        header: ["quantity", "gomdp", "expected"].map(String::from).to_vec(),
        rows: vec![
            vec!["Stirling efficiency, compression ratio 5".into(), format!("{eta_stirling:.6}"), "0.291375".into()],
            vec!["best four-stroke cycle, grid dV = 2e-4 m^3".into(), format!("{best_coarse:.6}"), "0.397204".into()],
            vec!["best four-stroke cycle, grid dV = 2e-5 m^3 (the engine PPO learns on)".into(), format!("{best_fine:.6}"), "0.399990".into()],
            vec!["Carnot limit 1 - T_c/T_h".into(), format!("{eta_carnot:.6}"), "0.4".into()],
            vec!["best PPO trajectory η (ΔW, ΔQ in kJ)".into(), format!("{:.6} ({:.6}, {:.6})", best.efficiency(), best.work, best.heat), "thesis: Stirling-like, below 0.4".into()],
            vec!["best evolved trajectory η (ΔW, ΔQ in kJ)".into(), format!("{:.6} ({:.6}, {:.6})", evo.best.efficiency(), evo.best.work, evo.best.heat), "-".into()],
        ],
    };
    let peak = ppo_curve.iter().copied().fold((0.0, f64::NEG_INFINITY), |b, p| if p.1 > b.1 { p } else { b });
    let mut body = String::new();
    let _ = writeln!(
        body,
        "PPO (thesis §4.3.3: gamma 0.99, clip 0.2, c1 0.5, c2 0.01, minibatch 128, learning rate 2.5e-4, the `thesis` preset over SB3's defaults: \
         10 epochs, 2048 steps per update, one environment; separate policy and value networks of one hidden layer of 256 tanh units, \
         the evolutionary search's shape) trains on `{HEAT_ENGINE_MDP_ID}` (dV = {THESIS_VOLUME_STEP} m^3, reward ΔW at the end) for {} steps; \
         its greedy policy is replayed every {} updates ({} evaluations). Evolution (population 100, keep 25, ε = 0.05, fitness ΔW) runs {generations} generations beside it.\n",
        record.global_step,
        spec.eval_every.unwrap_or(1),
        record.evals.len()
    );
    let _ = writeln!(
        body,
        "The most efficient greedy PPO trajectory appeared at step {best_step} with η = {:.4} (ΔW = {:.4} kJ); the greedy η peaked at {:.4} at step {:.0} \
         and ended at {:.4} (the thesis: best at about 2.5e5 steps, then declining). Its cycles: {}; the best evolved trajectory: {} (η = {:.4}).\n",
        best.efficiency(),
        best.work,
        peak.1,
        peak.0,
        final_ppo.as_ref().map_or(f64::NAN, Trajectory::efficiency),
        summary(&ppo_cycles),
        summary(&evo_cycles),
        evo.best.efficiency()
    );
    let trap = stirling_trap(&ppo_cycles);
    let _ = writeln!(
        body,
        "Stirling trap: {}.",
        if trap {
            "it appears: the best PPO trajectory produces work only with Stirling-like cycles and never a Carnot-like one, as the thesis reports".to_owned()
        } else if ppo_cycles.iter().any(|c| c.class == CycleClass::CarnotLike && c.work > 1e-9) {
            "it does not appear: the best PPO trajectory contains a Carnot-like cycle".to_owned()
        } else {
            "not observed: the best PPO trajectory closes no work-producing Stirling-like cycle".to_owned()
        }
    );
    if ctx.scale == Scale::Quick {
        let _ = writeln!(
            body,
            "\nThis is the quick scale: {} PPO steps and {generations} generations, against the thesis's 2e6 steps. \
             It is too short to test the thesis's claim (the trap forms over about 2.5e5 steps); run `gomdp reproduce --thesis-scale --only heat-ppo` for that.",
            record.global_step
        );
    }
    Ok(Section {
        title: "Chapter 4: PPO on the MDP heat engine".into(),
        body,
        tables: vec![closed, cycles_table],
        figures: vec![
            Figure { path: rel(&curve_png), caption: "η of the greedy PPO trajectory and of evolution's best network against environment steps (figure 4.3 b)".into() },
            Figure { path: rel(&pv_png), caption: "the most efficient PPO trajectory in the P-V plane over the discretised Carnot cycle (figure 4.3 a)".into() },
            Figure { path: rel(&wq_png), caption: "ΔW against ΔQ of the best PPO and evolved trajectories, discretised Carnot and full-range Stirling cycles (figure 4.3 c-d)".into() },
        ],
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use gomdp_heat::{Engine, ReferenceCycle};

    fn carnot_actions(e: &Engine) -> Vec<Process> {
        discretised_carnot(e).unwrap().actions()
    }

    fn engine(dv: f64) -> Engine {
        EngineConfig::thesis(dv).check().unwrap()
    }

    #[test]
    fn full_range_stirling_cycles_are_stirling_like() {
        let e = engine(2e-4);
        let cycles = find_cycles(&stirling_trajectory(&e, 3));
        // Three repetitions close two cycles: the first repetition's start (V_max, T_c) is left
        // for good when the second compression cools isochorically from T_h.
        assert!(cycles.len() >= 2, "{cycles:?}");
        for c in &cycles {
            assert_eq!(c.class, CycleClass::StirlingLike, "{c:?}");
            assert!(!c.adiabatic);
            // Heating from T_c to T_h and cooling back: 2 (T_h - T_c) of isochoric change.
            assert!((c.isochoric_dt - 400.0).abs() < 1e-6, "{}", c.isochoric_dt);
            // The full-range Stirling cycle's efficiency, ratio V_max/V_min = 5.
            assert!((c.work / c.heat_in - 0.291375).abs() < 5e-7, "{}", c.work / c.heat_in);
        }
        assert!(stirling_trap(&cycles));
    }

    #[test]
    fn carnot_cycles_are_carnot_like() {
        for dv in [2e-4, 2e-5] {
            let e = engine(dv);
            let carnot = discretised_carnot(&e).unwrap();
            let ledger = run_on_grid(&e, 0, e.initial_state(), &carnot.trajectory(3));
            let cycles = find_cycles(&ledger);
            assert!(cycles.len() >= 2, "{cycles:?}");
            for c in &cycles {
                assert_eq!(c.class, CycleClass::CarnotLike, "dV {dv}: {c:?}");
                assert!((c.work / c.heat_in - carnot.efficiency).abs() < 1e-9);
            }
            assert!(!stirling_trap(&cycles));
        }
        // The ideal Carnot cycle closes exactly: no isochoric change at all.
        let e = engine(2e-5);
        let ideal = ReferenceCycle::carnot(&e).unwrap().simulate(&e, 2, 2e-5);
        let cycles = find_cycles(&ideal);
        assert!(!cycles.is_empty() && cycles.iter().all(|c| c.class == CycleClass::CarnotLike && c.isochoric_dt < 1e-6));
        // The same strokes with an explicit isochore added are no longer Carnot-like.
        let mut actions = carnot_actions(&e);
        actions.push(Process::IsochoricCooling);
        let ledger = run_on_grid(&e, 0, e.initial_state(), &[actions.clone(), actions].concat());
        assert!(find_cycles(&ledger).iter().all(|c| c.class != CycleClass::CarnotLike));
    }

    #[test]
    fn otto_and_back_and_forth_moves_are_other() {
        let e = engine(2e-5);
        let otto = ReferenceCycle::otto(&e, 2.0).unwrap().simulate(&e, 2, 2e-5);
        let cycles = find_cycles(&otto);
        assert!(!cycles.is_empty() && cycles.iter().all(|c| c.class == CycleClass::Other), "{cycles:?}");
        let wiggle = run_on_grid(&e, 0, e.initial_state(), &[Process::ColdIsothermalCompression, Process::ColdIsothermalExpansion]);
        let cycles = find_cycles(&wiggle);
        assert_eq!(cycles.len(), 1);
        assert_eq!((cycles[0].class, cycles[0].steps.clone()), (CycleClass::Other, vec![0, 1]));
        assert!(cycles[0].work.abs() < 1e-12);
        assert!(!stirling_trap(&cycles));
    }

    /// A tiny PPO run: the record's evaluations replay to the returns they recorded.
    #[test]
    fn tiny_ppo_run_replays_its_evaluations() {
        let root = std::env::temp_dir().join(format!("gomdp-heat-ppo-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&root);
        let spec = RunSpec { steps: 2 * 512, num_steps: 512, hidden: vec![16], eval_every: Some(1), ..ppo_spec(Scale::Quick, 3) };
        run_specs(std::slice::from_ref(&spec), &root, ShardSelection::all(), false, &|_, _, _| {}).unwrap();
        let record = read_record(&root, &spec).unwrap();
        assert_eq!(record.evals.len(), 2);
        for p in &record.evals {
            let e = &p.episodes[0];
            let t = replay(&e.actions).unwrap();
            assert!((t.work - e.episodic_return).abs() < 1e-9, "{} vs {}", t.work, e.episodic_return);
            assert!((episode_efficiency(e) - t.efficiency()).abs() < 1e-9);
        }
        assert_eq!(ppo_efficiency_curve(&record).len(), 2);
        std::fs::remove_dir_all(&root).unwrap();
    }

    /// The section at a tiny scale writes every figure it lists and prints the closed forms.
    #[test]
    fn tiny_section_writes_its_figures() {
        let out = std::env::temp_dir().join(format!("gomdp-heat-ppo-section-{}", std::process::id()));
        let ctx = ReproduceContext { out_dir: out.clone(), scale: Scale::Quick, seed: 0, progress: &|_, _, _| {} };
        let spec = RunSpec { steps: 2 * 512, num_steps: 512, hidden: vec![16], eval_every: Some(1), ..ppo_spec(Scale::Quick, 1) };
        let section = reproduce_with(&ctx, &spec, 2).unwrap();
        for fig in &section.figures {
            assert!(out.join(&fig.path).is_file(), "{} missing", fig.path.display());
        }
        let closed = &section.tables[0];
        for (row, expect) in closed.rows.iter().zip(["0.291375", "0.397204", "0.399990", "0.400000"]) {
            assert_eq!(row[1], expect, "{row:?}");
        }
        assert!(section.body.contains("Stirling trap"));
        assert!(section.body.contains("too short to test"));
        let _ = std::fs::remove_dir_all(&out);
    }
}
