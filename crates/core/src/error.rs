//! The error type of the environment contract.

/// Everything that can go wrong when using an environment through the contract.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// The action is not an element of the action space.
    #[error("action {action} is not in the action space {space}")]
    ActionOutOfSpace {
        /// The offending action, formatted.
        action: String,
        /// The action space, formatted.
        space: String,
    },
    /// The action contains a NaN or an infinity.
    #[error("action component {index} is not finite ({value})")]
    NonFiniteAction {
        /// Index of the bad component.
        index: usize,
        /// Its value.
        value: f64,
    },
    /// `step` was called before the first `reset`.
    #[error("step called before reset")]
    StepBeforeReset,
    /// `step` was called after the episode terminated or was truncated, without a reset.
    #[error("step called after the episode ended (terminated or truncated): call reset first")]
    StepAfterEnd,
    /// An observation buffer has the wrong length.
    #[error("observation buffer has length {got}, expected {expected}")]
    BufferLength {
        /// Length required by the observation space.
        expected: usize,
        /// Length given.
        got: usize,
    },
    /// A batch of actions has the wrong length.
    #[error("got {got} actions for {expected} environments")]
    BatchLength {
        /// Number of environments.
        expected: usize,
        /// Number of actions given.
        got: usize,
    },
    /// A space was constructed with inconsistent bounds.
    #[error("invalid space: {0}")]
    InvalidSpace(String),
    /// An environment id is not registered.
    #[error("unknown environment id `{id}`; registered: {known}")]
    UnknownEnv {
        /// The requested id.
        id: String,
        /// Registered ids, comma-separated.
        known: String,
    },
    /// An environment option is missing, unknown or has the wrong type.
    #[error("invalid option for {env}: {message}")]
    InvalidOption {
        /// Environment id.
        env: String,
        /// What is wrong.
        message: String,
    },
    /// Environments in one VecEnv disagree on their spaces.
    #[error("environment {index} has a different {what} space from environment 0")]
    MismatchedSpaces {
        /// Index of the disagreeing environment.
        index: usize,
        /// "observation" or "action".
        what: &'static str,
    },
    /// A random distribution was asked for with invalid parameters (for example a uniform range
    /// that is negative or not finite).
    #[error("invalid distribution: {0}")]
    InvalidDistribution(String),
    /// An environment-specific failure (physics, data, configuration).
    #[error("{0}")]
    Env(String),
}

/// Result alias of this crate.
pub type Result<T> = std::result::Result<T, Error>;
