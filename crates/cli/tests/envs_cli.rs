//! `gomdp envs` run as the built binary: ids resolve through the public registry with or without
//! the `gomdp/` namespace, and an unknown id is a one-line error naming the registered ones.

use std::process::{Command, Output};

fn gomdp(args: &[&str]) -> Output {
    let out = Command::new(env!("CARGO_BIN_EXE_gomdp")).args(args).output();
    let out = out.unwrap_or_else(|err| panic!("cannot run gomdp {args:?}: {err}"));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!stderr.contains("panicked"), "gomdp {args:?} panicked: {stderr}");
    out
}

#[test]
fn envs_check_takes_ids_with_or_without_the_namespace() {
    for id in ["GenWurtzExtract-v2", "gomdp/GenWurtzExtract-v2", "Tiger-v0"] {
        let out = gomdp(&["envs", "check", id, "--episodes", "1"]);
        let stdout = String::from_utf8_lossy(&out.stdout);
        assert!(out.status.success(), "envs check {id}: {}", String::from_utf8_lossy(&out.stderr));
        let full = if id.starts_with("gomdp/") { id.to_owned() } else { format!("gomdp/{id}") };
        assert!(stdout.starts_with(&format!("ok    {full} (")), "envs check {id} printed: {stdout}");
    }
}

#[test]
fn envs_check_of_an_unknown_id_names_the_registered_ones() {
    let out = gomdp(&["envs", "check", "GenWurtzExtract-v9"]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("unknown environment id `GenWurtzExtract-v9`"), "{stderr}");
    assert!(stderr.contains("gomdp/GenWurtzExtract-v2") && stderr.contains("gomdp/Tiger-v0"), "{stderr}");
}

#[test]
fn envs_list_shows_every_registry_id_once() {
    let out = gomdp(&["envs", "list"]);
    assert!(out.status.success());
    let stdout = String::from_utf8_lossy(&out.stdout);
    let listed: Vec<&str> = stdout.lines().filter_map(|l| l.split_whitespace().next()).collect();
    let registered: Vec<&str> = gomdp_registry::registry().specs().iter().map(|s| s.id).collect();
    assert_eq!(listed, registered);
}
