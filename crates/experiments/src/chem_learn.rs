//! Chapter 6 in the report, learning part: deep RL on the ChemGymRL benches (thesis §6.4-6.6).
//!
//! The reaction benches (Wurtz RxN, Fictitious RxN) run PPO, A2C, SAC and TD3; the extraction and
//! distillation benches (Wurtz ExT, Wurtz DiT) run PPO, PPO-XL, A2C and DQN. At thesis scale
//! (§6.4): SB3's defaults, 10 environments, 256 steps per environment between updates, 1M steps
//! per run, 10 runs per algorithm on RxN and 30 on ExT and DiT. PPO-XL is PPO with 40
//! environments (the thesis gives no count; four times PPO's) and 2M steps. Every run's final
//! greedy policy is evaluated on fixed reset seeds, on which the original's heuristic and the
//! original's random actions are played too, so each comparison is over the same episodes.
//!
//! The section draws the radar charts of returns relative to the heuristic per target
//! (figures 6.5, 6.7), learning curves with the spread over runs shaded (6.6, 6.8, 6.10, 6.12), the
//! average action per step of the best policies (6.9) and their best action sequences (6.11,
//! 6.13), and states with numbers whether each of the thesis's findings holds.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use gomdp_agents::Preset;
use gomdp_chem::DataSet;
use gomdp_core::derive_seed;

use crate::chem::heuristic_episode;
use crate::chem_lab::{EpisodePolicy, LabBench, Recording, play_episode};
use crate::error::Result;
use crate::learn::{Algo, EvalEpisode, RunRecord, RunSpec, ShardSelection, aggregate, read_record, run_specs};
use crate::plot::{ActionStrip, Axes, Series, action_strips};
use crate::plot_learn::{Band, RadarSeries, band_plot, panel_lines, radar_chart};
use crate::report::{Figure, ReproduceContext, Scale, Section, Table};

/// Environments of PPO-XL (the thesis gives none; four times PPO's 10).
pub const PPO_XL_ENVS: usize = 40;

/// A bench of the chapter 6 experiments.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Bench {
    /// GenWurtzReact-v2.
    WurtzReact,
    /// FictReact-v2.
    FictReact,
    /// GenWurtzExtract-v2.
    WurtzExtract,
    /// GenWurtzDistill-v2.
    WurtzDistill,
}

/// Every bench, in report order.
pub const BENCHES: [Bench; 4] = [Bench::WurtzReact, Bench::FictReact, Bench::WurtzExtract, Bench::WurtzDistill];

impl Bench {
    /// Registered id.
    #[must_use]
    pub fn id(self) -> &'static str {
        match self {
            Bench::WurtzReact => "gomdp/GenWurtzReact-v2",
            Bench::FictReact => "gomdp/FictReact-v2",
            Bench::WurtzExtract => "gomdp/GenWurtzExtract-v2",
            Bench::WurtzDistill => "gomdp/GenWurtzDistill-v2",
        }
    }

    /// The thesis's name.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Bench::WurtzReact => "Wurtz RxN",
            Bench::FictReact => "Fictitious RxN",
            Bench::WurtzExtract => "Wurtz ExT",
            Bench::WurtzDistill => "Wurtz DiT",
        }
    }

    fn file(self) -> &'static str {
        match self {
            Bench::WurtzReact => "wurtz_rxn",
            Bench::FictReact => "fict_rxn",
            Bench::WurtzExtract => "wurtz_ext",
            Bench::WurtzDistill => "wurtz_dit",
        }
    }

    /// The algorithms the thesis ran on it.
    #[must_use]
    pub fn algos(self) -> &'static [Algo] {
        match self {
            Bench::WurtzReact | Bench::FictReact => &[Algo::Ppo, Algo::A2c, Algo::Sac, Algo::Td3],
            Bench::WurtzExtract | Bench::WurtzDistill => &[Algo::Ppo, Algo::PpoXl, Algo::A2c, Algo::Dqn],
        }
    }

    fn is_reaction(self) -> bool {
        matches!(self, Bench::WurtzReact | Bench::FictReact)
    }

    fn lab(self) -> Option<LabBench> {
        match self {
            Bench::WurtzExtract => Some(LabBench::WurtzExtract),
            Bench::WurtzDistill => Some(LabBench::WurtzDistill),
            _ => None,
        }
    }

    /// The thesis's runs per algorithm.
    #[must_use]
    pub fn thesis_runs(self) -> usize {
        if self.is_reaction() { 10 } else { 30 }
    }

    /// Reset seeds of the evaluation episodes: one seed per target (the reaction benches draw
    /// the target from the seed) and then 0, 1, ... up to `n` seeds in all.
    fn eval_seeds(self, n: usize) -> Vec<u64> {
        let mut seeds: Vec<u64> = match self {
            Bench::WurtzReact => crate::chem::WURTZ_REFERENCE.iter().map(|r| r.0).collect(),
            Bench::FictReact => crate::chem::FICT_REFERENCE.iter().map(|r| r.0).collect(),
            _ => Vec::new(),
        };
        let mut k = 0;
        while seeds.len() < n {
            if !seeds.contains(&k) {
                seeds.push(k);
            }
            k += 1;
        }
        seeds
    }

    /// Labels of the action components (reaction benches: temperature and one pour per reagent).
    fn action_labels(self, dim: usize) -> Vec<String> {
        let named: Vec<String> = match self {
            Bench::WurtzReact => ["temperature", "1-chlorohexane", "2-chlorohexane", "3-chlorohexane", "Na"].map(String::from).to_vec(),
            Bench::FictReact => ["temperature", "A", "B", "C", "D"].map(String::from).to_vec(),
            _ => Vec::new(),
        };
        (0..dim).map(|k| named.get(k).cloned().unwrap_or_else(|| format!("action {k}"))).collect()
    }
}

/// The sizes of one scale.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Plan {
    /// Steps per run (PPO-XL: twice).
    pub steps: u64,
    /// Environments (PPO-XL: [`PPO_XL_ENVS`] at thesis scale, four times this at quick scale).
    pub num_envs: usize,
    /// Steps per environment between updates.
    pub num_steps: usize,
    /// Runs per algorithm; `None`: the thesis's count per bench.
    pub runs: Option<usize>,
    /// Evaluation episodes per run.
    pub eval_episodes: usize,
    /// Updates in the learning curves' trailing window.
    pub window: usize,
}

impl Plan {
    /// The plan of `scale`.
    #[must_use]
    pub fn of(scale: Scale) -> Self {
        match scale {
            Scale::Quick => Plan { steps: 4096, num_envs: 4, num_steps: 64, runs: Some(1), eval_episodes: 12, window: 4 },
            Scale::Thesis => Plan { steps: 1_000_000, num_envs: 10, num_steps: 256, runs: None, eval_episodes: 100, window: 4 },
        }
    }
}

/// Every run of the section at `plan`, in a fixed order (the shard order): bench, algorithm, run.
#[must_use]
pub fn specs(plan: &Plan, scale: Scale, seed: u64) -> Vec<RunSpec> {
    let mut out = Vec::new();
    for (b, bench) in BENCHES.iter().enumerate() {
        for (a, &algo) in bench.algos().iter().enumerate() {
            let runs = plan.runs.unwrap_or(bench.thesis_runs());
            for k in 0..runs {
                let xl = algo == Algo::PpoXl;
                let num_envs = match (xl, scale) {
                    (true, Scale::Thesis) => PPO_XL_ENVS,
                    (true, Scale::Quick) => 4 * plan.num_envs,
                    (false, _) => plan.num_envs,
                };
                out.push(RunSpec {
                    env_id: bench.id().into(),
                    env_options: serde_json::Value::Null,
                    algo,
                    // The thesis's DQN exploration (1.0 -> 0.01 over 30k steps) is the `thesis` preset.
                    preset: if algo == Algo::Dqn { Preset::Thesis } else { Preset::Sb3 },
                    seed: derive_seed(seed, ((b as u64) << 32) | ((a as u64) << 16) | k as u64),
                    steps: match (algo, scale) {
                        (Algo::PpoXl, _) => 2 * plan.steps,
                        // A gradient step per environment step: the quick scale gives them a quarter.
                        (Algo::Sac | Algo::Td3, Scale::Quick) => plan.steps / 4,
                        _ => plan.steps,
                    },
                    num_envs,
                    num_steps: plan.num_steps,
                    // SB3's networks: 256 x 256 for SAC and TD3, 64 x 64 for the others.
                    hidden: if matches!((algo, scale), (Algo::Sac | Algo::Td3, Scale::Thesis)) { vec![256, 256] } else { vec![64, 64] },
                    eval_seeds: bench.eval_seeds(plan.eval_episodes),
                    eval_every: None,
                });
            }
        }
    }
    out
}

/// Mean return per target (and `salt`/`no salt` on the distillation bench) over `episodes`.
#[must_use]
pub fn per_target(episodes: &[EvalEpisode]) -> BTreeMap<String, f64> {
    let mut sums: BTreeMap<String, (f64, usize)> = BTreeMap::new();
    for e in episodes {
        let key = e.target.clone().unwrap_or_else(|| "-".into());
        let entry = sums.entry(key).or_insert((0.0, 0));
        entry.0 += e.episodic_return;
        entry.1 += 1;
    }
    sums.into_iter().map(|(k, (s, n))| (k, s / n as f64)).collect()
}

fn mean(x: &[f64]) -> f64 {
    x.iter().sum::<f64>() / x.len().max(1) as f64
}

/// The heuristic's and the random policy's episodes on the evaluation seeds.
struct Baselines {
    heuristic: Vec<EvalEpisode>,
    random: Vec<EvalEpisode>,
}

fn baselines(bench: Bench, seeds: &[u64], seed: u64) -> Result<Baselines> {
    let mut heuristic = Vec::new();
    let mut random = Vec::new();
    let episode = |seed: u64, target: String, salt: Option<bool>, ret: f64, actions: Vec<Vec<f32>>| EvalEpisode {
        seed,
        target: Some(target),
        salt,
        episodic_return: ret,
        actions,
        final_info: BTreeMap::new(),
    };
    for &s in seeds {
        if let Some(lab) = bench.lab() {
            let mut env = lab.build(DataSet::ChemGymRL)?;
            let h = play_episode(&mut env, lab, s, &mut EpisodePolicy::Heuristic(3), Recording::Returns)?;
            let salt = (bench == Bench::WurtzDistill).then_some(h.salt);
            heuristic.push(episode(s, h.target.clone(), salt, h.episodic_return, h.actions.iter().map(|&a| vec![a as f32]).collect()));
            let r = play_episode(&mut env, lab, s, &mut EpisodePolicy::OriginalRandom, Recording::Returns)?;
            random.push(episode(s, r.target.clone(), salt, r.episodic_return, r.actions.iter().map(|&a| vec![a as f32]).collect()));
        } else {
            let h = heuristic_episode(bench.id().strip_prefix("gomdp/").unwrap_or(bench.id()), DataSet::ChemGymRL, s)?;
            heuristic.push(episode(s, h.target.clone(), None, h.episodic_return, h.actions.clone()));
        }
    }
    if bench.is_reaction() {
        let id = bench.id().strip_prefix("gomdp/").unwrap_or(bench.id());
        for &s in seeds {
            let (ret, _) = crate::chem::mean_return(id, DataSet::ChemGymRL, s..s + 1, Some(seed))?;
            let target = heuristic.iter().find(|e| e.seed == s).and_then(|e| e.target.clone()).unwrap_or_default();
            random.push(episode(s, target, None, ret, Vec::new()));
        }
    }
    Ok(Baselines { heuristic, random })
}

/// The finished runs of one (bench, algorithm).
struct AlgoRuns<'a> {
    algo: Algo,
    records: Vec<&'a RunRecord>,
    expected: usize,
}

impl AlgoRuns<'_> {
    fn final_means(&self) -> Vec<f64> {
        self.records.iter().filter_map(|r| r.final_eval()).map(crate::learn::EvalPoint::mean_return).collect()
    }

    fn best(&self) -> Option<&RunRecord> {
        self.records
            .iter()
            .copied()
            .filter(|r| r.final_eval().is_some())
            .max_by(|a, b| a.final_eval().map(crate::learn::EvalPoint::mean_return).partial_cmp(&b.final_eval().map(crate::learn::EvalPoint::mean_return)).unwrap_or(std::cmp::Ordering::Equal))
    }
}

/// Relative return per target of `episodes` against the heuristic's per-target means.
fn relative(episodes: &[EvalEpisode], heuristic: &BTreeMap<String, f64>, targets: &[String]) -> Vec<f64> {
    let ours = per_target(episodes);
    targets
        .iter()
        .map(|t| match (ours.get(t), heuristic.get(t)) {
            (Some(o), Some(h)) if h.abs() > 1e-12 => o / h,
            _ => f64::NAN,
        })
        .collect()
}

fn fmt_opt(x: Option<f64>) -> String {
    x.map_or_else(|| "-".into(), |v| format!("{v:.4}"))
}

/// Runs the section (`chem-learn`) at the plan of `ctx.scale`.
pub fn reproduce(ctx: &ReproduceContext) -> Result<Section> {
    reproduce_with(ctx, &Plan::of(ctx.scale))
}

/// Runs the section with the sizes of `plan`.
pub fn reproduce_with(ctx: &ReproduceContext, plan: &Plan) -> Result<Section> {
    let plan = *plan;
    let dir = ctx.subdir("chem-learn")?;
    let rel = |p: &Path| PathBuf::from("chem-learn").join(p.file_name().unwrap_or_default());
    let all = specs(&plan, ctx.scale, ctx.seed);
    let runs_dir = dir.join("runs");
    run_specs(&all, &runs_dir, ShardSelection::all(), true, ctx.progress)?;
    let records: Vec<Option<RunRecord>> = all.iter().map(|s| read_record(&runs_dir, s)).collect();

    let mut body = String::new();
    let mut tables = Vec::new();
    let mut figures = Vec::new();
    let _ = writeln!(
        body,
        "Deep RL on the ChemGymRL benches (thesis §6.4-6.6), `chemgymrl` data set. Settings: SB3's defaults (the `sb3` preset; PPO: 10 epochs, \
         minibatch 64, learning rate 3e-4; A2C: RMSprop 7e-4; DQN with the thesis's exploration 1.0 -> 0.01 over the first 30k steps; \
         DQN, SAC and TD3 with SB3's 1M-step replay buffer and learning starts after at most a quarter of the run), {} environments with {} steps each between updates, {} steps per run \
         (PPO-XL: {} environments, {} steps{}), networks of two hidden layers of 64 units{} (tanh for PPO and A2C, ReLU for DQN, SAC and TD3), {} run(s) per algorithm{}. \
         Each run's final deterministic policy plays {} evaluation episodes on fixed reset seeds (one per target first), \
         on which the original's heuristic and random actions are played as well.\n",
        plan.num_envs,
        plan.num_steps,
        plan.steps,
        if ctx.scale == Scale::Thesis { PPO_XL_ENVS } else { 4 * plan.num_envs },
        2 * plan.steps,
        if ctx.scale == Scale::Quick { format!("; SAC and TD3, which take a gradient step per environment step: {} steps", plan.steps / 4) } else { String::new() },
        if ctx.scale == Scale::Thesis { " (256 for SAC and TD3, SB3's)" } else { "" },
        plan.runs.map_or_else(|| "10 (RxN) or 30 (ExT, DiT)".to_owned(), |r| r.to_string()),
        if ctx.scale == Scale::Thesis { " as in the thesis" } else { "" },
        plan.eval_episodes
    );
    if ctx.scale == Scale::Quick {
        let _ = writeln!(
            body,
            "**Quick scale.** These runs take {} steps against the thesis's 1M (2M for PPO-XL), with one run per algorithm: \
             they are far too short to test the thesis's claims, and the verdicts below only say what the quick runs reach. \
             `gomdp reproduce --thesis-scale --only chem-learn` runs the thesis's scale (hours; shard it with `--shard-count K --shard-index I`).\n",
            plan.steps
        );
    }
    let mut not_run = Vec::new();
    for &algo in &[Algo::Dqn, Algo::Sac, Algo::Td3] {
        if let Some(reason) = algo.unavailable_reason() {
            not_run.push(format!("{} ({reason})", algo.name()));
        }
    }
    if !not_run.is_empty() {
        let _ = writeln!(body, "Not yet run: {}; their rows and curves are missing below, never filled in.\n", not_run.join(", "));
    }

    let mut summary_rows = Vec::new();
    for (b, &bench) in BENCHES.iter().enumerate() {
        (ctx.progress)("chem-learn baselines", b as u64, BENCHES.len() as u64);
        let seeds = bench.eval_seeds(plan.eval_episodes);
        let base = baselines(bench, &seeds, derive_seed(ctx.seed, 60 + b as u64))?;
        let heur = per_target(&base.heuristic);
        let heur_mean = mean(&base.heuristic.iter().map(|e| e.episodic_return).collect::<Vec<_>>());
        let random_mean = mean(&base.random.iter().map(|e| e.episodic_return).collect::<Vec<_>>());
        let targets: Vec<String> = heur.keys().cloned().collect();
        let groups: Vec<AlgoRuns<'_>> = bench
            .algos()
            .iter()
            .map(|&algo| {
                let mine: Vec<usize> = all.iter().enumerate().filter(|(_, s)| s.env_id == bench.id() && s.algo == algo).map(|(i, _)| i).collect();
                AlgoRuns { algo, expected: mine.len(), records: mine.iter().filter_map(|&i| records[i].as_ref()).collect() }
            })
            .collect();

        // Summary table rows.
        for g in &groups {
            let finals = g.final_means();
            let best = g.best().and_then(RunRecord::final_eval).map(crate::learn::EvalPoint::mean_return);
            summary_rows.push(vec![
                bench.name().into(),
                g.algo.name().into(),
                if g.algo.available() { format!("{} of {}", g.records.len(), g.expected) } else { "not yet run".into() },
                if finals.is_empty() { "-".into() } else { format!("{:.4}", mean(&finals)) },
                fmt_opt(best),
                format!("{heur_mean:.4}"),
                format!("{random_mean:.4}"),
            ]);
        }

        // Learning curves with the spread.
        let curve = dir.join(format!("{}_curves.png", bench.file()));
        let bands: Vec<Band> = groups
            .iter()
            .filter(|g| !g.records.is_empty())
            .map(|g| {
                let agg = aggregate(&g.records, plan.window);
                Band {
                    name: format!("{} ({} run{})", g.algo.name(), g.records.len(), if g.records.len() == 1 { "" } else { "s" }),
                    lo: agg.mean.iter().zip(&agg.std).map(|(m, s)| m - s).collect(),
                    hi: agg.mean.iter().zip(&agg.std).map(|(m, s)| m + s).collect(),
                    x: agg.x,
                    mean: agg.mean,
                    color: g.algo.color(),
                }
            })
            .collect();
        let x_max = bands.iter().flat_map(|b| b.x.iter().copied()).fold(1.0, f64::max);
        band_plot(
            &curve,
            &Axes::new(format!("{}: training return, mean ± std over runs", bench.name()), "environment steps", "episodic return"),
            &bands,
            &[
                Series::new(format!("heuristic {heur_mean:.3}"), vec![(0.0, heur_mean), (x_max, heur_mean)], 7),
                Series::new(format!("random {random_mean:.3}"), vec![(0.0, random_mean), (x_max, random_mean)], 6),
            ],
        )?;
        let thesis_fig = match bench {
            Bench::WurtzReact => "6.6",
            Bench::FictReact => "6.8",
            Bench::WurtzExtract => "6.10",
            Bench::WurtzDistill => "6.12",
        };
        figures.push(Figure {
            path: rel(&curve),
            caption: format!(
                "{}: training episodic return against steps, mean ± std over runs of each run's mean over a trailing window of {} updates (figure {thesis_fig}); heuristic and random on the evaluation seeds",
                bench.name(),
                plan.window
            ),
        });

        if bench.is_reaction() {
            // Radar charts: best run (a) and mean over runs (b), relative to the heuristic.
            for (panel, which) in [("a", "best run"), ("b", "mean over runs")] {
                let series: Vec<RadarSeries> = groups
                    .iter()
                    .filter(|g| !g.records.is_empty())
                    .map(|g| {
                        let values = if panel == "a" {
                            g.best().and_then(RunRecord::final_eval).map_or_else(|| vec![f64::NAN; targets.len()], |e| relative(&e.episodes, &heur, &targets))
                        } else {
                            let per_run: Vec<Vec<f64>> = g.records.iter().filter_map(|r| r.final_eval()).map(|e| relative(&e.episodes, &heur, &targets)).collect();
                            (0..targets.len()).map(|t| mean(&per_run.iter().map(|v| v[t].max(0.0)).collect::<Vec<_>>())).collect()
                        };
                        RadarSeries { name: g.algo.name().into(), values, color: g.algo.color() }
                    })
                    .collect();
                let labels: Vec<String> = targets.iter().map(|t| format!("{t} ({:.3})", heur[t])).collect();
                let path = dir.join(format!("{}_radar_{panel}.png", bench.file()));
                radar_chart(&path, &format!("{}: return / heuristic per target, {which}", bench.name()), &labels, &series, 1.25)?;
                figures.push(Figure {
                    path: rel(&path),
                    caption: format!(
                        "{}: return relative to the heuristic per target (heuristic's own return in brackets), {which}, clipped to [0, 1.25]; the bold ring is the heuristic (figure {} {panel})",
                        bench.name(),
                        if bench == Bench::WurtzReact { "6.5" } else { "6.7" }
                    ),
                });
            }
            let mut rows = Vec::new();
            for g in groups.iter().filter(|g| !g.records.is_empty()) {
                if let Some(best) = g.best().and_then(RunRecord::final_eval) {
                    let ours = per_target(&best.episodes);
                    for t in &targets {
                        rows.push(vec![g.algo.name().into(), t.clone(), fmt_opt(ours.get(t).copied()), format!("{:.4}", heur[t]), fmt_opt(ours.get(t).map(|o| o / heur[t]))]);
                    }
                }
            }
            tables.push(Table {
                caption: format!("{}: the best run's greedy return per target against the heuristic on the same reset seeds", bench.name()),
                header: ["algorithm", "target", "return", "heuristic", "relative"].map(String::from).to_vec(),
                rows,
            });
        }

        if bench == Bench::FictReact {
            // Figure 6.9: average action per step of the best policies, per target.
            let with_best: Vec<(&AlgoRuns<'_>, &RunRecord)> = groups.iter().filter_map(|g| g.best().map(|b| (g, b))).collect();
            if let Some(dim) = with_best.first().and_then(|(_, r)| r.final_eval()).and_then(|e| e.episodes.first()).and_then(|e| e.actions.first()).map(Vec::len) {
                let cols = bench.action_labels(dim);
                let rows: Vec<String> = with_best.iter().map(|(g, _)| g.algo.name().to_owned()).chain(std::iter::once("heuristic".to_owned())).collect();
                let panel = |episodes: &[EvalEpisode]| -> Vec<Vec<Series>> {
                    (0..dim)
                        .map(|d| {
                            targets
                                .iter()
                                .enumerate()
                                .map(|(ti, t)| {
                                    let eps: Vec<&EvalEpisode> = episodes.iter().filter(|e| e.target.as_deref() == Some(t)).collect();
                                    let len = eps.iter().map(|e| e.actions.len()).min().unwrap_or(0);
                                    let pts = (0..len).map(|s| ((s + 1) as f64, mean(&eps.iter().map(|e| f64::from(e.actions[s].get(d).copied().unwrap_or(f32::NAN))).collect::<Vec<_>>()))).collect();
                                    Series::new(t.clone(), pts, ti)
                                })
                                .collect()
                        })
                        .collect()
                };
                let mut panels: Vec<Vec<Vec<Series>>> = with_best.iter().filter_map(|(_, r)| r.final_eval()).map(|e| panel(&e.episodes)).collect();
                panels.push(panel(&base.heuristic));
                let path = dir.join("fict_rxn_actions.png");
                panel_lines(&path, "Fictitious RxN: average action per step of the best policies, one curve per target", "step", &rows, &cols, &panels, (-0.05, 1.05))?;
                figures.push(Figure { path: rel(&path), caption: "Fictitious RxN: the best policy's average action value per step for each target, rows by algorithm (last row: the heuristic), columns by action component (figure 6.9)".into() });
            }
        }

        if let Some(lab) = bench.lab() {
            // Figures 6.11 and 6.13: the best action sequences.
            let mut colors = Vec::new();
            let mut strips: Vec<ActionStrip> = Vec::new();
            let cases: Vec<(Option<bool>, &str)> = if bench == Bench::WurtzDistill { vec![(Some(true), "salt"), (Some(false), "no salt")] } else { vec![(None, "")] };
            for (salt, what) in &cases {
                let pick = |eps: &[EvalEpisode]| -> Option<EvalEpisode> {
                    let pool: Vec<&EvalEpisode> = eps.iter().filter(|e| salt.is_none() || e.salt == *salt).collect();
                    let dodecane: Vec<&EvalEpisode> = pool.iter().copied().filter(|e| e.target.as_deref() == Some("dodecane")).collect();
                    let from = if bench == Bench::WurtzExtract && !dodecane.is_empty() { dodecane } else { pool };
                    from.into_iter().max_by(|a, b| a.episodic_return.total_cmp(&b.episodic_return)).cloned()
                };
                let mut rows: Vec<(String, EvalEpisode)> = groups
                    .iter()
                    .filter_map(|g| g.best().and_then(RunRecord::final_eval).and_then(|e| pick(&e.episodes)).map(|e| (g.algo.name().to_owned(), e)))
                    .collect();
                if let Some(h) = pick(&base.heuristic) {
                    rows.push(("heuristic".into(), h));
                }
                for (who, e) in rows {
                    let actions: Vec<usize> = e.actions.iter().map(|a| a.first().copied().unwrap_or(0.0) as usize).collect();
                    let label = format!("{who}{}{}: {}, {:.3}", if what.is_empty() { "" } else { ", " }, what, e.target.as_deref().unwrap_or("-"), e.episodic_return);
                    strips.push(lab.action_strip(label, &actions, &mut colors));
                }
            }
            if !strips.is_empty() {
                let path = dir.join(format!("{}_best_actions.png", bench.file()));
                action_strips(&path, &format!("{}: best action sequences of the best policies (× = repeats)", bench.name()), &strips)?;
                figures.push(Figure {
                    path: rel(&path),
                    caption: format!(
                        "{}: the highest-return evaluation episode of each algorithm's best run{}, beside the heuristic (figure {})",
                        bench.name(),
                        if bench == Bench::WurtzExtract { " (dodecane target where evaluated)" } else { ", with and without salt" },
                        if bench == Bench::WurtzExtract { "6.11" } else { "6.13" }
                    ),
                });
            }
        }

        let _ = writeln!(body, "{}\n", findings(bench, &groups, &heur, heur_mean, random_mean, &targets, ctx.scale));
    }
    (ctx.progress)("chem-learn baselines", BENCHES.len() as u64, BENCHES.len() as u64);
    tables.insert(
        0,
        Table {
            caption: "Final greedy returns on the evaluation seeds: mean over runs, and the best run; the heuristic's and the random policy's on the same seeds".into(),
            header: ["bench", "algorithm", "runs", "mean return", "best run", "heuristic", "random"].map(String::from).to_vec(),
            rows: summary_rows,
        },
    );
    Ok(Section { title: "Chapter 6: deep RL on the ChemGymRL benches".into(), body, tables, figures })
}

/// The thesis's findings on `bench`, each with its verdict and numbers.
fn findings(bench: Bench, groups: &[AlgoRuns<'_>], heur: &BTreeMap<String, f64>, heur_mean: f64, random_mean: f64, targets: &[String], scale: Scale) -> String {
    let get = |a: Algo| groups.iter().find(|g| g.algo == a && !g.records.is_empty());
    let mean_of = |a: Algo| get(a).map(|g| mean(&g.final_means()));
    let best_of = |a: Algo| get(a).and_then(AlgoRuns::best).and_then(RunRecord::final_eval).map(crate::learn::EvalPoint::mean_return);
    let verdict = |holds: bool| if holds { "holds" } else { "does not hold" };
    let quick = if scale == Scale::Quick { " at quick scale (too short to test the claim)" } else { "" };
    let mut out = format!("**{}.** ", bench.name());
    match bench {
        Bench::WurtzReact | Bench::FictReact => {
            let reference = if bench == Bench::WurtzReact { 0.6187 } else { 0.8366 };
            let random_note = if bench == Bench::WurtzReact { " (thesis: about 0.451)" } else { "" };
            let _ = write!(out, "Heuristic {heur_mean:.4} on these seeds (thesis, over its seeds: {reference}), random {random_mean:.4}{random_note}. ");
            match get(Algo::Ppo).and_then(AlgoRuns::best).and_then(RunRecord::final_eval) {
                Some(best) => {
                    let rel = relative(&best.episodes, heur, targets);
                    let worst = rel.iter().copied().filter(|v| v.is_finite()).fold(f64::INFINITY, f64::min);
                    let _ = write!(
                        out,
                        "PPO matches the heuristic on every target (best run within 5% on each): {}{quick}, its lowest relative return is {worst:.3} (mean over runs {}). ",
                        verdict(worst >= 0.95),
                        fmt_opt(mean_of(Algo::Ppo))
                    );
                }
                None => out.push_str("PPO: not run. "),
            }
            for a in [Algo::A2c, Algo::Sac, Algo::Td3] {
                match mean_of(a) {
                    Some(m) => {
                        let near = (m - random_mean).abs() < (m - heur_mean).abs();
                        let _ = write!(out, "{} stays near random (closer to random than to the heuristic): {}{quick}, mean {m:.4}. ", a.name(), verdict(near));
                    }
                    None => {
                        let _ = write!(out, "{}: not yet run. ", a.name());
                    }
                }
            }
        }
        Bench::WurtzExtract => {
            let _ = write!(out, "Heuristic {heur_mean:.4} on these seeds, random {random_mean:.4}. ");
            for a in [Algo::Ppo, Algo::PpoXl] {
                match best_of(a) {
                    Some(b) => {
                        let _ = write!(out, "{} beats the heuristic (best run): {}{quick}, best {b:.4} ({:+.4}), mean {}. ", a.name(), verdict(b > heur_mean), b - heur_mean, fmt_opt(mean_of(a)));
                    }
                    None => {
                        let _ = write!(out, "{}: not run. ", a.name());
                    }
                }
            }
            let _ = write!(out, "The thesis's best PPO-XL is about +0.1 over the heuristic. ");
            for a in [Algo::A2c, Algo::Dqn] {
                match mean_of(a) {
                    Some(m) => {
                        let thesis = if a == Algo::A2c { "about 0, as ending at once" } else { "below 0" };
                        let _ = write!(out, "{} mean {m:.4} (thesis: {thesis}). ", a.name());
                    }
                    None => {
                        let _ = write!(out, "{}: not yet run. ", a.name());
                    }
                }
            }
        }
        Bench::WurtzDistill => {
            let _ = write!(out, "Heuristic {heur_mean:.4} on these seeds, random {random_mean:.4}. ");
            let ran: Vec<(Algo, f64)> = groups.iter().filter(|g| !g.records.is_empty()).map(|g| (g.algo, mean(&g.final_means()))).collect();
            let all_beat = ran.iter().all(|(_, m)| *m > random_mean);
            let listed: Vec<String> = ran.iter().map(|(a, m)| format!("{} {m:.4}", a.name())).collect();
            let missing: Vec<&str> = groups.iter().filter(|g| g.records.is_empty()).map(|g| g.algo.name()).collect();
            let _ = write!(
                out,
                "Every algorithm beats random (mean over runs): {}{quick} for those run ({}){}. ",
                verdict(all_beat && !ran.is_empty()),
                listed.join(", "),
                if missing.is_empty() { String::new() } else { format!("; not yet run: {}", missing.join(", ")) }
            );
            let top = ran.iter().copied().max_by(|a, b| a.1.total_cmp(&b.1));
            if let Some((a, m)) = top {
                let _ = write!(out, "PPO-XL is best: {}{quick} (best mean: {} {m:.4}).", verdict(a == Algo::PpoXl), a.name());
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn specs_follow_the_thesis_counts_and_shard_evenly() {
        let plan = Plan::of(Scale::Thesis);
        let all = specs(&plan, Scale::Thesis, 0);
        // RxN: 4 algorithms x 10 runs, twice; ExT and DiT: 4 x 30, twice.
        assert_eq!(all.len(), 2 * 40 + 2 * 120);
        let xl: Vec<&RunSpec> = all.iter().filter(|s| s.algo == Algo::PpoXl).collect();
        assert_eq!(xl.len(), 60);
        assert!(xl.iter().all(|s| s.num_envs == PPO_XL_ENVS && s.steps == 2_000_000));
        assert!(all.iter().filter(|s| s.algo != Algo::PpoXl).all(|s| s.num_envs == 10 && s.num_steps == 256 && s.steps == 1_000_000));
        // Keys are unique, so shards never collide on disk.
        let mut keys: Vec<String> = all.iter().map(RunSpec::key).collect();
        keys.sort();
        keys.dedup();
        assert_eq!(keys.len(), all.len());
        // Evaluation seeds start with one seed per target.
        let wurtz = &all[0];
        assert_eq!(&wurtz.eval_seeds[..7], &[2, 10, 3, 5, 0, 1, 9]);
        assert_eq!(wurtz.eval_seeds.len(), 100);
    }

    #[test]
    fn per_target_means_group_by_target() {
        let e = |t: &str, r: f64| EvalEpisode { seed: 0, target: Some(t.into()), salt: None, episodic_return: r, actions: vec![], final_info: BTreeMap::new() };
        let eps = [e("a", 1.0), e("b", 2.0), e("a", 3.0)];
        let m = per_target(&eps);
        assert_eq!(m["a"], 2.0);
        assert_eq!(m["b"], 2.0);
        let heur: BTreeMap<String, f64> = [("a".to_owned(), 4.0), ("b".to_owned(), 1.0)].into_iter().collect();
        let targets = ["a".to_owned(), "b".to_owned(), "c".to_owned()];
        let r = relative(&eps, &heur, &targets);
        assert_eq!(&r[..2], &[0.5, 2.0]);
        assert!(r[2].is_nan());
    }

    /// PPO with the thesis's chapter 6 settings (SB3 defaults, 10 environments x 256 steps)
    /// on FictReact-v2 for 100k steps, a tenth of the thesis's run: its greedy policy beats the
    /// random policy on the evaluation seeds and closes at least half of the gap to the heuristic.
    /// Slow (minutes on 2 cores): GOMDP_SLOW_TESTS=1.
    #[test]
    fn ppo_learns_fict_react_at_a_tenth_of_the_thesis_steps() {
        if std::env::var("GOMDP_SLOW_TESTS").as_deref() != Ok("1") {
            return;
        }
        let root = std::env::temp_dir().join(format!("gomdp-chem-learn-ppo-{}", std::process::id()));
        let plan = Plan { steps: 100_000, ..Plan::of(Scale::Thesis) };
        let spec = specs(&plan, Scale::Thesis, 0).into_iter().find(|s| s.env_id == Bench::FictReact.id() && s.algo == Algo::Ppo).unwrap();
        let t = std::time::Instant::now();
        run_specs(std::slice::from_ref(&spec), &root, ShardSelection::all(), false, &|_, _, _| {}).unwrap();
        let record = read_record(&root, &spec).unwrap();
        let ppo = record.final_eval().unwrap().mean_return();
        let base = baselines(Bench::FictReact, &spec.eval_seeds, 1).unwrap();
        let heur = mean(&base.heuristic.iter().map(|e| e.episodic_return).collect::<Vec<_>>());
        let random = mean(&base.random.iter().map(|e| e.episodic_return).collect::<Vec<_>>());
        eprintln!("FictReact-v2 PPO 100k steps in {:.0} s: greedy {ppo:.4}, heuristic {heur:.4}, random {random:.4}", t.elapsed().as_secs_f64());
        assert!(ppo > random + 0.5 * (heur - random), "PPO {ppo} vs random {random}, heuristic {heur}");
        let _ = std::fs::remove_dir_all(&root);
    }

    /// The section at a tiny scale: every listed figure is written, every algorithm has its
    /// row, and the quick-scale caveat is stated.
    #[test]
    fn tiny_section_writes_its_figures() {
        let out = std::env::temp_dir().join(format!("gomdp-chem-learn-{}", std::process::id()));
        let ctx = ReproduceContext { out_dir: out.clone(), scale: Scale::Quick, seed: 0, progress: &|_, _, _| {} };
        let t = std::time::Instant::now();
        let plan = Plan { steps: 256, num_envs: 2, num_steps: 32, runs: Some(1), eval_episodes: 4, window: 2 };
        let section = reproduce_with(&ctx, &plan).unwrap();
        eprintln!("chem-learn quick: {:.1} s\n{}", t.elapsed().as_secs_f64(), section.body);
        for fig in &section.figures {
            assert!(out.join(&fig.path).is_file(), "{} missing", fig.path.display());
        }
        assert!(section.body.contains("too short to test"));
        assert_eq!(section.tables[0].rows.len(), 16);
        assert!(section.tables[0].rows.iter().all(|r| r[2] == "1 of 1"), "{:?}", section.tables[0].rows);
        let _ = std::fs::remove_dir_all(&out);
    }
}
