//! Bilinear patch meshes (pbrt-v4 `BilinearPatchMesh` / `BilinearPatch`, PBR 4th ed. §6.6),
//! stored in world space like triangle meshes.
//!
//! A patch has corners p00, p10, p01, p11 (`indices`, four per patch, in that order) and
//! the surface f(u, v) = (1−u)(1−v)·p00 + u(1−v)·p10 + (1−u)v·p01 + uv·p11 (eq. 6.11).
//! Rays are intersected by Reshetov's method as pbrt-v4 does it: a quadratic in u for the
//! iso-lines f_u that meet the ray, then v and t from the closest points (§6.6.1). Sampling
//! by area warps [0,1]² bilinearly by |∂p/∂u × ∂p/∂v| at the corners (exact for
//! parallelograms, where it is uniform); pdfs are per area, pdf_uv / |∂p/∂u × ∂p/∂v|.

use super::ShapeSample;
use crate::desc::BilinearMeshDesc;
use crate::geometry::{Aabb, Ray, SurfaceInteraction};
use crate::math::{gamma, sampling, Frame, Transform};
use glam::{Vec2, Vec3};

#[derive(Clone, Debug, Default)]
pub struct BilinearMesh {
    pub positions: Vec<Vec3>,
    pub normals: Vec<Vec3>,
    pub uvs: Vec<Vec2>,
    pub indices: Vec<u32>,
    /// ReverseOrientation xor a handedness-swapping transform (used without vertex normals).
    pub flip_normals: bool,
}

/// A ray–patch hit: parametric (u, v) and the ray distance.
#[derive(Clone, Copy, Debug)]
pub struct BilinearHit {
    pub uv: Vec2,
    pub t: f32,
}

/// The real roots of a·x² + b·x + c, smaller first; a linear equation when a = 0
/// (pbrt-v4 `Quadratic`).
fn quadratic(a: f32, b: f32, c: f32) -> Option<(f32, f32)> {
    if a == 0.0 {
        if b == 0.0 {
            return None;
        }
        let x = -c / b;
        return Some((x, x));
    }
    let discrim = (b as f64) * (b as f64) - 4.0 * (a as f64) * (c as f64);
    if discrim < 0.0 {
        return None;
    }
    let root = discrim.sqrt() as f32;
    let q = -0.5 * (b + root.copysign(b));
    let (x0, x1) = (q / a, c / q);
    Some(if x0 > x1 { (x1, x0) } else { (x0, x1) })
}

#[inline]
fn det3(a: Vec3, b: Vec3, c: Vec3) -> f32 {
    a.dot(b.cross(c))
}

#[inline]
fn lerp3(t: f32, a: Vec3, b: Vec3) -> Vec3 {
    (1.0 - t) * a + t * b
}

/// pbrt-v4 `IntersectBilinearPatch`: the closest hit with 0 < t < `t_max`.
pub fn intersect_bilinear_patch(
    ray: &Ray,
    t_max: f32,
    p00: Vec3,
    p10: Vec3,
    p01: Vec3,
    p11: Vec3,
) -> Option<BilinearHit> {
    let (o, d) = (ray.o, ray.d);
    // Quadratic coefficients of the distance between the ray and the u iso-lines.
    let a = (p10 - p00).cross(p01 - p11).dot(d);
    let c = (p00 - o).cross(d).dot(p01 - p00);
    let b = (p10 - o).cross(d).dot(p11 - p10) - (a + c);
    let (u1, u2) = quadratic(a, b, c)?;
    // §6.8.7: a t this small may really be behind the origin.
    let eps = gamma(10)
        * (o.abs().max_element()
            + d.abs().max_element()
            + p00.abs().max_element()
            + p10.abs().max_element()
            + p01.abs().max_element()
            + p11.abs().max_element());
    let mut best: Option<BilinearHit> = None;
    let mut t = t_max;
    for (k, u) in [u1, u2].into_iter().enumerate() {
        if !(0.0..=1.0).contains(&u) || (k == 1 && u2 == u1) {
            continue;
        }
        // v and t where the ray comes closest to the line f_u (eq. 6.16, 6.17).
        let uo = lerp3(u, p00, p10);
        let ud = lerp3(u, p01, p11) - uo;
        let deltao = uo - o;
        let perp = d.cross(ud);
        let p2 = perp.length_squared();
        let v_num = det3(deltao, d, perp);
        let t_num = det3(deltao, ud, perp);
        if p2 == 0.0 || !(0.0..=p2).contains(&v_num) {
            continue;
        }
        let tk = t_num / p2;
        if tk > eps && tk < t {
            t = tk;
            best = Some(BilinearHit {
                uv: Vec2::new(u, v_num / p2),
                t: tk,
            });
        }
    }
    best.filter(|h| h.t < t_max)
}

impl BilinearMesh {
    /// Transforms a description into world space; an error message if it is inconsistent.
    pub fn from_desc(
        d: &BilinearMeshDesc,
        world_from_object: &Transform,
        reverse: bool,
    ) -> Result<BilinearMesh, String> {
        if !d.indices.len().is_multiple_of(4) {
            return Err(format!(
                "{} indices is not a multiple of 4",
                d.indices.len()
            ));
        }
        let n = d.positions.len();
        if let Some(&bad) = d.indices.iter().find(|&&i| i as usize >= n) {
            return Err(format!("vertex index {bad} out of range ({n} vertices)"));
        }
        if !d.normals.is_empty() && d.normals.len() != n {
            return Err(format!("{} normals for {n} vertices", d.normals.len()));
        }
        if !d.uvs.is_empty() && d.uvs.len() != n {
            return Err(format!("{} uvs for {n} vertices", d.uvs.len()));
        }
        Ok(BilinearMesh {
            positions: d
                .positions
                .iter()
                .map(|&p| world_from_object.point(p))
                .collect(),
            normals: d
                .normals
                .iter()
                .map(|&nn| {
                    let nn = world_from_object.normal(nn);
                    (if reverse { -nn } else { nn }).normalize_or_zero()
                })
                .collect(),
            uvs: d.uvs.clone(),
            indices: d.indices.clone(),
            flip_normals: reverse ^ world_from_object.swaps_handedness(),
        })
    }

    #[inline]
    pub fn num_patches(&self) -> usize {
        self.indices.len() / 4
    }

    /// Corners p00, p10, p01, p11.
    #[inline]
    pub fn corners(&self, patch: u32) -> [Vec3; 4] {
        let i = 4 * patch as usize;
        [
            self.positions[self.indices[i] as usize],
            self.positions[self.indices[i + 1] as usize],
            self.positions[self.indices[i + 2] as usize],
            self.positions[self.indices[i + 3] as usize],
        ]
    }

    pub fn bounds(&self, patch: u32) -> Aabb {
        let [a, b, c, d] = self.corners(patch);
        Aabb::from_point(a)
            .union_point(b)
            .union_point(c)
            .union_point(d)
    }

    /// Whether the patch is a planar rectangle (pbrt-v4 `IsRectangle`).
    pub fn is_rectangle(&self, patch: u32) -> bool {
        let [p00, p10, p01, p11] = self.corners(patch);
        if p00 == p01 || p01 == p11 || p11 == p10 || p10 == p00 {
            return false;
        }
        let n = (p10 - p00).cross(p01 - p00).normalize_or_zero();
        if n == Vec3::ZERO || ((p11 - p00).normalize_or_zero().dot(n)).abs() > 1e-5 {
            return false;
        }
        let pc = 0.25 * (p00 + p01 + p10 + p11);
        let d2 = [p00, p01, p10, p11].map(|p| (p - pc).length_squared());
        d2[1..].iter().all(|&x| (x - d2[0]).abs() <= 1e-4 * d2[0])
    }

    /// Surface area: exact for rectangles, otherwise pbrt-v4's approximation by a 3×3 grid
    /// of quadrilaterals (half the cross product of their diagonals).
    pub fn area(&self, patch: u32) -> f32 {
        let [p00, p10, p01, p11] = self.corners(patch);
        if self.is_rectangle(patch) {
            return (p00 - p01).length() * (p00 - p10).length();
        }
        const NA: usize = 3;
        let at = |i: usize, j: usize| {
            let (u, v) = (i as f32 / NA as f32, j as f32 / NA as f32);
            lerp3(u, lerp3(v, p00, p01), lerp3(v, p10, p11))
        };
        let mut area = 0.0;
        for i in 0..NA {
            for j in 0..NA {
                area += 0.5
                    * (at(i + 1, j + 1) - at(i, j))
                        .cross(at(i + 1, j) - at(i, j + 1))
                        .length();
            }
        }
        area
    }

    #[inline]
    pub fn intersect(&self, patch: u32, ray: &Ray, t_max: f32) -> Option<BilinearHit> {
        let [p00, p10, p01, p11] = self.corners(patch);
        intersect_bilinear_patch(ray, t_max, p00, p10, p01, p11)
    }

    /// Point, error bound, ∂p/∂u, ∂p/∂v at (u, v).
    fn eval(&self, patch: u32, uv: Vec2) -> (Vec3, Vec3, Vec3, Vec3) {
        let [p00, p10, p01, p11] = self.corners(patch);
        let (u, v) = (uv.x, uv.y);
        let p = lerp3(u, lerp3(v, p00, p01), lerp3(v, p10, p11));
        let dpdu = lerp3(v, p10, p11) - lerp3(v, p00, p01);
        let dpdv = lerp3(u, p01, p11) - lerp3(u, p00, p10);
        let p_error = gamma(6) * p00.abs().max(p10.abs()).max(p01.abs().max(p11.abs()));
        (p, p_error, dpdu, dpdv)
    }

    /// Texture coordinates at (u, v) and ∂p/∂s, ∂p/∂t (pbrt-v4: the patch's (u, v) when the
    /// mesh has no uvs).
    fn st(&self, patch: u32, uv: Vec2, dpdu: Vec3, dpdv: Vec3) -> (Vec2, Vec3, Vec3) {
        if self.uvs.is_empty() {
            return (uv, dpdu, dpdv);
        }
        let i = 4 * patch as usize;
        let t = |k: usize| self.uvs[self.indices[i + k] as usize];
        let (uv00, uv10, uv01, uv11) = (t(0), t(1), t(2), t(3));
        let l2 = |x: f32, a: Vec2, b: Vec2| (1.0 - x) * a + x * b;
        let st = l2(uv.x, l2(uv.y, uv00, uv01), l2(uv.y, uv10, uv11));
        let dstdu = l2(uv.y, uv10, uv11) - l2(uv.y, uv00, uv01);
        let dstdv = l2(uv.x, uv01, uv11) - l2(uv.x, uv00, uv10);
        let inv = |x: f32| if x.abs() < 1e-8 { 0.0 } else { 1.0 / x };
        let dpds = dpdu * inv(dstdu.x) + dpdv * inv(dstdv.x);
        let mut dpdt = dpdu * inv(dstdu.y) + dpdv * inv(dstdv.y);
        let c = dpds.cross(dpdt);
        if c == Vec3::ZERO {
            return (st, dpdu, dpdv);
        }
        if dpdu.cross(dpdv).dot(c) < 0.0 {
            dpdt = -dpdt;
        }
        (st, dpds, dpdt)
    }

    /// Geometric and shading normals at (u, v) as pbrt-v4 orients them: n = ∂p/∂u × ∂p/∂v,
    /// flipped for reverse orientation, or turned to the interpolated vertex normal's side.
    fn normals_at(&self, patch: u32, uv: Vec2, dpdu: Vec3, dpdv: Vec3) -> (Vec3, Vec3) {
        let mut n = dpdu.cross(dpdv).normalize_or_zero();
        if self.normals.is_empty() {
            if self.flip_normals {
                n = -n;
            }
            return (n, n);
        }
        let i = 4 * patch as usize;
        let nv = |k: usize| self.normals[self.indices[i + k] as usize];
        let (u, v) = (uv.x, uv.y);
        let ns = lerp3(u, lerp3(v, nv(0), nv(2)), lerp3(v, nv(1), nv(3))).normalize_or_zero();
        if ns == Vec3::ZERO {
            return (n, n);
        }
        if n.dot(ns) < 0.0 {
            n = -n;
        }
        (n, ns)
    }

    /// The oriented geometric normal at (u, v).
    pub fn normal_at(&self, patch: u32, uv: Vec2) -> Vec3 {
        let (_, _, dpdu, dpdv) = self.eval(patch, uv);
        self.normals_at(patch, uv, dpdu, dpdv).0
    }

    pub fn interaction(&self, patch: u32, ray: &Ray, hit: &BilinearHit) -> SurfaceInteraction {
        let (p, p_error, dpdu0, dpdv0) = self.eval(patch, hit.uv);
        let (st, dpdu, dpdv) = self.st(patch, hit.uv, dpdu0, dpdv0);
        let (n, ns) = self.normals_at(patch, hit.uv, dpdu, dpdv);
        let mut dpdu = dpdu;
        if dpdu.cross(n).length_squared() == 0.0 || !dpdu.is_finite() {
            dpdu = Frame::from_z(n).x;
        }
        SurfaceInteraction::new(ray, hit.t, (p, p_error), (n, ns), st, dpdu)
    }

    /// Corner weights |∂p/∂u × ∂p/∂v| at (0,0), (1,0), (0,1), (1,1) of the sampling warp.
    fn area_weights(&self, patch: u32) -> [f32; 4] {
        let [p00, p10, p01, p11] = self.corners(patch);
        [
            (p10 - p00).cross(p01 - p00).length(),
            (p10 - p00).cross(p11 - p10).length(),
            (p01 - p00).cross(p11 - p01).length(),
            (p11 - p10).cross(p11 - p01).length(),
        ]
    }

    /// Samples a point by area (pdf per area). Rectangles are sampled uniformly in (u, v);
    /// other patches by the bilinear warp of the corner Jacobians (pbrt-v4
    /// `BilinearPatch::Sample`).
    pub fn sample_area(&self, patch: u32, u: Vec2) -> ShapeSample {
        let (uv, pdf_uv) = if self.is_rectangle(patch) {
            (u, 1.0)
        } else {
            let w = self.area_weights(patch);
            let uv = sampling::sample_bilinear(u, w);
            (uv, sampling::bilinear_pdf(uv, w))
        };
        let (p, p_error, dpdu, dpdv) = self.eval(patch, uv);
        let (n, _) = self.normals_at(patch, uv, dpdu, dpdv);
        let jac = dpdu.cross(dpdv).length();
        ShapeSample {
            p,
            p_error,
            n,
            pdf: if jac == 0.0 { 0.0 } else { pdf_uv / jac },
        }
    }

    /// The per-area density of [`Self::sample_area`] at the surface point with parameters
    /// `uv`.
    pub fn pdf_area(&self, patch: u32, uv: Vec2) -> f32 {
        let pdf_uv = if self.is_rectangle(patch) {
            1.0
        } else {
            sampling::bilinear_pdf(uv, self.area_weights(patch))
        };
        let (_, _, dpdu, dpdv) = self.eval(patch, uv);
        let jac = dpdu.cross(dpdv).length();
        if jac == 0.0 {
            0.0
        } else {
            pdf_uv / jac
        }
    }

    /// The (u, v) of a point on the patch: the hit of a ray from `from` through it.
    pub fn uv_of(&self, patch: u32, from: Vec3, p: Vec3) -> Option<Vec2> {
        let d = p - from;
        let len = d.length();
        if len == 0.0 {
            return None;
        }
        let ray = Ray::new(from, d / len);
        self.intersect(patch, &ray, len * 1.001 + 1e-6)
            .map(|h| h.uv)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shape::triangle::intersect_triangle;

    struct Rng(u64);
    impl Rng {
        fn f(&mut self) -> f32 {
            self.0 = self
                .0
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((self.0 >> 40) as f32) / (1u64 << 24) as f32
        }
        fn v(&mut self, s: f32) -> Vec3 {
            Vec3::new(
                s * (2.0 * self.f() - 1.0),
                s * (2.0 * self.f() - 1.0),
                s * (2.0 * self.f() - 1.0),
            )
        }
    }

    fn mesh(c: [Vec3; 4]) -> BilinearMesh {
        BilinearMesh {
            positions: c.to_vec(),
            indices: vec![0, 1, 2, 3],
            ..Default::default()
        }
    }

    #[test]
    fn planar_patch_hits_match_its_two_triangles() {
        // A planar, non-rectangular quadrilateral: the patch is the union of triangles
        // (p00, p10, p11) and (p00, p11, p01).
        let c = [
            Vec3::new(0.0, 0.0, 1.0),
            Vec3::new(2.0, 0.2, 1.0),
            Vec3::new(-0.3, 1.5, 1.0),
            Vec3::new(1.8, 1.9, 1.0),
        ];
        let m = mesh(c);
        let mut rng = Rng(7);
        let (mut hits, mut agree) = (0, 0);
        for _ in 0..20000 {
            let o = Vec3::new(0.8, 0.9, -2.0) + rng.v(0.5);
            let target = Vec3::new(-0.5 + 3.0 * rng.f(), -0.5 + 3.0 * rng.f(), 1.0);
            let ray = Ray::new(o, (target - o).normalize());
            let b = m.intersect(0, &ray, f32::INFINITY);
            let t1 = intersect_triangle(ray.o, ray.d, f32::INFINITY, c[0], c[1], c[3]);
            let t2 = intersect_triangle(ray.o, ray.d, f32::INFINITY, c[0], c[3], c[2]);
            let tri = t1.map(|h| h.t).or(t2.map(|h| h.t));
            match (b, tri) {
                (Some(h), Some(t)) => {
                    hits += 1;
                    assert!((h.t - t).abs() < 1e-4 * t, "{} vs {t}", h.t);
                    agree += 1;
                }
                (None, None) => agree += 1,
                // Rays grazing the shared diagonal or the border may disagree in rounding.
                (b, t) => {
                    let p = ray.at(b.map(|h| h.t).or(t).unwrap());
                    let near_edge = [(0, 1), (1, 3), (3, 2), (2, 0)].iter().any(|&(i, j)| {
                        let (a, e) = (c[i], c[j] - c[i]);
                        let s = ((p - a).dot(e) / e.length_squared()).clamp(0.0, 1.0);
                        (a + s * e - p).length() < 1e-4
                    });
                    assert!(near_edge, "patch {b:?} vs triangles {t:?} at {p}");
                }
            }
        }
        assert!(hits > 5000 && agree > 19990, "{hits} hits, {agree} agree");
    }

    #[test]
    fn non_planar_hits_satisfy_the_bilinear_equation() {
        let mut rng = Rng(99);
        let mut hits = 0;
        for _ in 0..200 {
            let c = [
                Vec3::new(0.0, 0.0, 0.0) + rng.v(0.3),
                Vec3::new(1.0, 0.0, 0.0) + rng.v(0.3),
                Vec3::new(0.0, 1.0, 0.0) + rng.v(0.3),
                Vec3::new(1.0, 1.0, 0.0) + rng.v(0.3),
            ];
            let m = mesh(c);
            for _ in 0..50 {
                let o = Vec3::new(0.5, 0.5, 3.0) + rng.v(1.0);
                let target = Vec3::new(rng.f() * 1.4 - 0.2, rng.f() * 1.4 - 0.2, 0.0);
                let ray = Ray::new(o, (target - o).normalize());
                if let Some(h) = m.intersect(0, &ray, f32::INFINITY) {
                    hits += 1;
                    let (u, v) = (h.uv.x, h.uv.y);
                    assert!((0.0..=1.0).contains(&u) && (0.0..=1.0).contains(&v));
                    let f = (1.0 - u) * (1.0 - v) * c[0]
                        + u * (1.0 - v) * c[1]
                        + (1.0 - u) * v * c[2]
                        + u * v * c[3];
                    assert!((f - ray.at(h.t)).length() < 1e-4, "{f} vs {}", ray.at(h.t));
                    let si = m.interaction(0, &ray, &h);
                    assert!((si.p - f).length() < 1e-4);
                    assert!(si.n.is_normalized());
                }
            }
        }
        assert!(hits > 3000, "{hits}");
    }

    #[test]
    fn saddle_has_two_hits_and_the_closer_is_reported() {
        // A saddle (corners alternately up and down): a ray in the plane x + y = 1 below the
        // middle crosses it twice. The reported t must be the first crossing, found here by
        // marching along the ray and evaluating the bilinear formula.
        let c = [
            Vec3::new(0.0, 0.0, 1.0),
            Vec3::new(1.0, 0.0, -1.0),
            Vec3::new(0.0, 1.0, -1.0),
            Vec3::new(1.0, 1.0, 1.0),
        ];
        let m = mesh(c);
        let ray = Ray::new(
            Vec3::new(-1.0, 2.0, -0.5),
            Vec3::new(1.0, -1.0, 0.0).normalize(),
        );
        let h = m.intersect(0, &ray, f32::INFINITY).unwrap();
        // Brute force along the ray: the first sign change of z_ray − z_surface.
        let surf = |x: f32, y: f32| {
            let (u, v) = (x, y);
            ((1.0 - u) * (1.0 - v) * c[0]
                + u * (1.0 - v) * c[1]
                + (1.0 - u) * v * c[2]
                + u * v * c[3])
                .z
        };
        let mut t_first = None;
        let mut prev = None;
        for k in 0..=200000 {
            let t = 4.0 * k as f32 / 200000.0;
            let p = ray.at(t);
            if !(0.0..=1.0).contains(&p.x) || !(0.0..=1.0).contains(&p.y) {
                continue;
            }
            let s = p.z - surf(p.x, p.y);
            if let Some(q) = prev {
                if (q < 0.0) != (s < 0.0) {
                    t_first = Some(t);
                    break;
                }
            }
            prev = Some(s);
        }
        let t_first = t_first.expect("the ray crosses the saddle");
        assert!((h.t - t_first).abs() < 1e-3, "{} vs {t_first}", h.t);
    }

    #[test]
    fn area_sampling_integrates_to_the_area_and_matches_its_pdf() {
        let mut rng = Rng(3);
        for case in 0..2 {
            let c = if case == 0 {
                [
                    Vec3::ZERO,
                    Vec3::new(2.0, 0.0, 0.0),
                    Vec3::new(0.0, 1.0, 0.0),
                    Vec3::new(2.0, 1.0, 0.0),
                ]
            } else {
                [
                    Vec3::new(0.0, 0.0, 0.0),
                    Vec3::new(2.0, 0.0, 0.5),
                    Vec3::new(0.0, 1.0, 0.3),
                    Vec3::new(2.5, 1.5, -0.4),
                ]
            };
            let m = mesh(c);
            assert_eq!(m.is_rectangle(0), case == 0);
            // E[1/pdf] = the exact area ∫∫|∂p/∂u × ∂p/∂v| du dv, which a fine midpoint rule
            // gives independently of the sampler.
            let mut exact = 0.0f64;
            let g = 400;
            for i in 0..g {
                for j in 0..g {
                    let uv = Vec2::new((i as f32 + 0.5) / g as f32, (j as f32 + 0.5) / g as f32);
                    let (_, _, du, dv) = m.eval(0, uv);
                    exact += du.cross(dv).length() as f64 / (g * g) as f64;
                }
            }
            let n = 200000;
            let (mut sum, mut sum2) = (0.0f64, 0.0f64);
            for _ in 0..n {
                let s = m.sample_area(0, Vec2::new(rng.f(), rng.f()));
                let x = 1.0 / s.pdf as f64;
                sum += x;
                sum2 += x * x;
                // The sample lies on the patch and pdf_area agrees with the sample's pdf.
                let uv = m
                    .uv_of(0, s.p + s.n, s.p)
                    .or_else(|| m.uv_of(0, s.p - s.n, s.p))
                    .unwrap();
                let pa = m.pdf_area(0, uv);
                assert!((pa - s.pdf).abs() < 1e-3 * s.pdf, "{pa} vs {}", s.pdf);
            }
            let mean = sum / n as f64;
            let var = (sum2 / n as f64 - mean * mean).max(0.0);
            let sigma = (var / n as f64).sqrt();
            assert!(
                (mean - exact).abs() <= 4.0 * sigma + 1e-6 * exact,
                "{mean} vs {exact} (σ {sigma})"
            );
            // pbrt-v4's 3×3 area approximation is close to the exact area.
            assert!(
                ((m.area(0) as f64) - exact).abs() < 0.01 * exact,
                "{} vs {exact}",
                m.area(0)
            );
        }
    }

    #[test]
    fn orientation_follows_pbrt() {
        // n = ∂p/∂u × ∂p/∂v: +z for p10 along +x and p01 along +y.
        let mut m = mesh([Vec3::ZERO, Vec3::X, Vec3::Y, Vec3::new(1.0, 1.0, 0.0)]);
        assert!((m.normal_at(0, Vec2::splat(0.5)) - Vec3::Z).length() < 1e-6);
        m.flip_normals = true;
        assert!((m.normal_at(0, Vec2::splat(0.5)) + Vec3::Z).length() < 1e-6);
        // Vertex normals decide the side.
        m.flip_normals = false;
        m.normals = vec![-Vec3::Z; 4];
        assert!((m.normal_at(0, Vec2::splat(0.5)) + Vec3::Z).length() < 1e-6);
    }
}
