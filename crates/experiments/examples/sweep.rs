//! Runs a sweep preset and prints its table and timing: `cargo run --release -p gomdp-experiments --example sweep -- standard`.
use gomdp_experiments::nav_sweep::*;
fn main() {
    let which = std::env::args().nth(1).unwrap_or_else(|| "quick".into());
    let cfg = match which.as_str() { "standard" => SweepConfig::standard(0), "thesis" => SweepConfig::thesis(0), _ => SweepConfig::quick(0) };
    let dir = std::env::temp_dir().join(format!("gomdp-nav-example-{which}"));
    let t = std::time::Instant::now();
    let recs = run_sweep(&cfg, &dir, true, &|d, n| eprint!("\r{d}/{n} {:?}", t.elapsed())).unwrap();
    eprintln!("\n{} episodes in {:?}", recs.len(), t.elapsed());
    print!("{}", summary_csv(&summarize(&cfg, &recs)));
}
