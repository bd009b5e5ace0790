//! Brief overview
//!
//! ChemGymRL in Rust: materials, vessels, reaction kinetics and the lab's benches.
#![deny(missing_docs)]
