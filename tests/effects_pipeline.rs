//! The step is assembled from the effects a scene declares, and nothing else: an undeclared
//! effect has no stage and no memory, a bad declaration is refused, and a zero coefficient
//! changes nothing but the cost.

mod common;

use common::scene::tank;

use std::path::Path;

use macsph::stream::{self, decode_rrd, StreamArgs};
use macsph_solver::observe::Observer;
use macsph_solver::run::{self, RunOptions};
use macsph_solver::scene::{Scene, MAX_SURFACE_TENSION};
use macsph_solver::stage::Stage;
use macsph_solver::world::World;

fn base() -> String {
    tank([0.2, 0.2, 0.02], 0.005)
        .sound(20.0)
        .block("water", [0.0, 0.0, 0.0], [0.08, 0.12, 0.02])
        .text()
}

fn world(effects: &str, density: &str) -> World {
    common::world_from(&format!(
        "{}\n[density]\n{density}\n\n[effects]\n{effects}\n",
        base()
    ))
}

fn stages(w: &World) -> Vec<Stage> {
    w.plan().stages.iter().map(|s| s.stage).collect()
}

#[test]
fn only_declared_effects_have_stages() {
    let bare = world("", "shepard_every = 0\ndiffusion = 0.0");
    assert!(!stages(&bare).contains(&Stage::Gravity));
    assert!(!stages(&bare).contains(&Stage::Shepard));
    let bare_plan = bare.plan();
    let forces = bare_plan
        .stages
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
    let full_plan = full.plan();
    let forces = full_plan
        .stages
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
    // gravity, viscosity, wall friction, density diffusion.
    assert_eq!(full.effect_lines().len(), 4, "{:?}", full.effect_lines());
    // Stage order is the algorithm's.
    let pos = |st| s.iter().position(|x| *x == st).expect("stage");
    assert!(pos(Stage::Neighbours) < pos(Stage::Pressure));
    assert!(pos(Stage::Pressure) < pos(Stage::SphForces));
    assert!(pos(Stage::SphForces) < pos(Stage::Gravity));
    assert!(pos(Stage::Gravity) < pos(Stage::Integrate));
}

#[test]
fn assembled_step_is_exactly_what_the_scene_declares() {
    use Stage::*;
    let none = "shepard_every = 0\ndiffusion = 0.0";
    let cases: [(&str, &str, Vec<Stage>); 5] = [
        (
            "",
            none,
            vec![
                Reorder, Neighbours, Pressure, SphForces, TimeStep, Integrate, Walls, Checks,
            ],
        ),
        (
            "gravity = {}",
            "shepard_every = 30",
            vec![
                Reorder, Neighbours, Shepard, Pressure, SphForces, Gravity, TimeStep, Integrate,
                Walls, Checks,
            ],
        ),
        (
            "surface_tension = {}",
            none,
            vec![
                Reorder, Neighbours, Pressure, Normals, SphForces, TimeStep, Integrate, Walls,
                Checks,
            ],
        ),
        (
            "viscosity = { model = \"xsph\" }",
            none,
            vec![
                Reorder, Neighbours, Pressure, SphForces, TimeStep, Xsph, Integrate, Walls,
                Checks,
            ],
        ),
        (
            "gravity = {}\nviscosity = { model = \"xsph\", epsilon = 0.2 }\nsurface_tension = { gamma = 0.5 }",
            none,
            vec![
                Reorder, Neighbours, Pressure, Normals, SphForces, Gravity, TimeStep, Xsph,
                Integrate, Walls, Checks,
            ],
        ),
    ];
    for (effects, density, expected) in cases {
        let w = world(effects, density);
        let plan = w.plan();
        assert_eq!(plan.stage_list(), expected, "scene effects `{effects}`");
        // The only stages with extra memory beyond the solver's are the declared effects'.
        let effect_bytes: usize = plan
            .stages
            .iter()
            .filter(|s| matches!(s.stage, Normals | Xsph))
            .map(|s| s.bytes_per_particle)
            .sum();
        let declared = [("surface_tension", 16), ("xsph", 16)]
            .iter()
            .filter(|(name, _)| effects.contains(name))
            .map(|(_, b)| b)
            .sum::<usize>();
        assert_eq!(effect_bytes, declared, "`{effects}`");
    }
}

#[test]
fn bundled_scenes_assemble_only_what_they_declare() {
    let dir = common::repo("scenes");
    let mut paths: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .chain(std::fs::read_dir(dir.join("hard")).unwrap())
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    paths.sort();
    assert!(paths.len() >= 7, "{paths:?}");
    for path in paths {
        let scene = Scene::load(&path).unwrap_or_else(|e| panic!("{e}"));
        let fx = scene.spec.effects.clone();
        let forces = !scene.spec.forces.is_empty();
        let sph = scene.spec.mode != macsph_solver::scene::Mode::Mac;
        let w = World::new(scene).unwrap_or_else(|e| panic!("{e}"));
        let plan = w.plan();
        let has = |s| plan.stage(s).is_some();
        let name = path.display();
        assert_eq!(has(Stage::Gravity), sph && fx.gravity.is_some(), "{name}");
        assert_eq!(has(Stage::Normals), fx.surface_tension.is_some(), "{name}");
        let xsph = matches!(
            fx.viscosity,
            Some(macsph_solver::scene::ViscositySpec::Xsph { .. })
        );
        assert_eq!(has(Stage::Xsph), xsph, "{name}");
        assert_eq!(has(Stage::Forces), sph && forces, "{name}");
        assert_eq!(w.effect_state_bytes(), 0, "{name}: nothing allocated yet");
        if let Some(f) = plan.stage(Stage::SphForces) {
            assert_eq!(
                f.origin.contains("effects.viscosity"),
                fx.viscosity.is_some(),
                "{name}: {}",
                f.origin
            );
            assert_eq!(
                f.origin.contains("wall_friction"),
                fx.wall_friction.is_some(),
                "{name}"
            );
        }
    }
}

#[test]
fn undeclared_effects_allocate_no_state() {
    let none = "shepard_every = 0\ndiffusion = 0.1";
    let step = |w: &mut World| {
        for _ in 0..3 {
            w.step().unwrap_or_else(|e| panic!("{e}"));
        }
    };
    let mut plain = world("gravity = {}\nviscosity = { model = \"artificial\" }", none);
    step(&mut plain);
    assert_eq!(plain.effect_state_bytes(), 0);

    for effects in [
        "gravity = {}\nsurface_tension = {}",
        "gravity = {}\nviscosity = { model = \"xsph\" }",
        "gravity = {}\nviscosity = { model = \"xsph\" }\nsurface_tension = {}",
    ] {
        let mut w = world(effects, none);
        step(&mut w);
        let plan = w.plan();
        let declared: usize = plan
            .stages
            .iter()
            .filter(|s| matches!(s.stage, Stage::Normals | Stage::Xsph))
            .map(|s| s.bytes_per_particle)
            .sum();
        let held = w.effect_state_bytes();
        // What is held is what the plan says, to within the vectors' spare capacity.
        assert!(
            held >= declared * w.len() && held <= 2 * declared * w.len(),
            "`{effects}`: {held} B held, {declared} B/particle × {} planned",
            w.len()
        );
    }
}

#[test]
fn bad_effect_declarations_are_refused() {
    let text = |effects: &str| format!("{}\n[effects]\n{effects}\n", base());
    let parse = |effects: &str| {
        Scene::parse(Path::new("scenes/fx.toml"), text(effects)).expect_err("must be refused")
    };
    let effects_line = common::line_of(&text(""), "[effects]");
    let twice = parse("gravity = {}\ngravity = {}");
    assert_eq!(twice.line, Some(effects_line + 2), "{twice}");
    let tension_twice = parse("surface_tension = {}\nsurface_tension = { gamma = 1.0 }");
    assert_eq!(
        tension_twice.line,
        Some(effects_line + 2),
        "{tension_twice}"
    );
    let viscosity_twice =
        parse("viscosity = { model = \"artificial\" }\nviscosity = { model = \"xsph\" }");
    assert_eq!(
        viscosity_twice.line,
        Some(effects_line + 2),
        "{viscosity_twice}"
    );

    let unknown = parse("adhesion = { k = 1.0 }");
    assert!(unknown.to_string().contains("adhesion"), "{unknown}");
    assert!(
        unknown.to_string().starts_with("scenes/fx.toml:"),
        "{unknown}"
    );
    let model = parse("viscosity = { model = \"magic\" }");
    assert!(model.to_string().contains("magic"), "{model}");
    let field = parse("surface_tension = { sigma = 0.07 }");
    assert!(field.to_string().contains("sigma"), "{field}");

    for (effects, field) in [
        (
            "viscosity = { model = \"artificial\", alpha = 2.0 }",
            "effects.viscosity.alpha",
        ),
        (
            "viscosity = { model = \"xsph\", epsilon = 1.5 }",
            "effects.viscosity.epsilon",
        ),
        (
            "viscosity = { model = \"xsph\", epsilon = -0.1 }",
            "effects.viscosity.epsilon",
        ),
        (
            "wall_friction = { alpha = -1.0 }",
            "effects.wall_friction.alpha",
        ),
        (
            "surface_tension = { gamma = -1.0 }",
            "effects.surface_tension.gamma",
        ),
        (
            "surface_tension = { gamma = nan }",
            "effects.surface_tension.gamma",
        ),
    ] {
        let e = parse(effects);
        assert_eq!(e.field, field, "{e}");
        assert_eq!(e.line, Some(effects_line + 1), "{e}");
        assert!(e.message.contains("must lie in"), "{e}");
    }
    let big = parse(&format!(
        "surface_tension = {{ gamma = {} }}",
        2.0 * MAX_SURFACE_TENSION
    ));
    assert_eq!(big.field, "effects.surface_tension.gamma", "{big}");

    // Surface tension acts between SPH particles: a MAC-only scene has none.
    let mac = Scene::parse(
        Path::new("scenes/fx.toml"),
        format!("mode = \"mac\"\n{}", text("surface_tension = {}")),
    )
    .expect_err("no particles to pull in mode mac");
    assert_eq!(mac.field, "effects.surface_tension", "{mac}");
    assert!(mac.to_string().contains("mac"), "{mac}");
}

#[test]
fn zero_coefficients_give_the_same_run_as_omitted_effects() {
    let run = |effects: &str| {
        let mut w = world(effects, "shepard_every = 0\ndiffusion = 0.1");
        for _ in 0..200 {
            w.step().unwrap_or_else(|e| panic!("{e}"));
        }
        w.particles()
            .x
            .iter()
            .map(|x| x.to_array().map(f32::to_bits))
            .collect::<Vec<_>>()
    };
    let omitted = run("gravity = {}");
    for zeros in [
        "gravity = {}\nviscosity = { model = \"artificial\", alpha = 0.0 }\nwall_friction = { alpha = 0.0 }",
        "gravity = {}\nviscosity = { model = \"xsph\", epsilon = 0.0 }",
        "gravity = {}\nsurface_tension = { gamma = 0.0 }",
        "gravity = {}\nviscosity = { model = \"xsph\", epsilon = 0.0 }\nsurface_tension = { gamma = 0.0 }",
    ] {
        assert!(
            omitted == run(zeros),
            "`{zeros}` changed the result against omitted effects"
        );
    }
    for with in [
        "gravity = {}\nviscosity = { model = \"artificial\", alpha = 0.2 }",
        "gravity = {}\nviscosity = { model = \"xsph\", epsilon = 0.1 }",
        "gravity = {}\nsurface_tension = { gamma = 0.5 }",
    ] {
        assert!(
            omitted != run(with),
            "`{with}` had no effect at all: the comparison proves nothing"
        );
    }
}

#[test]
fn recording_lists_the_active_effects_and_their_parameters() {
    let dir = std::env::temp_dir().join(format!("macsph-effects-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("effects.rrd");
    let mut w = world(
        "gravity = {}\nviscosity = { model = \"xsph\", epsilon = 0.2 }\nsurface_tension = { gamma = 0.5 }",
        "shepard_every = 0",
    );
    let args = StreamArgs {
        save: Some(path.clone()),
        ..StreamArgs::default()
    };
    let mut obs = stream::open(&args).unwrap().expect("a recorder");
    let opts = RunOptions {
        steps: Some(2),
        ..RunOptions::default()
    };
    let mut observers: Vec<&mut dyn Observer> = vec![obs.as_mut()];
    run::run(&mut w, &mut observers, &opts).unwrap_or_else(|e| panic!("{e}"));
    drop(observers);
    let s = decode_rrd(&path).unwrap();
    let effects = s.entity("scene/effects").expect("scene/effects").texts();
    assert_eq!(effects.len(), 1, "{effects:?}");
    let text = effects[0];
    for needle in [
        "gravity: acceleration = [0.0, -9.81, 0.0]",
        "xsph",
        "epsilon = 0.2",
        "surface_tension",
        "gamma = 0.5",
        "density_diffusion",
    ] {
        assert!(text.contains(needle), "`{needle}` missing from:\n{text}");
    }
    let stages = s.entity("scene/stages").expect("scene/stages").texts();
    assert!(
        stages[0].contains("normals: effects.surface_tension"),
        "{stages:?}"
    );
    assert!(stages[0].contains("xsph: effects.viscosity"), "{stages:?}");
    std::fs::remove_dir_all(&dir).ok();
}
