//! Rays, bounding boxes, intersection records and robust ray offsetting.

pub mod aabb;
pub mod interaction;
pub mod ray;

pub use aabb::Aabb;
pub use interaction::SurfaceInteraction;
pub use ray::{offset_ray_origin, Ray};
