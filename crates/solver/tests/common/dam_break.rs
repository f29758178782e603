//! The dam break's run against Martin & Moyce (1952) and against an independent solver, at the
//! bundled scene's resolution (a/20), walls frictionless, shared by the quick tier
//! (`tests/dam_break.rs`: to τ = 2.45) and the long tier (`crates/validation/tests/dam_break.rs`:
//! to τ = 5.25).

use macsph_solver::metrics::surge_front;

const A: f64 = 0.05715;
const G: f64 = 9.81;

/// What the run read: `(T, Z, Martin & Moyce's Z)` at the experiment's front times,
/// `(T, Z, the peer's Z)` at the peer's, and `H / H_MM − 1` at the experiment's height times.
pub struct Readings {
    pub front: Vec<(f64, f64, f64)>,
    pub peer: Vec<(f64, f64, f64)>,
    pub height: Vec<f64>,
}

#[derive(Clone, Copy)]
enum Point {
    Front,
    Peer,
    Height,
}

/// The bundled dam break run to `tau_max` (`τ = t·sqrt(g/a)`), read at every tabulated point
/// up to it: the fronts for `T ≤ 2.5` (reached at `τ ≈ 1.8`), the heights for `τ ≤ tau_max`.
pub fn readings(tau_max: f64) -> Readings {
    {
        let refs = super::references();
        let mm = refs.martin_moyce().unwrap_or_else(|e| panic!("{e:#}"));
        let peer = refs
            .splishsplash_dam_break_front()
            .unwrap_or_else(|e| panic!("{e:#}"));
        let mut world = super::world("dam_break.toml");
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
                    .filter(|r| r.0 <= tau_max)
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
    }
}

pub fn rms(errors: impl Iterator<Item = f64>) -> f64 {
    let e: Vec<f64> = errors.collect();
    (e.iter().map(|e| e * e).sum::<f64>() / e.len() as f64).sqrt()
}

/// `H(τ)` within 10 % RMS of Martin & Moyce over the `points` or more tabulated heights read.
pub fn assert_the_height_follows_martin_moyce(r: &Readings, points: usize) {
    assert!(r.height.len() >= points, "{} heights read", r.height.len());
    let rms = rms(r.height.iter().copied());
    eprintln!(
        "H(tau) RMS {:.1} % over {} points",
        100.0 * rms,
        r.height.len()
    );
    assert!(
        rms <= 0.10,
        "H(tau) is {:.1} % RMS off Martin & Moyce",
        100.0 * rms
    );
}
