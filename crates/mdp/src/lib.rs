//! Brief overview
//!
//! Tabular models of thesis chapter 2 and their solvers.
#![deny(missing_docs)]

mod backward_induction;
mod discretize;
mod error;
mod format;
mod gomdp;
mod model;
mod policy_iteration;
mod solution;
mod sparse;
mod value_iteration;
pub mod validate;
pub mod pomdp;
pub mod learn;
pub mod sweep;

pub use discretize::{DiscretizationConfig, StateGrid, discretize_discounted, discretize_finite_horizon};
pub use error::{Error, Result};
pub use backward_induction::{backward_induction, evaluate_finite_horizon_policy};
pub use format::{
    FORMAT_VERSION, FileHeader, FileSyntax, KIND_DISCOUNTED_MDP, KIND_FINITE_HORIZON_MDP, MdpFile, ModelCheck, ModelDocument, RewardSpec, RowSpec,
    TabularModel, check_model_file, check_model_text, model_to_file, model_to_json, read_header, read_model,
};
pub use gomdp::{
    ConditionReport, ConditionStatus, GomdpReport, MAX_LISTED_VIOLATIONS, discounted_gomdp_report, finite_horizon_gomdp_report, gomdp_report,
};
pub use model::{ContinuousOrigin, DiscountedMdp, FiniteHorizonMdp, RewardModel};
pub use policy_iteration::{EXACT_EVALUATION_MAX_STATES, EvaluationMethod, PolicyEvaluation, PolicyIterationConfig, evaluate_policy, policy_iteration};
pub use solution::{FiniteHorizonSolution, Policy, Solution, ValueFunction};
pub use sparse::SparseMatrix;
pub use value_iteration::{ValueIterationConfig, bellman_sweep, value_iteration};
