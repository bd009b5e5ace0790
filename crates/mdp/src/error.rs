//! The error type of tabular models and solvers.

/// Everything that can go wrong building, reading or solving a tabular model.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A sparse matrix was built from inconsistent parts.
    #[error("invalid sparse matrix: {0}")]
    InvalidSparse(String),
    /// The environment contract failed.
    #[error(transparent)]
    Core(#[from] gomdp_core::Error),
}

/// Result alias of this crate.
pub type Result<T> = std::result::Result<T, Error>;
