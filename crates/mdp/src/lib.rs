//! Brief overview
//!
//! Tabular models of thesis chapter 2 and their solvers.
//!
//! ```
//! use gomdp_mdp::{FileSyntax, TabularModel, ValueIterationConfig, backward_induction, check_model_text, value_iteration};
//!
//! // Thesis Figure 2.1: backward induction (eq. 2.15) on the 3x3 grid, horizon 4.
//! let grid = check_model_text(include_str!("../../../examples/grid3x3.json"), FileSyntax::Json).unwrap();
//! let TabularModel::FiniteHorizon(mdp) = grid.document.unwrap().model else { unreachable!() };
//! let solution = backward_induction(&mdp, &|_, _| {});
//! assert_eq!(solution.values[3].values(), &[0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 1.0, 1.0]);
//!
//! // Value iteration (eqs. 2.19-2.21) on the separated-path MDP of §3.4.
//! let path = check_model_text(include_str!("../../../examples/separated_path.json"), FileSyntax::Json).unwrap();
//! let TabularModel::Discounted(mdp) = path.document.unwrap().model else { unreachable!() };
//! let vi = value_iteration(&mdp, &ValueIterationConfig { epsilon: 1e-10, max_iterations: 10_000 }, &|_, _| {}).unwrap();
//! assert!((vi.values.value(0) + 1.0 / (1.0 - 0.9 * 0.6)).abs() <= vi.bound + 1e-12);
//! assert_eq!(vi.policy.action(0), 3);
//! ```
#![deny(missing_docs)]

mod backward_induction;
mod discretize;
mod error;
mod format;
mod gomdp;
mod model;
mod policy_iteration;
mod reader;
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
    TabularModel, check_model_file, check_model_path, check_model_text, model_to_file, model_to_json, read_header, read_model,
};
pub use gomdp::{
    ConditionReport, ConditionStatus, GomdpReport, MAX_LISTED_VIOLATIONS, discounted_gomdp_report, finite_horizon_gomdp_report, gomdp_report,
};
pub use model::{ContinuousOrigin, DiscountedMdp, FiniteHorizonMdp, RewardModel};
pub use policy_iteration::{EXACT_EVALUATION_MAX_STATES, EvaluationMethod, PolicyEvaluation, PolicyIterationConfig, evaluate_policy, policy_iteration};
pub use reader::{MAX_ACTIONS, MAX_HORIZON, MAX_MODEL_FILE_BYTES, MAX_OBSERVATIONS, MAX_STATES, MAX_TABLE_ENTRIES, read_model_text};
pub use solution::{FiniteHorizonSolution, Policy, Solution, ValueFunction};
pub use sparse::SparseMatrix;
pub use value_iteration::{ValueIterationConfig, bellman_sweep, reference_value_iteration, value_iteration};
