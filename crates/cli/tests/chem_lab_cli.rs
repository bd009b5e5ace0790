//! `gomdp chem run` and `gomdp chem replay` on the extraction and distillation benches, run as
//! the built binary: `run` prints what `chem extract` / `chem distill` print,
//! `replay` reproduces the docs/chemgymrl-reference.md §9 reference returns and conserves every material, and bad input
//! is a clear error, never a panic.

use std::path::PathBuf;
use std::process::{Command, Output};

use serde_json::Value;

fn gomdp(args: &[&str]) -> Output {
    let out = Command::new(env!("CARGO_BIN_EXE_gomdp")).args(args).output();
    let out = out.unwrap_or_else(|err| panic!("cannot run gomdp {args:?}: {err}"));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!stderr.contains("panicked"), "gomdp {args:?} panicked: {stderr}");
    out
}

fn stdout_of(args: &[&str]) -> String {
    let out = gomdp(args);
    assert!(out.status.success(), "gomdp {args:?} failed: {}", String::from_utf8_lossy(&out.stderr));
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// Writes `text` to a file of its own under the test's temporary folder.
fn actions_file(name: &str, text: &str) -> PathBuf {
    let path = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("chem_lab_cli-{}-{name}.json", std::process::id()));
    std::fs::write(&path, text).unwrap_or_else(|err| panic!("cannot write {}: {err}", path.display()));
    path
}

/// The per-target mean returns of a `run` / `extract` / `distill` table.
fn mean_returns(table: &str) -> Vec<(String, f64)> {
    table
        .lines()
        .skip_while(|l| !l.starts_with("target "))
        .skip(1)
        .filter_map(|l| {
            let cols: Vec<&str> = l.split_whitespace().collect();
            let mean = cols.get(cols.len().checked_sub(3)?)?.parse().ok()?;
            Some((cols[..cols.len() - 4].join(" "), mean))
        })
        .collect()
}

/// `gomdp chem run <run_args>` prints exactly what `gomdp chem <lab_args>` prints, and its mean
/// return per target is `expect` (target, reference return) within 1.5e-6.
fn check_run(run_args: &[&str], lab_args: &[&str], expect: &[(&str, f64)]) {
    let run = stdout_of(&[&["chem", "run"], run_args].concat());
    let lab = stdout_of(&[&["chem"], lab_args].concat());
    assert_eq!(run, lab, "chem run {run_args:?} and chem {lab_args:?} differ");
    let means = mean_returns(&run);
    for (target, reference) in expect {
        let got = means.iter().find(|(t, _)| t == target).map(|(_, m)| *m);
        let got = got.unwrap_or_else(|| panic!("no row for {target} in\n{run}"));
        // The table prints 6 decimals: allow the rounding plus 1e-6.
        assert!((got - reference).abs() < 1.5e-6, "{target}: {got} against {reference}\n{run}");
    }
}

#[test]
fn run_on_a_lab_bench_is_extract_or_distill() {
    // docs/chemgymrl-reference.md §9: ExT level 2 gives 0.510567 for 4-E-5-MN (seed 0) and dodecane (seed 2), 0.510723
    // for 4,5-DEO (seed 1).
    check_run(
        &["--env", "GenWurtzExtract-v2", "--episodes", "3"],
        &["extract", "--episodes", "3"],
        &[("4-ethyl-5-methylnonane", 0.510567), ("4,5-diethyloctane", 0.510723), ("dodecane", 0.510567)],
    );
    // docs/chemgymrl-reference.md §9: ExT level 3 gives 0.493511 for NaCl (seed 9).
    check_run(
        &["--env", "gomdp/GenWurtzExtract-v2", "--level", "3", "--seed", "9", "--episodes", "1"],
        &["extract", "--level", "3", "--seed", "9", "--episodes", "1"],
        &[("NaCl", 0.493511)],
    );
    // docs/chemgymrl-reference.md §9: the WaterOil level-2 heuristic gives 0.8213018800367559.
    check_run(&["--env", "WaterOilExtract-v0", "--episodes", "1"], &["extract", "--env", "WaterOilExtract-v0", "--episodes", "1"], &[("NaCl", 0.8213018800367559)]);
    // docs/chemgymrl-reference.md §9: DiT level 3 gives 0.8333 with salt, 0.8 without (seeds 0-3 draw both).
    check_run(
        &["--env", "GenWurtzDistill-v2", "--level", "3", "--episodes", "4"],
        &["distill", "--level", "3", "--episodes", "4"],
        &[("dodecane", 0.833333), ("4-ethyldecane", 0.8)],
    );
    // Random actions draw the same stream in both.
    check_run(&["--env", "WaterOilExtract-v0", "--policy", "random", "--episodes", "2", "--seed", "5"], &["extract", "--env", "WaterOilExtract-v0", "--policy", "random", "--episodes", "2", "--seed", "5"], &[]);
}

fn material_total(vessels: &Value, name: &str) -> f64 {
    let list = vessels.as_array().map(Vec::as_slice).unwrap_or_default();
    list.iter()
        .flat_map(|v| v["materials"].as_array().map(Vec::as_slice).unwrap_or_default())
        .filter(|m| m["name"] == name)
        .map(|m| m["mol"].as_f64().unwrap_or(f64::NAN))
        .sum()
}

/// `gomdp chem replay` of `actions` on `env` from `seed` draws `target`, returns `reference`
/// within `tol`, sums its step rewards to the return, and keeps the total of each of `conserved`
/// over all vessels at every step.
fn check_replay(env: &str, seed: u64, actions: &[usize], target: &str, reference: f64, tol: f64, conserved: &[&str]) {
    let path = actions_file(&format!("{}-{seed}", env.replace('/', "_")), &format!("{actions:?}"));
    let text = stdout_of(&["chem", "replay", "--env", env, "--seed", &seed.to_string(), "--actions", &path.to_string_lossy()]);
    let _ = std::fs::remove_file(&path);
    let record: Value = serde_json::from_str(&text).unwrap_or_else(|err| panic!("replay printed no JSON ({err}):\n{text}"));
    assert_eq!(record["format_version"], 1);
    assert_eq!(record["env"], format!("gomdp/{}", env.trim_start_matches("gomdp/")));
    assert_eq!(record["seed"], seed);
    assert_eq!(record["target"], target);
    let ret = record["episodic_return"].as_f64().unwrap_or(f64::NAN);
    assert!((ret - reference).abs() < tol, "{env} seed {seed}: return {ret} against {reference}");
    let steps = record["steps"].as_array().map(Vec::as_slice).unwrap_or_default();
    assert_eq!(steps.len(), actions.len());
    let taken: Vec<u64> = steps.iter().map(|s| s["action"].as_u64().unwrap_or(u64::MAX)).collect();
    assert_eq!(taken, actions.iter().map(|a| *a as u64).collect::<Vec<_>>());
    assert_eq!(record["actions"], serde_json::json!(actions));
    let reward_sum: f64 = steps.iter().map(|s| s["reward"].as_f64().unwrap_or(f64::NAN)).sum();
    assert!((reward_sum - ret).abs() < 1e-12, "step rewards sum to {reward_sum}, the return is {ret}");
    assert_eq!(record["final_vessels"], steps[steps.len() - 1]["vessels"]);
    for name in conserved {
        let start = material_total(&record["initial_vessels"], name);
        assert!(start > 0.0, "no {name} at reset");
        for s in steps {
            let now = material_total(&s["vessels"], name);
            assert!((now - start).abs() < 1e-9 * start, "{name}: {now} mol after step {} against {start} at reset", s["step"]);
        }
    }
}

#[test]
fn replay_of_the_heuristics_reproduces_the_reference_returns() {
    let l2 = [25, 9, 39, 2, 4, 4, 4, 4, 40];
    // docs/chemgymrl-reference.md §9, ExT level-2 heuristic: 0.510567 for dodecane (drawn by seed 2) and for
    // 4-ethyl-5-methylnonane (seed 0); printed to 6 decimals, so 1.5e-6. No pour of this
    // sequence overflows, so every material is conserved (the pure solvent stocks included).
    check_replay("GenWurtzExtract-v2", 2, &l2, "dodecane", 0.510567, 1.5e-6, &["dodecane", "Na", "Cl", "diethyl ether", "C6H14"]);
    check_replay("gomdp/GenWurtzExtract-v2", 0, &l2, "4-ethyl-5-methylnonane", 0.510567, 1.5e-6, &["4-ethyl-5-methylnonane", "Na", "Cl"]);
    // docs/chemgymrl-reference.md §9, the WaterOil docs lesson: 0.8213018800367559 (within 1e-6).
    check_replay("WaterOilExtract-v0", 0, &[33, 39, 39, 9, 39, 39, 4, 4, 4, 4, 24, 40], "NaCl", 0.8213018800367559, 1e-6, &["Na", "Cl"]);
}

/// `gomdp chem <args>` (with `{}` in `args` replaced by a file holding `actions`) fails with
/// exit code 2 and every piece of `expect` in its message.
fn check_error(args: &[&str], actions: &str, expect: &[&str]) {
    let path = actions_file("bad", actions);
    let path = path.to_string_lossy();
    let args: Vec<&str> = std::iter::once("chem").chain(args.iter().map(|a| if *a == "{}" { path.as_ref() } else { *a })).collect();
    let out = gomdp(&args);
    let _ = std::fs::remove_file(path.as_ref());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "gomdp {args:?}: {stderr}");
    for piece in expect {
        assert!(stderr.contains(piece), "gomdp {args:?}: `{piece}` not in: {stderr}");
    }
}

#[test]
fn bad_replays_and_misplaced_options_are_clear_errors() {
    let replay = ["replay", "--env", "GenWurtzExtract-v2", "--seed", "0", "--actions", "{}"];
    check_error(&replay, "[25, 41, 40]", &["action 41", "number 2", "Discrete(41)", "GenWurtzExtract-v2"]);
    check_error(&["replay", "--env", "GenWurtzDistill-v2", "--seed", "0", "--actions", "{}"], "[9, 31]", &["action 31", "Discrete(31)", "GenWurtzDistill-v2"]);
    check_error(&replay, "[25, 9.5, 40]", &["element 2", "`9.5`", "not an action index"]);
    check_error(&replay, "[25, -1]", &["element 2", "`-1`"]);
    check_error(&replay, "", &["is empty"]);
    check_error(&replay, "[]", &["empty list"]);
    check_error(&replay, "[25, 9", &["not JSON"]);
    check_error(&replay, "[25, 9, 39]", &["not ended after the 3 given actions", "action 40"]);
    check_error(&replay, "[25, 40, 9]", &["ended after 2 of the 3 given actions"]);
    check_error(&["replay", "--env", "GenWurtzExtract-v9", "--seed", "0", "--actions", "{}"], "[40]", &["unknown environment id `GenWurtzExtract-v9`", "gomdp/WaterOilExtract-v0", "gomdp/GenWurtzReact-v2"]);
    check_error(&["run", "--env", "NoSuchBench-v0"], "", &["unknown environment id `NoSuchBench-v0`", "gomdp/GenWurtzDistill-v2", "gomdp/FictReact-v2"]);
    // A registered id that is not a bench is named as such, with the benches the command takes.
    check_error(&["run", "--env", "gomdp/Tiger-v0"], "", &["gomdp/Tiger-v0 is not a reaction, extraction or distillation bench", "GenWurtzExtract-v2", "FictReactBandit-v1"]);
    check_error(&["extract", "--env", "GenWurtzDistill-v2"], "", &["gomdp/GenWurtzDistill-v2 is not an extraction bench", "WaterOilExtract-v0"]);
    check_error(&["run", "--env", "GenWurtzReact-v2", "--level", "3"], "", &["--level", "GenWurtzReact-v2"]);
    check_error(&["run", "--env", "FictReact-v2", "--layers-plot", "{}"], "", &["--layers-plot", "FictReact-v2"]);
    check_error(&["run", "--env", "GenWurtzDistill-v2", "--plot", "{}"], "", &["--plot", "GenWurtzDistill-v2"]);
    check_error(&["run", "--env", "WaterOilExtract-v0", "--policy", "random", "--level", "3"], "", &["--level", "random", "WaterOilExtract-v0"]);
    check_error(&["run", "--env", "GenWurtzReact-v2", "--policy", "original-random"], "", &["original-random", "GenWurtzReact-v2"]);
}

#[test]
fn help_lists_the_lab_benches() {
    let run = stdout_of(&["chem", "run", "--help"]);
    for id in ["GenWurtzReact-v2", "FictReactBandit-v1", "GenWurtzExtract-v2", "WaterOilExtract-v0", "GenWurtzDistill-v2", "--layers-plot", "--level"] {
        assert!(run.contains(id), "`{id}` missing from chem run --help:\n{run}");
    }
    let replay = stdout_of(&["chem", "replay", "--help"]);
    for field in ["episodic_return", "initial_vessels", "steps", "reward", "final_vessels", "[25, 9, 39, 40]"] {
        assert!(replay.contains(field), "`{field}` missing from chem replay --help:\n{replay}");
    }
}

#[test]
fn run_writes_the_layer_and_action_plots() {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("chem_lab_cli-plots-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    for env in ["GenWurtzExtract-v2", "GenWurtzDistill-v2"] {
        let (layers, actions) = (dir.join(format!("{env}-layers.png")), dir.join(format!("{env}-actions.png")));
        let (l, a) = (layers.to_string_lossy().into_owned(), actions.to_string_lossy().into_owned());
        stdout_of(&["chem", "run", "--env", env, "--level", "3", "--episodes", "2", "--layers-plot", &l, "--actions-plot", &a]);
        for path in [&layers, &actions] {
            let bytes = std::fs::read(path).unwrap_or_else(|err| panic!("{}: {err}", path.display()));
            assert_eq!(&bytes[1..4], b"PNG", "{} is not a PNG", path.display());
        }
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn original_random_replays_the_original_random_episodes() {
    // docs/chemgymrl-reference.md §9: the original's random policy (gymnasium's action_space.sample() after
    // reset(seed)) averages -3.23 over water/oil seeds 0-99.
    let run = stdout_of(&["chem", "run", "--env", "WaterOilExtract-v0", "--policy", "original-random", "--episodes", "100"]);
    let lab = stdout_of(&["chem", "extract", "--env", "WaterOilExtract-v0", "--policy", "original-random", "--episodes", "100"]);
    assert_eq!(run, lab);
    let all: f64 = run.lines().find(|l| l.starts_with("all ")).and_then(|l| l.split_whitespace().last()?.parse().ok()).unwrap_or_else(|| panic!("no `all` row in\n{run}"));
    assert!((all + 3.23).abs() < 0.01, "{all}\n{run}");
}
