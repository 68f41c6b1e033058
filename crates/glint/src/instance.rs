//! Object instancing (pbrt-v4 `ObjectBegin`/`ObjectEnd`/`ObjectInstance`): an object's shapes
//! are built once, with their own BVH, in the object's space; an [`Instance`] is only a
//! transform and a bounding box, and the scene keeps a top-level BVH over the instances. Rays
//! are carried into object space for the inner traversal and hits carried back out, so ten
//! thousand instances of a mesh cost one mesh plus ten thousand transforms.

use crate::accel::Accel;
use crate::geometry::{Aabb, Ray, SurfaceInteraction};
use crate::math::Transform;
use crate::prim_table::PrimTable;
use crate::scene::Shapes;
use glam::Vec3;

/// One object's geometry, in the object's own space (the CTM at each `Shape` inside the
/// definition, as pbrt-v4 keeps it).
#[derive(Clone, Debug)]
pub struct ObjectGeometry {
    pub name: String,
    pub shapes: Shapes,
    pub prims: PrimTable,
    pub accel: Accel,
}

impl ObjectGeometry {
    pub fn triangle_count(&self) -> usize {
        self.shapes.meshes.iter().map(|m| m.num_triangles()).sum()
    }

    /// Heap bytes held by the object's geometry and BVH.
    pub fn memory_bytes(&self) -> usize {
        let meshes: usize = self.shapes.meshes.iter().map(|m| m.memory_bytes()).sum();
        meshes + self.prims.memory_bytes() + self.accel.info().memory_bytes
    }
}

/// One `ObjectInstance`: which object, where.
#[derive(Clone, Copy, Debug)]
pub struct Instance {
    pub object: u32,
    pub world_from_instance: Transform,
    /// World-space bounds of the transformed object.
    pub bounds: Aabb,
}

impl Instance {
    /// The world ray in instance space, and the parameter offset `dt` by which its origin was
    /// moved forward to the edge of its rounding-error box (pbrt-v4
    /// `Transform::ApplyInverse(Ray, Float *tMax)`): a hit at `t` on the returned ray is at
    /// `t + dt` on the world ray. The direction is not normalised, so `t` keeps its meaning.
    #[inline]
    pub fn object_ray(&self, ray: &Ray) -> (Ray, f32) {
        let inv = self.world_from_instance.inverse();
        let (mut o, err) = inv.point_with_error(ray.o, Vec3::ZERO);
        let d = inv.vector(ray.d);
        let len2 = d.length_squared();
        let mut dt = 0.0;
        if len2 > 0.0 {
            dt = d.abs().dot(err) / len2;
            o += d * dt;
        }
        (
            Ray {
                o,
                d,
                time: ray.time,
            },
            dt,
        )
    }

    /// Carries an instance-space interaction back to world space: position with its error
    /// bound, normals by the inverse transpose (which keeps them on the same side of the
    /// surface even for mirroring transforms), the shading normal faced to the geometric one
    /// as pbrt-v4's `Transform::operator()(SurfaceInteraction)` does.
    #[inline]
    pub fn interaction_to_world(
        &self,
        si: &SurfaceInteraction,
        world_ray: &Ray,
        dt: f32,
    ) -> SurfaceInteraction {
        let w = &self.world_from_instance;
        let (p, p_error) = w.point_with_error(si.p, si.p_error);
        let n = w.normal(si.n).normalize();
        let mut ns = w.normal(si.ns).normalize();
        if ns.dot(n) < 0.0 {
            ns = -ns;
        }
        // A mirroring instance flips n × t against the (vector) bitangent: w changes sign.
        let tangent = if si.tangent.w == 0.0 {
            si.tangent
        } else {
            let w_sign = if w.swaps_handedness() {
                -si.tangent.w
            } else {
                si.tangent.w
            };
            w.vector(si.tangent.truncate())
                .normalize_or_zero()
                .extend(w_sign)
        };
        // As pbrt-v4's Transform of a SurfaceInteraction: ∂p/∂u, ∂p/∂v as vectors,
        // ∂n/∂u, ∂n/∂v as normals.
        SurfaceInteraction {
            p,
            p_error,
            n,
            ns,
            dpdu: w.vector(si.dpdu),
            dpdv: w.vector(si.dpdv),
            dndu: w.normal(si.dndu),
            dndv: w.normal(si.dndv),
            tangent,
            wo: -world_ray.d.normalize(),
            t: si.t + dt,
            ..*si
        }
    }
}
