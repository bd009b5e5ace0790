//! `gomdp analyze`: the difficulty analysis of thesis chapter 3 and appendix 8.1-8.2 (topology,
//! path classes, Algorithm 8.5, sample-complexity bounds and their empirical check).

use std::path::{Path, PathBuf};
use std::time::Duration;

use anyhow::{Context, bail};
use clap::{Args, Subcommand, ValueEnum};
use indicatif::ProgressBar;

use gomdp_analysis::{
    Boundary, CheckVariant, Constants, CubicalComplex, OccupancyGrid, PathClass, PathLabeling, PolicyRule, RewardForm, SeparatedPathModel,
    ShortestPathDag, UNREACHABLE, algorithm_8_5, algorithm_8_5_reference, azar_lower_bound, empirical_sample_size, estimate_tc, failure_probability, first_violation,
    geodesic_classes, length_bounded_classes, policy_bound, policy_bound_known_distribution, pomdp_bound, q_function_bound,
    q_function_bound_known_distribution, value_function_bound, value_function_bound_known_distribution, visit_threshold, xi_sa, zeta,
};

/// Subcommands of `gomdp analyze`.
#[derive(Debug, Subcommand)]
pub enum AnalyzeCommand {
    /// Betti numbers, TC estimate and path classes of a grid or chart.
    ///
    /// Prints `b0 = .., b1 = .., b2 = ..` (union-find + Euler characteristic), the number of holes
    /// (dual lattice, planar grids), `TC = ..` (non-reduced, from the homotopy type, docs/theory-notes.md §7)
    /// and, with --start and --goal, the homotopy classes of paths up to a length bound with one
    /// representative each; writes a PNG of the grid, its holes and the representatives.
    Topology(TopologyArgs),
    /// Homotopy classes of paths between two cells and their separated-path abstraction.
    ///
    /// Lists the geodesic classes (Algorithm 8.3 / DAG dynamic programme) and the classes whose
    /// shortest path is at most --max-len, with one representative each; optionally enumerates
    /// shortest paths (Algorithm 8.2, under --limit) and writes the separated-path MDP of
    /// figure 3.2 (one action per class) in the model file format.
    Paths(PathsArgs),
    /// Thesis Algorithm 8.5 (partition search) as printed and as corrected, on a small grid.
    ///
    /// This is not TC (it partitions V, not V x V): it reports k_min and one partition.
    /// Grids are limited to 34 free cells as printed and 40 corrected (16 with --reference).
    Partition(PartitionArgs),
    /// Sample-complexity lower bounds of thesis §3.4, one subcommand per equation.
    ///
    /// Without a subcommand, `--model sp.json --eps E --delta D` prints every bound of a
    /// separated-path model read from the model file format.
    Bounds(BoundsArgs),
    /// Exact failure probability of the ML estimate of one pair and the empirical sample size.
    ///
    /// Prints F(T) = Pr(|Q* - Q_T| > eps) on a grid of T, the smallest T after which it stays
    /// below delta, and the bound xi_sa (eq. 3.10) beside it (docs/theory-notes.md §4).
    Empirical(EmpiricalArgs),
}

/// Where a grid comes from.
#[derive(Debug, Args)]
pub struct GridSource {
    /// Occupancy-grid file: text (one row per line, `.` free, `#` blocked, `;` comments) or a PGM image (bright = free).
    #[arg(long, value_name = "FILE", conflicts_with = "chart_seed")]
    grid: Option<PathBuf>,
    /// Use a nautical chart of chapter 5 with this seed (always periodic).
    #[arg(long, value_name = "SEED")]
    chart_seed: Option<u64>,
    /// Number of islands of the chart.
    #[arg(long, value_name = "N", default_value_t = 10)]
    islands: usize,
    /// Cells per side of the chart raster (the navigation value-function grid is 152).
    #[arg(long, value_name = "N", default_value_t = 152)]
    resolution: usize,
    /// Glue opposite edges of a grid file (torus); charts are always periodic.
    #[arg(long)]
    periodic: bool,
}

/// Arguments of `gomdp analyze topology`.
#[derive(Debug, Args)]
pub struct TopologyArgs {
    #[command(flatten)]
    source: GridSource,
    /// Start cell `x,y` (column, row; row 0 is the top line of a grid file).
    #[arg(long, value_name = "X,Y", requires = "goal")]
    start: Option<String>,
    /// Goal cell `x,y`.
    #[arg(long, value_name = "X,Y", requires = "start")]
    goal: Option<String>,
    /// Length bound of the path classes; default d + max(4, d / 10) with d the distance.
    #[arg(long, value_name = "L")]
    max_len: Option<u32>,
    /// Most (cell, word) search states before giving up with an error.
    #[arg(long, value_name = "N", default_value_t = 2_000_000)]
    state_limit: usize,
    /// PNG to write.
    #[arg(long, value_name = "PATH", default_value = "out/topology.png")]
    png: PathBuf,
}

/// Arguments of `gomdp analyze paths`.
#[derive(Debug, Args)]
pub struct PathsArgs {
    #[command(flatten)]
    source: GridSource,
    /// Start cell `x,y`.
    #[arg(long, value_name = "X,Y")]
    start: String,
    /// Goal cell `x,y`.
    #[arg(long, value_name = "X,Y")]
    goal: String,
    /// Length bound of the path classes; default d + max(4, d / 10).
    #[arg(long, value_name = "L")]
    max_len: Option<u32>,
    /// Most (cell, word) search states before giving up with an error.
    #[arg(long, value_name = "N", default_value_t = 2_000_000)]
    state_limit: usize,
    /// Also print up to N shortest paths (Algorithm 8.2); errors if there are more than --limit.
    #[arg(long, value_name = "N")]
    list_paths: Option<usize>,
    /// Most shortest paths to materialise.
    #[arg(long, value_name = "N", default_value_t = 100_000)]
    limit: usize,
    /// Write the separated-path MDP (one action per class) to this model file.
    #[arg(long, value_name = "PATH")]
    model_out: Option<PathBuf>,
    /// Reward form of the written model.
    ///
    /// `state-reward` pays +1 per transition out of a class state (eq. 3.6; not a generalized
    /// GOMDP); `cost` pays -1 per arrival in a class state (a generalized GOMDP).
    #[arg(long, value_enum, value_name = "FORM", default_value_t = Form::Cost)]
    form: Form,
    /// Discount of the written model.
    #[arg(long, value_name = "GAMMA", default_value_t = 0.95)]
    gamma: f64,
    /// Per-step success probabilities of the classes, comma-separated (default 1/length).
    #[arg(long, value_name = "Q1,Q2,..")]
    success: Option<String>,
}

/// Arguments of `gomdp analyze partition`.
#[derive(Debug, Args)]
pub struct PartitionArgs {
    #[command(flatten)]
    source: GridSource,
    /// Run the plain search with the literal checks (small grids only).
    ///
    /// By default Algorithm 8.5 runs as a bitset search that evaluates each part's checks in closed
    /// form (printed: the part induces a tree; corrected: it is simply connected) and returns the
    /// same k. With this flag every part is checked by running Algorithms 8.3 and 8.4 on all its
    /// pairs, which is exponential in the grid's diameter.
    #[arg(long)]
    reference: bool,
    /// Most shortest paths per pair (the reference search's printed check).
    #[arg(long, value_name = "N", default_value_t = 100_000)]
    limit: usize,
}

/// Reward forms of a separated-path model.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum Form {
    /// +1 per transition out of a Y1 state (eq. 3.6).
    StateReward,
    /// -1 per arrival in a Y1 state (generalized GOMDP).
    Cost,
}

/// Arguments of `gomdp analyze bounds`.
#[derive(Debug, Args)]
#[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
pub struct BoundsArgs {
    #[command(subcommand)]
    command: Option<BoundsCommand>,
    /// Separated-path model file (the model file format, as written by `analyze paths`).
    #[arg(long, value_name = "PATH", required = true)]
    model: Option<PathBuf>,
    /// Accuracy eps.
    #[arg(long, value_name = "EPS", required = true)]
    eps: Option<f64>,
    /// Failure probability delta.
    #[arg(long, value_name = "DELTA", required = true)]
    delta: Option<f64>,
    /// Initial-state distribution for the known-distribution bounds, comma-separated.
    #[arg(long, value_name = "P1,P2,..")]
    init: Option<String>,
    /// Use the thesis-as-printed constants (eqs. 3.8/3.10 verbatim) instead of the corrected ones.
    #[arg(long)]
    printed: bool,
}

/// Shared inputs of the matrix bounds.
#[derive(Debug, Args)]
struct MatrixArgs {
    /// p_sa matrix: rows (states) separated by `;`, entries by `,` (e.g. "0.9,0.8;0.7,0.6").
    #[arg(long, value_name = "ROWS")]
    p: String,
    /// Discount gamma.
    #[arg(long, value_name = "GAMMA")]
    gamma: f64,
    /// Failure probability delta.
    #[arg(long, value_name = "DELTA")]
    delta: f64,
    /// Use the thesis-as-printed constants instead of the corrected ones.
    #[arg(long)]
    printed: bool,
}

/// One subcommand per bound.
#[derive(Debug, Subcommand)]
enum BoundsCommand {
    /// Azar's lower bound, eq. (3.5).
    Azar {
        /// State-action count N (3KL for the separated-path class).
        #[arg(long, value_name = "N")]
        n: u64,
        /// Discount gamma (>= 0.4).
        #[arg(long, value_name = "GAMMA")]
        gamma: f64,
        /// Accuracy eps.
        #[arg(long, value_name = "EPS")]
        eps: f64,
        /// Failure probability delta.
        #[arg(long, value_name = "DELTA")]
        delta: f64,
    },
    /// Per-pair sample requirement xi_sa, eq. (3.10).
    Xi {
        /// Self-transition probability p in (0.5, 1).
        #[arg(long, value_name = "P")]
        p: f64,
        /// Discount gamma.
        #[arg(long, value_name = "GAMMA")]
        gamma: f64,
        /// Accuracy eps.
        #[arg(long, value_name = "EPS")]
        eps: f64,
        /// Failure probability delta.
        #[arg(long, value_name = "DELTA")]
        delta: f64,
        /// Use the thesis-as-printed constants.
        #[arg(long)]
        printed: bool,
    },
    /// Q-function bound with per-pair p_sa, eqs. (3.12)-(3.13).
    QFunction {
        #[command(flatten)]
        m: MatrixArgs,
        /// Accuracy eps.
        #[arg(long, value_name = "EPS")]
        eps: f64,
        /// Override N (default 3KL).
        #[arg(long, value_name = "N")]
        n: Option<u64>,
    },
    /// Q-function bound for a known initial distribution, eqs. (3.14)-(3.20).
    QKnown {
        #[command(flatten)]
        m: MatrixArgs,
        /// Accuracy eps.
        #[arg(long, value_name = "EPS")]
        eps: f64,
        /// Initial-state distribution, comma-separated.
        #[arg(long, value_name = "P1,P2,..")]
        init: String,
        /// Slack eta of eq. (3.15).
        #[arg(long, value_name = "ETA", default_value_t = 1.0)]
        eta: f64,
    },
    /// Value-function bound, eqs. (3.25)-(3.27).
    Value {
        #[command(flatten)]
        m: MatrixArgs,
        /// Accuracy eps.
        #[arg(long, value_name = "EPS")]
        eps: f64,
    },
    /// Value-function bound for a known initial distribution, eqs. (3.28)-(3.31).
    ValueKnown {
        #[command(flatten)]
        m: MatrixArgs,
        /// Accuracy eps.
        #[arg(long, value_name = "EPS")]
        eps: f64,
        /// Initial-state distribution, comma-separated.
        #[arg(long, value_name = "P1,P2,..")]
        init: String,
        /// Slack eta.
        #[arg(long, value_name = "ETA", default_value_t = 1.0)]
        eta: f64,
    },
    /// Optimal-policy bound, eqs. (3.32)-(3.35).
    Policy {
        #[command(flatten)]
        m: MatrixArgs,
        /// How eps_pol,s is chosen among the non-optimal actions.
        #[arg(long, value_enum, value_name = "RULE", default_value_t = Rule::Min)]
        rule: Rule,
    },
    /// Optimal-policy bound for a known initial distribution, eq. (3.36).
    PolicyKnown {
        #[command(flatten)]
        m: MatrixArgs,
        /// Initial-state distribution, comma-separated.
        #[arg(long, value_name = "P1,P2,..")]
        init: String,
        /// Slack eta.
        #[arg(long, value_name = "ETA", default_value_t = 1.0)]
        eta: f64,
        /// How eps_pol,s is chosen.
        #[arg(long, value_enum, value_name = "RULE", default_value_t = Rule::Min)]
        rule: Rule,
    },
    /// POMDP bound for one action under a belief, eqs. (3.37)-(3.45).
    Pomdp {
        #[command(flatten)]
        m: MatrixArgs,
        /// Accuracy eps.
        #[arg(long, value_name = "EPS")]
        eps: f64,
        /// Belief rho over the decision states, comma-separated.
        #[arg(long, value_name = "R1,R2,..")]
        rho: String,
        /// Action index a.
        #[arg(long, value_name = "A", default_value_t = 0)]
        action: usize,
    },
    /// Belief term zeta_rho of eq. (3.40).
    Zeta {
        /// Belief rho, comma-separated.
        #[arg(long, value_name = "R1,R2,..")]
        rho: String,
        /// Accuracy eps.
        #[arg(long, value_name = "EPS")]
        eps: f64,
        /// Failure probability delta.
        #[arg(long, value_name = "DELTA")]
        delta: f64,
    },
    /// Hoeffding-sufficient number of initial-state draws t+, eq. (3.16).
    Visit {
        /// Probability P_s of the state under the initial distribution.
        #[arg(long, value_name = "P")]
        ps: f64,
        /// Visit count X that must be exceeded.
        #[arg(long, value_name = "X")]
        x: f64,
        /// Failure probability delta'.
        #[arg(long, value_name = "DELTA")]
        delta_prime: f64,
    },
}

/// Rules for eps_pol,s.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum Rule {
    /// min over non-optimal actions of eps_sa (default; inside the thesis's domain).
    Min,
    /// eps_sa of the next-best action by p (thesis literal).
    NextBest,
}

/// Arguments of `gomdp analyze empirical`.
#[derive(Debug, Args)]
pub struct EmpiricalArgs {
    /// Self-transition probability p in (0.5, 1).
    #[arg(long, value_name = "P")]
    p: f64,
    /// Discount gamma.
    #[arg(long, value_name = "GAMMA")]
    gamma: f64,
    /// Accuracy eps.
    #[arg(long, value_name = "EPS")]
    eps: f64,
    /// Failure probability delta.
    #[arg(long, value_name = "DELTA")]
    delta: f64,
    /// Largest T to examine (default 40 xi_sa + 100).
    #[arg(long, value_name = "T")]
    t_max: Option<u64>,
}

/// Runs a `gomdp analyze` subcommand.
pub fn run(cmd: AnalyzeCommand) -> anyhow::Result<()> {
    match cmd {
        AnalyzeCommand::Topology(args) => run_topology(args),
        AnalyzeCommand::Paths(args) => run_paths(args),
        AnalyzeCommand::Partition(args) => run_partition(args),
        AnalyzeCommand::Bounds(args) => run_bounds(args),
        AnalyzeCommand::Empirical(args) => run_empirical(args),
    }
}

fn load_complex(source: &GridSource) -> anyhow::Result<CubicalComplex> {
    let (grid, boundary) = match (&source.grid, source.chart_seed) {
        (Some(path), _) => {
            let grid = OccupancyGrid::read(path)?;
            (grid, if source.periodic { Boundary::Periodic } else { Boundary::Planar })
        }
        (None, Some(seed)) => {
            let params = gomdp_nav::NavConfig::thesis().chart;
            let chart = gomdp_nav::Chart::generate(seed, source.islands, &params).context("generating the chart")?;
            let raster = gomdp_nav::hazard_raster(&chart, &gomdp_nav::Grid::new(source.resolution, chart.size()));
            let free = raster.iter().map(|h| !h).collect();
            (OccupancyGrid::new(source.resolution, source.resolution, free)?, Boundary::Periodic)
        }
        (None, None) => bail!("give a grid file (--grid FILE) or a chart (--chart-seed SEED)"),
    };
    Ok(CubicalComplex::new(grid, boundary)?)
}

fn parse_cell(text: &str, complex: &CubicalComplex) -> anyhow::Result<usize> {
    let (x, y) = text.split_once(',').with_context(|| format!("cell `{text}` must be `x,y`"))?;
    let x: usize = x.trim().parse().with_context(|| format!("cell `{text}`: bad x"))?;
    let y: usize = y.trim().parse().with_context(|| format!("cell `{text}`: bad y"))?;
    Ok(complex.grid().free_cell(x, y)?)
}

fn parse_list(text: &str) -> anyhow::Result<Vec<f64>> {
    text.split(',').map(|v| v.trim().parse::<f64>().with_context(|| format!("`{v}` is not a number"))).collect()
}

fn parse_matrix(text: &str) -> anyhow::Result<Vec<Vec<f64>>> {
    text.split(';').map(parse_list).collect()
}

fn spinner(message: &str) -> ProgressBar {
    let bar = ProgressBar::new_spinner();
    bar.set_message(message.to_string());
    bar.enable_steady_tick(Duration::from_millis(120));
    bar
}

fn default_len(d: u32) -> u32 {
    d + (d / 10).max(4)
}

fn print_classes(classes: &[PathClass], max_shown: usize) {
    for (i, c) in classes.iter().enumerate().take(max_shown) {
        let rep: Vec<String> = c.representative.iter().map(|(x, y)| format!("({x},{y})")).collect();
        let shown = if rep.len() > 12 { format!("{} .. {}", rep[..6].join(" "), rep[rep.len() - 6..].join(" ")) } else { rep.join(" ") };
        println!("  class {:>3}: length {:>5}, word {:?}: {shown}", i + 1, c.length, c.word);
    }
    if classes.len() > max_shown {
        println!("  ... {} more", classes.len() - max_shown);
    }
}

fn classes_between(complex: &CubicalComplex, s: usize, t: usize, max_len: Option<u32>, state_limit: usize) -> anyhow::Result<(u32, Vec<PathClass>, Vec<PathClass>)> {
    let d = ShortestPathDag::new(complex, s)?.distance(t);
    if d == UNREACHABLE {
        bail!("the goal cannot be reached from the start");
    }
    let labeling = PathLabeling::new(complex)?;
    let bar = spinner("searching path classes");
    let geodesic = geodesic_classes(complex, &labeling, s, t, state_limit)?;
    let bounded = length_bounded_classes(complex, &labeling, s, t, max_len.unwrap_or_else(|| default_len(d)), state_limit)?;
    bar.finish_and_clear();
    Ok((d, geodesic, bounded))
}

fn run_topology(args: TopologyArgs) -> anyhow::Result<()> {
    let complex = load_complex(&args.source)?;
    let est = estimate_tc(&complex);
    let counts = complex.counts();
    println!("grid {} x {} ({:?}), |V| = {}, |E| = {}, |F| = {}", complex.grid().width(), complex.grid().height(), complex.boundary(), counts.vertices, counts.edges, counts.faces);
    println!("b0 = {}, b1 = {}, b2 = {}, chi = {}", est.betti.b0, est.betti.b1, est.betti.b2, est.betti.euler);
    if complex.boundary() == Boundary::Planar {
        println!("holes (dual lattice) = {}", gomdp_analysis::Holes::of(&complex)?.count());
    } else if est.betti.b0 == 1 && est.betti.b2 == 0 {
        println!("holes (torus minus disks: b1 - 1) = {}", est.betti.b1.saturating_sub(1));
    }
    println!("homotopy type: {:?}", est.homotopy_type);
    match est.tc {
        Some(tc) => println!("TC = {tc} (non-reduced; cat = {})", est.cat.unwrap_or(0)),
        None => println!("TC = undefined (the space is empty or disconnected)"),
    }
    if complex.boundary() == Boundary::Periodic && est.tc == Some(3) {
        println!("note: every connected torus chart with islands has TC = 3; holes and path classes carry the comparison");
    }
    let mut classes = Vec::new();
    if let (Some(s), Some(g)) = (&args.start, &args.goal) {
        let (s, t) = (parse_cell(s, &complex)?, parse_cell(g, &complex)?);
        let (d, geodesic, bounded) = classes_between(&complex, s, t, args.max_len, args.state_limit)?;
        println!("distance d = {d}; geodesic classes N0 = {}", geodesic.len());
        println!("path classes with shortest length <= {}: {}", args.max_len.unwrap_or_else(|| default_len(d)), bounded.len());
        print_classes(&bounded, 20);
        classes = bounded;
    }
    if let Some(dir) = args.png.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    }
    gomdp_experiments::analysis::draw_topology(&args.png, &complex, &classes, "grid, holes and one path per class")?;
    println!("wrote {}", args.png.display());
    Ok(())
}

fn run_paths(args: PathsArgs) -> anyhow::Result<()> {
    let complex = load_complex(&args.source)?;
    let (s, t) = (parse_cell(&args.start, &complex)?, parse_cell(&args.goal, &complex)?);
    let dag = ShortestPathDag::new(&complex, s)?;
    let (d, geodesic, bounded) = classes_between(&complex, s, t, args.max_len, args.state_limit)?;
    let count = dag.path_count(t).map_or_else(|| format!("{:.3e}", dag.path_count_f64(t)), |c| c.to_string());
    println!("distance d = {d}, shortest paths |Pi(s,t)| = {count}");
    println!("geodesic classes N0 = {}:", geodesic.len());
    for (i, c) in geodesic.iter().enumerate() {
        let count = if c.geodesic_count == u128::MAX { ">= 2^128 (saturated)".to_string() } else { c.geodesic_count.to_string() };
        println!("  class {}: {count} shortest paths, word {:?}", i + 1, c.word);
    }
    println!("path classes with shortest length <= {}: {}", args.max_len.unwrap_or_else(|| default_len(d)), bounded.len());
    print_classes(&bounded, 50);
    if let Some(n) = args.list_paths {
        let paths = dag.enumerate(t, args.limit)?;
        for p in paths.iter().take(n) {
            let cells: Vec<String> = p.iter().map(|&c| format!("{:?}", complex.grid().coords(c))).collect();
            println!("  {}", cells.join(" "));
        }
    }
    if let Some(out) = &args.model_out {
        let success = args.success.as_deref().map(parse_list).transpose()?;
        let model = SeparatedPathModel::from_path_classes(&bounded, success.as_deref(), args.gamma)?;
        write_model(out, &model, args.form)?;
        println!("wrote the separated-path MDP ({} actions, {:?} form) to {}", model.n_actions(), args.form, out.display());
    }
    Ok(())
}

fn write_model(path: &Path, model: &SeparatedPathModel, form: Form) -> anyhow::Result<()> {
    let form = match form {
        Form::StateReward => RewardForm::StateReward,
        Form::Cost => RewardForm::Cost,
    };
    let mdp = model.to_mdp(form)?;
    let doc = gomdp_mdp::ModelDocument {
        model: gomdp_mdp::TabularModel::Discounted(mdp),
        description: Some(format!("separated-path MDP (thesis fig. 3.2), {form:?} form, p = {:?}", model.p)),
        state_names: None,
        action_names: None,
    };
    std::fs::write(path, gomdp_mdp::model_to_json(&doc)?).with_context(|| format!("writing {}", path.display()))?;
    Ok(())
}

fn run_partition(args: PartitionArgs) -> anyhow::Result<()> {
    let complex = load_complex(&args.source)?;
    let est = estimate_tc(&complex);
    println!("TC estimate (docs/theory-notes.md §7) = {}", est.tc.map_or("undefined".into(), |t| t.to_string()));
    for variant in [CheckVariant::Printed, CheckVariant::Corrected] {
        let bar = spinner(&format!("Algorithm 8.5 ({variant:?})"));
        let res = if args.reference { algorithm_8_5_reference(&complex, variant, args.limit) } else { algorithm_8_5(&complex, variant) };
        bar.finish_and_clear();
        let res = res?;
        println!("Algorithm 8.5 {variant:?}: k_min = {} (not TC: it partitions V, not V x V)", res.k);
        for (i, part) in res.parts.iter().enumerate() {
            println!("  part {}: {:?}", i + 1, part);
        }
    }
    Ok(())
}

fn consts(printed: bool) -> Constants {
    if printed { Constants::ThesisPrinted } else { Constants::Corrected }
}

fn rule(r: Rule) -> PolicyRule {
    match r {
        Rule::Min => PolicyRule::Min,
        Rule::NextBest => PolicyRule::NextBest,
    }
}

fn run_bounds(args: BoundsArgs) -> anyhow::Result<()> {
    let Some(cmd) = args.command else {
        let (Some(path), Some(eps), Some(delta)) = (&args.model, args.eps, args.delta) else {
            bail!("give a bound subcommand, or --model FILE --eps EPS --delta DELTA");
        };
        return bounds_of_model(path, eps, delta, args.init.as_deref(), consts(args.printed));
    };
    match cmd {
        BoundsCommand::Azar { n, gamma, eps, delta } => {
            let b = azar_lower_bound(n, gamma, eps, delta)?;
            println!("eq. (3.5): T = {} (real {:.6})", b.t, b.real);
        }
        BoundsCommand::Xi { p, gamma, eps, delta, printed } => {
            println!("eq. (3.10): xi_sa = {:.6}", xi_sa(p, gamma, eps, delta, consts(printed))?);
        }
        BoundsCommand::QFunction { m, eps, n } => {
            let b = q_function_bound(&parse_matrix(&m.p)?, m.gamma, eps, m.delta, consts(m.printed), n)?;
            println!("eq. (3.13): N = {}, xi_M = {:.6}, T = {} (real {:.6})", b.n, b.xi_m, b.total.t, b.total.real);
        }
        BoundsCommand::QKnown { m, eps, init, eta } => {
            let b = q_function_bound_known_distribution(&parse_matrix(&m.p)?, &parse_list(&init)?, m.gamma, eps, m.delta, eta, consts(m.printed))?;
            print_known("eq. (3.20)", "xi_s", &b);
        }
        BoundsCommand::Value { m, eps } => {
            let b = value_function_bound(&parse_matrix(&m.p)?, m.gamma, eps, m.delta, consts(m.printed))?;
            println!("eq. (3.25) xi'_s = {:?}", b.xi_prime_s);
            println!("eq. (3.26): xi'_M = {:.6}, T = {} (real {:.6})", b.xi_prime_m, b.total.t, b.total.real);
        }
        BoundsCommand::ValueKnown { m, eps, init, eta } => {
            let b = value_function_bound_known_distribution(&parse_matrix(&m.p)?, &parse_list(&init)?, m.gamma, eps, m.delta, eta, consts(m.printed))?;
            print_known("eq. (3.31)", "xi'_s", &b);
        }
        BoundsCommand::Policy { m, rule: r } => {
            let b = policy_bound(&parse_matrix(&m.p)?, m.gamma, m.delta, rule(r), consts(m.printed))?;
            println!("eps_pol,s = {:?}", b.eps_policy_s);
            println!("xi''_s = {:?}", b.xi_pp_s);
            println!("eq. (3.34): xi''_M = {:.6}, T = {} (real {:.6})", b.xi_pp_m, b.total.t, b.total.real);
        }
        BoundsCommand::PolicyKnown { m, init, eta, rule: r } => {
            let b = policy_bound_known_distribution(&parse_matrix(&m.p)?, &parse_list(&init)?, m.gamma, m.delta, eta, rule(r), consts(m.printed))?;
            print_known("eq. (3.36)", "xi''_s", &b);
        }
        BoundsCommand::Pomdp { m, eps, rho, action } => {
            let b = pomdp_bound(&parse_list(&rho)?, &parse_matrix(&m.p)?, action, m.gamma, eps, m.delta, consts(m.printed))?;
            println!("p_rho = {:.6}, model term xi_s'a = {:.6}, belief term zeta = {:.6}", b.p_rho, b.xi_model, b.zeta);
            println!("eq. (3.43): xi'_rho,a = {:.6} ({:?} term dominates; m = {:.6}, m* = {:.6})", b.xi_prime, b.dominant, b.m, b.m_star);
            println!("Q*(rho, a) = {:.6} >= Q*(s', a) = {:.6} (Jensen)", b.q_star_belief, b.q_star_effective);
        }
        BoundsCommand::Zeta { rho, eps, delta } => println!("eq. (3.40): zeta = {:.6}", zeta(&parse_list(&rho)?, eps, delta)?),
        BoundsCommand::Visit { ps, x, delta_prime } => {
            println!("eq. (3.16): t+ = {:.6} (Hoeffding-sufficient draws for Pr(n_s <= X) <= delta')", visit_threshold(ps, x, delta_prime)?);
        }
    }
    Ok(())
}

fn print_known(eq: &str, name: &str, b: &gomdp_analysis::KnownDistributionBound) {
    println!("{name} = {:?}", b.per_state);
    println!("t+ per state = {:?} (None: P_s = 0)", b.thresholds);
    println!("{eq}: T = {} (real {:.6})", b.total.t, b.total.real);
}

fn bounds_of_model(path: &Path, eps: f64, delta: f64, init: Option<&str>, c: Constants) -> anyhow::Result<()> {
    let doc = gomdp_mdp::read_model(path).with_context(|| format!("reading {}", path.display()))?;
    let gomdp_mdp::TabularModel::Discounted(mdp) = &doc.model else {
        bail!("{}: a separated-path model is a discounted MDP", path.display());
    };
    let Some((model, form)) = SeparatedPathModel::recognize(mdp) else {
        bail!("{}: not a separated-path MDP (layout of thesis fig. 3.2 as written by `gomdp analyze paths --model-out`)", path.display());
    };
    if let Some(note) = gomdp_analysis::gomdp_form_note(mdp) {
        println!("{note}");
    }
    // The cost form's Q is -Q_state / gamma: accuracy eps there is gamma * eps in the state form.
    let eps_state = if form == RewardForm::Cost { eps * model.gamma } else { eps };
    let (k, l, gamma) = (model.n_decision_states(), model.n_actions(), model.gamma);
    println!("K = {k}, L = {l}, gamma = {gamma}, p = {:?}; eps = {eps} ({eps_state} in the state-reward form), delta = {delta}", model.p);
    let n = 3 * (k * l) as u64;
    match azar_lower_bound(n, gamma, eps_state, delta) {
        Ok(b) => println!("eq. (3.5)  Azar (N = 3KL = {n}):        T = {}", b.t),
        Err(e) => println!("eq. (3.5)  Azar: {e}"),
    }
    let q = q_function_bound(&model.p, gamma, eps_state, delta, c, None)?;
    println!("eq. (3.13) Q-function:                T = {}", q.total.t);
    let v = value_function_bound(&model.p, gamma, eps_state, delta, c)?;
    println!("eq. (3.26) value function:            T = {}", v.total.t);
    match policy_bound(&model.p, gamma, delta, PolicyRule::Min, c) {
        Ok(b) => println!("eq. (3.34) optimal policy (min rule):  T = {}", b.total.t),
        Err(e) => println!("eq. (3.34) optimal policy: {e}"),
    }
    let init = match init {
        Some(text) => parse_list(text)?,
        None => vec![1.0 / k as f64; k],
    };
    let qk = q_function_bound_known_distribution(&model.p, &init, gamma, eps_state, delta, 1.0, c)?;
    println!("eq. (3.20) Q-function, known P:       T = {} (P = {init:?})", qk.total.t);
    let vk = value_function_bound_known_distribution(&model.p, &init, gamma, eps_state, delta, 1.0, c)?;
    println!("eq. (3.31) value function, known P:   T = {}", vk.total.t);
    if let Ok(pk) = policy_bound_known_distribution(&model.p, &init, gamma, delta, 1.0, PolicyRule::Min, c) {
        println!("eq. (3.36) optimal policy, known P:   T = {}", pk.total.t);
    }
    Ok(())
}

fn run_empirical(args: EmpiricalArgs) -> anyhow::Result<()> {
    let xi = xi_sa(args.p, args.gamma, args.eps, args.delta, Constants::Corrected)?;
    let t_max = args.t_max.unwrap_or((40.0 * xi) as u64 + 100);
    println!("xi_sa (eq. 3.10, corrected) = {xi:.3}");
    for frac in [0.25, 0.5, 1.0, 2.0, 4.0, 8.0, 16.0] {
        let t = ((frac * xi).round() as u64).max(1);
        println!("  T = {t:>8}: F(T) = {:.5}", failure_probability(args.p, args.gamma, args.eps, t)?);
    }
    let bar = spinner("scanning T");
    let t_emp = empirical_sample_size(args.p, args.gamma, args.eps, args.delta, t_max)?;
    let violation = first_violation(args.p, args.gamma, args.eps, args.delta, xi)?;
    bar.finish_and_clear();
    match t_emp {
        Some(t) => println!("T_emp = {t} (F(T') <= delta for all T' in [T_emp, {t_max}]), slack T_emp / xi = {:.2}", t as f64 / xi),
        None => println!("F(T_max = {t_max}) > delta: raise --t-max"),
    }
    match violation {
        Some(t) => println!("lower bound violated: F({t}) <= delta with {t} < xi (check eps <= eps_max = {:.4})", gomdp_analysis::eps_max_alternative(args.p, args.gamma)?),
        None => println!("no violation: F(T) > delta for every T < xi"),
    }
    Ok(())
}
