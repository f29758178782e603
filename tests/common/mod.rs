//! Helpers shared by the application's integration tests: the solver's test helpers
//! (`crates/solver/tests/common`), read from their one file.
#![allow(dead_code)]

#[path = "../../crates/solver/tests/common/mod.rs"]
mod solver;

pub use solver::*;
