//! Dam break against Martin & Moyce (1952) and against an independent solver, at the bundled
//! scene's resolution (a/20), walls frictionless. One run serves every test:
//! - the residual column height `H(τ)` at the back wall within 10 % RMS of the experiment for
//!   τ ≤ 5.25;
//! - the surge front, once the column has collapsed (T ≥ 1.19), advancing at the experiment's
//!   speed within 5 %; before that the simulated front takes a lead of about a/4 over the
//!   experiment, which it then keeps;
//! - the front's position within 4 % RMS of SPlisHSPlasH's incompressible DFSPH in 2D at a/80
//!   for T ≤ 2.5, a solver that shares none of macsph's code and leads the experiment by as much
//!   (docs/validation.md).

mod common;

use std::sync::OnceLock;

use macsph_solver::metrics::surge_front;

const A: f64 = 0.05715;
const G: f64 = 9.81;

/// What the run read: `(T, Z, Martin & Moyce's Z)` at the experiment's front times,
/// `(T, Z, the peer's Z)` at the peer's, and `H / H_MM − 1` at the experiment's height times.
struct Readings {
    front: Vec<(f64, f64, f64)>,
    peer: Vec<(f64, f64, f64)>,
    height: Vec<f64>,
}

#[derive(Clone, Copy)]
enum Point {
    Front,
    Peer,
    Height,
}

fn readings() -> &'static Readings {
    static RUN: OnceLock<Readings> = OnceLock::new();
    RUN.get_or_init(|| {
        let refs = common::references();
        let mm = refs.martin_moyce().unwrap_or_else(|e| panic!("{e:#}"));
        let peer = refs
            .splishsplash_dam_break_front()
            .unwrap_or_else(|e| panic!("{e:#}"));
        let mut world = common::world("dam_break.toml");
        let (front_scale, height_scale) = ((2.0 * G / A).sqrt(), (G / A).sqrt());
        // (time in s, reference, kind), in time order.
        let mut points: Vec<(f64, f64, Point)> = mm
            .front
            .iter()
            .filter(|r| r.0 <= 2.5)
            .map(|&(t, z)| (t / front_scale, z, Point::Front))
            .chain(
                // From the first step on: the front is read from the neighbour grid, which the
                // world builds in its first step.
                peer.iter()
                    .filter(|r| r.0 > 0.0 && r.0 <= 2.5)
                    .map(|&(t, z)| (t / front_scale, z, Point::Peer)),
            )
            .chain(
                mm.height
                    .iter()
                    .filter(|r| r.0 <= 5.25)
                    .map(|&(tau, h)| (tau / height_scale, h, Point::Height)),
            )
            .collect();
        points.sort_by(|p, q| p.0.total_cmp(&q.0));
        let mut r = Readings {
            front: Vec::new(),
            peer: Vec::new(),
            height: Vec::new(),
        };
        for (t, reference, kind) in points {
            while world.time() < t {
                world.step().unwrap_or_else(|e| panic!("{e}"));
            }
            let front = match kind {
                Point::Front => Some((&mut r.front, "Martin & Moyce")),
                Point::Peer => Some((&mut r.peer, "SPlisHSPlasH")),
                Point::Height => None,
            };
            match front {
                Some((list, whose)) => {
                    let z = surge_front(&world) as f64 / A;
                    eprintln!(
                        "T = {:.2}: Z = {z:.3} ({whose} {reference:.3}), {:+.1} %",
                        t * front_scale,
                        100.0 * (z / reference - 1.0)
                    );
                    list.push((t * front_scale, z, reference));
                }
                None => {
                    let h = world.gauge_heights()[0] as f64 / (2.0 * A);
                    eprintln!(
                        "tau = {:.2}: H = {h:.3} (Martin & Moyce {reference:.2}), {:+.1} %",
                        t * height_scale,
                        100.0 * (h / reference - 1.0)
                    );
                    r.height.push(h / reference - 1.0);
                }
            }
        }
        r
    })
}

fn rms(errors: impl Iterator<Item = f64>) -> f64 {
    let e: Vec<f64> = errors.collect();
    (e.iter().map(|e| e * e).sum::<f64>() / e.len() as f64).sqrt()
}

#[test]
fn the_residual_height_follows_martin_moyce() {
    let height = &readings().height;
    assert!(height.len() >= 12);
    let rms = rms(height.iter().copied());
    eprintln!("H(tau) RMS {:.1} %", 100.0 * rms);
    assert!(
        rms <= 0.10,
        "H(tau) is {:.1} % RMS off Martin & Moyce",
        100.0 * rms
    );
}

#[test]
fn the_front_advances_at_martin_moyces_speed_after_the_collapse() {
    let front = &readings().front;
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
    let peer = &readings().peer;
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
