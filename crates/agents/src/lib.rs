//! Brief overview
//!
//! Learning agents over the Env/VecEnv contract: evolutionary search, heuristics and deep RL.
#![deny(missing_docs)]

pub mod a2c;
mod actor_critic;
mod deep_error;
pub mod dqn;
mod evolution;
mod mlp;
mod normalize;
mod offpolicy;
mod offpolicy_policy;
pub mod ppo;
mod replay;
pub mod sac;
pub mod td3;

pub use evolution::{
    EvolutionConfig, EvolutionError, EvolutionResult, GenerationRecord, episodic_return, evolve, rollout_greedy,
};
pub use mlp::{Mlp, MlpScratch, fast_tanh};
pub use actor_critic::{
    ActionKind, ActorCritic, CURVE_COLUMNS, EpisodeRecord, Grads, IterationLog, NetworkConfig, Policy, Preset, RolloutConfig,
    RunOptions, Timing, TrainOutcome, checkpoint_path, explained_variance, gae,
};
pub use deep_error::{TrainError, TrainResult};
pub use normalize::{RewardNormalizer, RunningMeanStd};
pub use offpolicy::{OFF_POLICY_CHART_COLUMNS, OffPolicyLog, linear_schedule, polyak_update, twin_critic_loss};
pub use offpolicy_policy::OffPolicyPolicy;
pub use replay::{ReplayBatch, ReplayBuffer};
