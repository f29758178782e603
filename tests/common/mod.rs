//! Helpers shared by the integration tests.
#![allow(dead_code)]

use std::path::PathBuf;

use macsph::scene::Scene;
use macsph::study::reference::References;
use macsph::world::World;

/// Path of a file under the repository.
pub fn repo(path: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(path)
}

/// The published reference data beside the repository, failing clearly when it is missing.
pub fn references() -> References {
    let refs = References::beside_crate();
    assert!(
        refs.dir.exists(),
        "reference data {} is missing (the shared/ folder must sit beside the repository)",
        refs.dir.display()
    );
    refs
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
