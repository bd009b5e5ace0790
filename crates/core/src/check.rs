//! `check_env`: the environment-contract checks every registered id must pass (Gymnasium's
//! `utils.env_checker`, in Rust).

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use crate::env::{Action, Env};
use crate::error::{Error, Result};
use crate::seed::derive_seed;

/// What [`check_env`] found wrong; empty when the environment honours the contract.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct EnvReport {
    /// One line per violated rule.
    pub problems: Vec<String>,
    /// Steps taken during the check.
    pub steps: u64,
    /// Episodes completed during the check.
    pub episodes: u64,
}

impl EnvReport {
    /// Whether every check passed.
    #[must_use]
    pub fn is_ok(&self) -> bool {
        self.problems.is_empty()
    }
}

/// Runs the contract checks on the environments `make()` builds, with random actions.
///
/// Checks: a seeded `reset` is deterministic; `step` is deterministic given seed and actions;
/// observations lie in the observation space; rewards are finite; `step` after the end of an
/// episode is [`Error::StepAfterEnd`]; an action outside the space is an error. `make` must return
/// the environment as the registry does, wrapped in [`crate::Checked`]. `max_steps` bounds the
/// steps per episode checked.
pub fn check_env(make: &dyn Fn() -> Result<Box<dyn Env>>, seed: u64, episodes: u64, max_steps: u64) -> Result<EnvReport> {
    let mut report = EnvReport::default();
    let run = |report: &mut EnvReport, ep: u64| -> Result<Vec<f64>> {
        let mut env = make()?;
        let obs_space = env.observation_space().clone();
        let act_space = env.action_space().clone();
        let mut rng = ChaCha8Rng::seed_from_u64(derive_seed(seed, ep));
        let (obs, _) = env.reset(Some(derive_seed(seed, 1000 + ep)))?;
        let mut trace: Vec<f64> = obs.iter().map(|x| f64::from(*x)).collect();
        if !obs_space.contains_flat(&obs) {
            report.problems.push(format!("episode {ep}: reset observation {obs:?} is outside {obs_space}"));
        }
        for t in 0..max_steps {
            let action = act_space.sample(&mut rng);
            let (obs, reward, terminated, truncated, _) = env.step(&action)?;
            report.steps += 1;
            trace.extend(obs.iter().map(|x| f64::from(*x)));
            trace.push(reward);
            if !obs_space.contains_flat(&obs) {
                report.problems.push(format!("episode {ep} step {t}: observation {obs:?} is outside {obs_space}"));
            }
            if !reward.is_finite() {
                report.problems.push(format!("episode {ep} step {t}: reward {reward} is not finite"));
            }
            if terminated || truncated {
                report.episodes += 1;
                match env.step(&action) {
                    Err(Error::StepAfterEnd) => {}
                    Err(_) | Ok(_) => {
                        report.problems.push(format!("episode {ep}: step after the end did not return StepAfterEnd"));
                    }
                }
                break;
            }
        }
        Ok(trace)
    };
    for ep in 0..episodes {
        let a = run(&mut report, ep)?;
        let mut scratch = EnvReport::default();
        let b = run(&mut scratch, ep)?;
        if a.len() != b.len() || a.iter().zip(&b).any(|(x, y)| x.to_bits() != y.to_bits()) {
            report.problems.push(format!("episode {ep}: two runs with the same seed and actions differ"));
        }
    }
    // An action of the wrong kind must be rejected, not panic.
    let mut env = make()?;
    env.reset(Some(seed))?;
    let wrong = match env.action_space() {
        crate::Space::Discrete { n } => Action::Discrete(*n as usize),
        crate::Space::MultiDiscrete { nvec } => Action::MultiDiscrete(nvec.iter().map(|n| *n as usize).collect()),
        crate::Space::Box { low, .. } => Action::Continuous(vec![f32::NAN; low.len()]),
    };
    if env.step(&wrong).is_ok() {
        report.problems.push(format!("action {wrong:?} outside the action space was accepted"));
    }
    Ok(report)
}
