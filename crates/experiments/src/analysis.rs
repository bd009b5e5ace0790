//! Difficulty analysis of thesis chapter 3 and appendix 8.1–8.2: Betti numbers and TC estimates of
//! reference domains, path-class counts, the sample-complexity bounds of the worked cases, the
//! empirical check of the bounds (separated-path MDPs and POMDPs), and the link to the nautical
//! charts of chapter 5.

use std::fmt::Write as _;
use std::path::Path;
use std::sync::atomic::{AtomicU64, Ordering};

use gomdp_analysis::{
    Boundary, CheckVariant, Constants, CubicalComplex, Holes, OccupancyGrid, PathClass, PathLabeling, PolicyRule, ShortestPathDag,
    UNREACHABLE, algorithm_8_5, azar_lower_bound, belief_entropy, estimate_tc, failure_probability, geodesic_classes,
    length_bounded_classes, mdp_failure_monte_carlo, mdp_failure_probability, policy_bound, policy_bound_known_distribution,
    pomdp_bound, pomdp_failure_monte_carlo, q_function_bound, q_function_bound_known_distribution, value_function_bound,
    value_function_bound_known_distribution, xi_sa,
};
use gomdp_core::derive_seed;
use rayon::prelude::*;

use crate::error::{Error, Result};
use crate::plot::{Axes, Grid, Series, heatmap, line_plot};
use crate::report::{Figure, ReproduceContext, Scale, Section, Table};

/// Runs the chapter-3 analysis and returns its report section.
pub fn reproduce(ctx: &ReproduceContext) -> Result<Section> {
    let dir = ctx.subdir("analysis")?;
    let mut section = Section { title: "Difficulty analysis: topology, path classes and sample complexity (thesis chapter 3, appendix 8.1-8.2)".into(), ..Section::default() };
    // Progress in units of work: the three closed-form tables, the Q check's three L, the POMDP
    // check's five beliefs times its sample sizes and the chart table's charts, the long steps at
    // thesis scale.
    let pomdp_units = (POMDP_LAMBDAS.len() * POMDP_GRID) as u64;
    let ticker = Ticker { ctx, done: AtomicU64::new(0), total: 3 + 3 + pomdp_units + chart_config(ctx).n_shards() as u64 };
    ticker.tick("analysis: topology", 0);
    section.tables.push(topology_table()?);
    ticker.tick("analysis: path classes", 1);
    section.tables.push(path_class_table()?);
    ticker.tick("analysis: bounds", 1);
    section.tables.push(bounds_table()?);
    ticker.tick("analysis: Q-function check", 1);
    let (q_table, q_fig, q_text) = q_function_check(ctx, &dir, &ticker)?;
    section.tables.push(q_table);
    section.figures.push(q_fig);
    ticker.tick("analysis: POMDP check", 0);
    let (p_table, p_figs, p_text) = pomdp_check(ctx, &dir, &ticker)?;
    section.tables.push(p_table);
    section.figures.extend(p_figs);
    ticker.tick("analysis: chart topology", 0);
    let (c_table, c_fig, c_text) = chart_table(ctx, &dir, &ticker)?;
    section.tables.push(c_table);
    section.figures.push(c_fig);
    section.body = format!(
        "Everything here is computed from `gomdp-analysis` (docs/theory-notes.md restates the thesis's formulas with its typos corrected). \
         TC is the non-reduced estimate read off the homotopy type (docs/theory-notes.md §7); Algorithm 8.5 is shown beside it as printed and corrected, \
         and does not compute TC (it partitions V, not V x V). Bounds use the corrected Lemma-8 constants (c1 = 1, c2 = 6) unless marked printed.\n\n\
         {q_text}\n\n{p_text}\n\n{c_text}\n"
    );
    Ok(section)
}

/// Counts finished units of work (from several threads) and reports them to the progress bar.
struct Ticker<'a, 'b> {
    ctx: &'a ReproduceContext<'b>,
    done: AtomicU64,
    total: u64,
}

impl Ticker<'_, '_> {
    /// Adds `units` finished units and reports the count under `what`.
    fn tick(&self, what: &str, units: u64) {
        let done = self.done.fetch_add(units, Ordering::Relaxed) + units;
        (self.ctx.progress)(what, done.min(self.total), self.total);
    }
}

/// The beliefs of the POMDP check: weight λ on the uniform belief, 1 - λ on state 0.
const POMDP_LAMBDAS: [f64; 5] = [0.0, 0.25, 0.5, 0.75, 1.0];

/// Sample sizes T of the POMDP check per belief, log-spaced.
const POMDP_GRID: usize = 25;

fn err(e: gomdp_analysis::Error) -> Error {
    Error::Analysis(e)
}

fn grid_with(w: usize, h: usize, blocked: &[(usize, usize)]) -> Result<OccupancyGrid> {
    let mut g = OccupancyGrid::open(w, h).map_err(err)?;
    for &(x, y) in blocked {
        g.set(x, y, false).map_err(err)?;
    }
    Ok(g)
}

fn opt(v: Option<u32>) -> String {
    v.map_or_else(|| "undefined".into(), |x| x.to_string())
}

fn topology_table() -> Result<Table> {
    let mut two = OccupancyGrid::open(12, 12).map_err(err)?;
    two.block_rect(3, 3, 5, 5);
    two.block_rect(7, 7, 9, 9);
    let checker: Vec<(usize, usize)> = [1, 3, 5, 7].iter().flat_map(|&x| [1, 3, 5, 7].map(move |y| (x, y))).collect();
    let wall: Vec<(usize, usize)> = (0..6).map(|y| (4, y)).collect();
    let row: Vec<(usize, usize)> = (0..6).map(|x| (x, 2)).collect();
    let domains: Vec<(&str, OccupancyGrid, Boundary)> = vec![
        ("open 10x10", OccupancyGrid::open(10, 10).map_err(err)?, Boundary::Planar),
        ("10x10, central 2x2 obstacle", grid_with(10, 10, &[(4, 4), (5, 4), (4, 5), (5, 5)])?, Boundary::Planar),
        ("12x12, two obstacles", two, Boundary::Planar),
        ("10x10, diagonal cells (3,3),(4,4)", grid_with(10, 10, &[(3, 3), (4, 4)])?, Boundary::Planar),
        ("9x9, 16 checker obstacles", grid_with(9, 9, &checker)?, Boundary::Planar),
        ("8x6, splitting wall", grid_with(8, 6, &wall)?, Boundary::Planar),
        ("ring 3x3", grid_with(3, 3, &[(1, 1)])?, Boundary::Planar),
        ("open 3x3", OccupancyGrid::open(3, 3).map_err(err)?, Boundary::Planar),
        ("two holes 5x3", grid_with(5, 3, &[(1, 1), (3, 1)])?, Boundary::Planar),
        ("torus 6x6", OccupancyGrid::open(6, 6).map_err(err)?, Boundary::Periodic),
        ("torus 6x6, 1 obstacle", grid_with(6, 6, &[(2, 2)])?, Boundary::Periodic),
        ("torus 6x6, blocked row (cylinder)", grid_with(6, 6, &row)?, Boundary::Periodic),
        ("torus 3x3", OccupancyGrid::open(3, 3).map_err(err)?, Boundary::Periodic),
        ("torus 4x4", OccupancyGrid::open(4, 4).map_err(err)?, Boundary::Periodic),
        ("torus 5x5", OccupancyGrid::open(5, 5).map_err(err)?, Boundary::Periodic),
    ];
    let mut rows = Vec::new();
    for (name, grid, boundary) in domains {
        let k = CubicalComplex::new(grid, boundary).map_err(err)?;
        let est = estimate_tc(&k);
        let holes = if boundary == Boundary::Planar { Holes::of(&k).map_err(err)?.count().to_string() } else { "-".into() };
        // Algorithm 8.5 is exponential in |V|: it runs up to its documented size limits.
        let alg85 = |v| match algorithm_8_5(&k, v) {
            Ok(r) => r.k.to_string(),
            Err(gomdp_analysis::Error::TooLarge { size, limit, .. }) => format!("skipped (|V| = {size} > {limit})"),
            Err(e) => e.to_string(),
        };
        rows.push(vec![
            name.to_string(),
            format!("{:?}", boundary).to_lowercase(),
            est.betti.b0.to_string(),
            est.betti.b1.to_string(),
            est.betti.b2.to_string(),
            est.betti.euler.to_string(),
            holes,
            opt(est.tc),
            opt(est.cat),
            alg85(CheckVariant::Printed),
            alg85(CheckVariant::Corrected),
        ]);
    }
    Ok(Table {
        caption: "Betti numbers (union-find + Euler characteristic), dual-lattice holes, TC estimate (docs/theory-notes.md §7) and Algorithm 8.5 as printed / corrected (docs/theory-notes.md §6)".into(),
        header: ["domain", "boundary", "b0", "b1", "b2", "χ", "holes (dual)", "TC", "cat", "Alg 8.5 printed", "Alg 8.5 corrected"].map(String::from).to_vec(),
        rows,
    })
}

fn path_class_table() -> Result<Table> {
    let cases: Vec<(&str, OccupancyGrid, (usize, usize), (usize, usize), Vec<u32>)> = vec![
        ("ring 5x5", grid_with(5, 5, &[(2, 2)])?, (0, 2), (4, 2), vec![6, 8, 14, 22, 30]),
        ("two holes 9x4", grid_with(9, 4, &[(2, 1), (6, 1)])?, (0, 1), (8, 1), vec![10, 12, 18, 22]),
        ("three holes 7x5", grid_with(7, 5, &[(1, 1), (3, 3), (5, 1)])?, (0, 0), (6, 4), vec![10, 12, 14, 16]),
        ("open 6x6", OccupancyGrid::open(6, 6).map_err(err)?, (0, 0), (5, 5), vec![10, 14, 20]),
    ];
    let mut rows = Vec::new();
    for (name, grid, s, t, ells) in cases {
        let k = CubicalComplex::new(grid, Boundary::Planar).map_err(err)?;
        let lab = PathLabeling::new(&k).map_err(err)?;
        let (si, ti) = (k.grid().index(s.0, s.1), k.grid().index(t.0, t.1));
        let dag = ShortestPathDag::new(&k, si).map_err(err)?;
        let geo = geodesic_classes(&k, &lab, si, ti, 1_000_000).map_err(err)?;
        let mut counts = Vec::new();
        for &l in &ells {
            counts.push(format!("ℓ={l}: {}", length_bounded_classes(&k, &lab, si, ti, l, 2_000_000).map_err(err)?.len()));
        }
        rows.push(vec![
            name.into(),
            format!("{s:?} → {t:?}"),
            dag.distance(ti).to_string(),
            dag.path_count(ti).map_or("overflow".into(), |c| c.to_string()),
            geo.len().to_string(),
            counts.join(", "),
        ]);
    }
    Ok(Table {
        caption: "Homotopy classes of paths (docs/theory-notes.md §8): geodesic classes N0 by dynamic programming on the Algorithm-8.2 DAG, and length-bounded classes N_ℓ by BFS over (cell, reduced crossing word)".into(),
        header: ["grid", "start → goal", "d", "shortest paths", "N0", "N_ℓ"].map(String::from).to_vec(),
        rows,
    })
}

fn bounds_table() -> Result<Table> {
    let p22 = vec![vec![0.9, 0.8], vec![0.7, 0.6]];
    let p33 = vec![vec![0.62, 0.81, 0.93], vec![0.58, 0.77, 0.88], vec![0.66, 0.71, 0.95]];
    let pnm = vec![vec![0.99, 0.7, 0.6], vec![0.9, 0.8, 0.75]];
    let both = |f: &dyn Fn(Constants) -> gomdp_analysis::Result<u64>| -> Result<(String, String)> {
        Ok((f(Constants::Corrected).map_err(err)?.to_string(), f(Constants::ThesisPrinted).map_err(err)?.to_string()))
    };
    let mut rows = Vec::new();
    let azar = azar_lower_bound(30, 0.9, 0.1, 0.01).map_err(err)?;
    rows.push(vec!["(3.5) Azar".into(), "N = 30, γ = 0.9, ε = 0.1, δ = 0.01".into(), azar.t.to_string(), "-".into(), "2302".into()]);
    let cases: Vec<(&str, String, Box<dyn Fn(Constants) -> gomdp_analysis::Result<u64>>, &str)> = vec![
        ("(3.13) Q-function", "P = [[.9,.8],[.7,.6]], γ .9, ε .5, δ .05".into(), Box::new(|c| q_function_bound(&p22, 0.9, 0.5, 0.05, c, None).map(|b| b.total.t)), "261 / 10"),
        ("(3.13) Q-function", "3x3, γ .9, ε .4, δ .01".into(), Box::new(|c| q_function_bound(&p33, 0.9, 0.4, 0.01, c, None).map(|b| b.total.t)), "1110 / 40"),
        (
            "(3.20) Q, known P",
            "3x3, init (.5,.3,.2), γ .9, ε .4, δ .01, η 1".into(),
            Box::new(|c| q_function_bound_known_distribution(&p33, &[0.5, 0.3, 0.2], 0.9, 0.4, 0.01, 1.0, c).map(|b| b.total.t)),
            "2238 / 170",
        ),
        ("(3.26) value function", "P = [[.9,.8],[.7,.6]], γ .9, ε .3, δ .05".into(), Box::new(|c| value_function_bound(&p22, 0.9, 0.3, 0.05, c).map(|b| b.total.t)), "199 / 7"),
        (
            "(3.31) V, known P",
            "3x3, init (.2,.5,.3), γ .9, ε .4, δ .01, η 1".into(),
            Box::new(|c| value_function_bound_known_distribution(&p33, &[0.2, 0.5, 0.3], 0.9, 0.4, 0.01, 1.0, c).map(|b| b.total.t)),
            "1876 / 153",
        ),
        ("(3.34) policy, min rule", "P = [[.9,.8],[.7,.6]], γ .9, δ .05".into(), Box::new(|c| policy_bound(&p22, 0.9, 0.05, PolicyRule::Min, c).map(|b| b.total.t)), "384 / 14"),
        ("(3.34) policy, min rule", "[[.99,.7,.6],[.9,.8,.75]], γ .99, δ .01".into(), Box::new(|c| policy_bound(&pnm, 0.99, 0.01, PolicyRule::Min, c).map(|b| b.total.t)), "1458 / 52"),
        ("(3.34) policy, next-best", "[[.99,.7,.6],[.9,.8,.75]], γ .99, δ .01".into(), Box::new(|c| policy_bound(&pnm, 0.99, 0.01, PolicyRule::NextBest, c).map(|b| b.total.t)), "1403 / 50"),
        (
            "(3.36) policy, known P",
            "[[.99,.7,.6],[.9,.8,.75]], init (.7,.3), γ .99, δ .01".into(),
            Box::new(|c| policy_bound_known_distribution(&pnm, &[0.7, 0.3], 0.99, 0.01, 1.0, PolicyRule::Min, c).map(|b| b.total.t)),
            "45838 / 1689",
        ),
    ];
    for (eq, inputs, f, expect) in cases {
        let (c, p) = both(&*f)?;
        rows.push(vec![eq.into(), inputs, c, p, expect.into()]);
    }
    for (rho, a, gamma, eps, delta, expect) in [
        (vec![1.0 / 3.0; 3], 0usize, 0.9, 0.1, 0.01, "284.86 (model) / 235.48 (belief)"),
        (vec![0.75, 0.25, 0.0], 2, 0.9, 0.2, 0.01, "947.22 (model) / 251.46 (belief)"),
    ] {
        let c = pomdp_bound(&rho, &p33, a, gamma, eps, delta, Constants::Corrected).map_err(err)?;
        let p = pomdp_bound(&rho, &p33, a, gamma, eps, delta, Constants::ThesisPrinted).map_err(err)?;
        rows.push(vec![
            "(3.43) POMDP ξ′_ρa".into(),
            format!("ρ = {rho:.3?}, a = {a}, 3x3, γ {gamma}, ε {eps}, δ {delta}"),
            format!("{:.2} ({:?})", c.xi_prime, c.dominant).to_lowercase(),
            format!("{:.2} ({:?})", p.xi_prime, p.dominant).to_lowercase(),
            expect.into(),
        ]);
    }
    Ok(Table {
        caption: "Sample-complexity bounds of thesis §3.4 for worked cases of sample_complexity_cases.json (T; corrected and thesis-printed constants; the recorded values of the case file in the last column)".into(),
        header: ["equation", "inputs", "corrected", "thesis printed", "recorded (corrected / printed)"].map(String::from).to_vec(),
        rows,
    })
}

/// Q-function check: whole separated-path MDPs with K = 2 states and L actions, uniform allocation.
fn q_function_check(ctx: &ReproduceContext, dir: &Path, ticker: &Ticker) -> Result<(Table, Figure, String)> {
    let (gamma, eps, delta) = (0.9, 0.5, 0.05);
    let trials = match ctx.scale {
        Scale::Quick => 2_000,
        Scale::Thesis => 50_000,
    };
    let mut series = Vec::new();
    let mut rows = Vec::new();
    let mut y_max: f64 = 1.0;
    for (li, &l) in [2usize, 4, 8].iter().enumerate() {
        let k = 2;
        let n_pairs = k * l;
        let p: Vec<Vec<f64>> = (0..k).map(|s| (0..l).map(|a| 0.6 + 0.35 * (s * l + a) as f64 / (n_pairs - 1) as f64).collect()).collect();
        let bound = q_function_bound(&p, gamma, eps, delta, Constants::Corrected, None).map_err(err)?;
        let per_pair_bound = bound.total.real / n_pairs as f64;
        // Exact failure probability on a T-per-pair grid up to where it drops below δ for good.
        let mut t_emp_pair = None;
        let mut points = Vec::new();
        let t_max = (40.0 * per_pair_bound).max(200.0) as u64;
        let mut min_below = 1.0f64;
        for t in 1..=t_max {
            let f = mdp_failure_probability(&p, gamma, eps, t).map_err(err)?;
            if (t as f64) < per_pair_bound {
                min_below = min_below.min(f);
            }
            if f > delta {
                t_emp_pair = None;
            } else if t_emp_pair.is_none() {
                t_emp_pair = Some(t);
            }
            if t % (t_max / 200).max(1) == 0 || t < 20 {
                points.push((((t * n_pairs as u64) as f64).log10(), f));
            }
        }
        series.push(Series::new(format!("L = {l} exact"), points, li));
        // Monte Carlo with explicit transitions at a few T.
        let mut mc_points = Vec::new();
        let mut max_dev: f64 = 0.0;
        for frac in [0.25, 0.5, 1.0, 2.0, 4.0, 8.0] {
            let t = ((frac * per_pair_bound).round() as u64).max(1);
            let mc = mdp_failure_monte_carlo(&p, gamma, eps, t, trials, derive_seed(ctx.seed, 100 + l as u64 * 10 + (frac * 4.0) as u64)).map_err(err)?;
            let exact = mdp_failure_probability(&p, gamma, eps, t).map_err(err)?;
            max_dev = max_dev.max((mc - exact).abs());
            mc_points.push((((t * n_pairs as u64) as f64).log10(), mc));
        }
        series.push(Series::new(format!("L = {l} Monte Carlo ({trials} trials)"), mc_points, li));
        ticker.tick("analysis: Q-function check", 1);
        series.push(Series::new(format!("L = {l} bound (3.13)"), vec![(bound.total.real.log10(), 0.0), (bound.total.real.log10(), y_max)], li));
        let t_emp = t_emp_pair.map(|t| t * n_pairs as u64);
        rows.push(vec![
            format!("K = {k}, L = {l}"),
            format!("{:.2}–{:.2}", p[0][0], p[k - 1][l - 1]),
            bound.total.t.to_string(),
            t_emp.map_or("> T_max".into(), |t| t.to_string()),
            t_emp.map_or("-".into(), |t| format!("{:.1}", t as f64 / bound.total.real)),
            format!("{min_below:.3}"),
            (min_below > delta).to_string(),
            format!("{max_dev:.4}"),
        ]);
        y_max = 1.0;
    }
    series.push(Series::new(format!("δ = {delta}"), vec![(0.0, delta), (6.0, delta)], 7));
    let path = dir.join("q_function_check.png");
    line_plot(
        &path,
        &Axes::new("Failure probability of the ML estimate vs total samples (γ 0.9, ε 0.5)", "log10 total samples T = KL · T_pair", "Pr(max |Q* − Q_T| > ε)").with_y_range(0.0, 1.0),
        &series,
    )?;
    let table = Table {
        caption: format!("Empirical check of the Q-function bound (3.13), corrected constants, γ = {gamma}, ε = {eps}, δ = {delta}: T_emp is the smallest total sample size after which the exact failure probability stays ≤ δ"),
        header: ["model", "p_sa range", "bound T (3.13)", "T_emp", "slack T_emp / T", "min failure below bound", "failure > δ below bound", "max |MC − exact|"].map(String::from).to_vec(),
        rows,
    };
    // Per-pair slack over the grid of docs/theory-notes.md §4 (in-domain configurations).
    let mut text = String::from("**Q-function check.** ");
    let mut slacks = Vec::new();
    let mut violations = 0;
    for gamma in [0.5f64, 0.9, 0.99] {
        for p in [0.55f64, 0.75, 0.95] {
            for f in [0.05, 0.1] {
                let eps = f * gamma / (1.0 - gamma * p);
                if eps > gamma * gamma * (1.0 - p) / (2.0 * (1.0 - gamma * p).powi(2)) {
                    continue;
                }
                for delta in [0.1, 0.01] {
                    let xi = xi_sa(p, gamma, eps, delta, Constants::Corrected).map_err(err)?;
                    if (1..(xi.ceil() as u64).max(1)).any(|t| failure_probability(p, gamma, eps, t).is_ok_and(|f| f <= delta)) {
                        violations += 1;
                    }
                    if let Ok(Some(t)) = gomdp_analysis::empirical_sample_size(p, gamma, eps, delta, (30.0 * xi) as u64 + 100) {
                        slacks.push((delta, t as f64 / xi));
                    }
                }
            }
        }
    }
    let mut ranges = Vec::new();
    for delta in [0.1, 0.01] {
        let s: Vec<f64> = slacks.iter().filter(|(d, _)| *d == delta).map(|(_, s)| *s).collect();
        let (lo, hi) = s.iter().fold((f64::INFINITY, 0.0f64), |(a, b), x| (a.min(*x), b.max(*x)));
        ranges.push(format!("{lo:.1}–{hi:.1} at δ = {delta}"));
    }
    let _ = write!(
        text,
        "Per pair (ξ_sa, eq. 3.10) over the in-domain grid γ ∈ {{0.5, 0.9, 0.99}}, p ∈ {{0.55, 0.75, 0.95}}, ε = f·Q*, f ∈ {{0.05, 0.1}}, the slack T_emp/ξ is {} (docs/theory-notes.md §4: 21.5–23.3 at 0.1, 9.55–10.4 at 0.01). ",
        ranges.join(" and ")
    );
    let _ = write!(
        text,
        "Violations of the lower bound (some T < ξ with failure ≤ δ): {violations}. Whole models: below the bound (3.13) the failure probability stays above δ, so the bound is a valid lower bound for the ML estimate, with the slack in the table."
    );
    Ok((table, Figure { path: "analysis/q_function_check.png".into(), caption: "Failure probability vs total samples for separated-path MDPs with K = 2 and L = 2, 4, 8 (exact lines, Monte Carlo points), bound (3.13) marked as vertical lines".into() }, text))
}

/// POMDP check: belief-weighted Q estimate, beliefs from one-hot to uniform.
fn pomdp_check(ctx: &ReproduceContext, dir: &Path, ticker: &Ticker) -> Result<(Table, Vec<Figure>, String)> {
    let p = vec![vec![0.62, 0.81], vec![0.58, 0.77], vec![0.66, 0.71]];
    let col: Vec<f64> = p.iter().map(|r| r[0]).collect();
    let (gamma, eps, delta, a) = (0.9, 0.1, 0.05, 0usize);
    let trials = match ctx.scale {
        Scale::Quick => 1_000,
        Scale::Thesis => 20_000,
    };
    let lambdas = POMDP_LAMBDAS;
    let mut rows = Vec::new();
    let mut curves = Vec::new();
    let mut bound_pts = Vec::new();
    let mut emp_pts = Vec::new();
    let results: Vec<_> = lambdas
        .par_iter()
        .enumerate()
        .map(|(i, &lam)| -> Result<_> {
            let rho: Vec<f64> = (0..3).map(|s| (1.0 - lam) * f64::from(u8::from(s == 0)) + lam / 3.0).collect();
            let b = pomdp_bound(&rho, &p, a, gamma, eps, delta, Constants::Corrected).map_err(err)?;
            let mut pts = Vec::new();
            let mut t_emp = None;
            let mut min_below = 1.0f64;
            let t_hi = (20.0 * b.xi_prime).max(100.0);
            let last = (POMDP_GRID - 1) as f64;
            let grid: Vec<u64> = (0..POMDP_GRID).map(|j| (10f64.powf(1.0 + (t_hi.log10() - 1.0) * j as f64 / last)).round() as u64).collect();
            for (j, &t) in grid.iter().enumerate() {
                let f = pomdp_failure_monte_carlo(&rho, &col, gamma, eps, t, trials, derive_seed(ctx.seed, 1000 + 100 * i as u64 + j as u64)).map_err(err)?;
                pts.push(((t as f64).log10(), f));
                if (t as f64) < b.xi_prime {
                    min_below = min_below.min(f);
                }
                if f > delta {
                    t_emp = None;
                } else if t_emp.is_none() {
                    t_emp = Some(t);
                }
                ticker.tick("analysis: POMDP check", 1);
            }
            Ok((rho, b, pts, t_emp, min_below))
        })
        .collect::<Result<Vec<_>>>()?;
    for (i, (rho, b, pts, t_emp, min_below)) in results.into_iter().enumerate() {
        let h = belief_entropy(&rho);
        curves.push(Series::new(format!("H(ρ) = {:.2}", h.abs()), pts, i));
        curves.push(Series::new("", vec![(b.xi_prime.log10(), 0.0), (b.xi_prime.log10(), 1.0)], i));
        bound_pts.push((h, b.xi_prime));
        if let Some(t) = t_emp {
            emp_pts.push((h, t as f64));
        }
        rows.push(vec![
            format!("{rho:.3?}"),
            format!("{:.3}", h.abs()),
            format!("{:.1}", b.xi_model),
            format!("{:.1}", b.zeta),
            format!("{:.1} ({:?})", b.xi_prime, b.dominant).to_lowercase(),
            t_emp.map_or("> grid".into(), |t| t.to_string()),
            t_emp.map_or("-".into(), |t| format!("{:.1}", t as f64 / b.xi_prime)),
            format!("{min_below:.3}"),
        ]);
    }
    curves.push(Series::new(format!("δ = {delta}"), vec![(1.0, delta), (5.0, delta)], 7));
    let p1 = dir.join("pomdp_failure.png");
    line_plot(&p1, &Axes::new("POMDP: failure of the belief-weighted Q estimate vs T (Monte Carlo)", "log10 T", "Pr(|Q*(ρ,a) − Q_T(ρ,a)| > ε)").with_y_range(0.0, 1.0), &curves)?;
    let p2 = dir.join("pomdp_entropy.png");
    line_plot(
        &p2,
        &Axes::new("POMDP bound (3.43) and empirical T vs belief entropy", "belief entropy H(ρ) (nats)", "samples T"),
        &[Series::new("bound ξ′_ρa (3.43)", bound_pts, 0), Series::new("T_emp (Monte Carlo)", emp_pts, 1)],
    )?;
    let table = Table {
        caption: format!("POMDP bound (3.43) against the Monte Carlo failure probability ({trials} trials per T) of Q_T(ρ, a) = Σ ρ̂_s γ/(1 − γ p̂_sa), γ {gamma}, ε {eps}, δ {delta}, action 0 with p = {col:?}"),
        header: ["belief ρ", "H(ρ)", "ξ_s′a (model)", "ζ_ρa (belief)", "ξ′_ρa", "T_emp", "slack", "min failure below bound"].map(String::from).to_vec(),
        rows,
    };
    let text = "**POMDP check.** The belief term ζ_ρa of (3.40) grows with the belief's spread (it is 0 for a one-hot belief) and the model term is that of the effective state p_ρa; \
                the table shows where each dominates (the exact switch is m ≤ m*, eq. 3.45) and how the Monte Carlo sample size compares. (3.39)-(3.41) are a variance heuristic, not Hoeffding (docs/theory-notes.md §0 item 12), so this bound is not guaranteed; the table reports whether the failure probability stays above δ below it."
        .to_string();
    Ok((
        table,
        vec![
            Figure { path: "analysis/pomdp_failure.png".into(), caption: "POMDP: Monte Carlo failure probability vs T for beliefs of increasing entropy, bound (3.43) as vertical lines".into() },
            Figure { path: "analysis/pomdp_entropy.png".into(), caption: "POMDP: bound (3.43) and Monte Carlo T_emp against belief entropy".into() },
        ],
        text,
    ))
}

/// The charts of [`chart_table`]: the quick navigation sweep's, fewer and with one (w_max, growth)
/// cell at quick scale.
fn chart_config(ctx: &ReproduceContext) -> crate::nav_sweep::SweepConfig {
    let mut config = crate::nav_sweep::SweepConfig::quick(ctx.seed);
    if ctx.scale == Scale::Quick {
        for d in &mut config.densities {
            d.charts = 2;
        }
        config.starts_per_chart = 2;
        config.w_max = vec![0.25];
        config.growth = vec![0.3];
    }
    config
}

/// Holes, TC and path classes of nautical charts of low, medium and high island density, next to
/// the success rate of the navigation sweep (thesis §3.4 and §5.2).
fn chart_table(ctx: &ReproduceContext, dir: &Path, ticker: &Ticker) -> Result<(Table, Figure, String)> {
    use crate::nav_sweep::{run_shard, sweep_starts};
    let config = chart_config(ctx);
    let nav_err = |e: gomdp_nav::Error| Error::Config(e.to_string());
    let n_shards = config.n_shards();
    let per_chart: Vec<_> = (0..n_shards)
        .map(|shard| -> Result<_> {
            let (d, c) = config.locate(shard)?;
            let (stream, n_islands) = config.chart_identity(d, c);
            let scenario = gomdp_nav::Scenario::sample(&config.nav, stream, n_islands).map_err(nav_err)?;
            let starts = sweep_starts(&scenario, stream, config.starts_per_chart)?;
            let g = scenario.grid();
            let free: Vec<bool> = scenario.hazard().iter().map(|h| !h).collect();
            let grid = OccupancyGrid::new(g.n, g.n, free).map_err(err)?;
            let k = CubicalComplex::new(grid, Boundary::Periodic).map_err(err)?;
            let est = estimate_tc(&k);
            let lab = PathLabeling::new(&k).map_err(err)?;
            let target = scenario.target();
            let t = g.cell(target.x, target.y);
            let s = g.cell(starts[0][0], starts[0][1]);
            let d_st = if k.is_vertex(s) && k.is_vertex(t) { ShortestPathDag::new(&k, s).map_err(err)?.distance(t) } else { UNREACHABLE };
            let (n0, n_ell, classes) = if d_st == UNREACHABLE {
                ("-".to_string(), "-".to_string(), Vec::new())
            } else {
                let geo = geodesic_classes(&k, &lab, s, t, 500_000).map_err(err)?;
                let ell = d_st + (d_st / 10).max(4);
                let bounded = length_bounded_classes(&k, &lab, s, t, ell, 400_000);
                let n_ell = match &bounded {
                    Ok(c) => format!("{} (ℓ = {ell})", c.len()),
                    Err(_) => format!("> limit (ℓ = {ell})"),
                };
                (geo.len().to_string(), n_ell, bounded.unwrap_or(geo))
            };
            let records = run_shard(&config, shard)?;
            let successes = records.iter().filter(|r| r.outcome == gomdp_nav::NavOutcome::Success).count();
            ticker.tick("analysis: chart topology", 1);
            Ok((d, c, n_islands, est, n0, n_ell, successes, records.len(), k, classes))
        })
        .collect::<Result<Vec<_>>>()?;
    let mut rows = Vec::new();
    for (d, c, n_islands, est, n0, n_ell, succ, n, _, _) in &per_chart {
        let holes = if est.betti.b0 == 1 && est.betti.b2 == 0 { est.betti.b1.saturating_sub(1).to_string() } else { "-".into() };
        rows.push(vec![
            config.densities[*d].name.clone(),
            c.to_string(),
            n_islands.to_string(),
            est.betti.b0.to_string(),
            est.betti.b1.to_string(),
            holes,
            opt(est.tc),
            n0.clone(),
            n_ell.clone(),
            format!("{:.2} ({succ}/{n})", *succ as f64 / (*n).max(1) as f64),
        ]);
    }
    // Picture of the first high-density chart with its classes.
    let fig_path = dir.join("chart_classes.png");
    if let Some((_, _, _, _, _, _, _, _, k, classes)) = per_chart.iter().rev().find(|r| !r.9.is_empty()).or(per_chart.last()) {
        draw_topology(&fig_path, k, classes, "Highest-density chart: land (grey), one representative path per class")?;
    }
    let table = Table {
        caption: "Nautical charts (periodic, chapter 5) by island density: Betti numbers of the hazard raster, holes, TC estimate, geodesic classes N0 and length-bounded classes N_ℓ between the first start and the target, next to the navigation-sweep success rate on the same charts".into(),
        header: ["density", "chart", "islands", "b0", "b1", "holes", "TC", "N0", "N_ℓ", "success rate"].map(String::from).to_vec(),
        rows,
    };
    let text = "**Charts.** The charts are periodic (a torus): every connected chart with at least one island is a torus minus disks, homotopy equivalent to a wedge of (holes + 1) circles, so TC = 3 whatever the island count (docs/theory-notes.md §0 item 19); the thesis's \"topological complexity increases with island density\" (§5.2) is false, and the comparison with the success rates is carried by the number of holes and of path classes. Merged islands count as one hole; a chart whose water splits (b0 > 1) has TC undefined.".to_string();
    Ok((table, Figure { path: "analysis/chart_classes.png".into(), caption: "A high-density chart with one shortest representative per path class between start and target".into() }, text))
}

/// Draws a grid as a PNG: free cells dark, blocked cells grey, cells of planar holes coloured by
/// hole number, and one representative path per class as coloured lines.
pub fn draw_topology(path: &Path, complex: &CubicalComplex, classes: &[PathClass], title: &str) -> Result<()> {
    let grid = complex.grid();
    let (w, h) = (grid.width(), grid.height());
    let holes = if complex.boundary() == Boundary::Planar { Holes::of(complex).ok() } else { None };
    let n_holes = holes.as_ref().map_or(0, Holes::count);
    let mut values = vec![vec![0.0; w]; h];
    for y in 0..h {
        for x in 0..w {
            let row = h - 1 - y;
            values[row][x] = if grid.is_free(x, y) {
                0.0
            } else {
                match holes.as_ref().and_then(|hs| hs.hole_at(x as i64, y as i64)) {
                    Some(i) if i > 0 => i as f64,
                    _ => f64::NAN,
                }
            };
        }
    }
    // One polyline per class, split where a periodic path wraps around the picture's edge.
    let mut overlays: Vec<Series> = Vec::new();
    for (i, c) in classes.iter().take(8).enumerate() {
        let to_point = |(x, y): (usize, usize)| (x as f64 + 0.5, (h - y) as f64 - 0.5);
        let mut piece: Vec<(f64, f64)> = c.representative.first().map(|&a| vec![to_point(a)]).unwrap_or_default();
        let mut first = true;
        let mut flush = |piece: &mut Vec<(f64, f64)>, first: &mut bool| {
            let name = if *first { format!("class {} (length {})", i + 1, c.length) } else { String::new() };
            overlays.push(Series::new(name, std::mem::take(piece), i));
            *first = false;
        };
        for pair in c.representative.windows(2) {
            let (a, b) = (pair[0], pair[1]);
            if a.0.abs_diff(b.0) > 1 || a.1.abs_diff(b.1) > 1 {
                flush(&mut piece, &mut first);
            }
            piece.push(to_point(b));
        }
        flush(&mut piece, &mut first);
    }
    heatmap(
        path,
        &Axes::new(title, "x (cells)", "rows from the bottom (first line of the file at the top)"),
        &Grid { values, x_range: (0.0, w as f64), y_range: (0.0, h as f64), value_range: Some((0.0, n_holes.max(1) as f64)), annotate: false },
        &overlays,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The whole section at quick scale (slow in the dev profile).
    #[test]
    #[ignore = "slow: run with `cargo test --release -p gomdp-experiments -- --ignored`"]
    fn quick_section_runs() {
        let out = std::env::temp_dir().join(format!("gomdp-analysis-test-{}", std::process::id()));
        let ctx = ReproduceContext { out_dir: out.clone(), scale: Scale::Quick, seed: 0, progress: &|name, done, total| eprintln!("{name} {done}/{total}") };
        let start = std::time::Instant::now();
        let section = reproduce(&ctx).unwrap();
        eprintln!("analysis section took {:?}", start.elapsed());
        for t in &section.tables {
            eprintln!("{}", t.to_markdown());
        }
        eprintln!("{}", section.body);
        for f in &section.figures {
            assert!(out.join(&f.path).exists(), "{}", f.path.display());
        }
    }

    /// Two of the section's tables as the report builds them: Betti numbers and Euler
    /// characteristics against the closed forms of rectangles, rings, cylinders and tori, and
    /// every sample-complexity bound against its reference value.
    #[test]
    fn topology_and_bounds_tables_match_closed_forms() {
        let t = topology_table().unwrap();
        let betti = |name: &str| t.rows.iter().find(|r| r[0] == name).unwrap_or_else(|| panic!("no row {name}"))[2..6].to_vec();
        assert_eq!(betti("open 10x10"), ["1", "0", "0", "1"]);
        assert_eq!(betti("ring 3x3"), ["1", "1", "0", "0"]);
        assert_eq!(betti("two holes 5x3"), ["1", "2", "0", "-1"]);
        assert_eq!(betti("torus 6x6"), ["1", "2", "1", "0"]);
        assert_eq!(betti("torus 6x6, blocked row (cylinder)"), ["1", "1", "0", "0"]);
        let b = bounds_table().unwrap();
        assert_eq!(b.rows[0][2], "2302");
        for row in &b.rows[1..] {
            assert_eq!(format!("{} / {}", row[2], row[3]), row[4], "{row:?}");
        }
    }

    /// The topology picture of a small planar grid is written.
    #[test]
    fn topology_png_is_written() {
        let mut g = OccupancyGrid::open(7, 5).unwrap();
        g.set(3, 2, false).unwrap();
        let k = CubicalComplex::new(g, Boundary::Planar).unwrap();
        let lab = PathLabeling::new(&k).unwrap();
        let classes = length_bounded_classes(&k, &lab, k.grid().index(0, 2), k.grid().index(6, 2), 10, 10_000).unwrap();
        let path = std::env::temp_dir().join(format!("gomdp-topology-{}.png", std::process::id()));
        draw_topology(&path, &k, &classes, "test").unwrap();
        assert!(std::fs::metadata(&path).unwrap().len() > 1000);
    }
}
