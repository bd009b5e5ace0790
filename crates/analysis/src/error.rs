//! The error type of the difficulty analysis: bad grids, inputs outside a bound's domain, size limits.

/// Everything that can go wrong in topology, path-class and sample-complexity computations.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// An input lies outside the domain where a bound or formula is stated; the message names the
    /// violated condition and the offending value.
    #[error("{0}")]
    Domain(String),
    /// An occupancy grid is malformed (ragged rows, unknown characters, too small for wrapping).
    #[error("invalid grid: {0}")]
    InvalidGrid(String),
    /// A cell is blocked, outside the grid, or otherwise unusable as a path endpoint.
    #[error("invalid cell ({x}, {y}): {reason}")]
    InvalidCell {
        /// Column.
        x: usize,
        /// Row.
        y: usize,
        /// Why it cannot be used.
        reason: String,
    },
    /// No path joins two cells.
    #[error("no path from ({0}, {1}) to ({2}, {3})")]
    NoPath(usize, usize, usize, usize),
    /// An exponential computation would exceed its documented size limit.
    #[error("{what} is {size}, above the limit {limit}")]
    TooLarge {
        /// What was counted (paths, vertices, search states).
        what: String,
        /// The size that was reached or would be reached.
        size: String,
        /// The limit.
        limit: String,
    },
    /// The computation is not defined for this kind of complex (for example crossing words on a torus).
    #[error("unsupported: {0}")]
    Unsupported(String),
    /// A model or grid file could not be read.
    #[error("{path}: {message}")]
    File {
        /// The file.
        path: std::path::PathBuf,
        /// What went wrong.
        message: String,
    },
    /// A tabular model could not be built.
    #[error(transparent)]
    Mdp(#[from] gomdp_mdp::Error),
}

/// Result alias of this crate.
pub type Result<T> = std::result::Result<T, Error>;

pub(crate) fn domain(msg: impl Into<String>) -> Error {
    Error::Domain(msg.into())
}
