//! Triangle meshes, stored in world space (pbrt-v4 transforms meshes once at load time).

use super::triangle::{barycentric, barycentric_point, TriangleHit};
use super::ShapeSample;
use crate::desc::TriangleMeshDesc;
use crate::geometry::{Aabb, Ray, SurfaceInteraction};
use crate::math::{gamma, sampling, Frame, Transform};
use glam::{Vec2, Vec3, Vec4};

#[derive(Clone, Debug, Default)]
pub struct Mesh {
    pub positions: Vec<Vec3>,
    pub normals: Vec<Vec3>,
    pub uvs: Vec<Vec2>,
    pub indices: Vec<u32>,
    /// Per-vertex tangent frames in world space (xyz unit tangent, w = ±1 bitangent sign),
    /// empty or one per vertex (glTF TANGENT).
    pub tangents: Vec<Vec4>,
    /// ReverseOrientation xor a handedness-swapping transform: flips geometric normals
    /// (only used when the mesh has no per-vertex normals, as in pbrt-v4).
    pub flip_normals: bool,
}

/// pbrt-v4's (u, v) at the vertices of a triangle without uvs.
pub(crate) const DEFAULT_UVS: [Vec2; 3] = [
    Vec2::new(0.0, 0.0),
    Vec2::new(1.0, 0.0),
    Vec2::new(1.0, 1.0),
];

impl Mesh {
    /// Transforms a mesh description into world space. Returns an error message if the
    /// description is inconsistent (the importers check this too, with locations).
    pub fn from_desc(
        d: &TriangleMeshDesc,
        world_from_object: &Transform,
        reverse: bool,
    ) -> Result<Mesh, String> {
        if !d.indices.len().is_multiple_of(3) {
            return Err(format!(
                "{} indices is not a multiple of 3",
                d.indices.len()
            ));
        }
        if let Some(&bad) = d.indices.iter().find(|&&i| i as usize >= d.positions.len()) {
            return Err(format!(
                "vertex index {bad} out of range ({} vertices)",
                d.positions.len()
            ));
        }
        if !d.normals.is_empty() && d.normals.len() != d.positions.len() {
            return Err(format!(
                "{} normals for {} vertices",
                d.normals.len(),
                d.positions.len()
            ));
        }
        if !d.tangents.is_empty() && d.tangents.len() != d.positions.len() {
            return Err(format!(
                "{} tangents for {} vertices",
                d.tangents.len(),
                d.positions.len()
            ));
        }
        if !d.uvs.is_empty() && d.uvs.len() != d.positions.len() {
            return Err(format!(
                "{} uvs for {} vertices",
                d.uvs.len(),
                d.positions.len()
            ));
        }
        let positions = d
            .positions
            .iter()
            .map(|&p| world_from_object.point(p))
            .collect();
        let normals = d
            .normals
            .iter()
            .map(|&n| {
                let n = world_from_object.normal(n);
                let n = if reverse { -n } else { n };
                n.normalize_or_zero()
            })
            .collect();
        // The bitangent w·(n × t) is a vector of the surface: a mirroring transform or a
        // reversed normal flips n × t against it, so w changes sign.
        let w_flip = if reverse ^ world_from_object.swaps_handedness() {
            -1.0
        } else {
            1.0
        };
        let tangents = d
            .tangents
            .iter()
            .map(|t| {
                let v = world_from_object
                    .vector(Vec3::new(t[0], t[1], t[2]))
                    .normalize_or_zero();
                v.extend(if t[3] < 0.0 { -w_flip } else { w_flip })
            })
            .collect();
        Ok(Mesh {
            positions,
            normals,
            tangents,
            uvs: d.uvs.clone(),
            indices: d.indices.clone(),
            flip_normals: reverse ^ world_from_object.swaps_handedness(),
        })
    }

    /// Heap bytes of the vertex and index arrays.
    pub fn memory_bytes(&self) -> usize {
        self.positions.len() * 12
            + self.normals.len() * 12
            + self.tangents.len() * 16
            + self.uvs.len() * 8
            + self.indices.len() * 4
    }

    #[inline]
    pub fn num_triangles(&self) -> usize {
        self.indices.len() / 3
    }

    #[inline]
    pub fn vertices(&self, tri: u32) -> [Vec3; 3] {
        let i = 3 * tri as usize;
        [
            self.positions[self.indices[i] as usize],
            self.positions[self.indices[i + 1] as usize],
            self.positions[self.indices[i + 2] as usize],
        ]
    }

    /// [`Mesh::vertices`] stored into `out` one by one: built as an array and copied, the
    /// three were reloaded by wider loads than their stores (a stall per light sample).
    #[inline(always)]
    pub fn vertices_into(&self, tri: u32, out: &mut [Vec3; 3]) {
        let i = 3 * tri as usize;
        for (k, v) in out.iter_mut().enumerate() {
            *v = self.positions[self.indices[i + k] as usize];
        }
    }

    /// The vertex indices of triangle `tri`.
    #[inline]
    pub fn triangle_indices(&self, tri: u32) -> [u32; 3] {
        let i = 3 * tri as usize;
        [self.indices[i], self.indices[i + 1], self.indices[i + 2]]
    }

    pub fn triangle_bounds(&self, tri: u32) -> Aabb {
        let [a, b, c] = self.vertices(tri);
        Aabb::from_point(a).union_point(b).union_point(c)
    }

    pub fn triangle_area(&self, tri: u32) -> f32 {
        let [a, b, c] = self.vertices(tri);
        0.5 * (b - a).cross(c - a).length()
    }

    #[inline]
    pub fn intersect(&self, tri: u32, ray: &Ray, t_max: f32) -> Option<TriangleHit> {
        let [p0, p1, p2] = self.vertices(tri);
        super::triangle::intersect_triangle(ray.o, ray.d, t_max, p0, p1, p2)
    }

    /// Geometric normal of a triangle, cross(p0 − p2, p1 − p2) normalised, flipped for reverse
    /// orientation (pbrt-v4).
    #[inline]
    fn geometric_normal(&self, p: [Vec3; 3]) -> Vec3 {
        let n = (p[0] - p[2]).cross(p[1] - p[2]).normalize_or_zero();
        if self.flip_normals {
            -n
        } else {
            n
        }
    }

    /// The vertex normals interpolated at `b`, not normalised.
    #[inline]
    fn interpolated_normal(&self, tri: u32, b: [f32; 3]) -> Vec3 {
        let i = 3 * tri as usize;
        barycentric(
            b,
            [
                self.normals[self.indices[i] as usize],
                self.normals[self.indices[i + 1] as usize],
                self.normals[self.indices[i + 2] as usize],
            ],
        )
    }

    /// The geometric normal as [`Mesh::interaction`] orients it (turned to the side of the
    /// interpolated vertex normal, as pbrt-v4 does): only that side matters, so the
    /// interpolated normal is not normalised here.
    #[inline]
    fn facing_normal(&self, tri: u32, b: [f32; 3], p: [Vec3; 3]) -> Vec3 {
        let n = self.geometric_normal(p);
        if !self.normals.is_empty() && n.dot(self.interpolated_normal(tri, b)) < 0.0 {
            -n
        } else {
            n
        }
    }

    /// The unit [`Mesh::facing_normal`] of triangle `tri` when it is the same at every point
    /// of the triangle: always without vertex normals, and with them when all three lie on
    /// one side of the geometric normal, each at more than 1e-3 of its length from the
    /// plane, so that no rounding of an interpolated normal can turn the sign of its dot
    /// product. `None` for a degenerate triangle or vertex normals on both sides.
    pub fn constant_facing_normal(&self, tri: u32) -> Option<Vec3> {
        let p = self.vertices(tri);
        let n = self.geometric_normal(p);
        if n == Vec3::ZERO {
            return None;
        }
        if self.normals.is_empty() {
            return Some(n);
        }
        let sides = self.triangle_indices(tri).map(|k| {
            let vn = self.normals[k as usize];
            n.dot(vn) / vn.length()
        });
        if sides.iter().all(|&s| s > 1e-3) {
            Some(n)
        } else if sides.iter().all(|&s| s < -1e-3) {
            Some(-n)
        } else {
            None
        }
    }

    /// The hit record of `hit` on triangle `tri`. Each vertex attribute is fetched once,
    /// through one read of the triangle's indices (the vertex normals serve the shading
    /// normal and its derivatives both).
    #[inline]
    pub fn interaction(&self, tri: u32, ray: &Ray, hit: &TriangleHit) -> SurfaceInteraction {
        let idx = self.triangle_indices(tri).map(|k| k as usize);
        let p = idx.map(|k| self.positions[k]);
        let b = [hit.b0, hit.b1, hit.b2];
        let (p_hit, err) = barycentric_point(b, p);
        let p_error = gamma(7) * err;
        let uv = if self.uvs.is_empty() {
            DEFAULT_UVS
        } else {
            idx.map(|k| self.uvs[k])
        };
        let uv_hit = barycentric(b, uv);
        let vn = (!self.normals.is_empty()).then(|| idx.map(|k| self.normals[k]));
        let mut n = self.geometric_normal(p);
        let mut ns = n;
        if let Some(vn) = vn {
            let interpolated = barycentric(b, vn).normalize_or_zero();
            if interpolated != Vec3::ZERO {
                ns = interpolated;
                if n.dot(ns) < 0.0 {
                    n = -n;
                }
            }
        }
        // dp/du from the uv parameterisation; any tangent when it is degenerate.
        let duv02 = uv[0] - uv[2];
        let duv12 = uv[1] - uv[2];
        let dp02 = p[0] - p[2];
        let dp12 = p[1] - p[2];
        let det = duv02.x * duv12.y - duv02.y * duv12.x;
        let mut dpdu = if det.abs() < 1e-9 {
            Vec3::ZERO
        } else {
            (duv12.y * dp02 - duv02.y * dp12) / det
        };
        let mut dpdv = if det.abs() < 1e-9 {
            Vec3::ZERO
        } else {
            (duv02.x * dp12 - duv12.x * dp02) / det
        };
        if dpdu.cross(n).length_squared() == 0.0 || !dpdu.is_finite() {
            dpdu = Frame::from_z(n).x;
            dpdv = Vec3::ZERO;
        }
        if dpdv.cross(n).length_squared() == 0.0 || !dpdv.is_finite() {
            dpdv = n.cross(dpdu);
        }
        let (dndu, dndv) = vn.map_or((Vec3::ZERO, Vec3::ZERO), |vn| {
            Self::normal_derivatives(vn, duv02, duv12)
        });
        let mut si = SurfaceInteraction::new(ray, hit.t, (p_hit, p_error), (n, ns), uv_hit, dpdu)
            .with_derivatives(dpdv, dndu, dndv);
        if !self.tangents.is_empty() {
            si.tangent = Self::tangent_at(idx.map(|k| self.tangents[k]), b);
        }
        si
    }

    /// The interpolated vertex tangent of triangle `tri` at the hit `hit` (the mesh must
    /// have tangents): what [`Mesh::interaction`] stores in `tangent`.
    #[inline]
    pub(crate) fn tangent_of(&self, tri: u32, hit: &TriangleHit) -> Vec4 {
        let idx = self.triangle_indices(tri).map(|k| k as usize);
        Self::tangent_at(idx.map(|k| self.tangents[k]), [hit.b0, hit.b1, hit.b2])
    }

    /// The vertex tangents `t` interpolated at barycentrics `b`: the tangent direction and,
    /// in w, the sign of its first vertex's bitangent (glTF's w is constant over a triangle;
    /// MikkTSpace splits vertices where it changes).
    #[inline]
    fn tangent_at(t: [Vec4; 3], b: [f32; 3]) -> Vec4 {
        let dir = barycentric(b, t.map(|t| t.truncate()));
        match dir.try_normalize() {
            Some(d) => d.extend(t[0].w),
            None => Vec4::ZERO,
        }
    }

    /// ∂n/∂u and ∂n/∂v of the interpolated vertex normal (pbrt-v4
    /// `Triangle::InteractionFromIntersection`; bump mapping bends them in). That normal is
    /// linear over the triangle, so they solve the same 2×2 system as ∂p/∂u and ∂p/∂v. With
    /// degenerate uvs pbrt-v4 still returns a frame around the normal's change, so that bump
    /// mapping stays reasonable. `n` are the triangle's vertex normals.
    #[inline]
    fn normal_derivatives(n: [Vec3; 3], duv02: Vec2, duv12: Vec2) -> (Vec3, Vec3) {
        let det = duv02.x * duv12.y - duv02.y * duv12.x;
        if det.abs() < 1e-32 {
            let dn = (n[2] - n[0]).cross(n[1] - n[0]);
            if dn.length_squared() == 0.0 {
                return (Vec3::ZERO, Vec3::ZERO);
            }
            let f = Frame::from_z(dn.normalize());
            return (f.x, f.y);
        }
        let (dn1, dn2) = (n[0] - n[2], n[1] - n[2]);
        (
            (duv12.y * dn1 - duv02.y * dn2) / det,
            (duv02.x * dn2 - duv12.x * dn1) / det,
        )
    }

    /// Uniform sampling by area of one triangle (pdf per area).
    pub fn sample_area(&self, tri: u32, u: Vec2) -> ShapeSample {
        let p = self.vertices(tri);
        let b = sampling::sample_uniform_triangle(u);
        let (ps, err) = barycentric_point(b, p);
        let p_error = gamma(6) * err;
        let n = self.facing_normal(tri, b, p);
        ShapeSample {
            p: ps,
            p_error,
            n,
            pdf: 1.0 / self.triangle_area(tri),
        }
    }

    /// Normal of triangle `tri` at barycentrics `b`, oriented as for intersections.
    pub fn normal_at(&self, tri: u32, b: [f32; 3]) -> Vec3 {
        self.normal_at_with(tri, b, self.vertices(tri))
    }

    /// [`Mesh::normal_at`] for a caller that already holds the triangle's vertices
    /// ([`Mesh::vertices`]), so they are not fetched twice.
    #[inline]
    pub fn normal_at_with(&self, tri: u32, b: [f32; 3], v: [Vec3; 3]) -> Vec3 {
        debug_assert_eq!(v, self.vertices(tri));
        self.facing_normal(tri, b, v)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// One triangle in the z = 0 plane with the given uvs and vertex normals, hit from above
    /// at barycentrics (0.2, 0.3, 0.5).
    fn hit(uvs: Vec<Vec2>, normals: Vec<Vec3>) -> SurfaceInteraction {
        let mesh = Mesh {
            positions: vec![Vec3::ZERO, Vec3::X, Vec3::Y],
            normals,
            uvs,
            indices: vec![0, 1, 2],
            tangents: Vec::new(),
            flip_normals: false,
        };
        let target = 0.2 * Vec3::ZERO + 0.3 * Vec3::X + 0.5 * Vec3::Y;
        let ray = Ray::new(target + Vec3::Z, -Vec3::Z);
        let h = mesh
            .intersect(0, &ray, f32::INFINITY)
            .expect("the ray hits");
        mesh.interaction(0, &ray, &h)
    }

    #[test]
    fn normal_derivatives_are_those_of_the_interpolated_normal() {
        let n = [
            Vec3::new(0.0, 0.0, 1.0),
            Vec3::new(0.3, 0.0, 0.9).normalize(),
            Vec3::new(-0.1, 0.4, 0.8).normalize(),
        ];
        // With uv = (0,0), (2,0), (0,4) the raw normal is n0 + (u/2)(n1 − n0) + (v/4)(n2 − n0).
        let uvs = vec![Vec2::ZERO, Vec2::new(2.0, 0.0), Vec2::new(0.0, 4.0)];
        let si = hit(uvs, n.to_vec());
        assert!(
            (si.dndu - (n[1] - n[0]) / 2.0).length() < 1e-6,
            "{}",
            si.dndu
        );
        assert!(
            (si.dndv - (n[2] - n[0]) / 4.0).length() < 1e-6,
            "{}",
            si.dndv
        );
        // Swapping the roles of u and v (uv = (0,0), (0,1), (1,0)) swaps the derivatives.
        let uvs = vec![Vec2::ZERO, Vec2::new(0.0, 1.0), Vec2::new(1.0, 0.0)];
        let si = hit(uvs, n.to_vec());
        assert!((si.dndu - (n[2] - n[0])).length() < 1e-6, "{}", si.dndu);
        assert!((si.dndv - (n[1] - n[0])).length() < 1e-6, "{}", si.dndv);
    }

    #[test]
    fn flat_or_unshaded_triangles_have_no_normal_derivatives() {
        let uvs = vec![Vec2::ZERO, Vec2::X, Vec2::Y];
        let si = hit(uvs.clone(), vec![Vec3::Z; 3]);
        assert_eq!((si.dndu, si.dndv), (Vec3::ZERO, Vec3::ZERO));
        let si = hit(uvs, Vec::new());
        assert_eq!((si.dndu, si.dndv), (Vec3::ZERO, Vec3::ZERO));
    }

    #[test]
    fn degenerate_uvs_give_a_frame_around_the_normal_change() {
        let n = vec![Vec3::Z, Vec3::new(0.3, 0.0, 0.9).normalize(), Vec3::Y];
        let si = hit(vec![Vec2::ZERO; 3], n.clone());
        let dn = (n[2] - n[0]).cross(n[1] - n[0]).normalize();
        assert!((si.dndu.length() - 1.0).abs() < 1e-5 && (si.dndv.length() - 1.0).abs() < 1e-5);
        assert!(si.dndu.dot(dn).abs() < 1e-5 && si.dndv.dot(dn).abs() < 1e-5);
        assert!(si.dndu.dot(si.dndv).abs() < 1e-5);
    }
}
