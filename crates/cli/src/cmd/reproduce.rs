//! `gomdp reproduce`: rerun the thesis's experiments and write the report.

use std::path::PathBuf;
use std::sync::Mutex;
use std::time::Duration;

use clap::Args;
use gomdp_experiments::{ReproduceContext, Scale};
use indicatif::{MultiProgress, ProgressBar, ProgressStyle};

/// Arguments of `gomdp reproduce`.
#[derive(Debug, Args)]
pub struct ReproduceArgs {
    /// Write the report (README.md, figures, records) into DIR.
    #[arg(long, value_name = "DIR", default_value = "report")]
    out: PathBuf,
    /// Run at the thesis's scale (hours) instead of the quick default (about a minute).
    #[arg(long)]
    thesis_scale: bool,
    /// Seed every experiment's random streams from SEED.
    #[arg(long, value_name = "SEED", default_value_t = 0)]
    seed: u64,
    /// Run only experiment NAME (repeatable); `--list` shows the names.
    #[arg(long, value_name = "NAME")]
    only: Vec<String>,
    /// Reuse sections already finished in DIR for the same scale and seed.
    #[arg(long)]
    resume: bool,
    /// List the experiments and exit.
    #[arg(long)]
    list: bool,
    /// Split the learning runs (heat-ppo, chem-learn) over K workers; with K > 1 this worker
    /// makes only its shard's runs (finished ones are skipped) and writes no report: run every
    /// index 0..K into one DIR, then `gomdp reproduce` with the same scale and seed draws the report.
    #[arg(long, value_name = "K", default_value_t = 1)]
    shard_count: usize,
    /// This worker's shard: it makes the runs whose number is I modulo K.
    #[arg(long, value_name = "I", default_value_t = 0)]
    shard_index: usize,
}

/// Runs `gomdp reproduce`.
pub fn run(args: ReproduceArgs) -> anyhow::Result<()> {
    if args.list {
        for exp in gomdp_experiments::reproduce::experiments() {
            println!("{:<12} {}", exp.name, exp.description);
        }
        return Ok(());
    }
    let multi = MultiProgress::new();
    let bars: Mutex<Vec<(String, ProgressBar)>> = Mutex::new(Vec::new());
    let style = ProgressStyle::with_template("{spinner} {prefix:<10} {msg:<28} [{bar:30}] {pos}/{len} {elapsed}")
        .unwrap_or_else(|_| ProgressStyle::default_bar())
        .progress_chars("=> ");
    let progress = |label: &str, done: u64, total: u64| {
        let Ok(mut bars) = bars.lock() else { return };
        if let Some((_, bar)) = bars.iter().find(|(l, _)| l == label) {
            bar.set_length(total);
            bar.set_position(done);
            return;
        }
        let bar = multi.add(ProgressBar::new(total));
        bar.set_style(style.clone());
        bar.set_prefix("");
        bar.set_message(label.to_owned());
        bar.set_position(done);
        bars.push((label.to_owned(), bar));
    };
    let ctx = ReproduceContext {
        out_dir: args.out.clone(),
        scale: if args.thesis_scale { Scale::Thesis } else { Scale::Quick },
        seed: args.seed,
        progress: &progress,
    };
    if args.shard_count > 1 || args.shard_index > 0 {
        let selection = gomdp_experiments::learn::ShardSelection::new(args.shard_index, args.shard_count)?;
        let (ran, total) = gomdp_experiments::reproduce::run_learning_shard(&ctx, &args.only, selection)?;
        if let Ok(bars) = bars.lock() {
            for (_, bar) in bars.iter() {
                bar.finish_and_clear();
            }
        }
        println!(
            "shard {}/{}: ran {ran} of its {total} learning runs (the rest were finished) under {}; \
             once every shard is done, `gomdp reproduce` with the same scale and seed writes the report",
            args.shard_index, args.shard_count, args.out.display()
        );
        return Ok(());
    }
    let section_bar = multi.add(ProgressBar::new_spinner());
    section_bar.enable_steady_tick(Duration::from_millis(200));
    let on_section = |name: &str, done: bool| {
        if done {
            section_bar.println(format!("finished {name}"));
        } else {
            section_bar.set_message(format!("running {name}"));
        }
    };
    let path = gomdp_experiments::reproduce::reproduce(&ctx, &args.only, args.resume, &on_section)?;
    section_bar.finish_and_clear();
    if let Ok(bars) = bars.lock() {
        for (_, bar) in bars.iter() {
            bar.finish_and_clear();
        }
    }
    println!("report written to {}", path.display());
    Ok(())
}
