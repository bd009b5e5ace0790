//! What solvers return: value functions, deterministic Markov policies and solver reports.

/// A deterministic stationary Markov policy pi(s) (thesis §2.1: deterministic Markovian policies
/// suffice for MDPs).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Policy {
    actions: Vec<usize>,
}

/// A value function V(s), one entry per state.
#[derive(Debug, Clone, PartialEq)]
pub struct ValueFunction {
    values: Vec<f64>,
}

/// The result of an infinite-horizon solver (value iteration, policy iteration).
#[derive(Debug, Clone, PartialEq)]
pub struct Solution {
    /// The value estimate V_N.
    pub values: ValueFunction,
    /// The greedy policy that attains V_N, thesis eq. (2.19).
    pub policy: Policy,
    /// Number of sweeps (value iteration) or improvement steps (policy iteration).
    pub iterations: usize,
    /// max_s |V_N(s) - V_{N-1}(s)| of the last sweep (value iteration), or the Bellman residual
    /// max_s |(T V)(s) - V(s)| of the returned values (policy iteration).
    pub residual: f64,
    /// A guaranteed bound on max_s |V_N(s) - V*(s)| (thesis eq. (2.21)).
    pub bound: f64,
    /// Whether the stopping rule was met before the iteration limit.
    pub converged: bool,
}

/// The result of backward induction over a finite horizon T, thesis eq. (2.15).
#[derive(Debug, Clone, PartialEq)]
pub struct FiniteHorizonSolution {
    /// V_0, ..., V_T (T + 1 entries; V_T = r_T).
    pub values: Vec<ValueFunction>,
    /// pi_0, ..., pi_{T-1} (T entries).
    pub policy: Vec<Policy>,
    /// Number of backups (= T).
    pub iterations: usize,
    /// Always 0: backward induction is exact.
    pub residual: f64,
    /// Always 0: backward induction is exact (up to floating-point rounding).
    pub bound: f64,
}

impl Policy {
    /// A policy from the action of each state.
    #[must_use]
    pub fn new(actions: Vec<usize>) -> Self {
        Policy { actions }
    }

    /// pi(s).
    #[must_use]
    pub fn action(&self, state: usize) -> usize {
        self.actions[state]
    }

    /// The action of every state.
    #[must_use]
    pub fn actions(&self) -> &[usize] {
        &self.actions
    }

    /// Number of states.
    #[must_use]
    pub fn len(&self) -> usize {
        self.actions.len()
    }

    /// Whether the policy covers no state.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.actions.is_empty()
    }
}

impl ValueFunction {
    /// A value function from its entries.
    #[must_use]
    pub fn new(values: Vec<f64>) -> Self {
        ValueFunction { values }
    }

    /// V(s).
    #[must_use]
    pub fn value(&self, state: usize) -> f64 {
        self.values[state]
    }

    /// All entries.
    #[must_use]
    pub fn values(&self) -> &[f64] {
        &self.values
    }

    /// Number of states.
    #[must_use]
    pub fn len(&self) -> usize {
        self.values.len()
    }

    /// Whether the function covers no state.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.values.is_empty()
    }

    /// max_s |V(s) - W(s)| (the sup norm of thesis eq. (2.20)); infinite if the lengths differ.
    #[must_use]
    pub fn max_abs_diff(&self, other: &ValueFunction) -> f64 {
        if self.len() != other.len() {
            return f64::INFINITY;
        }
        self.values.iter().zip(&other.values).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max)
    }

    /// The entries, consuming the value function.
    #[must_use]
    pub fn into_vec(self) -> Vec<f64> {
        self.values
    }
}

impl From<Vec<f64>> for ValueFunction {
    fn from(values: Vec<f64>) -> Self {
        ValueFunction::new(values)
    }
}

impl From<Vec<usize>> for Policy {
    fn from(actions: Vec<usize>) -> Self {
        Policy::new(actions)
    }
}
