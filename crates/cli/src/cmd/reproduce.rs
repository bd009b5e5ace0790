//! `gomdp reproduce`: rerun the thesis's experiments and write the report, one progress bar per
//! section with an estimate of the time left, or merge section records computed elsewhere.

use std::io::Write as _;
use std::path::PathBuf;
use std::sync::Mutex;
use std::time::Duration;

use clap::Args;
use gomdp_experiments::reproduce::{Options, Outcome, SectionEvent, format_duration};
use gomdp_experiments::{ReproduceContext, Scale};
use indicatif::{MultiProgress, ProgressBar, ProgressStyle};

/// Arguments of `gomdp reproduce`.
#[derive(Debug, Args)]
pub struct ReproduceArgs {
    /// Write the report (README.md, figures, records) into DIR [default: report, or report-thesis
    /// with --thesis-scale]; a folder holding another scale's or seed's sections is refused.
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
    /// Run at the thesis's scale (about 20 CPU minutes) instead of the quick default (seconds).
    #[arg(long)]
    thesis_scale: bool,
    /// Seed every experiment's random streams from SEED.
    #[arg(long, value_name = "SEED", default_value_t = 0)]
    seed: u64,
    /// Run only experiment NAME (repeatable), e.g. one section per machine; `--list` shows the names.
    #[arg(long, value_name = "NAME")]
    only: Vec<String>,
    /// Reuse sections already finished in the output folder for the same scale and seed.
    #[arg(long)]
    resume: bool,
    /// Delete sections of another scale or seed found in the output folder instead of refusing.
    #[arg(long)]
    replace: bool,
    /// Compute nothing: write the report from the finished section records in these folders
    /// (copied into the output folder), saying which sections are missing.
    #[arg(long, value_name = "DIR", num_args = 1.., conflicts_with_all = ["only", "resume", "report_only"])]
    merge: Vec<PathBuf>,
    /// Compute nothing: rewrite the report from the finished records in the output folder.
    #[arg(long, conflicts_with_all = ["only", "resume"])]
    report_only: bool,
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
    let scale = if args.thesis_scale { Scale::Thesis } else { Scale::Quick };
    let out = args.out.clone().unwrap_or_else(|| scale.default_out_dir());
    if args.shard_count > 1 || args.shard_index > 0 {
        return run_learning_shard(&args, scale, out);
    }
    let outcome = if args.report_only || !args.merge.is_empty() {
        let dirs = if args.merge.is_empty() { vec![out.clone()] } else { args.merge.clone() };
        gomdp_experiments::reproduce::merge(&out, &dirs, scale, args.seed, args.replace)?
    } else {
        run_sections(&args, scale, out)?
    };
    print_outcome(&outcome, scale);
    Ok(())
}

fn run_sections(args: &ReproduceArgs, scale: Scale, out: PathBuf) -> anyhow::Result<Outcome> {
    let multi = MultiProgress::new();
    let style = ProgressStyle::with_template("{prefix:<9} [{bar:30}] {pos}/{len} {msg:<32} {elapsed_precise} elapsed, about {eta} left")
        .unwrap_or_else(|_| ProgressStyle::default_bar())
        .progress_chars("=> ");
    // The bar of the section now running; sections report (step, done, total) through it.
    let bar: Mutex<Option<ProgressBar>> = Mutex::new(None);
    let say = |line: String| {
        if multi.is_hidden() {
            // A closed stdout (e.g. piped into `head`) must not stop the run.
            let _ = writeln!(std::io::stdout(), "{line}");
        } else {
            let _ = multi.println(line);
        }
    };
    let progress = |what: &str, done: u64, total: u64| {
        let Ok(bar) = bar.lock() else { return };
        if let Some(bar) = bar.as_ref() {
            if bar.length() != Some(total) {
                bar.set_length(total);
                bar.reset_eta();
            }
            bar.set_position(done);
            bar.set_message(what.to_owned());
        }
    };
    let ctx = ReproduceContext { out_dir: out.clone(), scale, seed: args.seed, progress: &progress };
    let on_event = |event: SectionEvent| match event {
        SectionEvent::Started(name) => {
            say(format!("{name}: running at {} scale", scale.name()));
            let b = multi.add(ProgressBar::new(1));
            b.set_style(style.clone());
            b.set_prefix(name.to_owned());
            b.enable_steady_tick(Duration::from_millis(500));
            if let Ok(mut slot) = bar.lock() {
                *slot = Some(b);
            }
        }
        SectionEvent::Finished(name, seconds) => {
            if let Some(b) = bar.lock().ok().and_then(|mut slot| slot.take()) {
                b.finish_and_clear();
                multi.remove(&b);
            }
            say(format!("{name}: finished in {}", format_duration(seconds)));
        }
        SectionEvent::Resumed(name, seconds) => say(format!("{name}: resumed from its record (computed in {})", format_duration(seconds))),
        SectionEvent::Recomputing(name, why) => say(format!("{name}: recomputing, {why}")),
    };
    let options = Options { only: args.only.clone(), resume: args.resume, replace: args.replace };
    let outcome = gomdp_experiments::reproduce::reproduce(&ctx, &options, &on_event);
    if let Some(b) = bar.lock().ok().and_then(|mut slot| slot.take()) {
        b.abandon();
    }
    Ok(outcome?)
}

/// Makes this worker's shard of the learning runs (heat-ppo, chem-learn) and writes no report.
fn run_learning_shard(args: &ReproduceArgs, scale: Scale, out: PathBuf) -> anyhow::Result<()> {
    let bar = ProgressBar::new(1);
    bar.set_style(
        ProgressStyle::with_template("{msg:<32} [{bar:30}] {pos}/{len} {elapsed_precise} elapsed, about {eta} left")
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
    );
    let progress = |what: &str, done: u64, total: u64| {
        bar.set_length(total);
        bar.set_position(done);
        bar.set_message(what.to_owned());
    };
    let ctx = ReproduceContext { out_dir: out.clone(), scale, seed: args.seed, progress: &progress };
    let selection = gomdp_experiments::learn::ShardSelection::new(args.shard_index, args.shard_count)?;
    let (ran, total) = gomdp_experiments::reproduce::run_learning_shard(&ctx, &args.only, selection)?;
    bar.finish_and_clear();
    println!(
        "shard {}/{}: ran {ran} of its {total} learning runs (the rest were finished) under {}; \
         once every shard is done, `gomdp reproduce` with the same scale and seed writes the report",
        args.shard_index,
        args.shard_count,
        out.display()
    );
    Ok(())
}

fn print_outcome(outcome: &Outcome, scale: Scale) {
    let mut out = std::io::stdout();
    let _ = writeln!(out, "report written to {} ({} scale, {} sections)", outcome.report.display(), scale.name(), outcome.included.len());
    for (name, why) in &outcome.missing {
        let _ = writeln!(out, "missing section {name}: {why}");
    }
}
