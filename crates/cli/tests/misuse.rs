//! Wrong calls of the built binary, as a careless user or a buggy script makes them: unknown ids
//! and options, bad numbers, NaN and infinities in numeric flags, empty and binary files, output
//! paths that cannot be written. Each must end within a deadline with exit status 2 and an
//! `error:` line naming the problem, never a panic (exit 101), an abort (a signal) or a hang.

use std::io::Read;
use std::path::PathBuf;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// A wrong call must be refused well within this (the slowest here reads a model or a chart).
const DEADLINE: Duration = Duration::from_secs(60);

/// How much of stderr a case may print.
#[derive(Clone, Copy, PartialEq)]
enum Lines {
    /// The error on one line (gomdp's own checks).
    One,
    /// clap's argument errors: the error line, then the usage and a `--help` hint.
    Usage,
}

/// Runs `args`, killing it after [`DEADLINE`]; returns the exit status and stderr.
fn run(args: &[&str]) -> (Option<i32>, String) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_gomdp"))
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap_or_else(|err| panic!("cannot run gomdp {args:?}: {err}"));
    let start = Instant::now();
    let status = loop {
        if let Some(status) = child.try_wait().unwrap() {
            break status;
        }
        if start.elapsed() > DEADLINE {
            let _ = child.kill();
            let _ = child.wait();
            panic!("gomdp {args:?} still ran after {DEADLINE:?}: a hang");
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    let mut stderr = String::new();
    child.stderr.take().unwrap().read_to_string(&mut stderr).unwrap();
    (status.code(), stderr)
}

fn refused(args: &[&str], needle: &str, lines: Lines) {
    let (code, stderr) = run(args);
    assert!(!stderr.contains("panicked"), "gomdp {args:?} panicked: {stderr}");
    assert_eq!(code, Some(2), "gomdp {args:?} exited with {code:?} (None: killed by a signal): {stderr}");
    let first = stderr.lines().next().unwrap_or_default();
    assert!(first.starts_with("error: ") && first.contains(needle), "gomdp {args:?}: first line {first:?} lacks {needle:?}");
    if lines == Lines::One {
        assert_eq!(stderr.trim_end().lines().count(), 1, "gomdp {args:?}: more than one line: {stderr}");
    }
}

fn repo(path: &str) -> String {
    format!("{}/../../{path}", env!("CARGO_MANIFEST_DIR"))
}

fn scratch(name: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("misuse-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

#[test]
fn unknown_commands_options_and_ids() {
    refused(&["frobnicate"], "unrecognized subcommand 'frobnicate'", Lines::Usage);
    refused(&["solve", &repo("examples/tiger.json"), "--no-such-option"], "unexpected argument '--no-such-option'", Lines::Usage);
    refused(&["envs", "check", "Nope-v0"], "unknown environment id `Nope-v0`", Lines::One);
    refused(&["chem", "run", "--env", "Nope-v0"], "unknown environment id `Nope-v0`", Lines::One);
    refused(&["reproduce", "--out", scratch("only").to_str().unwrap(), "--only", "nope"], "unknown experiment `nope`", Lines::One);
}

#[test]
fn bad_numbers() {
    refused(&["chem", "run", "--env", "FictReact-v2", "--episodes", "abc"], "invalid value 'abc' for '--episodes <N>'", Lines::Usage);
    refused(&["chem", "run", "--env", "FictReact-v2", "--episodes", "0"], "the number of episodes must be positive", Lines::One);
    refused(&["pomdp", "solve", &repo("examples/tiger.json"), "--horizon", "1e14"], "invalid value '1e14' for '--horizon <H>'", Lines::Usage);
    refused(&["nav", "run", "--islands", "100000000", "--out", scratch("islands").to_str().unwrap()], "100000000 islands is above the limit 1000", Lines::One);
    let grid = repo("crates/analysis/tests/data/three_holes.txt");
    refused(&["analyze", "paths", "--grid", &grid, "--start", "99999999999,0", "--goal", "6,4"], "invalid cell (99999999999, 0): outside the 7 x 5 grid", Lines::One);
    refused(&["analyze", "paths", "--grid", &grid, "--start", "nan,0", "--goal", "6,4"], "cell `nan,0`: bad x", Lines::One);
}

#[test]
fn nan_and_infinities_in_numeric_flags() {
    let tiger = repo("examples/tiger.json");
    let sp = repo("examples/separated_path.json");
    let out = scratch("nan");
    let out = out.to_str().unwrap();
    for bad in ["NaN", "inf", "-inf"] {
        let flag = |name: &str| format!("{name}={bad}");
        refused(&["pomdp", "solve", &tiger, &flag("--epsilon")], "epsilon", Lines::One);
        refused(&["solve", &sp, &flag("--epsilon")], "epsilon", Lines::One);
        refused(&["nav", "run", &flag("--w-max"), "--out", out], "w_max must be in [0, 2]", Lines::One);
        refused(&["nav", "run", &flag("--growth"), "--out", out], "growth must be non-negative", Lines::One);
        refused(&["nav", "chart", &flag("--w-max"), "--out", out], "w_max must be in [0, 2]", Lines::One);
        refused(&["heat", "cycle", "carnot", &flag("--dv"), "--out", out], "volume_step", Lines::One);
        refused(&["heat", "cycle", "stirling", &flag("--ratio"), "--out", out], "compression ratio", Lines::One);
        refused(&["heat", "evolve", &flag("--dv"), "--generations", "1", "--out", out], "volume_step", Lines::One);
        refused(&["analyze", "bounds", "--model", &sp, &flag("--eps"), "--delta", "0.1"], "eps must be > 0", Lines::One);
        refused(&["analyze", "bounds", "--model", &sp, "--eps", "0.1", &flag("--delta")], "delta must lie in (0, 1)", Lines::One);
    }
    // A flag that does not apply is refused rather than ignored.
    refused(&["heat", "cycle", "carnot", "--ratio", "3", "--out", out], "--ratio 3 applies to the stirling and otto cycles", Lines::One);
}

#[test]
fn empty_and_binary_files() {
    let dir = scratch("files");
    let empty = dir.join("empty.json");
    std::fs::write(&empty, "").unwrap();
    let binary = dir.join("binary.json");
    std::fs::write(&binary, (0..=255u8).rev().cycle().take(600).collect::<Vec<u8>>()).unwrap();
    for (file, needle) in [(&empty, "EOF while parsing"), (&binary, "not UTF-8 text")] {
        let file = file.to_str().unwrap();
        refused(&["solve", file], needle, Lines::One);
        refused(&["check", file], needle, Lines::One);
        refused(&["pomdp", "solve", file], needle, Lines::One);
    }
    refused(&["analyze", "topology", "--grid", empty.to_str().unwrap()], "invalid grid: empty grid", Lines::One);
    refused(&["analyze", "topology", "--grid", binary.to_str().unwrap()], "not UTF-8 text and not a PGM image", Lines::One);
    let missing = dir.join("missing.json");
    refused(&["solve", missing.to_str().unwrap()], "No such file or directory", Lines::One);
}

#[test]
fn outputs_that_cannot_be_written() {
    let dir = scratch("outputs");
    let sp = repo("examples/separated_path.json");
    let tiger = repo("examples/tiger.json");
    let folder = dir.to_str().unwrap();
    let missing = dir.join("no/such/folder/x.json");
    let file = dir.join("a-file");
    std::fs::write(&file, "not a folder").unwrap();
    let under_file = file.join("x.json");
    refused(&["solve", &sp, "--out", folder], "it is a directory, not a file", Lines::One);
    refused(&["pomdp", "solve", &tiger, "--out", folder], "it is a directory, not a file", Lines::One);
    refused(&["solve", &sp, "--out", missing.to_str().unwrap()], "No such file or directory", Lines::One);
    refused(&["solve", &sp, "--out", under_file.to_str().unwrap()], "Not a directory", Lines::One);
    refused(&["nav", "sweep", "--out", file.to_str().unwrap()], "Not a directory", Lines::One);
    refused(&["reproduce", "--out", file.to_str().unwrap(), "--only", "solve"], "Not a directory", Lines::One);
    // Nothing was written beside the target.
    let names: Vec<String> = std::fs::read_dir(&dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    assert_eq!(names, ["a-file"]);
}
