//! Bad solids are refused before any run starts, naming the file, the solid, the field and what
//! is wrong.

mod common;

use std::path::{Path, PathBuf};

use common::scene::tank;
use macsph_solver::scene::{Scene, SceneError};

/// A pool in a 1 m box with the solid `rock`, its lines `shape`.
fn scene_text(shape: &str) -> String {
    let pool =
        tank([1.0, 1.0, 1.0], 0.05)
            .sound(20.0)
            .block("water", [0.0, 0.0, 0.0], [1.0, 0.3, 1.0]);
    format!("{}\n[[solid]]\nname = \"rock\"\n{shape}\n", pool.text())
}

/// A folder of its own for this test's files.
fn folder(test: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("macsph-solid-{test}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// The scene with `shape` as the solid's lines, as the file `dir/scene.toml`.
fn parse_in(dir: &Path, shape: &str) -> Result<Scene, SceneError> {
    Scene::parse(&dir.join("scene.toml"), scene_text(shape))
}

/// An OBJ file of the unit cube's vertices and the given faces (1-based).
fn write_obj(dir: &Path, name: &str, vertices: &str, faces: &[[u32; 3]]) {
    let mut text = String::from(vertices);
    for f in faces {
        text.push_str(&format!("f {} {} {}\n", f[0], f[1], f[2]));
    }
    std::fs::write(dir.join(name), text).unwrap();
}

const CUBE_VERTICES: &str =
    "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nv 0 0 1\nv 1 0 1\nv 0 1 1\nv 1 1 1\n";
const CUBE_FACES: [[u32; 3]; 12] = [
    [1, 5, 7],
    [1, 7, 3],
    [2, 4, 8],
    [2, 8, 6],
    [1, 2, 6],
    [1, 6, 5],
    [3, 7, 8],
    [3, 8, 4],
    [1, 3, 4],
    [1, 4, 2],
    [5, 6, 8],
    [5, 8, 7],
];

fn assert_mesh_error(e: &SceneError, text: &str, wants: &[&str]) {
    let msg = e.to_string();
    assert_eq!(e.field, "solid[0].mesh", "{msg}");
    assert_eq!(e.line, Some(common::line_of(text, "mesh = ")), "{msg}");
    for w in wants {
        assert!(msg.contains(w), "`{w}` missing from: {msg}");
    }
}

#[test]
fn a_closed_cube_mesh_scaled_into_the_container_is_accepted() {
    let dir = folder("good");
    write_obj(&dir, "cube.obj", CUBE_VERTICES, &CUBE_FACES);
    let scene = parse_in(
        &dir,
        "mesh = \"cube.obj\"\nscale = 0.2\ntranslate = [0.4, 0.0, 0.4]",
    )
    .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(scene.solids[0].name, "rock");
}

#[test]
fn a_missing_mesh_file_is_named() {
    let dir = folder("missing");
    let shape = "mesh = \"nowhere.stl\"";
    let e = parse_in(&dir, shape).unwrap_err();
    assert_mesh_error(
        &e,
        &scene_text(shape),
        &["nowhere.stl", "rock", "no such file"],
    );
}

#[test]
fn an_open_mesh_is_refused_with_its_count_of_open_edges() {
    let dir = folder("open");
    write_obj(&dir, "lid_off.obj", CUBE_VERTICES, &CUBE_FACES[..10]);
    let shape = "mesh = \"lid_off.obj\"\nscale = 0.2";
    let e = parse_in(&dir, shape).unwrap_err();
    assert_mesh_error(
        &e,
        &scene_text(shape),
        &["not closed", "4 open edges", "rock"],
    );
}

#[test]
fn a_zero_area_triangle_is_refused() {
    let dir = folder("degenerate");
    let mut faces = CUBE_FACES.to_vec();
    faces.push([1, 1, 2]);
    write_obj(&dir, "sliver.obj", CUBE_VERTICES, &faces);
    let shape = "mesh = \"sliver.obj\"\nscale = 0.2";
    let e = parse_in(&dir, shape).unwrap_err();
    assert_mesh_error(&e, &scene_text(shape), &["1 degenerate", "triangle 13"]);
}

#[test]
fn a_vertex_that_is_not_a_number_is_refused() {
    let dir = folder("nan");
    write_obj(
        &dir,
        "nan.obj",
        &CUBE_VERTICES.replace("v 1 1 1", "v 1 nan 1"),
        &CUBE_FACES,
    );
    let shape = "mesh = \"nan.obj\"\nscale = 0.2";
    let e = parse_in(&dir, shape).unwrap_err();
    assert_mesh_error(&e, &scene_text(shape), &["nan.obj"]);
}

#[test]
fn a_solid_reaching_outside_the_container_is_refused() {
    let dir = folder("outside");
    write_obj(&dir, "cube.obj", CUBE_VERTICES, &CUBE_FACES);
    let e = parse_in(
        &dir,
        "mesh = \"cube.obj\"\nscale = 0.5\ntranslate = [0.8, 0.0, 0.0]",
    )
    .unwrap_err();
    assert_eq!(e.field, "solid[0]", "{e}");
    assert!(
        e.to_string().contains("`rock` lies (partly) outside"),
        "{e}"
    );
}

#[test]
fn a_solid_with_two_shapes_is_refused() {
    let dir = folder("two");
    let e = parse_in(
        &dir,
        "sphere = { center = [0.5, 0.5, 0.5], radius = 0.1 }\nmin = [0.0, 0.0, 0.0]\nmax = [0.1, 0.1, 0.1]",
    )
    .unwrap_err();
    assert_eq!(e.field, "solid[0]", "{e}");
    assert!(e.to_string().contains("exactly one shape"), "{e}");
}

#[test]
fn only_a_mesh_takes_a_scale() {
    let dir = folder("scale");
    let text = "sphere = { center = [0.5, 0.5, 0.5], radius = 0.1 }\nscale = 2.0";
    let e = parse_in(&dir, text).unwrap_err();
    assert_eq!(e.field, "solid[0].scale", "{e}");
}

/// The pool filled from `from` (a `fill_from` line), round the ball `rock` of radius 0.1 m at
/// `(0.5, 0.15, 0.5)`.
fn filled_from(from: &str) -> String {
    let text = scene_text("sphere = { center = [0.5, 0.15, 0.5], radius = 0.1 }");
    let block_end = "max = [1.0, 0.3, 1.0] }\n";
    assert!(text.contains(block_end), "{text}");
    text.replacen(block_end, &format!("{block_end}fill_from = {from}\n"), 1)
}

#[test]
fn a_fill_point_outside_its_block_is_refused() {
    let text = filled_from("[0.5, 0.6, 0.5]");
    let e = Scene::parse(Path::new("pool.toml"), text.clone()).unwrap_err();
    assert_eq!(e.field, "block[0].fill_from", "{e}");
    assert_eq!(e.line, Some(common::line_of(&text, "fill_from")), "{e}");
    assert!(e.to_string().contains("is not inside block `water`"), "{e}");
}

#[test]
fn a_fill_point_inside_a_solid_is_refused_naming_the_solid() {
    let text = filled_from("[0.5, 0.15, 0.5]");
    let e = Scene::parse(Path::new("pool.toml"), text.clone()).unwrap_err();
    assert_eq!(e.field, "block[0].fill_from", "{e}");
    assert_eq!(e.line, Some(common::line_of(&text, "fill_from")), "{e}");
    assert!(e.to_string().contains("inside solid `rock`"), "{e}");
}

#[test]
fn a_fill_point_in_the_liquid_s_space_is_accepted() {
    let text = filled_from("[0.2, 0.15, 0.2]");
    Scene::parse(Path::new("pool.toml"), text).unwrap_or_else(|e| panic!("{e}"));
}
