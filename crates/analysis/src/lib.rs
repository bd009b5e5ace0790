//! Brief overview
//!
//! The difficulty analysis of thesis chapter 3 and appendix 8.1–8.2, implemented from
//! `theory.md` (the thesis's formulas restated with its typos corrected):
//!
//! - [`OccupancyGrid`] and [`CubicalComplex`] (Algorithm 8.1) discretise a navigation space;
//!   [`betti_numbers`], [`Holes`] and [`estimate_tc`] give its Betti numbers, holes and
//!   topological-complexity estimate.
//!
//! ```
//! use gomdp_analysis::{Boundary, CubicalComplex, OccupancyGrid, estimate_tc};
//!
//! let grid = OccupancyGrid::parse(".....\n.#...\n...#.\n.....\n").unwrap();
//! let complex = CubicalComplex::new(grid, Boundary::Planar).unwrap();
//! let est = estimate_tc(&complex);
//! assert_eq!((est.betti.b0, est.betti.b1), (1, 2));
//! assert_eq!(est.tc, Some(3));
//! ```
#![deny(missing_docs)]

mod complex;
mod error;
mod grid;
mod topology;

pub use complex::{ComplexCounts, CubicalComplex};
pub use error::{Error, Result};
pub use grid::{Boundary, OccupancyGrid};
pub use topology::{BettiNumbers, Holes, HomotopyType, TcEstimate, betti_numbers, betti_numbers_mod2, estimate_tc};
