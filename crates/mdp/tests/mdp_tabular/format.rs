//! Malformed model files are rejected with a message naming the offending row, one test per
//! validation rule (thesis eqs. (2.4)-(2.6)); every finding is reported, not only the first.

use gomdp_mdp::{Error, FileSyntax, check_model_text, read_model};

/// A valid two-state discounted model with `patch` applied to its JSON text.
fn discounted(transitions: &str, rewards: &str, discount: &str) -> String {
    format!(
        r#"{{"format_version": 1, "kind": "discounted_mdp", "n_states": 2, "n_actions": 2, "discount": {discount},
            "transitions": {transitions}, "rewards": {rewards}}}"#
    )
}

const GOOD_P: &str = r#"[[[0.5, 0.5], {"1": 1.0}], [{"0": 1.0}, [0.25, 0.75]]]"#;
const GOOD_R: &str = r#"{"state_action": [[1.0, 0.0], [0.0, 2.0]]}"#;

/// The findings of a JSON model text, as displayed.
fn findings(text: &str, syntax: FileSyntax) -> Vec<String> {
    let check = check_model_text(text, syntax).unwrap();
    assert_eq!(check.document.is_none(), !check.findings.is_empty());
    check.findings.iter().map(ToString::to_string).collect()
}

fn check(text: &str, expect: &[&str]) {
    assert_eq!(findings(text, FileSyntax::Json), expect);
}

#[test]
fn the_reference_file_is_valid() {
    check(&discounted(GOOD_P, GOOD_R, "0.9"), &[]);
}

#[test]
fn probability_outside_the_unit_interval() {
    check(
        &discounted(r#"[[[1.5, -0.5], {"1": 1.0}], [{"0": 1.0}, [0.25, 0.75]]]"#, GOOD_R, "0.9"),
        &["transitions[action 0][state 0]: probability 1.5 of successor 0 outside [0, 1]", "transitions[action 0][state 0]: probability -0.5 of successor 1 outside [0, 1]"],
    );
}

#[test]
fn row_not_summing_to_one() {
    check(
        &discounted(r#"[[[0.5, 0.5], {"1": 1.0}], [{"0": 1.0}, [0.25, 0.72]]]"#, GOOD_R, "0.9"),
        &["transitions[action 1][state 1]: row sums to 0.97, not 1 (tolerance 1e-9)"],
    );
    // Within the tolerance is accepted.
    check(&discounted(r#"[[[0.5, 0.5000000000001], {"1": 1.0}], [{"0": 1.0}, [0.25, 0.75]]]"#, GOOD_R, "0.9"), &[]);
}

#[test]
fn nan_and_infinite_rewards() {
    // JSON cannot spell NaN or infinity; TOML can.
    let toml = r#"
        format_version = 1
        kind = "discounted_mdp"
        n_states = 2
        n_actions = 1
        discount = 0.5
        transitions = [[[0.5, 0.5], { "1" = 1.0 }]]
        [rewards]
        transition = [[[nan, 0.0], { "1" = -inf }]]
    "#;
    assert_eq!(
        findings(toml, FileSyntax::Toml),
        ["rewards[action 0][state 0]: reward NaN for successor 0 is not finite", "rewards[action 0][state 1]: reward -inf for successor 1 is not finite"]
    );
    let toml = toml.replace("[rewards]\n        transition = [[[nan, 0.0], { \"1\" = -inf }]]", "[rewards]\n        state_action = [[inf, 0.0]]");
    assert_eq!(findings(&toml, FileSyntax::Toml), ["rewards[action 0][state 0]: reward inf is not finite"]);
}

#[test]
fn index_out_of_range() {
    check(
        &discounted(r#"[[[0.5, 0.5], {"2": 1.0}], [{"0": 1.0}, [0.25, 0.75]]]"#, GOOD_R, "0.9"),
        // The dropped entry also leaves the row short of 1.
        &["transitions[action 0][state 1]: successor index 2 out of range 0..2", "transitions[action 0][state 1]: row sums to 0, not 1 (tolerance 1e-9)"],
    );
    let text = discounted(GOOD_P, GOOD_R, "0.9").replace("\"rewards\"", "\"goal_states\": [0, 7], \"rewards\"");
    check(&text, &["goal_states[1]: state 7 out of range 0..2"]);
}

#[test]
fn discount_outside_zero_one() {
    check(&discounted(GOOD_P, GOOD_R, "1.0"), &["discount: 1 outside [0, 1)"]);
    check(&discounted(GOOD_P, GOOD_R, "-0.1"), &["discount: -0.1 outside [0, 1)"]);
}

#[test]
fn shapes_and_kinds() {
    check(&discounted(r#"[[[0.5, 0.5], {"1": 1.0}]]"#, GOOD_R, "0.9"), &["transitions: 1 actions, expected n_actions = 2"]);
    check(
        &discounted(r#"[[[0.5, 0.25, 0.25], {"1": 1.0}], [{"0": 1.0}, [0.25, 0.75]]]"#, r#"{"state_action": [[1.0], [0.0, 2.0]]}"#, "0.9"),
        &[
            "transitions[action 0][state 0]: dense row has 3 entries, expected n_states = 2",
            "transitions[action 0][state 0]: row sums to 0.75, not 1 (tolerance 1e-9)",
            "rewards[action 0]: 1 entries, expected 2",
        ],
    );
    let text = discounted(GOOD_P, GOOD_R, "0.9").replace("discounted_mdp", "discounted_pomdp");
    check(&text, &["kind: \"discounted_pomdp\" is not an MDP kind (expected \"discounted_mdp\" or \"finite_horizon_mdp\"); POMDP files are read by `gomdp pomdp`"]);
    let text = discounted(GOOD_P, GOOD_R, "0.9").replace("\"format_version\": 1", "\"format_version\": 2");
    check(&text, &["format_version: 2 is not supported (expected 1)"]);
    // Unknown fields are a parse error that names the field.
    let err = check_model_text(&discounted(GOOD_P, GOOD_R, "0.9").replace("\"discount\"", "\"discont\": 1, \"discount\""), FileSyntax::Json).unwrap_err();
    assert!(err.to_string().contains("unknown field `discont`"), "{err}");
}

#[test]
fn finite_horizon_files() {
    let text = r#"{"format_version": 1, "kind": "finite_horizon_mdp", "n_states": 2, "n_actions": 1, "horizon": 2,
        "transitions_by_time": [[[[1.0, 0.0], [0.0, 1.0]]], [[[0.0, 1.0], [0.0, 0.9]]]],
        "terminal_reward": [0.0, 1.0], "discount": 0.9}"#;
    assert_eq!(
        findings(text, FileSyntax::Json),
        ["discount: not a field of kind \"finite_horizon_mdp\"", "transitions[t 1][action 0][state 1]: row sums to 0.9, not 1 (tolerance 1e-9)"]
    );
}

#[test]
fn a_missing_file_names_its_path() {
    let err = read_model(std::path::Path::new("/nonexistent/model.json")).unwrap_err();
    assert!(matches!(err, Error::ModelFile { .. }));
    assert!(err.to_string().starts_with("cannot read model file /nonexistent/model.json: "), "{err}");
}

#[test]
fn absurd_sizes_are_findings_not_allocations() {
    let text = r#"{"format_version": 1, "kind": "finite_horizon_mdp", "n_states": 1000000000000000, "n_actions": 1, "horizon": 1,
        "transitions": [[[1.0]]]}"#;
    check(text, &["n_states: 1000000000000000, expected at most 16777216 (the reader's limit)"]);
    // Within the limit, the rows must be in the file before anything of that size is built.
    let text = text.replace("1000000000000000", "16777216");
    check(&text, &["transitions[action 0]: 1 rows, expected n_states = 16777216"]);
}
