//! The error type of tabular models and solvers.

/// Everything that can go wrong building, reading or solving a tabular model.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A sparse matrix was built from inconsistent parts.
    #[error("invalid sparse matrix: {0}")]
    InvalidSparse(String),
    /// A POMDP model breaks its invariants; every finding is listed, each naming its row.
    #[error("invalid pomdp: {}", .0.join("; "))]
    InvalidPomdp(Vec<String>),
    /// A POMDP model file could not be read or parsed.
    #[error("cannot read pomdp file {path}: {message}")]
    PomdpFile {
        /// The file.
        path: String,
        /// What went wrong.
        message: String,
    },
    /// A belief is not a probability vector of the right length.
    #[error("invalid belief: {0}")]
    InvalidBelief(String),
    /// The observation has probability zero under the belief and action (sigma = 0, thesis eq. (2.41)).
    #[error("observation {observation} is impossible after action {action} from this belief (sigma = 0)")]
    ImpossibleObservation {
        /// The observation index.
        observation: usize,
        /// The action index.
        action: usize,
    },
    /// A POMDP solver was given bad options or failed numerically.
    #[error("pomdp solver: {0}")]
    PomdpSolver(String),
    /// An MDP model breaks its invariants; every finding is listed, each naming its row.
    #[error("invalid model: {}", crate::validate::join_findings(.0))]
    InvalidModel(Vec<crate::validate::Finding>),
    /// A model file could not be read or parsed.
    #[error("cannot read model file {path}: {message}")]
    ModelFile {
        /// The file.
        path: String,
        /// What went wrong.
        message: String,
    },
    /// A solver option is out of its range.
    #[error("invalid solver option: {0}")]
    InvalidConfig(String),
    /// A policy does not fit the model it is evaluated on.
    #[error("invalid policy: {0}")]
    InvalidPolicy(String),
    /// A linear solve or iteration failed numerically.
    #[error("solver failed: {0}")]
    SolverFailed(String),
    /// The environment contract failed.
    #[error(transparent)]
    Core(#[from] gomdp_core::Error),
}

/// Result alias of this crate.
pub type Result<T> = std::result::Result<T, Error>;
