//! The long tier's helpers: the solver's test helpers (`crates/solver/tests/common`), read from
//! their one file.
#![allow(dead_code)]

#[path = "../../../solver/tests/common/mod.rs"]
mod solver;

pub use solver::*;
