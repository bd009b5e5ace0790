//! `gomdp train` and `gomdp eval` run as the built binary: every algorithm that fits the action
//! space trains, writes its learning curve and checkpoint, and evaluates from the checkpoint; an
//! algorithm that does not fit is a one-line error naming the space.

use std::path::PathBuf;
use std::process::{Command, Output};

fn gomdp(args: &[&str]) -> Output {
    let out = Command::new(env!("CARGO_BIN_EXE_gomdp")).args(args).output();
    let out = out.unwrap_or_else(|err| panic!("cannot run gomdp {args:?}: {err}"));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!stderr.contains("panicked"), "gomdp {args:?} panicked: {stderr}");
    out
}

fn scratch(name: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("train-cli-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

/// Trains `algo` briefly on `env`, then evaluates the checkpoint; returns eval's stdout.
fn train_and_eval(env: &str, algo: &str, extra: &[&str]) -> String {
    let dir = scratch(algo);
    let out_dir = dir.to_str().unwrap_or_default().to_owned();
    let mut args = vec!["train", "--env", env, "--algo", algo, "--seed", "3", "--out", &out_dir];
    args.extend_from_slice(extra);
    let out = gomdp(&args);
    assert!(out.status.success(), "train {algo}: {}", String::from_utf8_lossy(&out.stderr));
    assert!(dir.join("curve.csv").is_file(), "train {algo} wrote no curve.csv");
    let header = std::fs::read_to_string(dir.join("curve.csv")).unwrap_or_default();
    assert!(header.starts_with("global_step,charts/episodic_return"), "{algo} curve header: {header:.80}");
    let checkpoint = dir.join("checkpoint.safetensors");
    let out = gomdp(&["eval", "--checkpoint", checkpoint.to_str().unwrap_or_default(), "--episodes", "3"]);
    assert!(out.status.success(), "eval {algo}: {}", String::from_utf8_lossy(&out.stderr));
    String::from_utf8_lossy(&out.stdout).into_owned()
}

#[test]
fn ppo_a2c_and_dqn_train_and_evaluate_on_cartpole() {
    for (algo, extra) in [("ppo", ["--steps", "512", "--num-steps", "128"]), ("a2c", ["--steps", "200", "--num-steps", "5"])] {
        let stdout = train_and_eval("CartPole-v1", algo, &extra);
        assert!(stdout.starts_with(&format!("gomdp/CartPole-v1: {algo} policy, 3 episodes: mean return ")), "{stdout}");
    }
    let stdout = train_and_eval("CartPole-v1", "dqn", &["--steps", "300", "--preset", "sb3"]);
    assert!(stdout.starts_with("gomdp/CartPole-v1: dqn policy, 3 episodes: mean return "), "{stdout}");
}

#[test]
fn an_algorithm_that_does_not_fit_the_action_space_is_refused() {
    let dir = scratch("refused");
    let out = gomdp(&["train", "--env", "Pendulum-v1", "--algo", "dqn", "--steps", "10", "--out", dir.to_str().unwrap_or_default()]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("DQN does not support the action space Box"), "{stderr}");
    let out = gomdp(&["train", "--env", "CartPole-v1", "--algo", "sac", "--steps", "10", "--out", dir.to_str().unwrap_or_default()]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("SAC"), "{stderr}");
}
