//! Scene files: the TOML schema (documented field by field in `scenes/README.md`),
//! loading with errors that name the file, field and line, and validation of
//! contradictory settings before any step runs.

mod error;
pub mod layout;
mod schema;
mod validate;

use std::path::{Path, PathBuf};

pub use error::{Locator, SceneError};
pub use schema::*;
pub use validate::{
    block_bounds, block_contains, valid_name, MAX_SETS, MAX_SURFACE_TENSION, MIN_SOUND_SPEED_RATIO,
};

/// A loaded, validated scene.
#[derive(Clone, Debug)]
pub struct Scene {
    /// Where the scene came from (`<string>` for in-memory scenes).
    pub path: PathBuf,
    /// The file's text, verbatim (it goes into recordings).
    pub text: String,
    /// Name: the file stem.
    pub name: String,
    /// The parsed settings.
    pub spec: SceneSpec,
    /// The `[[solid]]`s' shapes, placed (their mesh files read), in the file's order.
    pub solids: Vec<crate::solid::Declared>,
}

impl Scene {
    /// Read, parse and validate a scene file.
    pub fn load(path: &Path) -> Result<Scene, SceneError> {
        let text = std::fs::read_to_string(path).map_err(|e| SceneError {
            file: path.to_path_buf(),
            line: None,
            field: String::new(),
            message: format!("cannot read the scene file: {e}"),
        })?;
        Self::parse(path, text)
    }

    /// Parse and validate scene text; `path` is used for messages and the name.
    pub fn parse(path: &Path, text: String) -> Result<Scene, SceneError> {
        let locator = Locator::new(path, &text);
        let spec: SceneSpec = toml::from_str(&text).map_err(|e| locator.from_toml(&e))?;
        let solids = validate::validate(&spec, &locator, &base_dir(path))?;
        let name = path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "scene".into());
        Ok(Scene {
            path: path.to_path_buf(),
            name,
            spec,
            text,
            solids,
        })
    }

    /// Parse scene text held in memory (tests, tools).
    pub fn from_text(text: &str) -> Result<Scene, SceneError> {
        Self::parse(Path::new("<string>"), text.to_string())
    }

    /// Re-validate after programmatic changes (CLI overrides, studies); the solids are read
    /// again from the changed settings.
    pub fn revalidate(&mut self) -> Result<(), SceneError> {
        let loc = Locator::new(&self.path, &self.text);
        self.solids = validate::validate(&self.spec, &loc, &base_dir(&self.path))?;
        Ok(())
    }
}

/// The folder a scene's relative paths start from: its file's (the working folder for a scene
/// held in memory).
fn base_dir(path: &Path) -> PathBuf {
    match path.parent() {
        Some(p) if path != Path::new("<string>") => p.to_path_buf(),
        _ => PathBuf::new(),
    }
}
