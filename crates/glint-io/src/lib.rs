//! glint-io: scene readers (pbrt-v4 scene language, PLY) and image readers/writers.
//!
//! Readers turn files into `glint::desc::SceneDesc`; errors name file:line:col.

pub mod defaults;
pub mod error;
pub mod gltf;
pub mod image;
pub mod imagecmp;
pub mod loader;
pub mod obj;
pub mod pbrt;
pub mod ply;
pub mod rawmesh;

pub use error::{SceneError, Warning};
pub use loader::load_scene;
pub use pbrt::{parse_pbrt_str, LoadedScene};
