//! `gomdp solve` (exact solvers of thesis §2.2) and `gomdp check` (validation and the
//! generalized-GOMDP report of thesis §3.2) for tabular MDP model files.

use std::path::PathBuf;
use std::time::{Duration, Instant};

use anyhow::Context;
use clap::{Args, ValueEnum};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use serde::Serialize;

use gomdp_mdp::{
    EvaluationMethod, FileSyntax, PolicyIterationConfig, Solution, TabularModel, ValueIterationConfig, backward_induction, check_model_path,
    gomdp_report, policy_iteration, read_header, read_model, value_iteration,
};
use gomdp_mdp::sweep::{CompactModel, GatherPrecision, PackedMdp, StoppingRule, SweepConfig, SweepDelta};

/// Arguments of `gomdp solve`.
#[derive(Debug, Args)]
pub struct SolveArgs {
    /// Model file (JSON, or TOML for a .toml name; see docs/model-format.md).
    #[arg(value_name = "MODEL")]
    model: PathBuf,
    /// Solver to run.
    ///
    /// `backward` is backward induction (thesis eq. 2.15) and the default for finite-horizon
    /// models; `vi` is value iteration (eqs. 2.19-2.21) and the default for discounted models;
    /// `gs` is Gauss-Seidel value iteration and `mpi` modified policy iteration (pymdptoolbox's
    /// ValueIterationGS and PolicyIterationModified), both stopped by the `vi` rule on an exact
    /// Bellman sweep so that their residual and bound mean the same; `pi` is policy iteration
    /// with exact policy evaluation (iterative above 3000 states).
    #[arg(long, value_enum, value_name = "METHOD")]
    method: Option<Method>,
    /// Stopping tolerance of value iteration.
    ///
    /// Value iteration stops once max_s |V_N(s) - V_{N-1}(s)| <= EPS (eq. 2.20), which
    /// guarantees max_s |V_N(s) - V*(s)| <= EPS gamma / (1 - gamma) (eq. 2.21). Policy iteration
    /// uses it as the tolerance of iterative policy evaluation on large models.
    #[arg(long, value_name = "EPS", default_value_t = 1e-8)]
    epsilon: f64,
    /// Most sweeps (vi) or improvement steps (pi) to run.
    ///
    /// A run stopped by this limit still reports a valid bound, with "converged": false.
    #[arg(long, value_name = "N", default_value_t = 1_000_000)]
    max_iterations: usize,
    /// Policy-evaluation sweeps between two improvement steps of `mpi` (pymdptoolbox's default).
    #[arg(long, value_name = "M", default_value_t = 10)]
    evaluation_sweeps: usize,
    /// `vi` only: run the sweeps on a copy of the model with f32 probabilities (and f32 successor
    /// values) until the stopping rule is near, then exact sweeps until one meets it.
    ///
    /// The reported values, residual, bound and policy are those of the last, exact sweep of the
    /// model as given; the iterate before it carries the f32 rounding. Faster only on models
    /// whose sweep is limited by memory traffic (millions of transitions).
    #[arg(long)]
    compact: bool,
    /// `vi` only: stop reading the state-action pairs that MacQueen's bounds prove suboptimal
    /// (action elimination, Puterman 1994 §6.7.2).
    ///
    /// A pair goes once its Q value falls more than gamma^2 / (1 - gamma) times the span of the
    /// last change below its state's best; no optimal action is ever dropped, so the values,
    /// residual, bound and policy keep their meaning. On the 1e5-state, 96-action benchmark
    /// model it saved 7% of the run (docs/benchmarks.md).
    #[arg(long, conflicts_with = "compact")]
    eliminate_actions: bool,
    /// Write the solution JSON to this file instead of standard output.
    #[arg(long, value_name = "PATH")]
    out: Option<PathBuf>,
}

/// Arguments of `gomdp check`.
#[derive(Debug, Args)]
pub struct CheckArgs {
    /// Model file to validate (JSON, or TOML for a .toml name).
    ///
    /// Prints every validation finding, each naming the offending row, then the
    /// generalized-GOMDP report (thesis §3.2) condition by condition. Exits with status 2 if the
    /// model is invalid.
    #[arg(value_name = "MODEL")]
    model: PathBuf,
}

/// Solvers of `gomdp solve`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum Method {
    /// Value iteration (discounted models).
    Vi,
    /// Gauss-Seidel value iteration (discounted models).
    Gs,
    /// Modified policy iteration (discounted models).
    Mpi,
    /// Policy iteration (discounted models).
    Pi,
    /// Backward induction (finite-horizon models).
    Backward,
}

/// The solution file written by `gomdp solve`.
#[derive(Debug, Serialize)]
struct SolutionFile {
    format_version: u32,
    kind: &'static str,
    model: String,
    method: &'static str,
    #[serde(skip_serializing_if = "Option::is_none")]
    discount: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    horizon: Option<usize>,
    #[serde(skip_serializing_if = "Option::is_none")]
    epsilon: Option<f64>,
    /// V(s) (discounted) or [V_0(s), ..., V_T(s)] (finite horizon).
    values: serde_json::Value,
    /// pi(s) (discounted) or [pi_0(s), ..., pi_{T-1}(s)] (finite horizon).
    policy: serde_json::Value,
    iterations: usize,
    residual: f64,
    bound: f64,
    converged: bool,
    seconds: f64,
    /// The model's action names, when it has them (the policy holds indices into this list).
    #[serde(skip_serializing_if = "Option::is_none")]
    action_names: Option<Vec<String>>,
}

/// Runs `gomdp solve`.
pub fn run_solve(args: SolveArgs) -> anyhow::Result<()> {
    let document = read_model(&args.model).with_context(|| format!("cannot solve {}", args.model.display()))?;
    let progress = SolveProgress::new();
    let start = Instant::now();
    let model_name = args.model.display().to_string();
    let file = match &document.model {
        TabularModel::Discounted(mdp) => {
            let method = args.method.unwrap_or(Method::Vi);
            if args.compact && method != Method::Vi {
                anyhow::bail!("--compact applies to vi only, not {method:?}");
            }
            if args.eliminate_actions && method != Method::Vi {
                anyhow::bail!("--eliminate-actions applies to vi only, not {method:?}");
            }
            let sweep_config = SweepConfig { stopping: StoppingRule::SupNorm { epsilon: args.epsilon }, max_iterations: args.max_iterations };
            let (solution, method_name, epsilon): (Solution, &'static str, Option<f64>) = match method {
                Method::Vi if args.compact => {
                    let packed = PackedMdp::from_discounted(mdp).context("--compact needs a model that fits u32 indices")?;
                    let compact = CompactModel::new(&packed);
                    (packed.value_iteration_compact(&compact, GatherPrecision::F32, &sweep_config)?.into_solution(), "vi", Some(args.epsilon))
                }
                Method::Vi if args.eliminate_actions => {
                    let packed = PackedMdp::from_discounted(mdp).context("--eliminate-actions needs a model that fits u32 indices")?;
                    let progress = |n: usize, d: &SweepDelta| progress.update(n, &format!("residual {:.3e}", d.sup_norm()));
                    (packed.value_iteration_eliminating_with_progress(&sweep_config, &progress)?.into_solution(), "vi", Some(args.epsilon))
                }
                Method::Vi => {
                    let config = ValueIterationConfig { epsilon: args.epsilon, max_iterations: args.max_iterations };
                    (value_iteration(mdp, &config, &|n, r| progress.update(n, &format!("residual {r:.3e}")))?, "vi", Some(args.epsilon))
                }
                Method::Gs => {
                    let packed = PackedMdp::from_discounted(mdp).context("gs needs a model that fits u32 indices")?;
                    (packed.gauss_seidel(&sweep_config)?.into_solution(), "gs", Some(args.epsilon))
                }
                Method::Mpi => {
                    let packed = PackedMdp::from_discounted(mdp).context("mpi needs a model that fits u32 indices")?;
                    (packed.modified_policy_iteration(&sweep_config, args.evaluation_sweeps)?.into_solution(), "mpi", Some(args.epsilon))
                }
                Method::Pi => {
                    let config = PolicyIterationConfig { evaluation: EvaluationMethod::for_size(mdp.n_states(), args.epsilon), max_iterations: args.max_iterations };
                    (policy_iteration(mdp, &config, &|n, changed| progress.update(n, &format!("{changed} states changed action")))?, "pi", None)
                }
                Method::Backward => anyhow::bail!("backward induction needs a finite-horizon model; {model_name} is discounted (use vi or pi)"),
            };
            SolutionFile {
                format_version: 1,
                kind: "discounted_mdp_solution",
                model: model_name,
                method: method_name,
                discount: Some(mdp.discount()),
                horizon: None,
                epsilon,
                values: serde_json::to_value(solution.values.values())?,
                policy: serde_json::to_value(solution.policy.actions())?,
                iterations: solution.iterations,
                residual: solution.residual,
                bound: solution.bound,
                converged: solution.converged,
                seconds: 0.0,
                action_names: document.action_names.clone(),
            }
        }
        TabularModel::FiniteHorizon(mdp) => {
            match args.method.unwrap_or(Method::Backward) {
                Method::Backward => {}
                other => anyhow::bail!(
                    "{} needs a discounted model; {model_name} has a finite horizon (use backward)",
                    match other {
                        Method::Vi => "value iteration",
                        Method::Gs => "Gauss-Seidel value iteration",
                        Method::Mpi => "modified policy iteration",
                        _ => "policy iteration",
                    }
                ),
            }
            let solution = backward_induction(mdp, &|n, _| progress.update(n, &format!("of {} backups", mdp.horizon())));
            let values: Vec<&[f64]> = solution.values.iter().map(|v| v.values()).collect();
            let policy: Vec<&[usize]> = solution.policy.iter().map(|p| p.actions()).collect();
            SolutionFile {
                format_version: 1,
                kind: "finite_horizon_mdp_solution",
                model: model_name,
                method: "backward",
                discount: None,
                horizon: Some(mdp.horizon()),
                epsilon: None,
                values: serde_json::to_value(values)?,
                policy: serde_json::to_value(policy)?,
                iterations: solution.iterations,
                residual: solution.residual,
                bound: solution.bound,
                converged: true,
                seconds: 0.0,
                action_names: document.action_names.clone(),
            }
        }
        _ => anyhow::bail!("{} is not a model kind gomdp solve handles", args.model.display()),
    };
    progress.finish();
    let file = SolutionFile { seconds: start.elapsed().as_secs_f64(), ..file };
    let text = one_field_per_line(&serde_json::to_value(&file)?)?;
    match &args.out {
        Some(path) => gomdp_core::write_atomic(path, text.as_bytes()).with_context(|| format!("cannot write {}", path.display()))?,
        None => {
            use std::io::Write;
            std::io::stdout().lock().write_all(text.as_bytes())?;
        }
    }
    Ok(())
}

/// Runs `gomdp check`.
pub fn run_check(args: CheckArgs) -> anyhow::Result<()> {
    use std::io::Write;
    let path = &args.model;
    let mut out = std::io::stdout().lock();
    let text = gomdp_mdp::read_model_text(path)?;
    let header = read_header(&text, FileSyntax::from_path(path)).ok();
    if let Some(header) = header.filter(|h| h.kind.as_deref().is_some_and(|k| k.ends_with("pomdp"))) {
        return match gomdp_mdp::pomdp::Pomdp::load(path) {
            Ok(_) => {
                writeln!(out, "{}: valid {}", path.display(), header.kind.unwrap_or_default())?;
                writeln!(out, "generalized-GOMDP report: computed for MDP kinds only")?;
                Ok(())
            }
            Err(err) => Err(anyhow::anyhow!("{}: invalid model: {err}", path.display())),
        };
    }
    let check = check_model_path(path)?;
    if !check.findings.is_empty() {
        writeln!(out, "{}: {} finding(s)", path.display(), check.findings.len())?;
        for finding in &check.findings {
            writeln!(out, "  {finding}")?;
        }
        anyhow::bail!("{} is invalid ({} finding(s))", path.display(), check.findings.len());
    }
    let Some(document) = check.document else {
        anyhow::bail!("{} is invalid", path.display());
    };
    let model = &document.model;
    let shape = match model {
        TabularModel::Discounted(m) => format!("discount {}", m.discount()),
        TabularModel::FiniteHorizon(m) => format!("horizon {}", m.horizon()),
        _ => String::new(),
    };
    writeln!(out, "{}: valid {} ({} states, {} actions, {shape})", path.display(), model.kind(), model.n_states(), model.n_actions())?;
    write!(out, "{}", gomdp_report(model))?;
    // A separated-path model (thesis §3.4) gets a note on its reward form: the thesis's +1 form is
    // not a generalized GOMDP, the cost form is.
    if let TabularModel::Discounted(m) = model
        && let Some(note) = gomdp_analysis::gomdp_form_note(m)
    {
        writeln!(out, "note: {note}")?;
    }
    Ok(())
}

/// A progress bar that appears only once a solve has run for a second.
struct SolveProgress {
    bar: ProgressBar,
    start: Instant,
}

impl SolveProgress {
    fn new() -> Self {
        let bar = ProgressBar::hidden();
        if let Ok(style) = ProgressStyle::with_template("{spinner} {elapsed} iteration {pos} {msg}") {
            bar.set_style(style);
        }
        SolveProgress { bar, start: Instant::now() }
    }

    fn update(&self, iteration: usize, message: &str) {
        if self.bar.is_hidden() && self.start.elapsed() > Duration::from_secs(1) {
            self.bar.set_draw_target(ProgressDrawTarget::stderr());
        }
        self.bar.set_position(iteration as u64);
        if !self.bar.is_hidden() {
            self.bar.set_message(message.to_string());
        }
    }

    fn finish(&self) {
        self.bar.finish_and_clear();
    }
}

/// Order of the fields in the solution file: the scalars first, the long vectors last.
const FIELD_ORDER: [&str; 15] = [
    "format_version", "kind", "model", "method", "discount", "horizon", "epsilon", "iterations", "residual", "bound", "converged", "seconds",
    "action_names", "values", "policy",
];

/// JSON with one top-level field per line, in [`FIELD_ORDER`], each value compact (readable for
/// long vectors).
fn one_field_per_line(value: &serde_json::Value) -> anyhow::Result<String> {
    let Some(object) = value.as_object() else { return Ok(serde_json::to_string(value)? + "\n") };
    let mut keys: Vec<&String> = object.keys().collect();
    keys.sort_by_key(|k| FIELD_ORDER.iter().position(|f| f == k).unwrap_or(FIELD_ORDER.len()));
    let fields: Vec<String> =
        keys.iter().map(|key| Ok(format!("  {}: {}", serde_json::to_string(key)?, serde_json::to_string(&object[key.as_str()])?))).collect::<anyhow::Result<_>>()?;
    Ok(format!("{{\n{}\n}}\n", fields.join(",\n")))
}


#[cfg(test)]
mod tests {
    use std::path::Path;

    use super::*;

    fn solve_to_json(method: Method, compact: bool, eliminate_actions: bool, dir: &Path) -> serde_json::Value {
        let out = dir.join(format!("{method:?}-{compact}-{eliminate_actions}.json"));
        let model = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/separated_path.json");
        let args =
            SolveArgs { model, method: Some(method), epsilon: 1e-10, max_iterations: 1_000_000, evaluation_sweeps: 10, compact, eliminate_actions, out: Some(out.clone()) };
        run_solve(args).unwrap();
        serde_json::from_str(&std::fs::read_to_string(out).unwrap()).unwrap()
    }

    /// Every discounted solver finds policy iteration's optimal policy on the separated-path
    /// MDP of thesis §3.4, and its values lie within its own bound of policy iteration's.
    #[test]
    fn every_discounted_method_finds_the_policy_iteration_optimum() {
        let dir = std::env::temp_dir().join(format!("gomdp-solve-test-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let pi = solve_to_json(Method::Pi, false, false, &dir);
        let exact: Vec<f64> = serde_json::from_value(pi["values"].clone()).unwrap();
        for (method, compact, eliminate) in
            [(Method::Vi, false, false), (Method::Vi, true, false), (Method::Vi, false, true), (Method::Gs, false, false), (Method::Mpi, false, false)]
        {
            let sol = solve_to_json(method, compact, eliminate, &dir);
            assert_eq!(sol["policy"], pi["policy"], "{method:?} compact {compact} eliminate {eliminate}");
            assert_eq!(sol["converged"], true);
            let values: Vec<f64> = serde_json::from_value(sol["values"].clone()).unwrap();
            let bound = sol["bound"].as_f64().unwrap();
            let err = values.iter().zip(&exact).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
            assert!(err <= bound + 1e-9, "{method:?}: error {err} above bound {bound}");
        }
        let args = SolveArgs {
            model: Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/separated_path.json"),
            method: Some(Method::Gs),
            epsilon: 1e-6,
            max_iterations: 10,
            evaluation_sweeps: 10,
            compact: true,
            eliminate_actions: false,
            out: Some(dir.join("bad.json")),
        };
        assert_eq!(run_solve(args).unwrap_err().to_string(), "--compact applies to vi only, not Gs");
        let args = SolveArgs {
            model: Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/separated_path.json"),
            method: Some(Method::Mpi),
            epsilon: 1e-6,
            max_iterations: 10,
            evaluation_sweeps: 10,
            compact: false,
            eliminate_actions: true,
            out: Some(dir.join("bad.json")),
        };
        assert_eq!(run_solve(args).unwrap_err().to_string(), "--eliminate-actions applies to vi only, not Mpi");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
