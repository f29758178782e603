//! The SPH band following the surface (`[mixed.follow]`) on the drop at twice the bundled spacing
//! (about 9 000 particles, the MAC cell 0.025 m), against the symptom it was built for: with the
//! band fixed at `l`, the crater's floor reaches the grid's nodes and gets no rebound, and the
//! centre gauge under the drop parts from the pure-SPH run. Following the surface, it stays with
//! it: within the spread of pure SPH's own runs with the Courant factor nudged in the seventh
//! digit. Five runs of the coarse drop to 0.44 s. The quick tier checks the band's layout rule
//! and its bit-for-bit repeatability (`crates/solver/tests/mixed_band.rs`).

mod common;

use common::mixed_runs::coarse_drop;
use macsph_solver::world::World;

/// Largest `|a − b|` of the centre gauge (metres) between two runs stepped to the same times,
/// sampled every 0.01 s over `[0.2, 0.44]` s: from the impact's crater to the start of its jet.
fn centre_gauge(world: &mut World) -> Vec<f32> {
    let centre = world
        .gauges()
        .iter()
        .position(|g| g.name == "centre")
        .expect("the drop has a centre gauge");
    let mut out = Vec::new();
    let mut next = 0.2;
    while world.time() < 0.44 {
        world.step().unwrap_or_else(|e| panic!("{e}"));
        if world.time() >= next {
            out.push(world.gauge_heights()[centre]);
            next += 0.01;
        }
    }
    out
}

/// The Courant factors of pure SPH's other draws: the scene's 0.25 off in the seventh digit.
/// The flow is chaotic once the drop lands, so these sum the same physics in another rounding
/// and measure how far pure SPH moves from itself.
const DRAWS: [&str; 2] = ["cfl = 0.2499999\n", "cfl = 0.2500001\n"];

/// The following band may differ from pure SPH by pure SPH's own spread plus this much, m: a
/// twentieth of the particle spacing, under what the gauge resolves.
const MARGIN: f32 = 1e-3;

#[test]
fn crater_floor_rebounds_when_the_band_follows_the_surface() {
    let sph = centre_gauge(&mut coarse_drop("sph", true));
    let worst = |run: &[f32]| {
        run.iter()
            .zip(&sph)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0f32, f32::max)
    };
    let spread = DRAWS
        .iter()
        .map(|cfl| {
            let mut w = common::coarse_world("drop.toml", "sph", |text| {
                assert!(text.contains("cfl = 0.25\n"));
                text.replacen("cfl = 0.25\n", cfl, 1)
            });
            worst(&centre_gauge(&mut w))
        })
        .fold(0.0f32, f32::max);
    let fixed = centre_gauge(&mut coarse_drop("mixed", false));
    let follow = centre_gauge(&mut coarse_drop("mixed", true));
    let (e_fixed, e_follow) = (worst(&fixed), worst(&follow));
    let depth = sph.iter().copied().fold(f32::INFINITY, f32::min);
    println!(
        "crater floor (sph) {depth:.4} m; centre gauge against sph: pure SPH's other draws \
         {:.1} mm, fixed band {:.1} mm, following band {:.1} mm",
        spread * 1e3,
        e_fixed * 1e3,
        e_follow * 1e3
    );
    // The pure-SPH crater is deeper than the fixed band's nodes can follow.
    let c = coarse_drop("mixed", false);
    let lay = *c.coupling().unwrap().layout();
    assert!(depth < lay.node_height() as f32 + 2.0 * lay.h);
    // Following, the gauge stays within 5 % of the pool's depth (0.27 m) of the SPH run's.
    assert!(
        e_follow < 0.05 * 0.27,
        "following band: the centre gauge parts from sph by {:.1} mm",
        e_follow * 1e3
    );
    // Following, the mixed run is another draw of pure SPH: no farther from it than pure SPH
    // with its Courant factor nudged in the seventh digit, plus the margin. (At this spacing
    // the fixed band is about as close: following against fixed measured 1.0 against 1.9 mm
    // with pure SPH's draws 0.9 mm apart, 1.5 against 1.5 mm with them 1.8 mm apart, and 2.5
    // against 3.7 mm, under three summation orders of the neighbour pass; so the test claims no
    // order between the two. At the bundled spacing the fixed band's crater does not come
    // back: docs/benchmarks.md.)
    assert!(
        e_follow <= spread + MARGIN,
        "following band: {:.1} mm from pure SPH, beyond pure SPH's own spread {:.1} mm + {:.1} mm",
        e_follow * 1e3,
        spread * 1e3,
        MARGIN * 1e3
    );
}
