//! Integration tests of gomdp-analysis, built as one binary.

mod bounds_cases;
mod grids;
