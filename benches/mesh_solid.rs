//! What a fine mesh costs before the first step: a closed sphere of about 100 000 triangles
//! (generated, radius 0.15 m) standing in a pool at 1 cm, read from its OBJ file and checked
//! (`Scene::parse`: `tobj`, welding, the closed-and-oriented check, parry3d's BVH), then built into
//! a run (`World::new`: the signed distance field on cells of half the spacing, the boundary
//! particles on the sphere's shell, seeding round it, and in `mixed` the MAC cells classified
//! from the field). Beside it the same ball given as `sphere = { … }`, the analytic shape, built
//! the same way: what the triangles add. Rounds alternate the two; medians.
//!
//! Then the step: a quasi-2D pool round a box obstacle given by its corners and the same box as
//! the mesh `scenes/meshes/cube.obj` (the same fluid and wall particles), stepped in alternating
//! rounds: milliseconds a step and per thousand wall particles, each side's median.
//!
//! `cargo bench --bench mesh_solid [-- ROUNDS]` (default 5 rounds).

mod shared;
use shared::{median, Args};

use std::fmt::Write as _;
use std::path::Path;
use std::time::Instant;

use macsph_solver::scene::Scene;
use macsph_solver::world::World;

/// A UV sphere of `lat` × `lon` (`2·lon·(lat − 1)` triangles), radius `r` round `c`, faces out,
/// as OBJ text.
fn sphere_obj(lat: usize, lon: usize, r: f64, c: [f64; 3]) -> (String, usize) {
    use std::f64::consts::PI;
    let mut v = vec![[c[0], c[1] + r, c[2]]];
    for i in 1..lat {
        let th = PI * i as f64 / lat as f64;
        for j in 0..lon {
            let ph = 2.0 * PI * j as f64 / lon as f64;
            v.push([
                c[0] + r * th.sin() * ph.cos(),
                c[1] + r * th.cos(),
                c[2] + r * th.sin() * ph.sin(),
            ]);
        }
    }
    v.push([c[0], c[1] - r, c[2]]);
    let ring = |i: usize, j: usize| 1 + (i - 1) * lon + (j % lon);
    let south = v.len() - 1;
    let mut f = Vec::new();
    for j in 0..lon {
        f.push([0, ring(1, j + 1), ring(1, j)]);
        f.push([south, ring(lat - 1, j), ring(lat - 1, j + 1)]);
        for i in 1..lat - 1 {
            f.push([ring(i, j), ring(i, j + 1), ring(i + 1, j + 1)]);
            f.push([ring(i, j), ring(i + 1, j + 1), ring(i + 1, j)]);
        }
    }
    let mut text = String::new();
    for p in &v {
        writeln!(text, "v {} {} {}", p[0], p[1], p[2]).unwrap();
    }
    for t in &f {
        writeln!(text, "f {} {} {}", t[0] + 1, t[1] + 1, t[2] + 1).unwrap();
    }
    (text, f.len())
}

const POOL: &str = r#"
[container]
min = [0.0, 0.0, 0.0]
max = [0.5, 0.5, 0.5]

[particles]
spacing = 0.01

[fluid]
speed_of_sound = 20.0

[[block]]
name = "pool"
box = { min = [0.0, 0.0, 0.0], max = [0.5, 0.3, 0.5] }

[effects]
gravity = {}

[mixed]
depth = 0.1
"#;

/// Seconds to load and check `text` (at `path`), and to build its world in `mode`.
fn build(path: &Path, text: &str, mode: &str) -> (f64, f64) {
    let t0 = Instant::now();
    let mut scene =
        Scene::parse(path, format!("mode = \"{mode}\"\n{text}")).unwrap_or_else(|e| panic!("{e}"));
    let load = t0.elapsed().as_secs_f64();
    scene.revalidate().unwrap_or_else(|e| panic!("{e}"));
    let t1 = Instant::now();
    let world = World::new(scene).unwrap_or_else(|e| panic!("{e}"));
    let make = t1.elapsed().as_secs_f64();
    std::hint::black_box(world.len());
    (load, make)
}

fn main() {
    let args = Args::from_env("cargo bench --bench mesh_solid [-- ROUNDS]", &[], &[]);
    let rounds: usize = args.at(0, "rounds", 5);
    let dir = std::env::temp_dir().join(format!("macsph-mesh-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let (obj, triangles) = sphere_obj(159, 316, 0.15, [0.25, 0.25, 0.25]);
    std::fs::write(dir.join("ball.obj"), obj).unwrap();
    let path = dir.join("scene.toml");
    let mesh = format!("{POOL}\n[[solid]]\nname = \"ball\"\nmesh = \"ball.obj\"\n");
    let ball = format!(
        "{POOL}\n[[solid]]\nname = \"ball\"\nsphere = {{ center = [0.25, 0.25, 0.25], radius = 0.15 }}\n"
    );
    println!(
        "a sphere of {triangles} triangles against `sphere = {{ … }}`, {rounds} rounds, medians:"
    );
    println!("| mode | shape | load and check, s | build the run, s | total, s |");
    println!("|---|---|---|---|---|");
    for mode in ["sph", "mixed"] {
        let (mut m, mut a) = (Vec::new(), Vec::new());
        for _ in 0..rounds {
            m.push(build(&path, &mesh, mode));
            a.push(build(&path, &ball, mode));
        }
        for (name, runs) in [("mesh", &m), ("analytic", &a)] {
            let load = median(&runs.iter().map(|r| r.0).collect::<Vec<_>>());
            let make = median(&runs.iter().map(|r| r.1).collect::<Vec<_>>());
            let total = median(&runs.iter().map(|r| r.0 + r.1).collect::<Vec<_>>());
            println!("| {mode} | {name} | {load:.3} | {make:.3} | {total:.3} |");
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
    step_cost(rounds);
}

/// The pool of `tests/solids.rs` round the box `solid` (its `[[solid]]` lines).
fn pool_round_a_box(solid: &str) -> String {
    format!(
        "[container]\nmin = [0.0, 0.0, 0.0]\nmax = [0.4, 0.4, 0.05]\n\n[particles]\nspacing = 0.01\n\n\
         [fluid]\nspeed_of_sound = 30.0\n\n[effects]\ngravity = {{}}\n\
         viscosity = {{ model = \"artificial\", alpha = 0.05 }}\n\n[[block]]\nname = \"water\"\n\
         box = {{ min = [0.0, 0.0, 0.0], max = [0.4, 0.3, 0.05] }}\n\n[[solid]]\n{solid}\n"
    )
}

fn step_cost(rounds: usize) {
    const STEPS: usize = 30;
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/bench_mesh_step.toml");
    let world = |solid: &str| {
        let scene = Scene::parse(&path, pool_round_a_box(solid)).unwrap_or_else(|e| panic!("{e}"));
        World::new(scene).unwrap_or_else(|e| panic!("{e}"))
    };
    let mut sides = [
        ("box by corners", world("min = [0.15, 0.0, 0.0]\nmax = [0.25, 0.12, 0.05]")),
        (
            "box as a mesh",
            world("mesh = \"meshes/cube.obj\"\nscale = [0.1, 0.12, 0.05]\ntranslate = [0.15, 0.0, 0.0]"),
        ),
    ];
    let mut ms = [Vec::new(), Vec::new()];
    for (_, w) in sides.iter_mut() {
        for _ in 0..STEPS {
            w.step().unwrap_or_else(|e| panic!("{e}"));
        }
    }
    for _ in 0..rounds {
        for (k, (_, w)) in sides.iter_mut().enumerate() {
            let t0 = Instant::now();
            for _ in 0..STEPS {
                w.step().unwrap_or_else(|e| panic!("{e}"));
            }
            ms[k].push(t0.elapsed().as_secs_f64() * 1e3 / STEPS as f64);
        }
    }
    println!(
        "\nthe step round a box obstacle, {rounds} alternating rounds of {STEPS} steps, medians:"
    );
    println!("| obstacle | fluid particles | wall particles | ms a step | ms a step per 1 000 wall particles |");
    println!("|---|---|---|---|---|");
    for (k, (name, w)) in sides.iter().enumerate() {
        let m = median(&ms[k]);
        let walls = w.boundary().packed.len();
        println!(
            "| {name} | {} | {walls} | {m:.3} | {:.4} |",
            w.len(),
            m * 1e3 / walls as f64
        );
    }
    let ratios: Vec<f64> = ms[1].iter().zip(&ms[0]).map(|(b, a)| b / a).collect();
    println!(
        "mesh against corners, per round: median {:.3}",
        median(&ratios)
    );
}
