//! Brief overview
//!
//! Learning agents over the Env/VecEnv contract: evolutionary search, heuristics and deep RL.
#![deny(missing_docs)]
