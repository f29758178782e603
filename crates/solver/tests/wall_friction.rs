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

#[test]
fn friction_on_a_named_solid_acts_on_that_solids_particles_alone() {
    let text = scene().replace(
        "gravity = {}",
        "gravity = {}\nwall_friction = { alpha = 0.2, walls = [\"rock\"] }",
    )
        + "\n[[solid]]\nname = \"step\"\nmin = [0.12, 0.0, 0.0]\nmax = [0.16, 0.04, 0.1]\n\
         \n[[solid]]\nname = \"rock\"\nsphere = { center = [0.15, 0.12, 0.05], radius = 0.03 }\n";
    let world = common::world_from(&text);
    let b = world.boundary();
    let of = |owner: u16| (0..b.len()).filter(move |&k| b.owner[k] == owner);
    let rock = of(2).count();
    assert!(
        rock > 0 && of(1).count() > 0,
        "both solids have wall particles"
    );
    assert!(
        of(2).all(|k| b.rough[k]),
        "every particle of the rock is rough"
    );
    assert_eq!(
        b.rough.iter().filter(|&&r| r).count(),
        rock,
        "no particle of the step or the container is rough"
    );
}
