//! The pbrt-v4 scene-language reader.
//!
//! Semantics follow pbrt-v4 (`src/pbrt/parser.cpp`, `scene.cpp`, `paramdict.cpp`):
//! the CTM post-multiplies (`Translate` → `ctm = ctm · T`), `Transform` / `ConcatTransform`
//! take the 16 numbers in column-major order, `WorldBegin` resets the CTM, and relative
//! paths (`Include`, `Import`, `plymesh` filenames, image files) resolve against the
//! directory of the main scene file (pbrt-v4's search directory), not of the including file.
//!
//! Decisions where glint differs from pbrt-v4 (all reported with a location):
//! - unknown directives are errors (as in pbrt-v4), `WorldEnd` (pbrt-v3) is a warning;
//! - unused parameters are warnings (pbrt-v4 stops); a parameter given with another type
//!   than the one the consumer looks up (e.g. `"integer radius"`) is an error;
//! - features not implemented yet (grid media, motion blur, some shapes, lights and materials)
//!   are parsed completely and reported as warnings; unsupported shapes and lights are
//!   skipped, unsupported materials become diffuse 0.5;
//! - `ObjectBegin`/`ObjectInstance` are real instances: each object is described once and
//!   each instance is a transform (built by `glint::instance`);
//! - `bool` values may also be quoted (`"true"`), as pbrt-v3 wrote them;
//! - a `NamedMaterial` whose name is never defined anywhere in the scene is an error.
//!
//! `Import` files are parsed in parallel and merged in file order (`import.rs` has the
//! pbrt-v4 rules: what an imported file inherits and what does not leak back).

mod lexer;
mod media_presets;
mod params;
mod parser;
mod sensor;
mod spectra;

use crate::error::{SceneError, Warning};
use glint::desc::SceneDesc;
use std::path::Path;

pub use parser::MAX_INCLUDE_DEPTH;

/// A scene read from a file, with the warnings produced while reading it.
#[derive(Debug)]
pub struct LoadedScene {
    pub desc: SceneDesc,
    pub warnings: Vec<Warning>,
}

/// Reads a scene file, choosing the reader by extension (`.pbrt` for now).
pub fn load_scene(path: &Path) -> Result<LoadedScene, SceneError> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(|e| e.to_ascii_lowercase());
    match ext.as_deref() {
        Some("pbrt") => {
            let text = std::fs::read(path)
                .map_err(|e| SceneError::file(path, format!("cannot read the scene file: {e}")))?;
            let base_dir = path.parent().unwrap_or(Path::new(""));
            parse_bytes(text, &path.display().to_string(), base_dir)
        }
        Some(other) => Err(SceneError::file(
            path,
            format!("scene format \".{other}\" is not supported yet (supported: .pbrt)"),
        )),
        None => Err(SceneError::file(
            path,
            "the scene file has no extension; supported formats: .pbrt",
        )),
    }
}

/// Parses pbrt-v4 scene text. `file_name` is used in locations; relative paths
/// (`Include`, `plymesh` files) resolve against `base_dir`.
pub fn parse_pbrt_str(
    src: &str,
    file_name: &str,
    base_dir: &Path,
) -> Result<LoadedScene, SceneError> {
    parse_bytes(src.as_bytes().to_vec(), file_name, base_dir)
}

fn parse_bytes(text: Vec<u8>, file_name: &str, base_dir: &Path) -> Result<LoadedScene, SceneError> {
    let mut p = parser::Parser::new(base_dir);
    p.parse_source(file_name, text)?;
    Ok(LoadedScene {
        desc: p.desc,
        warnings: p.warnings,
    })
}
