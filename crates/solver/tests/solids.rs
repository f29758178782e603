//! Solids of any shape (`[[solid]]` with `mesh`, `sphere`, `cylinder`, `rotate`): a box given as
//! a mesh runs as the same box given by its corners; a block flood-filled inside a bowl fills
//! the bowl's inside only; water at rest in the bundled vessel tilted 30° stays level, its
//! pressure at depth ρ·g·depth. A pool released into a vessel of rotated boxes settling level is
//! in the long tier (`crates/validation/tests/solids.rs`: 5 s of settling).

mod common;

use common::scene::tank;
use macsph_solver::scene::Scene;
use macsph_solver::world::World;

/// The scene `text` as if it were a file in `scenes/` (its mesh paths relative to that folder).
fn scene(text: &str) -> Scene {
    let path = common::repo("scenes/solid_test.toml");
    Scene::parse(&path, text.to_string()).unwrap_or_else(|e| panic!("{e}"))
}

fn run(text: &str, until: f64) -> World {
    let mut world = World::new(scene(text)).unwrap_or_else(|e| panic!("{e}"));
    while world.time() < until {
        world.step().unwrap_or_else(|e| panic!("{e}"));
    }
    common::assert_contained(&world, "end of run");
    world
}

/// A pool 0.4 × 0.3 m deep in a quasi-2D tank at spacing 0.01 m, round a box obstacle
/// `[0.15, 0.25] × [0, 0.12]` given by `solid` (the `[[solid]]` table's lines).
fn pool_round_a_box(mode: &str, solid: &str) -> String {
    let mut t = tank([0.4, 0.4, 0.05], 0.01)
        .mode(mode)
        .sound(30.0)
        .block("water", [0.0, 0.0, 0.0], [0.4, 0.3, 0.05])
        .gravity()
        .viscosity(0.05);
    if mode == "mixed" {
        t = t
            .field("mixed", "depth = 0.12")
            .field("mac", "cell_size = 0.025");
    }
    format!("{}\n[[solid]]\nname = \"obstacle\"\n{solid}\n", t.text())
}

/// Mean of `p − ρ0·g·(0.3 − y)`, Pa, and of `p`, over the particles 0.1–0.2 m deep.
fn pressure_at_depth(world: &World) -> (f64, f64, usize) {
    let p = world.particles();
    let rho_g = (world.tait().rho0 * 9.81) as f64;
    let (mut excess, mut total, mut n) = (0.0, 0.0, 0usize);
    for i in 0..p.len() {
        let depth = 0.3 - p.x[i].y as f64;
        if (0.1..0.2).contains(&depth) {
            excess += p.p[i] as f64 - rho_g * depth;
            total += p.p[i] as f64;
            n += 1;
        }
    }
    (excess / n as f64, total / n as f64, n)
}

const BOX_BY_CORNERS: &str = "min = [0.15, 0.0, 0.0]\nmax = [0.25, 0.12, 0.05]";
/// The unit cube `scenes/meshes/cube.obj` scaled and moved onto the same box.
const BOX_AS_MESH: &str =
    "mesh = \"meshes/cube.obj\"\nscale = [0.1, 0.12, 0.05]\ntranslate = [0.15, 0.0, 0.0]";

fn assert_box_as_mesh_runs_as_the_box(mode: &str) {
    let corners = run(&pool_round_a_box(mode, BOX_BY_CORNERS), 0.1);
    let mesh = run(&pool_round_a_box(mode, BOX_AS_MESH), 0.1);
    assert_eq!(corners.len(), mesh.len(), "the same particles seeded");
    assert_eq!(
        corners.boundary().len(),
        mesh.boundary().len(),
        "the same wall particles"
    );
    let (a, b) = (pressure_at_depth(&corners), pressure_at_depth(&mesh));
    eprintln!("{mode}: box by corners {a:?}, as a mesh {b:?} (mean excess, mean p, count)");
    assert!(a.2 > 500 && a.2 == b.2, "{a:?} {b:?}");
    assert!(
        ((a.1 - b.1) / a.1).abs() < 0.01,
        "{mode}: mean pressure at depth {:.1} Pa by corners, {:.1} Pa as a mesh",
        a.1,
        b.1
    );
}

#[test]
fn a_box_given_as_a_mesh_runs_as_the_box_given_by_its_corners_in_sph() {
    assert_box_as_mesh_runs_as_the_box("sph");
}

#[test]
fn a_box_given_as_a_mesh_runs_as_the_box_given_by_its_corners_in_mixed() {
    assert_box_as_mesh_runs_as_the_box("mixed");
}

/// `scenes/bowl_drop.toml`'s pool is its box flood-filled from inside the bowl: every particle
/// lies in the bowl's inner hemisphere (radius 0.225 m round the rim's centre `(0.28, 0.27,
/// 0.28)`) below the block's top, and their volume is the spherical cap's within 5 %; without
/// `fill_from` the box also fills the space under the bowl.
#[test]
fn a_block_flood_filled_from_inside_a_bowl_fills_the_bowl_and_nothing_under_it() {
    let text = std::fs::read_to_string(common::repo("scenes/bowl_drop.toml")).unwrap();
    let path = common::repo("scenes/bowl_drop.toml");
    let world = |text: String| {
        let scene = Scene::parse(&path, text).unwrap_or_else(|e| panic!("{e}"));
        World::new(scene).unwrap_or_else(|e| panic!("{e}"))
    };
    let filled = world(text.clone());
    let (s, centre, inner, top) = (
        0.01f32,
        glam::Vec3::new(0.28, 0.27, 0.28),
        0.225f32,
        0.21f32,
    );
    let pool = filled
        .sets()
        .iter()
        .position(|n| n == "pool")
        .expect("a pool set");
    let p = filled.particles();
    let mut n = 0usize;
    for i in (0..p.len()).filter(|&i| p.sets[i] & (1 << pool) != 0) {
        let x = p.x[i];
        assert!(
            (x - centre).length() < inner && x.y < top,
            "pool particle {} at {x} outside the bowl's inside",
            p.id[i]
        );
        n += 1;
    }
    // The cap of the inner sphere from its bottom (0.045 m) up to the block's top.
    let depth = (top - (centre.y - inner)) as f64;
    let cap = std::f64::consts::PI * depth * depth * (3.0 * inner as f64 - depth) / 3.0;
    let volume = n as f64 * (s as f64).powi(3);
    eprintln!("pool: {n} particles, {volume:.5} m³ against the cap's {cap:.5} m³");
    assert!(
        (volume / cap - 1.0).abs() < 0.05,
        "{volume} m³ against {cap} m³"
    );
    let unfilled = world(text.replacen("fill_from = ", "# fill_from = ", 1));
    assert!(
        unfilled.len() > filled.len() + 1000,
        "without fill_from the box also fills under the bowl: {} against {}",
        unfilled.len(),
        filled.len()
    );
}

/// `scenes/tilted_vessel.toml` at 1.5 cm (a wall two spacings thick): the surface the gauges
/// read stays level within 1° from 0.1 to 0.4 s, while the start's acoustic ringing runs; the
/// long tier holds it at 1 cm after 1 s of settling, with the pressure at depth
/// (`crates/validation/tests/solids.rs`).
#[test]
fn water_at_rest_in_a_vessel_tilted_30_degrees_stays_level() {
    let r = common::vessel::at_rest(0.015, 0.1, 0.3);
    eprintln!("{r:?}");
    assert!(r.samples >= 10, "{r:?}");
    assert!(
        r.surface.0 > 0.21 && r.surface.1 < 0.23,
        "the gauges read the level, 0.22 m: {r:?}"
    );
    assert!(r.tilt.abs() < 1.0, "the surface tilts {:.2}°", r.tilt);
}

/// A block of liquid released on a frictionless plane inclined at 30° (a box 0.8 × 0.05 m
/// turned −30° about z, in a quasi-2D tank): its centre of mass accelerates along the plane at
/// `g·sin θ` within 3 % over its first 0.2 s (a quadratic fitted to its position along the
/// plane, sampled every 5 ms), whatever its spreading: no wall force has a part along a
/// frictionless plane. Open: it slides 5.4 % slow (4.638 m/s² against 4.905), 11.6 % with
/// `wall_pressure = "hydrostatic"`. A freely sliding liquid has no pressure gradient along the
/// plane, so the walls' departure from `g` along it must be gravity's whole part there,
/// `0.5 g`, which is `WallPressure::ALONG_MAX`: the pass's estimate, noisy about that value,
/// is clipped on one side, and the walls push the block uphill. Held within `0.5 g` of the
/// segment from zero to that free slide instead, it slides 2.8 % slow, but on vertical walls
/// the segment reaches a free fall and lets the noise through upwards alone: pure SPH's
/// standing wave then rings 0.27 % slower and the mixed model's period falls 1.16 % from it
/// (the bar is 1 %). The segment weighted by the wall's support (`cos θ`, none on a vertical
/// wall) leaves it 4.0 % slow. docs/validation.md, Solids of any shape.
#[test]
#[ignore = "open: the walls' departure cap holds a sliding liquid back (-5.4 %); docs/validation.md, Solids of any shape"]
fn a_block_on_a_frictionless_incline_slides_at_g_sin_theta() {
    let theta = 30f64.to_radians();
    let mut t = tank([1.0, 0.7, 0.04], 0.01)
        .sound(30.0)
        .block("water", [0.24, 0.36, 0.0], [0.36, 0.52, 0.04])
        .gravity()
        .viscosity(0.02)
        .text();
    t.push_str(
        "\n[[solid]]\nname = \"incline\"\nmin = [0.1, 0.25, 0.0]\nmax = [0.9, 0.3, 0.04]\nrotate = [0.0, 0.0, -30.0]\n",
    );
    let mut world = World::new(scene(&t)).unwrap_or_else(|e| panic!("{e}"));
    let along = glam::DVec3::new(theta.cos(), -theta.sin(), 0.0);
    let position = |w: &World| {
        let p = w.particles();
        let (mut sum, mut mass) = (0.0, 0.0);
        for i in 0..p.len() {
            sum += p.mass[i] as f64 * p.x[i].as_dvec3().dot(along);
            mass += p.mass[i] as f64;
        }
        sum / mass
    };
    let s0 = position(&world);
    let mut samples = vec![(0.0f64, 0.0f64)];
    let mut next = 0.005;
    while world.time() < 0.2 {
        world.step().unwrap_or_else(|e| panic!("{e}"));
        if world.time() >= next {
            samples.push((world.time(), position(&world) - s0));
            next += 0.005;
        }
    }
    common::assert_contained(&world, "incline");
    // Least squares of s = c0 + c1·t + c2·t²: the normal equations, solved by Cramer's rule.
    let m = |k: i32| samples.iter().map(|(t, _)| t.powi(k)).sum::<f64>();
    let r = |k: i32| samples.iter().map(|(t, s)| s * t.powi(k)).sum::<f64>();
    let a = [[m(0), m(1), m(2)], [m(1), m(2), m(3)], [m(2), m(3), m(4)]];
    let det = |a: [[f64; 3]; 3]| {
        a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1])
            - a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0])
            + a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0])
    };
    let mut a2 = a;
    for (row, rhs) in a2.iter_mut().zip([r(0), r(1), r(2)]) {
        row[2] = rhs;
    }
    let accel = 2.0 * det(a2) / det(a);
    let expected = 9.81 * theta.sin();
    eprintln!(
        "{} particles, {} samples: {accel:.4} m/s² along the plane against g·sin θ = \
         {expected:.4} ({:+.2} %); {:.4} m in 0.2 s",
        world.len(),
        samples.len(),
        100.0 * (accel / expected - 1.0),
        samples.last().unwrap().1
    );
    assert!(
        (accel / expected - 1.0).abs() < 0.03,
        "{accel:.4} m/s² against {expected:.4}"
    );
}

/// `scenes/bowl_drop.toml` in mixed mode: the grid holds the bowl's deep middle, and no active
/// node (a cell the coupling prescribes) has its centre inside the bowl, at the start and after
/// 50 steps.
#[test]
fn no_node_of_the_mixed_bowl_lies_inside_the_bowl() {
    let scene = common::scene("bowl_drop.toml");
    let mut scene = scene;
    scene.spec.mode = macsph_solver::scene::Mode::Mixed;
    scene.revalidate().unwrap_or_else(|e| panic!("{e}"));
    let mut world = World::new(scene).unwrap_or_else(|e| panic!("{e}"));
    let counts = world.class_counts();
    assert!(
        counts[3] > 1000,
        "the grid holds the bowl's middle: {counts:?}"
    );
    for step in [0, 50] {
        while world.step_count() < step {
            world.step().unwrap_or_else(|e| panic!("{e}"));
        }
        let nodes = &world.coupling().expect("mixed").nodes;
        let bowl = &world.walls().solids[0];
        let active: Vec<_> = (nodes.nodes.iter().zip(&nodes.active))
            .filter(|(_, &a)| a)
            .map(|(n, _)| n)
            .collect();
        assert!(active.len() > 20, "{} active nodes", active.len());
        for n in active {
            assert!(
                !bowl.contains(n.x),
                "step {step}: node {:?} at {} inside the bowl",
                n.cell,
                n.x
            );
        }
    }
}

/// `scenes/dam_break_cylinder.toml` in mixed mode with its thin band (0.08 m) and with one half
/// as thick runs its first 300 steps with every blow-up check of a run (energy within the
/// forces' work included). At 0.04 m the held columns' limit rises a cell every nine steps at
/// the start; when MIXB took the grid's pressure in those steps, the third rise tripped the
/// energy check at step 28.
#[test]
fn the_dam_break_over_a_cylinder_runs_mixed_from_its_start() {
    for thickness in [0.08, 0.04] {
        let mut scene = common::scene("dam_break_cylinder.toml");
        scene.spec.mode = macsph_solver::scene::Mode::Mixed;
        scene
            .spec
            .mixed
            .as_mut()
            .expect("a [mixed] table")
            .thickness = Some(thickness);
        scene.revalidate().unwrap_or_else(|e| panic!("{e}"));
        let mut world = World::new(scene).unwrap_or_else(|e| panic!("{e}"));
        let opts = macsph_solver::run::RunOptions {
            steps: Some(300),
            ..Default::default()
        };
        let observer = &mut macsph_solver::observe::NoopObserver;
        let summary = macsph_solver::run::run(&mut world, &mut [observer], &opts)
            .unwrap_or_else(|e| panic!("band {thickness} m: {e}"));
        assert_eq!(summary.steps, 300);
        common::assert_contained(&world, &format!("band {thickness} m, after 300 steps"));
    }
}
