//! No fluid particle ever leaves the container or enters a solid, in any bundled SPH scene.

mod common;

use macsph_solver::world::World;

fn run_steps(mut world: World, steps: usize, name: &str) -> World {
    for k in 0..steps {
        world.step().unwrap_or_else(|e| panic!("{name}: {e}"));
        common::assert_contained(&world, &format!("{name} step {k}"));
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
        ("bowl_drop.toml", 100),
        ("dam_break_cylinder.toml", 150),
        ("tilted_vessel.toml", 100),
    ] {
        let world = common::world(name);
        if world.mode() != macsph_solver::scene::Mode::Sph {
            continue;
        }
        run_steps(world, steps, name);
    }
}
