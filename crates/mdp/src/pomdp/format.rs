//! The file format of POMDP models: kinds `discounted_pomdp` and `finite_horizon_pomdp` of the
//! gomdp model format family (`{"format_version": 1, "kind": ...}`, JSON or TOML), documented in
//! `docs/pomdp.md`.
//!
//! The fields follow the MDP kinds (`n_states`, `transitions[a][s]` rows, dense or sparse
//! [`RowSpec`], [`RewardSpec`] rewards, `*_by_time` variants for finite horizons) and add
//! `n_observations`, `observation_model[a][s']` (rows over observations), `observation_names` and
//! `initial_belief`. [`PomdpFile`] is the serde boundary; [`Pomdp::from_file`] validates it and
//! reports every problem at once, each naming its action and row.

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::format::{FORMAT_VERSION, FileSyntax, RewardSpec, RowProblem, RowSpec, matrices_from_spec, rows_to_spec};
use crate::pomdp::model::{DiscountedPomdp, FiniteHorizonPomdp, Labels, PomdpStage, check_distribution};
use crate::reader::{Sizes, holds_rows, names_problem, read_text, size_problems};
use crate::sparse::SparseMatrix;

/// Kind tag of discounted POMDP files.
pub const KIND_DISCOUNTED_POMDP: &str = "discounted_pomdp";
/// Kind tag of finite-horizon POMDP files.
pub const KIND_FINITE_HORIZON_POMDP: &str = "finite_horizon_pomdp";

/// A POMDP read from a model file: either kind.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum Pomdp {
    /// `"kind": "finite_horizon_pomdp"`, thesis eq. (2.37).
    FiniteHorizon(FiniteHorizonPomdp),
    /// `"kind": "discounted_pomdp"`, thesis eq. (2.38).
    Discounted(DiscountedPomdp),
}

/// The serde form of a POMDP file (fields not used by a kind must be absent).
// The fields it shares with `MdpFile` are repeated on purpose: `#[serde(flatten)]` of a common
// struct cannot be combined with `deny_unknown_fields`, which reports misspelt fields.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PomdpFile {
    /// Must be [`FORMAT_VERSION`].
    pub format_version: u32,
    /// [`KIND_DISCOUNTED_POMDP`] or [`KIND_FINITE_HORIZON_POMDP`].
    pub kind: String,
    /// Free text.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub description: Option<String>,
    /// Number of states S.
    pub n_states: usize,
    /// Number of actions A.
    pub n_actions: usize,
    /// Number of observations O.
    pub n_observations: usize,
    /// γ in [0, 1) (discounted only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub discount: Option<f64>,
    /// T (finite horizon only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub horizon: Option<usize>,
    /// ρ_0 (uniform when absent).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub initial_belief: Option<Vec<f64>>,
    /// `transitions[a][s]` = row `P_s(a)` over next states (time-homogeneous).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub transitions: Option<Vec<Vec<RowSpec>>>,
    /// `transitions_by_time[t][a][s]` (finite horizon only, T entries).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub transitions_by_time: Option<Vec<Vec<Vec<RowSpec>>>>,
    /// `observation_model[a][s']` = row `B_{s'}(a)` over observations (time-homogeneous).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub observation_model: Option<Vec<Vec<RowSpec>>>,
    /// `observation_model_by_time[t][a][s']` (finite horizon only, T entries).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub observation_model_by_time: Option<Vec<Vec<Vec<RowSpec>>>>,
    /// Rewards used at every t.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rewards: Option<RewardSpec>,
    /// `rewards_by_time[t]` (finite horizon only, T entries).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rewards_by_time: Option<Vec<RewardSpec>>,
    /// r_T(s) (finite horizon only; zeros when absent).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub terminal_reward: Option<Vec<f64>>,
    /// One name per state.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub state_names: Option<Vec<String>>,
    /// One name per action.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub action_names: Option<Vec<String>>,
    /// One name per observation.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub observation_names: Option<Vec<String>>,
}

impl Pomdp {
    /// Reads a model file (TOML for a `.toml` extension, JSON otherwise).
    pub fn load(path: &Path) -> Result<Self> {
        let text = read_text(path).map_err(|message| Error::PomdpFile { path: path.display().to_string(), message })?;
        Pomdp::from_text(&text, FileSyntax::from_path(path)).map_err(|e| match e {
            Error::PomdpFile { message, .. } => Error::PomdpFile { path: path.display().to_string(), message },
            other => other,
        })
    }

    /// Parses a model from JSON text.
    pub fn from_json_str(text: &str) -> Result<Self> {
        Pomdp::from_text(text, FileSyntax::Json)
    }

    /// Parses a model from JSON or TOML text: a syntax error is [`Error::PomdpFile`], every broken
    /// rule of a well-formed file is listed in one [`Error::InvalidPomdp`].
    pub fn from_text(text: &str, syntax: FileSyntax) -> Result<Self> {
        let file = syntax.parse::<PomdpFile>(text).map_err(|message| Error::PomdpFile { path: "<text>".into(), message })?;
        Pomdp::from_file(&file)
    }

    /// Validates a parsed file and builds its model.
    pub fn from_file(file: &PomdpFile) -> Result<Self> {
        let mut findings = Vec::new();
        if file.format_version != FORMAT_VERSION {
            findings.push(format!("format_version {} is not supported (expected {FORMAT_VERSION})", file.format_version));
        }
        let discounted = match file.kind.as_str() {
            KIND_DISCOUNTED_POMDP => true,
            KIND_FINITE_HORIZON_POMDP => false,
            other => {
                findings.push(format!(
                    "kind \"{other}\" is not a POMDP kind (expected \"{KIND_DISCOUNTED_POMDP}\" or \"{KIND_FINITE_HORIZON_POMDP}\")"
                ));
                return Err(Error::InvalidPomdp(findings));
            }
        };
        // Sizes are checked before anything sized by them is built (see `crate::reader`).
        let sizes = Sizes {
            n_states: file.n_states,
            n_actions: file.n_actions,
            n_observations: Some(file.n_observations),
            horizon: file.horizon.filter(|_| !discounted),
        };
        findings.extend(size_problems(sizes).into_iter().map(|p| format!("{} is {}, expected {}", p.field, p.value, p.expected)));
        for (given, field, n) in [
            (file.state_names.as_deref(), "state_names", file.n_states),
            (file.action_names.as_deref(), "action_names", file.n_actions),
            (file.observation_names.as_deref(), "observation_names", file.n_observations),
        ] {
            findings.extend(names_problem(given, field, n).map(|p| format!("{field} has {}, expected {}", p.value, p.expected)));
        }
        if !findings.is_empty() {
            return Err(Error::InvalidPomdp(findings));
        }
        let actions = names(file.action_names.as_deref(), file.n_actions);
        // Per-state tables (default names, the uniform belief, zero terminal rewards) are allocated
        // only once the transitions prove the file holds one row per state and action.
        let first_transitions = file.transitions.as_deref().or_else(|| file.transitions_by_time.as_deref().and_then(<[_]>::first).map(Vec::as_slice));
        if !holds_rows(first_transitions, file.n_actions, file.n_states) {
            let labels = Labels { states: Vec::new(), actions, observations: Vec::new() };
            match first_transitions {
                Some(rows) => {
                    let name = if file.transitions.is_some() { "transitions" } else { "t = 0: transitions" };
                    matrices(rows, file.n_states, file.n_states, name, &labels, &mut findings);
                }
                None => findings.push("transitions is missing".into()),
            }
            return Err(Error::InvalidPomdp(findings));
        }
        let labels = Labels {
            states: names(file.state_names.as_deref(), file.n_states),
            actions,
            observations: names(file.observation_names.as_deref(), file.n_observations),
        };
        let n_states = file.n_states;
        let initial_belief = file.initial_belief.clone().unwrap_or_else(|| vec![1.0 / n_states as f64; n_states]);
        // Checked here too (not only by the model constructors) so that they are reported together
        // with problems in the matrices.
        check_distribution(&initial_belief, n_states, "initial_belief", &mut findings);
        let kind = &file.kind;
        let mut forbid = |present: bool, field: &str| {
            if present {
                findings.push(format!("{field} is not a field of kind \"{kind}\""));
            }
        };
        if discounted {
            forbid(file.horizon.is_some(), "horizon");
            forbid(file.terminal_reward.is_some(), "terminal_reward");
            forbid(file.transitions_by_time.is_some(), "transitions_by_time");
            forbid(file.observation_model_by_time.is_some(), "observation_model_by_time");
            forbid(file.rewards_by_time.is_some(), "rewards_by_time");
            let discount = file.discount.unwrap_or_else(|| {
                findings.push("discount is missing".into());
                0.0
            });
            if file.discount.is_some() && !(0.0..1.0).contains(&discount) {
                findings.push(format!("discount {discount} outside [0, 1)"));
            }
            match stationary_stage(file, &labels, &mut findings) {
                Some(stage) if findings.is_empty() => {
                    Ok(Pomdp::Discounted(DiscountedPomdp::new(stage, discount, initial_belief, labels)?))
                }
                _ => Err(Error::InvalidPomdp(findings)),
            }
        } else {
            forbid(file.discount.is_some(), "discount");
            let horizon = file.horizon.unwrap_or_else(|| {
                findings.push("horizon is missing".into());
                0
            });
            let terminal_reward = file.terminal_reward.clone().unwrap_or_else(|| vec![0.0; n_states]);
            let time_varying = file.transitions_by_time.is_some()
                || file.observation_model_by_time.is_some()
                || file.rewards_by_time.is_some();
            let mut stages = Vec::new();
            if time_varying {
                let by_time = |len: Option<usize>, field: &str, findings: &mut Vec<String>| match len {
                    Some(l) if l != horizon => findings.push(format!("{field} has {l} entries, expected the horizon {horizon}")),
                    _ => {}
                };
                for (both, field) in [
                    (file.transitions.is_some() && file.transitions_by_time.is_some(), "transitions"),
                    (file.observation_model.is_some() && file.observation_model_by_time.is_some(), "observation_model"),
                    (file.rewards.is_some() && file.rewards_by_time.is_some(), "rewards"),
                ] {
                    if both {
                        findings.push(format!("give either {field} or {field}_by_time, not both"));
                    }
                }
                by_time(file.transitions_by_time.as_ref().map(Vec::len), "transitions_by_time", &mut findings);
                by_time(file.observation_model_by_time.as_ref().map(Vec::len), "observation_model_by_time", &mut findings);
                by_time(file.rewards_by_time.as_ref().map(Vec::len), "rewards_by_time", &mut findings);
                if !findings.is_empty() {
                    return Err(Error::InvalidPomdp(findings));
                }
                for t in 0..horizon {
                    let tr = at_epoch(file.transitions_by_time.as_deref(), file.transitions.as_ref(), t);
                    let ob = at_epoch(file.observation_model_by_time.as_deref(), file.observation_model.as_ref(), t);
                    let rw = at_epoch(file.rewards_by_time.as_deref(), file.rewards.as_ref(), t);
                    stages.extend(build_stage(tr, ob, rw, &labels, &format!("t = {t}: "), &mut findings));
                }
            } else {
                stages.extend(stationary_stage(file, &labels, &mut findings));
            }
            if !findings.is_empty() {
                return Err(Error::InvalidPomdp(findings));
            }
            Ok(Pomdp::FiniteHorizon(FiniteHorizonPomdp::new(horizon, stages, terminal_reward, initial_belief, labels)?))
        }
    }

    /// The serde form of this model (sparse rows), which [`Pomdp::from_file`] reads back.
    #[must_use]
    pub fn to_file(&self) -> PomdpFile {
        let labels = self.labels();
        let stage_parts = |stage: &PomdpStage| {
            let tr = rows_to_spec((0..stage.n_actions()).map(|a| stage.transition(a)));
            let ob = rows_to_spec((0..stage.n_actions()).map(|a| stage.observation(a)));
            let rw = RewardSpec::StateAction((0..stage.n_actions()).map(|a| stage.reward(a).to_vec()).collect());
            (tr, ob, rw)
        };
        let mut file = PomdpFile {
            format_version: FORMAT_VERSION,
            kind: String::new(),
            description: None,
            n_states: labels.states.len(),
            n_actions: labels.actions.len(),
            n_observations: labels.observations.len(),
            discount: None,
            horizon: None,
            initial_belief: Some(self.initial_belief().to_vec()),
            transitions: None,
            transitions_by_time: None,
            observation_model: None,
            observation_model_by_time: None,
            rewards: None,
            rewards_by_time: None,
            terminal_reward: None,
            state_names: Some(labels.states.clone()),
            action_names: Some(labels.actions.clone()),
            observation_names: Some(labels.observations.clone()),
        };
        match self {
            Pomdp::Discounted(m) => {
                let (tr, ob, rw) = stage_parts(m.stage());
                file.kind = KIND_DISCOUNTED_POMDP.into();
                file.discount = Some(m.discount());
                file.transitions = Some(tr);
                file.observation_model = Some(ob);
                file.rewards = Some(rw);
            }
            Pomdp::FiniteHorizon(m) => {
                file.kind = KIND_FINITE_HORIZON_POMDP.into();
                file.horizon = Some(m.horizon());
                file.terminal_reward = Some(m.terminal_reward().to_vec());
                if m.is_stationary() {
                    let (tr, ob, rw) = stage_parts(m.stage(0));
                    file.transitions = Some(tr);
                    file.observation_model = Some(ob);
                    file.rewards = Some(rw);
                } else {
                    let parts: Vec<_> = (0..m.horizon()).map(|t| stage_parts(m.stage(t))).collect();
                    file.transitions_by_time = Some(parts.iter().map(|p| p.0.clone()).collect());
                    file.observation_model_by_time = Some(parts.iter().map(|p| p.1.clone()).collect());
                    file.rewards_by_time = Some(parts.into_iter().map(|p| p.2).collect());
                }
            }
        }
        file
    }

    /// The model as pretty-printed JSON.
    pub fn to_json(&self) -> Result<String> {
        serde_json::to_string_pretty(&self.to_file())
            .map_err(|e| Error::PomdpFile { path: "<text>".into(), message: e.to_string() })
    }

    /// The discounted model, if this is one.
    #[must_use]
    pub fn as_discounted(&self) -> Option<&DiscountedPomdp> {
        match self {
            Pomdp::Discounted(m) => Some(m),
            Pomdp::FiniteHorizon(_) => None,
        }
    }

    /// The finite-horizon model, if this is one.
    #[must_use]
    pub fn as_finite_horizon(&self) -> Option<&FiniteHorizonPomdp> {
        match self {
            Pomdp::FiniteHorizon(m) => Some(m),
            Pomdp::Discounted(_) => None,
        }
    }

    /// The kind tag of the model in files.
    #[must_use]
    pub fn kind(&self) -> &'static str {
        match self {
            Pomdp::FiniteHorizon(_) => KIND_FINITE_HORIZON_POMDP,
            Pomdp::Discounted(_) => KIND_DISCOUNTED_POMDP,
        }
    }

    /// State, action and observation names.
    #[must_use]
    pub fn labels(&self) -> &Labels {
        match self {
            Pomdp::FiniteHorizon(m) => m.labels(),
            Pomdp::Discounted(m) => m.labels(),
        }
    }

    /// The initial belief `ρ_0`.
    #[must_use]
    pub fn initial_belief(&self) -> &[f64] {
        match self {
            Pomdp::FiniteHorizon(m) => m.initial_belief(),
            Pomdp::Discounted(m) => m.initial_belief(),
        }
    }
}

/// The given names (their count already checked), or `"0"`, `"1"`, ... when absent.
fn names(given: Option<&[String]>, n: usize) -> Vec<String> {
    given.map_or_else(|| (0..n).map(|i| i.to_string()).collect(), <[String]>::to_vec)
}

/// Converts `rows[a][r]` into one `n_rows x n_cols` matrix per action, reporting shapes and
/// indices; `None` after any finding (a POMDP file is only built when it is entirely valid).
fn matrices(
    rows: &[Vec<RowSpec>],
    n_rows: usize,
    n_cols: usize,
    name: &str,
    labels: &Labels,
    findings: &mut Vec<String>,
) -> Option<Vec<SparseMatrix>> {
    let n_actions = labels.actions.len();
    let here = |a: usize| format!("{name}[action {}]", labels.action(a));
    let before = findings.len();
    let out = matrices_from_spec(rows, n_actions, n_rows, n_cols, &mut |problem| {
        findings.push(match problem {
            RowProblem::ActionCount { len } => format!("{name} has {len} entries, expected one per action ({n_actions})"),
            RowProblem::RowCount { action, len } => format!("{} has {len} rows, expected {n_rows}", here(action)),
            RowProblem::DenseLength { action, row, len } => format!("{} row {row} has {len} entries, expected {n_cols}", here(action)),
            RowProblem::IndexOutOfRange { action, row, index } => {
                format!("{} row {row}: index {index} out of range 0..{n_cols}", here(action))
            }
            RowProblem::BadKey { action, row, key } => format!("{} row {row}: key \"{key}\" is not an index", here(action)),
            RowProblem::Matrix { action, error } => format!("{}: {error}", here(action)),
        });
    });
    out.filter(|_| findings.len() == before)
}

/// A field's entry for epoch `t`: entry t of its `*_by_time` form when given, else the one entry
/// that serves every epoch.
fn at_epoch<'a, T>(by_time: Option<&'a [T]>, shared: Option<&'a T>, t: usize) -> Option<&'a T> {
    by_time.map_or(shared, |entries| entries.get(t))
}

/// The one stage of a model whose fields are all time-homogeneous.
fn stationary_stage(file: &PomdpFile, labels: &Labels, findings: &mut Vec<String>) -> Option<PomdpStage> {
    build_stage(file.transitions.as_ref(), file.observation_model.as_ref(), file.rewards.as_ref(), labels, "", findings)
}

fn build_stage(
    transitions: Option<&Vec<Vec<RowSpec>>>,
    observations: Option<&Vec<Vec<RowSpec>>>,
    rewards: Option<&RewardSpec>,
    labels: &Labels,
    context: &str,
    findings: &mut Vec<String>,
) -> Option<PomdpStage> {
    let n_states = labels.states.len();
    let n_obs = labels.observations.len();
    let before = findings.len();
    let mut missing = |present: bool, field: &str| {
        if !present {
            findings.push(format!("{context}{field} is missing"));
        }
    };
    missing(transitions.is_some(), "transitions");
    missing(observations.is_some(), "observation_model");
    missing(rewards.is_some(), "rewards");
    let tr = transitions.and_then(|t| matrices(t, n_states, n_states, &format!("{context}transitions"), labels, findings));
    let ob = observations
        .and_then(|o| matrices(o, n_states, n_obs, &format!("{context}observation_model"), labels, findings));
    let rw = match (rewards, &tr) {
        (Some(RewardSpec::StateAction(v)), _) => Some(v.clone()),
        (Some(RewardSpec::Transition(rows)), Some(p)) => {
            // r(s, a) = Σ_s' P(s, s'|a) r(s, a, s').
            matrices(rows, n_states, n_states, &format!("{context}rewards.transition"), labels, findings).map(|r| {
                r.iter()
                    .zip(p)
                    .map(|(r, p)| {
                        (0..n_states)
                            .map(|s| {
                                let (cols, vals) = p.row(s);
                                cols.iter().zip(vals).map(|(c, q)| q * r.get(s, *c as usize)).sum()
                            })
                            .collect()
                    })
                    .collect()
            })
        }
        _ => None,
    };
    if findings.len() > before {
        return None;
    }
    let (tr, ob, rw) = (tr?, ob?, rw?);
    PomdpStage::collect(tr, ob, rw, labels, context, findings)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn findings(text: &str) -> Vec<String> {
        match Pomdp::from_json_str(text) {
            Err(Error::InvalidPomdp(findings)) => findings,
            other => panic!("expected invalid, got {other:?}"),
        }
    }

    #[test]
    fn row_problems_name_their_action_and_row() {
        let head = r#""format_version": 1, "kind": "discounted_pomdp", "n_states": 2, "n_actions": 1, "n_observations": 2,
            "discount": 0.9, "action_names": ["listen"], "rewards": {"state_action": [[0.0, 0.0]]}"#;
        let rows = format!(
            r#"{{{head}, "transitions": [[[0.5, 0.5, 0.0], {{"1": 1.0, "7": 0.1, "x": 0.5}}]], "observation_model": [[[1.0, 0.0]]]}}"#
        );
        assert_eq!(
            findings(&rows),
            [
                "transitions[action 0 `listen`] row 0 has 3 entries, expected 2",
                "transitions[action 0 `listen`] row 1: index 7 out of range 0..2",
                "transitions[action 0 `listen`] row 1: key \"x\" is not an index",
                "observation_model[action 0 `listen`] has 1 rows, expected 2",
            ]
        );
        let actions = format!(r#"{{{head}, "transitions": [[[1.0, 0.0], [0.0, 1.0]], []], "observation_model": [[[1.0, 0.0], [0.0, 1.0]]]}}"#);
        assert_eq!(findings(&actions), ["transitions has 2 entries, expected one per action (1)"]);
    }

    /// A header may claim any size: the claim is checked against the documented limits before
    /// anything is allocated, and a claim within them must be backed by rows in the file.
    #[test]
    fn crafted_sizes_are_findings_not_allocations() {
        let with = |n_states: &str, rest: &str| {
            format!(
                r#"{{"format_version": 1, "kind": "discounted_pomdp", "n_states": {n_states}, "n_actions": 1, "n_observations": 1,
                "discount": 0.9, "rewards": {{"state_action": [[0.0]]}}, "observation_model": [[[1.0]]]{rest}}}"#
            )
        };
        assert_eq!(
            findings(&with("1000000000000000", r#", "transitions": [[[1.0]]]"#)),
            ["n_states is 1000000000000000, expected at most 16777216 (the reader's limit)"]
        );
        // Within the limit but with one row in the file: a shape finding, no per-state tables.
        assert_eq!(
            findings(&with("16777216", r#", "transitions": [[[1.0]]]"#)),
            ["transitions[action 0] has 1 rows, expected 16777216"]
        );
        assert_eq!(findings(&with("16777216", "")), ["transitions is missing"]);
        // A float is not a count: a parse error naming the field's type.
        let err = Pomdp::from_json_str(&with("1e15", r#", "transitions": [[[1.0]]]"#)).unwrap_err().to_string();
        assert!(err.contains("invalid type: floating point `1000000000000000.0`, expected usize"), "{err}");
        let toml = "format_version = 1\nkind = \"discounted_pomdp\"\nn_states = 1e15\nn_actions = 1\nn_observations = 1\n";
        assert!(Pomdp::from_text(toml, FileSyntax::Toml).is_err());
        // A finite horizon beyond the limit.
        let long = r#"{"format_version": 1, "kind": "finite_horizon_pomdp", "n_states": 1, "n_actions": 1, "n_observations": 1,
            "horizon": 100000000000000, "transitions": [[[1.0]]], "observation_model": [[[1.0]]], "rewards": {"state_action": [[0.0]]}}"#;
        assert_eq!(findings(long), [format!("horizon is 100000000000000, expected at most {} (the reader's limit)", crate::MAX_HORIZON)]);
    }

    #[test]
    fn a_written_model_reads_back_identically() {
        let text = r#"{"format_version": 1, "kind": "finite_horizon_pomdp", "n_states": 2, "n_actions": 1, "n_observations": 2,
            "horizon": 2, "observation_model": [[[0.75, 0.25], {"1": 1.0}]],
            "transitions_by_time": [[[[0.5, 0.5], [0.0, 1.0]]], [[{"0": 1.0}, [0.25, 0.75]]]],
            "rewards": {"transition": [[[2.0, 4.0], {}]]}}"#;
        let model = Pomdp::from_json_str(text).unwrap();
        let again = Pomdp::from_json_str(&model.to_json().unwrap()).unwrap();
        assert_eq!(again, model);
        let m = model.as_finite_horizon().unwrap();
        // r(0, a) = Σ_s' P(0, s'|a) r(0, a, s') at each epoch: 0.5·2 + 0.5·4, then 1·2.
        assert_eq!((m.stage(0).reward(0)[0], m.stage(1).reward(0)[0]), (3.0, 2.0));
    }
}
