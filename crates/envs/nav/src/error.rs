//! The error type of nautical navigation.

/// Everything that can go wrong building charts, solving value functions or sailing.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A configuration value is out of its documented range.
    #[error("invalid navigation configuration: {0}")]
    Config(String),
    /// No water point (or no reachable start) was found for a chart.
    #[error("chart seed {seed} with {n_islands} islands: {message}")]
    Sampling {
        /// The chart seed.
        seed: u64,
        /// The number of islands.
        n_islands: usize,
        /// What could not be sampled.
        message: String,
    },
    /// Value iteration did not converge in the iteration budget.
    #[error("value iteration did not converge in {iterations} iterations (last change {change})")]
    NoConvergence {
        /// Iterations performed.
        iterations: usize,
        /// The last sup-norm change.
        change: f64,
    },
    /// The environment contract failed.
    #[error(transparent)]
    Core(#[from] gomdp_core::Error),
}

/// Result alias of this crate.
pub type Result<T> = std::result::Result<T, Error>;

impl From<Error> for gomdp_core::Error {
    fn from(e: Error) -> Self {
        match e {
            Error::Core(e) => e,
            other => gomdp_core::Error::Env(other.to_string()),
        }
    }
}
