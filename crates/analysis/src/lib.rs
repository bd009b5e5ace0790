//! Brief overview
//!
//! Topological complexity, homotopy classes of paths and sample-complexity bounds of goal-oriented problems.
#![deny(missing_docs)]
