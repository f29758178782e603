//! No fluid particle ever leaves the container or enters a solid, in any bundled SPH scene,
//! including one with a solid box in the flow.

mod common;

use macsph::world::World;

fn assert_contained(world: &World, context: &str) {
    for (i, x) in world.particles.x.iter().enumerate() {
        assert!(
            world.walls.container.contains(*x),
            "{context}: particle {} at {x:?} outside the container",
            world.particles.id[i]
        );
        for s in &world.walls.solids {
            assert!(
                !s.contains_strict(*x, 0.0),
                "{context}: particle {} at {x:?} inside a solid",
                world.particles.id[i]
            );
        }
    }
}

fn run_steps(mut world: World, steps: usize, name: &str) -> World {
    for k in 0..steps {
        world.step().unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_contained(&world, &format!("{name} step {k}"));
    }
    world
}

#[test]
fn bundled_sph_scenes_keep_every_particle_inside() {
    for (name, steps) in [
        ("dam_break.toml", 1500),
        ("hydrostatic.toml", 300),
        ("drop.toml", 60),
        ("bench_block.toml", 60),
    ] {
        let world = common::world(name);
        if world.mode != macsph::scene::Mode::Sph {
            continue;
        }
        run_steps(world, steps, name);
    }
}

#[test]
fn a_fast_jet_into_a_solid_box_and_a_corner_never_leaks() {
    let text = r#"
[container]
min = [0.0, 0.0, 0.0]
max = [0.3, 0.2, 0.03]

[[solid]]
min = [0.15, 0.0, 0.0]
max = [0.2, 0.08, 0.03]

[particles]
spacing = 0.004

[fluid]
speed_of_sound = 40.0

[[block]]
name = "jet"
box = { min = [0.0, 0.0, 0.0], max = [0.06, 0.06, 0.03] }
velocity = [4.0, 0.0, 0.0]

[time]
end = 0.2

[effects]
gravity = {}
viscosity = { model = "artificial", alpha = 0.05 }
"#;
    let mut world = common::world_from(text);
    let e0 = world.kinetic_energy() + world.potential_energy();
    let mut e_max = e0;
    for k in 0..2500 {
        world.step().unwrap_or_else(|e| panic!("jet: {e}"));
        assert_contained(&world, &format!("jet step {k}"));
        e_max = e_max.max(world.kinetic_energy() + world.potential_energy());
    }
    // No energy enters: the impact on the box may only dissipate it.
    assert!(e_max <= e0 * 1.001, "energy rose from {e0} J to {e_max} J");
    let e_end = world.kinetic_energy() + world.potential_energy();
    assert!(
        e_end < 0.8 * e0,
        "the impact dissipated almost nothing: {e0} J -> {e_end} J"
    );
}
