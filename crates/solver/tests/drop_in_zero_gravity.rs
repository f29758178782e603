//! A block of liquid in zero gravity: surface tension (Akinci et al. 2013) pulls it towards a
//! sphere, and XSPH smoothing damps the oscillation that follows; neither moves the centre of
//! mass or creates momentum.

mod common;

use glam::DVec3;
use macsph_solver::world::World;

fn block(effects: &str) -> World {
    common::world_from(&format!(
        r#"
[container]
min = [0.0, 0.0, 0.0]
max = [0.3, 0.2, 0.2]

[particles]
spacing = 0.005

[fluid]
speed_of_sound = 10.0

[[block]]
name = "liquid"
box = {{ min = [0.11, 0.08, 0.08], max = [0.19, 0.12, 0.12] }}

[effects]
{effects}
"#
    ))
}

/// Standard deviation of the positions along each axis, metres.
fn spread(w: &World) -> DVec3 {
    let x = &w.particles().x;
    let n = x.len() as f64;
    let mean = x.iter().map(|p| p.as_dvec3()).sum::<DVec3>() / n;
    let var = x
        .iter()
        .map(|p| {
            let d = p.as_dvec3() - mean;
            d * d
        })
        .sum::<DVec3>()
        / n;
    DVec3::new(var.x.sqrt(), var.y.sqrt(), var.z.sqrt())
}

/// Total momentum `Σ m v` (of the half-step velocities that move the particles), kg·m/s,
/// and the sum of `m |v|`, its scale.
fn momentum(w: &World) -> (DVec3, f64) {
    let p = w.particles();
    p.v_half
        .iter()
        .zip(&p.mass)
        .fold((DVec3::ZERO, 0.0), |(sum, scale), (v, &m)| {
            let mv = v.as_dvec3() * m as f64;
            (sum + mv, scale + mv.length())
        })
}

fn centre(w: &World) -> DVec3 {
    let x = &w.particles().x;
    x.iter().map(|p| p.as_dvec3()).sum::<DVec3>() / x.len() as f64
}

const STEPS: usize = 1500;

fn run(effects: &str) -> (World, DVec3) {
    let (w, s0, _) = run_with_energy(effects);
    (w, s0)
}

/// The world after [`STEPS`], its initial spread and its mean kinetic energy over the last
/// third of the run (J).
fn run_with_energy(effects: &str) -> (World, DVec3, f64) {
    let mut w = block(effects);
    let s0 = spread(&w);
    let mut energy = Vec::new();
    for k in 0..STEPS {
        w.step().unwrap_or_else(|e| panic!("{e}"));
        if 3 * k >= 2 * STEPS {
            energy.push(w.kinetic_energy());
        }
    }
    let mean = energy.iter().sum::<f64>() / energy.len() as f64;
    (w, s0, mean)
}

/// Momentum must stay at round-off and the centre of mass where it was.
fn assert_conserved(w: &World) {
    let (p, scale) = momentum(w);
    let drift = (centre(w) - centre(&block(""))).length();
    println!(
        "momentum |Σ m v| = {:.3e} against Σ m|v| = {scale:.3e}; centre drift {drift:.3e} m",
        p.length()
    );
    assert!(
        scale > 0.0 && p.length() < 1e-6 * scale,
        "momentum {p:?} against {scale:e}"
    );
    assert!(drift < 1e-6, "centre of mass drifted {drift:e} m");
}

#[test]
fn a_long_block_in_zero_gravity_rounds_up_under_surface_tension() {
    let (plain, s0) = run("viscosity = { model = \"artificial\", alpha = 0.05 }");
    let (tense, _) = run(
        "viscosity = { model = \"artificial\", alpha = 0.05 }\nsurface_tension = { gamma = 1.0 }",
    );
    let ratio = |s: DVec3| s.x / s.y.max(s.z);
    println!(
        "spread x / max(y, z): start {:.3}, without tension {:.3}, with tension {:.3} after {STEPS} steps ({:.3} s)",
        ratio(s0),
        ratio(spread(&plain)),
        ratio(spread(&tense)),
        tense.time()
    );
    assert!((ratio(s0) - 2.0).abs() < 0.05, "a 2:1:1 block");
    assert!(
        (ratio(spread(&plain)) - ratio(s0)).abs() < 0.02,
        "without tension nothing pulls the block into shape"
    );
    assert!(
        ratio(spread(&tense)) < 1.3,
        "surface tension must round the block towards a sphere (ratio 1)"
    );
    // The block is symmetric in y and z, and so is every sum in exact arithmetic; in floating
    // point the neighbour pass sums y and z neighbours in different orders, and the particles'
    // lattice, unstable under pressure, amplifies that rounding into disorder. One run's
    // asymmetry is therefore one draw of that rounding: at the half-support neighbour cells it
    // measured −1.14 % at the scene's Courant factor and −0.03 % and −0.18 % with it nudged in
    // the seventh digit. A systematic asymmetry (a term that treats y and z differently) would be
    // in every draw, so the mean of the signed asymmetry over three draws must stay within 1 %.
    let tension =
        "viscosity = { model = \"artificial\", alpha = 0.05 }\nsurface_tension = { gamma = 1.0 }";
    let draws: Vec<f64> = [spread(&tense)]
        .into_iter()
        .chain(["0.2499999", "0.2500001"].map(|cfl| {
            let effects = format!("{tension}\n\n[time]\ncfl = {cfl}");
            spread(&run(&effects).0)
        }))
        .map(|s| s.y / s.z - 1.0)
        .collect();
    let mean = draws.iter().sum::<f64>() / draws.len() as f64;
    println!(
        "y-z asymmetry of the spread in three draws: {:.3?} %, mean {:.3} %",
        draws.iter().map(|a| a * 100.0).collect::<Vec<_>>(),
        mean * 100.0
    );
    assert!(
        mean.abs() < 0.01,
        "the block's y-z symmetry is kept up to rounding: mean asymmetry {:.3} % over the draws {:.3?} %",
        mean * 100.0,
        draws.iter().map(|a| a * 100.0).collect::<Vec<_>>()
    );

    // Pair forces are antisymmetric: no drift of the centre of mass, no momentum made.
    assert_conserved(&tense);
}

#[test]
fn xsph_damps_the_oscillation_of_a_drop_and_keeps_its_momentum() {
    let tension = "surface_tension = { gamma = 1.0 }";
    let (_, _, free) = run_with_energy(tension);
    let (smoothed, _, damped) = run_with_energy(&format!(
        "{tension}\nviscosity = {{ model = \"xsph\", epsilon = 0.1 }}"
    ));
    println!("mean kinetic energy over the last third: inviscid {free:.3e} J, xsph {damped:.3e} J");
    assert!(free > 0.0);
    assert!(
        damped < 0.5 * free,
        "XSPH smoothing must damp the drop's oscillation: {damped:e} J against {free:e} J"
    );
    assert_conserved(&smoothed);
}
