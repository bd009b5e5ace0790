//! The model file format (JSON, or TOML with the same fields), documented in
//! `docs/model-format.md`.
//!
//! Every file is one object `{"format_version": 1, "kind": ..., ...}`; this module reads the MDP
//! kinds `discounted_mdp` (thesis eq. (2.6)) and `finite_horizon_mdp` (eq. (2.5)), the POMDP
//! kinds live in [`crate::pomdp`]. The serde types here are the boundary only: [`read_model`]
//! turns them into the validated core types, and [`check_model_text`] returns every finding
//! (file-level ones such as out-of-range indices and model-level ones such as row sums) at once.

use std::collections::BTreeMap;
use std::path::Path;

use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::model::{DiscountedMdp, FiniteHorizonMdp, RewardModel};
use crate::reader::{Problem, Sizes, names_problem, read_text, size_problems};
use crate::sparse::SparseMatrix;
use crate::validate::Finding;

/// The format version this build reads and writes.
pub const FORMAT_VERSION: u32 = 1;

/// Kind tag of discounted MDP files.
pub const KIND_DISCOUNTED_MDP: &str = "discounted_mdp";
/// Kind tag of finite-horizon MDP files.
pub const KIND_FINITE_HORIZON_MDP: &str = "finite_horizon_mdp";

/// Syntax of a model file.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FileSyntax {
    /// JSON (`.json`).
    Json,
    /// TOML (`.toml`), which unlike JSON can spell `nan` and `inf`.
    Toml,
}

/// A tabular MDP read from a file: either kind.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum TabularModel {
    /// `"kind": "discounted_mdp"`, thesis eq. (2.6).
    Discounted(DiscountedMdp),
    /// `"kind": "finite_horizon_mdp"`, thesis eq. (2.5).
    FiniteHorizon(FiniteHorizonMdp),
}

/// A model file's model with its optional labels.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelDocument {
    /// The validated model.
    pub model: TabularModel,
    /// Free text describing the model.
    pub description: Option<String>,
    /// One name per state, if given.
    pub state_names: Option<Vec<String>>,
    /// One name per action, if given.
    pub action_names: Option<Vec<String>>,
}

/// The outcome of checking a model file: every finding, and the model when there are none.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelCheck {
    /// Every broken rule; empty for a valid file.
    pub findings: Vec<Finding>,
    /// The model, when the file is valid.
    pub document: Option<ModelDocument>,
}

/// One row of a transition (or transition-reward) matrix in a file: either dense, one number per
/// state, or sparse, an object from successor index (as a string) to value.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum RowSpec {
    /// `[0.0, 0.5, 0.5]`.
    Dense(Vec<f64>),
    /// `{"1": 0.5, "2": 0.5}`.
    Sparse(BTreeMap<String, f64>),
}

/// Rewards in a file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum RewardSpec {
    /// `{"state_action": [[r(s, a) for s] for a]}`.
    StateAction(Vec<Vec<f64>>),
    /// `{"transition": [[row r(s, a, .) for s] for a]}`, rows as in [`RowSpec`].
    Transition(Vec<Vec<RowSpec>>),
}

/// The serde form of a model file (both MDP kinds; fields not used by a kind must be absent).
// The fields shared with `PomdpFile` are repeated there on purpose: `#[serde(flatten)]` of a
// common struct cannot be combined with `deny_unknown_fields`, which reports misspelt fields.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MdpFile {
    /// Must be [`FORMAT_VERSION`].
    pub format_version: u32,
    /// [`KIND_DISCOUNTED_MDP`] or [`KIND_FINITE_HORIZON_MDP`].
    pub kind: String,
    /// Free text.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub description: Option<String>,
    /// Number of states S.
    pub n_states: usize,
    /// Number of actions A.
    pub n_actions: usize,
    /// gamma in [0, 1) (discounted only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub discount: Option<f64>,
    /// T (finite horizon only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub horizon: Option<usize>,
    /// `transitions[a][s]` = row P_s(a) (time-homogeneous).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub transitions: Option<Vec<Vec<RowSpec>>>,
    /// `transitions_by_time[t][a][s]` = row P_s(a, t) (finite horizon only, T entries).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub transitions_by_time: Option<Vec<Vec<Vec<RowSpec>>>>,
    /// Rewards used at every t.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rewards: Option<RewardSpec>,
    /// `rewards_by_time[t]` (finite horizon only, T entries).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rewards_by_time: Option<Vec<RewardSpec>>,
    /// r_T(s) (finite horizon only; zeros when absent).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub terminal_reward: Option<Vec<f64>>,
    /// The goal states G of thesis §3.2 (optional; used by the generalized-GOMDP report).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub goal_states: Option<Vec<usize>>,
    /// One name per state.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub state_names: Option<Vec<String>>,
    /// One name per action.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub action_names: Option<Vec<String>>,
}

/// The two fields every model file of the family starts with.
#[derive(Debug, Clone, Deserialize)]
pub struct FileHeader {
    /// The format version.
    pub format_version: Option<u64>,
    /// The kind tag.
    pub kind: Option<String>,
}

/// A problem with the `rows[a][r]` of a matrix in a file, found by [`matrices_from_spec`].
///
/// The MDP and POMDP kinds word these differently in their findings (MDP rows are states and
/// carry `Finding` locations, POMDP rows carry action names), so each reader formats its own.
#[derive(Debug)]
pub(crate) enum RowProblem<'a> {
    /// `rows` has `len` entries, not one per action.
    ActionCount { len: usize },
    /// `rows[action]` has `len` rows, not `n_rows`.
    RowCount { action: usize, len: usize },
    /// Dense row `row` of `rows[action]` has `len` entries, not `n_cols`; extra entries are dropped.
    DenseLength { action: usize, row: usize, len: usize },
    /// A sparse key of row `row` of `rows[action]` is the column `index >= n_cols`; it is dropped.
    IndexOutOfRange { action: usize, row: usize, index: usize },
    /// A sparse key of row `row` of `rows[action]` is not a column index; it is dropped.
    BadKey { action: usize, row: usize, key: &'a str },
    /// The entries of `rows[action]` do not make a sparse matrix.
    Matrix { action: usize, error: Error },
}

impl TabularModel {
    /// Number of states.
    #[must_use]
    pub fn n_states(&self) -> usize {
        match self {
            TabularModel::Discounted(m) => m.n_states(),
            TabularModel::FiniteHorizon(m) => m.n_states(),
        }
    }

    /// Number of actions.
    #[must_use]
    pub fn n_actions(&self) -> usize {
        match self {
            TabularModel::Discounted(m) => m.n_actions(),
            TabularModel::FiniteHorizon(m) => m.n_actions(),
        }
    }

    /// The kind tag of the model in files.
    #[must_use]
    pub fn kind(&self) -> &'static str {
        match self {
            TabularModel::Discounted(_) => KIND_DISCOUNTED_MDP,
            TabularModel::FiniteHorizon(_) => KIND_FINITE_HORIZON_MDP,
        }
    }
}

impl FileSyntax {
    /// TOML for a `.toml` extension, JSON otherwise.
    #[must_use]
    pub fn from_path(path: &Path) -> Self {
        match path.extension().and_then(|e| e.to_str()) {
            Some(ext) if ext.eq_ignore_ascii_case("toml") => FileSyntax::Toml,
            _ => FileSyntax::Json,
        }
    }

    /// Deserializes `text` in this syntax; the error is the parser's message.
    pub(crate) fn parse<T: DeserializeOwned>(self, text: &str) -> std::result::Result<T, String> {
        match self {
            FileSyntax::Json => serde_json::from_str(text).map_err(|e| e.to_string()),
            FileSyntax::Toml => toml::from_str(text).map_err(|e| e.to_string()),
        }
    }
}

/// Reads the header (`format_version`, `kind`) of a file of the model family, so callers can
/// dispatch between MDP and POMDP readers.
pub fn read_header(text: &str, syntax: FileSyntax) -> Result<FileHeader> {
    syntax.parse::<FileHeader>(text).map_err(|message| Error::ModelFile { path: "<text>".into(), message })
}

/// Reads and validates a model file (JSON, or TOML for `.toml`).
pub fn read_model(path: &Path) -> Result<ModelDocument> {
    let check = check_model_path(path)?;
    match check.document {
        Some(doc) if check.findings.is_empty() => Ok(doc),
        _ => Err(Error::InvalidModel(check.findings)),
    }
}

/// Reads, parses and validates a model file, returning every finding; a file that cannot be read
/// or parsed is an [`Error::ModelFile`] naming the path.
pub fn check_model_path(path: &Path) -> Result<ModelCheck> {
    let text = read_text(path).map_err(|message| Error::ModelFile { path: path.display().to_string(), message })?;
    check_model_text(&text, FileSyntax::from_path(path)).map_err(|e| match e {
        Error::ModelFile { message, .. } => Error::ModelFile { path: path.display().to_string(), message },
        other => other,
    })
}

/// Parses and validates a model text; a syntax error is an [`Error::ModelFile`], every broken
/// rule of a well-formed file is a finding.
pub fn check_model_text(text: &str, syntax: FileSyntax) -> Result<ModelCheck> {
    let file = syntax.parse::<MdpFile>(text).map_err(|message| Error::ModelFile { path: "<text>".into(), message })?;
    Ok(check_model_file(&file))
}

/// Validates a parsed file and builds its model.
#[must_use]
pub fn check_model_file(file: &MdpFile) -> ModelCheck {
    let mut findings = Vec::new();
    if file.format_version != FORMAT_VERSION {
        findings.push(Finding::new("format_version", format!("{} is not supported (expected {FORMAT_VERSION})", file.format_version)));
    }
    let n_states = file.n_states;
    let n_actions = file.n_actions;
    // Sizes are checked before anything sized by them is built (see `crate::reader`).
    let size_findings = size_problems(Sizes { n_states, n_actions, n_observations: None, horizon: file.horizon });
    let sizes_ok = size_findings.is_empty();
    let problems = size_findings
        .into_iter()
        .chain(names_problem(file.state_names.as_deref(), "state_names", n_states))
        .chain(names_problem(file.action_names.as_deref(), "action_names", n_actions));
    findings.extend(problems.map(|Problem { field, value, expected }| Finding::new(field, format!("{value}, expected {expected}"))));
    let discounted = match file.kind.as_str() {
        KIND_DISCOUNTED_MDP => true,
        KIND_FINITE_HORIZON_MDP => false,
        other => {
            let hint = if other.ends_with("pomdp") { "; POMDP files are read by `gomdp pomdp`" } else { "" };
            findings.push(Finding::new(
                "kind",
                format!("\"{other}\" is not an MDP kind (expected \"{KIND_DISCOUNTED_MDP}\" or \"{KIND_FINITE_HORIZON_MDP}\"){hint}"),
            ));
            return ModelCheck { findings, document: None };
        }
    };
    if !sizes_ok {
        return ModelCheck { findings, document: None };
    }
    let mut model = if discounted { build_discounted(file, &mut findings) } else { build_finite_horizon(file, &mut findings) };
    if let Some(goals) = &file.goal_states
        && let Some(m) = model.take()
    {
        model = match m {
            TabularModel::Discounted(d) => d.with_goal_states(goals.clone()).map(TabularModel::Discounted),
            TabularModel::FiniteHorizon(f) => f.with_goal_states(goals.clone()).map(TabularModel::FiniteHorizon),
        }
        .map_err(|e| push_model_error(e, &mut findings))
        .ok();
    }
    let document = model.filter(|_| findings.is_empty()).map(|model| ModelDocument {
        model,
        description: file.description.clone(),
        state_names: file.state_names.clone(),
        action_names: file.action_names.clone(),
    });
    ModelCheck { findings, document }
}

/// Writes a model in the file format (sparse rows), with optional labels.
pub fn model_to_file(document: &ModelDocument) -> MdpFile {
    let rewards = |r: &RewardModel| match r {
        RewardModel::StateAction(v) => RewardSpec::StateAction(v.clone()),
        RewardModel::Transition(m) => RewardSpec::Transition(rows_to_spec(m)),
    };
    let mut file = MdpFile {
        format_version: FORMAT_VERSION,
        kind: document.model.kind().to_string(),
        description: document.description.clone(),
        n_states: document.model.n_states(),
        n_actions: document.model.n_actions(),
        discount: None,
        horizon: None,
        transitions: None,
        transitions_by_time: None,
        rewards: None,
        rewards_by_time: None,
        terminal_reward: None,
        goal_states: None,
        state_names: document.state_names.clone(),
        action_names: document.action_names.clone(),
    };
    match &document.model {
        TabularModel::Discounted(m) => {
            file.discount = Some(m.discount());
            file.transitions = Some(rows_to_spec(m.transitions()));
            file.rewards = Some(rewards(m.rewards()));
            file.goal_states = (!m.goal_states().is_empty()).then(|| m.goal_states().to_vec());
        }
        TabularModel::FiniteHorizon(m) => {
            let horizon = m.horizon();
            file.horizon = Some(horizon);
            file.terminal_reward = Some(m.terminal_rewards().to_vec());
            file.goal_states = (!m.goal_states().is_empty()).then(|| m.goal_states().to_vec());
            // Time-homogeneous parts are written once, time-indexed ones per t.
            let shared_p = horizon == 0 || (1..horizon).all(|t| std::ptr::eq(m.transitions_at(t), m.transitions_at(0)));
            let shared_r = horizon == 0 || (1..horizon).all(|t| std::ptr::eq(m.rewards_at(t), m.rewards_at(0)));
            if shared_p {
                file.transitions = Some(rows_to_spec(m.transitions_at(0)));
            } else {
                file.transitions_by_time = Some((0..horizon).map(|t| rows_to_spec(m.transitions_at(t))).collect());
            }
            if shared_r {
                file.rewards = Some(rewards(m.rewards_at(0)));
            } else {
                file.rewards_by_time = Some((0..horizon).map(|t| rewards(m.rewards_at(t))).collect());
            }
        }
    }
    file
}

/// The model as pretty JSON in the file format.
pub fn model_to_json(document: &ModelDocument) -> Result<String> {
    serde_json::to_string_pretty(&model_to_file(document)).map_err(|e| Error::ModelFile { path: "<output>".into(), message: e.to_string() })
}

/// `rows[a][r]` of one matrix per action as sparse [`RowSpec`]s, the form both the MDP and the
/// POMDP kinds write.
pub(crate) fn rows_to_spec<'m>(matrices: impl IntoIterator<Item = &'m SparseMatrix>) -> Vec<Vec<RowSpec>> {
    matrices
        .into_iter()
        .map(|m| {
            (0..m.n_rows())
                .map(|row| {
                    let (cols, vals) = m.row(row);
                    RowSpec::Sparse(cols.iter().zip(vals).map(|(c, v)| (c.to_string(), *v)).collect())
                })
                .collect()
        })
        .collect()
}

/// Converts `rows[a][r]` (dense or sparse [`RowSpec`]s) into one `n_rows x n_cols` matrix per
/// action for both the MDP and the POMDP kinds, reporting every problem and dropping the offending
/// entries.
///
/// Returns `None` when the number of actions or of rows is wrong or a matrix cannot be built;
/// dropped entries alone leave the matrices standing, so the model's own checks (row sums) can
/// still run on them.
pub(crate) fn matrices_from_spec<'a>(
    rows: &'a [Vec<RowSpec>],
    n_actions: usize,
    n_rows: usize,
    n_cols: usize,
    report: &mut dyn FnMut(RowProblem<'a>),
) -> Option<Vec<SparseMatrix>> {
    if rows.len() != n_actions {
        report(RowProblem::ActionCount { len: rows.len() });
        return None;
    }
    let mut ok = true;
    let mut out = Vec::with_capacity(n_actions);
    for (action, per_row) in rows.iter().enumerate() {
        if per_row.len() != n_rows {
            report(RowProblem::RowCount { action, len: per_row.len() });
            ok = false;
            continue;
        }
        let mut triplets = Vec::new();
        for (row, spec) in per_row.iter().enumerate() {
            match spec {
                RowSpec::Dense(values) => {
                    if values.len() != n_cols {
                        report(RowProblem::DenseLength { action, row, len: values.len() });
                    }
                    triplets.extend(values.iter().take(n_cols).enumerate().filter(|(_, v)| **v != 0.0).map(|(c, v)| (row, c, *v)));
                }
                RowSpec::Sparse(entries) => {
                    for (key, v) in entries {
                        match key.parse::<usize>() {
                            Ok(c) if c < n_cols => triplets.push((row, c, *v)),
                            Ok(index) => report(RowProblem::IndexOutOfRange { action, row, index }),
                            Err(_) => report(RowProblem::BadKey { action, row, key }),
                        }
                    }
                }
            }
        }
        match SparseMatrix::from_triplets(n_rows, n_cols, &triplets) {
            Ok(m) => out.push(m),
            Err(error) => {
                report(RowProblem::Matrix { action, error });
                ok = false;
            }
        }
    }
    ok.then_some(out)
}

fn push_model_error(err: Error, findings: &mut Vec<Finding>) {
    match err {
        Error::InvalidModel(list) => findings.extend(list),
        other => findings.push(Finding::new("model", other.to_string())),
    }
}

/// Converts `rows[a][s]` into one `S x S` matrix per action, reporting shape and index problems
/// and dropping the offending entries. Returns `None` when the number of actions or rows is wrong.
fn matrices_from_rows(rows: &[Vec<RowSpec>], n_states: usize, n_actions: usize, name: &str, findings: &mut Vec<Finding>) -> Option<Vec<SparseMatrix>> {
    let at_action = |action: usize| format!("{name}[action {action}]");
    let at_row = |action: usize, state: usize| format!("{name}[action {action}][state {state}]");
    matrices_from_spec(rows, n_actions, n_states, n_states, &mut |problem| {
        findings.push(match problem {
            RowProblem::ActionCount { len } => Finding::new(name, format!("{len} actions, expected n_actions = {n_actions}")),
            RowProblem::RowCount { action, len } => Finding::new(at_action(action), format!("{len} rows, expected n_states = {n_states}")),
            RowProblem::DenseLength { action, row, len } => {
                Finding::new(at_row(action, row), format!("dense row has {len} entries, expected n_states = {n_states}"))
            }
            RowProblem::IndexOutOfRange { action, row, index } => {
                Finding::new(at_row(action, row), format!("successor index {index} out of range 0..{n_states}"))
            }
            RowProblem::BadKey { action, row, key } => Finding::new(at_row(action, row), format!("successor key \"{key}\" is not a state index")),
            RowProblem::Matrix { action, error } => Finding::new(at_action(action), error.to_string()),
        });
    })
}

fn reward_from_spec(spec: &RewardSpec, n_states: usize, n_actions: usize, name: &str, findings: &mut Vec<Finding>) -> Option<RewardModel> {
    match spec {
        RewardSpec::StateAction(v) => Some(RewardModel::StateAction(v.clone())),
        RewardSpec::Transition(rows) => matrices_from_rows(rows, n_states, n_actions, name, findings).map(RewardModel::Transition),
    }
}

fn forbid<T>(field: &Option<T>, name: &str, kind: &str, findings: &mut Vec<Finding>) {
    if field.is_some() {
        findings.push(Finding::new(name, format!("not a field of kind \"{kind}\"")));
    }
}

/// Reads a finite-horizon field given either once (`name`, used at every t) or per time step
/// (`{name}_by_time`, entry t read under the name `{name}[t {t}]`): one layer or one per t.
/// `absent` decides what a file that gives neither means; giving both is a finding.
fn time_layers<S, T>(
    shared: Option<&S>,
    by_time: Option<&[S]>,
    name: &str,
    findings: &mut Vec<Finding>,
    read: impl Fn(&S, &str, &mut Vec<Finding>) -> Option<T>,
    absent: impl FnOnce(&mut Vec<Finding>) -> Option<Vec<T>>,
) -> Option<Vec<T>> {
    match (shared, by_time) {
        (Some(spec), None) => read(spec, name, findings).map(|layer| vec![layer]),
        (None, Some(by_time)) => {
            // Every layer is read (not only up to the first broken one) so all findings show.
            let layers: Vec<Option<T>> = by_time.iter().enumerate().map(|(t, spec)| read(spec, &format!("{name}[t {t}]"), findings)).collect();
            layers.into_iter().collect()
        }
        (Some(_), Some(_)) => {
            findings.push(Finding::new(format!("{name}_by_time"), format!("give either {name} or {name}_by_time, not both")));
            None
        }
        (None, None) => absent(findings),
    }
}

fn build_discounted(file: &MdpFile, findings: &mut Vec<Finding>) -> Option<TabularModel> {
    let (n_states, n_actions) = (file.n_states, file.n_actions);
    forbid(&file.horizon, "horizon", KIND_DISCOUNTED_MDP, findings);
    forbid(&file.transitions_by_time, "transitions_by_time", KIND_DISCOUNTED_MDP, findings);
    forbid(&file.rewards_by_time, "rewards_by_time", KIND_DISCOUNTED_MDP, findings);
    forbid(&file.terminal_reward, "terminal_reward", KIND_DISCOUNTED_MDP, findings);
    let Some(discount) = file.discount else {
        findings.push(Finding::new("discount", "missing"));
        return None;
    };
    let Some(rows) = &file.transitions else {
        findings.push(Finding::new("transitions", "missing"));
        return None;
    };
    let Some(reward_spec) = &file.rewards else {
        findings.push(Finding::new("rewards", "missing"));
        return None;
    };
    let transitions = matrices_from_rows(rows, n_states, n_actions, "transitions", findings);
    let rewards = reward_from_spec(reward_spec, n_states, n_actions, "rewards", findings);
    let (transitions, rewards) = (transitions?, rewards?);
    DiscountedMdp::new(transitions, rewards, discount).map(TabularModel::Discounted).map_err(|e| push_model_error(e, findings)).ok()
}

fn build_finite_horizon(file: &MdpFile, findings: &mut Vec<Finding>) -> Option<TabularModel> {
    let (n_states, n_actions) = (file.n_states, file.n_actions);
    forbid(&file.discount, "discount", KIND_FINITE_HORIZON_MDP, findings);
    let Some(horizon) = file.horizon else {
        findings.push(Finding::new("horizon", "missing"));
        return None;
    };
    let transitions = time_layers(
        file.transitions.as_ref(),
        file.transitions_by_time.as_deref(),
        "transitions",
        findings,
        |rows, name, findings| matrices_from_rows(rows, n_states, n_actions, name, findings),
        |findings| {
            findings.push(Finding::new("transitions", "missing (give transitions or transitions_by_time)"));
            None
        },
    );
    let rewards = time_layers(
        file.rewards.as_ref(),
        file.rewards_by_time.as_deref(),
        "rewards",
        findings,
        |spec, name, findings| reward_from_spec(spec, n_states, n_actions, name, findings),
        // No rewards at all: r = 0, only the terminal reward counts (as in thesis Figure 2.1).
        // Allocated only once the transitions have proven n_states rows exist in the file.
        |_| transitions.as_ref().map(|_| vec![RewardModel::StateAction(vec![vec![0.0; n_states]; n_actions])]),
    );
    let (transitions, rewards) = (transitions?, rewards?);
    let terminal_reward = file.terminal_reward.clone().unwrap_or_else(|| vec![0.0; n_states]);
    FiniteHorizonMdp::new(horizon, transitions, rewards, terminal_reward).map(TabularModel::FiniteHorizon).map_err(|e| push_model_error(e, findings)).ok()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_written_model_reads_back_identically() {
        let text = r#"{"format_version": 1, "kind": "discounted_mdp", "n_states": 2, "n_actions": 2, "discount": 0.9,
            "transitions": [[[0.5, 0.5], {"1": 1.0}], [{"0": 1.0}, [0.25, 0.75]]],
            "rewards": {"transition": [[[1.0, 2.0], {}], [{"0": -1.0}, [0.0, 3.0]]]},
            "goal_states": [1], "state_names": ["a", "b"]}"#;
        let check = check_model_text(text, FileSyntax::Json).unwrap();
        assert!(check.findings.is_empty(), "{:?}", check.findings);
        let doc = check.document.unwrap();
        let json = model_to_json(&doc).unwrap();
        let again = check_model_text(&json, FileSyntax::Json).unwrap().document.unwrap();
        assert_eq!(again, doc);
        let TabularModel::Discounted(m) = &doc.model else { panic!("kind") };
        assert_eq!(m.expected_reward(0, 0), 1.5);
        assert_eq!(m.goal_states(), &[1]);
    }

    fn findings(text: &str) -> Vec<String> {
        let check = check_model_text(text, FileSyntax::Json).unwrap();
        assert!(check.document.is_none() || check.findings.is_empty());
        check.findings.iter().map(ToString::to_string).collect()
    }

    #[test]
    fn row_problems_name_their_action_and_state() {
        let text = r#"{"format_version": 1, "kind": "discounted_mdp", "n_states": 2, "n_actions": 1, "discount": 0.9,
            "transitions": [[[0.5, 0.5, 0.0], {"1": 1.0, "7": 0.1, "x": 0.5}]],
            "rewards": {"transition": [[[1.0, 0.0]]]}}"#;
        assert_eq!(
            findings(text),
            [
                "transitions[action 0][state 0]: dense row has 3 entries, expected n_states = 2",
                "transitions[action 0][state 1]: successor index 7 out of range 0..2",
                "transitions[action 0][state 1]: successor key \"x\" is not a state index",
                "rewards[action 0]: 1 rows, expected n_states = 2",
            ]
        );
    }

    #[test]
    fn finite_horizon_fields_come_once_or_per_time_step() {
        let head = r#""format_version": 1, "kind": "finite_horizon_mdp", "n_states": 1, "n_actions": 1, "horizon": 2"#;
        let both = format!(
            r#"{{{head}, "transitions": [[[1.0]]], "transitions_by_time": [[[[1.0]]], [[[1.0]]]],
            "rewards": {{"state_action": [[0.0]]}}, "rewards_by_time": [{{"state_action": [[0.0]]}}, {{"state_action": [[0.0]]}}]}}"#
        );
        assert_eq!(
            findings(&both),
            [
                "transitions_by_time: give either transitions or transitions_by_time, not both",
                "rewards_by_time: give either rewards or rewards_by_time, not both",
            ]
        );
        assert_eq!(findings(&format!("{{{head}}}")), ["transitions: missing (give transitions or transitions_by_time)"]);
        // Every layer is read, each named by its time step.
        let layers = format!(r#"{{{head}, "transitions": [[[1.0]]], "rewards_by_time": [{{"transition": []}}, {{"transition": [[[1.0], [2.0]]]}}]}}"#);
        assert_eq!(findings(&layers), ["rewards[t 0]: 0 actions, expected n_actions = 1", "rewards[t 1][action 0]: 2 rows, expected n_states = 1"]);
        // Neither rewards field: r = 0, the terminal reward alone counts.
        let no_rewards = check_model_text(&format!(r#"{{{head}, "transitions": [[[1.0]]], "terminal_reward": [3.0]}}"#), FileSyntax::Json).unwrap();
        let TabularModel::FiniteHorizon(m) = no_rewards.document.unwrap().model else { panic!("kind") };
        assert_eq!((m.expected_reward(0, 0, 1), m.terminal_reward(0)), (0.0, 3.0));
    }

    /// The MDP reader applies the same size limits as the POMDP reader, before allocating.
    #[test]
    fn crafted_sizes_are_findings_not_allocations() {
        let discounted = |n_states: &str| {
            format!(
                r#"{{"format_version": 1, "kind": "discounted_mdp", "n_states": {n_states}, "n_actions": 1, "discount": 0.9,
                "transitions": [[[1.0]]], "rewards": {{"state_action": [[0.0]]}}}}"#
            )
        };
        assert_eq!(findings(&discounted("1000000000000000")), ["n_states: 1000000000000000, expected at most 16777216 (the reader's limit)"]);
        // Within the limit but with one row in the file: a shape finding, no per-state tables.
        assert!(findings(&discounted("16777216"))[0].starts_with("transitions[action 0]: 1 rows, expected n_states = 16777216"));
        let err = check_model_text(&discounted("1e15"), FileSyntax::Json).unwrap_err().to_string();
        assert!(err.contains("invalid type: floating point `1000000000000000.0`, expected usize"), "{err}");
        let finite = r#"{"format_version": 1, "kind": "finite_horizon_mdp", "n_states": 1000, "n_actions": 1, "horizon": 1000000,
            "transitions": [[[1.0]]]}"#;
        assert_eq!(
            findings(finite),
            [format!("(horizon + 1) x n_states: 1000001 x 1000 = 1000001000, expected at most {} entries (the reader's limit)", crate::MAX_TABLE_ENTRIES)]
        );
    }

    #[test]
    fn header_dispatch_reads_the_kind() {
        let h = read_header(r#"{"format_version": 1, "kind": "discounted_pomdp", "other": 3}"#, FileSyntax::Json).unwrap();
        assert_eq!(h.kind.as_deref(), Some("discounted_pomdp"));
        assert_eq!(h.format_version, Some(1));
    }
}
