//! Thesis chapter 5: nautical navigation with controlled sensing — success, crash and timeout rates
//! over island density, maximum current and uncertainty growth rate (figure 5.4), an example
//! trajectory (figure 5.5) and a chart with its value functions (figure 5.2).

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use gomdp_nav::{CurrentModel, NavOutcome, Navigator, NavigatorConfig, Scenario, Sea, ValueFunction, Voyage, sail};

use crate::error::Result;
use crate::nav_sweep::{CellSummary, EpisodeRecord, SweepConfig, compare_densities, run_sweep, summarize, summary_csv, sweep_starts};
use crate::plot::{Axes, Grid, Series, heatmap, heatmap_per_cell};
use crate::report::{Figure, ReproduceContext, Scale, Section, Table, save};

/// Palette indices (see [`crate::plot::palette`]).
const GREEN: usize = 2;
const MAGENTA: usize = 3;
const ORANGE: usize = 4;
const SKY: usize = 5;
const BLACK: usize = 7;

/// Runs the chapter 5 sweep at the context's scale (resuming a stopped one) and writes its CSV,
/// heatmaps, an example trajectory and the chart figure under `out_dir/nav/`.
pub fn reproduce(ctx: &ReproduceContext) -> Result<Section> {
    let (config, scale) = match ctx.scale {
        Scale::Quick => (SweepConfig::quick(ctx.seed), "quick"),
        Scale::Thesis => (SweepConfig::thesis(ctx.seed), "thesis"),
    };
    section(ctx, &config, scale)
}

/// The section for any sweep `config`; its records go to `nav/sweep-<scale>-seed<seed>/`.
fn section(ctx: &ReproduceContext, config: &SweepConfig, scale: &str) -> Result<Section> {
    let dir = ctx.subdir("nav")?;
    let sweep_dir = dir.join(format!("sweep-{scale}-seed{}", ctx.seed));
    let started = std::time::Instant::now();
    let records = run_sweep(config, &sweep_dir, true, &|done, total| (ctx.progress)("nav sweep", done as u64, total as u64))?;
    let elapsed = started.elapsed().as_secs_f64();
    let cells = summarize(config, &records);
    let csv_path = dir.join("summary.csv");
    save(&csv_path, summary_csv(&cells).as_bytes())?;
    let mut section = Section { title: "Nautical navigation (chapter 5)".into(), ..Section::default() };
    for path in plot_heatmaps(&dir, config, &cells)? {
        let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
        section.figures.push(Figure { path: Path::new("nav").join(&name), caption: heatmap_caption(&name) });
    }
    for d in &config.densities {
        for (metric, pick) in [("success", pick_success as fn(&CellSummary) -> f64), ("crash", pick_crash)] {
            section.tables.push(rate_table(config, &cells, &d.name, metric, pick));
        }
    }
    // Figure 5.5: a trajectory on the first high-density chart at a moderate current.
    let example = example_voyages(config)?;
    for (name, scn, voyage, w_max, growth) in &example {
        let path = dir.join(format!("trajectory-{name}.png"));
        plot_chart(&path, scn, None, Some(voyage), None, &format!("growth {growth}, w_max {w_max}: {}", voyage.outcome.label()))?;
        section.figures.push(Figure {
            path: Path::new("nav").join(path.file_name().unwrap_or_default()),
            caption: format!(
                "Figure 5.5 analogue: growth rate {growth}, w_max {w_max}, {} islands: {} after {} moves, {} GPS fixes, {} profiles. Black: true path; magenta: estimated path and uncertainty discs; orange: GPS fixes; green: target; background: W = 0 value function.",
                scn.chart().islands().len(), voyage.outcome.label(), voyage.moves, voyage.gps_fixes, voyage.profiles
            ),
        });
    }
    // Figure 5.2: the value function without and with the true current (the oracle).
    if let Some((_, scn, _, w_max, _)) = example.first() {
        let oracle = ValueFunction::solve(scn.config(), scn.chart(), scn.target(), scn.grid(), scn.hazard(), CurrentModel::True { w_max: *w_max })?;
        let p_still = dir.join("value-still.png");
        plot_chart(&p_still, scn, Some(scn.value()), None, Some(*w_max), "V with W = 0 (agent's knowledge); arrows: true current")?;
        let p_true = dir.join("value-true-current.png");
        plot_chart(&p_true, scn, Some(&oracle), None, None, &format!("V with the true current, w_max {w_max} (oracle)"))?;
        section.figures.push(Figure { path: Path::new("nav").join("value-still.png"), caption: "Figure 5.2(b, e) analogue: converged value function for W = 0 (eq. 5.2, Algorithm 8.6, gamma 0.9, 152 x 152 grid) with the true current as sky-blue arrows; grey is land.".into() });
        section.figures.push(Figure { path: Path::new("nav").join("value-true-current.png"), caption: format!("Figure 5.2(f) analogue: the same chart's value function when the true current (w_max {w_max}) is known.") });
    }
    section.body = body(config, &cells, &records, elapsed, &csv_path);
    Ok(section)
}

fn pick_success(c: &CellSummary) -> f64 {
    c.success
}

fn pick_crash(c: &CellSummary) -> f64 {
    c.crash
}

fn heatmap_caption(name: &str) -> String {
    let stem = name.trim_end_matches(".png");
    let mut parts = stem.splitn(2, '-');
    let metric = parts.next().unwrap_or_default();
    let density = parts.next().unwrap_or_default();
    let panel = match (metric, density) {
        ("success", "low") => "(a)",
        ("success", "medium") => "(b)",
        ("success", "high") => "(c)",
        ("crash", "low") => "(d)",
        ("crash", "medium") => "(e)",
        ("crash", "high") => "(f)",
        _ => "",
    };
    format!("Figure 5.4{panel} analogue: {metric} rate over maximum current (x) and uncertainty growth rate (y), {density} island density.")
}

fn rate_table(config: &SweepConfig, cells: &[CellSummary], density: &str, metric: &str, pick: fn(&CellSummary) -> f64) -> Table {
    let mut header = vec!["growth \\ w_max".to_owned()];
    header.extend(config.w_max.iter().map(|w| format!("{w:.2}")));
    let rows = config
        .growth
        .iter()
        .map(|&g| {
            let mut row = vec![format!("{g:.2}")];
            for &w in &config.w_max {
                let v = cells.iter().find(|c| c.density == density && c.w_max == w && c.growth == g).map_or(f64::NAN, pick);
                row.push(format!("{v:.2}"));
            }
            row
        })
        .collect();
    Table { caption: format!("{metric} rate, {density} island density (figure 5.4)"), header, rows }
}

/// One heatmap per (metric, density): success and crash rate over w_max (x) and growth (y).
pub fn plot_heatmaps(dir: &Path, config: &SweepConfig, cells: &[CellSummary]) -> Result<Vec<PathBuf>> {
    let mut out = Vec::new();
    let span = |v: &[f64]| {
        let (lo, hi) = (v.first().copied().unwrap_or(0.0), v.last().copied().unwrap_or(1.0));
        let half = if v.len() > 1 { 0.5 * (hi - lo) / (v.len() - 1) as f64 } else { 0.5 };
        (lo - half, hi + half)
    };
    for (metric, pick) in [("success", pick_success as fn(&CellSummary) -> f64), ("crash", pick_crash)] {
        for d in &config.densities {
            let values = config
                .growth
                .iter()
                .map(|&g| {
                    config
                        .w_max
                        .iter()
                        .map(|&w| cells.iter().find(|c| c.density == d.name && c.w_max == w && c.growth == g).map_or(f64::NAN, pick))
                        .collect()
                })
                .collect();
            let grid = Grid { values, x_range: span(&config.w_max), y_range: span(&config.growth), value_range: Some((0.0, 1.0)), annotate: config.w_max.len() <= 11 };
            let path = dir.join(format!("{metric}-{}.png", d.name));
            let axes = Axes::new(format!("{metric} rate, {} density ({}-{} islands)", d.name, d.islands.0, d.islands.1), "maximum current w_max", "uncertainty growth rate");
            heatmap_per_cell(&path, &axes, &grid, &[])?;
            out.push(path);
        }
    }
    Ok(out)
}

type Example = (&'static str, Scenario, Voyage, f64, f64);

/// The figure 5.5 episodes: the first high-density chart's first start at a moderate current,
/// with growth 0 (plain DP) and the middle non-zero growth rate of the sweep.
fn example_voyages(config: &SweepConfig) -> Result<Vec<Example>> {
    let d = config.densities.iter().position(|d| d.name == "high").unwrap_or(0);
    if config.densities.is_empty() {
        return Ok(Vec::new());
    }
    let (stream, n_islands) = config.chart_identity(d, 0);
    let w_max = config.w_max.iter().copied().filter(|w| *w > 0.0).fold(f64::NAN, |a, w| if a.is_nan() { w } else { a.min(w) });
    let w_max = if w_max.is_nan() { 0.0 } else { w_max.max(0.25) };
    let growths: Vec<f64> = config.growth.iter().copied().filter(|g| *g > 0.0).collect();
    let growth = growths.get(growths.len() / 2).copied().unwrap_or(0.5);
    let mut out = Vec::new();
    for (name, g) in [("growth-zero", 0.0), ("growth-nonzero", growth)] {
        let scn = Scenario::sample(&config.nav, stream, n_islands)?;
        let start = sweep_starts(&scn, stream, 1)?[0];
        let voyage = {
            let nav = Navigator::new(&scn, NavigatorConfig { growth: g, w_max, rule: config.rule, interpolation: config.interpolation });
            sail(&Sea::new(&scn, w_max), &nav, start)
        };
        out.push((name, scn, voyage, w_max, g));
    }
    Ok(out)
}

/// Draws a chart: the value function `value` (the scenario's W = 0 one when `None`) with land
/// grey, the target, optionally the current field for `currents = Some(w_max)` (sky-blue
/// segments of length proportional to |W|, from a dot at the sample point), and optionally a
/// voyage (true path, estimated path, uncertainty discs, GPS fixes) — figures 5.2 and 5.5.
pub fn plot_chart(
    path: &Path,
    scn: &Scenario,
    value: Option<&ValueFunction>,
    voyage: Option<&Voyage>,
    currents: Option<f64>,
    title: &str,
) -> Result<()> {
    let grid = scn.grid();
    let v = value.unwrap_or(scn.value());
    let values: Vec<Vec<f64>> = (0..grid.n)
        .map(|iy| {
            (0..grid.n)
                .map(|ix| {
                    let c = iy * grid.n + ix;
                    if scn.hazard()[c] { f64::NAN } else { v.values()[c].max(-1.0) }
                })
                .collect()
        })
        .collect();
    let size = scn.chart().size();
    let g = Grid { values, x_range: (0.0, size), y_range: (0.0, size), value_range: Some((0.0, 1.0)), annotate: false };
    let t = scn.target();
    let mut overlays = vec![Series::new("target", circle([t.x, t.y], t.radius, size), GREEN)];
    if let Some(w_max) = currents {
        let sea = Sea::new(scn, w_max);
        let mut scratch = Vec::new();
        let n = 24;
        let step = size / n as f64;
        let scale = if w_max > 0.0 { 0.9 * step / w_max } else { 0.0 };
        for i in 0..n {
            for j in 0..n {
                let p = [(i as f64 + 0.5) * step, (j as f64 + 0.5) * step];
                let w = sea.current(p, &mut scratch);
                if w[0] != 0.0 || w[1] != 0.0 {
                    let tip = (p[0] + scale * w[0], p[1] + scale * w[1]);
                    overlays.push(Series::new("", vec![(p[0], p[1]), tip, (f64::NAN, f64::NAN)], SKY));
                    overlays.push(Series::new("", circle(p, 0.03, size), SKY));
                }
            }
        }
    }
    if let Some(voyage) = voyage {
        let mut truth: Vec<[f64; 2]> = voyage.waypoints.iter().map(|w| w.position).collect();
        truth.push(voyage.end);
        let mut est: Vec<[f64; 2]> = voyage.waypoints.iter().map(|w| w.estimate).collect();
        est.push(voyage.end_estimate);
        overlays.push(Series::new("estimate", wrapped_path(&est, size), MAGENTA));
        for w in &voyage.waypoints {
            if w.sigma_p > 0.0 {
                overlays.push(Series::new("", circle(w.estimate, w.sigma_p, size), MAGENTA));
            }
            if w.gps {
                overlays.push(Series::new("", circle(w.position, 0.12, size), ORANGE));
            }
        }
        overlays.push(Series::new("true path", wrapped_path(&truth, size), BLACK));
        if let Some(first) = truth.first() {
            overlays.push(Series::new("start", circle(*first, 0.15, size), SKY));
        }
    }
    heatmap(path, &Axes::new(title, "x", "y"), &g, &overlays)
}

/// A polyline of unwrapped points drawn on the periodic chart: wrapped into [0, size), broken
/// (NaN) where it crosses an edge.
fn wrapped_path(points: &[[f64; 2]], size: f64) -> Vec<(f64, f64)> {
    let mut out = Vec::new();
    for pair in points.windows(2) {
        let (q, p) = (pair[0], pair[1]);
        let (wx, wy) = (gomdp_nav::wrap(q[0], size), gomdp_nav::wrap(q[1], size));
        // The shortest displacement on the torus (a GPS fix may re-wrap the estimate).
        let (ex, ey) = (wx + gomdp_nav::torus_delta(q[0], p[0], size), wy + gomdp_nav::torus_delta(q[1], p[1], size));
        out.push((wx, wy));
        out.push((ex.clamp(0.0, size), ey.clamp(0.0, size)));
        out.push((f64::NAN, f64::NAN));
    }
    out
}

/// A circle of radius `r` around `c`, wrapped onto the chart (broken where it crosses an edge).
fn circle(c: [f64; 2], r: f64, size: f64) -> Vec<(f64, f64)> {
    let (cx, cy) = (gomdp_nav::wrap(c[0], size), gomdp_nav::wrap(c[1], size));
    let mut out = Vec::new();
    for k in 0..=48 {
        let phi = 2.0 * std::f64::consts::PI * f64::from(k) / 48.0;
        let (x, y) = (cx + r * phi.cos(), cy + r * phi.sin());
        if (0.0..size).contains(&x) && (0.0..size).contains(&y) {
            out.push((x, y));
        } else {
            out.push((f64::NAN, f64::NAN));
        }
    }
    out
}

fn mean(cells: &[CellSummary], f: impl Fn(&CellSummary) -> bool, pick: fn(&CellSummary) -> f64) -> f64 {
    let sel: Vec<&CellSummary> = cells.iter().filter(|c| f(c)).collect();
    if sel.is_empty() { f64::NAN } else { sel.iter().map(|c| pick(c)).sum::<f64>() / sel.len() as f64 }
}

fn body(config: &SweepConfig, cells: &[CellSummary], records: &[EpisodeRecord], elapsed: f64, csv: &Path) -> String {
    let n = records.len();
    let mut s = String::new();
    let _ = writeln!(
        s,
        "{n} episodes: {} charts ({}) x {} starts x {} maximum currents x {} growth rates, thesis settings (96 movement actions, GPS 0.45, profiler 0.1, 25 moves, gamma 0.9, 152 x 152 grid); {elapsed:.1} s on this machine. Rates per cell are in `{}`.\n",
        config.n_shards(),
        config.densities.iter().map(|d| format!("{} {}: {}-{} islands", d.charts, d.name, d.islands.0, d.islands.1)).collect::<Vec<_>>().join(", "),
        config.starts_per_chart,
        config.w_max.len(),
        config.growth.len(),
        csv.file_name().map(|f| f.to_string_lossy().into_owned()).unwrap_or_default(),
    );
    let zero = mean(cells, |c| c.w_max == 0.0, pick_success);
    let _ = writeln!(s, "- w_max = 0: success {:.0} % (thesis: 100 % for every growth rate and density).", 100.0 * zero);
    let s0 = mean(cells, |c| c.w_max > 0.0 && c.growth == 0.0, pick_success);
    let s1 = mean(cells, |c| c.w_max > 0.0 && c.growth > 0.0, pick_success);
    let c0 = mean(cells, |c| c.w_max > 0.0 && c.growth == 0.0, pick_crash);
    let c1 = mean(cells, |c| c.w_max > 0.0 && c.growth > 0.0, pick_crash);
    let _ = writeln!(s, "- w_max > 0, growth 0 (plain DP) vs growth > 0: success {:.2} -> {:.2}, crash {:.2} -> {:.2} (thesis §5.6: success on average doubled, crashes brought to or near zero).", s0, s1, c0, c1);
    for d in &config.densities {
        let cr = mean(cells, |c| c.density == d.name && c.w_max > 0.0 && c.growth == 0.0, pick_crash);
        let su = mean(cells, |c| c.density == d.name && c.w_max > 0.0 && c.growth > 0.0, pick_success);
        let _ = writeln!(s, "- {} density: crash rate at growth 0 {:.2}; success at growth > 0 {:.2}.", d.name, cr, su);
    }
    for &g in &config.growth {
        let cost = mean(cells, |c| c.w_max > 0.0 && c.growth == g, |c| c.measurement_cost);
        let _ = write!(s, "{}growth {g:.2}: {cost:.2}", if g == config.growth[0] { "- Measurement cost per action (thesis: ~0.2 / 0.3 / 0.45 for growth < 0.25 / 0.25-0.45 / > 0.45): " } else { ", " });
    }
    let _ = writeln!(s, ".\n");
    if config.densities.iter().any(|d| d.name == "low") && config.densities.iter().any(|d| d.name == "high") {
        let moving = |r: &EpisodeRecord| r.w_max > 0.0;
        for outcome in [NavOutcome::Success, NavOutcome::Crash] {
            let d = compare_densities(records, "low", "high", outcome, &moving);
            let (lo, hi) = d.interval(1.96);
            let verdict = if lo > 0.0 {
                "lower on dense charts"
            } else if hi < 0.0 {
                "higher on dense charts"
            } else {
                "not resolved at this scale"
            };
            let _ = writeln!(
                s,
                "- {} rate over w_max > 0, low vs high density, charts as units: {:.3} vs {:.3}, difference {:+.3} (95 % interval [{lo:+.3}, {hi:+.3}], {} + {} charts): {verdict}.",
                outcome.label(),
                d.first,
                d.second,
                d.difference,
                d.charts.0,
                d.charts.1
            );
        }
    }
    let _ = writeln!(s, "\nThe thesis's fall of success with island density needs about 20 charts per class to resolve (per-chart success rates vary by about 0.12); at thesis scale it is clear (docs/nav.md). See docs/nav.md for every choice made where the thesis is silent.");
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use gomdp_nav::{DiscRule, Interpolation, NavConfig};

    #[test]
    fn chart_and_heatmap_figures_are_written() {
        let dir = std::env::temp_dir().join(format!("gomdp-nav-figures-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let mut nav = NavConfig::thesis();
        nav.grid = 60;
        let scn = Scenario::sample(&nav, 1, 6).unwrap();
        let start = sweep_starts(&scn, 1, 1).unwrap()[0];
        let navigator = Navigator::new(&scn, NavigatorConfig { growth: 0.4, w_max: 0.3, rule: DiscRule::standard(), interpolation: Interpolation::Bilinear });
        let voyage = sail(&Sea::new(&scn, 0.3), &navigator, start);
        let path = dir.join("trajectory.png");
        plot_chart(&path, &scn, None, Some(&voyage), Some(0.3), "test").unwrap();
        assert!(std::fs::metadata(&path).unwrap().len() > 1000);
        let mut config = SweepConfig::quick(0);
        config.nav = nav;
        let mut cells = Vec::new();
        for d in &config.densities {
            for &w_max in &config.w_max {
                for &growth in &config.growth {
                    cells.push(CellSummary { density: d.name.clone(), w_max, growth, episodes: 1, success: w_max, crash: growth, timeout: 0.0, measurement_cost: 0.0 });
                }
            }
        }
        let figures = plot_heatmaps(&dir, &config, &cells).unwrap();
        assert_eq!(figures.len(), 6);
        assert!(figures.iter().all(|f| std::fs::metadata(f).unwrap().len() > 1000));
        let _ = std::fs::remove_dir_all(&dir);
    }

    /// The section end to end on a tiny sweep (one chart per class, a coarse grid): every table
    /// and figure it lists is written, the rates are rates, and still water is always crossed.
    #[test]
    fn a_tiny_section_writes_every_table_and_figure() {
        let dir = std::env::temp_dir().join(format!("gomdp-nav-tiny-section-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let mut config = SweepConfig::quick(0);
        config.nav.grid = 60;
        config.densities.iter_mut().for_each(|d| d.charts = 1);
        config.starts_per_chart = 2;
        config.w_max = vec![0.0, 0.5];
        config.growth = vec![0.0, 0.6];
        let ctx = ReproduceContext { out_dir: dir.clone(), scale: Scale::Quick, seed: 0, progress: &|_, _, _| {} };
        let section = section(&ctx, &config, "tiny").unwrap();
        assert_eq!(section.tables.len(), 6);
        for table in &section.tables {
            assert_eq!(table.rows.len(), 2);
            for row in &table.rows {
                assert!(row[1..].iter().all(|v| (0.0..=1.0).contains(&v.parse::<f64>().unwrap())), "{row:?}");
            }
        }
        // w_max = 0 (column 1) is still water: every episode succeeds, none crashes.
        for (table, want) in section.tables.iter().zip(["1.00", "0.00"].iter().cycle()) {
            assert!(table.rows.iter().all(|row| row[1] == *want), "{}: {:?}", table.caption, table.rows);
        }
        assert!(section.figures.len() >= 8);
        for figure in &section.figures {
            assert!(dir.join(&figure.path).is_file(), "{} missing", figure.path.display());
        }
        let csv = std::fs::read_to_string(dir.join("nav/summary.csv")).unwrap();
        assert_eq!(csv.lines().count(), 1 + 3 * 2 * 2);
        let _ = std::fs::remove_dir_all(&dir);
    }

    /// The whole quick-scale section (about 10 s in release, far longer at the tests' opt-level 1).
    #[test]
    #[ignore = "slow: run with `cargo test --release -p gomdp-experiments -- --ignored`"]
    fn quick_reproduce_writes_its_section() {
        let dir = std::env::temp_dir().join(format!("gomdp-nav-reproduce-{}", std::process::id()));
        let ctx = ReproduceContext { out_dir: dir.clone(), scale: Scale::Quick, seed: 0, progress: &|_, _, _| {} };
        let section = reproduce(&ctx).unwrap();
        assert_eq!(section.tables.len(), 6);
        assert!(section.figures.len() >= 8);
        assert!(dir.join("nav/summary.csv").exists());
        for outcome in ["success", "crash"] {
            assert!(section.body.contains(&format!("- {outcome} rate over w_max > 0, low vs high density, charts as units")), "{}", section.body);
        }
        let _ = std::fs::remove_dir_all(&dir);
    }
}
