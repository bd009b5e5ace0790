//! Brief overview
//!
//! Tabular models of thesis chapter 2 and their solvers.
#![deny(missing_docs)]

mod error;
mod sparse;
pub mod pomdp;

pub use error::{Error, Result};
pub use sparse::SparseMatrix;
