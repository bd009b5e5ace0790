//! REINFORCE with a tabular softmax policy, thesis §2.3.2, eqs. (2.30)-(2.34).
//!
//! Implementation details:
//! 1. The policy is π_θ(a | s) = exp θ[s, a] / Σ_b exp θ[s, b] (time-indexed, θ_t[s, a], for
//!    finite horizons: π_θ(s, a, t) of eq. (2.31)), starting from θ = 0 (uniform).
//! 2. Each iteration samples `episodes_per_iteration` episodes with the current policy, estimates
//!    the gradient with eq. (2.33) (finite horizon) or eq. (2.34) (discounted, cut at
//!    `episode_length` steps: "an artificial finite horizon is generally used"), and takes one
//!    ascent step θ += α ∇̂ (eq. (2.30)).
//! 3. For the softmax, ∇_θ[s, ·] log π_θ(a | s) = e_a - π_θ(· | s), so each visited state only
//!    touches its own row of θ.
//! 4. Optional baseline: the leave-one-out mean return of the other episodes in the batch is
//!    subtracted from each episode's return, which keeps the estimator unbiased.
//! 5. One ChaCha8 stream (`derive_seed(seed, 0)`) draws everything; a run is a pure function of
//!    its config.

use crate::error::{Error, Result};
use crate::learn::{CurvePoint, StartState, run_rng, sample_index};
use crate::model::{DiscountedMdp, FiniteHorizonMdp};
use crate::solution::ValueFunction;

/// What is subtracted from an episode's return in the gradient estimate.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Baseline {
    /// Nothing: eq. (2.33)/(2.34) exactly.
    None,
    /// The mean return of the other episodes of the same batch (needs at least 2 episodes).
    ///
    /// Deviation: not in the thesis; it lowers the variance without biasing the estimate.
    LeaveOneOut,
}

/// Options of [`reinforce`] and [`reinforce_finite_horizon`].
#[derive(Debug, Clone, PartialEq)]
pub struct ReinforceConfig {
    /// Number of gradient steps (eq. (2.30)).
    pub iterations: usize,
    /// Episodes per gradient estimate, n of eq. (2.33)/(2.34).
    pub episodes_per_iteration: usize,
    /// Step size α of eq. (2.30).
    pub learning_rate: f64,
    /// Steps per episode on discounted models, the artificial horizon of eq. (2.34) (ignored for finite horizons).
    pub episode_length: usize,
    /// Baseline subtracted from each episode's return.
    pub baseline: Baseline,
    /// Where each episode starts.
    pub start: StartState,
    /// Run seed; the whole run is a pure function of the config.
    pub seed: u64,
}

/// A tabular softmax policy π_θ(a | s) = softmax(θ[s, ·])_a.
#[derive(Debug, Clone, PartialEq)]
pub struct SoftmaxPolicy {
    /// θ, state-major (`logits[s * n_actions + a]`).
    pub logits: Vec<f64>,
    /// Number of actions.
    pub n_actions: usize,
}

/// A time-indexed tabular softmax policy π_θ(s, a, t) = softmax(θ_t[s, ·])_a, t = 0..T-1.
#[derive(Debug, Clone, PartialEq)]
pub struct TimeIndexedSoftmaxPolicy {
    /// `logits[t][s * n_actions + a]` = θ_t[s, a].
    pub logits: Vec<Vec<f64>>,
    /// Number of actions.
    pub n_actions: usize,
}

/// What [`reinforce`] learned.
#[derive(Debug, Clone, PartialEq)]
pub struct Reinforce {
    /// The final policy.
    pub policy: SoftmaxPolicy,
    /// Mean discounted return of each iteration's batch (before its update).
    pub curve: Vec<CurvePoint>,
    /// Transitions sampled in total.
    pub env_steps: usize,
}

/// What [`reinforce_finite_horizon`] learned.
#[derive(Debug, Clone, PartialEq)]
pub struct FiniteHorizonReinforce {
    /// The final policy.
    pub policy: TimeIndexedSoftmaxPolicy,
    /// Mean return (eq. (2.31)) of each iteration's batch (before its update).
    pub curve: Vec<CurvePoint>,
    /// Transitions sampled in total.
    pub env_steps: usize,
}

impl ReinforceConfig {
    fn check(&self, n_states: usize) -> Result<()> {
        if self.iterations == 0 || self.episodes_per_iteration == 0 {
            return Err(Error::InvalidConfig(format!(
                "reinforce needs iterations and episodes per iteration, got {} and {}",
                self.iterations, self.episodes_per_iteration
            )));
        }
        if self.baseline == Baseline::LeaveOneOut && self.episodes_per_iteration < 2 {
            return Err(Error::InvalidConfig("the leave-one-out baseline needs at least 2 episodes per iteration, got 1".into()));
        }
        if !(self.learning_rate > 0.0 && self.learning_rate.is_finite()) {
            return Err(Error::InvalidConfig(format!("learning rate {} must be positive and finite", self.learning_rate)));
        }
        self.start.check(n_states)
    }
}

impl SoftmaxPolicy {
    /// The uniform policy (θ = 0).
    #[must_use]
    pub fn uniform(n_states: usize, n_actions: usize) -> Self {
        SoftmaxPolicy { logits: vec![0.0; n_states * n_actions], n_actions }
    }

    /// π_θ(· | state).
    #[must_use]
    pub fn probabilities(&self, state: usize) -> Vec<f64> {
        softmax(&self.logits[state * self.n_actions..(state + 1) * self.n_actions])
    }

    /// V_π of this stochastic policy on `mdp`: eq. (2.14) averaged over π_θ(· | s), iterated from 0
    /// until the change is below 1e-12 (the error is then below 1e-12 γ/(1-γ), eq. (2.21)).
    pub fn evaluate(&self, mdp: &DiscountedMdp) -> Result<ValueFunction> {
        let (n_states, n_actions) = (mdp.n_states(), mdp.n_actions());
        if self.logits.len() != n_states * n_actions || self.n_actions != n_actions {
            return Err(Error::InvalidPolicy(format!(
                "softmax policy has {} logits for {n_states} states x {n_actions} actions",
                self.logits.len()
            )));
        }
        let probs: Vec<Vec<f64>> = (0..n_states).map(|s| self.probabilities(s)).collect();
        let gamma = mdp.discount();
        let mut values = vec![0.0; n_states];
        let max_sweeps = 1_000_000;
        for _ in 0..max_sweeps {
            let next: Vec<f64> = (0..n_states)
                .map(|s| {
                    (0..n_actions)
                        .map(|a| probs[s][a] * (mdp.expected_reward(s, a) + gamma * mdp.transition(a).row_dot(s, &values)))
                        .sum()
                })
                .collect();
            let change = next.iter().zip(&values).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max);
            values = next;
            if change < 1e-12 {
                return Ok(ValueFunction::new(values));
            }
        }
        Err(Error::SolverFailed(format!("softmax policy evaluation did not converge in {max_sweeps} sweeps")))
    }
}

impl TimeIndexedSoftmaxPolicy {
    /// The uniform policy (θ_t = 0 for every t).
    #[must_use]
    pub fn uniform(horizon: usize, n_states: usize, n_actions: usize) -> Self {
        TimeIndexedSoftmaxPolicy { logits: vec![vec![0.0; n_states * n_actions]; horizon], n_actions }
    }

    /// π_θ(· | state, t).
    #[must_use]
    pub fn probabilities(&self, state: usize, t: usize) -> Vec<f64> {
        softmax(&self.logits[t][state * self.n_actions..(state + 1) * self.n_actions])
    }

    /// V_{π,t} for t = 0..T of this stochastic policy on `mdp`: eq. (2.13) averaged over
    /// π_θ(· | s, t), computed backwards from V_T = r_T (T + 1 entries).
    pub fn evaluate(&self, mdp: &FiniteHorizonMdp) -> Result<Vec<ValueFunction>> {
        let (n_states, n_actions, horizon) = (mdp.n_states(), mdp.n_actions(), mdp.horizon());
        if self.logits.len() != horizon || self.n_actions != n_actions || self.logits.iter().any(|l| l.len() != n_states * n_actions) {
            return Err(Error::InvalidPolicy(format!(
                "time-indexed softmax policy does not fit horizon {horizon}, {n_states} states, {n_actions} actions"
            )));
        }
        let mut values = vec![ValueFunction::new(mdp.terminal_rewards().to_vec())];
        for t in (0..horizon).rev() {
            let later = values[0].values().to_vec();
            let now = (0..n_states)
                .map(|s| {
                    let probs = self.probabilities(s, t);
                    (0..n_actions).map(|a| probs[a] * (mdp.expected_reward(s, a, t) + mdp.transition(a, t).row_dot(s, &later))).sum()
                })
                .collect();
            values.insert(0, ValueFunction::new(now));
        }
        Ok(values)
    }
}

/// REINFORCE on a discounted model, thesis eqs. (2.30), (2.32), (2.34): each iteration samples
/// n episodes of `episode_length` steps with π_θ, estimates
/// `∇̂ = 1/n Σ_i (Σ_t γ^t ∇_θ log π_θ(a_t^i | s_t^i)) (Σ_t γ^t r_t^i - b_i)` (b_i = 0 without a
/// baseline) and sets θ += α ∇̂.
pub fn reinforce(mdp: &DiscountedMdp, config: &ReinforceConfig) -> Result<Reinforce> {
    let (n_states, n_actions) = (mdp.n_states(), mdp.n_actions());
    config.check(n_states)?;
    if config.episode_length == 0 {
        return Err(Error::InvalidConfig("episode_length 0 must be at least 1".into()));
    }
    let gamma = mdp.discount();
    let mut rng = run_rng(config.seed, 0);
    let mut policy = SoftmaxPolicy::uniform(n_states, n_actions);
    let mut curve = Vec::with_capacity(config.iterations);
    let mut env_steps = 0;
    let n = config.episodes_per_iteration;
    // Per episode: (state, action, γ^t) of each step, and the discounted return.
    let mut episodes: Vec<(Vec<WeightedStep>, f64)> = Vec::with_capacity(n);
    let mut gradient = vec![0.0; n_states * n_actions];
    for iteration in 0..config.iterations {
        episodes.clear();
        for _ in 0..n {
            let mut state = config.start.sample(n_states, &mut rng);
            let (mut steps, mut episode_return, mut weight) = (Vec::with_capacity(config.episode_length), 0.0, 1.0);
            for _ in 0..config.episode_length {
                let action = sample_index(&policy.probabilities(state), &mut rng);
                let (next, reward) = mdp.sample_step(state, action, &mut rng);
                steps.push((state, action, weight));
                episode_return += weight * reward;
                weight *= gamma;
                state = next;
            }
            env_steps += steps.len();
            episodes.push((steps, episode_return));
        }
        let returns: Vec<f64> = episodes.iter().map(|(_, r)| *r).collect();
        let mean_return = returns.iter().sum::<f64>() / n as f64;
        curve.push(CurvePoint { episode: (iteration + 1) * n, env_steps, mean_return });
        gradient.iter_mut().for_each(|g| *g = 0.0);
        for (idx, (steps, _)) in episodes.iter().enumerate() {
            let advantage = returns[idx] - baseline(config.baseline, &returns, idx);
            for &(state, action, weight) in steps {
                accumulate_score(&mut gradient[state * n_actions..(state + 1) * n_actions], &policy.probabilities(state), action, weight * advantage);
            }
        }
        let step = config.learning_rate / n as f64;
        policy.logits.iter_mut().zip(&gradient).for_each(|(theta, g)| *theta += step * g);
    }
    Ok(Reinforce { policy, curve, env_steps })
}

/// REINFORCE on a finite-horizon model, thesis eqs. (2.30), (2.31), (2.33): each iteration samples
/// n episodes of T steps with the time-indexed π_θ, estimates
/// `∇̂ = 1/n Σ_i (Σ_t ∇_θ log π_θ(s_t^i, a_t^i, t)) (Σ_t r_t^i + r_T(s_T^i) - b_i)` and sets
/// θ += α ∇̂.
pub fn reinforce_finite_horizon(mdp: &FiniteHorizonMdp, config: &ReinforceConfig) -> Result<FiniteHorizonReinforce> {
    let (n_states, n_actions, horizon) = (mdp.n_states(), mdp.n_actions(), mdp.horizon());
    config.check(n_states)?;
    let mut rng = run_rng(config.seed, 0);
    let mut policy = TimeIndexedSoftmaxPolicy::uniform(horizon, n_states, n_actions);
    let mut curve = Vec::with_capacity(config.iterations);
    let mut env_steps = 0;
    let n = config.episodes_per_iteration;
    let mut episodes: Vec<(Vec<(usize, usize)>, f64)> = Vec::with_capacity(n);
    let mut gradient = vec![vec![0.0; n_states * n_actions]; horizon];
    for iteration in 0..config.iterations {
        episodes.clear();
        for _ in 0..n {
            let mut state = config.start.sample(n_states, &mut rng);
            let (mut steps, mut episode_return) = (Vec::with_capacity(horizon), 0.0);
            for t in 0..horizon {
                let action = sample_index(&policy.probabilities(state, t), &mut rng);
                let (next, reward) = mdp.sample_step(state, action, t, &mut rng);
                steps.push((state, action));
                episode_return += reward;
                state = next;
            }
            episode_return += mdp.terminal_reward(state);
            env_steps += horizon;
            episodes.push((steps, episode_return));
        }
        let returns: Vec<f64> = episodes.iter().map(|(_, r)| *r).collect();
        curve.push(CurvePoint { episode: (iteration + 1) * n, env_steps, mean_return: returns.iter().sum::<f64>() / n as f64 });
        gradient.iter_mut().for_each(|g| g.iter_mut().for_each(|x| *x = 0.0));
        for (idx, (steps, _)) in episodes.iter().enumerate() {
            let advantage = returns[idx] - baseline(config.baseline, &returns, idx);
            for (t, &(state, action)) in steps.iter().enumerate() {
                let probs = policy.probabilities(state, t);
                accumulate_score(&mut gradient[t][state * n_actions..(state + 1) * n_actions], &probs, action, advantage);
            }
        }
        let step = config.learning_rate / n as f64;
        for (theta_t, g_t) in policy.logits.iter_mut().zip(&gradient) {
            theta_t.iter_mut().zip(g_t).for_each(|(theta, g)| *theta += step * g);
        }
    }
    Ok(FiniteHorizonReinforce { policy, curve, env_steps })
}

/// One step of a discounted episode: state, action and the weight γ^t of eq. (2.34).
type WeightedStep = (usize, usize, f64);

/// The baseline of episode `idx` among `returns`.
fn baseline(kind: Baseline, returns: &[f64], idx: usize) -> f64 {
    match kind {
        Baseline::None => 0.0,
        Baseline::LeaveOneOut => (returns.iter().sum::<f64>() - returns[idx]) / (returns.len() - 1) as f64,
    }
}

/// `row += scale · (e_action - probs)`: the softmax score ∇_θ[s, ·] log π_θ(action | s), scaled.
fn accumulate_score(row: &mut [f64], probs: &[f64], action: usize, scale: f64) {
    for (a, (g, p)) in row.iter_mut().zip(probs).enumerate() {
        let indicator = if a == action { 1.0 } else { 0.0 };
        *g += scale * (indicator - p);
    }
}

/// Numerically stable softmax.
fn softmax(logits: &[f64]) -> Vec<f64> {
    let max = logits.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    let exps: Vec<f64> = logits.iter().map(|l| (l - max).exp()).collect();
    let total: f64 = exps.iter().sum();
    exps.into_iter().map(|e| e / total).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn softmax_score_is_the_log_gradient() {
        // Finite differences of log softmax against e_a - pi.
        let logits = [0.3, -1.2, 2.0];
        let probs = softmax(&logits);
        assert!((probs.iter().sum::<f64>() - 1.0).abs() < 1e-15);
        let mut score = vec![0.0; 3];
        accumulate_score(&mut score, &probs, 1, 1.0);
        for b in 0..3 {
            let h = 1e-6;
            let mut up = logits;
            up[b] += h;
            let mut down = logits;
            down[b] -= h;
            let numeric = (softmax(&up)[1].ln() - softmax(&down)[1].ln()) / (2.0 * h);
            assert!((numeric - score[b]).abs() < 1e-8, "d/dtheta[{b}]: {numeric} vs {}", score[b]);
        }
    }

    #[test]
    fn leave_one_out_baseline() {
        assert_eq!(baseline(Baseline::LeaveOneOut, &[1.0, 2.0, 6.0], 0), 4.0);
        assert_eq!(baseline(Baseline::None, &[1.0, 2.0, 6.0], 0), 0.0);
    }
}
