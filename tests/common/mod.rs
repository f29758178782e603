//! Helpers shared by the integration tests.
#![allow(dead_code)]

use std::path::PathBuf;

use macsph::scene::Scene;
use macsph::world::World;

/// Path of a file under the repository.
pub fn repo(path: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(path)
}

/// Path of a file under `../shared/reference`, failing clearly when it is missing.
pub fn reference(name: &str) -> PathBuf {
    let p = repo("../shared/reference").join(name);
    assert!(
        p.exists(),
        "reference data {} is missing (the shared/ folder must sit beside the repository)",
        p.display()
    );
    p
}

/// Read a reference CSV (comment lines start with `#`), returning rows of numbers.
pub fn read_csv(path: &std::path::Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(path).expect("reference file");
    let mut lines = text
        .lines()
        .filter(|l| !l.trim_start().starts_with('#') && !l.trim().is_empty());
    let header = lines
        .next()
        .expect("header")
        .split(',')
        .map(|s| s.trim().to_string())
        .collect();
    let rows = lines
        .map(|l| {
            l.split(',')
                .map(|v| v.trim().parse::<f64>().expect("number"))
                .collect()
        })
        .collect();
    (header, rows)
}

/// Load a bundled scene.
pub fn scene(name: &str) -> Scene {
    Scene::load(&repo(&format!("scenes/{name}"))).unwrap_or_else(|e| panic!("{e}"))
}

/// Build a world from a bundled scene.
pub fn world(name: &str) -> World {
    World::new(scene(name)).unwrap_or_else(|e| panic!("{e}"))
}

/// Build a world from scene text.
pub fn world_from(text: &str) -> World {
    World::new(Scene::from_str(text).unwrap_or_else(|e| panic!("{e}")))
        .unwrap_or_else(|e| panic!("{e}"))
}

/// The 1-based number of the first line of `text` containing `needle`.
pub fn line_of(text: &str, needle: &str) -> usize {
    text.lines()
        .position(|l| l.contains(needle))
        .expect("needle")
        + 1
}

/// Assert no fluid particle is outside the container or inside a solid.
pub fn assert_contained(world: &World, context: &str) {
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

/// Every `.toml` file under `dir`, recursively, sorted.
pub fn toml_files(dir: &std::path::Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    for e in std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .flatten()
    {
        let p = e.path();
        if p.is_dir() {
            out.extend(toml_files(&p));
        } else if p.extension().is_some_and(|x| x == "toml") {
            out.push(p);
        }
    }
    out.sort();
    out
}
