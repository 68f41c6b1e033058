//! glint-io: scene readers (pbrt-v4 scene language, PLY) and image readers/writers.
//!
//! Readers turn files into `glint::desc::SceneDesc`; errors name file:line:col.

pub mod error;
pub mod image;
pub mod imagecmp;
pub mod pbrt;
pub mod ply;

pub use error::{SceneError, Warning};
pub use pbrt::{load_scene, parse_pbrt_str, LoadedScene};
