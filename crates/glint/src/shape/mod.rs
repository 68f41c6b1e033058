//! Shapes: spheres, disks, cylinders, triangle meshes and bilinear patch meshes, with intersection and sampling;
//! Loop subdivision surfaces become triangle meshes at load time.

pub mod bilinear;
pub mod cylinder;
pub mod disk;
pub mod loopsubdiv;
pub mod mesh;
pub mod mesh_x8;
pub mod sphere;
pub mod triangle;

pub use bilinear::BilinearMesh;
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

/// The two roots t0 ≤ t1 of a·t² + b·t + c = 0 for a ray against a quadric of radius `r`,
/// with the discriminant in pbrt-v4's closest-point form 4a(r + ℓ)(r − ℓ) (eq. 6.3), where ℓ
/// is the distance from the centre (or axis) to the ray's closest point: accurate for rays
/// that start far away. `None` if the ray misses.
#[inline]
pub(crate) fn quadric_roots(a: f32, b: f32, c: f32, r: f32, closest: f32) -> Option<(f32, f32)> {
    let discrim = 4.0 * a * (r + closest) * (r - closest);
    if discrim < 0.0 {
        return None;
    }
    let root = discrim.sqrt();
    let q = if b < 0.0 {
        -0.5 * (b - root)
    } else {
        -0.5 * (b + root)
    };
    let (t0, t1) = (q / a, c / q);
    Some(if t0 > t1 { (t1, t0) } else { (t0, t1) })
}

/// Azimuth of (x, y) in [0, 2π).
#[inline]
pub(crate) fn phi_of(x: f32, y: f32) -> f32 {
    let phi = y.atan2(x);
    if phi < 0.0 {
        phi + 2.0 * std::f32::consts::PI
    } else {
        phi
    }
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
