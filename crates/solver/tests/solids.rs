//! Solids of any shape (`[[solid]]` with `mesh`, `sphere`, `cylinder`, `rotate`): a box given as
//! a mesh runs as the same box given by its corners. The tilted vessel's pool settling level is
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
