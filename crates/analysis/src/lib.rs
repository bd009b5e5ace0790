//! Brief overview
//!
//! The difficulty analysis of thesis chapter 3 and appendix 8.1–8.2, implemented from
//! `docs/theory-notes.md` (the thesis's formulas restated with its typos corrected):
//!
//! - [`OccupancyGrid`] and [`CubicalComplex`] (Algorithm 8.1) discretise a navigation space;
//!   [`betti_numbers`], [`Holes`] and [`estimate_tc`] give its Betti numbers, holes and
//!   topological-complexity estimate.
//! - [`ShortestPathDag`] (Algorithm 8.2) holds all shortest paths as a DAG with exact counts;
//!   [`PathLabeling`] gives reduced words that classify paths up to homotopy; [`flip_classes`]
//!   (Algorithm 8.3), [`geodesic_classes`] and [`length_bounded_classes`] find the classes.
//! - [`algorithm_8_5`] runs Algorithms 8.3–8.5 as printed or corrected (it is not TC), by a bitset
//!   search; [`algorithm_8_5_reference`] is the plain search it is tested against.
//! - [`SeparatedPathModel`] is the abstraction of figure 3.2 as a tabular MDP.
//! - The bounds of §3.4 ([`azar_lower_bound`], [`xi_sa`], [`q_function_bound`], ...,
//!   [`pomdp_bound`]) and their empirical check ([`failure_probability`], ...).
//!
//! ```
//! use gomdp_analysis::{Boundary, CubicalComplex, OccupancyGrid, estimate_tc};
//!
//! let grid = OccupancyGrid::parse(".....\n.#...\n...#.\n.....\n").unwrap();
//! let complex = CubicalComplex::new(grid, Boundary::Planar).unwrap();
//! let est = estimate_tc(&complex);
//! assert_eq!((est.betti.b0, est.betti.b1), (1, 2));
//! assert_eq!(est.tc, Some(3));
//!
//! use gomdp_analysis::{Constants, azar_lower_bound, q_function_bound};
//! assert_eq!(azar_lower_bound(30, 0.9, 0.1, 0.01).unwrap().t, 2302);
//! let b = q_function_bound(&[vec![0.9, 0.8], vec![0.7, 0.6]], 0.9, 0.5, 0.05, Constants::Corrected, None).unwrap();
//! assert_eq!(b.total.t, 261);
//! ```
#![deny(missing_docs)]

mod bounds;
mod complex;
mod empirical;
mod error;
mod grid;
mod homotopy;
mod paths;
mod separated_path;
mod tc_algorithm;
mod topology;

pub use bounds::{
    Constants, DominantTerm, GAMMA0, KnownDistributionBound, PolicyBound, PolicyRule, PomdpBound, QFunctionBound, SampleSize,
    ValueFunctionBound, alpha, azar_hard_p, azar_lower_bound, belief_entropy, belief_moment, c_of_gamma, eps_gap, eps_gaps,
    eps_max_alternative, eps_policy_s, optimal_action, policy_bound, policy_bound_known_distribution, pomdp_bound,
    pomdp_threshold_m_star, q_function_bound, q_function_bound_known_distribution, q_star, value_function_bound,
    value_function_bound_known_distribution, visit_threshold, xi_prime_s, xi_s, xi_sa, zeta,
};
pub use complex::{ComplexCounts, CubicalComplex};
pub use empirical::{
    binomial_cdf, empirical_sample_size, failure_probability, first_violation, ln_gamma, mdp_failure_monte_carlo,
    mdp_failure_probability, pomdp_failure_monte_carlo, regularized_beta,
};
pub use error::{Error, Result};
pub use grid::{Boundary, OccupancyGrid};
pub use homotopy::{
    ClassWord, PathClass, PathLabeling, WordConvention, are_homotopic_by_flips, face_flips, flip_classes, geodesic_classes,
    length_bounded_classes, push_letter,
};
pub use separated_path::{RewardForm, SeparatedPathModel, gomdp_form_note};
pub use paths::{GridPath, ShortestPathDag, UNREACHABLE, binomial};
pub use tc_algorithm::{
    ALG85_MAX_VERTICES_CORRECTED, ALG85_MAX_VERTICES_PRINTED, ALG85_REFERENCE_MAX_VERTICES, CheckVariant, PartitionResult,
    algorithm_8_5, algorithm_8_5_reference, count_connected_subsets, neighbour_similarity_corrected, neighbour_similarity_printed,
    part_passes, part_passes_corrected_explicit,
};
pub use topology::{BettiNumbers, Holes, HomotopyType, TcEstimate, betti_numbers, betti_numbers_mod2, estimate_tc};
