//! `effects.wall_friction` acts on the walls the scene names, and on every wall when it names
//! none.

mod common;

use common::scene::tank;

fn scene() -> String {
    tank([0.2, 0.2, 0.1], 0.02)
        .mode("sph")
        .block("water", [0.0, 0.0, 0.0], [0.1, 0.1, 0.1])
        .gravity()
        .text()
}

fn rough_walls(friction: &str) -> (usize, usize, usize) {
    let text = scene().replace("gravity = {}", &format!("gravity = {{}}\n{friction}"));
    let world = common::world_from(&text);
    let b = world.boundary();
    let below = |k: usize| b.packed[k].y < 0.0;
    let rough = (0..b.len()).filter(|&k| b.rough[k]).count();
    let rough_below = (0..b.len()).filter(|&k| b.rough[k] && below(k)).count();
    let below_floor = (0..b.len()).filter(|&k| below(k)).count();
    (rough, rough_below, below_floor)
}

#[test]
fn friction_on_the_floor_acts_on_the_floor_particles_alone() {
    let (rough, rough_below, below_floor) =
        rough_walls("wall_friction = { alpha = 0.2, walls = [\"y_min\"] }");
    assert!(below_floor > 0);
    assert_eq!(rough_below, below_floor, "every floor particle is rough");
    assert_eq!(rough, below_floor, "no particle of another wall is rough");
}

#[test]
fn friction_without_a_list_acts_on_every_wall() {
    let world = common::world_from(&scene().replace(
        "gravity = {}",
        "gravity = {}\nwall_friction = { alpha = 0.2 }",
    ));
    assert!(world.boundary().rough.iter().all(|&r| r));
    let (rough, _, below_floor) = rough_walls("wall_friction = { alpha = 0.2 }");
    assert!(rough > 2 * below_floor);
}

#[test]
fn explain_names_the_walls_the_friction_acts_on() {
    let with = |friction: &str| {
        common::world_from(&scene().replace("gravity = {}", &format!("gravity = {{}}\n{friction}")))
            .effect_lines()
            .into_iter()
            .find(|l| l.starts_with("wall_friction"))
            .expect("a wall_friction line")
    };
    let floor = with("wall_friction = { alpha = 0.2, walls = [\"y_min\", \"solids\"] }");
    assert!(floor.ends_with("on y_min, solids"), "{floor}");
    let every = with("wall_friction = { alpha = 0.2 }");
    assert!(every.ends_with("on every wall"), "{every}");
}
