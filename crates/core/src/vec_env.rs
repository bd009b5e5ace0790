//! N environments stepped in parallel into one contiguous buffer (EnvPool/PufferLib layout).

use rayon::prelude::*;

use crate::env::{Action, Env, Info};
use crate::error::{Error, Result};
use crate::seed::derive_seed;
use crate::space::Space;

/// When a finished sub-environment is reset, as in Gymnasium's `AutoresetMode`.
///
/// With `obs_t` the observation returned by call t for one sub-environment whose episode ends at
/// call 2:
///
/// | call | NextStep returns | SameStep returns |
/// |------|------------------|------------------|
/// | 1 `step(a1)` | `obs_1`, `r_1` | `obs_1`, `r_1` |
/// | 2 `step(a2)` (episode ends) | `obs_2` (last), `r_2`, done | `reset_obs`, `r_2`, done; `final_obs` = `obs_2` |
/// | 3 `step(a3)` | `reset_obs`, reward 0, not done; `a3` ignored | `obs` after `a3` |
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AutoresetMode {
    /// Gymnasium 1.x default (and EnvPool's): reset on the step after the episode ended; that
    /// step ignores its action and returns the reset observation with reward 0.
    NextStep,
    /// Stable-Baselines3's convention: reset within the ending step; the last observation of the
    /// ended episode is kept in [`VecEnv::final_observations`].
    SameStep,
}

/// A batch of environments with one preallocated set of output buffers.
///
/// Buffer layout (leading dimension `num_envs`, row `i` written only by environment `i`):
///
/// - `observations`: `num_envs x obs_dim` `f32`, row-major;
/// - `rewards`: `num_envs` `f64`; `terminated`, `truncated`: `num_envs` `bool`;
/// - `final_observations` (same-step mode): the ended episode's last observation, valid in rows
///   whose `terminated || truncated` is set;
/// - `infos`: one [`Info`] per environment.
///
/// Seeding: `reset(Some(seed))` resets environment `i` with [`derive_seed`]`(seed, i)`; later
/// autoresets continue each environment's own stream. Results are therefore identical for any
/// number of rayon threads.
pub struct VecEnv {
    envs: Vec<Box<dyn Env>>,
    mode: AutoresetMode,
    obs_dim: usize,
    observations: Vec<f32>,
    final_observations: Vec<f32>,
    rewards: Vec<f64>,
    terminated: Vec<bool>,
    truncated: Vec<bool>,
    infos: Vec<Info>,
    needs_reset: Vec<bool>,
    /// Fewest sub-environments one rayon task steps (see [`VecEnv::with_min_envs_per_task`]).
    min_envs_per_task: usize,
}

impl VecEnv {
    /// Batches `envs`, which must share their observation and action spaces.
    pub fn new(envs: Vec<Box<dyn Env>>, mode: AutoresetMode) -> Result<Self> {
        let Some(first) = envs.first() else {
            return Err(Error::InvalidSpace("a VecEnv needs at least one environment".into()));
        };
        let obs_space = first.observation_space().clone();
        let act_space = first.action_space().clone();
        for (index, env) in envs.iter().enumerate().skip(1) {
            if *env.observation_space() != obs_space {
                return Err(Error::MismatchedSpaces { index, what: "observation" });
            }
            if *env.action_space() != act_space {
                return Err(Error::MismatchedSpaces { index, what: "action" });
            }
        }
        let n = envs.len();
        let obs_dim = obs_space.flat_dim();
        Ok(VecEnv {
            envs,
            mode,
            obs_dim,
            observations: vec![0.0; n * obs_dim],
            final_observations: vec![0.0; n * obs_dim],
            rewards: vec![0.0; n],
            terminated: vec![false; n],
            truncated: vec![false; n],
            infos: vec![Info::new(); n],
            needs_reset: vec![true; n],
            min_envs_per_task: 1,
        })
    }

    /// Steps at least `k` sub-environments per rayon task (default 1: every environment may run
    /// on its own thread).
    ///
    /// Waking rayon's idle threads costs about 10 us per step call, more than a whole step of a
    /// microsecond-scale environment: with `k` at least `num_envs / 2` a batch runs on the calling
    /// thread alone. Results do not depend on `k` (each environment owns its row and its RNG).
    /// Measured in `cargo bench -p gomdp-chem --bench rxn` (`vec-step`, docs/chem.md).
    #[must_use]
    pub fn with_min_envs_per_task(mut self, k: usize) -> Self {
        self.min_envs_per_task = k.max(1);
        self
    }

    /// Number of sub-environments.
    #[must_use]
    pub fn num_envs(&self) -> usize {
        self.envs.len()
    }

    /// The observation space of one sub-environment.
    #[must_use]
    pub fn single_observation_space(&self) -> &Space {
        self.envs[0].observation_space()
    }

    /// The action space of one sub-environment.
    #[must_use]
    pub fn single_action_space(&self) -> &Space {
        self.envs[0].action_space()
    }

    /// The autoreset mode chosen at construction.
    #[must_use]
    pub fn autoreset_mode(&self) -> AutoresetMode {
        self.mode
    }

    /// Resets every sub-environment; environment `i` gets seed `derive_seed(seed, i)`.
    pub fn reset(&mut self, seed: Option<u64>) -> Result<&[f32]> {
        let seeds: Vec<Option<u64>> = (0..self.envs.len()).map(|i| seed.map(|s| derive_seed(s, i as u64))).collect();
        self.reset_with_seeds(&seeds)
    }

    /// Resets every sub-environment, environment `i` with `seeds[i]` (`None` continues its stream).
    ///
    /// For callers with their own seeding scheme, such as Gymnasium's `SyncVectorEnv`, which
    /// seeds environment `i` with `seed + i`.
    pub fn reset_with_seeds(&mut self, seeds: &[Option<u64>]) -> Result<&[f32]> {
        let n = self.envs.len();
        if seeds.len() != n {
            return Err(Error::BatchLength { expected: n, got: seeds.len() });
        }
        let dim = self.obs_dim;
        let results: Vec<Result<Info>> = self
            .envs
            .par_iter_mut()
            .zip(self.observations.par_chunks_mut(dim.max(1)))
            .zip(seeds.par_iter())
            .with_min_len(self.min_envs_per_task)
            .map(|((env, obs), seed)| env.reset_into(*seed, &mut obs[..dim]))
            .collect();
        for (i, r) in results.into_iter().enumerate() {
            self.infos[i] = r?;
        }
        self.rewards.fill(0.0);
        self.terminated.fill(false);
        self.truncated.fill(false);
        self.needs_reset.fill(false);
        Ok(&self.observations)
    }

    /// Steps every sub-environment with its action; returns the first error by environment index.
    pub fn step(&mut self, actions: &[Action]) -> Result<()> {
        let n = self.envs.len();
        if actions.len() != n {
            return Err(Error::BatchLength { expected: n, got: actions.len() });
        }
        let dim = self.obs_dim;
        let mode = self.mode;
        let errors: Vec<Option<Error>> = self
            .envs
            .par_iter_mut()
            .zip(self.observations.par_chunks_mut(dim.max(1)))
            .zip(self.final_observations.par_chunks_mut(dim.max(1)))
            .zip(self.rewards.par_iter_mut())
            .zip(self.terminated.par_iter_mut())
            .zip(self.truncated.par_iter_mut())
            .zip(self.infos.par_iter_mut())
            .zip(self.needs_reset.par_iter_mut())
            .zip(actions.par_iter())
            .with_min_len(self.min_envs_per_task)
            .map(|((((((((env, obs), final_obs), reward), term), trunc), info), needs_reset), action)| {
                let obs = &mut obs[..dim];
                let mut run = || -> Result<()> {
                    if *needs_reset {
                        // NextStep mode: this step only resets; the action is ignored.
                        *info = env.reset_into(None, obs)?;
                        *reward = 0.0;
                        *term = false;
                        *trunc = false;
                        *needs_reset = false;
                        return Ok(());
                    }
                    let res = env.step_into(action, obs)?;
                    *reward = res.reward;
                    *term = res.terminated;
                    *trunc = res.truncated;
                    *info = res.info;
                    if res.terminated || res.truncated {
                        match mode {
                            AutoresetMode::NextStep => *needs_reset = true,
                            AutoresetMode::SameStep => {
                                final_obs[..dim].copy_from_slice(obs);
                                let reset_info = env.reset_into(None, obs)?;
                                for (k, v) in reset_info.iter() {
                                    info.insert(k, v.clone());
                                }
                            }
                        }
                    }
                    Ok(())
                };
                run().err()
            })
            .collect();
        match errors.into_iter().flatten().next() {
            Some(e) => Err(e),
            None => Ok(()),
        }
    }

    /// Observations, `num_envs x obs_dim`, row-major.
    #[must_use]
    pub fn observations(&self) -> &[f32] {
        &self.observations
    }

    /// Last observations of episodes that ended in the latest step (same-step mode).
    #[must_use]
    pub fn final_observations(&self) -> &[f32] {
        &self.final_observations
    }

    /// Rewards of the latest step.
    #[must_use]
    pub fn rewards(&self) -> &[f64] {
        &self.rewards
    }

    /// Termination flags of the latest step.
    #[must_use]
    pub fn terminated(&self) -> &[bool] {
        &self.terminated
    }

    /// Truncation flags of the latest step.
    #[must_use]
    pub fn truncated(&self) -> &[bool] {
        &self.truncated
    }

    /// Infos of the latest step.
    #[must_use]
    pub fn infos(&self) -> &[Info] {
        &self.infos
    }

    /// The sub-environments (for raw state and plots).
    pub fn envs(&self) -> &[Box<dyn Env>] {
        &self.envs
    }
}
