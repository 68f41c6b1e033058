//! glint: a physically based renderer.
//!
//! Data flows one way: a [`desc::SceneDesc`] (plain data, produced by the importers in
//! `glint-io`) is built into an immutable [`scene::Scene`], which [`render`] turns into a
//! [`film::Film`]. Each family of types (shapes, cameras, samplers, filters, materials,
//! lights, integrators) is a closed enum dispatched by `match`.

pub mod accel;
pub mod camera;
pub mod desc;
pub mod film;
pub mod filter;
pub mod geometry;
pub mod instance;
pub mod integrator;
pub mod light;
pub mod material;
pub mod math;
pub mod medium;
mod memory;
mod prefetch;
pub mod prim_table;
pub mod render;
pub mod sampler;
pub mod scene;
pub mod shape;
pub mod texture;

pub use glam;
