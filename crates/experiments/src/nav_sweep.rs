//! The chapter 5 experiment (§5.4-5.5): success, crash and timeout rates over island density,
//! maximum current and uncertainty growth rate, as independent shards with resumable records.
//!
//! It lives here, not in gomdp-nav, because it is an experiment with file I/O: the environment
//! crate knows the dynamics and the policy, this module runs them over a grid of settings.
//!
//! A shard is one chart: [`run_shard`] is a pure function of (config, shard index) -> records,
//! so shards can run in any order, on any machine (the Python/Ray helper spreads them), and an
//! interrupted [`run_sweep`] resumes by skipping the shards whose record files exist.

use std::path::Path;

use gomdp_core::derive_seed;
use gomdp_nav::{DiscRule, Interpolation, NavConfig, NavOutcome, Navigator, NavigatorConfig, Scenario, Sea, sail};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

use crate::error::{Error, Result};
use crate::report::save;

/// Version of the record and config files.
pub const FORMAT_VERSION: u32 = 1;

/// An island-density class: how many islands its charts have and how many charts it holds.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Density {
    /// Name (`low`, `medium`, `high`); also seeds its charts, so filtering classes keeps charts.
    pub name: String,
    /// Island counts N, drawn uniformly in [lo, hi] per chart.
    pub islands: (usize, usize),
    /// Number of charts.
    pub charts: usize,
}

/// The sweep: charts x starts x maximum currents x growth rates.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SweepConfig {
    /// File format version ([`FORMAT_VERSION`]).
    pub format_version: u32,
    /// The navigation MDP.
    pub nav: NavConfig,
    /// Density classes.
    pub densities: Vec<Density>,
    /// Starts per chart (thesis: 10).
    pub starts_per_chart: usize,
    /// Maximum currents w_max (thesis: over [0, 1]).
    pub w_max: Vec<f64>,
    /// Uncertainty growth rates (thesis: over [0, 1]).
    pub growth: Vec<f64>,
    /// Quadrature rule of the policy.
    pub rule: DiscRule,
    /// How the policy reads V between grid points.
    pub interpolation: Interpolation,
    /// Run seed; every chart, target and start derives from it.
    pub seed: u64,
}

/// The thesis's three density classes (§5.4) with the given chart counts.
fn densities(low: usize, medium: usize, high: usize) -> Vec<Density> {
    vec![
        Density { name: "low".into(), islands: (1, 5), charts: low },
        Density { name: "medium".into(), islands: (8, 12), charts: medium },
        Density { name: "high".into(), islands: (16, 20), charts: high },
    ]
}

fn steps(n: usize) -> Vec<f64> {
    (0..n).map(|i| i as f64 / (n - 1) as f64).collect()
}

impl SweepConfig {
    /// Thesis scale (§5.4): 100 / 150 / 250 charts x 10 starts, w_max over 0, 0.1, ..., 1 and
    /// growth over 0, 0.2, ..., 1 (the thesis gives the ranges, not the grids; this grid keeps
    /// the 330 000 episodes within an hour on 2 cores).
    #[must_use]
    pub fn thesis(seed: u64) -> Self {
        SweepConfig {
            format_version: FORMAT_VERSION,
            nav: NavConfig::thesis(),
            densities: densities(100, 150, 250),
            starts_per_chart: 10,
            w_max: steps(11),
            growth: steps(6),
            rule: DiscRule::standard(),
            interpolation: Interpolation::Bilinear,
            seed,
        }
    }

    /// The `gomdp nav sweep` default, about a minute on 2 cores: 8 charts per class x 4 starts,
    /// w_max and growth over 0, 0.2, ..., 1.
    #[must_use]
    pub fn standard(seed: u64) -> Self {
        SweepConfig {
            densities: densities(8, 8, 8),
            starts_per_chart: 4,
            w_max: steps(6),
            growth: steps(6),
            ..SweepConfig::thesis(seed)
        }
    }

    /// A few seconds: 4 charts per class x 3 starts, w_max in {0, 0.25, 0.5}, growth in
    /// {0, 0.3, 0.6}.
    #[must_use]
    pub fn quick(seed: u64) -> Self {
        SweepConfig {
            densities: densities(4, 4, 4),
            starts_per_chart: 3,
            w_max: vec![0.0, 0.25, 0.5],
            growth: vec![0.0, 0.3, 0.6],
            ..SweepConfig::thesis(seed)
        }
    }

    /// The density-trend check of §5.5 at growth 0 (plain DP on the W = 0 model) and small
    /// currents: 40 low- and 40 high-density charts x 10 starts, w_max in {0.1, 0.2, 0.3},
    /// growth 0 (2400 episodes, no medium class).
    ///
    /// Sized from the seed-0 thesis-scale sweep (docs/nav.md): on this slice per-chart success
    /// rates have a standard deviation of 0.19 in both classes and low - high = 0.20, so 18
    /// charts per class detect it (z > 1.645) with 95 % probability; 40 per class give an
    /// expected Welch z of 4.9, and z > 1.96 with about 99.8 % probability. The default
    /// sweep's 8 charts per class cannot resolve differences of this size.
    #[must_use]
    pub fn density_trend(seed: u64) -> Self {
        let mut densities = densities(40, 0, 40);
        densities.retain(|d| d.charts > 0);
        SweepConfig { starts_per_chart: 10, w_max: vec![0.1, 0.2, 0.3], growth: vec![0.0], ..SweepConfig::thesis(seed) }
            .with_densities(densities)
    }

    fn with_densities(mut self, densities: Vec<Density>) -> Self {
        self.densities = densities;
        self
    }

    /// Keeps only the density class `name` (`low`, `medium`, `high`).
    pub fn only_density(mut self, name: &str) -> Result<Self> {
        if !self.densities.iter().any(|d| d.name == name) {
            let known: Vec<_> = self.densities.iter().map(|d| d.name.as_str()).collect();
            return Err(Error::Config(format!("unknown density `{name}`; known: {}", known.join(", "))));
        }
        self.densities.retain(|d| d.name == name);
        Ok(self)
    }

    /// Checks every field.
    pub fn check(&self) -> Result<()> {
        self.nav.check()?;
        if self.format_version != FORMAT_VERSION {
            return Err(Error::Config(format!("format version {} is not {FORMAT_VERSION}", self.format_version)));
        }
        for d in &self.densities {
            if d.islands.0 > d.islands.1 {
                return Err(Error::Config(format!("density {}: islands {:?} not lo <= hi", d.name, d.islands)));
            }
        }
        let unit = |v: &[f64]| v.iter().all(|x| x.is_finite() && (0.0..=2.0).contains(x));
        if !unit(&self.w_max) || !unit(&self.growth) || self.w_max.is_empty() || self.growth.is_empty() {
            return Err(Error::Config(format!(
                "w_max {:?} and growth {:?} must be non-empty lists in [0, 2]",
                self.w_max, self.growth
            )));
        }
        if self.rule.rings == 0 || self.rule.spokes == 0 || self.starts_per_chart == 0 {
            return Err(Error::Config("quadrature rings, spokes and starts per chart must be positive".into()));
        }
        Ok(())
    }

    /// Number of shards (charts over all density classes).
    #[must_use]
    pub fn n_shards(&self) -> usize {
        self.densities.iter().map(|d| d.charts).sum()
    }

    /// Episodes in the whole sweep.
    #[must_use]
    pub fn n_episodes(&self) -> usize {
        self.n_shards() * self.starts_per_chart * self.w_max.len() * self.growth.len()
    }

    /// (density index, chart index within it) of `shard`.
    pub fn locate(&self, shard: usize) -> Result<(usize, usize)> {
        let mut rest = shard;
        for (i, d) in self.densities.iter().enumerate() {
            if rest < d.charts {
                return Ok((i, rest));
            }
            rest -= d.charts;
        }
        Err(Error::Config(format!("shard {shard} is out of range 0..{}", self.n_shards())))
    }

    /// File name of `shard`'s records.
    pub fn shard_file(&self, shard: usize) -> Result<String> {
        let (d, c) = self.locate(shard)?;
        Ok(format!("{}-{c:04}.jsonl", self.densities[d].name))
    }

    /// Seed and island count of chart `chart` of density `density`.
    #[must_use]
    pub fn chart_identity(&self, density: usize, chart: usize) -> (u64, usize) {
        let d = &self.densities[density];
        let stream = derive_seed(derive_seed(self.seed, name_stream(&d.name)), chart as u64);
        let span = (d.islands.1 - d.islands.0 + 1) as u64;
        let n = d.islands.0 + (derive_seed(stream, 0) % span) as usize;
        (stream, n)
    }
}

/// A stable stream number for a density name (FNV-1a).
fn name_stream(name: &str) -> u64 {
    name.bytes().fold(0xcbf2_9ce4_8422_2325, |h, b| (h ^ u64::from(b)).wrapping_mul(0x100_0000_01b3))
}

/// One episode of the sweep.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct EpisodeRecord {
    /// File format version.
    pub format_version: u32,
    /// Density class.
    pub density: String,
    /// Chart index within the class.
    pub chart: usize,
    /// Chart seed.
    pub chart_seed: u64,
    /// Islands N.
    pub n_islands: usize,
    /// Start index on the chart.
    pub start: usize,
    /// Maximum current.
    pub w_max: f64,
    /// Uncertainty growth rate.
    pub growth: f64,
    /// Outcome.
    pub outcome: NavOutcome,
    /// Movement actions.
    pub moves: usize,
    /// GPS fixes.
    pub gps_fixes: usize,
    /// Profiles.
    pub profiles: usize,
    /// Total measurement cost.
    pub measurement_cost: f64,
    /// Undiscounted return.
    pub episodic_return: f64,
}

/// The starts of a scenario for a sweep: drawn from the chart's stream.
pub fn sweep_starts(scenario: &Scenario, chart_stream: u64, n: usize) -> Result<Vec<[f64; 2]>> {
    let mut rng = ChaCha8Rng::seed_from_u64(derive_seed(chart_stream, 2));
    (0..n).map(|_| scenario.sample_start(&mut rng).map_err(Error::from)).collect()
}

/// The records of `shard` (one chart, every start x w_max x growth): a pure function of
/// (`config`, `shard`).
pub fn run_shard(config: &SweepConfig, shard: usize) -> Result<Vec<EpisodeRecord>> {
    config.check()?;
    let (d, c) = config.locate(shard)?;
    let (stream, n_islands) = config.chart_identity(d, c);
    let scenario = Scenario::sample(&config.nav, stream, n_islands)?;
    let starts = sweep_starts(&scenario, stream, config.starts_per_chart)?;
    let mut jobs = Vec::new();
    for (s, start) in starts.iter().enumerate() {
        for &w_max in &config.w_max {
            for &growth in &config.growth {
                jobs.push((s, *start, w_max, growth));
            }
        }
    }
    let records = jobs
        .into_par_iter()
        .map(|(s, start, w_max, growth)| {
            let nav = Navigator::new(
                &scenario,
                NavigatorConfig { growth, w_max, rule: config.rule, interpolation: config.interpolation },
            );
            let v = sail(&Sea::new(&scenario, w_max), &nav, start);
            EpisodeRecord {
                format_version: FORMAT_VERSION,
                density: config.densities[d].name.clone(),
                chart: c,
                chart_seed: stream,
                n_islands,
                start: s,
                w_max,
                growth,
                outcome: v.outcome,
                moves: v.moves,
                gps_fixes: v.gps_fixes,
                profiles: v.profiles,
                measurement_cost: v.measurement_cost,
                episodic_return: v.episodic_return,
            }
        })
        .collect();
    Ok(records)
}

/// A subset of a sweep's shards for one worker: the shards s with s mod `count` = `index`.
///
/// Shards are ordered low, medium, high density, so every selection of a large sweep samples
/// all three classes; `count` workers with indices 0..count together run the whole sweep.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ShardSelection {
    /// This worker's residue, 0 <= index < count.
    pub index: usize,
    /// Number of workers.
    pub count: usize,
}

impl ShardSelection {
    /// Every shard.
    #[must_use]
    pub fn all() -> Self {
        ShardSelection { index: 0, count: 1 }
    }

    /// The selection `index` of `count`, checked.
    pub fn new(index: usize, count: usize) -> Result<Self> {
        if count == 0 {
            return Err(Error::Config("shard count must be at least 1, got 0".into()));
        }
        if index >= count {
            return Err(Error::Config(format!("shard index {index} is not in 0..{count}")));
        }
        Ok(ShardSelection { index, count })
    }

    /// Whether `shard` belongs to the selection.
    #[must_use]
    pub fn contains(&self, shard: usize) -> bool {
        shard % self.count == self.index
    }

    /// Whether this is every shard.
    #[must_use]
    pub fn is_all(&self) -> bool {
        self.count == 1
    }
}

/// Runs every shard of `config` not yet on disk under `dir/shards/` (all of them unless
/// `resume`), writing each shard's records atomically when it finishes, then returns all records
/// in shard order. `progress(done, total)` is called after each shard.
///
/// With `resume`, `dir/config.json` must hold the same config, so a resumed sweep's tables equal
/// those of an uninterrupted one.
pub fn run_sweep(
    config: &SweepConfig,
    dir: &Path,
    resume: bool,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<Vec<EpisodeRecord>> {
    run_shards(config, dir, resume, ShardSelection::all(), progress)?;
    let shards_dir = dir.join("shards");
    let mut all = Vec::with_capacity(config.n_episodes());
    for shard in 0..config.n_shards() {
        all.extend(read_shard(&shards_dir.join(config.shard_file(shard)?))?);
    }
    Ok(all)
}

/// Runs the shards of `selection` (see [`run_sweep`] for `resume` and `progress`, here counting
/// the selection's shards only) and returns how many of them were run rather than read back.
///
/// A partial selection never mixes configurations: if `dir/config.json` holds another config it
/// is refused even without `resume`, because the other workers' record files would be stale.
pub fn run_shards(
    config: &SweepConfig,
    dir: &Path,
    resume: bool,
    selection: ShardSelection,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<usize> {
    config.check()?;
    ShardSelection::new(selection.index, selection.count)?;
    let shards_dir = dir.join("shards");
    std::fs::create_dir_all(&shards_dir).map_err(|e| Error::io(&shards_dir, e))?;
    let config_path = dir.join("config.json");
    let json = serde_json::to_string_pretty(config).map_err(|e| record_error(&config_path, e))?;
    if (resume || !selection.is_all()) && config_path.exists() {
        let old = std::fs::read_to_string(&config_path).map_err(|e| Error::io(&config_path, e))?;
        let old: SweepConfig = serde_json::from_str(&old).map_err(|e| record_error(&config_path, e))?;
        if &old != config {
            return Err(Error::Config(format!(
                "{} holds a different sweep configuration; resume with the same flags or use another directory",
                config_path.display()
            )));
        }
    }
    save(&config_path, json.as_bytes())?;
    let selected: Vec<usize> = (0..config.n_shards()).filter(|&s| selection.contains(s)).collect();
    let total = selected.len();
    let mut pending = Vec::new();
    for &shard in &selected {
        let path = shards_dir.join(config.shard_file(shard)?);
        if !(resume && read_shard(&path).is_ok()) {
            pending.push(shard);
        }
    }
    let done = std::sync::atomic::AtomicUsize::new(total - pending.len());
    progress(done.load(std::sync::atomic::Ordering::Relaxed), total);
    pending.par_iter().try_for_each(|&shard| -> Result<()> {
        let records = run_shard(config, shard)?;
        let path = shards_dir.join(config.shard_file(shard)?);
        let mut text = String::new();
        for r in &records {
            text.push_str(&serde_json::to_string(r).map_err(|e| record_error(&path, e))?);
            text.push('\n');
        }
        save(&path, text.as_bytes())?;
        let d = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
        progress(d, total);
        Ok(())
    })?;
    Ok(pending.len())
}

/// The records of every complete shard file of `config` under `dir/shards/`, in shard order, and
/// how many shards they came from (all of them once every worker has finished).
pub fn read_finished(config: &SweepConfig, dir: &Path) -> Result<(Vec<EpisodeRecord>, usize)> {
    let shards_dir = dir.join("shards");
    let per_shard = config.starts_per_chart * config.w_max.len() * config.growth.len();
    let (mut all, mut n) = (Vec::new(), 0);
    for shard in 0..config.n_shards() {
        let path = shards_dir.join(config.shard_file(shard)?);
        if path.exists() {
            let records = read_shard(&path)?;
            if records.len() != per_shard {
                return Err(Error::Record { path, message: format!("{} records, expected {per_shard}", records.len()) });
            }
            all.extend(records);
            n += 1;
        }
    }
    Ok((all, n))
}

/// The records of one shard file.
pub fn read_shard(path: &Path) -> Result<Vec<EpisodeRecord>> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    text.lines()
        .filter(|l| !l.trim().is_empty())
        .map(|l| {
            let r: EpisodeRecord = serde_json::from_str(l).map_err(|e| record_error(path, e))?;
            if r.format_version != FORMAT_VERSION {
                return Err(Error::Record { path: path.to_path_buf(), message: format!("format version {}", r.format_version) });
            }
            Ok(r)
        })
        .collect()
}

/// Rates of one (density, w_max, growth) cell.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct CellSummary {
    /// Density class.
    pub density: String,
    /// Maximum current.
    pub w_max: f64,
    /// Growth rate.
    pub growth: f64,
    /// Episodes.
    pub episodes: usize,
    /// Success rate.
    pub success: f64,
    /// Crash rate.
    pub crash: f64,
    /// Timeout rate.
    pub timeout: f64,
    /// Measurement cost per movement action.
    pub measurement_cost: f64,
}

/// One [`CellSummary`] per (density, w_max, growth) of `config`, in config order.
#[must_use]
pub fn summarize(config: &SweepConfig, records: &[EpisodeRecord]) -> Vec<CellSummary> {
    let mut out = Vec::new();
    for d in &config.densities {
        for &w in &config.w_max {
            for &g in &config.growth {
                let cell: Vec<&EpisodeRecord> =
                    records.iter().filter(|r| r.density == d.name && r.w_max == w && r.growth == g).collect();
                let n = cell.len().max(1) as f64;
                let count = |o: NavOutcome| cell.iter().filter(|r| r.outcome == o).count() as f64 / n;
                let moves: usize = cell.iter().map(|r| r.moves).sum();
                let cost: f64 = cell.iter().map(|r| r.measurement_cost).sum();
                out.push(CellSummary {
                    density: d.name.clone(),
                    w_max: w,
                    growth: g,
                    episodes: cell.len(),
                    success: count(NavOutcome::Success),
                    crash: count(NavOutcome::Crash),
                    timeout: count(NavOutcome::Timeout),
                    measurement_cost: cost / moves.max(1) as f64,
                });
            }
        }
    }
    out
}

/// The summaries as CSV with columns density, w_max, growth, success, crash, timeout,
/// measurement_cost, episodes.
#[must_use]
pub fn summary_csv(cells: &[CellSummary]) -> String {
    let mut s = String::from("density,w_max,growth,success,crash,timeout,measurement_cost,episodes\n");
    for c in cells {
        s.push_str(&format!(
            "{},{},{},{:.6},{:.6},{:.6},{:.6},{}\n",
            c.density, c.w_max, c.growth, c.success, c.crash, c.timeout, c.measurement_cost, c.episodes
        ));
    }
    s
}

fn record_error(path: &Path, e: serde_json::Error) -> Error {
    Error::Record { path: path.to_path_buf(), message: e.to_string() }
}

/// The difference of an outcome rate between two density classes, with charts as the
/// independent units: episodes on one chart share its islands, target and currents, so they are
/// not independent draws, but charts are.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct RateDifference {
    /// Mean over the first class's charts of each chart's rate.
    pub first: f64,
    /// The same for the second class.
    pub second: f64,
    /// first - second.
    pub difference: f64,
    /// Standard error of the difference (Welch: sqrt(s1^2 / n1 + s2^2 / n2)).
    pub std_err: f64,
    /// Charts in each class.
    pub charts: (usize, usize),
}

impl RateDifference {
    /// The normal-approximation confidence interval difference +- z std_err (z = 1.96: 95 %).
    #[must_use]
    pub fn interval(&self, z: f64) -> (f64, f64) {
        (self.difference - z * self.std_err, self.difference + z * self.std_err)
    }

    /// difference / std_err: the Welch statistic (above 1.645: one-sided significant at 5 %).
    #[must_use]
    pub fn z_score(&self) -> f64 {
        if self.std_err > 0.0 { self.difference / self.std_err } else { f64::NAN }
    }
}

/// Each chart's rate of `outcome` over its records of density `density` that pass `select`, in
/// chart order (charts without such records are left out).
#[must_use]
pub fn chart_rates(records: &[EpisodeRecord], density: &str, outcome: NavOutcome, select: &dyn Fn(&EpisodeRecord) -> bool) -> Vec<f64> {
    let mut per_chart: std::collections::BTreeMap<usize, (usize, usize)> = std::collections::BTreeMap::new();
    for r in records.iter().filter(|r| r.density == density && select(r)) {
        let e = per_chart.entry(r.chart).or_default();
        e.0 += usize::from(r.outcome == outcome);
        e.1 += 1;
    }
    per_chart.values().map(|&(k, n)| k as f64 / n as f64).collect()
}

/// The chart-level difference of the `outcome` rate between densities `first` and `second` over
/// the records passing `select` (see [`RateDifference`]).
#[must_use]
pub fn compare_densities(
    records: &[EpisodeRecord],
    first: &str,
    second: &str,
    outcome: NavOutcome,
    select: &dyn Fn(&EpisodeRecord) -> bool,
) -> RateDifference {
    let stats = |v: &[f64]| {
        let n = v.len() as f64;
        let mean = v.iter().sum::<f64>() / n.max(1.0);
        let var = if v.len() > 1 { v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0) } else { 0.0 };
        (mean, var / n.max(1.0))
    };
    let (a, b) = (chart_rates(records, first, outcome, select), chart_rates(records, second, outcome, select));
    let ((ma, va), (mb, vb)) = (stats(&a), stats(&b));
    RateDifference { first: ma, second: mb, difference: ma - mb, std_err: (va + vb).sqrt(), charts: (a.len(), b.len()) }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn record(density: &str, chart: usize, outcome: NavOutcome) -> EpisodeRecord {
        EpisodeRecord {
            format_version: FORMAT_VERSION,
            density: density.into(),
            chart,
            chart_seed: 0,
            n_islands: 1,
            start: 0,
            w_max: 0.5,
            growth: 0.0,
            outcome,
            moves: 1,
            gps_fixes: 0,
            profiles: 0,
            measurement_cost: 0.0,
            episodic_return: 0.0,
        }
    }

    #[test]
    fn density_comparison_is_welch_over_per_chart_rates() {
        use NavOutcome::{Crash, Success, Timeout};
        // low: charts with success rates 1, 1/2, 0 (mean 1/2, sample variance 1/4);
        // high: 1/4, 1/4 (mean 1/4, variance 0). Difference 1/4, standard error sqrt(1/12).
        let mut r = vec![record("low", 0, Success), record("low", 0, Success)];
        r.extend([record("low", 1, Success), record("low", 1, Crash), record("low", 2, Timeout)]);
        for c in [3, 7] {
            r.extend([record("high", c, Success), record("high", c, Crash), record("high", c, Crash), record("high", c, Timeout)]);
        }
        r.push(EpisodeRecord { w_max: 0.0, ..record("high", 9, Success) });
        let d = compare_densities(&r, "low", "high", Success, &|e| e.w_max > 0.0);
        assert_eq!(d.charts, (3, 2));
        assert!((d.first - 0.5).abs() < 1e-15 && (d.second - 0.25).abs() < 1e-15);
        assert!((d.std_err - (1.0f64 / 12.0).sqrt()).abs() < 1e-15);
        assert!((d.z_score() - 0.25 * 12f64.sqrt()).abs() < 1e-12);
        let (lo, hi) = d.interval(1.96);
        assert!((hi - lo - 2.0 * 1.96 * d.std_err).abs() < 1e-12);
        assert_eq!(chart_rates(&r, "high", Crash, &|_| true), vec![0.5, 0.5, 0.0]);
    }

    #[test]
    fn shard_selections_partition_the_sweep() {
        let cfg = SweepConfig::thesis(0);
        let k = 7;
        let sel: Vec<ShardSelection> = (0..k).map(|i| ShardSelection::new(i, k).unwrap()).collect();
        for s in 0..cfg.n_shards() {
            assert_eq!(sel.iter().filter(|x| x.contains(s)).count(), 1);
        }
        let zero = ShardSelection::new(0, 0).unwrap_err().to_string();
        assert!(zero.contains("shard count must be at least 1"), "{zero}");
        assert!(ShardSelection::new(3, 3).unwrap_err().to_string().contains("shard index 3 is not in 0..3"));
        assert!(ShardSelection::all().is_all());
        // One tenth of the thesis sweep keeps its 100 / 150 / 250 proportions.
        let tenth = ShardSelection::new(0, 10).unwrap();
        let per_class: Vec<usize> = (0..3)
            .map(|d| (0..cfg.n_shards()).filter(|&s| tenth.contains(s) && cfg.locate(s).unwrap().0 == d).count())
            .collect();
        assert_eq!(per_class, vec![10, 15, 25]);
    }
}
