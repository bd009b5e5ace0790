//! Tabular MDP models: finite-horizon (thesis eq. (2.5)) and discounted (thesis eq. (2.6)).
//!
//! Transitions are stored sparsely, one `S x S` CSR matrix per action (and per time step for
//! time-varying finite-horizon models). Constructors validate everything and return every
//! finding at once ([`Error::InvalidModel`]). The expected one-step reward
//! R(s, a) = sum_s' P_ss'(a) r(s, a, s') is precomputed, state-major (`s * n_actions + a`), since
//! every dynamic-programming backup uses it.

use rand::{Rng, RngExt};

use crate::error::{Error, Result};
use crate::sparse::SparseMatrix;
use crate::validate::{Finding, check_discount, check_finite, check_stochastic_rows};

/// The reward of a transition: r(s, a) or r(s, a, s') (thesis §2.1, item 4).
#[derive(Debug, Clone, PartialEq)]
pub enum RewardModel {
    /// r(s, a), independent of the successor: `rewards[a][s]`.
    StateAction(Vec<Vec<f64>>),
    /// r(s, a, s'): one `S x S` matrix per action, entry `(s, s')` of matrix `a`.
    /// Entries not stored are 0; only entries on the support of P(a) affect any return.
    Transition(Vec<SparseMatrix>),
}

/// Where a model came from when it discretises a continuous-state model (thesis §2.1.2).
///
/// Kept so the generalized-GOMDP report can judge the continuity conditions 5-6 of thesis §3.2.
#[derive(Debug, Clone, PartialEq)]
pub struct ContinuousOrigin {
    /// Lower corner of the state box, one entry per dimension.
    pub lower: Vec<f64>,
    /// Upper corner of the state box, one entry per dimension.
    pub upper: Vec<f64>,
    /// Grid points per dimension.
    pub points_per_dim: Vec<usize>,
}

/// A discounted infinite-horizon MDP (S, A, P(a), r(s, a, s'), gamma), thesis eq. (2.6).
///
/// States are `0..n_states`, actions `0..n_actions`; gamma = `discount` in [0, 1).
#[derive(Debug, Clone, PartialEq)]
pub struct DiscountedMdp {
    transitions: Vec<SparseMatrix>,
    rewards: RewardModel,
    discount: f64,
    expected_reward: Vec<f64>,
    goal_states: Vec<usize>,
    continuous_origin: Option<ContinuousOrigin>,
}

/// A finite-horizon MDP (S, A, P(a, t), r(s, a, s', t), r_T), thesis eq. (2.5).
///
/// Decisions are taken at t = 0, ..., T - 1 (T = `horizon`); r_T is collected at t = T.
/// Transitions and rewards are either time-homogeneous (one entry, used at every t) or
/// time-indexed (T entries).
#[derive(Debug, Clone, PartialEq)]
pub struct FiniteHorizonMdp {
    horizon: usize,
    transitions: Vec<Vec<SparseMatrix>>,
    rewards: Vec<RewardModel>,
    terminal_reward: Vec<f64>,
    expected_reward: Vec<Vec<f64>>,
    goal_states: Vec<usize>,
    continuous_origin: Option<ContinuousOrigin>,
}

impl RewardModel {
    /// r(s, a, s').
    #[must_use]
    pub fn reward(&self, state: usize, action: usize, next_state: usize) -> f64 {
        match self {
            RewardModel::StateAction(r) => r[action][state],
            RewardModel::Transition(r) => r[action].get(state, next_state),
        }
    }

    /// The smallest and largest reward on the support of `transitions` (`(inf, -inf)` if empty).
    #[must_use]
    pub fn range_on_support(&self, transitions: &[SparseMatrix]) -> (f64, f64) {
        let mut lo = f64::INFINITY;
        let mut hi = f64::NEG_INFINITY;
        for (action, p) in transitions.iter().enumerate() {
            for state in 0..p.n_rows() {
                let (cols, vals) = p.row(state);
                for (next, prob) in cols.iter().zip(vals) {
                    if *prob > 0.0 {
                        let r = self.reward(state, action, *next as usize);
                        lo = lo.min(r);
                        hi = hi.max(r);
                    }
                }
            }
        }
        (lo, hi)
    }

    fn check(&self, n_states: usize, n_actions: usize, name: &str, findings: &mut Vec<Finding>) {
        match self {
            RewardModel::StateAction(r) => {
                if r.len() != n_actions {
                    findings.push(Finding::new(name.to_string(), format!("{} action rows, expected {n_actions}", r.len())));
                }
                for (action, row) in r.iter().enumerate() {
                    if row.len() != n_states {
                        findings.push(Finding::new(format!("{name}[action {action}]"), format!("{} entries, expected {n_states}", row.len())));
                    }
                    check_finite(row, "reward", &|s| format!("{name}[action {action}][state {s}]"), findings);
                }
            }
            RewardModel::Transition(r) => {
                if r.len() != n_actions {
                    findings.push(Finding::new(name.to_string(), format!("{} action matrices, expected {n_actions}", r.len())));
                }
                for (action, m) in r.iter().enumerate() {
                    if m.n_rows() != n_states || m.n_cols() != n_states {
                        findings.push(Finding::new(
                            format!("{name}[action {action}]"),
                            format!("matrix is {} x {}, expected {n_states} x {n_states}", m.n_rows(), m.n_cols()),
                        ));
                        continue;
                    }
                    for state in 0..n_states {
                        let (cols, vals) = m.row(state);
                        for (next, v) in cols.iter().zip(vals) {
                            if !v.is_finite() {
                                findings.push(Finding::new(
                                    format!("{name}[action {action}][state {state}]"),
                                    format!("reward {v} for successor {next} is not finite"),
                                ));
                            }
                        }
                    }
                }
            }
        }
    }

    /// Expected reward R(s, a) = sum_s' P_ss'(a) r(s, a, s'), state-major.
    fn expected(&self, transitions: &[SparseMatrix]) -> Vec<f64> {
        let n_actions = transitions.len();
        let n_states = transitions.first().map_or(0, SparseMatrix::n_rows);
        let mut out = vec![0.0; n_states * n_actions];
        for (action, p) in transitions.iter().enumerate() {
            for state in 0..n_states {
                out[state * n_actions + action] = match self {
                    RewardModel::StateAction(r) => r[action][state],
                    RewardModel::Transition(r) => {
                        let (cols, vals) = p.row(state);
                        cols.iter().zip(vals).map(|(c, v)| v * r[action].get(state, *c as usize)).sum()
                    }
                };
            }
        }
        out
    }
}

/// Checks shapes and stochasticity of one set of per-action matrices.
fn check_transitions(transitions: &[SparseMatrix], n_states: usize, name: &str, findings: &mut Vec<Finding>) {
    for (action, p) in transitions.iter().enumerate() {
        if p.n_rows() != n_states || p.n_cols() != n_states {
            findings.push(Finding::new(
                format!("{name}[action {action}]"),
                format!("matrix is {} x {}, expected {n_states} x {n_states}", p.n_rows(), p.n_cols()),
            ));
            continue;
        }
        check_stochastic_rows(p, &|s| format!("{name}[action {action}][state {s}]"), findings);
    }
}

fn check_goal_states(goal_states: &[usize], n_states: usize) -> Result<()> {
    let mut findings = Vec::new();
    let mut seen = vec![false; n_states];
    for (i, g) in goal_states.iter().enumerate() {
        if *g >= n_states {
            findings.push(Finding::new(format!("goal_states[{i}]"), format!("state {g} out of range 0..{n_states}")));
        } else if seen[*g] {
            findings.push(Finding::new(format!("goal_states[{i}]"), format!("state {g} listed twice")));
        } else {
            seen[*g] = true;
        }
    }
    if findings.is_empty() { Ok(()) } else { Err(Error::InvalidModel(findings)) }
}

/// Layer `t` of a finite-horizon field that is either time-homogeneous (one layer, used at every
/// t) or time-indexed (one layer per t), thesis eq. (2.5).
pub(crate) fn layer_at<T>(layers: &[T], t: usize) -> &T {
    &layers[if layers.len() == 1 { 0 } else { t }]
}

/// Draws a successor from row `state` of `p` with one uniform number.
fn sample_row(p: &SparseMatrix, state: usize, rng: &mut (impl Rng + ?Sized)) -> usize {
    let (cols, vals) = p.row(state);
    let u: f64 = rng.random();
    let mut acc = 0.0;
    for (c, v) in cols.iter().zip(vals) {
        acc += v;
        if u < acc {
            return *c as usize;
        }
    }
    // Rounding (row sums within 1e-9 of 1): fall back to the last successor with mass.
    cols.iter().zip(vals).rev().find(|(_, v)| **v > 0.0).map_or(state, |(c, _)| *c as usize)
}

impl DiscountedMdp {
    /// Builds and validates a discounted MDP, thesis eq. (2.6): one `S x S` matrix per action,
    /// rewards, gamma = `discount` in [0, 1). Returns every finding on failure.
    pub fn new(transitions: Vec<SparseMatrix>, rewards: RewardModel, discount: f64) -> Result<Self> {
        let mut findings = Vec::new();
        let n_states = transitions.first().map_or(0, SparseMatrix::n_rows);
        if transitions.is_empty() {
            findings.push(Finding::new("transitions", "no actions"));
        } else if n_states == 0 {
            findings.push(Finding::new("transitions", "no states"));
        }
        check_transitions(&transitions, n_states, "transitions", &mut findings);
        rewards.check(n_states, transitions.len(), "rewards", &mut findings);
        check_discount(discount, &mut findings);
        if !findings.is_empty() {
            return Err(Error::InvalidModel(findings));
        }
        let expected_reward = rewards.expected(&transitions);
        Ok(DiscountedMdp { transitions, rewards, discount, expected_reward, goal_states: Vec::new(), continuous_origin: None })
    }

    // The goal-state and continuous-origin builders and accessors repeat on `FiniteHorizonMdp` on
    // purpose: both are public types with their own inherent API, and the rule itself lives once
    // in `check_goal_states`.

    /// Declares the goal states G of thesis §3.2 (used by the generalized-GOMDP report only).
    pub fn with_goal_states(mut self, goal_states: Vec<usize>) -> Result<Self> {
        check_goal_states(&goal_states, self.n_states())?;
        self.goal_states = goal_states;
        Ok(self)
    }

    /// Records that this model discretises a continuous-state model (thesis §2.1.2).
    #[must_use]
    pub fn with_continuous_origin(mut self, origin: ContinuousOrigin) -> Self {
        self.continuous_origin = Some(origin);
        self
    }

    /// Number of states S.
    #[must_use]
    pub fn n_states(&self) -> usize {
        self.transitions[0].n_rows()
    }

    /// Number of actions A.
    #[must_use]
    pub fn n_actions(&self) -> usize {
        self.transitions.len()
    }

    /// The discount gamma.
    #[must_use]
    pub fn discount(&self) -> f64 {
        self.discount
    }

    /// The transition matrix P(a), thesis eq. (2.4) without t.
    #[must_use]
    pub fn transition(&self, action: usize) -> &SparseMatrix {
        &self.transitions[action]
    }

    /// All transition matrices, indexed by action.
    #[must_use]
    pub fn transitions(&self) -> &[SparseMatrix] {
        &self.transitions
    }

    /// The reward model.
    #[must_use]
    pub fn rewards(&self) -> &RewardModel {
        &self.rewards
    }

    /// Expected one-step reward R(s, a) = sum_s' P_ss'(a) r(s, a, s').
    #[must_use]
    pub fn expected_reward(&self, state: usize, action: usize) -> f64 {
        self.expected_reward[state * self.n_actions() + action]
    }

    /// All expected rewards, state-major: entry `s * n_actions + a` is R(s, a).
    #[must_use]
    pub fn expected_rewards(&self) -> &[f64] {
        &self.expected_reward
    }

    /// The declared goal states (empty when none were declared).
    #[must_use]
    pub fn goal_states(&self) -> &[usize] {
        &self.goal_states
    }

    /// The continuous model this one discretises, if any.
    #[must_use]
    pub fn continuous_origin(&self) -> Option<&ContinuousOrigin> {
        self.continuous_origin.as_ref()
    }

    /// Samples s' ~ P(. | s, a) and returns `(s', r(s, a, s'))`.
    ///
    /// # Panics
    /// If `state` or `action` is out of range.
    pub fn sample_step(&self, state: usize, action: usize, rng: &mut (impl Rng + ?Sized)) -> (usize, f64) {
        let next = sample_row(&self.transitions[action], state, rng);
        (next, self.rewards.reward(state, action, next))
    }

    /// The smallest and largest reward over transitions of positive probability.
    #[must_use]
    pub fn reward_range(&self) -> (f64, f64) {
        self.rewards.range_on_support(&self.transitions)
    }
}

impl FiniteHorizonMdp {
    /// Builds and validates a finite-horizon MDP, thesis eq. (2.5).
    ///
    /// `transitions[t][a]` and `rewards[t]` hold either one entry (time-homogeneous, used at every
    /// t) or `horizon` entries; `terminal_reward[s]` is r_T(s). Returns every finding on failure.
    pub fn new(horizon: usize, transitions: Vec<Vec<SparseMatrix>>, rewards: Vec<RewardModel>, terminal_reward: Vec<f64>) -> Result<Self> {
        let mut findings = Vec::new();
        let first = transitions.first().and_then(|layer| layer.first());
        let n_states = first.map_or(0, SparseMatrix::n_rows);
        let n_actions = transitions.first().map_or(0, Vec::len);
        if n_actions == 0 {
            findings.push(Finding::new("transitions", "no actions"));
        } else if n_states == 0 {
            findings.push(Finding::new("transitions", "no states"));
        }
        if transitions.len() != 1 && transitions.len() != horizon {
            findings.push(Finding::new("transitions", format!("{} time steps, expected 1 (time-homogeneous) or the horizon {horizon}", transitions.len())));
        }
        if rewards.len() != 1 && rewards.len() != horizon {
            findings.push(Finding::new("rewards", format!("{} time steps, expected 1 (time-homogeneous) or the horizon {horizon}", rewards.len())));
        }
        let time_indexed = |base: &str, len: usize, t: usize| if len == 1 { base.to_string() } else { format!("{base}[t {t}]") };
        for (t, layer) in transitions.iter().enumerate() {
            let name = time_indexed("transitions", transitions.len(), t);
            if layer.len() != n_actions {
                findings.push(Finding::new(name.clone(), format!("{} actions, expected {n_actions}", layer.len())));
            }
            check_transitions(layer, n_states, &name, &mut findings);
        }
        for (t, r) in rewards.iter().enumerate() {
            r.check(n_states, n_actions, &time_indexed("rewards", rewards.len(), t), &mut findings);
        }
        if terminal_reward.len() != n_states {
            findings.push(Finding::new("terminal_reward", format!("{} entries, expected {n_states}", terminal_reward.len())));
        }
        check_finite(&terminal_reward, "reward", &|s| format!("terminal_reward[state {s}]"), &mut findings);
        if !findings.is_empty() {
            return Err(Error::InvalidModel(findings));
        }
        let n_layers = transitions.len().max(rewards.len());
        let expected_reward = (0..n_layers)
            .map(|t| layer_at(&rewards, t).expected(&layer_at(&transitions, t)[..]))
            .collect();
        Ok(FiniteHorizonMdp { horizon, transitions, rewards, terminal_reward, expected_reward, goal_states: Vec::new(), continuous_origin: None })
    }

    /// A time-homogeneous finite-horizon MDP: P(a, t) = P(a), r(., t) = r(.).
    pub fn time_homogeneous(horizon: usize, transitions: Vec<SparseMatrix>, rewards: RewardModel, terminal_reward: Vec<f64>) -> Result<Self> {
        FiniteHorizonMdp::new(horizon, vec![transitions], vec![rewards], terminal_reward)
    }

    /// Declares the goal states G of thesis §3.2 (used by the generalized-GOMDP report only).
    pub fn with_goal_states(mut self, goal_states: Vec<usize>) -> Result<Self> {
        check_goal_states(&goal_states, self.n_states())?;
        self.goal_states = goal_states;
        Ok(self)
    }

    /// Records that this model discretises a continuous-state model (thesis §2.1.2).
    #[must_use]
    pub fn with_continuous_origin(mut self, origin: ContinuousOrigin) -> Self {
        self.continuous_origin = Some(origin);
        self
    }

    /// The horizon T.
    #[must_use]
    pub fn horizon(&self) -> usize {
        self.horizon
    }

    /// Number of states S.
    #[must_use]
    pub fn n_states(&self) -> usize {
        self.transitions[0][0].n_rows()
    }

    /// Number of actions A.
    #[must_use]
    pub fn n_actions(&self) -> usize {
        self.transitions[0].len()
    }

    /// Whether P and r are the same at every t.
    #[must_use]
    pub fn is_time_homogeneous(&self) -> bool {
        self.transitions.len() == 1 && self.rewards.len() == 1
    }

    /// The transition matrix P(a, t), thesis eq. (2.4).
    ///
    /// # Panics
    /// If `action` is out of range, or `t >= horizon` for a time-indexed model.
    #[must_use]
    pub fn transition(&self, action: usize, t: usize) -> &SparseMatrix {
        &self.transitions_at(t)[action]
    }

    /// All transition matrices at time t, indexed by action.
    #[must_use]
    pub fn transitions_at(&self, t: usize) -> &[SparseMatrix] {
        &layer_at(&self.transitions, t)[..]
    }

    /// The reward model at time t.
    #[must_use]
    pub fn rewards_at(&self, t: usize) -> &RewardModel {
        layer_at(&self.rewards, t)
    }

    /// Expected reward R_t(s, a) = sum_s' P_ss'(a, t) r(s, a, s', t).
    #[must_use]
    pub fn expected_reward(&self, state: usize, action: usize, t: usize) -> f64 {
        self.expected_rewards_at(t)[state * self.n_actions() + action]
    }

    /// All expected rewards at time t, state-major: entry `s * n_actions + a`.
    #[must_use]
    pub fn expected_rewards_at(&self, t: usize) -> &[f64] {
        &layer_at(&self.expected_reward, t)[..]
    }

    /// The terminal reward r_T(s).
    #[must_use]
    pub fn terminal_reward(&self, state: usize) -> f64 {
        self.terminal_reward[state]
    }

    /// All terminal rewards r_T.
    #[must_use]
    pub fn terminal_rewards(&self) -> &[f64] {
        &self.terminal_reward
    }

    /// The declared goal states (empty when none were declared).
    #[must_use]
    pub fn goal_states(&self) -> &[usize] {
        &self.goal_states
    }

    /// The continuous model this one discretises, if any.
    #[must_use]
    pub fn continuous_origin(&self) -> Option<&ContinuousOrigin> {
        self.continuous_origin.as_ref()
    }

    /// Samples s' ~ P(. | s, a, t) and returns `(s', r(s, a, s', t))`.
    ///
    /// # Panics
    /// If `state`, `action` or `t` is out of range.
    pub fn sample_step(&self, state: usize, action: usize, t: usize, rng: &mut (impl Rng + ?Sized)) -> (usize, f64) {
        let next = sample_row(self.transition(action, t), state, rng);
        (next, self.rewards_at(t).reward(state, action, next))
    }
}

#[cfg(test)]
mod tests {
    use rand::SeedableRng;

    use super::*;

    fn two_state() -> (Vec<SparseMatrix>, RewardModel) {
        let p0 = SparseMatrix::from_dense(&[vec![0.25, 0.75], vec![0.0, 1.0]]).unwrap();
        let p1 = SparseMatrix::from_dense(&[vec![1.0, 0.0], vec![0.5, 0.5]]).unwrap();
        let r = RewardModel::Transition(vec![
            SparseMatrix::from_dense(&[vec![4.0, 8.0], vec![0.0, 2.0]]).unwrap(),
            SparseMatrix::from_dense(&[vec![-1.0, 0.0], vec![3.0, 5.0]]).unwrap(),
        ]);
        (vec![p0, p1], r)
    }

    #[test]
    fn expected_reward_averages_over_successors() {
        let (p, r) = two_state();
        let mdp = DiscountedMdp::new(p, r, 0.9).unwrap();
        assert_eq!(mdp.expected_reward(0, 0), 0.25 * 4.0 + 0.75 * 8.0);
        assert_eq!(mdp.expected_reward(1, 1), 4.0);
        assert_eq!(mdp.expected_reward(0, 1), -1.0);
        assert_eq!(mdp.reward_range(), (-1.0, 8.0));
    }

    #[test]
    fn sampling_matches_the_row() {
        let (p, r) = two_state();
        let mdp = DiscountedMdp::new(p, r, 0.9).unwrap();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let n = 20_000;
        let mut to_one = 0;
        for _ in 0..n {
            let (next, reward) = mdp.sample_step(0, 0, &mut rng);
            assert_eq!(reward, if next == 1 { 8.0 } else { 4.0 });
            to_one += next;
        }
        let freq = to_one as f64 / f64::from(n);
        // 5 standard deviations of a Bernoulli(0.75) mean over 20000 draws is 0.0153.
        assert!((freq - 0.75).abs() < 0.0153, "{freq}");
    }

    #[test]
    fn constructor_reports_every_finding() {
        let p = SparseMatrix::from_dense(&[vec![0.5, 0.4], vec![0.0, 1.0]]).unwrap();
        let r = RewardModel::StateAction(vec![vec![f64::NAN, 0.0]]);
        let err = DiscountedMdp::new(vec![p], r, 1.0).unwrap_err();
        assert_eq!(
            err.to_string(),
            "invalid model: transitions[action 0][state 0]: row sums to 0.9, not 1 (tolerance 1e-9); \
             rewards[action 0][state 0]: reward NaN is not finite; discount: 1 outside [0, 1)"
        );
    }

    #[test]
    fn finite_horizon_layers_are_time_indexed_or_shared() {
        let (p, r) = two_state();
        let shared = FiniteHorizonMdp::time_homogeneous(3, p.clone(), r.clone(), vec![0.0, 1.0]).unwrap();
        assert!(shared.is_time_homogeneous());
        assert_eq!(shared.expected_reward(0, 0, 2), 7.0);
        let r_late = RewardModel::StateAction(vec![vec![10.0, 20.0], vec![30.0, 40.0]]);
        let varying = FiniteHorizonMdp::new(2, vec![p.clone()], vec![r.clone(), r_late], vec![0.0, 0.0]).unwrap();
        assert_eq!(varying.expected_reward(0, 0, 0), 7.0);
        assert_eq!(varying.expected_reward(1, 1, 1), 40.0);
        let err = FiniteHorizonMdp::new(3, vec![p.clone(), p], vec![r], vec![0.0]).unwrap_err();
        assert_eq!(
            err.to_string(),
            "invalid model: transitions: 2 time steps, expected 1 (time-homogeneous) or the horizon 3; \
             terminal_reward: 1 entries, expected 2"
        );
    }

    #[test]
    fn goal_states_are_checked() {
        let (p, r) = two_state();
        let mdp = DiscountedMdp::new(p, r, 0.5).unwrap();
        let err = mdp.clone().with_goal_states(vec![1, 1, 2]).unwrap_err();
        assert_eq!(err.to_string(), "invalid model: goal_states[1]: state 1 listed twice; goal_states[2]: state 2 out of range 0..2");
        assert_eq!(mdp.with_goal_states(vec![1]).unwrap().goal_states(), &[1]);
    }
}
