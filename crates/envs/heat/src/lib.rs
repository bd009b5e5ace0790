//! Brief overview
//!
//! The model heat engine of thesis chapter 4 as POMDP and MDP environments, with reference cycles.
#![deny(missing_docs)]
