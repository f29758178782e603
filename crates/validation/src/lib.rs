//! The long tier of macsph's tests: the validation at full resolution and full length (standing
//! waves at 40 particles per depth, the dam break at `a/80`, the hard cases and the paper's
//! scenes for their whole runs), each the long form of a claim the quick tier
//! (`cargo test --release`) checks in a fast form. Run it with
//! `cargo test --release -p macsph-validation`; `docs/validation.md` lists its tests and their
//! times. The crate holds tests only: they are in `tests/`, and their helpers are the solver's
//! test helpers (`crates/solver/tests/common`).
