//! The SPH band following the surface (`[mixed.follow]`), on the drop at twice the bundled
//! spacing (about 9 000 particles, the MAC cell 0.025 m).
//!
//! - While the crater forms and the band drops under it, the layout's rule holds at every step:
//!   every particle within `2h` of an interpolated node is SPH-treated, and the grid's cells are
//!   prescribed exactly from each column's node row up.
//! - The symptom it was built for, in the long tier (`crates/validation/tests/mixed_band.rs`):
//!   following the surface, the crater's floor rebounds as in pure SPH.
//! - Two runs of a following band are bitwise equal: its rules compare sums with thresholds.

mod common;

use common::mixed_runs::coarse_drop;

use macsph_solver::mac::CellKind;
use macsph_solver::world::World;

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
