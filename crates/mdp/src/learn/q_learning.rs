//! Tabular Q-learning, thesis §2.3.1: discounted (eq. (2.28)) and time-indexed for finite
//! horizons (eqs. (2.22)-(2.25)), with the Robbins-Monro rate of eq. (2.26) and ε-greedy
//! exploration.
//!
//! Implementation details:
//! 1. One ChaCha8 stream (`derive_seed(seed, 0)`) draws start states, exploration and
//!    transitions, so a run is a pure function of its config.
//! 2. The update is eq. (2.25), `Q̂(s, a) += α_n f(Q̂)`, applied after every sampled transition
//!    (online, no replay); α_n uses the visit count of the updated pair, counted including the
//!    current visit, so the first update of a pair with α = 1 replaces the initial value.
//! 3. The greedy action breaks ties by the lowest index; the exploratory action is uniform.
//! 4. Discounted models have no terminal states: an episode is `episode_length` steps from a
//!    start state, and the return recorded is the discounted sum of its rewards.

use rand::RngExt;

use crate::error::{Error, Result};
use crate::learn::{CurvePoint, CurveRecorder, Exploration, LearningRate, StartState, argmax, run_rng};
use crate::model::{DiscountedMdp, FiniteHorizonMdp};
use crate::solution::{Policy, ValueFunction};

/// Options of [`q_learning`] and [`q_learning_finite_horizon`].
#[derive(Debug, Clone, PartialEq)]
pub struct QLearningConfig {
    /// Number of episodes.
    pub episodes: usize,
    /// Steps per episode on discounted models (ignored for finite horizons, whose episodes last T steps).
    pub episode_length: usize,
    /// Step size α_n of eq. (2.25); eq. (2.26) is [`LearningRate::RobbinsMonro`].
    pub learning_rate: LearningRate,
    /// ε-greedy exploration schedule.
    pub exploration: Exploration,
    /// Where each episode starts.
    pub start: StartState,
    /// Initial estimate Q̂^0(s, a) for every pair (and every t).
    pub initial_q: f64,
    /// Episodes averaged into one learning-curve point.
    pub curve_every: usize,
    /// Run seed; the whole run is a pure function of the config.
    pub seed: u64,
}

/// What [`q_learning`] learned on a discounted model.
#[derive(Debug, Clone, PartialEq)]
pub struct QLearning {
    /// Q̂(s, a), state-major (`q[s * n_actions + a]`).
    pub q: Vec<f64>,
    /// Visit(s, a), state-major.
    pub visits: Vec<u64>,
    /// Mean discounted episode return per block of `curve_every` episodes.
    pub curve: Vec<CurvePoint>,
    /// Transitions sampled in total.
    pub env_steps: usize,
    /// Number of actions (row length of `q`).
    pub n_actions: usize,
}

/// What [`q_learning_finite_horizon`] learned: one table per decision time t = 0..T-1.
#[derive(Debug, Clone, PartialEq)]
pub struct FiniteHorizonQLearning {
    /// `q[t][s * n_actions + a]` = Q̂_t(s, a).
    pub q: Vec<Vec<f64>>,
    /// `visits[t][s * n_actions + a]` = Visit(s, a, t).
    pub visits: Vec<Vec<u64>>,
    /// Mean episode return (eq. (2.31)) per block of `curve_every` episodes.
    pub curve: Vec<CurvePoint>,
    /// Transitions sampled in total.
    pub env_steps: usize,
    /// Number of actions.
    pub n_actions: usize,
    /// The terminal reward r_T (V̂_T = r_T).
    pub terminal_reward: Vec<f64>,
}

impl QLearningConfig {
    fn check(&self, n_states: usize) -> Result<()> {
        if self.episodes == 0 {
            return Err(Error::InvalidConfig("q-learning needs at least 1 episode, got 0".into()));
        }
        if self.curve_every == 0 {
            return Err(Error::InvalidConfig("curve_every 0 must be at least 1".into()));
        }
        if !self.initial_q.is_finite() {
            return Err(Error::InvalidConfig(format!("initial_q {} is not finite", self.initial_q)));
        }
        self.learning_rate.check()?;
        self.exploration.check()?;
        self.start.check(n_states)
    }
}

impl QLearning {
    /// V̂(s) = max_a Q̂(s, a), eq. (2.22) without the time index.
    #[must_use]
    pub fn values(&self) -> ValueFunction {
        ValueFunction::new(self.q.chunks(self.n_actions).map(|row| row.iter().cloned().fold(f64::NEG_INFINITY, f64::max)).collect())
    }

    /// The greedy policy argmax_a Q̂(s, a) (lowest index among ties).
    #[must_use]
    pub fn policy(&self) -> Policy {
        Policy::new(self.q.chunks(self.n_actions).map(argmax).collect())
    }
}

impl FiniteHorizonQLearning {
    /// V̂_t(s) = max_a Q̂_t(s, a) for t = 0..T-1 (eq. (2.22)), and V̂_T = r_T: T + 1 entries.
    #[must_use]
    pub fn values(&self) -> Vec<ValueFunction> {
        let mut values: Vec<ValueFunction> = self
            .q
            .iter()
            .map(|q| ValueFunction::new(q.chunks(self.n_actions).map(|row| row.iter().cloned().fold(f64::NEG_INFINITY, f64::max)).collect()))
            .collect();
        values.push(ValueFunction::new(self.terminal_reward.clone()));
        values
    }

    /// The greedy decision rules π_t(s) = argmax_a Q̂_t(s, a), t = 0..T-1.
    #[must_use]
    pub fn policy(&self) -> Vec<Policy> {
        self.q.iter().map(|q| Policy::new(q.chunks(self.n_actions).map(argmax).collect())).collect()
    }
}

/// Discounted Q-learning, thesis §2.3.1: after each sampled transition (s_n, a_n, r_n, s_{n+1}),
/// `Q̂(s_n, a_n) += α_n f(Q̂^n)` (eq. (2.25)) with the error
/// `f(Q̂^n) = r_n + γ max_a Q̂(s_{n+1}, a) - Q̂^n(s_n, a_n)` (eq. (2.28)) and
/// α_n from `config.learning_rate` (eq. (2.26) for [`LearningRate::RobbinsMonro`]).
pub fn q_learning(mdp: &DiscountedMdp, config: &QLearningConfig) -> Result<QLearning> {
    let (n_states, n_actions) = (mdp.n_states(), mdp.n_actions());
    config.check(n_states)?;
    if config.episode_length == 0 {
        return Err(Error::InvalidConfig("episode_length 0 must be at least 1".into()));
    }
    let gamma = mdp.discount();
    let mut rng = run_rng(config.seed, 0);
    let mut q = vec![config.initial_q; n_states * n_actions];
    let mut visits = vec![0u64; n_states * n_actions];
    let mut curve = CurveRecorder::new(config.curve_every);
    let mut env_steps = 0;
    for episode in 0..config.episodes {
        let epsilon = config.exploration.epsilon(episode, config.episodes);
        let mut state = config.start.sample(n_states, &mut rng);
        let (mut episode_return, mut weight) = (0.0, 1.0);
        for _ in 0..config.episode_length {
            let action = epsilon_greedy(&q[state * n_actions..(state + 1) * n_actions], epsilon, &mut rng);
            let (next, reward) = mdp.sample_step(state, action, &mut rng);
            let pair = state * n_actions + action;
            visits[pair] += 1;
            let best_next = q[next * n_actions..(next + 1) * n_actions].iter().cloned().fold(f64::NEG_INFINITY, f64::max);
            let error = reward + gamma * best_next - q[pair];
            q[pair] += config.learning_rate.rate(visits[pair]) * error;
            episode_return += weight * reward;
            weight *= gamma;
            state = next;
            env_steps += 1;
        }
        curve.record(episode + 1, env_steps, episode_return);
    }
    curve.flush(config.episodes, env_steps);
    Ok(QLearning { q, visits, curve: curve.points, env_steps, n_actions })
}

/// Time-indexed Q-learning for a finite horizon T, thesis eqs. (2.22)-(2.25): one table Q̂_t per
/// decision time; after the transition (s_t, a_t, r_t, s_{t+1}) of an episode,
/// `Q̂_t(s_t, a_t) += α_n f(Q̂_t^n)` with
/// `f(Q̂_t^n) = r_t + max_a Q̂_{t+1}(s_{t+1}, a) - Q̂_t^n(s_t, a_t)` (eq. (2.24)), where
/// `max_a Q̂_T(s, a)` is the terminal reward r_T(s), and α_n = α / Visit(s, a, t) (eq. (2.26)).
///
/// Deviation: eq. (2.24) prints `max_a Q̂_t(s_{n+1}, a)`; the successor's value belongs to time
/// t + 1, as eq. (2.23) defines Q_t from V_{t+1}, so that is what is used.
pub fn q_learning_finite_horizon(mdp: &FiniteHorizonMdp, config: &QLearningConfig) -> Result<FiniteHorizonQLearning> {
    let (n_states, n_actions, horizon) = (mdp.n_states(), mdp.n_actions(), mdp.horizon());
    config.check(n_states)?;
    let mut rng = run_rng(config.seed, 0);
    let mut q = vec![vec![config.initial_q; n_states * n_actions]; horizon];
    let mut visits = vec![vec![0u64; n_states * n_actions]; horizon];
    let mut curve = CurveRecorder::new(config.curve_every);
    let mut env_steps = 0;
    for episode in 0..config.episodes {
        let epsilon = config.exploration.epsilon(episode, config.episodes);
        let mut state = config.start.sample(n_states, &mut rng);
        let mut episode_return = 0.0;
        for t in 0..horizon {
            let action = epsilon_greedy(&q[t][state * n_actions..(state + 1) * n_actions], epsilon, &mut rng);
            let (next, reward) = mdp.sample_step(state, action, t, &mut rng);
            let future = if t + 1 == horizon {
                mdp.terminal_reward(next)
            } else {
                q[t + 1][next * n_actions..(next + 1) * n_actions].iter().cloned().fold(f64::NEG_INFINITY, f64::max)
            };
            let pair = state * n_actions + action;
            visits[t][pair] += 1;
            let error = reward + future - q[t][pair];
            q[t][pair] += config.learning_rate.rate(visits[t][pair]) * error;
            episode_return += reward;
            state = next;
            env_steps += 1;
        }
        episode_return += mdp.terminal_reward(state);
        curve.record(episode + 1, env_steps, episode_return);
    }
    curve.flush(config.episodes, env_steps);
    Ok(FiniteHorizonQLearning { q, visits, curve: curve.points, env_steps, n_actions, terminal_reward: mdp.terminal_rewards().to_vec() })
}

/// With probability ε a uniform action, else the greedy one of `row` (lowest index among ties).
fn epsilon_greedy(row: &[f64], epsilon: f64, rng: &mut impl RngExt) -> usize {
    if epsilon > 0.0 && rng.random::<f64>() < epsilon { rng.random_range(0..row.len()) } else { argmax(row) }
}
