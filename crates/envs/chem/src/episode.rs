//! Running and replaying reaction-bench episodes with a record of every vessel, for the CLI, the
//! report's plots and debugging against the original (`gomdp chem run` / `replay`).

use gomdp_core::{Action, Env, EnvOptions, Info, Space, StepResult};
use serde::Serialize;

use crate::error::{Error, Result};
use crate::heuristics::ReactionPolicy;
use crate::reaction_bench::{ReactionBandit, ReactionBench};
use crate::register::reaction_env;
use crate::vessel::Vessel;

/// A reaction bench or its bandit form, built from a registered id with its vessels reachable.
#[derive(Debug, Clone)]
pub enum ReactionEnv {
    /// GenWurtzReact-v2/-v0, FictReact-v2.
    Bench(ReactionBench),
    /// FictReactBandit-v0/-v1.
    Bandit(ReactionBandit),
}

impl ReactionEnv {
    /// Builds `id` (with or without the `gomdp/` namespace) with `options`.
    pub fn make(id: &str, options: &EnvOptions) -> Result<ReactionEnv> {
        let full = if id.starts_with("gomdp/") { id.to_owned() } else { format!("gomdp/{id}") };
        reaction_env(&full, options).map_err(Error::Core)
    }

    /// The underlying sequential bench.
    #[must_use]
    pub fn bench(&self) -> &ReactionBench {
        match self {
            ReactionEnv::Bench(b) => b,
            ReactionEnv::Bandit(b) => b.bench(),
        }
    }

    /// The original's heuristic for this bench (docs/chemgymrl-reference.md §6); the bandits have none.
    pub fn heuristic(&self) -> Result<ReactionPolicy> {
        match self {
            ReactionEnv::Bandit(_) => Err(Error::Config("the original defines no heuristic for the bandit benches; use the random policy".into())),
            ReactionEnv::Bench(b) => {
                if b.layout().reaction_set == "fict_react" {
                    Ok(ReactionPolicy::FictHeuristic)
                } else if b.layout().reaction_set == "chloro_wurtz" {
                    Ok(ReactionPolicy::WurtzHeuristic { n_targets: b.layout().targets.len() })
                } else {
                    Err(Error::Config(format!("no heuristic for reaction set `{}`", b.layout().reaction_set)))
                }
            }
        }
    }
}

impl Env for ReactionEnv {
    fn observation_space(&self) -> &Space {
        match self {
            ReactionEnv::Bench(b) => b.observation_space(),
            ReactionEnv::Bandit(b) => b.observation_space(),
        }
    }

    fn action_space(&self) -> &Space {
        match self {
            ReactionEnv::Bench(b) => b.action_space(),
            ReactionEnv::Bandit(b) => b.action_space(),
        }
    }

    fn reset_into(&mut self, seed: Option<u64>, obs: &mut [f32]) -> gomdp_core::Result<Info> {
        match self {
            ReactionEnv::Bench(b) => b.reset_into(seed, obs),
            ReactionEnv::Bandit(b) => b.reset_into(seed, obs),
        }
    }

    fn step_into(&mut self, action: &Action, obs: &mut [f32]) -> gomdp_core::Result<StepResult> {
        match self {
            ReactionEnv::Bench(b) => b.step_into(action, obs),
            ReactionEnv::Bandit(b) => b.step_into(action, obs),
        }
    }
}

/// Amount of one material.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MaterialAmount {
    /// Material name.
    pub name: String,
    /// Amount in mol.
    pub mol: f64,
}

/// State of one vessel.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct VesselState {
    /// Vessel label.
    pub label: String,
    /// Temperature in K.
    pub temperature: f64,
    /// Filled volume in L.
    pub filled_volume: f64,
    /// Every material present, in order of arrival.
    pub materials: Vec<MaterialAmount>,
}

impl VesselState {
    /// Snapshot of `vessel`.
    #[must_use]
    pub fn of(vessel: &Vessel) -> VesselState {
        VesselState {
            label: vessel.label.clone(),
            temperature: vessel.temperature,
            filled_volume: vessel.filled_volume(),
            materials: vessel.portions().iter().map(|p| MaterialAmount { name: p.material.name.clone(), mol: p.mol }).collect(),
        }
    }
}

/// A recorded episode: the reaction vessel after reset and after every step.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct EpisodeTrace {
    /// Format of this record.
    pub format_version: u32,
    /// Environment id.
    pub env: String,
    /// Reset seed.
    pub seed: u64,
    /// Target material.
    pub target: String,
    /// Sum of rewards.
    pub episodic_return: f64,
    /// Actions taken.
    pub actions: Vec<Vec<f32>>,
    /// Reaction vessel after reset (index 0) and after each step.
    pub reaction_vessel: Vec<VesselState>,
    /// Every vessel at the end.
    pub final_vessels: Vec<VesselState>,
}

/// Runs one episode of `env` from `seed`, choosing actions with `policy`.
pub fn run_episode(env: &mut ReactionEnv, id: &str, seed: u64, policy: &mut dyn FnMut(&[f32]) -> Vec<f32>) -> Result<EpisodeTrace> {
    let (mut obs, _) = env.reset(Some(seed))?;
    let mut trace = EpisodeTrace {
        format_version: 1,
        env: id.to_owned(),
        seed,
        target: env.bench().target().to_owned(),
        episodic_return: 0.0,
        actions: Vec::new(),
        reaction_vessel: vec![VesselState::of(&env.bench().vessels()[0])],
        final_vessels: Vec::new(),
    };
    loop {
        let action = policy(&obs);
        let (next, reward, terminated, truncated, _) = env.step(&Action::Continuous(action.clone()))?;
        trace.actions.push(action);
        trace.episodic_return += reward;
        trace.reaction_vessel.push(VesselState::of(&env.bench().vessels()[0]));
        obs = next;
        if terminated || truncated {
            break;
        }
    }
    trace.final_vessels = env.bench().vessels().iter().map(VesselState::of).collect();
    Ok(trace)
}

/// Replays `actions` from `seed` on `id`; the episode must end exactly with the last action.
pub fn replay(id: &str, options: &EnvOptions, seed: u64, actions: &[Vec<f32>]) -> Result<EpisodeTrace> {
    let mut env = ReactionEnv::make(id, options)?;
    let mut idx = 0;
    let mut short = false;
    let trace = run_episode(&mut env, id, seed, &mut |_| match actions.get(idx) {
        Some(a) => {
            idx += 1;
            a.clone()
        }
        None => {
            short = true;
            vec![f32::NAN]
        }
    });
    if short {
        return Err(Error::InvalidArgument { what: "action list (the episode needs more actions)", value: format!("{} actions", actions.len()) });
    }
    let trace = trace?;
    if trace.actions.len() != actions.len() {
        return Err(Error::InvalidArgument {
            what: "action list (the episode ended before its end)",
            value: format!("{} actions for a {}-step episode", actions.len(), trace.actions.len()),
        });
    }
    Ok(trace)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn replaying_the_heuristic_actions_gives_the_same_trace() {
        let mut env = ReactionEnv::make("GenWurtzReact-v2", &EnvOptions::new()).unwrap();
        let mut policy = env.heuristic().unwrap();
        let trace = run_episode(&mut env, "GenWurtzReact-v2", 2, &mut |obs| match policy.act(obs) {
            Action::Continuous(a) => a,
            _ => Vec::new(),
        })
        .unwrap();
        assert_eq!(trace.target, "dodecane");
        assert_eq!(trace.reaction_vessel.len(), 21);
        let again = replay("GenWurtzReact-v2", &EnvOptions::new(), 2, &trace.actions).unwrap();
        assert!(again == trace, "replay differs from the recorded episode");
        assert!(replay("GenWurtzReact-v2", &EnvOptions::new(), 2, &trace.actions[..5]).is_err());
        let mut long = trace.actions.clone();
        long.push(vec![0.0; 5]);
        assert!(replay("GenWurtzReact-v2", &EnvOptions::new(), 2, &long).is_err());
    }

    #[test]
    fn bandit_replay_is_one_action() {
        let trace = replay("FictReactBandit-v0", &EnvOptions::new(), 2, &[vec![1.0, 1.0, 1.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0]]).unwrap();
        assert_eq!(trace.actions.len(), 1);
        assert_eq!(trace.target, "fict_E");
        // All four gates but D's open at step 0 with FictReact's fict_E mask: the same as the
        // sequential heuristic (0.855762 in the original).
        assert!((trace.episodic_return - 0.855762).abs() < 2e-5, "{}", trace.episodic_return);
    }
}
