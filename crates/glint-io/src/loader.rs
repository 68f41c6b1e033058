//! `load_scene`: picks the reader by file extension.

use crate::error::SceneError;
use crate::pbrt::LoadedScene;
use std::path::Path;

/// Reads a scene: pbrt-v4 (`.pbrt`), glTF 2.0 (`.gltf`, `.glb`), or a bare mesh (`.obj`,
/// `.ply`, `.ply.gz`, or the benchmarks' raw `.mesh`), which gets a default camera and light.
pub fn load_scene(path: &Path) -> Result<LoadedScene, SceneError> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(|e| e.to_ascii_lowercase());
    let ply_gz = path
        .file_name()
        .and_then(|n| n.to_str())
        .is_some_and(|n| n.to_ascii_lowercase().ends_with(".ply.gz"));
    match ext.as_deref() {
        _ if ply_gz => crate::obj::load_ply_scene(path),
        Some("pbrt") => crate::pbrt::load_scene(path),
        Some("gltf" | "glb") => crate::gltf::load_gltf(path),
        Some("obj") => crate::obj::load_obj(path),
        Some("ply") => crate::obj::load_ply_scene(path),
        Some("mesh") => crate::obj::load_raw_mesh_scene(path),
        Some(other) => Err(SceneError::file(
            path,
            format!("scene format \".{other}\" is not supported (supported: .pbrt, .gltf, .glb, .obj, .ply, .mesh)"),
        )),
        None => Err(SceneError::file(path, "the scene file has no extension; supported: .pbrt, .gltf, .glb, .obj, .ply, .mesh")),
    }
}
