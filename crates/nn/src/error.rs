//! The error type of gomdp-nn.

use std::path::PathBuf;

/// What can go wrong when building, running, optimising or checkpointing a network.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A network needs at least an input and an output size, each at least 1.
    #[error("invalid layer sizes {sizes:?}: {reason}")]
    InvalidSizes {
        /// The sizes given.
        sizes: Vec<usize>,
        /// Why they are invalid.
        reason: &'static str,
    },
    /// A buffer has the wrong number of elements.
    #[error("{what} has {got} elements, expected {expected}")]
    BufferLength {
        /// Which buffer.
        what: &'static str,
        /// Elements expected.
        expected: usize,
        /// Elements given.
        got: usize,
    },
    /// `backward` was called with a tape that no `forward` of this network filled.
    #[error("the tape holds no forward pass of this network (layer sizes {sizes:?})")]
    EmptyTape {
        /// The network's layer sizes.
        sizes: Vec<usize>,
    },
    /// An optimizer hyper-parameter is out of range.
    #[error("invalid optimizer setting {name} = {value}: {reason}")]
    InvalidHyperParameter {
        /// The setting's name.
        name: &'static str,
        /// Its value.
        value: f64,
        /// The admissible range.
        reason: &'static str,
    },
    /// A checkpoint lacks a tensor.
    #[error("checkpoint has no tensor named {name:?}")]
    MissingTensor {
        /// The tensor's name.
        name: String,
    },
    /// A checkpoint tensor has another shape than the model expects.
    #[error("checkpoint tensor {name:?} has shape {got:?}, expected {expected:?}")]
    TensorShape {
        /// The tensor's name.
        name: String,
        /// The shape the model expects.
        expected: Vec<usize>,
        /// The shape stored.
        got: Vec<usize>,
    },
    /// A checkpoint tensor is not stored as little-endian f32.
    #[error("checkpoint tensor {name:?} has dtype {dtype}, expected F32")]
    TensorDtype {
        /// The tensor's name.
        name: String,
        /// The dtype stored.
        dtype: String,
    },
    /// A checkpoint lacks a metadata entry.
    #[error("checkpoint has no metadata entry {key:?}")]
    MissingMetadata {
        /// The entry's key.
        key: String,
    },
    /// A checkpoint metadata entry cannot be read.
    #[error("checkpoint metadata entry {key:?} is invalid: {reason}")]
    InvalidMetadata {
        /// The entry's key.
        key: String,
        /// What is wrong with it.
        reason: String,
    },
    /// Reading or writing a checkpoint file failed.
    #[error("cannot access checkpoint {path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
    /// A checkpoint file is not a valid safetensors file.
    #[error("invalid safetensors file {path}: {reason}")]
    Safetensors {
        /// The file.
        path: PathBuf,
        /// The decoder's message.
        reason: String,
    },
}

/// `Result` with gomdp-nn's [`Error`].
pub type Result<T> = std::result::Result<T, Error>;

pub(crate) fn check_len(what: &'static str, expected: usize, got: usize) -> Result<()> {
    if expected == got { Ok(()) } else { Err(Error::BufferLength { what, expected, got }) }
}
