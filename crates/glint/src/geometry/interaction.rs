//! Surface intersection records.

use glam::{Vec2, Vec3};

/// What a ray hit: position with its floating-point error bound, geometric and shading
/// normals, surface parameterisation and the primitive's material and area light.
#[derive(Clone, Copy, Debug)]
pub struct SurfaceInteraction {
    pub p: Vec3,
    /// Conservative absolute error bound on each component of `p`.
    pub p_error: Vec3,
    /// Geometric normal, unit length, oriented as the shape defines it (after
    /// `ReverseOrientation` and handedness flips, pbrt-v4 semantics).
    pub n: Vec3,
    /// Shading normal, unit length, in the same hemisphere as `n`.
    pub ns: Vec3,
    pub uv: Vec2,
    pub dpdu: Vec3,
    /// Direction back along the incoming ray (unit).
    pub wo: Vec3,
    pub t: f32,
    pub material: u32,
    /// Index into the scene's lights, or `u32::MAX`.
    pub area_light: u32,
    /// Index into the scene's medium interfaces when the surface separates two media, or
    /// `u32::MAX` (the ray's medium continues past it).
    pub medium_interface: u32,
    pub time: f32,
    /// ∂p/∂v of the parameterisation (shapes that do not compute it leave n × dpdu).
    pub dpdv: Vec3,
    /// ∂n/∂u, ∂n/∂v of the shading normal (zero for flat shapes).
    pub dndu: Vec3,
    pub dndv: Vec3,
    /// Screen-space derivatives of p and (u, v): the texture filter footprint, filled in by
    /// the scene (pbrt-v4 `SurfaceInteraction::ComputeDifferentials`); zero when no texture
    /// needs them.
    pub dpdx: Vec3,
    pub dpdy: Vec3,
    pub dudx: f32,
    pub dvdx: f32,
    pub dudy: f32,
    pub dvdy: f32,
    /// The mesh's tangent frame for normal maps (glTF TANGENT): unit tangent and, in w,
    /// the bitangent sign; zero when the shape has none.
    pub tangent: glam::Vec4,
}

impl SurfaceInteraction {
    pub const NO_LIGHT: u32 = u32::MAX;

    /// A hit at `t` along `ray`: position and its error bound, geometric and shading
    /// normals, uv and dp/du. Material and area light are filled in by the scene.
    #[inline]
    pub fn new(
        ray: &super::Ray,
        t: f32,
        (p, p_error): (Vec3, Vec3),
        (n, ns): (Vec3, Vec3),
        uv: Vec2,
        dpdu: Vec3,
    ) -> Self {
        SurfaceInteraction {
            p,
            p_error,
            n,
            ns,
            uv,
            dpdu,
            wo: -ray.d.normalize(),
            t,
            material: 0,
            area_light: Self::NO_LIGHT,
            medium_interface: u32::MAX,
            time: ray.time,
            dpdv: n.cross(dpdu),
            dndu: Vec3::ZERO,
            dndv: Vec3::ZERO,
            dpdx: Vec3::ZERO,
            dpdy: Vec3::ZERO,
            dudx: 0.0,
            dvdx: 0.0,
            dudy: 0.0,
            dvdy: 0.0,
            tangent: glam::Vec4::ZERO,
        }
    }

    /// Bends the shading normal where the mirror reflection of `wo` about it would point
    /// below the geometric surface (Keller et al. 2017, "The Iray Light Transport Simulation
    /// and Rendering System", appendix A.3): the new normal is the half vector of `wo` and
    /// that reflection lifted just above the tangent plane. `wo` is then always in the
    /// shading hemisphere, so interpolated normals no longer black out silhouettes ("black
    /// fringes"), and where the reflection was already above the surface nothing changes.
    #[inline]
    pub fn adapt_shading_normal(&mut self) {
        // Work on the side of the surface that `wo` is on.
        let s = if self.wo.dot(self.n) < 0.0 { -1.0 } else { 1.0 };
        let (ng, ns) = (self.n * s, self.ns * s);
        let r = 2.0 * self.wo.dot(ns) * ns - self.wo;
        const LIFT: f32 = 0.01;
        if r.dot(ng) >= LIFT {
            return;
        }
        let tangent = r - r.dot(ng) * ng;
        let bent = if tangent.length_squared() < 1e-12 {
            ng
        } else {
            let r = (tangent.normalize() + LIFT * ng).normalize();
            (self.wo + r).normalize_or_zero()
        };
        if bent != Vec3::ZERO && bent.is_finite() {
            self.ns = bent * s;
        }
    }

    /// Sets the parameterisation's remaining derivatives (for bump mapping).
    #[inline]
    pub fn with_derivatives(mut self, dpdv: Vec3, dndu: Vec3, dndv: Vec3) -> Self {
        self.dpdv = dpdv;
        self.dndu = dndu;
        self.dndv = dndv;
        self
    }

    /// Ray origin for leaving the surface towards `w`.
    #[inline]
    pub fn spawn_origin(&self, w: Vec3) -> Vec3 {
        super::offset_ray_origin(self.p, self.p_error, self.n, w)
    }

    #[inline]
    pub fn spawn_ray(&self, w: Vec3) -> super::Ray {
        super::Ray {
            o: self.spawn_origin(w),
            d: w,
            time: self.time,
        }
    }

    /// A shadow-ray segment from this surface to the point `p_to` (with its own error
    /// bound and normal, or zero error and any normal for a point light): the returned ray
    /// runs with `t ∈ (0, 1 − ShadowEpsilon)` (pbrt-v4 `SpawnRayTo`).
    #[inline]
    pub fn spawn_ray_to(&self, p_to: Vec3) -> super::Ray {
        let o = self.spawn_origin(p_to - self.p);
        super::Ray {
            o,
            d: p_to - o,
            time: self.time,
        }
    }

    /// Between two surface points, offsetting both ends (pbrt-v4 `SpawnRayTo(Interaction)`).
    #[inline]
    pub fn spawn_ray_to_surface(&self, p_to: Vec3, p_to_err: Vec3, n_to: Vec3) -> super::Ray {
        let o = self.spawn_origin(p_to - self.p);
        let pt = super::offset_ray_origin(p_to, p_to_err, n_to, o - p_to);
        super::Ray {
            o,
            d: pt - o,
            time: self.time,
        }
    }
}

/// pbrt-v4's `ShadowEpsilon`: shadow segments stop this fraction short of their end.
pub const SHADOW_EPSILON: f32 = 0.0001;
