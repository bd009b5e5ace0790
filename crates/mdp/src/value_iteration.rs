//! Value iteration for discounted MDPs, thesis eqs. (2.17)-(2.21), and the Bellman sweep that
//! backward induction shares.
//!
//! The sweep [`bellman_sweep`] is the reference Bellman update of the tabular solvers: a Jacobi
//! update (every new value reads only the previous vector), parallel over blocks of states with
//! rayon. Each state is computed by one thread with a fixed summation order and the residual is a
//! maximum, so the result is bit-for-bit the same for any number of threads. Two value buffers
//! are allocated once and swapped; a sweep allocates nothing.
//!
//! [`value_iteration`] runs on the faster state-major kernel of [`crate::sweep::PackedMdp`]
//! when the model fits its `u32` indices, and on [`bellman_sweep`] ([`reference_value_iteration`])
//! otherwise; the packed sweep sums every row in the same order, so both give bit-for-bit the
//! same values, policy and residual (unit test `packed_and_reference_runs_are_identical`).

use rayon::prelude::*;

use crate::error::{Error, Result};
use crate::model::DiscountedMdp;
use crate::solution::{Policy, Solution, ValueFunction};
use crate::sparse::SparseMatrix;
use crate::sweep::{PackedMdp, StoppingRule, SweepConfig};

/// States per rayon task in a sweep: large enough to amortise scheduling, small enough to balance.
const STATES_PER_TASK: usize = 512;

/// Options of [`value_iteration`].
#[derive(Debug, Clone, PartialEq)]
pub struct ValueIterationConfig {
    /// Stopping tolerance epsilon of thesis eq. (2.20): stop once max_s |V_N(s) - V_{N-1}(s)| <= epsilon.
    pub epsilon: f64,
    /// Give up after this many sweeps (the result then has `converged = false`, its bound still holds).
    pub max_iterations: usize,
}

impl ValueIterationConfig {
    /// Checks that epsilon is positive and finite and at least one sweep is allowed.
    pub fn check(&self) -> Result<()> {
        if !(self.epsilon.is_finite() && self.epsilon > 0.0) {
            return Err(Error::InvalidConfig(format!("epsilon {} must be positive and finite", self.epsilon)));
        }
        if self.max_iterations == 0 {
            return Err(Error::InvalidConfig("max_iterations 0 must be at least 1".into()));
        }
        Ok(())
    }
}

/// One Bellman optimality sweep over all states, thesis eq. (2.19) (and eq. (2.15) with
/// `discount = 1`):
///
/// Q(s, a) = R(s, a) + gamma sum_s' P_ss'(a) V(s'),  V'(s) = max_a Q(s, a),  pi(s) = argmax_a Q(s, a).
///
/// `expected_reward` is state-major (`s * n_actions + a`, see
/// [`DiscountedMdp::expected_rewards`]); ties go to the lowest action index. Writes `next_values`
/// and `policy` and returns max_s |V'(s) - V(s)|. Parallel over states, deterministic for any
/// thread count.
///
/// # Panics
/// If the slice lengths do not match the matrices (the solvers guarantee they do).
pub fn bellman_sweep(
    transitions: &[SparseMatrix],
    expected_reward: &[f64],
    discount: f64,
    values: &[f64],
    next_values: &mut [f64],
    policy: &mut [usize],
) -> f64 {
    let n_actions = transitions.len();
    assert_eq!(next_values.len(), values.len());
    assert_eq!(policy.len(), values.len());
    assert_eq!(expected_reward.len(), values.len() * n_actions);
    next_values
        .par_chunks_mut(STATES_PER_TASK)
        .zip(policy.par_chunks_mut(STATES_PER_TASK))
        .enumerate()
        .map(|(chunk_idx, (value_chunk, policy_chunk))| {
            let first_state = chunk_idx * STATES_PER_TASK;
            let n = value_chunk.len();
            // Action-outer within the block: each action's rows for the block are contiguous, so
            // the sweep streams one matrix at a time. Per state, actions are still visited in
            // order with a strict `>`, so ties go to the lowest index.
            value_chunk.fill(f64::NEG_INFINITY);
            for (action, p) in transitions.iter().enumerate() {
                let row_ptr = &p.row_ptr()[first_state..=first_state + n];
                let (cols, probs) = (p.col_idx(), p.values());
                let rewards = expected_reward[first_state * n_actions + action..].iter().step_by(n_actions);
                for (((bounds, reward), best_q), best_action) in row_ptr.windows(2).zip(rewards).zip(value_chunk.iter_mut()).zip(policy_chunk.iter_mut()) {
                    let (lo, hi) = (bounds[0], bounds[1]);
                    let mut expectation = 0.0;
                    for (c, prob) in cols[lo..hi].iter().zip(&probs[lo..hi]) {
                        expectation += prob * values[*c as usize];
                    }
                    let q = reward + discount * expectation;
                    if q > *best_q {
                        *best_q = q;
                        *best_action = action;
                    }
                }
            }
            value_chunk.iter().zip(&values[first_state..first_state + n]).map(|(new, old)| (new - old).abs()).fold(0.0, f64::max)
        })
        .reduce(|| 0.0, f64::max)
}

/// Value iteration from V_0 = 0, thesis eq. (2.19), stopped by eq. (2.20).
///
/// After sweep N with residual max_s |V_N(s) - V_{N-1}(s)| = eps_N, thesis eq. (2.21) gives
/// max_s |V_N(s) - V*(s)| <= eps_N gamma / (1 - gamma); `bound` is that number. Since eps_N <=
/// `epsilon` on convergence it is at most the thesis's epsilon gamma / (1 - gamma), and it holds
/// even when the iteration limit stops the run early. The returned policy is pi_N of eq. (2.19),
/// greedy with respect to V_{N-1}; ties go to the lowest action index.
///
/// `progress(iteration, residual)` is called after every sweep.
///
/// Runs on [`PackedMdp`] (packed once, in O(non-zeros)), or on [`bellman_sweep`] when the model
/// exceeds the packed layout's `u32` index range; the two give identical results.
pub fn value_iteration(mdp: &DiscountedMdp, config: &ValueIterationConfig, progress: &dyn Fn(usize, f64)) -> Result<Solution> {
    config.check()?;
    match PackedMdp::from_discounted(mdp) {
        Ok(packed) => {
            let sweep_config = SweepConfig { stopping: StoppingRule::SupNorm { epsilon: config.epsilon }, max_iterations: config.max_iterations };
            let solution = packed.value_iteration_with_progress(&sweep_config, &|n, delta| progress(n, delta.sup_norm()))?.into_solution();
            if !solution.residual.is_finite() {
                return Err(Error::SolverFailed(format!("value iteration residual {} after {} sweeps", solution.residual, solution.iterations)));
            }
            Ok(solution)
        }
        Err(_) => reference_value_iteration(mdp, config, progress),
    }
}

/// [`value_iteration`] on the per-action CSR matrices with [`bellman_sweep`]: the reference the
/// packed kernel is tested against, and the path for models beyond its `u32` indices.
pub fn reference_value_iteration(mdp: &DiscountedMdp, config: &ValueIterationConfig, progress: &dyn Fn(usize, f64)) -> Result<Solution> {
    config.check()?;
    let n_states = mdp.n_states();
    let discount = mdp.discount();
    let mut values = vec![0.0; n_states];
    let mut next_values = vec![0.0; n_states];
    let mut policy = vec![0usize; n_states];
    let mut residual = f64::INFINITY;
    let mut iterations = 0;
    while iterations < config.max_iterations {
        residual = bellman_sweep(mdp.transitions(), mdp.expected_rewards(), discount, &values, &mut next_values, &mut policy);
        std::mem::swap(&mut values, &mut next_values);
        iterations += 1;
        progress(iterations, residual);
        if residual <= config.epsilon {
            break;
        }
    }
    if !residual.is_finite() {
        return Err(Error::SolverFailed(format!("value iteration residual {residual} after {iterations} sweeps")));
    }
    let bound = if discount == 0.0 { 0.0 } else { residual * discount / (1.0 - discount) };
    Ok(Solution {
        values: ValueFunction::new(values),
        policy: Policy::new(policy),
        iterations,
        residual,
        bound,
        converged: residual <= config.epsilon,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::RewardModel;

    /// Two states; action 0 stays (reward 1 in state 0), action 1 swaps (reward 0).
    /// V*(0) = 1/(1-g), V*(1) = g/(1-g) (swap, then stay).
    #[test]
    fn two_state_values_match_the_closed_form() {
        let stay = SparseMatrix::from_dense(&[vec![1.0, 0.0], vec![0.0, 1.0]]).unwrap();
        let swap = SparseMatrix::from_dense(&[vec![0.0, 1.0], vec![1.0, 0.0]]).unwrap();
        let rewards = RewardModel::StateAction(vec![vec![1.0, 0.0], vec![0.0, 0.0]]);
        let g = 0.9;
        let mdp = DiscountedMdp::new(vec![stay, swap], rewards, g).unwrap();
        let sol = value_iteration(&mdp, &ValueIterationConfig { epsilon: 1e-10, max_iterations: 10_000 }, &|_, _| {}).unwrap();
        assert!(sol.converged);
        assert!((sol.values.value(0) - 1.0 / (1.0 - g)).abs() <= sol.bound + 1e-12);
        assert!((sol.values.value(1) - g / (1.0 - g)).abs() <= sol.bound + 1e-12);
        assert_eq!(sol.policy.actions(), &[0, 1]);
    }

    #[test]
    fn packed_and_reference_runs_are_identical() {
        // Up to 12 successors: CSR rows; up to 8: the masked fixed-width walk.
        for ((max_successors, epsilon, max_iterations), seed) in [(12, 1e-9, 100_000), (8, 1e-9, 100_000), (8, 1e-3, 100_000), (4, 1e-12, 5)].into_iter().zip(4..) {
            let packed = PackedMdp::random(&crate::sweep::RandomMdpConfig { n_states: 200, n_actions: 6, min_successors: 1, max_successors, discount: 0.97, seed })
                .unwrap();
            let mdp = packed.to_discounted().unwrap();
            let config = ValueIterationConfig { epsilon, max_iterations };
            let calls = std::cell::RefCell::new(Vec::new());
            let fast = value_iteration(&mdp, &config, &|n, r| calls.borrow_mut().push((n, r))).unwrap();
            let reference_calls = std::cell::RefCell::new(Vec::new());
            let reference = reference_value_iteration(&mdp, &config, &|n, r| reference_calls.borrow_mut().push((n, r))).unwrap();
            assert_eq!(fast, reference, "epsilon {epsilon}");
            assert_eq!(calls.into_inner(), reference_calls.into_inner());
        }
    }

    #[test]
    fn bad_options_are_rejected() {
        let cfg = ValueIterationConfig { epsilon: 0.0, max_iterations: 3 };
        assert_eq!(cfg.check().unwrap_err().to_string(), "invalid solver option: epsilon 0 must be positive and finite");
        let cfg = ValueIterationConfig { epsilon: 1e-3, max_iterations: 0 };
        assert!(cfg.check().is_err());
    }

    #[test]
    fn iteration_limit_keeps_a_valid_bound() {
        let stay = SparseMatrix::from_dense(&[vec![1.0]]).unwrap();
        let mdp = DiscountedMdp::new(vec![stay], RewardModel::StateAction(vec![vec![1.0]]), 0.5).unwrap();
        let calls = std::cell::Cell::new(0);
        let sol = value_iteration(&mdp, &ValueIterationConfig { epsilon: 1e-12, max_iterations: 3 }, &|n, _| calls.set(n)).unwrap();
        assert_eq!(calls.get(), 3);
        assert!(!sol.converged);
        // V_3 = 1 + 0.5 + 0.25 = 1.75, V* = 2, residual 0.25, bound 0.25.
        assert_eq!(sol.values.value(0), 1.75);
        assert_eq!(sol.residual, 0.25);
        assert!(2.0 - 1.75 <= sol.bound);
    }
}
