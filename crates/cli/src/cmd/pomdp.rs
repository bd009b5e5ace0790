//! `gomdp pomdp`: solve POMDP model files (thesis §2.4) and write alpha-vectors as JSON.

use std::io::Write;
use std::path::PathBuf;
use std::time::{Duration, Instant};

use anyhow::{Context, bail};
use clap::{Args, Subcommand, ValueEnum};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use serde::Serialize;

use gomdp_mdp::pomdp::{
    AlphaSet, Belief, BoundKind, ExactConfig, FiniteHorizonPomdp, FiniteHorizonSolution, Labels, PbviConfig, Pomdp,
    ValueIterationConfig, qmdp_discounted, qmdp_finite_horizon, reachable_beliefs, solve_discounted_exact,
    solve_discounted_pbvi, solve_finite_horizon, solve_finite_horizon_pbvi,
};

/// Subcommands of `gomdp pomdp`.
#[derive(Debug, Subcommand)]
pub enum PomdpCommand {
    /// Solve a POMDP file and write alpha-vectors, the value at the initial belief and the bound.
    Solve(SolveArgs),
}

/// Arguments of `gomdp pomdp solve`.
#[derive(Debug, Args)]
pub struct SolveArgs {
    /// POMDP model file (kind discounted_pomdp or finite_horizon_pomdp; see docs/pomdp.md).
    #[arg(value_name = "MODEL")]
    model: PathBuf,
    /// Solve the first H epochs of a discounted model (rewards discounted, no terminal reward).
    ///
    /// For a finite-horizon file the horizon is the file's; H may only repeat it.
    #[arg(long, value_name = "H", conflicts_with = "epsilon")]
    horizon: Option<usize>,
    /// Stopping tolerance of discounted value iteration.
    ///
    /// Exact value iteration stops once sup over beliefs |V_n - V_{n-1}| <= EPS (thesis eq.
    /// 2.53), which guarantees sup |V_n - V*| <= EPS gamma / (1 - gamma) (eq. 2.54). PBVI applies
    /// the rule on its belief set; QMDP to the underlying MDP's values.
    #[arg(long, value_name = "EPS", default_value_t = 1e-4)]
    epsilon: f64,
    /// Solver to run.
    ///
    /// `exact` is alpha-vector dynamic programming with exact LP pruning (eq. 2.47; value
    /// iteration eq. 2.52 for discounted models); `pbvi` is point-based value iteration over
    /// beliefs reached from the initial belief (a lower bound, certified as described under
    /// --bound-max-vectors); `qmdp` acts on the MDP's Q-function (eq.
    /// 2.57, an upper bound on the value).
    #[arg(long, value_enum, value_name = "METHOD", default_value_t = Method::Exact)]
    method: Method,
    /// Most backups of discounted value iteration (per belief set for pbvi).
    #[arg(long, value_name = "N", default_value_t = 10_000)]
    max_iterations: usize,
    /// Give up an exact backup whose cross-sum would exceed N alpha-vectors.
    #[arg(long, value_name = "N", default_value_t = 1_000_000)]
    max_vectors: usize,
    /// Certify discounted pbvi with one exact backup of at most N alpha-vectors (0: skip).
    ///
    /// If the backup HV fits, the reported bound is sup |V - V*| <= sup |HV - V| / (1 - gamma) over
    /// all beliefs (bound_kind sup_norm) when that is smaller than the gap to QMDP at the initial
    /// belief (bound_kind initial_belief_gap).
    #[arg(long, value_name = "N", default_value_t = 10_000)]
    bound_max_vectors: usize,
    /// Largest belief set of pbvi.
    #[arg(long, value_name = "N", default_value_t = 1000)]
    max_beliefs: usize,
    /// Belief-set expansions of discounted pbvi (each at most doubles the set).
    #[arg(long, value_name = "N", default_value_t = 10)]
    expansions: usize,
    /// Write the solution JSON to this file instead of standard output.
    #[arg(long, value_name = "PATH")]
    out: Option<PathBuf>,
}

/// Solvers of `gomdp pomdp solve`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum Method {
    /// Exact alpha-vector DP with pruning.
    Exact,
    /// Point-based value iteration.
    Pbvi,
    /// QMDP.
    Qmdp,
}

impl Method {
    fn name(self) -> &'static str {
        match self {
            Method::Exact => "exact",
            Method::Pbvi => "pbvi",
            Method::Qmdp => "qmdp",
        }
    }
}

/// One alpha-vector in the solution file.
#[derive(Debug, Serialize)]
struct AlphaRecord {
    action: usize,
    action_name: String,
    values: Vec<f64>,
}

/// The solution file written by `gomdp pomdp solve`.
#[derive(Debug, Serialize)]
struct PomdpSolutionFile {
    format_version: u32,
    kind: &'static str,
    model: String,
    model_kind: &'static str,
    method: &'static str,
    #[serde(skip_serializing_if = "Option::is_none")]
    discount: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    horizon: Option<usize>,
    states: Vec<String>,
    actions: Vec<String>,
    initial_belief: Vec<f64>,
    /// V(ρ_0) (V_0(ρ_0) for finite horizons).
    initial_value: f64,
    initial_action: String,
    iterations: usize,
    residual: Option<f64>,
    bound: Option<f64>,
    bound_kind: &'static str,
    converged: bool,
    /// V (discounted) or V_0 (finite horizon).
    alpha_vectors: Vec<AlphaRecord>,
    /// V_t for t = 0..T-1 (finite horizon only).
    #[serde(skip_serializing_if = "Option::is_none")]
    alpha_vectors_by_time: Option<Vec<Vec<AlphaRecord>>>,
}

/// Runs a `gomdp pomdp` subcommand.
pub fn run(cmd: PomdpCommand) -> anyhow::Result<()> {
    match cmd {
        PomdpCommand::Solve(args) => run_solve(args),
    }
}

fn run_solve(args: SolveArgs) -> anyhow::Result<()> {
    let model = Pomdp::load(&args.model).with_context(|| format!("cannot load {}", args.model.display()))?;
    let labels = model.labels().clone();
    let b0 = model.initial_belief().to_vec();
    let progress = SolveProgress::new();
    let mut tick = |done: usize, total: usize| progress.update(done, total);
    let file = match (&model, args.horizon) {
        (Pomdp::Discounted(m), None) => {
            let config = ValueIterationConfig {
                epsilon: args.epsilon,
                max_iterations: args.max_iterations,
                max_vectors: args.max_vectors,
            };
            let solution = match args.method {
                Method::Exact => solve_discounted_exact(m, &config, &mut tick)?,
                Method::Pbvi => solve_discounted_pbvi(
                    m,
                    &PbviConfig {
                        epsilon: args.epsilon,
                        max_iterations: args.max_iterations,
                        n_expansions: args.expansions,
                        max_beliefs: args.max_beliefs,
                        exact_bound_max_vectors: args.bound_max_vectors,
                    },
                    &mut tick,
                )?,
                Method::Qmdp => qmdp_discounted(m, &config)?,
            };
            let best = solution.value_function.best(&b0);
            PomdpSolutionFile {
                discount: Some(m.discount()),
                horizon: None,
                initial_value: best.value(&b0),
                initial_action: labels.actions[best.action].clone(),
                iterations: solution.iterations,
                residual: Some(solution.residual),
                bound: Some(solution.bound),
                bound_kind: match solution.bound_kind {
                    BoundKind::SupNorm => "sup_norm",
                    BoundKind::InitialBeliefGap => "initial_belief_gap",
                    BoundKind::QmdpMdpValues => "qmdp_mdp_values",
                    _ => "other",
                },
                converged: solution.converged,
                alpha_vectors: records(&solution.value_function, &labels),
                alpha_vectors_by_time: None,
                ..header(&args, &model, &labels, &b0)
            }
        }
        (Pomdp::Discounted(m), Some(h)) => {
            let finite = m.truncated(h)?;
            let mut file = finite_file(&args, &finite, &mut tick)?;
            file.discount = Some(m.discount());
            file.model_kind = model.kind();
            file.model = args.model.display().to_string();
            file
        }
        (Pomdp::FiniteHorizon(m), h) => {
            if let Some(h) = h
                && h != m.horizon()
            {
                bail!("the model has horizon {}, not {h}; finite-horizon files are solved over their own horizon", m.horizon());
            }
            finite_file(&args, m, &mut tick)?
        }
        _ => bail!("unsupported POMDP kind {}", model.kind()),
    };
    progress.finish();
    let text = serde_json::to_string_pretty(&file)? + "\n";
    match &args.out {
        Some(path) => {
            gomdp_core::write_atomic(path, text.as_bytes()).with_context(|| format!("cannot write {}", path.display()))?;
            println!(
                "{}: V(initial belief) = {:.6} ({}, {} alpha-vectors, {} iterations{})",
                args.model.display(),
                file.initial_value,
                file.method,
                file.alpha_vectors.len(),
                file.iterations,
                file.bound.map_or(String::new(), |b| format!(", bound {b:.3e} ({})", file.bound_kind)),
            );
        }
        None => std::io::stdout().lock().write_all(text.as_bytes())?,
    }
    Ok(())
}

fn header(args: &SolveArgs, model: &Pomdp, labels: &Labels, b0: &[f64]) -> PomdpSolutionFile {
    PomdpSolutionFile {
        format_version: 1,
        kind: "pomdp_solution",
        model: args.model.display().to_string(),
        model_kind: model.kind(),
        method: args.method.name(),
        discount: None,
        horizon: None,
        states: labels.states.clone(),
        actions: labels.actions.clone(),
        initial_belief: b0.to_vec(),
        initial_value: 0.0,
        initial_action: String::new(),
        iterations: 0,
        residual: None,
        bound: None,
        bound_kind: "none",
        converged: true,
        alpha_vectors: Vec::new(),
        alpha_vectors_by_time: None,
    }
}

fn finite_file(
    args: &SolveArgs,
    model: &FiniteHorizonPomdp,
    tick: &mut dyn FnMut(usize, usize),
) -> anyhow::Result<PomdpSolutionFile> {
    let labels = model.labels();
    let b0 = model.initial_belief().to_vec();
    let (solution, bound, bound_kind): (FiniteHorizonSolution, Option<f64>, &'static str) = match args.method {
        Method::Exact => {
            (solve_finite_horizon(model, &ExactConfig { max_vectors: args.max_vectors }, tick)?, Some(0.0), "exact")
        }
        Method::Pbvi => {
            let root = Belief::new(b0.clone())?;
            let beliefs = reachable_beliefs(model, &[root], model.horizon() - 1, args.max_beliefs)?;
            let solution = solve_finite_horizon_pbvi(model, &beliefs)?;
            if beliefs.len() < args.max_beliefs {
                // Every belief reachable from ρ_0 is in the set: point-based DP is exact at ρ_0.
                (solution, Some(0.0), "exact_at_initial_belief")
            } else {
                let upper = qmdp_finite_horizon(model)?;
                let gap = (upper.value(0, &b0) - solution.value(0, &b0)).max(0.0);
                (solution, Some(gap), "initial_belief_gap")
            }
        }
        Method::Qmdp => (qmdp_finite_horizon(model)?, None, "none"),
    };
    let v0 = &solution.value_functions[0];
    let best = v0.best(&b0);
    let pseudo = Pomdp::FiniteHorizon(model.clone());
    Ok(PomdpSolutionFile {
        horizon: Some(model.horizon()),
        initial_value: best.value(&b0),
        initial_action: labels.actions[best.action].clone(),
        iterations: model.horizon(),
        bound,
        bound_kind,
        alpha_vectors: records(v0, labels),
        alpha_vectors_by_time: Some(solution.value_functions.iter().map(|v| records(v, labels)).collect()),
        ..header(args, &pseudo, labels, &b0)
    })
}

fn records(set: &AlphaSet, labels: &Labels) -> Vec<AlphaRecord> {
    set.vectors()
        .iter()
        .map(|v| AlphaRecord { action: v.action, action_name: labels.actions[v.action].clone(), values: v.values.clone() })
        .collect()
}

/// A progress bar that appears only once a solve has run for a second.
struct SolveProgress {
    bar: ProgressBar,
    start: Instant,
}

impl SolveProgress {
    fn new() -> Self {
        let bar = ProgressBar::hidden();
        if let Ok(style) = ProgressStyle::with_template("{spinner} {elapsed} backup {pos} (at most {len})") {
            bar.set_style(style);
        }
        SolveProgress { bar, start: Instant::now() }
    }

    fn update(&self, done: usize, total: usize) {
        if self.bar.is_hidden() && self.start.elapsed() > Duration::from_secs(1) {
            self.bar.set_draw_target(ProgressDrawTarget::stderr());
        }
        self.bar.set_length(total as u64);
        self.bar.set_position(done as u64);
    }

    fn finish(&self) {
        self.bar.finish_and_clear();
    }
}

