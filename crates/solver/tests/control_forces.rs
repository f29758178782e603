//! A force on one particle set moves that set and leaves a distant set nearly still (what the
//! liquid between them transmits), whatever the class of the set's particles: SPH particles
//! take the acceleration, MAC-class markers through the grid (in a `mac` run and in the bulk of
//! a `mixed` one).

mod common;

use glam::DVec3;
use macsph_solver::particles::ParticleClass;
use macsph_solver::sets;
use macsph_solver::world::World;

/// A shallow pool with two blocks of its own particles 0.28 m apart.
const POOL: &str = r#"
[container]
min = [0.0, 0.0, 0.0]
max = [0.4, 0.4, 0.1]

[particles]
spacing = 0.02

[fluid]
speed_of_sound = 20.0

[[block]]
name = "pool"
box = { min = [0.0, 0.0, 0.0], max = [0.4, 0.12, 0.1] }

[[block]]
name = "left"
box = { min = [0.02, 0.04, 0.02], max = [0.1, 0.12, 0.08] }

[[block]]
name = "right"
box = { min = [0.3, 0.04, 0.02], max = [0.38, 0.12, 0.08] }

[effects]
gravity = {}
viscosity = { model = "artificial", alpha = 0.02 }
"#;

/// A long closed tank filled with water on the MAC grid alone, two blocks at its ends.
const TANK: &str = r#"
mode = "mac"

[container]
min = [0.0, 0.0, 0.0]
max = [0.8, 0.2, 0.2]

[particles]
spacing = 0.025

[[block]]
name = "water"
box = { min = [0.0, 0.0, 0.0], max = [0.8, 0.2, 0.2] }

[[block]]
name = "left"
box = { min = [0.0, 0.05, 0.05], max = [0.1, 0.15, 0.15] }

[[block]]
name = "right"
box = { min = [0.7, 0.05, 0.05], max = [0.8, 0.15, 0.15] }

[time]
max_dt = 0.005

[mac]
cell_size = 0.05
"#;

/// A deep pool in the mixed model: two blocks in its MAC bulk, 0.4 m apart.
const DEEP: &str = r#"
mode = "mixed"

[container]
min = [0.0, 0.0, 0.0]
max = [0.6, 0.5, 0.16]

[particles]
spacing = 0.02

[fluid]
speed_of_sound = 25.0

[[block]]
name = "pool"
box = { min = [0.0, 0.0, 0.0], max = [0.6, 0.4, 0.16] }

[[block]]
name = "left"
box = { min = [0.04, 0.02, 0.02], max = [0.16, 0.12, 0.14] }

[[block]]
name = "right"
box = { min = [0.44, 0.02, 0.02], max = [0.56, 0.12, 0.14] }

[effects]
gravity = {}
viscosity = { model = "artificial", alpha = 0.02 }

[mac]
wall = "free_slip"

[mixed]
depth = 0.12
"#;

fn centre(world: &World, name: &str) -> DVec3 {
    let k = world.sets().iter().position(|s| s == name).expect("set");
    sets::stats(world.particles(), k + 1)[k].com
}

/// Run to `t`, returning how far `left` and `right` moved.
fn displacements(mut world: World, t: f64) -> (DVec3, DVec3) {
    let (l0, r0) = (centre(&world, "left"), centre(&world, "right"));
    while world.time() < t {
        world.step().expect("step");
    }
    (centre(&world, "left") - l0, centre(&world, "right") - r0)
}

#[test]
fn force_on_one_sph_set_moves_it_and_not_a_distant_set() {
    let script = "[[force]]\nset = \"left\"\nacceleration = [0.0, 30.0, 0.0]\nend = 0.1\n";
    let pushed = common::world_from(&format!("{POOL}\n{script}"));
    let (dl, dr) = displacements(pushed, 0.1);
    let (ql, qr) = displacements(common::world_from(POOL), 0.1);
    // Net 20 m/s² up on the block (its weight stays carried by the pool while it is in it):
    // about 0.1 m in 0.1 s.
    assert!(
        dl.y - ql.y > 0.05,
        "pushed set rose {} m (unpushed {})",
        dl.y,
        ql.y
    );
    assert!(
        (dr - qr).length() < 0.1 * (dl - ql).length(),
        "distant set moved {:?} m against {:?} m at rest and {:?} m for the pushed set",
        dr,
        qr,
        dl
    );
}

#[test]
fn force_on_a_set_of_mac_markers_reaches_the_grid() {
    let w = common::world_from(TANK);
    assert!(w.particles().class.iter().all(|&c| c == ParticleClass::Mac));
    let script = "[[force]]\nset = \"left\"\nacceleration = [0.0, 2.0, 0.0]\nend = 0.1\n";
    let (dl, dr) = displacements(common::world_from(&format!("{TANK}\n{script}")), 0.1);
    let (ql, qr) = displacements(w, 0.1);
    // At rest the tank does not move at all.
    assert!(ql.length() < 1e-6 && qr.length() < 1e-6, "{ql:?} {qr:?}");
    // The pushed markers rise: the liquid round them is pushed as a body, and the closed tank
    // sends it round, so they rise less than a free body (a·t²/2 = 10 mm).
    assert!(dl.y > 2e-3, "pushed markers rose {} m", dl.y);
    assert!(
        dr.length() < 0.1 * dl.length(),
        "distant markers moved {dr:?} m, the pushed ones {dl:?} m"
    );
}

#[test]
fn force_on_a_deep_set_in_a_mixed_run_reaches_the_grid() {
    let w = common::world_from(DEEP);
    let k = w.sets().iter().position(|s| s == "left").unwrap();
    let p = w.particles();
    assert!(
        (0..p.len())
            .filter(|&i| p.sets[i] & (1 << k) != 0)
            .all(|i| p.class[i] == ParticleClass::Mac),
        "the set lies in the MAC bulk"
    );
    let script = "[[force]]\nset = \"left\"\nacceleration = [0.0, 5.0, 0.0]\nend = 0.1\n";
    let (dl, dr) = displacements(common::world_from(&format!("{DEEP}\n{script}")), 0.1);
    let (ql, qr) = displacements(w, 0.1);
    // At rest the bulk hardly moves (the band's acoustic noise: micrometres).
    assert!(ql.length() < 1e-4 && qr.length() < 1e-4, "{ql:?} {qr:?}");
    assert!(dl.y > 2e-3, "pushed markers rose {} m", dl.y);
    assert!(
        dr.length() < 0.1 * dl.length(),
        "distant markers moved {dr:?} m, the pushed ones {dl:?} m"
    );
}
