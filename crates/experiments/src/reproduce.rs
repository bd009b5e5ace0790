//! `gomdp reproduce`: every experiment in turn, each section saved as it completes so that an
//! interrupted run resumes where it stopped.

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::report::{ReproduceContext, Scale, Section, save, write_report};

/// One experiment of the report.
pub struct Experiment {
    /// Short name: the section's subdirectory and the `--only` key.
    pub name: &'static str,
    /// What it reproduces.
    pub description: &'static str,
    /// Runs it.
    pub run: fn(&ReproduceContext) -> Result<Section>,
}

/// Every experiment, in report order (data flows: models -> solvers -> environments -> analysis).
#[must_use]
pub fn experiments() -> Vec<Experiment> {
    vec![
        Experiment { name: "solve", description: "chapter 2: exact MDP and POMDP solvers, the value-iteration bound", run: crate::solve::reproduce },
        Experiment { name: "analysis", description: "chapter 3: topology, path classes, sample-complexity bounds", run: crate::analysis::reproduce },
        Experiment { name: "heat", description: "chapter 4: the model heat engine, reference cycles, evolution", run: crate::heat::reproduce },
        Experiment { name: "heat-ppo", description: "chapter 4: PPO on the MDP heat engine beside evolution, the Stirling trap", run: crate::heat_ppo::reproduce },
        Experiment { name: "nav", description: "chapter 5: nautical navigation with controlled sensing", run: crate::nav::reproduce },
        Experiment { name: "chem", description: "chapter 6: the ChemGymRL reaction bench", run: crate::chem::reproduce },
        Experiment { name: "chem-lab", description: "chapter 6: extraction, distillation and the lab workflows", run: crate::chem_lab::reproduce },
        Experiment { name: "chem-learn", description: "chapter 6: PPO, PPO-XL, A2C, DQN, SAC, TD3 on RxN, ExT and DiT", run: crate::chem_learn::reproduce },
    ]
}

/// The learning runs of the sections that train agents (`heat-ppo`, `chem-learn`) at `ctx`'s
/// scale and seed: (section name, the directory of its runs, its runs in shard order).
#[must_use]
pub fn learning_runs(ctx: &ReproduceContext) -> Vec<(&'static str, std::path::PathBuf, Vec<crate::learn::RunSpec>)> {
    let heat = crate::heat_ppo::ppo_spec(ctx.scale, gomdp_core::derive_seed(ctx.seed, 40));
    let plan = crate::chem_learn::Plan::of(ctx.scale);
    vec![
        ("heat-ppo", ctx.out_dir.join("heat-ppo").join("runs"), vec![heat]),
        ("chem-learn", ctx.out_dir.join("chem-learn").join("runs"), crate::chem_learn::specs(&plan, ctx.scale, ctx.seed)),
    ]
}

/// Runs shard `selection` of the learning runs of the sections in `only` (all when empty),
/// skipping finished runs, and writes no report: run this on K machines or processes with
/// indices 0..K into one directory (or merge the directories), then `reproduce` finds every run
/// finished and only draws. Returns (runs made, runs of this shard).
pub fn run_learning_shard(ctx: &ReproduceContext, only: &[String], selection: crate::learn::ShardSelection) -> Result<(usize, usize)> {
    let (mut ran, mut total) = (0, 0);
    for (name, root, specs) in learning_runs(ctx) {
        if !only.is_empty() && !only.iter().any(|o| o == name) {
            continue;
        }
        total += specs.iter().enumerate().filter(|(i, s)| selection.contains(*i) && s.algo.available()).count();
        ran += crate::learn::run_specs(&specs, &root, selection, true, ctx.progress)?;
    }
    Ok((ran, total))
}

/// A finished section as stored on disk (`<out>/<name>/section.json`).
#[derive(Serialize, Deserialize)]
struct SectionRecord {
    format_version: u32,
    name: String,
    scale: String,
    seed: u64,
    section: Section,
}

fn scale_name(scale: Scale) -> &'static str {
    match scale {
        Scale::Quick => "quick",
        Scale::Thesis => "thesis",
    }
}

/// Runs the experiments named in `only` (all when empty) and writes `README.md` in `ctx.out_dir`.
///
/// With `resume`, a section whose record exists for the same scale and seed is read back instead
/// of recomputed. `on_section(name, done)` is called before (`false`) and after (`true`) each.
pub fn reproduce(ctx: &ReproduceContext, only: &[String], resume: bool, on_section: &dyn Fn(&str, bool)) -> Result<std::path::PathBuf> {
    let all = experiments();
    for name in only {
        if !all.iter().any(|e| e.name == name) {
            let known: Vec<&str> = all.iter().map(|e| e.name).collect();
            return Err(Error::Config(format!("unknown experiment `{name}`; known: {}", known.join(", "))));
        }
    }
    let mut sections = Vec::new();
    for exp in all.iter().filter(|e| only.is_empty() || only.iter().any(|o| o == e.name)) {
        on_section(exp.name, false);
        let record_path = ctx.subdir(exp.name)?.join("section.json");
        let cached = if resume { read_record(&record_path, ctx) } else { None };
        let section = match cached {
            Some(section) => section,
            None => {
                let section = (exp.run)(ctx)?;
                let record = SectionRecord {
                    format_version: 1,
                    name: exp.name.to_owned(),
                    scale: scale_name(ctx.scale).to_owned(),
                    seed: ctx.seed,
                    section: section.clone(),
                };
                let json = serde_json::to_vec_pretty(&record).map_err(|e| Error::Json { path: record_path.clone(), source: e })?;
                save(&record_path, &json)?;
                section
            }
        };
        on_section(exp.name, true);
        sections.push(section);
    }
    let preamble = format!(
        "Reproduction of the experiments of *Understanding Problem Difficulty in Reinforcement Learning* \
         at {} scale with seed {}. Regenerate with `gomdp reproduce{}`.",
        scale_name(ctx.scale),
        ctx.seed,
        if ctx.scale == Scale::Thesis { " --thesis-scale" } else { "" }
    );
    write_report(&ctx.out_dir, "gomdp reproduction report", &preamble, &sections)
}

fn read_record(path: &Path, ctx: &ReproduceContext) -> Option<Section> {
    let bytes = std::fs::read(path).ok()?;
    let record: SectionRecord = serde_json::from_slice(&bytes).ok()?;
    (record.format_version == 1 && record.scale == scale_name(ctx.scale) && record.seed == ctx.seed).then_some(record.section)
}
