//! [`PomdpEnv`]: a POMDP model run as a [`gomdp_core::Env`], so agents can be trained on it.

use rand::RngExt;

use gomdp_core::{Action, Env, EnvRng, Info, InfoValue, Space, StepResult};

use crate::error::Result;
use crate::pomdp::belief::Belief;
use crate::pomdp::format::Pomdp;
use crate::pomdp::model::PomdpStage;
use crate::sparse::SparseMatrix;

/// What the agent sees.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ObservationMode {
    /// The one-hot encoding of the last observation `o_t` (length `O`; all zeros right after
    /// reset, since the model emits its first observation after the first action, eq. (2.36)).
    OneHot,
    /// The belief `ρ_t` computed by the HMM filter of eq. (2.41) (length `S`), starting at `ρ_0`.
    Belief,
}

/// A POMDP as an environment.
///
/// # Description
/// Runs the controlled HMM of thesis §2.4: a hidden state `s_0 ~ ρ_0`, then each step
/// `s_{t+1} ~ P(s_t, · | a_t, t)` and `o_{t+1} ~ B(s_{t+1}, · | a_t, t)`.
///
/// # Action Space
/// `Discrete(A)`: the model's actions.
///
/// # Observation Space
/// `Box([0, 1]^O)` (one-hot observation) or `Box([0, 1]^S)` (belief), see [`ObservationMode`].
///
/// # Rewards
/// `r(s_t, a_t, t)` (the expected reward over `s_{t+1}`, as stored), plus `r_T(s_T)` on the last
/// step of a finite-horizon model.
///
/// # Starting State
/// `s_0 ~ ρ_0`.
///
/// # Episode End
/// 1. Termination: a finite-horizon model reached `t = T`.
/// 2. Truncation: none here; discounted models run until a time limit ([`gomdp_core::Checked`]).
///
/// # Arguments
/// The model and an [`ObservationMode`].
///
/// # Vectorized
/// Any number of copies in a [`gomdp_core::VecEnv`].
///
/// # Version History
/// v0: initial release.
pub struct PomdpEnv {
    model: Pomdp,
    mode: ObservationMode,
    observation_space: Space,
    action_space: Space,
    rng: EnvRng,
    state: usize,
    belief: Belief,
    t: usize,
}

impl PomdpEnv {
    /// Wraps `model`.
    pub fn new(model: Pomdp, mode: ObservationMode) -> Result<Self> {
        let labels = model.labels();
        let dim = match mode {
            ObservationMode::OneHot => labels.observations.len(),
            ObservationMode::Belief => labels.states.len(),
        };
        let observation_space = Space::uniform_box(dim, 0.0, 1.0)?;
        let action_space = Space::Discrete { n: labels.actions.len() as u64 };
        let belief = Belief::new(model.initial_belief().to_vec())?;
        Ok(PomdpEnv {
            model,
            mode,
            observation_space,
            action_space,
            rng: EnvRng::default(),
            state: 0,
            belief,
            t: 0,
        })
    }

    /// The hidden state (for tests and plots; agents must not read it).
    #[must_use]
    pub fn state(&self) -> usize {
        self.state
    }

    /// The current belief `ρ_t`.
    #[must_use]
    pub fn belief(&self) -> &Belief {
        &self.belief
    }

    /// The epoch `t`.
    #[must_use]
    pub fn epoch(&self) -> usize {
        self.t
    }

    fn stage(&self) -> &PomdpStage {
        match &self.model {
            Pomdp::Discounted(m) => m.stage(),
            Pomdp::FiniteHorizon(m) => m.stage(self.t),
        }
    }
}

fn sample_row(m: &SparseMatrix, row: usize, u: f64) -> usize {
    let (cols, vals) = m.row(row);
    let mut acc = 0.0;
    for (c, p) in cols.iter().zip(vals) {
        acc += p;
        if u < acc {
            return *c as usize;
        }
    }
    // Rounding left u above the row sum: take the last column with positive mass.
    cols.iter().zip(vals).rev().find(|(_, p)| **p > 0.0).map_or(0, |(c, _)| *c as usize)
}

fn sample_vec(p: &[f64], u: f64) -> usize {
    let mut acc = 0.0;
    for (i, x) in p.iter().enumerate() {
        acc += x;
        if u < acc {
            return i;
        }
    }
    p.iter().rposition(|x| *x > 0.0).unwrap_or(0)
}

impl Env for PomdpEnv {
    fn observation_space(&self) -> &Space {
        &self.observation_space
    }

    fn action_space(&self) -> &Space {
        &self.action_space
    }

    fn reset_into(&mut self, seed: Option<u64>, obs: &mut [f32]) -> gomdp_core::Result<Info> {
        self.rng.reseed(seed);
        self.t = 0;
        let b0 = self.model.initial_belief().to_vec();
        let u: f64 = self.rng.rng().random();
        self.state = sample_vec(&b0, u);
        self.belief = Belief::new(b0).map_err(|e| gomdp_core::Error::Env(e.to_string()))?;
        match self.mode {
            ObservationMode::OneHot => obs.iter_mut().for_each(|x| *x = 0.0),
            ObservationMode::Belief => obs.iter_mut().zip(self.belief.as_slice()).for_each(|(x, p)| *x = *p as f32),
        }
        Ok(Info::new().with("state", InfoValue::Int(self.state as i64)))
    }

    fn step_into(&mut self, action: &Action, obs: &mut [f32]) -> gomdp_core::Result<StepResult> {
        let a = self.action_space.check_discrete(action)?;
        let horizon = self.model.as_finite_horizon().map(|m| m.horizon());
        if horizon.is_some_and(|h| self.t >= h) {
            return Err(gomdp_core::Error::StepAfterEnd);
        }
        let (u1, u2): (f64, f64) = (self.rng.rng().random(), self.rng.rng().random());
        let stage = self.stage();
        let mut reward = stage.reward(a)[self.state];
        let next = sample_row(stage.transition(a), self.state, u1);
        let o = sample_row(stage.observation(a), next, u2);
        let (belief, _) =
            self.belief.update(stage, a, o).map_err(|e| gomdp_core::Error::Env(e.to_string()))?;
        self.belief = belief;
        self.state = next;
        self.t += 1;
        let terminated = horizon.is_some_and(|h| self.t >= h);
        if terminated && let Some(m) = self.model.as_finite_horizon() {
            reward += m.terminal_reward()[next];
        }
        match self.mode {
            ObservationMode::OneHot => {
                obs.iter_mut().for_each(|x| *x = 0.0);
                obs[o] = 1.0;
            }
            ObservationMode::Belief => obs.iter_mut().zip(self.belief.as_slice()).for_each(|(x, p)| *x = *p as f32),
        }
        let info = Info::new()
            .with("state", InfoValue::Int(next as i64))
            .with("observation", InfoValue::Int(o as i64));
        Ok(StepResult { reward, terminated, truncated: false, info })
    }
}
