//! Chapter 4 in the report: the model heat engine's reference cycles (figure 4.2), evolutionary
//! learning on the POMDP engine (§4.2) and on the MDP engine (§4.4, figure 4.3 b-d), and the
//! table of reference efficiencies against their closed forms.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use gomdp_agents::{
    EvolutionConfig, EvolutionError, GenerationRecord, Mlp, episodic_return, evolve, rollout_greedy,
};
use gomdp_heat::{
    CycleKind, Engine, EngineConfig, GridStart, HeatEngine, HeatEngineConfig, HeatEngineMdp,
    HeatEngineMdpConfig, Process, ReferenceCycle, THESIS_HEAT_BUDGET, THESIS_VOLUME_STEP,
    ThermoLedger, best_grid_cycle, carnot_heat_in, discretised_carnot, mdp_stirling_work,
    mdp_work_ceiling, otto_efficiency, otto_max_ratio, stirling_efficiency,
};

use crate::error::{Error, Result};
use crate::plot::{Axes, Series, line_plot};
use crate::report::{Figure, ReproduceContext, Scale, Section, Table, save};

/// Which engine an evolution run learns on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EngineKind {
    /// The POMDP engine (thesis §4.1): fitness η = max_K η_K.
    Pomdp,
    /// The MDP engine (thesis §4.3.1): fitness ΔW = W^*_K - W_0^*.
    Mdp,
}

/// One evolution run on a heat engine.
#[derive(Debug, Clone, PartialEq)]
pub struct HeatEvolutionConfig {
    /// Which engine, and so which fitness.
    pub engine: EngineKind,
    /// dV in m^3 (default 2e-5).
    pub volume_step: f64,
    /// The search's hyper-parameters (thesis §4.2).
    pub evolution: EvolutionConfig,
}

/// The outcome of [`run_evolution`].
#[derive(Debug, Clone)]
pub struct HeatEvolutionRun {
    /// The configuration run.
    pub config: HeatEvolutionConfig,
    /// Fitness statistics per generation.
    pub history: Vec<GenerationRecord>,
    /// The best network.
    pub best_net: Mlp,
    /// The best network's trajectory, step by step.
    pub best_ledger: ThermoLedger,
    /// η = max_K η_K of the best trajectory (POMDP) or ΔW/ΔQ at its end (MDP).
    pub efficiency: f64,
    /// Net work ΔW of the best trajectory in kJ (at its end).
    pub net_work: f64,
    /// Heat drawn from the hot bath ΔQ of the best trajectory in kJ (at its end).
    pub heat_in: f64,
    /// The most efficient four-stroke cycle the dV grid allows (the target of the evolutionary search).
    pub grid_optimum: f64,
    /// First generation (from 1) whose best fitness came within 0.001 of `grid_optimum`
    /// (POMDP engine only).
    pub generation_within_tolerance: Option<usize>,
}

/// A reference cycle simulated for several repetitions (figure 4.2).
#[derive(Debug, Clone)]
pub struct CycleRun {
    /// Which cycle.
    pub kind: CycleKind,
    /// Its compression ratio.
    pub ratio: f64,
    /// Largest volume step used, m^3.
    pub volume_step: f64,
    /// Steps per cycle.
    pub steps_per_cycle: usize,
    /// η of the simulated trajectory.
    pub efficiency: f64,
    /// η from the closed form.
    pub closed_form: f64,
    /// Every step.
    pub ledger: ThermoLedger,
    /// The physics used.
    pub engine: Engine,
}

/// How close to the grid optimum counts as rediscovering it (within 0.001 in efficiency).
pub const GRID_OPTIMUM_TOLERANCE: f64 = 1e-3;

impl EngineKind {
    /// Parses `pomdp` or `mdp`.
    pub fn parse(name: &str) -> Result<Self> {
        match name {
            "pomdp" => Ok(EngineKind::Pomdp),
            "mdp" => Ok(EngineKind::Mdp),
            other => Err(Error::Config(format!(
                "unknown heat engine `{other}`; expected pomdp or mdp"
            ))),
        }
    }

    /// Lower-case name.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            EngineKind::Pomdp => "pomdp",
            EngineKind::Mdp => "mdp",
        }
    }
}

impl HeatEvolutionConfig {
    /// The thesis's run: dV = 2e-5 m^3, population 100, keep 25, ε = 0.05, 300 generations.
    #[must_use]
    pub fn thesis(engine: EngineKind, seed: u64) -> Self {
        HeatEvolutionConfig {
            engine,
            volume_step: THESIS_VOLUME_STEP,
            evolution: EvolutionConfig::thesis(seed),
        }
    }
}

/// Simulates `n_cycles` repetitions of the reference cycle `kind` (Stirling and Otto of
/// compression ratio `ratio`; the thesis's 5 and 2 when `None`) with strokes split into steps of
/// at most `volume_step` m^3.
pub fn run_cycle(
    kind: CycleKind,
    ratio: Option<f64>,
    volume_step: f64,
    n_cycles: usize,
) -> Result<CycleRun> {
    let engine = EngineConfig::thesis(volume_step).check()?;
    let cycle = match (kind, ratio) {
        (CycleKind::Stirling, Some(r)) => ReferenceCycle::stirling(&engine, r)?,
        (CycleKind::Otto, Some(r)) => ReferenceCycle::otto(&engine, r)?,
        _ => ReferenceCycle::figure_4_2(&engine, kind)?,
    };
    let ledger = cycle.simulate(&engine, n_cycles.max(1), volume_step);
    let steps_per_cycle = ledger.len() / n_cycles.max(1);
    Ok(CycleRun {
        kind,
        ratio: cycle.ratio,
        volume_step,
        steps_per_cycle,
        efficiency: ledger.efficiency().unwrap_or(f64::NAN),
        closed_form: cycle.closed_form_efficiency(&engine),
        ledger,
        engine,
    })
}

/// Runs the evolutionary search of thesis §4.2 on a heat engine and replays the best network.
pub fn run_evolution(
    config: &HeatEvolutionConfig,
    on_generation: &mut dyn FnMut(&GenerationRecord),
) -> Result<HeatEvolutionRun> {
    let engine = EngineConfig::thesis(config.volume_step).check()?;
    let grid_optimum =
        best_grid_cycle(&engine, GridStart::Anywhere).map_or(f64::NAN, |c| c.efficiency);
    let max_steps = 1_000_000;
    let mut callback = |record: &GenerationRecord, _: &Mlp| on_generation(record);
    let (result, best_ledger, efficiency, net_work, heat_in) = match config.engine {
        EngineKind::Pomdp => {
            let env_config = HeatEngineConfig::thesis(config.volume_step);
            let make = || HeatEngine::new(&env_config).map_err(gomdp_core::Error::from);
            let result = evolve(
                &config.evolution,
                make,
                |env, net, seed| episodic_return(env, net, seed, max_steps),
                &mut callback,
            )
            .map_err(evolution_error)?;
            let mut env = HeatEngine::new(&env_config)?;
            rollout_greedy(&mut env, &result.best, 0, max_steps, &mut |_, _| {})?;
            let ledger = env.ledger().clone();
            let (work, heat) = best_prefix(&ledger);
            (result, ledger, env.score(), work, heat)
        }
        EngineKind::Mdp => {
            let env_config = HeatEngineMdpConfig::thesis(config.volume_step);
            let make = || HeatEngineMdp::new(&env_config).map_err(gomdp_core::Error::from);
            let result = evolve(
                &config.evolution,
                make,
                |env, net, seed| episodic_return(env, net, seed, max_steps),
                &mut callback,
            )
            .map_err(evolution_error)?;
            let mut env = HeatEngineMdp::new(&env_config)?;
            rollout_greedy(&mut env, &result.best, 0, max_steps, &mut |_, _| {})?;
            let (work, heat) = (env.net_work(), env.heat_used());
            let eta = if heat > 0.0 { work / heat } else { 0.0 };
            (result, env.ledger().clone(), eta, work, heat)
        }
    };
    let generation_within_tolerance = match config.engine {
        EngineKind::Pomdp => result
            .history
            .iter()
            .find(|r| r.best >= grid_optimum - GRID_OPTIMUM_TOLERANCE)
            .map(|r| r.generation),
        EngineKind::Mdp => None,
    };
    Ok(HeatEvolutionRun {
        config: config.clone(),
        history: result.history,
        best_net: result.best,
        best_ledger,
        efficiency,
        net_work,
        heat_in,
        grid_optimum,
        generation_within_tolerance,
    })
}

/// (ΣW, ΣQ_in) up to the step where η_K peaks (the whole ledger when heat was never drawn).
fn best_prefix(ledger: &ThermoLedger) -> (f64, f64) {
    let k = ledger.best_efficiency().map_or(ledger.len(), |(_, k)| k);
    let steps = &ledger.steps()[..k];
    (
        steps.iter().map(|s| s.work).sum(),
        steps.iter().map(|s| s.heat_in).sum(),
    )
}

fn evolution_error(err: EvolutionError) -> Error {
    match err {
        EvolutionError::Core(inner) => Error::Core(inner),
        other => Error::Config(other.to_string()),
    }
}

/// Writes the learning curve as CSV (`generation,best,mean,median,best_ever`), atomically.
pub fn write_learning_curve_csv(path: &Path, history: &[GenerationRecord]) -> Result<()> {
    let mut csv = String::from("generation,best,mean,median,best_ever\n");
    for r in history {
        let _ = writeln!(
            csv,
            "{},{:.9},{:.9},{:.9},{:.9}",
            r.generation, r.best, r.mean, r.median, r.best_ever
        );
    }
    save(path, csv.as_bytes())
}

/// The P-V diagram of `ledger` with each step coloured by its process (figure 4.2 a-c), plus
/// `overlays` drawn on top (V in L, P in kPa).
pub fn plot_pv(
    path: &Path,
    title: &str,
    engine: &Engine,
    ledger: &ThermoLedger,
    overlays: Vec<Series>,
) -> Result<()> {
    let mut series = Vec::new();
    let mut labelled = [false; 8];
    for step in ledger.steps() {
        let Some(process) = step.process else {
            continue;
        };
        if step.rejection.is_some() || step.before == step.after {
            continue;
        }
        let index = process.index();
        let name = if labelled[index] {
            String::new()
        } else {
            process.label().to_owned()
        };
        labelled[index] = true;
        let points = step
            .path(engine, 12)
            .into_iter()
            .map(|(v, p)| (v * 1e3, p))
            .collect();
        series.push(Series::new(name, points, index));
    }
    series.extend(overlays);
    let axes = Axes::new(title, "volume V (L)", "pressure P (kPa)").with_x_range(
        engine.min_volume() * 1e3 * 0.95,
        engine.max_volume() * 1e3 * 1.02,
    );
    line_plot(path, &axes, &series)
}

/// The P-V path of a whole ledger as one series (for overlays), V in L.
pub(crate) fn pv_series(name: &str, engine: &Engine, ledger: &ThermoLedger, color: usize) -> Series {
    let mut points = Vec::new();
    for step in ledger.steps() {
        if step.rejection.is_none() {
            points.extend(step.path(engine, 12).into_iter().map(|(v, p)| (v * 1e3, p)));
        }
    }
    Series::new(name, points, color)
}

/// η_K against the number of cycles performed, with η_max, η_S and η_O for reference
/// (figure 4.2 d-f).
pub fn plot_efficiency_against_cycles(path: &Path, run: &CycleRun) -> Result<()> {
    let per_cycle = run.steps_per_cycle.max(1) as f64;
    let curve: Vec<(f64, f64)> = run
        .ledger
        .efficiency_curve()
        .into_iter()
        .enumerate()
        .filter_map(|(k, eta)| eta.map(|e| ((k + 1) as f64 / per_cycle, e)))
        .collect();
    let n_cycles = run.ledger.len() as f64 / per_cycle;
    let lowest = curve.iter().map(|p| p.1).fold(0.0f64, f64::min).max(-1.0);
    let flat = |y: f64| vec![(0.0, y), (n_cycles, y)];
    let (cold, hot) = (run.engine.cold_temp(), run.engine.hot_temp());
    let full_ratio = run.engine.max_volume() / run.engine.min_volume();
    let series = vec![
        Series::new(format!("{} cycle", run.kind.name()), curve, 0),
        Series::new("η_max = 1 - T_c/T_h", flat(1.0 - cold / hot), 7),
        Series::new(
            format!("η_S (r = {full_ratio})"),
            flat(stirling_efficiency(cold, hot, full_ratio)),
            1,
        ),
        Series::new("η_O (r = 2)", flat(otto_efficiency(2.0)), 2),
    ];
    let axes = Axes::new(
        format!("thermal efficiency of repeated {} cycles", run.kind.name()),
        "cycles",
        "η_K",
    )
    .with_x_range(0.0, n_cycles)
    .with_y_range(lowest - 0.05, 0.45);
    line_plot(path, &axes, &series)
}

/// Writes a reference cycle's P-V diagram and η-against-cycles plot into `dir`; returns the files.
pub fn write_cycle_outputs(dir: &Path, run: &CycleRun) -> Result<(PathBuf, PathBuf)> {
    let pv = dir.join(format!("{}_pv.png", run.kind.name()));
    let title = format!(
        "{} cycle (r = {:.3}), η = {:.6}",
        run.kind.name(),
        run.ratio,
        run.efficiency
    );
    let one = ReferenceCycle::figure_4_2(&run.engine, run.kind).ok();
    let single = match (run.kind, one) {
        (CycleKind::Carnot, Some(c)) => c.simulate(&run.engine, 1, run.volume_step),
        _ => {
            let mut l = ThermoLedger::new();
            for s in &run.ledger.steps()[..run.steps_per_cycle.min(run.ledger.len())] {
                l.push(*s);
            }
            l
        }
    };
    plot_pv(&pv, &title, &run.engine, &single, Vec::new())?;
    let eta = dir.join(format!("{}_efficiency.png", run.kind.name()));
    plot_efficiency_against_cycles(&eta, run)?;
    Ok((pv, eta))
}

/// Writes an evolution run's outputs into `dir`: the learning curve (CSV and PNG), the best
/// trajectory's P-V diagram over the discretised Carnot cycle (figure 4.3 a) and its ΔW against
/// ΔQ (figure 4.3 c-d), with ΔQ = 1 the heat of one analytic Carnot cycle. Returns the files.
pub fn write_evolution_outputs(dir: &Path, run: &HeatEvolutionRun) -> Result<Vec<PathBuf>> {
    let name = run.config.engine.name();
    let engine = EngineConfig::thesis(run.config.volume_step).check()?;
    let csv = dir.join(format!("evolution_{name}_curve.csv"));
    write_learning_curve_csv(&csv, &run.history)?;

    let curve = dir.join(format!("evolution_{name}_curve.png"));
    let best: Vec<(f64, f64)> = run
        .history
        .iter()
        .map(|r| (r.generation as f64, r.best))
        .collect();
    let median: Vec<(f64, f64)> = run
        .history
        .iter()
        .map(|r| (r.generation as f64, r.median))
        .collect();
    let n_gen = run.history.len() as f64;
    let (fitness, reference, reference_name, y_range) = match run.config.engine {
        EngineKind::Pomdp => (
            "η = max_K η_K",
            run.grid_optimum,
            "grid optimum",
            (-0.05, 0.42),
        ),
        EngineKind::Mdp => {
            let ceiling = mdp_work_ceiling(&engine, THESIS_HEAT_BUDGET);
            (
                "ΔW (kJ)",
                ceiling,
                "ceiling η_C Q_0*",
                (-0.05, ceiling * 1.1),
            )
        }
    };
    line_plot(
        &curve,
        &Axes::new(
            format!(
                "evolutionary learning on the {name} engine (seed {})",
                run.config.evolution.seed
            ),
            "generation",
            fitness,
        )
        .with_x_range(1.0, n_gen.max(2.0))
        .with_y_range(y_range.0, y_range.1),
        &[
            Series::new(
                reference_name,
                vec![(1.0, reference), (n_gen.max(2.0), reference)],
                7,
            ),
            Series::new(
                "median of generation",
                median
                    .into_iter()
                    .map(|(g, m)| (g, m.max(y_range.0)))
                    .collect(),
                1,
            ),
            Series::new("best of generation", best, 0),
        ],
    )?;

    let carnot = discretised_carnot(&engine)?;
    let carnot_ledger =
        gomdp_heat::run_on_grid(&engine, 0, engine.initial_state(), &carnot.actions());
    let pv = dir.join(format!("evolution_{name}_pv.png"));
    plot_pv(
        &pv,
        &format!(
            "best {name} trajectory (η = {:.6}) over the discretised Carnot cycle",
            run.efficiency
        ),
        &engine,
        &run.best_ledger,
        vec![pv_series(
            "discretised Carnot cycle",
            &engine,
            &carnot_ledger,
            7,
        )],
    )?;

    let work_heat = dir.join(format!("evolution_{name}_work_heat.png"));
    let unit = carnot_heat_in(&engine);
    let normalise = |ledger: &ThermoLedger| -> Vec<(f64, f64)> {
        std::iter::once((0.0, 0.0))
            .chain(
                ledger
                    .work_against_heat()
                    .into_iter()
                    .map(|(q, w)| (q / unit, w)),
            )
            .collect()
    };
    // The ideal trajectory under the MDP budget: as many discretised Carnot cycles as fit.
    let n_fit = (THESIS_HEAT_BUDGET / carnot.heat_in).floor() as usize;
    let ideal = gomdp_heat::run_on_grid(
        &engine,
        0,
        engine.initial_state(),
        &carnot.trajectory(n_fit.max(1)),
    );
    let stirling = stirling_trajectory(&engine, 2);
    line_plot(
        &work_heat,
        &Axes::new(
            format!("ΔW against ΔQ: best {name} trajectory and references"),
            "ΔQ (analytic Carnot cycles)",
            "ΔW (kJ)",
        ),
        &[
            Series::new(
                format!("best evolved ({name})"),
                normalise(&run.best_ledger),
                0,
            ),
            Series::new("discretised Carnot cycles", normalise(&ideal), 7),
            Series::new("full-range Stirling cycles", normalise(&stirling), 1),
            Series::new("Q_0* budget", vec![(5.0, 0.0), (5.0, 0.35)], 3),
        ],
    )?;
    Ok(vec![csv, curve, pv, work_heat])
}

/// `n` full-range Stirling cycles on the dV grid from (V_max, T_c) (no budget).
pub(crate) fn stirling_trajectory(engine: &Engine, n: usize) -> ThermoLedger {
    let steps = engine.n_volume_steps();
    let mut actions = Vec::new();
    for _ in 0..n {
        actions.extend(std::iter::repeat_n(
            Process::ColdIsothermalCompression,
            steps,
        ));
        actions.push(Process::IsochoricHeating);
        actions.extend(std::iter::repeat_n(Process::HotIsothermalExpansion, steps));
    }
    gomdp_heat::run_on_grid(engine, 0, engine.initial_state(), &actions)
}

/// The table of reference efficiencies: simulated against closed form.
pub fn reference_table() -> Result<Table> {
    let mut rows = Vec::new();
    let fmt = |x: f64| format!("{x:.6}");
    let diff = |a: f64, b: f64| format!("{:.1e}", (a - b).abs());
    for dv in [2e-4, THESIS_VOLUME_STEP] {
        for (kind, ratio, formula) in [
            (CycleKind::Carnot, None, "1 - T_c/T_h"),
            (
                CycleKind::Stirling,
                Some(5.0),
                "(T_h - T_c) ln r / (T_h ln r + 1.5 (T_h - T_c))",
            ),
            (
                CycleKind::Stirling,
                Some(2.0),
                "(T_h - T_c) ln r / (T_h ln r + 1.5 (T_h - T_c))",
            ),
            (CycleKind::Otto, Some(2.0), "1 - r^(-2/3)"),
        ] {
            let run = run_cycle(kind, ratio, dv, 5)?;
            rows.push(vec![
                format!("{} (r = {:.3})", kind.name(), run.ratio),
                format!("{dv:e}"),
                fmt(run.efficiency),
                fmt(run.closed_form),
                formula.to_owned(),
                diff(run.efficiency, run.closed_form),
            ]);
        }
        let engine = EngineConfig::thesis(dv).check()?;
        let discretised = discretised_carnot(&engine)?;
        rows.push(vec![
            "discretised Carnot (authors' truncated strokes)".into(),
            format!("{dv:e}"),
            fmt(discretised.efficiency),
            fmt(if dv == 2e-4 { 0.347827 } else { 0.398519 }),
            "authors' code (docs/heat.md)".into(),
            diff(
                discretised.efficiency,
                if dv == 2e-4 { 0.347827 } else { 0.398519 },
            ),
        ]);
        let best = best_grid_cycle(&engine, GridStart::Anywhere).map_or(f64::NAN, |c| c.efficiency);
        let expect = if dv == 2e-4 { 0.397204 } else { 0.399990 };
        rows.push(vec![
            "best four-stroke grid cycle (exhaustive)".into(),
            format!("{dv:e}"),
            fmt(best),
            fmt(expect),
            "exhaustive search (docs/heat.md)".into(),
            diff(best, expect),
        ]);
    }
    let engine = EngineConfig::thesis(THESIS_VOLUME_STEP).check()?;
    let limit = otto_max_ratio(engine.cold_temp(), engine.hot_temp());
    rows.push(vec![
        format!("Otto at its feasibility limit r = (T_h/T_c)^(3/2) = {limit:.4}"),
        "-".into(),
        fmt(run_cycle(CycleKind::Otto, Some(limit), THESIS_VOLUME_STEP, 1)?.efficiency),
        fmt(otto_efficiency(limit)),
        "1 - r^(-2/3) -> η_C, W -> 0".into(),
        "-".into(),
    ]);
    rows.push(vec![
        "MDP ceiling η_C Q_0* (kJ)".into(),
        "-".into(),
        fmt(ReferenceCycle::carnot(&engine)?
            .simulate(&engine, 5, THESIS_VOLUME_STEP)
            .total_work()),
        fmt(mdp_work_ceiling(&engine, THESIS_HEAT_BUDGET)),
        "5 ideal Carnot cycles".into(),
        "-".into(),
    ]);
    rows.push(vec![
        "MDP full-range Stirling η_S Q_0* (kJ)".into(),
        "-".into(),
        "-".into(),
        fmt(mdp_stirling_work(&engine, THESIS_HEAT_BUDGET)),
        "η_S Q_0* (docs/heat.md)".into(),
        "-".into(),
    ]);
    Ok(Table {
        caption: "Reference cycles of the model heat engine: simulated efficiency against the closed form \
                  (strokes split into steps of at most dV; 5 cycles)"
            .into(),
        header: ["cycle", "dV (m^3)", "simulated η", "closed form", "formula", "|difference|"].map(String::from).to_vec(),
        rows,
    })
}

/// Runs the chapter 4 section of the report.
pub fn reproduce(ctx: &ReproduceContext) -> Result<Section> {
    let dir = ctx.subdir("heat")?;
    let mut figures = Vec::new();
    let rel = |p: &Path| PathBuf::from("heat").join(p.file_name().unwrap_or_default());
    // Figure 4.2: the three reference cycles, five repetitions each.
    for (kind, letters) in [
        (CycleKind::Carnot, "a, d"),
        (CycleKind::Stirling, "b, e"),
        (CycleKind::Otto, "c, f"),
    ] {
        let run = run_cycle(kind, None, THESIS_VOLUME_STEP, 5)?;
        let (pv, eta) = write_cycle_outputs(&dir, &run)?;
        figures.push(Figure {
            path: rel(&pv),
            caption: format!(
                "{} cycle in the P-V plane, steps coloured by process (figure 4.2 {})",
                kind.name(),
                &letters[..1]
            ),
        });
        figures.push(Figure {
            path: rel(&eta),
            caption: format!(
                "η_K of five repeated {} cycles (figure 4.2 {})",
                kind.name(),
                &letters[3..]
            ),
        });
    }
    let table = reference_table()?;

    // Evolution: one POMDP run (quick) or ten seeds (thesis), and one MDP run.
    let n_seeds = match ctx.scale {
        Scale::Quick => 1,
        Scale::Thesis => 10,
    };
    let mdp_generations = match ctx.scale {
        Scale::Quick => 100,
        Scale::Thesis => 300,
    };
    let total = (n_seeds * 300 + mdp_generations) as u64;
    let mut done = 0u64;
    let mut runs = Vec::new();
    for k in 0..n_seeds {
        let config = HeatEvolutionConfig::thesis(
            EngineKind::Pomdp,
            gomdp_core::derive_seed(ctx.seed, k as u64),
        );
        let what = format!("heat: POMDP evolution {}/{n_seeds}", k + 1);
        let run = run_evolution(&config, &mut |_| {
            done += 1;
            (ctx.progress)(&what, done, total);
        })?;
        runs.push(run);
    }
    let mut mdp_config =
        HeatEvolutionConfig::thesis(EngineKind::Mdp, gomdp_core::derive_seed(ctx.seed, 100));
    mdp_config.evolution.generations = mdp_generations;
    let mdp = run_evolution(&mdp_config, &mut |_| {
        done += 1;
        (ctx.progress)("heat: MDP evolution", done, total);
    })?;
    for (run, what) in [(&runs[0], "POMDP"), (&mdp, "MDP")] {
        let files = write_evolution_outputs(&dir, run)?;
        figures.push(Figure {
            path: rel(&files[1]),
            caption: format!(
                "learning curve of evolutionary learning on the {what} engine (§4.2, §4.4)"
            ),
        });
        figures.push(Figure {
            path: rel(&files[2]),
            caption: format!(
                "best {what} trajectory over the discretised Carnot cycle (figure 4.3 a)"
            ),
        });
        figures.push(Figure { path: rel(&files[3]), caption: format!("ΔW against ΔQ for the best {what} trajectory, the discretised Carnot and Stirling cycles (figure 4.3 c-d)") });
    }

    let evolution_rows: Vec<Vec<String>> = runs
        .iter()
        .map(|r| {
            vec![
                r.config.evolution.seed.to_string(),
                format!("{:.6}", r.efficiency),
                format!("{:.6}", r.grid_optimum - r.efficiency),
                r.generation_within_tolerance
                    .map_or("not reached".into(), |g| g.to_string()),
            ]
        })
        .collect();
    let reached = runs
        .iter()
        .filter(|r| r.generation_within_tolerance.is_some())
        .count();
    let engine = EngineConfig::thesis(THESIS_VOLUME_STEP).check()?;
    let mut body = String::new();
    let _ = writeln!(
        body,
        "Monatomic ideal gas, N = 1/22.4 mol, T_h = 500 K, T_c = 300 K, V in [0.2 L, 1 L], dV = {} m^3, K = 200 steps. \
         Reference cycles are simulated with strokes split into steps of at most dV and match their closed forms \
         (table). The most efficient four-stroke cycle the grid allows has η = {:.6}; starting from V_max (no transient) \
         the best is {:.6}.\n",
        THESIS_VOLUME_STEP,
        runs[0].grid_optimum,
        best_grid_cycle(&engine, GridStart::MaxVolume).map_or(f64::NAN, |c| c.efficiency)
    );
    let _ = writeln!(
        body,
        "Evolutionary learning (population 100, keep 25, ε = 0.05, 256 tanh units, argmax, 300 generations) on the POMDP \
         engine reached within {GRID_OPTIMUM_TOLERANCE} of the grid optimum for {reached} of {} seeds. \
         The thesis reports Carnot efficiency to four decimals after about 100 generations.\n",
        runs.len()
    );
    let _ = writeln!(
        body,
        "On the MDP engine ({} generations) the best network makes ΔW = {:.6} kJ from ΔQ = {:.6} kJ (η = {:.4}); \
         the ceiling is η_C Q_0* = {:.6} kJ and a full-range Stirling strategy would give η_S Q_0* = {:.6} kJ. \
         The thesis (§4.4) finds evolution stalls after one Stirling-like cycle on this engine.",
        mdp_generations,
        mdp.net_work,
        mdp.heat_in,
        mdp.efficiency,
        mdp_work_ceiling(&engine, THESIS_HEAT_BUDGET),
        mdp_stirling_work(&engine, THESIS_HEAT_BUDGET)
    );
    Ok(Section {
        title: "Chapter 4: the model heat engine".into(),
        body,
        tables: vec![
            table,
            Table {
                caption: "Evolutionary learning on the POMDP engine (dV = 2e-5 m^3): best η after 300 generations".into(),
                header: ["seed", "best η", "grid optimum - η", "first generation within 0.001"].map(String::from).to_vec(),
                rows: evolution_rows,
            },
        ],
        figures,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn quick_config(seed: u64, generations: usize) -> HeatEvolutionConfig {
        let mut config = HeatEvolutionConfig::thesis(EngineKind::Pomdp, seed);
        config.evolution.generations = generations;
        config
    }

    /// Evolution on the POMDP engine improves, never exceeds Carnot, and its replayed best
    /// trajectory scores what the search recorded.
    #[test]
    fn evolution_on_the_pomdp_engine_learns_and_replays() {
        let run = run_evolution(&quick_config(7, 60), &mut |_| {}).unwrap();
        let first = run.history[0].best;
        let last = run.history.last().unwrap().best_ever;
        assert!(last > first, "no progress: {first} -> {last}");
        // Seed 7 rediscovers the grid optimum early (generation 42 in the 10-seed measurement).
        assert!(
            run.generation_within_tolerance.is_some_and(|g| g <= 60),
            "{:?}",
            run.history.last()
        );
        assert!(last <= 0.4 + 1e-12);
        assert!(
            (run.efficiency - last).abs() < 1e-12,
            "replay {} vs search {last}",
            run.efficiency
        );
        assert!((run.grid_optimum - 0.399990).abs() < 5e-7);
        // The first law holds on every step of the learned trajectory.
        let engine = EngineConfig::thesis(THESIS_VOLUME_STEP).check().unwrap();
        for s in run.best_ledger.steps() {
            let du = engine.internal_energy(s.after) - engine.internal_energy(s.before);
            assert!((du - (s.heat - s.work)).abs() < 1e-15);
        }
    }

    #[test]
    fn evolution_on_the_mdp_engine_scores_net_work() {
        let mut config = HeatEvolutionConfig::thesis(EngineKind::Mdp, 2);
        config.evolution.generations = 20;
        config.volume_step = 2e-4;
        let run = run_evolution(&config, &mut |_| {}).unwrap();
        let best = run.history.last().unwrap().best_ever;
        assert!((run.net_work - best).abs() < 1e-12);
        let engine = EngineConfig::thesis(2e-4).check().unwrap();
        assert!(best <= mdp_work_ceiling(&engine, THESIS_HEAT_BUDGET) + 1e-12);
        assert!(run.heat_in <= THESIS_HEAT_BUDGET + 1e-12);
    }

    /// gomdp's target for the evolutionary search of thesis §4.2: within 0.001 of the grid optimum
    /// within 300 generations for at least 8 of 10 seeds at dV = 2e-5 m^3. Slow (10 full runs).
    #[test]
    #[ignore = "slow: run with `cargo test --release -p gomdp-experiments -- --ignored`"]
    fn evolution_rediscovers_the_grid_optimum_for_most_seeds() {
        let mut reached = 0;
        let mut report = String::new();
        for seed in 0..10 {
            let run = run_evolution(&quick_config(seed, 300), &mut |_| {}).unwrap();
            let _ = writeln!(
                report,
                "seed {seed}: η = {:.6}, generation {:?}",
                run.efficiency, run.generation_within_tolerance
            );
            reached += usize::from(run.generation_within_tolerance.is_some());
        }
        eprintln!("{report}");
        assert!(
            reached >= 8,
            "only {reached} of 10 seeds reached the grid optimum:\n{report}"
        );
    }

    /// The quick-scale report section writes every figure it lists. Slow.
    #[test]
    #[ignore = "slow: run with `cargo test --release -p gomdp-experiments -- --ignored`"]
    fn quick_reproduce_writes_its_figures() {
        let out = std::env::temp_dir().join(format!("gomdp-heat-reproduce-{}", std::process::id()));
        let ctx = ReproduceContext {
            out_dir: out.clone(),
            scale: Scale::Quick,
            seed: 0,
            progress: &|_, _, _| {},
        };
        let t = std::time::Instant::now();
        let section = reproduce(&ctx).unwrap();
        eprintln!(
            "quick reproduce took {:.1} s\n{}",
            t.elapsed().as_secs_f64(),
            section.body
        );
        for fig in &section.figures {
            assert!(
                out.join(&fig.path).is_file(),
                "{} missing",
                fig.path.display()
            );
        }
        assert!(out.join("heat/evolution_pomdp_curve.csv").is_file());
        let _ = std::fs::remove_dir_all(&out);
    }

    #[test]
    fn reference_table_matches_closed_forms() {
        let table = reference_table().unwrap();
        for row in &table.rows {
            if row[5] != "-" {
                let d: f64 = row[5].parse().unwrap();
                assert!(d < 5e-7, "{row:?}");
            }
        }
    }
}
