//! Crafted input that used to abort or silently misbehave, run through the built binary: each
//! case is now a one-line error that names the value and the limit, with exit status 2.

use std::path::PathBuf;
use std::process::{Command, Output};

fn gomdp(args: &[&str]) -> Output {
    let out = Command::new(env!("CARGO_BIN_EXE_gomdp")).args(args).output();
    out.unwrap_or_else(|err| panic!("cannot run gomdp {args:?}: {err}"))
}

/// Runs `args`, expects exit status 2 (an error, not a panic's 101 or an abort's signal) and
/// returns stderr, which must hold `needle`.
fn fails_with(args: &[&str], needle: &str) -> String {
    let out = gomdp(args);
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(!stderr.contains("panicked"), "gomdp {args:?} panicked: {stderr}");
    assert_eq!(out.status.code(), Some(2), "gomdp {args:?}: {stderr}");
    assert!(stderr.contains(needle), "gomdp {args:?}: {stderr:?} lacks {needle:?}");
    assert_eq!(stderr.trim_end().lines().count(), 1, "gomdp {args:?}: not one line: {stderr}");
    stderr
}

fn scratch(name: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("crafted_input-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn repo(path: &str) -> String {
    format!("{}/../../{path}", env!("CARGO_MANIFEST_DIR"))
}

#[test]
fn a_pgm_header_whose_cell_count_wraps_is_refused() {
    let dir = scratch("pgm");
    let pgm = dir.join("crafted.pgm");
    std::fs::write(&pgm, "P2 4294967296 4294967296 255\n0 0\n").unwrap();
    assert_eq!(std::fs::metadata(&pgm).unwrap().len(), 33);
    fails_with(&["analyze", "topology", "--grid", pgm.to_str().unwrap()], "a 4294967296 x 4294967296 grid has more cells than the limit 67108864");
}

#[test]
fn a_pomdp_file_claiming_1e15_states_is_refused_before_allocating() {
    let dir = scratch("pomdp");
    let text = std::fs::read_to_string(repo("examples/tiger.json")).unwrap();
    let value: serde_json::Value = serde_json::from_str(&text).unwrap();
    let mut object = value.as_object().unwrap().clone();
    for (claim, needle) in [
        (serde_json::json!(1_000_000_000_000_000u64), "n_states is 1000000000000000, expected at most 16777216 (the reader's limit)"),
        (serde_json::json!(1e15), "invalid type: floating point `1000000000000000.0`, expected usize"),
    ] {
        object.insert("n_states".into(), claim);
        object.remove("state_names");
        object.remove("initial_belief");
        let path = dir.join("huge.json");
        std::fs::write(&path, serde_json::to_string(&object).unwrap()).unwrap();
        fails_with(&["pomdp", "solve", path.to_str().unwrap()], needle);
    }
}

#[test]
fn a_truncation_horizon_beyond_the_limit_is_refused() {
    fails_with(&["pomdp", "solve", &repo("examples/tiger.json"), "--horizon", "100000000000000"], "horizon 100000000000000 is above the limit 1048576");
}

#[test]
fn seeds_past_u64_max_are_refused_not_wrapped() {
    fails_with(
        &["chem", "run", "--env", "FictReact-v2", "--seed", "18446744073709551615", "--episodes", "3"],
        "--seed 18446744073709551615 with --episodes 3 runs past the largest seed 18446744073709551615",
    );
    // The largest seed itself is fine for one episode.
    let out = gomdp(&["chem", "run", "--env", "FictReact-v2", "--seed", "18446744073709551615", "--episodes", "1"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(String::from_utf8_lossy(&out.stdout).contains("seeds 18446744073709551615..18446744073709551615"));
}

#[test]
fn a_path_length_bound_beyond_the_limit_is_refused_at_once() {
    fails_with(
        &["analyze", "paths", "--grid", &repo("crates/analysis/tests/data/three_holes.txt"), "--start", "0,0", "--goal", "6,4", "--max-len", "1000000000"],
        "the path length bound is 1000000000, above the limit 65536",
    );
}

/// The old `with_extension("tmp")` temporary file of `x.json` was `x.tmp`: writing `x.json`
/// overwrote (then renamed away) a neighbour of that name. The shared writer leaves it alone.
#[test]
fn writing_an_output_never_touches_a_neighbouring_tmp_file() {
    let dir = scratch("tmp");
    let neighbour = dir.join("x.tmp");
    std::fs::write(&neighbour, "someone else's file").unwrap();
    let out = dir.join("x.json");
    let run = gomdp(&["solve", &repo("examples/separated_path.json"), "--out", out.to_str().unwrap()]);
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    assert_eq!(std::fs::read_to_string(&neighbour).unwrap(), "someone else's file");
    let solution: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    assert!(solution.is_object());
    let run = gomdp(&["pomdp", "solve", &repo("examples/tiger.json"), "--horizon", "2", "--out", out.to_str().unwrap()]);
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    assert_eq!(std::fs::read_to_string(&neighbour).unwrap(), "someone else's file");
    let names: Vec<String> = std::fs::read_dir(&dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    assert_eq!(names.len(), 2, "{names:?}");
}
