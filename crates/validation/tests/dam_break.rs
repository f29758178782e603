//! Dam break against Martin & Moyce (1952), at the bundled scene's resolution (a/20), walls
//! frictionless (`common::dam_break`): the residual column height `H(τ)` at the back wall
//! within 10 % RMS of the experiment over its 16 tabulated points to τ = 5.25, long after the
//! surge has left the column. The quick tier holds the fronts and the heights to τ = 2.45
//! (`crates/solver/tests/dam_break.rs`).

mod common;

use common::dam_break::{assert_the_height_follows_martin_moyce, readings};

#[test]
fn the_residual_height_follows_martin_moyce_to_tau_5_25() {
    assert_the_height_follows_martin_moyce(&readings(5.25), 16);
}
