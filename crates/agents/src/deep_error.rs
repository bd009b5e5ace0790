//! The error type of the gradient-trained agents (PPO, A2C).

use std::path::PathBuf;

/// What can stop a deep RL training run or a policy load.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum TrainError {
    /// The environment failed.
    #[error(transparent)]
    Env(#[from] gomdp_core::Error),
    /// The network layer failed (shapes, checkpoint file).
    #[error(transparent)]
    Nn(#[from] gomdp_nn::Error),
    /// The algorithm does not handle this observation or action space.
    #[error("{algo} does not support {what}")]
    Unsupported {
        /// The algorithm.
        algo: &'static str,
        /// What it does not support.
        what: String,
    },
    /// A configuration value is out of range.
    #[error("invalid {name} = {value}: {reason}")]
    InvalidConfig {
        /// The field.
        name: &'static str,
        /// Its value, printed.
        value: String,
        /// The admissible range.
        reason: &'static str,
    },
    /// A checkpoint does not fit this run.
    #[error("checkpoint does not fit this run: {0}")]
    Checkpoint(String),
    /// Writing the learning curve or a checkpoint failed.
    #[error("cannot write {path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
}

/// `Result` with [`TrainError`].
pub type TrainResult<T> = std::result::Result<T, TrainError>;
