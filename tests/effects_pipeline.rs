//! The step is assembled from the effects a scene declares, and nothing else: an undeclared
//! effect has no stage, a bad declaration is refused, and a zero coefficient changes nothing
//! but the cost.

mod common;

use macsph::world::{Stage, World};

const BASE: &str = r#"
[container]
min = [0.0, 0.0, 0.0]
max = [0.2, 0.2, 0.02]

[particles]
spacing = 0.005

[fluid]
speed_of_sound = 20.0

[[block]]
name = "water"
box = { min = [0.0, 0.0, 0.0], max = [0.08, 0.12, 0.02] }
"#;

fn world(effects: &str, density: &str) -> World {
    common::world_from(&format!(
        "{BASE}\n[density]\n{density}\n\n[effects]\n{effects}\n"
    ))
}

fn stages(w: &World) -> Vec<Stage> {
    w.stages().iter().map(|s| s.stage).collect()
}

#[test]
fn only_declared_effects_have_stages() {
    let bare = world("", "shepard_every = 0\ndiffusion = 0.0");
    assert!(!stages(&bare).contains(&Stage::Gravity));
    assert!(!stages(&bare).contains(&Stage::Shepard));
    let forces = bare
        .stages()
        .iter()
        .find(|s| s.stage == Stage::SphForces)
        .expect("forces stage");
    assert_eq!(forces.origin, "sph solver", "no pair effect was declared");
    assert!(bare.effect_lines().is_empty());

    let full = world(
        "gravity = {}\nviscosity = { model = \"artificial\", alpha = 0.05 }\nwall_friction = { alpha = 0.1 }",
        "shepard_every = 10\ndiffusion = 0.1",
    );
    let s = stages(&full);
    assert!(s.contains(&Stage::Gravity) && s.contains(&Stage::Shepard));
    let forces = full
        .stages()
        .iter()
        .find(|s| s.stage == Stage::SphForces)
        .expect("forces stage");
    for part in ["viscosity", "wall_friction", "diffusion"] {
        assert!(
            forces.origin.contains(part),
            "{part} missing from `{}`",
            forces.origin
        );
    }
    assert_eq!(full.effect_lines().len(), 3);
    // Stage order is the algorithm's.
    let pos = |st| s.iter().position(|x| *x == st).expect("stage");
    assert!(pos(Stage::Neighbours) < pos(Stage::Pressure));
    assert!(pos(Stage::Pressure) < pos(Stage::SphForces));
    assert!(pos(Stage::SphForces) < pos(Stage::Gravity));
    assert!(pos(Stage::Gravity) < pos(Stage::Integrate));
}

#[test]
fn bad_effect_declarations_are_refused() {
    let text = |effects: &str| format!("{BASE}\n[effects]\n{effects}\n");
    let twice = macsph::scene::Scene::from_str(&text("gravity = {}\ngravity = {}")).unwrap_err();
    assert!(twice.line.is_some(), "{twice}");
    let unknown =
        macsph::scene::Scene::from_str(&text("surface_tension = { k = 1.0 }")).unwrap_err();
    assert!(unknown.to_string().contains("surface_tension"), "{unknown}");
    let model =
        macsph::scene::Scene::from_str(&text("viscosity = { model = \"magic\" }")).unwrap_err();
    assert!(model.to_string().contains("magic"), "{model}");
    let range = macsph::scene::Scene::from_str(&text(
        "viscosity = { model = \"artificial\", alpha = 2.0 }",
    ))
    .unwrap_err();
    assert_eq!(range.field, "effects.viscosity.alpha", "{range}");
    let friction =
        macsph::scene::Scene::from_str(&text("wall_friction = { alpha = -1.0 }")).unwrap_err();
    assert_eq!(friction.field, "effects.wall_friction.alpha", "{friction}");
}

#[test]
fn zero_coefficients_give_the_same_run_as_omitted_effects() {
    let run = |effects: &str| {
        let mut w = world(effects, "shepard_every = 0\ndiffusion = 0.1");
        for _ in 0..200 {
            w.step().unwrap_or_else(|e| panic!("{e}"));
        }
        w.particles
            .x
            .iter()
            .map(|x| x.to_array().map(f32::to_bits))
            .collect::<Vec<_>>()
    };
    let omitted = run("gravity = {}");
    let zeros = run("gravity = {}\nviscosity = { model = \"artificial\", alpha = 0.0 }\nwall_friction = { alpha = 0.0 }");
    assert_eq!(
        omitted, zeros,
        "a zero viscosity or friction changed the result"
    );
    let with = run("gravity = {}\nviscosity = { model = \"artificial\", alpha = 0.2 }");
    assert_ne!(
        omitted, with,
        "viscosity had no effect at all: the comparison proves nothing"
    );
}
