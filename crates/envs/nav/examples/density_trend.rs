//! Density trend of §5.5 with chart-level confidence intervals, read from a finished (or
//! partly finished) sweep directory:
//! `cargo run --release -p gomdp-nav --example density_trend -- out/nav-sweep`.
//!
//! For each pre-specified slice of the (w_max, growth) grid it prints each class's mean
//! per-chart rate, the difference low - high with its 95 % interval and Welch z, and the charts
//! per class a two-class comparison would need to detect that difference one-sided at 5 % with
//! 80 % power, n = (1.645 + 0.842)^2 (s_low^2 + s_high^2) / d^2.
use gomdp_nav::NavOutcome;
use gomdp_nav::sweep::{EpisodeRecord, SweepConfig, chart_rates, compare_densities, read_finished};

fn variance(v: &[f64]) -> f64 {
    let n = v.len() as f64;
    let m = v.iter().sum::<f64>() / n;
    v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1.0).max(1.0)
}

fn main() {
    let dir = std::path::PathBuf::from(std::env::args().nth(1).unwrap_or_else(|| "out/nav-sweep".into()));
    let text = match std::fs::read_to_string(dir.join("config.json")) {
        Ok(t) => t,
        Err(e) => {
            eprintln!("cannot read {}: {e}", dir.join("config.json").display());
            std::process::exit(2);
        }
    };
    let config: SweepConfig = match serde_json::from_str(&text) {
        Ok(c) => c,
        Err(e) => {
            eprintln!("bad config: {e}");
            std::process::exit(2);
        }
    };
    let (records, finished) = match read_finished(&config, &dir) {
        Ok(r) => r,
        Err(e) => {
            eprintln!("{e}");
            std::process::exit(2);
        }
    };
    println!("{finished} of {} charts, {} episodes", config.n_shards(), records.len());
    type Slice = (&'static str, Box<dyn Fn(&EpisodeRecord) -> bool>);
    let slices: Vec<Slice> = vec![
        ("all w_max > 0, all growth", Box::new(|r| r.w_max > 0.0)),
        ("w_max > 0, growth 0 (plain DP)", Box::new(|r| r.w_max > 0.0 && r.growth == 0.0)),
        ("w_max > 0, growth > 0", Box::new(|r| r.w_max > 0.0 && r.growth > 0.0)),
        ("0 < w_max <= 0.3, growth 0", Box::new(|r| r.w_max > 0.0 && r.w_max <= 0.3 + 1e-9 && r.growth == 0.0)),
        ("0 < w_max <= 0.5, growth > 0", Box::new(|r| r.w_max > 0.0 && r.w_max <= 0.5 + 1e-9 && r.growth > 0.0)),
        ("w_max >= 0.6, growth > 0", Box::new(|r| r.w_max >= 0.6 - 1e-9 && r.growth > 0.0)),
    ];
    for outcome in [NavOutcome::Success, NavOutcome::Crash, NavOutcome::Timeout] {
        println!("\n{} rate, chart-level (mean over charts of each chart's rate)", outcome.label());
        println!("| slice | low | medium | high | low - high [95 % CI] | z | charts/class for 80 % power |");
        println!("|---|---|---|---|---|---|---|");
        for (name, select) in &slices {
            let d = compare_densities(&records, "low", "high", outcome, select.as_ref());
            let medium = chart_rates(&records, "medium", outcome, select.as_ref());
            let m = medium.iter().sum::<f64>() / medium.len().max(1) as f64;
            let (lo, hi) = d.interval(1.96);
            let s2 = variance(&chart_rates(&records, "low", outcome, select.as_ref()))
                + variance(&chart_rates(&records, "high", outcome, select.as_ref()));
            let need = (1.645f64 + 0.842).powi(2) * s2 / (d.difference * d.difference);
            println!(
                "| {name} | {:.3} | {m:.3} | {:.3} | {:+.3} [{lo:+.3}, {hi:+.3}] | {:.2} | {} |",
                d.first,
                d.second,
                d.difference,
                d.z_score(),
                if need.is_finite() { format!("{:.0}", need.ceil()) } else { "-".into() }
            );
        }
    }
}
