//! Tabular reinforcement learning of thesis §2.3: Q-learning and REINFORCE on tabular models.
//!
//! The learners never read the transition probabilities: they only draw transitions through the
//! models' `sample_step`, as an agent that does not know the MDP would (thesis §2.3: "RL focuses
//! on learning-based algorithms for estimating the optimal policy when these parameters are not
//! known"). The exact solvers of this crate then serve as the ground truth to test them against.
//!
//! - [`q_learning`]: discounted Q-learning, error function eq. (2.28), update eq. (2.25).
//! - [`q_learning_finite_horizon`]: time-indexed Q-learning, eqs. (2.22)-(2.25).
//! - Both use the Robbins-Monro rate α / Visit(s, a[, t]) of eq. (2.26) (or a constant or
//!   polynomial rate, [`LearningRate`]) and ε-greedy exploration ([`Exploration`]).
//! - [`reinforce`] and [`reinforce_finite_horizon`]: REINFORCE with a tabular softmax policy,
//!   eqs. (2.30)-(2.34).
//!
//! Every learner takes one config struct whose `seed` fixes the whole run (one ChaCha8 stream
//! derived with [`gomdp_core::derive_seed`]), and returns a learning curve of [`CurvePoint`]s
//! (CleanRL's `charts/episodic_return`, averaged over blocks of episodes).

mod q_learning;
mod reinforce;

use rand::{Rng, RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::error::{Error, Result};

pub use q_learning::{FiniteHorizonQLearning, QLearning, QLearningConfig, q_learning, q_learning_finite_horizon};
pub use reinforce::{
    Baseline, FiniteHorizonReinforce, Reinforce, ReinforceConfig, SoftmaxPolicy, TimeIndexedSoftmaxPolicy, reinforce, reinforce_finite_horizon,
};

/// Step size α_n of the update eq. (2.25) for the n-th visit of a state-action pair.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum LearningRate {
    /// α_n = `alpha` / Visit(s, a[, t]), the Robbins-Monro rate of thesis eq. (2.26).
    RobbinsMonro {
        /// Initial rate α > 0.
        alpha: f64,
    },
    /// α_n = `alpha` / Visit^`exponent`, exponent in (1/2, 1]: also satisfies the Robbins-Monro
    /// conditions and converges much faster than eq. (2.26) when γ is close to 1
    /// (Even-Dar and Mansour 2003).
    ///
    /// Deviation: not in the thesis, which gives only eq. (2.26).
    Polynomial {
        /// Initial rate α > 0.
        alpha: f64,
        /// Exponent ω in (1/2, 1]; ω = 1 is eq. (2.26).
        exponent: f64,
    },
    /// A fixed α in (0, 1] (thesis §2.3.1: "the learning rate can be fixed").
    Constant {
        /// The rate α.
        alpha: f64,
    },
}

/// ε-greedy exploration: with probability ε a uniformly random action, else the greedy one
/// (lowest index among ties). ε decays linearly from `start` to `end` over the first
/// `decay_fraction` of the episodes and stays at `end` afterwards.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Exploration {
    /// ε at the first episode, in [0, 1].
    pub start: f64,
    /// ε after the decay, in [0, 1].
    pub end: f64,
    /// Fraction of the episodes over which ε decays, in [0, 1] (0: constant `end`).
    pub decay_fraction: f64,
}

/// Where each episode starts.
#[derive(Debug, Clone, PartialEq)]
pub enum StartState {
    /// A uniformly random state ("exploring starts"), so every state gets visited.
    Uniform,
    /// Always this state.
    Fixed(usize),
    /// Drawn from this distribution over states (one probability per state, summing to 1).
    Distribution(Vec<f64>),
}

/// One point of a learning curve: the mean return of the episodes since the previous point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CurvePoint {
    /// Episodes completed so far.
    pub episode: usize,
    /// Environment steps (sampled transitions) so far.
    pub env_steps: usize,
    /// Mean return of the episodes in this block (CleanRL's `charts/episodic_return`):
    /// discounted from the start state for discounted models, eq. (2.32) truncated at the
    /// episode length; eq. (2.31) for finite horizons.
    pub mean_return: f64,
}

impl Exploration {
    /// ε for episode `episode` of `episodes`.
    #[must_use]
    pub fn epsilon(&self, episode: usize, episodes: usize) -> f64 {
        let decay_episodes = self.decay_fraction * episodes as f64;
        if decay_episodes <= 0.0 || episode as f64 >= decay_episodes {
            return self.end;
        }
        self.start + (self.end - self.start) * episode as f64 / decay_episodes
    }

    fn check(&self) -> Result<()> {
        for (name, value) in [("start", self.start), ("end", self.end), ("decay_fraction", self.decay_fraction)] {
            if !(0.0..=1.0).contains(&value) {
                return Err(Error::InvalidConfig(format!("exploration {name} {value} outside [0, 1]")));
            }
        }
        Ok(())
    }
}

impl LearningRate {
    /// α_n for the `visits`-th visit (visits >= 1).
    #[must_use]
    pub fn rate(&self, visits: u64) -> f64 {
        let n = visits.max(1) as f64;
        match *self {
            LearningRate::RobbinsMonro { alpha } => alpha / n,
            LearningRate::Polynomial { alpha, exponent } => alpha / n.powf(exponent),
            LearningRate::Constant { alpha } => alpha,
        }
    }

    fn check(&self) -> Result<()> {
        let alpha = match *self {
            LearningRate::RobbinsMonro { alpha } | LearningRate::Polynomial { alpha, .. } => alpha,
            LearningRate::Constant { alpha } => {
                if !(alpha > 0.0 && alpha <= 1.0) {
                    return Err(Error::InvalidConfig(format!("constant learning rate {alpha} outside (0, 1]")));
                }
                alpha
            }
        };
        if !(alpha > 0.0 && alpha.is_finite()) {
            return Err(Error::InvalidConfig(format!("learning rate alpha {alpha} must be positive and finite")));
        }
        if let LearningRate::Polynomial { exponent, .. } = *self
            && !(exponent > 0.5 && exponent <= 1.0)
        {
            return Err(Error::InvalidConfig(format!("learning-rate exponent {exponent} outside (0.5, 1]")));
        }
        Ok(())
    }
}

impl StartState {
    fn check(&self, n_states: usize) -> Result<()> {
        match self {
            StartState::Uniform => Ok(()),
            StartState::Fixed(state) if *state < n_states => Ok(()),
            StartState::Fixed(state) => Err(Error::InvalidConfig(format!("start state {state} out of range 0..{n_states}"))),
            StartState::Distribution(p) => {
                if p.len() != n_states {
                    return Err(Error::InvalidConfig(format!("start distribution has {} entries for {n_states} states", p.len())));
                }
                if let Some((state, bad)) = p.iter().enumerate().find(|(_, x)| !(0.0..=1.0).contains(*x)) {
                    return Err(Error::InvalidConfig(format!("start probability {bad} of state {state} outside [0, 1]")));
                }
                let total: f64 = p.iter().sum();
                if (total - 1.0).abs() > 1e-9 {
                    return Err(Error::InvalidConfig(format!("start distribution sums to {total}, not 1")));
                }
                Ok(())
            }
        }
    }

    /// The start-state probabilities μ_0 (for exact evaluation of a learned policy).
    #[must_use]
    pub fn probabilities(&self, n_states: usize) -> Vec<f64> {
        match self {
            StartState::Uniform => vec![1.0 / n_states as f64; n_states],
            StartState::Fixed(state) => (0..n_states).map(|s| if s == *state { 1.0 } else { 0.0 }).collect(),
            StartState::Distribution(p) => p.clone(),
        }
    }

    fn sample(&self, n_states: usize, rng: &mut impl Rng) -> usize {
        match self {
            StartState::Uniform => rng.random_range(0..n_states),
            StartState::Fixed(state) => *state,
            StartState::Distribution(p) => sample_index(p, rng),
        }
    }
}

/// The run's random stream: one ChaCha8 generator seeded from `derive_seed(seed, stream)`.
fn run_rng(seed: u64, stream: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(gomdp_core::derive_seed(seed, stream))
}

/// An index drawn with probabilities `p` (summing to 1; rounding falls back to the last entry
/// with positive mass).
fn sample_index(p: &[f64], rng: &mut impl Rng) -> usize {
    let u: f64 = rng.random();
    let mut acc = 0.0;
    for (idx, prob) in p.iter().enumerate() {
        acc += prob;
        if u < acc {
            return idx;
        }
    }
    p.iter().rposition(|x| *x > 0.0).unwrap_or(0)
}

/// The lowest-index maximiser of `row`.
fn argmax(row: &[f64]) -> usize {
    let mut best = 0;
    for (idx, value) in row.iter().enumerate() {
        if *value > row[best] {
            best = idx;
        }
    }
    best
}

/// Averages returns over blocks of `every` episodes into curve points.
#[derive(Debug)]
struct CurveRecorder {
    every: usize,
    sum: f64,
    count: usize,
    points: Vec<CurvePoint>,
}

impl CurveRecorder {
    fn new(every: usize) -> Self {
        CurveRecorder { every: every.max(1), sum: 0.0, count: 0, points: Vec::new() }
    }

    fn record(&mut self, episode: usize, env_steps: usize, episode_return: f64) {
        self.sum += episode_return;
        self.count += 1;
        if self.count == self.every {
            self.flush(episode, env_steps);
        }
    }

    fn flush(&mut self, episode: usize, env_steps: usize) {
        if self.count > 0 {
            self.points.push(CurvePoint { episode, env_steps, mean_return: self.sum / self.count as f64 });
            self.sum = 0.0;
            self.count = 0;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn schedules_and_exploration() {
        assert_eq!(LearningRate::RobbinsMonro { alpha: 0.5 }.rate(4), 0.125);
        assert_eq!(LearningRate::Polynomial { alpha: 1.0, exponent: 0.5 + 0.25 }.rate(16), 0.125);
        assert_eq!(LearningRate::Constant { alpha: 0.1 }.rate(1000), 0.1);
        let e = Exploration { start: 1.0, end: 0.1, decay_fraction: 0.5 };
        assert_eq!(e.epsilon(0, 100), 1.0);
        assert!((e.epsilon(25, 100) - 0.55).abs() < 1e-12);
        assert_eq!(e.epsilon(50, 100), 0.1);
        assert_eq!(e.epsilon(99, 100), 0.1);
        assert!(LearningRate::Constant { alpha: 1.5 }.check().is_err());
        assert!(LearningRate::Polynomial { alpha: 1.0, exponent: 0.5 }.check().is_err());
        assert!(Exploration { start: 1.2, end: 0.0, decay_fraction: 0.0 }.check().is_err());
        assert_eq!(
            StartState::Distribution(vec![0.5, 0.4]).check(2).unwrap_err().to_string(),
            "invalid solver option: start distribution sums to 0.9, not 1"
        );
    }

    #[test]
    fn sampling_and_argmax() {
        let mut rng = run_rng(1, 0);
        let p = [0.2, 0.0, 0.8];
        let mut counts = [0usize; 3];
        for _ in 0..10_000 {
            counts[sample_index(&p, &mut rng)] += 1;
        }
        assert_eq!(counts[1], 0);
        assert!((counts[0] as f64 / 10_000.0 - 0.2).abs() < 0.02, "{counts:?}");
        assert_eq!(argmax(&[1.0, 3.0, 3.0, 2.0]), 1);
    }
}
