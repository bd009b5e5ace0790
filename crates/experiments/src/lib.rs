//! Brief overview
//!
//! The thesis's experiments, the plots and the report. Each experiment is a module with a
//! `reproduce(&ReproduceContext) -> Result<Section>` function; [`reproduce`] runs them all and
//! writes `report/README.md` with every figure and table.
#![deny(missing_docs)]

pub mod analysis;
pub mod chem;
pub mod chem_learn;
pub mod chem_lab;
mod error;
pub mod heat;
pub mod heat_ppo;
pub mod learn;
pub mod nav;
pub mod nav_sweep;
pub mod plot;
pub mod plot_learn;
mod report;
pub mod reproduce;
pub mod solve;

pub use error::{Error, Result};
pub use gomdp_core::write_atomic;
pub use gomdp_registry::registry;
pub use report::{Figure, ReproduceContext, Scale, Section, Table, write_report};
