//! Policy evaluation (thesis eq. (2.14)), exact and iterative, and Howard's policy iteration.
//!
//! Exact evaluation solves (I - gamma P_pi) v = r_pi densely with an LU factorisation (faer), for
//! models of up to [`EXACT_EVALUATION_MAX_STATES`] states; iterative evaluation applies
//! v <- r_pi + gamma P_pi v until successive iterates differ by at most a tolerance.

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::lu::partial_pivoting::{factor, solve};
use faer::{Mat, Par};
use rayon::prelude::*;

use crate::error::{Error, Result};
use crate::model::DiscountedMdp;
use crate::solution::{Policy, Solution, ValueFunction};

/// Largest model [`EvaluationMethod::Exact`] accepts: the dense matrix takes 8 S^2 bytes
/// (72 MB at 3000 states) and the factorisation S^3 / 3 flops.
pub const EXACT_EVALUATION_MAX_STATES: usize = 3000;

/// How [`evaluate_policy`] computes V_pi.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum EvaluationMethod {
    /// Dense LU solve of (I - gamma P_pi) v = r_pi (at most [`EXACT_EVALUATION_MAX_STATES`] states).
    Exact,
    /// Successive approximation of thesis eq. (2.14) from v = 0.
    Iterative {
        /// Stop once max_s |v_k(s) - v_{k-1}(s)| <= tolerance.
        tolerance: f64,
        /// Give up after this many sweeps.
        max_iterations: usize,
    },
}

/// The value of one policy and how accurately it was computed.
#[derive(Debug, Clone, PartialEq)]
pub struct PolicyEvaluation {
    /// V_pi (approximately, for the iterative method).
    pub values: ValueFunction,
    /// Sweeps used (0 for the exact method).
    pub iterations: usize,
    /// max_s |v_k(s) - v_{k-1}(s)| of the last sweep (0 for the exact method).
    pub residual: f64,
    /// A bound on max_s |v(s) - V_pi(s)|: residual gamma / (1 - gamma) (0 for the exact method,
    /// up to rounding).
    pub bound: f64,
}

/// Options of [`policy_iteration`].
#[derive(Debug, Clone, PartialEq)]
pub struct PolicyIterationConfig {
    /// How each policy is evaluated.
    pub evaluation: EvaluationMethod,
    /// Give up after this many improvement steps.
    pub max_iterations: usize,
}

impl EvaluationMethod {
    /// Exact for models of at most [`EXACT_EVALUATION_MAX_STATES`] states, iterative to
    /// `tolerance` otherwise.
    #[must_use]
    pub fn for_size(n_states: usize, tolerance: f64) -> Self {
        if n_states <= EXACT_EVALUATION_MAX_STATES {
            EvaluationMethod::Exact
        } else {
            EvaluationMethod::Iterative { tolerance, max_iterations: 1_000_000 }
        }
    }

    fn check(&self, n_states: usize) -> Result<()> {
        match *self {
            EvaluationMethod::Exact if n_states > EXACT_EVALUATION_MAX_STATES => Err(Error::InvalidConfig(format!(
                "exact policy evaluation of {n_states} states exceeds the dense limit of {EXACT_EVALUATION_MAX_STATES}; use the iterative method"
            ))),
            EvaluationMethod::Iterative { tolerance, .. } if !(tolerance.is_finite() && tolerance > 0.0) => {
                Err(Error::InvalidConfig(format!("evaluation tolerance {tolerance} must be positive and finite")))
            }
            EvaluationMethod::Iterative { max_iterations: 0, .. } => Err(Error::InvalidConfig("evaluation max_iterations 0 must be at least 1".into())),
            _ => Ok(()),
        }
    }
}

fn check_policy(mdp: &DiscountedMdp, policy: &Policy) -> Result<()> {
    if policy.len() != mdp.n_states() {
        return Err(Error::InvalidPolicy(format!("covers {} states, the model has {}", policy.len(), mdp.n_states())));
    }
    if let Some((s, a)) = policy.actions().iter().enumerate().find(|(_, a)| **a >= mdp.n_actions()) {
        return Err(Error::InvalidPolicy(format!("pi(state {s}) = action {a} out of range 0..{}", mdp.n_actions())));
    }
    Ok(())
}

/// V_pi of a deterministic stationary policy, thesis eq. (2.14):
/// V_pi(s) = sum_s' P_ss'(pi(s)) [r(s, pi(s), s') + gamma V_pi(s')].
pub fn evaluate_policy(mdp: &DiscountedMdp, policy: &Policy, method: EvaluationMethod) -> Result<PolicyEvaluation> {
    check_policy(mdp, policy)?;
    method.check(mdp.n_states())?;
    match method {
        EvaluationMethod::Exact => evaluate_exact(mdp, policy),
        EvaluationMethod::Iterative { tolerance, max_iterations } => Ok(evaluate_iterative(mdp, policy, tolerance, max_iterations)),
    }
}

fn evaluate_exact(mdp: &DiscountedMdp, policy: &Policy) -> Result<PolicyEvaluation> {
    let n = mdp.n_states();
    let g = mdp.discount();
    let mut system = Mat::<f64>::identity(n, n);
    for s in 0..n {
        let (cols, probs) = mdp.transition(policy.action(s)).row(s);
        for (c, p) in cols.iter().zip(probs) {
            system[(s, *c as usize)] -= g * p;
        }
    }
    let mut rhs = Mat::<f64>::from_fn(n, 1, |s, _| mdp.expected_reward(s, policy.action(s)));
    // Sequential LU (Par::Seq) so the result does not depend on the rayon pool's size.
    let mut perm_fwd = vec![0usize; n];
    let mut perm_bwd = vec![0usize; n];
    let mut factor_scratch = MemBuffer::new(factor::lu_in_place_scratch::<usize, f64>(n, n, Par::Seq, Default::default()));
    let (_, perm) =
        factor::lu_in_place(system.as_mut(), &mut perm_fwd, &mut perm_bwd, Par::Seq, MemStack::new(&mut factor_scratch), Default::default());
    let mut solve_scratch = MemBuffer::new(solve::solve_in_place_scratch::<usize, f64>(n, 1, Par::Seq));
    solve::solve_in_place(system.as_ref(), system.as_ref(), perm, rhs.as_mut(), Par::Seq, MemStack::new(&mut solve_scratch));
    let values: Vec<f64> = (0..n).map(|s| rhs[(s, 0)]).collect();
    if let Some(s) = values.iter().position(|v| !v.is_finite()) {
        return Err(Error::SolverFailed(format!("exact policy evaluation produced {} at state {s}", values[s])));
    }
    Ok(PolicyEvaluation { values: ValueFunction::new(values), iterations: 0, residual: 0.0, bound: 0.0 })
}

fn evaluate_iterative(mdp: &DiscountedMdp, policy: &Policy, tolerance: f64, max_iterations: usize) -> PolicyEvaluation {
    let n = mdp.n_states();
    let g = mdp.discount();
    let rewards: Vec<f64> = (0..n).map(|s| mdp.expected_reward(s, policy.action(s))).collect();
    let mut values = vec![0.0; n];
    let mut next = vec![0.0; n];
    let mut residual = f64::INFINITY;
    let mut iterations = 0;
    while iterations < max_iterations {
        residual = next
            .par_iter_mut()
            .enumerate()
            .map(|(s, out)| {
                *out = rewards[s] + g * mdp.transition(policy.action(s)).row_dot(s, &values);
                (*out - values[s]).abs()
            })
            .reduce(|| 0.0, f64::max);
        std::mem::swap(&mut values, &mut next);
        iterations += 1;
        if residual <= tolerance {
            break;
        }
    }
    let bound = if g == 0.0 { 0.0 } else { residual * g / (1.0 - g) };
    PolicyEvaluation { values: ValueFunction::new(values), iterations, residual, bound }
}

/// Howard's policy iteration: evaluate pi_k (thesis eq. (2.14)), improve greedily
/// (thesis eq. (2.12)), repeat until the policy is stable.
///
/// Starts from the myopic policy argmax_a R(s, a). An action is replaced only when another is
/// better by more than 1e-12 (1 + |V(s)|), so rounding cannot make it cycle. `residual` is the
/// Bellman residual max_s |(T V)(s) - V(s)| of the returned values and `bound` = residual /
/// (1 - gamma) bounds max_s |V(s) - V*(s)| for any V. `progress(k, changed_states)` is called
/// after every improvement step.
pub fn policy_iteration(mdp: &DiscountedMdp, config: &PolicyIterationConfig, progress: &dyn Fn(usize, f64)) -> Result<Solution> {
    if config.max_iterations == 0 {
        return Err(Error::InvalidConfig("max_iterations 0 must be at least 1".into()));
    }
    config.evaluation.check(mdp.n_states())?;
    let n_states = mdp.n_states();
    let n_actions = mdp.n_actions();
    let g = mdp.discount();
    let mut actions: Vec<usize> = (0..n_states)
        .map(|s| {
            let r = &mdp.expected_rewards()[s * n_actions..(s + 1) * n_actions];
            (0..n_actions).fold(0, |best, a| if r[a] > r[best] { a } else { best })
        })
        .collect();
    let mut iterations = 0;
    loop {
        let policy = Policy::new(actions.clone());
        let evaluation = evaluate_policy(mdp, &policy, config.evaluation)?;
        let values = evaluation.values.values();
        iterations += 1;
        let improved: Vec<(usize, f64)> = (0..n_states)
            .into_par_iter()
            .map(|s| {
                let current = actions[s];
                let q = |a: usize| mdp.expected_reward(s, a) + g * mdp.transition(a).row_dot(s, values);
                let q_current = q(current);
                let mut best = current;
                let mut best_q = q_current;
                for a in 0..n_actions {
                    let qa = q(a);
                    if qa > best_q {
                        best = a;
                        best_q = qa;
                    }
                }
                let tolerance = 1e-12 * (1.0 + values[s].abs());
                if best_q - q_current <= tolerance { (current, (q_current.max(best_q) - values[s]).abs()) } else { (best, (best_q - values[s]).abs()) }
            })
            .collect();
        let changed = improved.iter().zip(&actions).filter(|((new, _), old)| new != *old).count();
        let residual = improved.iter().map(|(_, r)| *r).fold(0.0, f64::max);
        progress(iterations, changed as f64);
        if changed == 0 || iterations >= config.max_iterations {
            let bound = residual / (1.0 - g) + evaluation.bound;
            return Ok(Solution {
                values: evaluation.values,
                policy,
                iterations,
                residual,
                bound,
                converged: changed == 0,
            });
        }
        actions = improved.into_iter().map(|(a, _)| a).collect();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::RewardModel;
    use crate::sparse::SparseMatrix;

    fn ring(g: f64) -> DiscountedMdp {
        // Three states on a ring; action 0 stays, action 1 advances; reward 1 only for staying in 2.
        let stay = SparseMatrix::from_dense(&[vec![1.0, 0.0, 0.0], vec![0.0, 1.0, 0.0], vec![0.0, 0.0, 1.0]]).unwrap();
        let step = SparseMatrix::from_dense(&[vec![0.0, 1.0, 0.0], vec![0.0, 0.0, 1.0], vec![1.0, 0.0, 0.0]]).unwrap();
        DiscountedMdp::new(vec![stay, step], RewardModel::StateAction(vec![vec![0.0, 0.0, 1.0], vec![0.0, 0.0, 0.0]]), g).unwrap()
    }

    #[test]
    fn exact_and_iterative_evaluation_agree_with_the_closed_form() {
        let g = 0.8;
        let mdp = ring(g);
        let policy = Policy::new(vec![1, 1, 0]);
        let exact = evaluate_policy(&mdp, &policy, EvaluationMethod::Exact).unwrap();
        let closed = [g * g / (1.0 - g), g / (1.0 - g), 1.0 / (1.0 - g)];
        for (s, v) in closed.iter().enumerate() {
            assert!((exact.values.value(s) - v).abs() < 1e-12);
        }
        let iterative = evaluate_policy(&mdp, &policy, EvaluationMethod::Iterative { tolerance: 1e-9, max_iterations: 10_000 }).unwrap();
        assert!(iterative.values.max_abs_diff(&exact.values) <= iterative.bound);
        assert!(iterative.bound <= 1e-9 * g / (1.0 - g));
    }

    #[test]
    fn policy_iteration_finds_the_ring_optimum() {
        let mdp = ring(0.8);
        let cfg = PolicyIterationConfig { evaluation: EvaluationMethod::Exact, max_iterations: 100 };
        let sol = policy_iteration(&mdp, &cfg, &|_, _| {}).unwrap();
        assert!(sol.converged);
        assert_eq!(sol.policy.actions(), &[1, 1, 0]);
        assert!(sol.residual < 1e-12);
    }

    #[test]
    fn a_policy_that_does_not_fit_is_rejected() {
        let mdp = ring(0.5);
        let err = evaluate_policy(&mdp, &Policy::new(vec![0, 5, 0]), EvaluationMethod::Exact).unwrap_err();
        assert_eq!(err.to_string(), "invalid policy: pi(state 1) = action 5 out of range 0..2");
        let err = evaluate_policy(&mdp, &Policy::new(vec![0]), EvaluationMethod::Exact).unwrap_err();
        assert_eq!(err.to_string(), "invalid policy: covers 1 states, the model has 3");
    }
}
