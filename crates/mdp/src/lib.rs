//! Brief overview
//!
//! Tabular models of thesis chapter 2 and their solvers.
#![deny(missing_docs)]

mod error;
mod model;
mod solution;
mod sparse;
pub mod validate;
pub mod pomdp;

pub use error::{Error, Result};
pub use model::{ContinuousOrigin, DiscountedMdp, FiniteHorizonMdp, RewardModel};
pub use solution::{FiniteHorizonSolution, Policy, Solution, ValueFunction};
pub use sparse::SparseMatrix;
