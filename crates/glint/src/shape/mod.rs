//! Shapes: spheres, disks, cylinders and triangle meshes, with intersection and sampling.

pub mod cylinder;
pub mod disk;
pub mod mesh;
pub mod sphere;
pub mod triangle;

pub use cylinder::Cylinder;
pub use disk::Disk;
pub use mesh::Mesh;
pub use sphere::Sphere;

use glam::Vec3;

/// A point sampled on a shape's surface: position with its error bound, the surface normal
/// (oriented as the shape defines it), and the pdf (per area, or per solid angle when sampled
/// from a reference point).
#[derive(Clone, Copy, Debug)]
pub struct ShapeSample {
    pub p: Vec3,
    pub p_error: Vec3,
    pub n: Vec3,
    pub pdf: f32,
}

/// What an intersection routine reports before the full interaction is computed.
#[derive(Clone, Copy, Debug)]
pub struct ShapeHit {
    pub t: f32,
    /// Barycentrics for triangles; object-space hit point for quadrics.
    pub a: Vec3,
}

/// Converts an area-measure pdf at `p_light` (normal `n_light`) seen from `p_ref` into a
/// solid-angle pdf: pdf_ω = pdf_A · r² / |cos θ_light|.
#[inline]
pub fn area_to_solid_angle_pdf(pdf_area: f32, p_ref: Vec3, p_light: Vec3, n_light: Vec3) -> f32 {
    let d = p_light - p_ref;
    let dist2 = d.length_squared();
    if dist2 == 0.0 {
        return 0.0;
    }
    let wi = d / dist2.sqrt();
    let cos = n_light.dot(-wi).abs();
    if cos == 0.0 {
        return 0.0;
    }
    pdf_area * dist2 / cos
}
