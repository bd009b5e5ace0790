//! `gomdp reproduce`: every experiment in turn, each section saved as a checked record as it
//! completes, so that an interrupted run resumes where it stopped, sections run as separate shards
//! (processes or machines) and a merge turns the finished records into one report.
//!
//! A report folder holds one run: one scale and one seed.
//! Its `reproduce.json` says which, and a folder holding another run's sections is refused unless
//! the caller asks to replace them, so quick and thesis results never mix.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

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

/// The record format written by this version.
const FORMAT_VERSION: u32 = 2;

/// The file in a report folder that names its run.
const RUN_FILE: &str = "reproduce.json";

/// A finished section as stored on disk (`<out>/<name>/section.json`).
///
/// `section_bytes` and `checksum` (64-bit FNV-1a, hex) are taken over the compact JSON of
/// `section`, so a record cut short or edited is never read as a finished section.
#[derive(Serialize, Deserialize)]
struct SectionRecord {
    format_version: u32,
    name: String,
    scale: String,
    seed: u64,
    seconds: f64,
    section_bytes: usize,
    checksum: String,
    section: Section,
}

/// The run a report folder holds (`<out>/reproduce.json`).
#[derive(Serialize, Deserialize, PartialEq, Eq)]
struct RunRecord {
    format_version: u32,
    scale: String,
    seed: u64,
}

/// 64-bit FNV-1a of `bytes`, as 16 hex digits.
fn fnv1a(bytes: &[u8]) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    format!("{h:016x}")
}

/// What a section record on disk holds.
#[derive(Debug)]
pub enum RecordState {
    /// No record.
    Missing,
    /// A complete record of the run asked for; `seconds` is how long the section took.
    Finished {
        /// The section.
        section: Section,
        /// Its computing time in seconds.
        seconds: f64,
    },
    /// A complete record of another run.
    OtherRun {
        /// Its scale.
        scale: String,
        /// Its seed.
        seed: u64,
    },
    /// A record that cannot be trusted: cut short, edited, or of another format.
    Damaged(String),
}

/// Reads and checks the record of section `name` in `dir`.
#[must_use]
pub fn read_record(dir: &Path, name: &str, scale: Scale, seed: u64) -> RecordState {
    let path = dir.join(name).join("section.json");
    let Ok(bytes) = std::fs::read(&path) else { return RecordState::Missing };
    let record: SectionRecord = match serde_json::from_slice(&bytes) {
        Ok(r) => r,
        Err(e) => return RecordState::Damaged(format!("{}: not a complete record ({e})", path.display())),
    };
    if record.format_version != FORMAT_VERSION {
        return RecordState::Damaged(format!("{}: record format {} (this version writes {FORMAT_VERSION})", path.display(), record.format_version));
    }
    if record.name != name {
        return RecordState::Damaged(format!("{}: record of section `{}`, expected `{name}`", path.display(), record.name));
    }
    let compact = match serde_json::to_vec(&record.section) {
        Ok(c) => c,
        Err(e) => return RecordState::Damaged(format!("{}: {e}", path.display())),
    };
    if compact.len() != record.section_bytes || fnv1a(&compact) != record.checksum {
        return RecordState::Damaged(format!("{}: checksum or length does not match the section it holds", path.display()));
    }
    if record.scale != scale.name() || record.seed != seed {
        return RecordState::OtherRun { scale: record.scale, seed: record.seed };
    }
    RecordState::Finished { section: record.section, seconds: record.seconds }
}

fn write_record(dir: &Path, name: &str, scale: Scale, seed: u64, seconds: f64, section: &Section) -> Result<()> {
    let sub = dir.join(name);
    std::fs::create_dir_all(&sub).map_err(|e| Error::io(&sub, e))?;
    let path = sub.join("section.json");
    let compact = serde_json::to_vec(section).map_err(|e| Error::Json { path: path.clone(), source: e })?;
    let record = SectionRecord {
        format_version: FORMAT_VERSION,
        name: name.to_owned(),
        scale: scale.name().to_owned(),
        seed,
        seconds,
        section_bytes: compact.len(),
        checksum: fnv1a(&compact),
        section: section.clone(),
    };
    let json = serde_json::to_vec_pretty(&record).map_err(|e| Error::Json { path: path.clone(), source: e })?;
    save(&path, &json)
}

/// What happens to one section, for the caller's progress display.
#[derive(Debug, Clone, Copy)]
pub enum SectionEvent<'a> {
    /// The section starts computing.
    Started(&'a str),
    /// The section's finished record was read back (`--resume`); it took `seconds` when computed.
    Resumed(&'a str, f64),
    /// A damaged record is ignored and the section recomputed; the text says why.
    Recomputing(&'a str, &'a str),
    /// The section finished computing in `seconds`.
    Finished(&'a str, f64),
}

/// How to run the report.
#[derive(Debug, Clone, Default)]
pub struct Options {
    /// Run only these experiments (all when empty); the report still shows every finished one.
    pub only: Vec<String>,
    /// Read back sections already finished for the same scale and seed instead of recomputing.
    pub resume: bool,
    /// Delete the sections of another scale or seed found in the output folder instead of refusing.
    pub replace: bool,
}

/// The report written, and what is in it.
#[derive(Debug, Clone)]
pub struct Outcome {
    /// `README.md` of the report.
    pub report: PathBuf,
    /// Sections in the report.
    pub included: Vec<String>,
    /// Sections without a finished record of this run, with why.
    pub missing: Vec<(String, String)>,
}

fn check_only(all: &[Experiment], only: &[String]) -> Result<()> {
    for name in only {
        if !all.iter().any(|e| e.name == name) {
            let known: Vec<&str> = all.iter().map(|e| e.name).collect();
            return Err(Error::Config(format!("unknown experiment `{name}`; known: {}", known.join(", "))));
        }
    }
    Ok(())
}

/// Makes sure `out` holds nothing but sections of this run (deleting the others with `replace`,
/// refusing otherwise) and records the run in `out/reproduce.json`.
fn claim_folder(out: &Path, all: &[Experiment], scale: Scale, seed: u64, replace: bool) -> Result<()> {
    if out.exists() && !out.is_dir() {
        return Err(Error::Config(format!("output folder {} is a file: Not a directory", out.display())));
    }
    std::fs::create_dir_all(out).map_err(|e| Error::io(out, e))?;
    let run_path = out.join(RUN_FILE);
    let mut others = Vec::new();
    if let Ok(bytes) = std::fs::read(&run_path) {
        let old: RunRecord = serde_json::from_slice(&bytes).map_err(|e| Error::Json { path: run_path.clone(), source: e })?;
        if old.scale != scale.name() || old.seed != seed {
            others.push(format!("the folder ({} scale, seed {})", old.scale, old.seed));
        }
    }
    let mut other_sections = Vec::new();
    for exp in all {
        if let RecordState::OtherRun { scale: s, seed: d } = read_record(out, exp.name, scale, seed) {
            others.push(format!("`{}` ({s} scale, seed {d})", exp.name));
            other_sections.push(exp.name);
        }
    }
    if !others.is_empty() {
        if !replace {
            return Err(Error::Config(format!(
                "{} holds another run: {}; this run is {} scale with seed {seed}. \
                 Write it elsewhere with --out DIR, or pass --replace to delete the other run's sections",
                out.display(),
                others.join(", "),
                scale.name()
            )));
        }
        for name in other_sections {
            let dir = out.join(name);
            std::fs::remove_dir_all(&dir).map_err(|e| Error::io(&dir, e))?;
        }
    }
    let run = RunRecord { format_version: FORMAT_VERSION, scale: scale.name().to_owned(), seed };
    let json = serde_json::to_vec_pretty(&run).map_err(|e| Error::Json { path: run_path.clone(), source: e })?;
    save(&run_path, &json)
}

/// Runs the experiments of `options.only` (all when empty) into `ctx.out_dir`, then writes the
/// report from every finished section of this run there; see [`run_experiments`].
pub fn reproduce(ctx: &ReproduceContext, options: &Options, on_event: &dyn Fn(SectionEvent)) -> Result<Outcome> {
    run_experiments(ctx, &experiments(), options, on_event)
}

/// [`reproduce`] over an explicit list of experiments.
///
/// Each section computed is stored as a checked record (`<out>/<name>/section.json`) as soon as
/// it finishes.
/// With `options.resume`, a section whose record is complete and of the same scale and seed is
/// read back instead of recomputed; a damaged record is recomputed.
/// The report lists the sections that have no finished record yet.
pub fn run_experiments(ctx: &ReproduceContext, all: &[Experiment], options: &Options, on_event: &dyn Fn(SectionEvent)) -> Result<Outcome> {
    check_only(all, &options.only)?;
    claim_folder(&ctx.out_dir, all, ctx.scale, ctx.seed, options.replace)?;
    for exp in all.iter().filter(|e| options.only.is_empty() || options.only.iter().any(|o| o == e.name)) {
        if options.resume {
            match read_record(&ctx.out_dir, exp.name, ctx.scale, ctx.seed) {
                RecordState::Finished { seconds, .. } => {
                    on_event(SectionEvent::Resumed(exp.name, seconds));
                    continue;
                }
                RecordState::Damaged(why) => on_event(SectionEvent::Recomputing(exp.name, &why)),
                RecordState::Missing | RecordState::OtherRun { .. } => {}
            }
        }
        on_event(SectionEvent::Started(exp.name));
        let started = std::time::Instant::now();
        let section = (exp.run)(ctx)?;
        let seconds = started.elapsed().as_secs_f64();
        write_record(&ctx.out_dir, exp.name, ctx.scale, ctx.seed, seconds, &section)?;
        on_event(SectionEvent::Finished(exp.name, seconds));
    }
    assemble(&ctx.out_dir, all, ctx.scale, ctx.seed)
}

/// Turns the finished section records of `scale` and `seed` found in `dirs` into one report in
/// `out`, without recomputing anything: each section's folder is copied into `out` (the first
/// folder of `dirs` holding a finished record wins) and the report lists the sections that none of
/// them has finished.
/// `out` may be one of `dirs`; it must not hold another run unless `replace`.
pub fn merge(out: &Path, dirs: &[PathBuf], scale: Scale, seed: u64, replace: bool) -> Result<Outcome> {
    merge_experiments(out, dirs, &experiments(), scale, seed, replace)
}

/// [`merge`] over an explicit list of experiments.
pub fn merge_experiments(out: &Path, dirs: &[PathBuf], all: &[Experiment], scale: Scale, seed: u64, replace: bool) -> Result<Outcome> {
    for dir in dirs {
        if !dir.is_dir() {
            return Err(Error::Config(format!("{}: no such report folder to merge", dir.display())));
        }
    }
    claim_folder(out, all, scale, seed, replace)?;
    let out_canon = std::fs::canonicalize(out).map_err(|e| Error::io(out, e))?;
    let mut reasons = Vec::new();
    for exp in all {
        if matches!(read_record(out, exp.name, scale, seed), RecordState::Finished { .. }) {
            continue;
        }
        for dir in dirs {
            let canon = std::fs::canonicalize(dir).map_err(|e| Error::io(dir, e))?;
            if canon == out_canon {
                continue;
            }
            match read_record(dir, exp.name, scale, seed) {
                RecordState::Finished { .. } => {
                    let target = out.join(exp.name);
                    if target.exists() {
                        std::fs::remove_dir_all(&target).map_err(|e| Error::io(&target, e))?;
                    }
                    copy_dir(&dir.join(exp.name), &target)?;
                    break;
                }
                RecordState::Damaged(why) => reasons.push((exp.name.to_owned(), format!("refused {why}"))),
                RecordState::OtherRun { scale: s, seed: d } => {
                    reasons.push((exp.name.to_owned(), format!("{} holds it for another run ({s} scale, seed {d})", dir.display())));
                }
                RecordState::Missing => {}
            }
        }
    }
    assemble_with(out, all, scale, seed, &reasons)
}

fn copy_dir(from: &Path, to: &Path) -> Result<()> {
    std::fs::create_dir_all(to).map_err(|e| Error::io(to, e))?;
    for entry in std::fs::read_dir(from).map_err(|e| Error::io(from, e))? {
        let entry = entry.map_err(|e| Error::io(from, e))?;
        let path = entry.path();
        let target = to.join(entry.file_name());
        let kind = entry.file_type().map_err(|e| Error::io(&path, e))?;
        if kind.is_dir() {
            copy_dir(&path, &target)?;
        } else {
            std::fs::copy(&path, &target).map_err(|e| Error::io(&path, e))?;
        }
    }
    Ok(())
}

/// Writes `out/README.md` from the finished records of this run in `out`.
fn assemble(out: &Path, all: &[Experiment], scale: Scale, seed: u64) -> Result<Outcome> {
    assemble_with(out, all, scale, seed, &[])
}

/// [`assemble`], giving `reasons` (section, why) instead of "not run yet" for missing sections.
fn assemble_with(out: &Path, all: &[Experiment], scale: Scale, seed: u64, reasons: &[(String, String)]) -> Result<Outcome> {
    let mut sections = Vec::new();
    let mut included = Vec::new();
    let mut missing = Vec::new();
    let mut timing = String::from("| section | computed in |\n|---|---|\n");
    for exp in all {
        match read_record(out, exp.name, scale, seed) {
            RecordState::Finished { section, seconds } => {
                let _ = writeln!(timing, "| {} | {} |", exp.name, format_duration(seconds));
                sections.push(section);
                included.push(exp.name.to_owned());
            }
            RecordState::Missing => {
                let why: Vec<&str> = reasons.iter().filter(|(n, _)| n == exp.name).map(|(_, w)| w.as_str()).collect();
                let why = if why.is_empty() { "not run yet".to_owned() } else { why.join("; ") };
                missing.push((exp.name.to_owned(), why));
            }
            RecordState::OtherRun { scale: s, seed: d } => missing.push((exp.name.to_owned(), format!("its record is of another run ({s} scale, seed {d})"))),
            RecordState::Damaged(why) => missing.push((exp.name.to_owned(), why)),
        }
    }
    let flag = if scale == Scale::Thesis { " --thesis-scale" } else { "" };
    let mut preamble = format!(
        "Reproduction of the experiments of *Understanding Problem Difficulty in Reinforcement Learning* \
         at {} scale with run seed {seed}; every random stream of a section is derived from the run seed. \
         Regenerate with `gomdp reproduce{flag} --seed {seed}`.\n\n{timing}",
        scale.name(),
    );
    if !missing.is_empty() {
        let _ = writeln!(preamble, "\n**Missing sections** (run them with `gomdp reproduce{flag} --seed {seed} --only NAME`, or merge the folders that hold them with `--merge DIR...`):\n");
        for (name, why) in &missing {
            let _ = writeln!(preamble, "- `{name}`: {why}");
        }
    }
    let report = write_report(out, "gomdp reproduction report", preamble.trim_end(), &sections)?;
    Ok(Outcome { report, included, missing })
}

/// `12.3 s`, `4 min 05 s` or `2 h 03 min`.
#[must_use]
pub fn format_duration(seconds: f64) -> String {
    if seconds < 60.0 {
        return format!("{seconds:.1} s");
    }
    // Whole seconds of a finite, non-negative duration fit u64.
    #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
    let s = seconds.round() as u64;
    if s < 3600 { format!("{} min {:02} s", s / 60, s % 60) } else { format!("{} h {:02} min", s / 3600, (s % 3600) / 60) }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::report::Figure;

    fn fake(ctx: &ReproduceContext, name: &str) -> Result<Section> {
        let dir = ctx.subdir(name)?;
        let file = dir.join("data.txt");
        let text = format!("{name} {} {}", ctx.scale.name(), ctx.seed);
        save(&file, text.as_bytes())?;
        (ctx.progress)(name, 1, 1);
        Ok(Section { title: format!("{name} at {} scale", ctx.scale.name()), body: text, tables: vec![], figures: vec![Figure { path: PathBuf::from(name).join("data.txt"), caption: name.into() }] })
    }
    fn alpha(ctx: &ReproduceContext) -> Result<Section> {
        fake(ctx, "alpha")
    }
    fn beta(ctx: &ReproduceContext) -> Result<Section> {
        fake(ctx, "beta")
    }
    fn failing(_: &ReproduceContext) -> Result<Section> {
        Err(Error::Config("must not run".into()))
    }
    fn list(run_beta: fn(&ReproduceContext) -> Result<Section>) -> Vec<Experiment> {
        vec![Experiment { name: "alpha", description: "a", run: alpha }, Experiment { name: "beta", description: "b", run: run_beta }]
    }

    fn temp(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("gomdp-reproduce-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        dir
    }

    fn run(out: &Path, scale: Scale, seed: u64, all: &[Experiment], options: &Options) -> Result<Outcome> {
        let ctx = ReproduceContext { out_dir: out.to_path_buf(), scale, seed, progress: &|_, _, _| {} };
        run_experiments(&ctx, all, options, &|_| {})
    }

    fn only(name: &str) -> Options {
        Options { only: vec![name.into()], ..Options::default() }
    }

    #[test]
    fn default_folders_keep_the_scales_apart() {
        assert_ne!(Scale::Quick.default_out_dir(), Scale::Thesis.default_out_dir());
        assert_eq!(Scale::Quick.default_out_dir(), PathBuf::from("report"));
    }

    #[test]
    fn a_folder_of_another_scale_is_refused_unless_replaced() {
        let out = temp("scales");
        run(&out, Scale::Quick, 0, &list(beta), &Options::default()).unwrap();
        let err = run(&out, Scale::Thesis, 0, &list(beta), &only("alpha")).unwrap_err().to_string();
        assert!(err.contains("holds another run") && err.contains("quick scale") && err.contains("--replace"), "{err}");
        // Another seed is another run too.
        assert!(run(&out, Scale::Quick, 1, &list(beta), &only("alpha")).is_err());
        // Nothing was touched by the refused runs.
        assert_eq!(std::fs::read_to_string(out.join("alpha/data.txt")).unwrap(), "alpha quick 0");
        // With --replace the quick sections go: the report holds thesis alpha and lists beta missing.
        let outcome = run(&out, Scale::Thesis, 0, &list(beta), &Options { replace: true, ..only("alpha") }).unwrap();
        assert_eq!(outcome.included, vec!["alpha"]);
        assert_eq!(outcome.missing.len(), 1);
        assert_eq!(outcome.missing[0].0, "beta");
        assert!(!out.join("beta").exists());
        let readme = std::fs::read_to_string(out.join("README.md")).unwrap();
        assert!(readme.contains("thesis scale") && !readme.contains("quick"), "{readme}");
        let _ = std::fs::remove_dir_all(&out);
    }

    #[test]
    fn resume_skips_finished_sections_and_recomputes_damaged_ones() {
        let out = temp("resume");
        run(&out, Scale::Thesis, 3, &list(beta), &Options::default()).unwrap();
        // Both finished: a resumed run computes nothing (beta would fail if it ran).
        let events = std::sync::Mutex::new(Vec::new());
        let ctx = ReproduceContext { out_dir: out.clone(), scale: Scale::Thesis, seed: 3, progress: &|_, _, _| {} };
        let resume = Options { resume: true, ..Options::default() };
        let outcome = run_experiments(&ctx, &list(failing), &resume, &|e| events.lock().unwrap().push(format!("{e:?}"))).unwrap();
        assert_eq!(outcome.included, vec!["alpha", "beta"]);
        assert!(events.lock().unwrap().iter().all(|e| e.starts_with("Resumed")), "{:?}", events.lock().unwrap());
        // A record cut short (as by a crash mid-write without the rename) is not read as finished.
        let record = out.join("beta/section.json");
        let bytes = std::fs::read(&record).unwrap();
        std::fs::write(&record, &bytes[..bytes.len() / 2]).unwrap();
        assert!(matches!(read_record(&out, "beta", Scale::Thesis, 3), RecordState::Damaged(_)));
        assert!(run(&out, Scale::Thesis, 3, &list(failing), &resume).is_err(), "a damaged beta must be recomputed");
        let outcome = run(&out, Scale::Thesis, 3, &list(beta), &resume).unwrap();
        assert_eq!(outcome.included, vec!["alpha", "beta"]);
        let _ = std::fs::remove_dir_all(&out);
    }

    #[test]
    fn an_edited_record_fails_its_checksum() {
        let out = temp("checksum");
        run(&out, Scale::Quick, 0, &list(beta), &Options::default()).unwrap();
        let record = out.join("alpha/section.json");
        let text = std::fs::read_to_string(&record).unwrap().replace("alpha quick 0", "alpha quick 9");
        std::fs::write(&record, text).unwrap();
        let RecordState::Damaged(why) = read_record(&out, "alpha", Scale::Quick, 0) else { panic!("edited record accepted") };
        assert!(why.contains("checksum"), "{why}");
        let _ = std::fs::remove_dir_all(&out);
    }

    #[test]
    fn merge_joins_sections_from_two_folders_without_recomputing() {
        let (a, b, merged) = (temp("shard-a"), temp("shard-b"), temp("merged"));
        run(&a, Scale::Thesis, 7, &list(beta), &only("alpha")).unwrap();
        let partial = run(&b, Scale::Thesis, 7, &list(beta), &only("beta")).unwrap();
        assert_eq!(partial.missing.iter().map(|m| m.0.as_str()).collect::<Vec<_>>(), vec!["alpha"]);
        let b_readme = std::fs::read_to_string(b.join("README.md")).unwrap();
        assert!(b_readme.contains("Missing sections") && b_readme.contains("`alpha`: not run yet"), "{b_readme}");
        // Merging computes nothing: both experiments would fail if run.
        let no_runs = vec![Experiment { name: "alpha", description: "a", run: failing }, Experiment { name: "beta", description: "b", run: failing }];
        let outcome = merge_experiments(&merged, &[a.clone(), b.clone()], &no_runs, Scale::Thesis, 7, false).unwrap();
        assert_eq!(outcome.included, vec!["alpha", "beta"]);
        assert!(outcome.missing.is_empty());
        assert_eq!(std::fs::read_to_string(merged.join("beta/data.txt")).unwrap(), "beta thesis 7");
        let readme = std::fs::read_to_string(merged.join("README.md")).unwrap();
        assert!(readme.contains("## alpha at thesis scale") && readme.contains("## beta at thesis scale") && !readme.contains("Missing"), "{readme}");
        // Merging a quick folder into the thesis one takes nothing from it.
        let quick = temp("shard-quick");
        run(&quick, Scale::Quick, 7, &list(beta), &Options::default()).unwrap();
        let other = merge_experiments(&temp("merged-2"), std::slice::from_ref(&quick), &no_runs, Scale::Thesis, 7, false).unwrap();
        assert!(other.included.is_empty());
        assert_eq!(other.missing.len(), 2);
        assert!(other.missing[0].1.contains("another run"), "{:?}", other.missing);
        // A partial record is refused: the section is reported missing with the reason.
        let record = a.join("alpha/section.json");
        let bytes = std::fs::read(&record).unwrap();
        std::fs::write(&record, &bytes[..bytes.len() - 10]).unwrap();
        let fresh = temp("merged-3");
        let refused = merge_experiments(&fresh, &[a.clone(), b.clone()], &no_runs, Scale::Thesis, 7, false).unwrap();
        assert_eq!(refused.included, vec!["beta"]);
        assert!(refused.missing[0].1.contains("not a complete record"), "{:?}", refused.missing);
        assert!(merge_experiments(&fresh, &[temp("absent")], &no_runs, Scale::Thesis, 7, false).is_err());
        for d in [a, b, merged, quick, temp("merged-2"), fresh] {
            let _ = std::fs::remove_dir_all(d);
        }
    }

    #[test]
    fn durations_read_naturally() {
        assert_eq!(format_duration(12.34), "12.3 s");
        assert_eq!(format_duration(245.0), "4 min 05 s");
        assert_eq!(format_duration(7380.0), "2 h 03 min");
    }
}
