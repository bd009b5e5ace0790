//! Brief overview
//!
//! Nautical navigation of thesis chapter 5: charts, water currents, value functions and the controlled-sensing policy.
#![deny(missing_docs)]
