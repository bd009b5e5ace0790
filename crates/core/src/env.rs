//! The single-environment contract, with Gymnasium 1.x semantics.

use crate::error::{Error, Result};
use crate::space::Space;

/// One action of one environment.
#[derive(Debug, Clone, PartialEq)]
pub enum Action {
    /// An element of a [`Space::Discrete`].
    Discrete(usize),
    /// An element of a [`Space::MultiDiscrete`].
    MultiDiscrete(Vec<usize>),
    /// An element of a [`Space::Box`].
    Continuous(Vec<f32>),
}

/// A value in an [`Info`] record.
#[derive(Debug, Clone, PartialEq)]
pub enum InfoValue {
    /// A boolean flag.
    Bool(bool),
    /// An integer count or index.
    Int(i64),
    /// A real number.
    Float(f64),
    /// A label, such as an episode outcome.
    Text(String),
    /// A vector, such as raw physical state.
    Vector(Vec<f64>),
}

/// Gymnasium's `info` dict: named diagnostic values that agents must not learn from.
///
/// An empty record does not allocate, so environments that report nothing pay nothing.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Info {
    entries: Vec<(&'static str, InfoValue)>,
}

impl Info {
    /// An empty record.
    #[must_use]
    pub fn new() -> Self {
        Info::default()
    }

    /// Sets `key` to `value`, replacing an earlier value.
    pub fn insert(&mut self, key: &'static str, value: InfoValue) {
        if let Some(slot) = self.entries.iter_mut().find(|(k, _)| *k == key) {
            slot.1 = value;
        } else {
            self.entries.push((key, value));
        }
    }

    /// Builder form of [`Info::insert`].
    #[must_use]
    pub fn with(mut self, key: &'static str, value: InfoValue) -> Self {
        self.insert(key, value);
        self
    }

    /// The value of `key`.
    #[must_use]
    pub fn get(&self, key: &str) -> Option<&InfoValue> {
        self.entries.iter().find(|(k, _)| *k == key).map(|(_, v)| v)
    }

    /// The value of `key` as a float, when it is a number.
    #[must_use]
    pub fn get_f64(&self, key: &str) -> Option<f64> {
        match self.get(key)? {
            InfoValue::Float(x) => Some(*x),
            InfoValue::Int(x) => Some(*x as f64),
            _ => None,
        }
    }

    /// All entries in insertion order.
    pub fn iter(&self) -> impl Iterator<Item = (&'static str, &InfoValue)> {
        self.entries.iter().map(|(k, v)| (*k, v))
    }

    /// Whether the record is empty.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }
}

/// What `step` returns besides the observation.
#[derive(Debug, Clone, PartialEq)]
pub struct StepResult {
    /// The reward of the transition.
    pub reward: f64,
    /// The MDP reached a terminal state: bootstrap with value 0.
    pub terminated: bool,
    /// The episode was cut off from outside the MDP (a time limit): bootstrap from V(s').
    pub truncated: bool,
    /// Diagnostics.
    pub info: Info,
}

/// One recorded transition of a rollout.
#[derive(Debug, Clone, PartialEq)]
pub struct Transition {
    /// Observation before the action.
    pub obs: Vec<f32>,
    /// The action taken.
    pub action: Action,
    /// Reward received.
    pub reward: f64,
    /// Observation after the action.
    pub next_obs: Vec<f32>,
    /// Whether the episode terminated.
    pub terminated: bool,
    /// Whether the episode was truncated.
    pub truncated: bool,
}

/// A reinforcement-learning environment with Gymnasium 1.x semantics and flat `f32` observations.
///
/// Implementors write the observation into a caller-provided buffer of length
/// `observation_space().flat_dim()` (so [`crate::VecEnv`] can step many environments into one
/// contiguous buffer); the provided [`Env::reset`] and [`Env::step`] return fresh vectors, as
/// Gymnasium's `check_env` requires of single environments.
///
/// Implementors must validate the action (for example with [`Space::check`]) and return an error
/// for one outside the space. Ordering rules (reset before step, no step after the end) and time
/// limits are enforced by the [`Checked`] wrapper that the registry puts around every environment.
pub trait Env: Send {
    /// The space observations are drawn from.
    fn observation_space(&self) -> &Space;

    /// The space actions must be drawn from.
    fn action_space(&self) -> &Space;

    /// Starts a new episode and writes its first observation into `obs`.
    ///
    /// `Some(seed)` re-seeds the environment's random stream; `None` continues it.
    fn reset_into(&mut self, seed: Option<u64>, obs: &mut [f32]) -> Result<Info>;

    /// Applies `action` and writes the next observation into `obs`.
    fn step_into(&mut self, action: &Action, obs: &mut [f32]) -> Result<StepResult>;

    /// Starts a new episode: `(observation, info)`.
    fn reset(&mut self, seed: Option<u64>) -> Result<(Vec<f32>, Info)> {
        let mut obs = vec![0.0; self.observation_space().flat_dim()];
        let info = self.reset_into(seed, &mut obs)?;
        Ok((obs, info))
    }

    /// Applies `action`: `(observation, reward, terminated, truncated, info)`.
    fn step(&mut self, action: &Action) -> Result<(Vec<f32>, f64, bool, bool, Info)> {
        let mut obs = vec![0.0; self.observation_space().flat_dim()];
        let res = self.step_into(action, &mut obs)?;
        Ok((obs, res.reward, res.terminated, res.truncated, res.info))
    }
}

impl<E: Env + ?Sized> Env for Box<E> {
    fn observation_space(&self) -> &Space {
        (**self).observation_space()
    }
    fn action_space(&self) -> &Space {
        (**self).action_space()
    }
    fn reset_into(&mut self, seed: Option<u64>, obs: &mut [f32]) -> Result<Info> {
        (**self).reset_into(seed, obs)
    }
    fn step_into(&mut self, action: &Action, obs: &mut [f32]) -> Result<StepResult> {
        (**self).step_into(action, obs)
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Phase {
    NeverReset,
    Running,
    Ended,
}

/// Gymnasium's `OrderEnforcing`, `PassiveEnvChecker` and `TimeLimit` in one wrapper.
///
/// - `step` before the first `reset` is [`Error::StepBeforeReset`];
/// - `step` after the episode ended is [`Error::StepAfterEnd`];
/// - an action outside the action space (including NaN components) is rejected before the
///   inner environment sees it;
/// - a buffer of the wrong length is [`Error::BufferLength`];
/// - after `max_episode_steps` steps the episode is truncated (unless it terminated);
/// - `reset` of an environment whose spaces fail [`Space::validate`] is [`Error::InvalidSpace`].
pub struct Checked<E> {
    inner: E,
    max_episode_steps: Option<u64>,
    elapsed: u64,
    phase: Phase,
}

impl<E: Env> Checked<E> {
    /// Wraps `inner`, truncating episodes after `max_episode_steps` steps when given.
    pub fn new(inner: E, max_episode_steps: Option<u64>) -> Self {
        Checked { inner, max_episode_steps, elapsed: 0, phase: Phase::NeverReset }
    }

    /// The wrapped environment (for raw physical state, plots and tests).
    pub fn inner(&self) -> &E {
        &self.inner
    }

    /// Steps taken in the current episode.
    #[must_use]
    pub fn elapsed_steps(&self) -> u64 {
        self.elapsed
    }
}

impl<E: Env> Env for Checked<E> {
    fn observation_space(&self) -> &Space {
        self.inner.observation_space()
    }

    fn action_space(&self) -> &Space {
        self.inner.action_space()
    }

    fn reset_into(&mut self, seed: Option<u64>, obs: &mut [f32]) -> Result<Info> {
        validate_spaces(&self.inner)?;
        let expected = self.inner.observation_space().flat_dim();
        if obs.len() != expected {
            return Err(Error::BufferLength { expected, got: obs.len() });
        }
        let info = self.inner.reset_into(seed, obs)?;
        self.elapsed = 0;
        self.phase = Phase::Running;
        Ok(info)
    }

    fn step_into(&mut self, action: &Action, obs: &mut [f32]) -> Result<StepResult> {
        match self.phase {
            Phase::NeverReset => return Err(Error::StepBeforeReset),
            Phase::Ended => return Err(Error::StepAfterEnd),
            Phase::Running => {}
        }
        let expected = self.inner.observation_space().flat_dim();
        if obs.len() != expected {
            return Err(Error::BufferLength { expected, got: obs.len() });
        }
        self.inner.action_space().check(action)?;
        let mut res = self.inner.step_into(action, obs)?;
        self.elapsed += 1;
        if let Some(limit) = self.max_episode_steps
            && self.elapsed >= limit
            && !res.terminated
        {
            res.truncated = true;
        }
        if res.terminated || res.truncated {
            self.phase = Phase::Ended;
        }
        Ok(res)
    }
}

/// Checks that both spaces of `env` are non-empty sets ([`Space::validate`]), naming which one is not.
pub(crate) fn validate_spaces(env: &(impl Env + ?Sized)) -> Result<()> {
    for (what, space) in [("observation", env.observation_space()), ("action", env.action_space())] {
        space.validate().map_err(|e| match e {
            Error::InvalidSpace(message) => Error::InvalidSpace(format!("{what} space {space}: {message}")),
            other => other,
        })?;
    }
    Ok(())
}
