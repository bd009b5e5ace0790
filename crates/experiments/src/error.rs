//! The error type of experiments, plots and the report.

/// Everything that can go wrong running an experiment or writing its outputs.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// Reading or writing a file failed; the cause is the error's source (shown by `{:#}` and
    /// every error-chain printer), so the message holds only the path.
    #[error("{path}")]
    Io {
        /// The file.
        path: std::path::PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// Drawing a plot failed.
    #[error("plot {path}: {message}")]
    Plot {
        /// The PNG being drawn.
        path: std::path::PathBuf,
        /// The backend's message.
        message: String,
    },
    /// A record could not be (de)serialised.
    #[error("{path}: {source}")]
    Json {
        /// The file.
        path: std::path::PathBuf,
        /// The cause.
        source: serde_json::Error,
    },
    /// A record file is malformed or incomplete (a partially written file is never read as complete).
    #[error("{path}: {message}")]
    Record {
        /// The file.
        path: std::path::PathBuf,
        /// What is wrong.
        message: String,
    },
    /// An experiment's configuration is invalid.
    #[error("invalid experiment configuration: {0}")]
    Config(String),
    /// The environment contract failed.
    #[error(transparent)]
    Core(#[from] gomdp_core::Error),
    /// A tabular model or solver failed.
    #[error(transparent)]
    Mdp(#[from] gomdp_mdp::Error),
    /// A difficulty analysis (topology, path classes, bounds) failed.
    #[error(transparent)]
    Analysis(#[from] gomdp_analysis::Error),
    /// The model heat engine failed.
    #[error(transparent)]
    Heat(#[from] gomdp_heat::Error),
    /// Nautical navigation failed.
    #[error(transparent)]
    Nav(#[from] gomdp_nav::Error),
    /// The ChemGymRL benches failed.
    #[error(transparent)]
    Chem(#[from] gomdp_chem::Error),
    /// Training a deep RL agent failed.
    #[error(transparent)]
    Train(#[from] gomdp_agents::TrainError),
}

/// Result alias of this crate.
pub type Result<T> = std::result::Result<T, Error>;

impl Error {
    /// Wraps an I/O error with the path it concerns.
    pub fn io(path: impl Into<std::path::PathBuf>, source: std::io::Error) -> Self {
        Error::Io { path: path.into(), source }
    }
}
