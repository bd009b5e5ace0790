//! Integration tests of the tabular MDP models, file format and solvers (thesis chapter 2 and
//! §3.2), built as one test binary.

mod common;
mod discretization;
mod examples;
mod format;
mod solvers;
