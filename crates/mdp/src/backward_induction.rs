//! Backward induction for finite-horizon MDPs, thesis eq. (2.15), and finite-horizon policy
//! evaluation, thesis eq. (2.13).

use rayon::prelude::*;

use crate::error::{Error, Result};
use crate::model::FiniteHorizonMdp;
use crate::solution::{FiniteHorizonSolution, Policy, ValueFunction};
use crate::value_iteration::bellman_sweep;

/// Bellman's dynamic programming algorithm, thesis eq. (2.15): V_T = r_T and, for
/// t = T - 1, ..., 0,
///
/// V_t(s) = max_a sum_s' P_ss'(a, t) [r(s, a, s', t) + V_{t+1}(s')],  pi_t(s) = argmax_a (same).
///
/// Ties go to the lowest action index. `progress(steps_done, 0.0)` is called after each backup.
#[must_use]
pub fn backward_induction(mdp: &FiniteHorizonMdp, progress: &dyn Fn(usize, f64)) -> FiniteHorizonSolution {
    let horizon = mdp.horizon();
    let n_states = mdp.n_states();
    let mut values = vec![ValueFunction::new(Vec::new()); horizon + 1];
    let mut policy = vec![Policy::new(Vec::new()); horizon];
    let mut later = mdp.terminal_rewards().to_vec();
    for t in (0..horizon).rev() {
        let mut now = vec![0.0; n_states];
        let mut actions = vec![0usize; n_states];
        bellman_sweep(mdp.transitions_at(t), mdp.expected_rewards_at(t), 1.0, &later, &mut now, &mut actions);
        values[t + 1] = ValueFunction::new(std::mem::replace(&mut later, now));
        policy[t] = Policy::new(actions);
        progress(horizon - t, 0.0);
    }
    values[0] = ValueFunction::new(later);
    FiniteHorizonSolution { values, policy, iterations: horizon, residual: 0.0, bound: 0.0 }
}

/// Value of a time-indexed deterministic policy pi_0, ..., pi_{T-1}, thesis eq. (2.13):
/// V_pi(s, T) = r_T(s), V_pi(s, t) = sum_s' P_ss'(pi_t(s), t) [r(s, pi_t(s), s', t) + V_pi(s', t + 1)].
///
/// Returns V_pi(., 0), ..., V_pi(., T).
pub fn evaluate_finite_horizon_policy(mdp: &FiniteHorizonMdp, policy: &[Policy]) -> Result<Vec<ValueFunction>> {
    let horizon = mdp.horizon();
    let n_states = mdp.n_states();
    let n_actions = mdp.n_actions();
    if policy.len() != horizon {
        return Err(Error::InvalidPolicy(format!("{} decision rules for horizon {horizon}", policy.len())));
    }
    for (t, rule) in policy.iter().enumerate() {
        if rule.len() != n_states {
            return Err(Error::InvalidPolicy(format!("pi_{t} covers {} states, the model has {n_states}", rule.len())));
        }
        if let Some((s, a)) = rule.actions().iter().enumerate().find(|(_, a)| **a >= n_actions) {
            return Err(Error::InvalidPolicy(format!("pi_{t}(state {s}) = action {a} out of range 0..{n_actions}")));
        }
    }
    let mut values = vec![ValueFunction::new(Vec::new()); horizon + 1];
    values[horizon] = ValueFunction::new(mdp.terminal_rewards().to_vec());
    for t in (0..horizon).rev() {
        let later = values[t + 1].values();
        let rule = &policy[t];
        let transitions = mdp.transitions_at(t);
        let now: Vec<f64> = (0..n_states)
            .into_par_iter()
            .map(|s| {
                let a = rule.action(s);
                mdp.expected_reward(s, a, t) + transitions[a].row_dot(s, later)
            })
            .collect();
        values[t] = ValueFunction::new(now);
    }
    Ok(values)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::RewardModel;
    use crate::sparse::SparseMatrix;

    /// A coin: action 0 is safe (reward 1), action 1 gambles (reward 3 w.p. 1/2, else 0 and
    /// absorbing ruin). Horizon 2, no terminal reward.
    #[test]
    fn backward_induction_matches_hand_values_and_its_policy_evaluates_to_them() {
        // States: 0 = alive, 1 = ruined.
        let safe = SparseMatrix::from_dense(&[vec![1.0, 0.0], vec![0.0, 1.0]]).unwrap();
        let gamble = SparseMatrix::from_dense(&[vec![0.5, 0.5], vec![0.0, 1.0]]).unwrap();
        let rewards = RewardModel::Transition(vec![
            SparseMatrix::from_dense(&[vec![1.0, 0.0], vec![0.0, 0.0]]).unwrap(),
            SparseMatrix::from_dense(&[vec![3.0, 0.0], vec![0.0, 0.0]]).unwrap(),
        ]);
        let mdp = FiniteHorizonMdp::time_homogeneous(2, vec![safe, gamble], rewards, vec![0.0, 0.0]).unwrap();
        let sol = backward_induction(&mdp, &|_, _| {});
        // t = 1: safe 1, gamble 1.5 -> 1.5. t = 0: safe 1 + 1.5 = 2.5, gamble 1.5 + 0.5 * 1.5 = 2.25.
        assert_eq!(sol.values[2].values(), &[0.0, 0.0]);
        assert_eq!(sol.values[1].values(), &[1.5, 0.0]);
        assert_eq!(sol.values[0].values(), &[2.5, 0.0]);
        assert_eq!(sol.policy[1].action(0), 1);
        assert_eq!(sol.policy[0].action(0), 0);
        let evaluated = evaluate_finite_horizon_policy(&mdp, &sol.policy).unwrap();
        assert_eq!(evaluated, sol.values);
        let all_gamble = vec![Policy::new(vec![1, 1]); 2];
        assert_eq!(evaluate_finite_horizon_policy(&mdp, &all_gamble).unwrap()[0].values(), &[2.25, 0.0]);
        let bad = vec![Policy::new(vec![0, 2]); 2];
        assert_eq!(
            evaluate_finite_horizon_policy(&mdp, &bad).unwrap_err().to_string(),
            "invalid policy: pi_0(state 1) = action 2 out of range 0..2"
        );
    }
}
