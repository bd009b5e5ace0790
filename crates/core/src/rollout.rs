//! Rolling out a policy for one episode, and classifying how the episode ended.

use crate::env::{Action, Env, Info, InfoValue};
use crate::error::Result;

/// How a goal-oriented episode ended (thesis §3.2.1: success is reaching the goal set).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Outcome {
    /// Terminated in a goal state.
    Success,
    /// Terminated in a failure state (a crash, an infeasible process).
    Failure,
    /// Truncated by the time limit.
    Timeout,
}

impl Outcome {
    /// The label environments put in `info["outcome"]`.
    #[must_use]
    pub fn label(self) -> &'static str {
        match self {
            Outcome::Success => "success",
            Outcome::Failure => "failure",
            Outcome::Timeout => "timeout",
        }
    }

    /// Reads `info["outcome"]` ("success", "failure"/"crash", "timeout").
    #[must_use]
    pub fn from_info(info: &Info) -> Option<Outcome> {
        match info.get("outcome")? {
            InfoValue::Text(s) => match s.as_str() {
                "success" => Some(Outcome::Success),
                "failure" | "crash" => Some(Outcome::Failure),
                "timeout" => Some(Outcome::Timeout),
                _ => None,
            },
            _ => None,
        }
    }
}

/// Summary of one rolled-out episode.
#[derive(Debug, Clone, PartialEq)]
pub struct Episode {
    /// Undiscounted sum of rewards.
    pub episodic_return: f64,
    /// Number of steps.
    pub length: u64,
    /// How it ended: from `info["outcome"]` when the env reports one, else `Timeout` when
    /// truncated and `Success` when terminated with positive final reward, `Failure` otherwise.
    pub outcome: Outcome,
    /// The final step's info.
    pub final_info: Info,
}

/// Runs `policy` from `reset(seed)` until the episode ends or `max_steps` steps have passed.
pub fn rollout<E, P>(env: &mut E, seed: Option<u64>, max_steps: u64, mut policy: P) -> Result<Episode>
where
    E: Env + ?Sized,
    P: FnMut(&[f32]) -> Action,
{
    let (mut obs, _) = env.reset(seed)?;
    let mut episodic_return = 0.0;
    let mut length = 0;
    loop {
        let action = policy(&obs);
        let (next, reward, terminated, truncated, info) = env.step(&action)?;
        episodic_return += reward;
        length += 1;
        obs = next;
        if terminated || truncated || length >= max_steps {
            let outcome = Outcome::from_info(&info).unwrap_or(if terminated {
                if reward > 0.0 { Outcome::Success } else { Outcome::Failure }
            } else {
                Outcome::Timeout
            });
            return Ok(Episode { episodic_return, length, outcome, final_info: info });
        }
    }
}
