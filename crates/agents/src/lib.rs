//! Brief overview
//!
//! Learning agents over the Env/VecEnv contract: evolutionary search, heuristics and deep RL.
#![deny(missing_docs)]

mod evolution;
mod mlp;

pub use evolution::{
    EvolutionConfig, EvolutionError, EvolutionResult, GenerationRecord, episodic_return, evolve, rollout_greedy,
};
pub use mlp::{Mlp, MlpScratch, fast_tanh};
