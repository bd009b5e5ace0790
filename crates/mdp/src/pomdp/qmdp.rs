//! QMDP: act on the belief with the Q-function of the underlying MDP, thesis eq. (2.57).
//!
//! `π(ρ) = argmax_a Σ_s ρ(s) Q(s, a)` is the alpha-vector policy whose vectors are the columns
//! `Q(·, a)`. It assumes all uncertainty disappears after one step, so its value is an upper bound
//! on the POMDP value: `max_a ρ·Q_t(·, a) ≥ V_t*(ρ)`.

use crate::error::Result;
use crate::pomdp::alpha::{AlphaSet, AlphaVector};
use crate::pomdp::exact::{BoundKind, DiscountedSolution, FiniteHorizonSolution, ValueIterationConfig, check_vi_config};
use crate::pomdp::model::{DiscountedPomdp, FiniteHorizonPomdp, PomdpStage};

/// QMDP for a finite horizon: `Q_t(s, a) = r_t(s, a) + Σ_s' P(s, s'|a, t) V_{t+1}^MDP(s')` by backward
/// induction from `V_T^MDP = r_T`, one alpha-vector per action and epoch (exact, no iteration).
pub fn qmdp_finite_horizon(model: &FiniteHorizonPomdp) -> Result<FiniteHorizonSolution> {
    let horizon = model.horizon();
    let mut v_next = model.terminal_reward().to_vec();
    let mut value_functions = Vec::with_capacity(horizon);
    for t in (0..horizon).rev() {
        let q = q_columns(model.stage(t), &v_next, 1.0);
        v_next = max_over_actions(&q, model.n_states());
        value_functions.push(alpha_set(q)?);
    }
    value_functions.reverse();
    Ok(FiniteHorizonSolution { value_functions, terminal_reward: model.terminal_reward().to_vec() })
}

/// QMDP for a discounted model: MDP value iteration from `V_0 = 0` until
/// `max_s |V_n(s) − V_{n−1}(s)| ≤ epsilon`.
///
/// The solution's bound, `residual · γ / (1 − γ)`, bounds the error of the MDP values
/// (thesis eq. (2.21)); the QMDP value itself is an upper bound on the POMDP value, not an
/// approximation of it with a guaranteed error.
pub fn qmdp_discounted(model: &DiscountedPomdp, config: &ValueIterationConfig) -> Result<DiscountedSolution> {
    check_vi_config(config)?;
    let (q, iterations, residual) = mdp_value_iteration(model, config);
    let gamma = model.discount();
    Ok(DiscountedSolution {
        value_function: alpha_set(q)?,
        iterations,
        residual,
        bound: residual * gamma / (1.0 - gamma),
        bound_kind: BoundKind::QmdpMdpValues,
        converged: residual <= config.epsilon,
    })
}

/// A certified upper bound on the discounted POMDP value: QMDP columns shifted up by the MDP
/// value-iteration error bound, so that `max_a ρ·α_a ≥ V*(ρ)` for every belief.
pub fn qmdp_upper_bound(model: &DiscountedPomdp, config: &ValueIterationConfig) -> Result<AlphaSet> {
    check_vi_config(config)?;
    let (mut q, _, residual) = mdp_value_iteration(model, config);
    // |Q_n − Q*| ≤ γ |V_{n−1} − V*| ≤ γ (residual + residual γ / (1 − γ)) = residual γ / (1 − γ).
    let gamma = model.discount();
    let shift = residual * gamma / (1.0 - gamma);
    q.iter_mut().flatten().for_each(|x| *x += shift);
    alpha_set(q)
}

fn mdp_value_iteration(model: &DiscountedPomdp, config: &ValueIterationConfig) -> (Vec<Vec<f64>>, usize, f64) {
    let n_states = model.n_states();
    let stage = model.stage();
    let mut v = vec![0.0; n_states];
    let mut q = Vec::new();
    let mut residual = f64::INFINITY;
    let mut iterations = 0;
    while iterations < config.max_iterations {
        q = q_columns(stage, &v, model.discount());
        let v_new = max_over_actions(&q, n_states);
        residual = v_new.iter().zip(&v).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
        v = v_new;
        iterations += 1;
        if residual <= config.epsilon {
            break;
        }
    }
    (q, iterations, residual)
}

/// `Q(·, a) = r(·, a) + γ P(a) v` for every action.
fn q_columns(stage: &PomdpStage, v: &[f64], gamma: f64) -> Vec<Vec<f64>> {
    (0..stage.n_actions())
        .map(|a| {
            let reward = stage.reward(a);
            let tr = stage.transition(a);
            (0..stage.n_states()).map(|s| reward[s] + gamma * tr.row_dot(s, v)).collect()
        })
        .collect()
}

fn max_over_actions(q: &[Vec<f64>], n_states: usize) -> Vec<f64> {
    (0..n_states).map(|s| q.iter().map(|col| col[s]).fold(f64::NEG_INFINITY, f64::max)).collect()
}

fn alpha_set(q: Vec<Vec<f64>>) -> Result<AlphaSet> {
    AlphaSet::new(q.into_iter().enumerate().map(|(action, values)| AlphaVector { action, values }).collect())
}
