//! The error type of the heat-engine crate.

/// Everything that can go wrong building or running a model heat engine.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A physical parameter is out of its range (see the config's defaults table).
    #[error("invalid heat-engine parameter `{name}` = {value}")]
    InvalidConfig {
        /// The parameter.
        name: &'static str,
        /// Its value.
        value: f64,
    },
    /// A reference cycle cannot run inside the bath temperatures or the volume range.
    #[error("{cycle} cycle with compression ratio {ratio} is infeasible: {reason}")]
    InfeasibleCycle {
        /// Which cycle.
        cycle: &'static str,
        /// The requested compression ratio V_max / V_min of the cycle.
        ratio: f64,
        /// What bound it violates.
        reason: String,
    },
    /// An unknown name (observation scale, cycle, engine).
    #[error("unknown {what} `{name}`; expected one of {expected}")]
    UnknownName {
        /// What kind of name.
        what: &'static str,
        /// The name given.
        name: String,
        /// The accepted names.
        expected: &'static str,
    },
    /// The environment contract failed.
    #[error(transparent)]
    Core(#[from] gomdp_core::Error),
}

/// Result alias of this crate.
pub type Result<T> = std::result::Result<T, Error>;

impl From<Error> for gomdp_core::Error {
    fn from(err: Error) -> Self {
        match err {
            Error::Core(inner) => inner,
            other => gomdp_core::Error::Env(other.to_string()),
        }
    }
}
