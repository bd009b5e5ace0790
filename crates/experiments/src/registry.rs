//! The registry of every gomdp environment: one id means the same environment in the CLI, in
//! Rust and in Python.

use gomdp_core::Registry;

/// Every registered environment of the workspace.
#[must_use]
pub fn registry() -> Registry {
    let reg = Registry::new();
    reg
}
