//! Brief overview
//!
//! The thesis's experiments, the plots and the report.
#![deny(missing_docs)]
