//! POMDP models: finite-horizon (thesis eq. (2.37)) and discounted (thesis eq. (2.38)).
//!
//! One decision epoch's data, `P(a, t)`, `B(a, t)` and `r(·, a, t)`, is a [`PomdpStage`]; a
//! [`FiniteHorizonPomdp`] holds one stage per epoch (or a single stationary one) plus the terminal
//! reward `r_T`, a [`DiscountedPomdp`] holds one stage and the discount γ. Every constructor
//! validates its input and reports every finding, each naming the offending action and row.

use crate::error::{Error, Result};
use crate::model::{DiscountedMdp, FiniteHorizonMdp, RewardModel, layer_at};
use crate::sparse::SparseMatrix;

/// Rows of a probability matrix must sum to 1 within this tolerance (the MDP models' tolerance).
pub const ROW_SUM_TOLERANCE: f64 = crate::validate::ROW_SUM_TOLERANCE;

/// Names of the states, actions and observations, used in messages and output files.
#[derive(Debug, Clone, PartialEq)]
pub struct Labels {
    /// One name per state.
    pub states: Vec<String>,
    /// One name per action.
    pub actions: Vec<String>,
    /// One name per observation.
    pub observations: Vec<String>,
}

impl Labels {
    /// Labels `"0"`, `"1"`, ... for a model of the given sizes.
    #[must_use]
    pub fn numbered(n_states: usize, n_actions: usize, n_observations: usize) -> Self {
        let numbers = |n: usize| (0..n).map(|i| i.to_string()).collect();
        Labels { states: numbers(n_states), actions: numbers(n_actions), observations: numbers(n_observations) }
    }

    /// State `s` in messages: `2`, or ``2 `tiger-right` `` when it has a name other than its index.
    fn state(&self, s: usize) -> String {
        name_of(&self.states, s)
    }

    /// Action `a` in messages, named like [`Labels::state`].
    pub(crate) fn action(&self, a: usize) -> String {
        name_of(&self.actions, a)
    }
}

fn name_of(names: &[String], i: usize) -> String {
    match names.get(i) {
        Some(n) if *n != i.to_string() => format!("{i} `{n}`"),
        _ => i.to_string(),
    }
}

/// The model of one decision epoch `t`: transition matrices `P(a, t)` (thesis eq. (2.35)),
/// observation matrices `B(a, t)` (thesis eq. (2.36)) and expected rewards `r(s, a, t)`.
///
/// `transitions[a]` is `S x S` with rows `s`, columns `s'`; `observations[a]` is `S x O` with rows
/// the *next* state `s'` and columns the observation `o`, so `B_{s'o}(a) = p(o_{t+1} = o | s_{t+1} =
/// s', a_t = a)`; `rewards` holds `r(s, a)` action-major (`rewards[a * S + s]`).
#[derive(Debug, Clone, PartialEq)]
pub struct PomdpStage {
    n_states: usize,
    n_observations: usize,
    transitions: Vec<SparseMatrix>,
    observations: Vec<SparseMatrix>,
    rewards: Vec<f64>,
}

impl PomdpStage {
    /// Builds and validates a stage; `rewards[a][s]` is `r(s, a)`.
    ///
    /// Every problem is reported: matrix shapes, probabilities outside `[0, 1]`, rows not summing to
    /// 1 within [`ROW_SUM_TOLERANCE`], non-finite rewards.
    pub fn new(
        transitions: Vec<SparseMatrix>,
        observations: Vec<SparseMatrix>,
        rewards: Vec<Vec<f64>>,
        labels: &Labels,
    ) -> Result<Self> {
        let mut findings = Vec::new();
        let stage = PomdpStage::collect(transitions, observations, rewards, labels, "", &mut findings);
        match stage {
            Some(stage) if findings.is_empty() => Ok(stage),
            _ => Err(Error::InvalidPomdp(findings)),
        }
    }

    /// Validation that appends findings (prefixed by `context`, e.g. `stage 2: `) instead of failing.
    pub(crate) fn collect(
        transitions: Vec<SparseMatrix>,
        observations: Vec<SparseMatrix>,
        rewards: Vec<Vec<f64>>,
        labels: &Labels,
        context: &str,
        findings: &mut Vec<String>,
    ) -> Option<Self> {
        let n_states = labels.states.len();
        let n_actions = labels.actions.len();
        let n_observations = labels.observations.len();
        let before = findings.len();
        if n_states == 0 {
            findings.push(format!("{context}the model has no states"));
        }
        if n_actions == 0 {
            findings.push(format!("{context}the model has no actions"));
        }
        if n_observations == 0 {
            findings.push(format!("{context}the model has no observations"));
        }
        for (what, count) in
            [("transitions", transitions.len()), ("observation_model", observations.len()), ("rewards", rewards.len())]
        {
            if count != n_actions {
                findings.push(format!("{context}{what} has {count} entries, expected one per action ({n_actions})"));
            }
        }
        for (a, m) in transitions.iter().enumerate() {
            let name = format!("{context}transitions[action {}]", labels.action(a));
            check_stochastic(m, n_states, n_states, &name, labels, findings);
        }
        for (a, m) in observations.iter().enumerate() {
            let name = format!("{context}observation_model[action {}]", labels.action(a));
            check_stochastic(m, n_states, n_observations, &name, labels, findings);
        }
        for (a, r) in rewards.iter().enumerate() {
            if r.len() != n_states {
                findings.push(format!(
                    "{context}rewards[action {}] has {} entries, expected one per state ({n_states})",
                    labels.action(a),
                    r.len()
                ));
            }
            for (s, v) in r.iter().enumerate() {
                if !v.is_finite() {
                    findings.push(format!(
                        "{context}rewards[action {}] state {}: reward {v} is not finite",
                        labels.action(a),
                        labels.state(s)
                    ));
                }
            }
        }
        if findings.len() > before {
            return None;
        }
        Some(PomdpStage { n_states, n_observations, transitions, observations, rewards: rewards.concat() })
    }

    /// Number of states `S`.
    #[must_use]
    pub fn n_states(&self) -> usize {
        self.n_states
    }

    /// Number of actions `A`.
    #[must_use]
    pub fn n_actions(&self) -> usize {
        self.transitions.len()
    }

    /// Number of observations `O`.
    #[must_use]
    pub fn n_observations(&self) -> usize {
        self.n_observations
    }

    /// `P(a)`: rows `s`, columns `s'`.
    #[must_use]
    pub fn transition(&self, action: usize) -> &SparseMatrix {
        &self.transitions[action]
    }

    /// `B(a)`: rows `s'`, columns `o`.
    #[must_use]
    pub fn observation(&self, action: usize) -> &SparseMatrix {
        &self.observations[action]
    }

    /// `r(·, a)` over states (thesis eq. (2.48)).
    #[must_use]
    pub fn reward(&self, action: usize) -> &[f64] {
        &self.rewards[action * self.n_states..(action + 1) * self.n_states]
    }

    fn mdp_parts(&self) -> (Vec<SparseMatrix>, RewardModel) {
        let rewards = (0..self.n_actions()).map(|a| self.reward(a).to_vec()).collect();
        (self.transitions.clone(), RewardModel::StateAction(rewards))
    }

    /// Smallest and largest one-step reward.
    #[must_use]
    pub fn reward_range(&self) -> (f64, f64) {
        self.rewards.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), r| (lo.min(*r), hi.max(*r)))
    }

    /// `g(s) = Σ_s' P(s, s' | a) B(s', o | a) x(s')`: the back-projection of `x` through action `a`
    /// and observation `o`, the building block of the alpha-vector backup of thesis eq. (2.47).
    pub(crate) fn back_project(&self, action: usize, observation: usize, x: &[f64], out: &mut [f64]) {
        let obs = &self.observations[action];
        let tr = &self.transitions[action];
        for (s, slot) in out.iter_mut().enumerate() {
            let (cols, vals) = tr.row(s);
            let mut acc = 0.0;
            for (c, p) in cols.iter().zip(vals) {
                let sp = *c as usize;
                let b = obs.get(sp, observation);
                if b != 0.0 {
                    acc += p * b * x[sp];
                }
            }
            *slot = acc;
        }
    }
}

// Not `validate::check_stochastic_rows`: POMDP findings are plain strings that name labelled
// states and the matrix's columns (observations or next states), not MDP `Finding`s.
fn check_stochastic(
    m: &SparseMatrix,
    n_rows: usize,
    n_cols: usize,
    name: &str,
    labels: &Labels,
    findings: &mut Vec<String>,
) {
    if m.n_rows() != n_rows || m.n_cols() != n_cols {
        findings.push(format!("{name} is {} x {}, expected {n_rows} x {n_cols}", m.n_rows(), m.n_cols()));
        return;
    }
    for row in 0..n_rows {
        let (cols, vals) = m.row(row);
        let mut sum = 0.0;
        for (c, v) in cols.iter().zip(vals) {
            if !(0.0..=1.0).contains(v) {
                findings.push(format!(
                    "{name} row {} column {c}: probability {v} outside [0, 1]",
                    labels.state(row)
                ));
            }
            sum += v;
        }
        if sum.is_nan() || (sum - 1.0).abs() > ROW_SUM_TOLERANCE {
            findings.push(format!(
                "{name} row {} sums to {sum}, expected 1 within {ROW_SUM_TOLERANCE:e}",
                labels.state(row)
            ));
        }
    }
}

/// Checks a belief vector of length `n_states`: entries in `[0, 1]` summing to 1 (thesis eq. (2.42)).
pub(crate) fn check_distribution(b: &[f64], n_states: usize, name: &str, findings: &mut Vec<String>) {
    if b.len() != n_states {
        findings.push(format!("{name} has {} entries, expected one per state ({n_states})", b.len()));
        return;
    }
    for (s, v) in b.iter().enumerate() {
        if !(0.0..=1.0).contains(v) {
            findings.push(format!("{name} state {s}: probability {v} outside [0, 1]"));
        }
    }
    let sum: f64 = b.iter().sum();
    if sum.is_nan() || (sum - 1.0).abs() > ROW_SUM_TOLERANCE {
        findings.push(format!("{name} sums to {sum}, expected 1 within {ROW_SUM_TOLERANCE:e}"));
    }
}

/// A finite-horizon POMDP `(S, A, O, P(a, t), B(a, t), r(s, a, t), r_T)`, thesis eq. (2.37).
///
/// Either one [`PomdpStage`] per epoch `t = 0..T-1` or a single stage used at every epoch.
#[derive(Debug, Clone, PartialEq)]
pub struct FiniteHorizonPomdp {
    horizon: usize,
    stages: Vec<PomdpStage>,
    terminal_reward: Vec<f64>,
    initial_belief: Vec<f64>,
    labels: Labels,
}

impl FiniteHorizonPomdp {
    /// Builds and validates a model; `stages` has length 1 (stationary) or `horizon`.
    pub fn new(
        horizon: usize,
        stages: Vec<PomdpStage>,
        terminal_reward: Vec<f64>,
        initial_belief: Vec<f64>,
        labels: Labels,
    ) -> Result<Self> {
        let mut findings = Vec::new();
        if horizon == 0 {
            findings.push("horizon must be at least 1".to_string());
        }
        if stages.len() != 1 && stages.len() != horizon {
            findings.push(format!("{} stages given, expected 1 (stationary) or the horizon {horizon}", stages.len()));
        }
        check_shapes(&stages, &labels, &mut findings);
        let n_states = labels.states.len();
        if terminal_reward.len() != n_states {
            findings.push(format!(
                "terminal_reward has {} entries, expected one per state ({n_states})",
                terminal_reward.len()
            ));
        }
        for (s, v) in terminal_reward.iter().enumerate() {
            if !v.is_finite() {
                findings.push(format!("terminal_reward state {}: reward {v} is not finite", labels.state(s)));
            }
        }
        check_distribution(&initial_belief, n_states, "initial_belief", &mut findings);
        if !findings.is_empty() {
            return Err(Error::InvalidPomdp(findings));
        }
        Ok(FiniteHorizonPomdp { horizon, stages, terminal_reward, initial_belief, labels })
    }

    /// The horizon `T`.
    #[must_use]
    pub fn horizon(&self) -> usize {
        self.horizon
    }

    /// The underlying fully observed MDP (thesis eq. (2.5)): the same `P(a, t)`, `r(s, a, t)` and
    /// `r_T` without the observation model (a POMDP is a controlled HMM over this chain, §2.4).
    pub fn underlying_mdp(&self) -> Result<FiniteHorizonMdp> {
        let (transitions, rewards): (Vec<_>, Vec<_>) = self.stages.iter().map(PomdpStage::mdp_parts).unzip();
        FiniteHorizonMdp::new(self.horizon, transitions, rewards, self.terminal_reward.clone())
    }

    /// The model of epoch `t < T`.
    #[must_use]
    pub fn stage(&self, t: usize) -> &PomdpStage {
        layer_at(&self.stages, t)
    }

    /// Whether one stage serves every epoch.
    #[must_use]
    pub fn is_stationary(&self) -> bool {
        self.stages.len() == 1
    }

    /// `r_T` over states.
    #[must_use]
    pub fn terminal_reward(&self) -> &[f64] {
        &self.terminal_reward
    }

    // `initial_belief`, `labels` and the three sizes repeat on `DiscountedPomdp` on purpose: both
    // are public types with their own inherent API, and one-line accessors read better than a
    // macro, or a trait that every caller would have to import.

    /// The initial belief `ρ_0`.
    #[must_use]
    pub fn initial_belief(&self) -> &[f64] {
        &self.initial_belief
    }

    /// State, action and observation names.
    #[must_use]
    pub fn labels(&self) -> &Labels {
        &self.labels
    }

    /// Number of states.
    #[must_use]
    pub fn n_states(&self) -> usize {
        self.labels.states.len()
    }

    /// Number of actions.
    #[must_use]
    pub fn n_actions(&self) -> usize {
        self.labels.actions.len()
    }

    /// Number of observations.
    #[must_use]
    pub fn n_observations(&self) -> usize {
        self.labels.observations.len()
    }
}

/// A discounted infinite-horizon POMDP `(S, A, O, P(a), B(a), r, γ)`, thesis eq. (2.38).
///
/// Deviation: rewards are stored as expectations `r(s, a) = Σ_s' P(s, s' | a) r(s, a, s')`; the file
/// format accepts `r(s, a, s')` and takes this expectation, which leaves every value unchanged.
#[derive(Debug, Clone, PartialEq)]
pub struct DiscountedPomdp {
    stage: PomdpStage,
    discount: f64,
    initial_belief: Vec<f64>,
    labels: Labels,
}

impl DiscountedPomdp {
    /// Builds and validates a model; γ = `discount` must lie in `[0, 1)`.
    pub fn new(stage: PomdpStage, discount: f64, initial_belief: Vec<f64>, labels: Labels) -> Result<Self> {
        let mut findings = Vec::new();
        if !(0.0..1.0).contains(&discount) {
            findings.push(format!("discount {discount} outside [0, 1)"));
        }
        check_shapes(std::slice::from_ref(&stage), &labels, &mut findings);
        check_distribution(&initial_belief, labels.states.len(), "initial_belief", &mut findings);
        if !findings.is_empty() {
            return Err(Error::InvalidPomdp(findings));
        }
        Ok(DiscountedPomdp { stage, discount, initial_belief, labels })
    }

    /// The model of every epoch.
    #[must_use]
    pub fn stage(&self) -> &PomdpStage {
        &self.stage
    }

    /// The discount γ.
    #[must_use]
    pub fn discount(&self) -> f64 {
        self.discount
    }

    /// The underlying fully observed MDP (thesis eq. (2.6)): the same `P(a)`, `r(s, a)` and γ
    /// without the observation model.
    pub fn underlying_mdp(&self) -> Result<DiscountedMdp> {
        let (transitions, rewards) = self.stage.mdp_parts();
        DiscountedMdp::new(transitions, rewards, self.discount)
    }

    /// The initial belief `ρ_0`.
    #[must_use]
    pub fn initial_belief(&self) -> &[f64] {
        &self.initial_belief
    }

    /// State, action and observation names.
    #[must_use]
    pub fn labels(&self) -> &Labels {
        &self.labels
    }

    /// Number of states.
    #[must_use]
    pub fn n_states(&self) -> usize {
        self.labels.states.len()
    }

    /// Number of actions.
    #[must_use]
    pub fn n_actions(&self) -> usize {
        self.labels.actions.len()
    }

    /// Number of observations.
    #[must_use]
    pub fn n_observations(&self) -> usize {
        self.labels.observations.len()
    }

    /// The same dynamics cut off after `horizon` epochs, with zero terminal reward.
    ///
    /// Deviation: discounting is folded into the rewards, `r_t(s, a) = γ^t r(s, a)`, so the
    /// finite-horizon solvers (which do not discount) return the `horizon`-step discounted value.
    ///
    /// Each epoch gets its own copy of the stage, so `horizon` is at most
    /// [`crate::MAX_HORIZON`] and `horizon` copies at most [`crate::MAX_TABLE_ENTRIES`] numbers;
    /// a longer horizon is [`Error::InvalidConfig`] naming the value and the limit.
    pub fn truncated(&self, horizon: usize) -> Result<FiniteHorizonPomdp> {
        if horizon > crate::MAX_HORIZON {
            return Err(Error::InvalidConfig(format!("horizon {horizon} is above the limit {}", crate::MAX_HORIZON)));
        }
        let per_stage = self.stage.rewards.len()
            + (0..self.n_actions()).map(|a| self.stage.transition(a).nnz() + self.stage.observation(a).nnz()).sum::<usize>();
        if horizon.checked_mul(per_stage).is_none_or(|n| n > crate::MAX_TABLE_ENTRIES) {
            return Err(Error::InvalidConfig(format!(
                "horizon {horizon} would store {horizon} copies of a stage of {per_stage} numbers, above the limit {} in all",
                crate::MAX_TABLE_ENTRIES
            )));
        }
        let stages = (0..horizon.max(1))
            .map(|t| {
                let mut stage = self.stage.clone();
                // `t <= MAX_HORIZON < i32::MAX`, checked above.
                let scale = self.discount.powi(i32::try_from(t).unwrap_or(i32::MAX));
                stage.rewards.iter_mut().for_each(|r| *r *= scale);
                stage
            })
            .collect();
        FiniteHorizonPomdp::new(
            horizon,
            stages,
            vec![0.0; self.n_states()],
            self.initial_belief.clone(),
            self.labels.clone(),
        )
    }
}

fn check_shapes(stages: &[PomdpStage], labels: &Labels, findings: &mut Vec<String>) {
    for (t, stage) in stages.iter().enumerate() {
        if stage.n_states != labels.states.len()
            || stage.n_actions() != labels.actions.len()
            || stage.n_observations != labels.observations.len()
        {
            findings.push(format!(
                "stage {t} has {} states, {} actions, {} observations; the labels name {}, {}, {}",
                stage.n_states,
                stage.n_actions(),
                stage.n_observations,
                labels.states.len(),
                labels.actions.len(),
                labels.observations.len()
            ));
        }
    }
}
