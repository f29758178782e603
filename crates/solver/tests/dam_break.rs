//! Dam break against Martin & Moyce (1952) and against an independent solver, at the bundled
//! scene's resolution (a/20), walls frictionless (`common::dam_break`). One run, to τ = 2.45,
//! serves every test:
//! - the residual column height `H(τ)` at the back wall within 10 % RMS of the experiment for
//!   τ ≤ 2.45 (the long tier holds it to τ = 5.25: `crates/validation/tests/dam_break.rs`);
//! - the surge front, once the column has collapsed (T ≥ 1.19), advancing at the experiment's
//!   speed within 5 %; before that the simulated front takes a lead of about a/4 over the
//!   experiment, which it then keeps;
//! - the front's position within 4 % RMS of SPlisHSPlasH's incompressible DFSPH in 2D at a/80
//!   for T ≤ 2.5, a solver that shares none of macsph's code and leads the experiment by as much
//!   (docs/validation.md).

mod common;

use std::sync::OnceLock;

use common::dam_break::{assert_the_height_follows_martin_moyce, readings, rms, Readings};

/// The run every test reads, to τ = 2.45: the last front point (T = 2.5) comes at τ ≈ 1.8.
fn run() -> &'static Readings {
    static RUN: OnceLock<Readings> = OnceLock::new();
    RUN.get_or_init(|| readings(2.45))
}

#[test]
fn the_residual_height_follows_martin_moyce() {
    assert_the_height_follows_martin_moyce(run(), 11);
}

#[test]
fn the_front_advances_at_martin_moyces_speed_after_the_collapse() {
    let front = &run().front;
    assert!(front.len() >= 8);
    // From the first tabulated point after the collapse to the last.
    let after: Vec<_> = front.iter().filter(|f| f.0 >= 1.19).collect();
    let (first, last) = (after[0], after[after.len() - 1]);
    let speed = (last.1 - first.1) / (last.0 - first.0);
    let reference = (last.2 - first.2) / (last.0 - first.0);
    eprintln!("front speed dZ/dT {speed:.3} (Martin & Moyce {reference:.3})");
    assert!(
        (speed / reference - 1.0).abs() <= 0.05,
        "front speed dZ/dT {speed:.3} against Martin & Moyce's {reference:.3}"
    );
}

#[test]
fn the_front_follows_an_independent_incompressible_solver() {
    let peer = &run().peer;
    assert!(
        peer.len() >= 40,
        "{} points of the peer's front",
        peer.len()
    );
    let rms = rms(peer.iter().map(|p| p.1 / p.2 - 1.0));
    eprintln!(
        "front RMS {:.1} % off SPlisHSPlasH over {} points",
        100.0 * rms,
        peer.len()
    );
    assert!(
        rms <= 0.04,
        "the front is {:.1} % RMS off SPlisHSPlasH's DFSPH",
        100.0 * rms
    );
}
