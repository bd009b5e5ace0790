//! Partially observable models (thesis §2.4): models, the belief filter, exact and point-based
//! solvers, QMDP, controlled sensing and an [`gomdp_core::Env`] that runs a POMDP.
//!
//! - [`FiniteHorizonPomdp`] (thesis eq. (2.37)) and [`DiscountedPomdp`] (eq. (2.38)) hold one
//!   [`PomdpStage`] per epoch: `P(a, t)` and `B(a, t)` as [`crate::SparseMatrix`] (CSR, one per
//!   action) and `r(s, a, t)`. [`Pomdp`] reads either from the JSON format (`docs/pomdp.md`).
//! - [`Belief::update`] is the HMM filter τ with its normaliser σ (eq. (2.41)).
//! - [`solve_finite_horizon`] is exact alpha-vector DP (eq. (2.47)) by incremental pruning with
//!   exact LP-based pruning ([`prune`]); [`solve_discounted_exact`] is exact value iteration
//!   (eq. (2.52)) with the bound of eqs. (2.53)-(2.54); [`solve_discounted_pbvi`] and
//!   [`solve_finite_horizon_pbvi`] are point-based; [`qmdp_finite_horizon`] and
//!   [`qmdp_discounted`] are QMDP (eq. (2.57)).
//! - [`with_measurement_actions`] and [`ControlledSensing`] build controlled-sensing models
//!   (eqs. (2.39), (2.55)-(2.56)).
//! - [`AlphaPolicy`] acts from the belief; [`PomdpEnv`] runs a model as an environment.
//!
//! ```
//! use gomdp_mdp::pomdp::{Belief, Pomdp, ExactConfig, solve_finite_horizon};
//!
//! let tiger = Pomdp::from_json_str(include_str!("../../../../examples/tiger.json")).unwrap();
//! let model = tiger.as_discounted().unwrap();
//! // One "hear left" after listening from the uniform belief: 0.85 / 0.15 (eq. 2.41).
//! let (b, sigma) = Belief::uniform(2).update(model.stage(), 0, 0).unwrap();
//! assert!((b.as_slice()[0] - 0.85).abs() < 1e-12 && (sigma - 0.5).abs() < 1e-12);
//! // Horizon 1: listening (−1) beats opening a door (0.5·10 − 0.5·100).
//! let solution = solve_finite_horizon(&model.truncated(1).unwrap(), &ExactConfig { max_vectors: 10_000 }, &mut |_, _| {}).unwrap();
//! assert!((solution.value(0, &[0.5, 0.5]) + 1.0).abs() < 1e-12);
//! ```

mod alpha;
mod belief;
mod env;
mod exact;
mod format;
mod lp;
mod model;
mod pbvi;
mod qmdp;
mod sensing;

pub use alpha::{AlphaPolicy, AlphaSet, AlphaVector, prune};
pub use belief::{Belief, predict};
pub use env::{ObservationMode, PomdpEnv};
pub use exact::{
    BoundKind, DiscountedSolution, ExactConfig, FiniteHorizonSolution, ValueIterationConfig, solve_discounted_exact,
    solve_finite_horizon,
};
pub use format::{KIND_DISCOUNTED_POMDP, KIND_FINITE_HORIZON_POMDP, Pomdp, PomdpFile};
pub use model::{DiscountedPomdp, FiniteHorizonPomdp, Labels, PomdpStage, ROW_SUM_TOLERANCE};
pub use pbvi::{PbviConfig, reachable_beliefs, solve_discounted_pbvi, solve_finite_horizon_pbvi};
pub use qmdp::{qmdp_discounted, qmdp_finite_horizon, qmdp_upper_bound};
pub use sensing::{ControlledSensing, Sensor, with_measurement_actions};
