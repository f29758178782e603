//! The SPH band following the surface (`[mixed.follow]`), on the drop at twice the bundled
//! spacing (about 9 000 particles, the MAC cell 0.025 m).
//!
//! - While the crater forms and the band drops under it, the layout's rule holds at every step:
//!   every particle within `2h` of an interpolated node is SPH-treated, and the grid's cells are
//!   prescribed exactly from each column's node row up.
//! - The symptom it was built for: with the band fixed at `l`, the crater's floor reaches the
//!   grid's nodes and gets no rebound, and the centre gauge under the drop parts from the
//!   pure-SPH run. Following the surface, it stays with it: within the spread of pure SPH's
//!   own runs with the Courant factor nudged in the seventh digit.
//! - Two runs of a following band are bitwise equal: its rules compare sums with thresholds.

mod common;

use macsph_solver::mac::CellKind;
use macsph_solver::world::World;

/// `scenes/drop.toml` at spacing 0.02 m in `mode`, the band following the surface or not.
fn coarse_drop(mode: &str, follow: bool) -> World {
    common::coarse_world("drop.toml", mode, |text| {
        let text = if follow {
            text
        } else {
            text.replacen("[mixed.follow]\n", "", 1)
        };
        assert_eq!(text.contains("[mixed.follow]"), follow);
        text
    })
}

/// The first broken rule of the layout under a moving band, if any.
fn layout_fault(world: &World) -> Option<String> {
    let c = world.coupling().unwrap();
    let grid = world.mac_grid().unwrap();
    let (nx, nz) = c.band.columns();
    let [_, ny, _] = grid.dims();
    for k in 0..nz {
        for i in 0..nx {
            let from = c.band.node_row(i, k);
            for j in 1..=ny {
                let kind = grid.cell_kind(i + 1, j, k + 1);
                let want = if j >= from {
                    CellKind::Prescribed
                } else {
                    CellKind::Fluid
                };
                if kind != want {
                    return Some(format!(
                        "column ({i}, {k}) with node row {from}: cell row {j} is {kind:?}"
                    ));
                }
            }
        }
    }
    let p = world.particles();
    let support2 = world.kernel().support * world.kernel().support;
    let active: Vec<_> = (c.nodes.nodes.iter().zip(&c.nodes.active))
        .filter_map(|(n, &on)| on.then_some(n))
        .collect();
    for a in (0..p.len()).filter(|&a| !p.class[a].is_sph_treated()) {
        for node in &active {
            if (p.x[a] - node.x).length_squared() < support2 {
                return Some(format!(
                    "particle {} ({:?}) at {:?} is within 2h of the node at {:?}",
                    p.id[a], p.class[a], p.x[a], node.x
                ));
            }
        }
    }
    None
}

#[test]
fn nodes_see_only_sph_treated_particles_while_the_band_follows_the_crater() {
    let mut world = coarse_drop("mixed", true);
    let n0 = world.particles().len();
    let m0 = world.total_mass();
    let mut deepest = 0;
    let mut columns = 0;
    let mut checked = 0;
    while world.time() < 0.45 {
        world.step().unwrap_or_else(|e| panic!("{e}"));
        let band = &world.coupling().unwrap().band;
        deepest = deepest.max(band.deepest());
        columns = columns.max(band.dropped_columns());
        if world.step_count().is_multiple_of(5) || !band.changed.is_empty() {
            if let Some(fault) = layout_fault(&world) {
                panic!(
                    "step {} (t = {:.4} s): {fault}",
                    world.step_count(),
                    world.time()
                );
            }
            checked += 1;
        }
    }
    println!(
        "checked {checked} steps; deepest drop {deepest} cells; at most {columns} columns dropped"
    );
    assert!(deepest >= 1, "the band never dropped under the crater");
    assert!(
        columns < 400 / 2,
        "{columns} of 400 columns dropped: the band should follow the crater, not the pool"
    );
    assert_eq!(world.particles().len(), n0);
    assert_eq!(world.total_mass(), m0);
}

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

#[test]
fn a_following_band_repeats_bit_for_bit() {
    // The band's rules compare liquid fractions with thresholds: a run that summed in another
    // order could drop a column one step earlier and part from the first for good.
    let run = || {
        let mut w = coarse_drop("mixed", true);
        while w.time() < 0.26 {
            w.step().unwrap_or_else(|e| panic!("{e}"));
        }
        w
    };
    let (a, b) = (run(), run());
    let band = |w: &World| w.coupling().unwrap().band.dropped();
    assert!(!band(&a).is_empty(), "the band has dropped by 0.26 s");
    assert_eq!(band(&a), band(&b));
    assert_eq!(a.step_count(), b.step_count());
    for i in 0..a.particles().len() {
        assert_eq!(a.particles().id[i], b.particles().id[i]);
        assert_eq!(
            a.particles().x[i].to_array().map(f32::to_bits),
            b.particles().x[i].to_array().map(f32::to_bits),
            "particle {}",
            a.particles().id[i]
        );
    }
}

#[test]
fn the_grid_step_beside_the_far_forces_changes_no_bit() {
    // Beside the grid step, the neighbour pass computes the particles no MIXB particle can
    // reach; the rest wait for the grid's MIXB velocities. A particle put on the wrong side
    // would see last step's MIXB velocity, one on neither side would keep last step's force.
    let run = |beside: bool| {
        let mut w = coarse_drop("mixed", true);
        w.set_grid_beside_forces(beside);
        while w.time() < 0.26 {
            w.step().unwrap_or_else(|e| panic!("{e}"));
        }
        w
    };
    let (a, b) = (run(true), run(false));
    let names = |w: &World| {
        w.plan()
            .stages
            .iter()
            .map(|s| s.stage.name())
            .collect::<Vec<_>>()
    };
    assert!(names(&a).contains(&"mac_step_beside_far_forces"));
    assert!(names(&b).contains(&"mac_momentum_poisson"));
    assert!(!a.coupling().unwrap().band.dropped().is_empty());
    assert_eq!(a.step_count(), b.step_count());
    let bits = |v: glam::Vec3| v.to_array().map(f32::to_bits);
    for i in 0..a.particles().len() {
        let (pa, pb) = (a.particles(), b.particles());
        let id = pa.id[i];
        assert_eq!(id, pb.id[i]);
        assert_eq!(bits(pa.x[i]), bits(pb.x[i]), "x of particle {id}");
        assert_eq!(
            bits(pa.v_half[i]),
            bits(pb.v_half[i]),
            "v½ of particle {id}"
        );
        assert_eq!(bits(pa.a[i]), bits(pb.a[i]), "a of particle {id}");
        assert_eq!(
            pa.rho[i].to_bits(),
            pb.rho[i].to_bits(),
            "ρ of particle {id}"
        );
    }
}
