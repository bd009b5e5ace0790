//! The error type of gomdp-chem: bad data files, impossible vessel operations, failed integration.

/// Everything that can go wrong in the chemistry lab.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A data file is not valid TOML or does not have the expected shape.
    #[error("cannot parse {origin}: {message}")]
    Parse {
        /// File (or embedded data set) being read.
        origin: String,
        /// The parser's message, which names the line and field.
        message: String,
    },
    /// A field of a material or reaction has an invalid value.
    #[error("{origin}: {item}: field `{field}` {problem}")]
    InvalidField {
        /// File (or embedded data set) being read.
        origin: String,
        /// The material or reaction the field belongs to.
        item: String,
        /// The offending field.
        field: String,
        /// What is wrong with it, including the value.
        problem: String,
    },
    /// A data file could not be read.
    #[error("cannot read {path}: {message}")]
    Io {
        /// The path.
        path: String,
        /// The operating system's message.
        message: String,
    },
    /// A material name is not in the catalog.
    #[error("unknown material `{name}`")]
    UnknownMaterial {
        /// The requested name.
        name: String,
    },
    /// A reaction set name is not in the catalog.
    #[error("unknown reaction set `{name}`; known: {known}")]
    UnknownReactionSet {
        /// The requested name.
        name: String,
        /// Known names, comma-separated.
        known: String,
    },
    /// A vessel operation got an argument it cannot use.
    #[error("invalid {what}: {value}")]
    InvalidArgument {
        /// Which argument.
        what: &'static str,
        /// Its value, formatted.
        value: String,
    },
    /// The ODE integrator failed.
    #[error("reaction integration failed: {0}")]
    Integration(String),
    /// A bench configuration is inconsistent.
    #[error("invalid bench configuration: {0}")]
    Config(String),
    /// An error of the environment contract.
    #[error(transparent)]
    Core(#[from] gomdp_core::Error),
}

/// Result alias of gomdp-chem.
pub type Result<T> = std::result::Result<T, Error>;

impl From<Error> for gomdp_core::Error {
    fn from(err: Error) -> Self {
        match err {
            Error::Core(inner) => inner,
            other => gomdp_core::Error::Env(other.to_string()),
        }
    }
}
