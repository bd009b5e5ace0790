//! `gomdp nav`: nautical navigation of thesis chapter 5 — charts, single episodes of the
//! controlled-sensing policy, and the success / crash sweep of figure 5.4.

use std::path::PathBuf;

use anyhow::Context;
use clap::{Args, Subcommand, ValueEnum};
use indicatif::{ProgressBar, ProgressStyle};

use gomdp_experiments::nav::{plot_chart, plot_heatmaps};
use gomdp_nav::sweep::{ShardSelection, SweepConfig, read_finished, run_shards, summarize, summary_csv, sweep_starts, write_atomic};
use gomdp_nav::{CurrentModel, DiscRule, Interpolation, NavConfig, Navigator, NavigatorConfig, Scenario, Sea, ValueFunction, sail};

/// Subcommands of `gomdp nav`.
#[derive(Debug, Subcommand)]
pub enum NavCommand {
    /// Draw a chart with its currents and value function (figure 5.2).
    Chart(ChartArgs),
    /// Run one episode of the controlled-sensing policy and plot it (figure 5.5).
    Run(RunArgs),
    /// Sweep density x current x growth rate: rates, CSV and heatmaps (figure 5.4).
    Sweep(SweepArgs),
}

/// Parameter presets.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum Preset {
    /// The thesis: 96 movement actions, profiler cost 0.1.
    Thesis,
    /// The authors' published code: 80 movement actions, profiler cost 0.01.
    Paper,
}

impl Preset {
    fn config(self) -> NavConfig {
        match self {
            Preset::Thesis => NavConfig::thesis(),
            Preset::Paper => NavConfig::paper(),
        }
    }
}

/// Arguments of `gomdp nav chart`.
#[derive(Debug, Args)]
pub struct ChartArgs {
    /// Chart seed: the chart is a pure function of (SEED, N).
    #[arg(long, value_name = "SEED", default_value_t = 0)]
    seed: u64,
    /// Number of islands N.
    #[arg(long, value_name = "N", default_value_t = 12)]
    islands: usize,
    /// Maximum current w_max of the drawn current field.
    #[arg(long, value_name = "W", default_value_t = 0.5)]
    w_max: f64,
    /// Also solve and draw the value function with the true current (the oracle, ~2 s).
    #[arg(long)]
    oracle: bool,
    /// Parameter preset.
    #[arg(long, value_enum, value_name = "PRESET", default_value_t = Preset::Thesis)]
    preset: Preset,
    /// Directory for the PNGs.
    #[arg(long, value_name = "DIR", default_value = "out/nav")]
    out: PathBuf,
}

/// Arguments of `gomdp nav run`.
#[derive(Debug, Args)]
pub struct RunArgs {
    /// Chart seed: the chart is a pure function of (SEED, N).
    #[arg(long, value_name = "SEED", default_value_t = 0)]
    seed: u64,
    /// Number of islands N.
    #[arg(long, value_name = "N", default_value_t = 12)]
    islands: usize,
    /// Maximum current w_max.
    #[arg(long, value_name = "W", default_value_t = 0.3)]
    w_max: f64,
    /// Uncertainty growth rate (0 is plain DP on the W = 0 model).
    #[arg(long, value_name = "G", default_value_t = 0.5)]
    growth: f64,
    /// Which start of the chart (starts are drawn reproducibly from the seed).
    #[arg(long, value_name = "K", default_value_t = 0)]
    start: usize,
    /// Parameter preset.
    #[arg(long, value_enum, value_name = "PRESET", default_value_t = Preset::Thesis)]
    preset: Preset,
    /// Directory for the trajectory PNG.
    #[arg(long, value_name = "DIR", default_value = "out/nav")]
    out: PathBuf,
}

/// Island-density classes of `gomdp nav sweep`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum DensityArg {
    /// 1-5 islands.
    Low,
    /// 8-12 islands.
    Medium,
    /// 16-20 islands.
    High,
    /// All three.
    All,
}

/// Arguments of `gomdp nav sweep`.
#[derive(Debug, Args)]
pub struct SweepArgs {
    /// Island-density class to run.
    #[arg(long, value_enum, value_name = "DENSITY", default_value_t = DensityArg::All)]
    density: DensityArg,
    /// Run at thesis scale: 100 / 150 / 250 charts x 10 starts.
    ///
    /// Thesis scale: w_max over 0, 0.1, ..., 1 and growth over 0, 0.2, ..., 1 (330 000 episodes,
    /// estimated 45-50 minutes on 2 cores). Without it: 8 charts per class x 4 starts, w_max and
    /// growth over 0, 0.2, ..., 1 (3456 episodes, about 30 s on 2 cores).
    #[arg(long, alias = "full")]
    thesis_scale: bool,
    /// Run seed: charts, targets and starts derive from it.
    #[arg(long, value_name = "SEED", default_value_t = 0)]
    seed: u64,
    /// Output directory: config.json, shards/ (one record file per chart), summary.csv, heatmaps.
    #[arg(long, value_name = "DIR", default_value = "out/nav-sweep")]
    out: PathBuf,
    /// Keep the chart record files already in DIR/shards and run only the missing ones.
    ///
    /// The configuration in DIR/config.json must match the flags.
    #[arg(long)]
    resume: bool,
    /// Split the sweep over K independent workers (machines or processes sharing DIR).
    ///
    /// This worker runs the charts whose shard number is I modulo K (`--shard-index I`); the
    /// tables and heatmaps are written once every chart of the sweep is in DIR/shards, so the
    /// last worker to finish (or a later `--resume`) writes them.
    #[arg(long, value_name = "K", default_value_t = 1)]
    shard_count: usize,
    /// Which of the K workers this is, 0 <= I < K.
    #[arg(long, value_name = "I", default_value_t = 0)]
    shard_index: usize,
}

/// Runs a `gomdp nav` subcommand.
pub fn run(cmd: NavCommand) -> anyhow::Result<()> {
    match cmd {
        NavCommand::Chart(args) => run_chart(args),
        NavCommand::Run(args) => run_episode(args),
        NavCommand::Sweep(args) => run_sweep_cmd(args),
    }
}

fn run_chart(args: ChartArgs) -> anyhow::Result<()> {
    let config = args.preset.config();
    let scn = Scenario::sample(&config, args.seed, args.islands).context("building the chart")?;
    std::fs::create_dir_all(&args.out).with_context(|| format!("creating {}", args.out.display()))?;
    let path = args.out.join(format!("chart-{}-{}.png", args.seed, args.islands));
    let title = format!("chart seed {}, {} islands: V (W = 0), current w_max {}", args.seed, args.islands, args.w_max);
    plot_chart(&path, &scn, None, None, Some(args.w_max), &title)?;
    let t = scn.target();
    println!(
        "chart seed {} with {} islands: land {:.1} %, target ({:.3}, {:.3}) radius {}, value iteration {} sweeps",
        args.seed,
        args.islands,
        100.0 * scn.chart().land_fraction(config.grid),
        t.x,
        t.y,
        t.radius,
        scn.value().iterations()
    );
    println!("wrote {}", path.display());
    if args.oracle {
        let oracle = ValueFunction::solve(&config, scn.chart(), t, scn.grid(), scn.hazard(), CurrentModel::True { w_max: args.w_max })?;
        let path = args.out.join(format!("chart-{}-{}-oracle.png", args.seed, args.islands));
        plot_chart(&path, &scn, Some(&oracle), None, None, &format!("V with the true current, w_max {}", args.w_max))?;
        println!("wrote {}", path.display());
    }
    Ok(())
}

fn run_episode(args: RunArgs) -> anyhow::Result<()> {
    let config = args.preset.config();
    anyhow::ensure!(args.w_max.is_finite() && (0.0..=2.0).contains(&args.w_max), "w_max must be in [0, 2], got {}", args.w_max);
    anyhow::ensure!(args.growth.is_finite() && args.growth >= 0.0, "growth must be non-negative, got {}", args.growth);
    let scn = Scenario::sample(&config, args.seed, args.islands).context("building the chart")?;
    let start = sweep_starts(&scn, args.seed, args.start + 1)?[args.start];
    let nav = Navigator::new(
        &scn,
        NavigatorConfig { growth: args.growth, w_max: args.w_max, rule: DiscRule::standard(), interpolation: Interpolation::Bilinear },
    );
    let voyage = sail(&Sea::new(&scn, args.w_max), &nav, start);
    std::fs::create_dir_all(&args.out).with_context(|| format!("creating {}", args.out.display()))?;
    let path = args.out.join(format!("run-{}-{}-{}.png", args.seed, args.islands, args.start));
    let title = format!("growth {}, w_max {}: {} in {} moves", args.growth, args.w_max, voyage.outcome.label(), voyage.moves);
    plot_chart(&path, &scn, None, Some(&voyage), None, &title)?;
    println!(
        "{}: {} moves, {} GPS fixes, {} profiles, measurement cost {:.2} ({:.3} per move), return {:.3}",
        voyage.outcome.label(),
        voyage.moves,
        voyage.gps_fixes,
        voyage.profiles,
        voyage.measurement_cost,
        voyage.measurement_cost / voyage.moves.max(1) as f64,
        voyage.episodic_return
    );
    println!("start ({:.3}, {:.3}), target ({:.3}, {:.3})", start[0], start[1], scn.target().x, scn.target().y);
    println!("wrote {}", path.display());
    Ok(())
}

fn run_sweep_cmd(args: SweepArgs) -> anyhow::Result<()> {
    let mut config = if args.thesis_scale { SweepConfig::thesis(args.seed) } else { SweepConfig::standard(args.seed) };
    config = match args.density {
        DensityArg::All => config,
        DensityArg::Low => config.only_density("low")?,
        DensityArg::Medium => config.only_density("medium")?,
        DensityArg::High => config.only_density("high")?,
    };
    let selection = ShardSelection::new(args.shard_index, args.shard_count)?;
    let n_selected = (0..config.n_shards()).filter(|&s| selection.contains(s)).count();
    let bar = ProgressBar::new(n_selected as u64);
    bar.set_style(
        ProgressStyle::with_template("{elapsed_precise} [{bar:40}] {pos}/{len} charts, eta {eta}")
            .context("progress bar template")?
            .progress_chars("=> "),
    );
    let clock = std::time::Instant::now();
    let ran = run_shards(&config, &args.out, args.resume, selection, &|done, _| bar.set_position(done as u64))?;
    bar.finish();
    let elapsed = clock.elapsed().as_secs_f64();
    let per_chart = config.starts_per_chart * config.w_max.len() * config.growth.len();
    println!(
        "ran {ran} of the {n_selected} charts of shard {}/{} in {elapsed:.1} s ({:.2} s per chart, {} episodes each; load average {})",
        selection.index,
        selection.count,
        elapsed / ran.max(1) as f64,
        per_chart,
        load_average()
    );
    let (records, finished) = read_finished(&config, &args.out)?;
    if finished < config.n_shards() {
        println!(
            "{finished} of {} charts are finished in {}; the tables are written when all are (run the other shards, or --resume)",
            config.n_shards(),
            args.out.display()
        );
        return Ok(());
    }
    let cells = summarize(&config, &records);
    let csv = args.out.join("summary.csv");
    write_atomic(&csv, summary_csv(&cells).as_bytes())?;
    let figures = plot_heatmaps(&args.out, &config, &cells)?;
    println!("{} episodes over {} charts; rates per (density, w_max, growth) in {}", records.len(), config.n_shards(), csv.display());
    for d in &config.densities {
        let pick = |f: &dyn Fn(&gomdp_nav::sweep::CellSummary) -> bool, m: fn(&gomdp_nav::sweep::CellSummary) -> f64| {
            let sel: Vec<_> = cells.iter().filter(|c| c.density == d.name && f(c)).collect();
            sel.iter().map(|c| m(c)).sum::<f64>() / sel.len().max(1) as f64
        };
        println!(
            "{:>6}: success {:.2} at growth 0 -> {:.2} at growth > 0; crash {:.2} -> {:.2} (w_max > 0)",
            d.name,
            pick(&|c| c.w_max > 0.0 && c.growth == 0.0, |c| c.success),
            pick(&|c| c.w_max > 0.0 && c.growth > 0.0, |c| c.success),
            pick(&|c| c.w_max > 0.0 && c.growth == 0.0, |c| c.crash),
            pick(&|c| c.w_max > 0.0 && c.growth > 0.0, |c| c.crash),
        );
    }
    for f in figures {
        println!("wrote {}", f.display());
    }
    Ok(())
}

/// The 1, 5 and 15 minute load averages, or "unknown" where /proc/loadavg cannot be read.
fn load_average() -> String {
    std::fs::read_to_string("/proc/loadavg")
        .ok()
        .map(|s| s.split_whitespace().take(3).collect::<Vec<_>>().join(" "))
        .unwrap_or_else(|| "unknown".into())
}
