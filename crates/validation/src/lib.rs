//! The long tier of macsph's tests: the validation at full resolution and full length (standing
//! waves at every interface depth and at 40 particles per depth, the dam break's column height
//! to τ = 5.25, the hard cases and the paper's coarse scenes for their whole runs, the band's
//! crater rebound, the SPH tank at rest, the surface wave over the interface), each the long
//! form of a claim the quick tier
//! (`cargo test --release`) checks in a fast form. Run it with
//! `cargo test --release -p macsph-validation`; `docs/validation.md` lists its tests and their
//! times. The crate holds tests only: they are in `tests/`, and their helpers are the solver's
//! test helpers (`crates/solver/tests/common`).
