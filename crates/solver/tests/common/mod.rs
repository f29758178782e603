//! Helpers shared by the integration tests.
#![allow(dead_code)]

use std::path::PathBuf;

use macsph_solver::scene::Scene;
use macsph_solver::validation::reference::References;
use macsph_solver::world::World;

pub mod dam_break;
pub mod hard;
pub mod mixed_runs;
pub mod scene;
pub mod sloshing;
pub mod vessel;

/// Path of a file under the repository (the folder holding `scenes/`, above the crate whose
/// tests these are: this file serves the solver's tests and the application's).
pub fn repo(path: &str) -> PathBuf {
    let crate_dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let root = crate_dir
        .ancestors()
        .find(|d| d.join("scenes").is_dir() && d.join("Cargo.lock").is_file())
        .unwrap_or_else(|| panic!("no repository above {}", crate_dir.display()));
    root.join(path)
}

/// The published reference data in the repository (`tests/reference`).
pub fn references() -> References {
    let dir = repo("tests/reference");
    assert!(
        dir.is_dir(),
        "reference data folder {} is missing",
        dir.display()
    );
    References::Dir(dir)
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
    World::new(Scene::from_text(text).unwrap_or_else(|e| panic!("{e}")))
        .unwrap_or_else(|e| panic!("{e}"))
}

/// A bundled scene (`drop.toml`, `cubes.toml`) at twice its spacing, 0.02 m, in `mode`, with MAC
/// cells of 0.025 m; `edit` may change the text further before it is parsed.
pub fn coarse_world(name: &str, mode: &str, edit: impl FnOnce(String) -> String) -> World {
    let path = repo(&format!("scenes/{name}"));
    let text = std::fs::read_to_string(&path).unwrap();
    let coarse = text
        .replacen("spacing = 0.01\n", "spacing = 0.02\n", 1)
        .replacen("mode = \"sph\"", &format!("mode = \"{mode}\""), 1)
        .replacen("[mac]\n", "[mac]\ncell_size = 0.025\n", 1);
    assert!(
        coarse.contains("spacing = 0.02\n")
            && coarse.contains(&format!("mode = \"{mode}\""))
            && coarse.contains("cell_size = 0.025")
    );
    let scene = Scene::parse(&path, edit(coarse)).unwrap_or_else(|e| panic!("{e}"));
    World::new(scene).unwrap_or_else(|e| panic!("{e}"))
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
    for (i, x) in world.particles().x.iter().enumerate() {
        assert!(
            world.walls().container.contains(*x),
            "{context}: particle {} at {x:?} outside the container",
            world.particles().id[i]
        );
        for s in &world.walls().solids {
            assert!(
                !s.contains(*x),
                "{context}: particle {} at {x:?} inside a solid",
                world.particles().id[i]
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

/// Every particle's position, as bits, in the order of the particles' ids (reordering permutes
/// the arrays): two runs are the same bit for bit when these are equal.
pub fn positions(w: &World) -> Vec<[u32; 3]> {
    let p = w.particles();
    let mut v: Vec<(u32, glam::Vec3)> = p.id.iter().copied().zip(p.x.iter().copied()).collect();
    v.sort_by_key(|q| q.0);
    v.iter()
        .map(|(_, x)| x.to_array().map(f32::to_bits))
        .collect()
}

/// Gauges at the centres of a mixed world's columns of MAC cells (`i + nx·k`): the free surface
/// over each column, measured by the liquid fraction along its centre line, not by the band.
pub fn column_gauges(world: &World) -> Vec<macsph_solver::gauge::Gauge> {
    let c = world.coupling().expect("a mixed world");
    let (nx, nz) = c.band.columns();
    let l = c.layout();
    let mut out = Vec::with_capacity(nx * nz);
    for k in 0..nz {
        for i in 0..nx {
            let spec = macsph_solver::scene::GaugeSpec::at(
                format!("column_{i}_{k}"),
                (l.origin.x + (i as f64 + 0.5) * l.cell) as f32,
                (l.origin.z + (k as f64 + 0.5) * l.cell) as f32,
            );
            out.push(macsph_solver::gauge::Gauge::new(
                &spec,
                world.boundary(),
                &world.gauge_frame(),
            ));
        }
    }
    out
}

/// How far each column's limit lies from `surface − thickness` (limit minus that, metres), with
/// the surface the thin rule rides (the lowest over the column and its eight neighbours) read by
/// `gauges` ([`column_gauges`]); in column order.
pub fn thin_band_offsets(world: &World, gauges: &[macsph_solver::gauge::Gauge]) -> Vec<f32> {
    let c = world.coupling().expect("a mixed world");
    let t = c.layout().thickness.expect("a thin band");
    let (nx, nz) = c.band.columns();
    let height: Vec<f32> = gauges.iter().map(|g| world.gauge_height(g)).collect();
    (0..nx * nz)
        .map(|q| {
            let (i, k) = (q % nx, q / nx);
            let mut low = height[q];
            for kk in k.saturating_sub(1)..=(k + 1).min(nz - 1) {
                for ii in i.saturating_sub(1)..=(i + 1).min(nx - 1) {
                    low = low.min(height[ii + nx * kk]);
                }
            }
            c.band.column_limit(i, k) - (low - t)
        })
        .collect()
}
