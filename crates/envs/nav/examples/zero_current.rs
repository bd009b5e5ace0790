//! The zero-current slice of the thesis-scale sweep (docs/nav.md, "Zero-current timeouts"): every chart x start of
//! `SweepConfig::thesis(seed)` at w_max = 0 for each growth rate, printing the episodes that do
//! not succeed: `cargo run --release -p gomdp-nav --example zero_current -- [SEED [CHECK LOOKAHEAD]]`,
//! CHECK `whole` (default) or `centre` ([`gomdp_nav::CrashCheck`]), LOOKAHEAD `capped` (default)
//! or `one-step` ([`gomdp_nav::StillLookahead`]).
use gomdp_nav::sweep::{SweepConfig, sweep_starts};
use gomdp_nav::{CrashCheck, NavOutcome, Navigator, NavigatorConfig, Scenario, Sea, StillLookahead, sail};
use rayon::prelude::*;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let seed = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(0);
    let mut cfg = SweepConfig::thesis(seed);
    match args.get(2).map(String::as_str) {
        None | Some("whole") => cfg.nav.crash_check = CrashCheck::WholeCell,
        Some("centre") => cfg.nav.crash_check = CrashCheck::CellCentre,
        Some(other) => {
            eprintln!("unknown crash check `{other}`; known: whole, centre");
            std::process::exit(2);
        }
    }
    match args.get(3).map(String::as_str) {
        None | Some("capped") => cfg.nav.still_lookahead = StillLookahead::Capped,
        Some("one-step") => cfg.nav.still_lookahead = StillLookahead::OneStep,
        Some(other) => {
            eprintln!("unknown lookahead `{other}`; known: capped, one-step");
            std::process::exit(2);
        }
    }
    let t = std::time::Instant::now();
    let shards: Vec<(usize, usize)> =
        cfg.densities.iter().enumerate().flat_map(|(d, dens)| (0..dens.charts).map(move |c| (d, c))).collect();
    let results: Vec<(usize, Vec<String>)> = shards
        .par_iter()
        .map(|&(d, c)| {
            let (stream, n_islands) = cfg.chart_identity(d, c);
            let scn = Scenario::sample(&cfg.nav, stream, n_islands).expect("thesis chart samples");
            let starts = sweep_starts(&scn, stream, cfg.starts_per_chart).expect("thesis starts sample");
            let mut failures = Vec::new();
            let mut episodes = 0;
            for (s, start) in starts.iter().enumerate() {
                for &growth in &cfg.growth {
                    let nav = Navigator::new(&scn, NavigatorConfig { growth, w_max: 0.0, rule: cfg.rule, interpolation: cfg.interpolation });
                    let v = sail(&Sea::new(&scn, 0.0), &nav, *start);
                    episodes += 1;
                    if v.outcome != NavOutcome::Success {
                        failures.push(format!(
                            "{} chart {c} (seed {stream}, N {n_islands}) start {s} {start:?} growth {growth}: {} after {} moves",
                            cfg.densities[d].name,
                            v.outcome.label(),
                            v.moves
                        ));
                    }
                }
            }
            (episodes, failures)
        })
        .collect();
    let episodes: usize = results.iter().map(|r| r.0).sum();
    let failures: Vec<&String> = results.iter().flat_map(|r| &r.1).collect();
    for f in &failures {
        println!("{f}");
    }
    println!(
        "{} of {episodes} zero-current episodes fail ({} charts, seed {seed}, {:?}, {:?}) in {:?}",
        failures.len(),
        shards.len(),
        cfg.nav.crash_check,
        cfg.nav.still_lookahead,
        t.elapsed()
    );
}
