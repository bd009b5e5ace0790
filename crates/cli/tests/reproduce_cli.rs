//! `gomdp reproduce` through the built binary: a section run as its own shard, the scales kept in
//! separate folders, and the report merged from shard folders without recomputing.

use std::path::PathBuf;
use std::process::{Command, Output};

fn gomdp(args: &[&str]) -> Output {
    let out = Command::new(env!("CARGO_BIN_EXE_gomdp")).args(args).output();
    out.unwrap_or_else(|err| panic!("cannot run gomdp {args:?}: {err}"))
}

fn scratch(name: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("reproduce_cli-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

fn text(out: &Output) -> String {
    format!("{}{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr))
}

#[test]
fn a_shard_keeps_its_scale_and_merges_into_a_report() {
    let shard = scratch("shard");
    let s = shard.to_str().unwrap();
    // The solve section alone, as one machine of a split run would compute it.
    let out = gomdp(&["reproduce", "--only", "solve", "--out", s]);
    assert!(out.status.success(), "{}", text(&out));
    let stdout = text(&out);
    assert!(stdout.contains("solve: finished in"), "{stdout}");
    assert!(stdout.contains("missing section nav: not run yet"), "{stdout}");
    // The thesis scale refuses the quick folder, naming both runs and the way out.
    let out = gomdp(&["reproduce", "--thesis-scale", "--only", "solve", "--out", s]);
    assert_eq!(out.status.code(), Some(2), "{}", text(&out));
    let err = text(&out);
    assert!(err.contains("holds another run") && err.contains("quick scale") && err.contains("--out DIR"), "{err}");
    // Resuming recomputes nothing.
    let out = gomdp(&["reproduce", "--only", "solve", "--resume", "--out", s]);
    assert!(text(&out).contains("solve: resumed from its record"), "{}", text(&out));
    // The merge copies the finished section and writes a report that lists what is missing.
    let merged = scratch("merged");
    let m = merged.to_str().unwrap();
    let out = gomdp(&["reproduce", "--merge", s, "--out", m]);
    assert!(out.status.success(), "{}", text(&out));
    let readme = std::fs::read_to_string(merged.join("README.md")).unwrap();
    assert!(readme.contains("## Chapter 2") && readme.contains("- `heat`: not run yet"), "{readme}");
    assert!(merged.join("solve/section.json").is_file());
    // A thesis-scale merge of the quick shard takes nothing from it.
    let thesis = scratch("thesis");
    let out = gomdp(&["reproduce", "--thesis-scale", "--merge", s, "--out", thesis.to_str().unwrap()]);
    assert!(text(&out).contains("missing section solve:") && text(&out).contains("another run"), "{}", text(&out));
    for d in [shard, merged, thesis] {
        let _ = std::fs::remove_dir_all(d);
    }
}
