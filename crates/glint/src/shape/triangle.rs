//! Ray–triangle intersection.
//!
//! [`intersect_triangle`] is pbrt-v4's watertight test (Woop, Benthin and Wald 2013, "Watertight
//! Ray/Triangle Intersection"; pbrt-v4 `IntersectTriangle` in `shapes.cpp`): the vertices are
//! translated to the ray origin, permuted so that the ray's dominant axis is z, and sheared so
//! that the ray becomes the +z axis. The hit is then decided by the signs of three 2D edge
//! functions evaluated at the origin. Adjacent triangles evaluate the *same* edge function for
//! a shared edge (up to sign), so a ray through an edge or a vertex can never slip between the
//! triangles that share it. Edge functions are evaluated in f32 as in Woop et al. (a shared
//! edge evaluates the same products in both triangles, so their signs agree; pbrt-v4 uses an
//! FMA-based difference of products, which is a library call without FMA enabled at compile
//! time); where one rounds to exactly zero they are recomputed in f64 (whose products of f32
//! values are exact). The hit distance must be greater than a conservative bound on its own
//! rounding error, so a ray leaving a surface cannot re-hit it at a tiny `t`.
//!
//! [`intersect_triangle_moller_trumbore`] is the classic Möller–Trumbore (1997) test, kept for
//! comparison in tests and benchmarks; it is not watertight.

use crate::math::{gamma, max_dimension};
use glam::Vec3;

/// A ray–triangle hit: distance along the ray (in units of `|d|`) and the barycentric
/// coordinates of the hit point; `b0`, `b1`, `b2` weight `p0`, `p1`, `p2` and sum to 1.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TriangleHit {
    pub t: f32,
    pub b0: f32,
    pub b1: f32,
    pub b2: f32,
}

/// `a·b − c·d` in f64, where products of f32 values are exact: the sign is exact, and the
/// result is zero only when the exact value is (or underflows f32).
#[inline(always)]
pub(crate) fn difference_of_products_f64(a: f32, b: f32, c: f32, d: f32) -> f32 {
    (a as f64 * b as f64 - c as f64 * d as f64) as f32
}

/// Σ bᵢ·vᵢ: a per-vertex attribute (position, uv, normal) interpolated at barycentrics `b`.
#[inline(always)]
pub fn barycentric<T>(b: [f32; 3], v: [T; 3]) -> T
where
    T: Copy + std::ops::Add<Output = T>,
    f32: std::ops::Mul<T, Output = T>,
{
    b[0] * v[0] + b[1] * v[1] + b[2] * v[2]
}

/// The point at barycentrics `b` of the triangle `v`, with the bound on its rounding error
/// in units of `gamma(n)` (pbrt-v4 eq. 6.31: Σ |bᵢ·vᵢ|); the caller scales it by the
/// γ of its computation (7 for an intersection, 6 for a sampled point).
#[inline(always)]
pub fn barycentric_point(b: [f32; 3], v: [Vec3; 3]) -> (Vec3, Vec3) {
    let p = barycentric(b, v);
    let err = (b[0] * v[0]).abs() + (b[1] * v[1]).abs() + (b[2] * v[2]).abs();
    (p, err)
}

#[inline(always)]
fn permute(v: Vec3, kx: usize, ky: usize, kz: usize) -> Vec3 {
    Vec3::new(v[kx], v[ky], v[kz])
}

/// pbrt-v4's watertight ray–triangle test. Returns the hit if `0 < t < t_max` (with `t`
/// conservatively above its rounding error) and `None` for misses and degenerate triangles.
#[inline]
pub fn intersect_triangle(
    o: Vec3,
    d: Vec3,
    t_max: f32,
    p0: Vec3,
    p1: Vec3,
    p2: Vec3,
) -> Option<TriangleHit> {
    // Degenerate triangle: no hit.
    if is_degenerate(p0, p1, p2) {
        return None;
    }
    WatertightRay::new(o, d).intersect(t_max, p0, p1, p2)
}

/// Whether [`intersect_triangle`] treats the triangle as degenerate (zero area: it can never
/// be hit). Accelerators that precompute triangle data leave such triangles out.
#[inline(always)]
pub fn is_degenerate(p0: Vec3, p1: Vec3, p2: Vec3) -> bool {
    (p2 - p0).cross(p1 - p0).length_squared() == 0.0
}

/// The per-ray part of the watertight test (the axis permutation and the shear of Woop et
/// al. 2013, §3), computed once per ray so that a traversal testing many triangles pays for
/// it once. [`WatertightRay::intersect`] does exactly the arithmetic of
/// [`intersect_triangle`] (which is built on it), so hits are bit-identical.
#[derive(Clone, Copy, Debug)]
pub struct WatertightRay {
    pub(crate) o: Vec3,
    pub(crate) kx: u8,
    pub(crate) ky: u8,
    pub(crate) kz: u8,
    /// False for a zero (or NaN-dominant) direction: nothing can be hit.
    pub(crate) valid: bool,
    pub(crate) sx: f32,
    pub(crate) sy: f32,
    pub(crate) sz: f32,
}

impl WatertightRay {
    #[inline(always)]
    pub fn new(o: Vec3, d: Vec3) -> WatertightRay {
        // Permute so that the ray direction's largest-magnitude component is z.
        let kz = max_dimension(d.abs());
        let kx = if kz == 2 { 0 } else { kz + 1 };
        let ky = if kx == 2 { 0 } else { kx + 1 };
        let d = permute(d, kx, ky, kz);
        // Shear so that the ray direction becomes +z (z is only sheared if there is a
        // candidate hit, in `intersect`).
        WatertightRay {
            o,
            kx: kx as u8,
            ky: ky as u8,
            kz: kz as u8,
            valid: d.z != 0.0,
            sx: -d.x / d.z,
            sy: -d.y / d.z,
            sz: 1.0 / d.z,
        }
    }

    /// The triangle part of the watertight test; the caller has checked that the triangle is
    /// not degenerate ([`is_degenerate`]).
    #[inline(always)]
    pub fn intersect(&self, t_max: f32, p0: Vec3, p1: Vec3, p2: Vec3) -> Option<TriangleHit> {
        if !self.valid {
            // Zero direction (or NaN): nothing to hit.
            return None;
        }
        let (kx, ky, kz) = (self.kx as usize, self.ky as usize, self.kz as usize);
        let (sx, sy, sz) = (self.sx, self.sy, self.sz);
        let o = self.o;
        // Permutation by indexing a 4-array with `k & 3`: no bounds checks or branches (the
        // same values as `permute`).
        let perm = |v: Vec3| {
            let a = [v.x, v.y, v.z, 0.0];
            Vec3::new(a[kx & 3], a[ky & 3], a[kz & 3])
        };

        // Translate vertices to the ray origin, and permute.
        let mut p0t = perm(p0 - o);
        let mut p1t = perm(p1 - o);
        let mut p2t = perm(p2 - o);

        // Shear x and y.
        p0t.x += sx * p0t.z;
        p0t.y += sy * p0t.z;
        p1t.x += sx * p1t.z;
        p1t.y += sy * p1t.z;
        p2t.x += sx * p2t.z;
        p2t.y += sy * p2t.z;

        // Edge functions in f32 (Woop et al. 2013): an edge shared by two triangles evaluates
        // the same products in both, so its sign is consistent even where it is inexact.
        let mut e0 = p1t.x * p2t.y - p1t.y * p2t.x;
        let mut e1 = p2t.x * p0t.y - p2t.y * p0t.x;
        let mut e2 = p0t.x * p1t.y - p0t.y * p1t.x;

        // Exactly on an edge (or rounded to it): decide in f64, where the sign is exact.
        if e0 == 0.0 || e1 == 0.0 || e2 == 0.0 {
            e0 = difference_of_products_f64(p1t.x, p2t.y, p1t.y, p2t.x);
            e1 = difference_of_products_f64(p2t.x, p0t.y, p2t.y, p0t.x);
            e2 = difference_of_products_f64(p0t.x, p1t.y, p0t.y, p1t.x);
        }

        // Edge and determinant tests.
        if (e0 < 0.0 || e1 < 0.0 || e2 < 0.0) && (e0 > 0.0 || e1 > 0.0 || e2 > 0.0) {
            return None;
        }
        let det = e0 + e1 + e2;
        if det == 0.0 || det.is_nan() {
            return None;
        }

        // Scaled hit distance, tested against (0, t_max) without dividing.
        p0t.z *= sz;
        p1t.z *= sz;
        p2t.z *= sz;
        let t_scaled = e0 * p0t.z + e1 * p1t.z + e2 * p2t.z;
        if (det < 0.0 && (t_scaled >= 0.0 || t_scaled < t_max * det))
            || (det > 0.0 && (t_scaled <= 0.0 || t_scaled > t_max * det))
        {
            return None;
        }

        let inv_det = 1.0 / det;
        let b0 = e0 * inv_det;
        let b1 = e1 * inv_det;
        let b2 = e2 * inv_det;
        let t = t_scaled * inv_det;
        // `t_scaled > t_max * det` can round either way; make `t < t_max` strict.
        if t.is_nan() || t >= t_max {
            return None;
        }

        // Ensure t is conservatively greater than zero (pbrt-v4 §6.8.4).
        let max_zt = p0t.z.abs().max(p1t.z.abs()).max(p2t.z.abs());
        let delta_z = gamma(3) * max_zt;
        let max_xt = p0t.x.abs().max(p1t.x.abs()).max(p2t.x.abs());
        let max_yt = p0t.y.abs().max(p1t.y.abs()).max(p2t.y.abs());
        let delta_x = gamma(5) * (max_xt + max_zt);
        let delta_y = gamma(5) * (max_yt + max_zt);
        let delta_e = 2.0 * (gamma(2) * max_xt * max_yt + delta_y * max_xt + delta_x * max_yt);
        let max_e = e0.abs().max(e1.abs()).max(e2.abs());
        let delta_t =
            3.0 * (gamma(3) * max_e * max_zt + delta_e * max_zt + delta_z * max_e) * inv_det.abs();
        if t <= delta_t {
            return None;
        }

        Some(TriangleHit { t, b0, b1, b2 })
    }
}

/// The classic Möller–Trumbore (1997) ray–triangle test (not watertight), with the same
/// contract as [`intersect_triangle`]: `0 < t < t_max`, `None` for degenerate triangles.
#[inline]
pub fn intersect_triangle_moller_trumbore(
    o: Vec3,
    d: Vec3,
    t_max: f32,
    p0: Vec3,
    p1: Vec3,
    p2: Vec3,
) -> Option<TriangleHit> {
    let e1 = p1 - p0;
    let e2 = p2 - p0;
    let pvec = d.cross(e2);
    let det = e1.dot(pvec);
    if det == 0.0 || !det.is_finite() {
        return None;
    }
    let inv_det = 1.0 / det;
    let tvec = o - p0;
    let u = tvec.dot(pvec) * inv_det;
    if !(0.0..=1.0).contains(&u) {
        return None;
    }
    let qvec = tvec.cross(e1);
    let v = d.dot(qvec) * inv_det;
    if v < 0.0 || u + v > 1.0 {
        return None;
    }
    let t = e2.dot(qvec) * inv_det;
    if !(t > 0.0 && t < t_max) {
        return None;
    }
    Some(TriangleHit {
        t,
        b0: 1.0 - u - v,
        b1: u,
        b2: v,
    })
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// [`XorShift64Star`] from a fixed seed, with the draws these tests need.
    struct Rng(crate::math::XorShift64Star);
    impl Rng {
        fn new(seed: u64) -> Rng {
            Rng(crate::math::XorShift64Star(seed))
        }
        fn next_u64(&mut self) -> u64 {
            self.0.next_u64()
        }
        fn f32(&mut self) -> f32 {
            self.0.next_f32()
        }
        fn range(&mut self, a: f32, b: f32) -> f32 {
            a + (b - a) * self.f32()
        }
        fn vec(&mut self, a: f32, b: f32) -> Vec3 {
            Vec3::new(self.range(a, b), self.range(a, b), self.range(a, b))
        }
        fn dir(&mut self) -> Vec3 {
            loop {
                let v = self.vec(-1.0, 1.0);
                let l = v.length_squared();
                if l > 1e-4 && l <= 1.0 {
                    return v / l.sqrt();
                }
            }
        }
    }

    #[test]
    fn simple_hit_and_barycentrics() {
        let (p0, p1, p2) = (
            Vec3::new(0.0, 0.0, 1.0),
            Vec3::new(1.0, 0.0, 1.0),
            Vec3::new(0.0, 1.0, 1.0),
        );
        let o = Vec3::new(0.25, 0.5, 0.0);
        let d = Vec3::Z;
        for f in [intersect_triangle, intersect_triangle_moller_trumbore] {
            let h = f(o, d, f32::INFINITY, p0, p1, p2).expect("hit");
            assert!((h.t - 1.0).abs() < 1e-6);
            assert!((h.b0 - 0.25).abs() < 1e-6, "{h:?}");
            assert!((h.b1 - 0.25).abs() < 1e-6, "{h:?}");
            assert!((h.b2 - 0.5).abs() < 1e-6, "{h:?}");
            let p = h.b0 * p0 + h.b1 * p1 + h.b2 * p2;
            assert!((p - (o + h.t * d)).length() < 1e-6);
            // Unnormalised direction: t is in units of |d|.
            let h2 = f(o, 4.0 * d, f32::INFINITY, p0, p1, p2).unwrap();
            assert!((h2.t - 0.25).abs() < 1e-6);
            // Behind the origin: miss.
            assert!(f(o, -d, f32::INFINITY, p0, p1, p2).is_none());
            // Outside: miss.
            assert!(f(Vec3::new(0.8, 0.8, 0.0), d, f32::INFINITY, p0, p1, p2).is_none());
        }
    }

    #[test]
    fn t_max_is_respected() {
        let (p0, p1, p2) = (
            Vec3::new(-1.0, -1.0, 2.0),
            Vec3::new(1.0, -1.0, 2.0),
            Vec3::new(0.0, 1.0, 2.0),
        );
        for f in [intersect_triangle, intersect_triangle_moller_trumbore] {
            assert!(f(Vec3::ZERO, Vec3::Z, 2.5, p0, p1, p2).is_some());
            assert!(f(Vec3::ZERO, Vec3::Z, 1.5, p0, p1, p2).is_none());
            // Strict: a hit exactly at t_max is rejected.
            assert!(f(Vec3::ZERO, Vec3::Z, 2.0, p0, p1, p2).is_none());
            assert!(f(
                Vec3::ZERO,
                Vec3::Z,
                crate::math::next_float_up(2.0),
                p0,
                p1,
                p2
            )
            .is_some());
            assert!(f(Vec3::ZERO, Vec3::Z, 0.0, p0, p1, p2).is_none());
        }
    }

    #[test]
    fn degenerate_triangles_never_hit() {
        let mut rng = Rng::new(0x1234_5678_9abc_def1);
        for _ in 0..2000 {
            let a = rng.vec(-1.0, 1.0);
            let b = rng.vec(-1.0, 1.0);
            let s = rng.f32();
            // Collinear, coincident and point triangles.
            let tris = [(a, b, a + s * (b - a)), (a, a, b), (a, a, a)];
            let o = rng.vec(-3.0, 3.0);
            let target = a + rng.f32() * (b - a);
            let d = target - o;
            for (p0, p1, p2) in tris {
                assert!(intersect_triangle(o, d, f32::INFINITY, p0, p1, p2).is_none());
                assert!(intersect_triangle(o, d, f32::INFINITY, p2, p0, p1).is_none());
            }
        }
        // Zero direction.
        let (p0, p1, p2) = (Vec3::X, Vec3::Y, Vec3::Z);
        assert!(intersect_triangle(Vec3::ZERO, Vec3::ZERO, 1e30, p0, p1, p2).is_none());
    }

    #[test]
    fn watertight_agrees_with_moller_trumbore() {
        let mut rng = Rng::new(0xdead_beef_cafe_f00d);
        let mut hits = 0;
        let mut disagreements = 0;
        let n = 200_000;
        for _ in 0..n {
            let p0 = rng.vec(-1.0, 1.0);
            let p1 = rng.vec(-1.0, 1.0);
            let p2 = rng.vec(-1.0, 1.0);
            let o = rng.vec(-3.0, 3.0);
            // Aim near the triangle half of the time so that hits are common.
            let d = if rng.f32() < 0.5 {
                let (u, v) = (rng.range(-0.2, 1.2), rng.range(-0.2, 1.2));
                p0 + u * (p1 - p0) + v * (p2 - p0) - o
            } else {
                rng.dir()
            };
            let t_max = if rng.f32() < 0.2 {
                rng.range(0.0, 5.0)
            } else {
                f32::INFINITY
            };
            let w = intersect_triangle(o, d, t_max, p0, p1, p2);
            let m = intersect_triangle_moller_trumbore(o, d, t_max, p0, p1, p2);
            // Both tests are exact up to rounding, which grows as the ray grazes the plane:
            // scale the tolerance by 1/|cos θ| and the magnitude of the coordinates.
            let ng = (p1 - p0).cross(p2 - p0);
            let cos = (ng.dot(d) / (ng.length() * d.length())).abs();
            let scale = p0
                .abs()
                .max(p1.abs())
                .max(p2.abs())
                .max(o.abs())
                .max_element();
            let tol = 1e-5 * scale / cos.max(1e-6);
            match (w, m) {
                (Some(w), Some(m)) => {
                    hits += 1;
                    assert!(
                        ((w.t - m.t) * d.length()).abs() <= tol,
                        "t differs: {w:?} {m:?}"
                    );
                    let pw = w.b0 * p0 + w.b1 * p1 + w.b2 * p2;
                    let pm = m.b0 * p0 + m.b1 * p1 + m.b2 * p2;
                    assert!(
                        (pw - pm).length() <= tol,
                        "barycentrics differ: {w:?} {m:?}"
                    );
                    assert!((w.b0 + w.b1 + w.b2 - 1.0).abs() < 1e-5);
                }
                (None, None) => {}
                (one, other) => {
                    // Allowed only within a tiny distance of an edge or of t_max / t = 0.
                    let h = one.or(other).unwrap();
                    let min_b = h.b0.min(h.b1).min(h.b2);
                    let edge_dist = min_b.abs() * ng.length()
                        / (p1 - p0)
                            .length()
                            .max((p2 - p1).length())
                            .max((p0 - p2).length());
                    let near_t =
                        ((h.t - t_max) * d.length()).abs() <= tol || h.t * d.length() <= tol;
                    assert!(
                        edge_dist <= tol || near_t,
                        "disagreement away from the edges: w={one:?} mt={other:?}"
                    );
                    disagreements += 1;
                }
            }
        }
        assert!(
            hits > n / 10,
            "too few hits ({hits}) to be a meaningful test"
        );
        assert!(disagreements < n / 1000, "{disagreements} disagreements");
    }

    /// A closed triangle mesh: an icosahedron subdivided `levels` times, projected onto the
    /// unit sphere, with shared vertices (so neighbouring triangles share exact edges).
    /// The closed cube [−1, 1]³ as 12 consistently wound triangles.
    pub(crate) fn cube() -> (Vec<Vec3>, Vec<[u32; 3]>) {
        let v: Vec<Vec3> = (0..8)
            .map(|i| {
                Vec3::new(
                    if i & 1 == 0 { -1.0 } else { 1.0 },
                    if i & 2 == 0 { -1.0 } else { 1.0 },
                    if i & 4 == 0 { -1.0 } else { 1.0 },
                )
            })
            .collect();
        let quads = [
            [0, 2, 3, 1],
            [4, 5, 7, 6],
            [0, 1, 5, 4],
            [2, 6, 7, 3],
            [0, 4, 6, 2],
            [1, 3, 7, 5],
        ];
        let mut f = Vec::new();
        for q in quads {
            f.push([q[0], q[1], q[2]]);
            f.push([q[0], q[2], q[3]]);
        }
        (v, f)
    }

    pub(crate) fn icosphere(levels: u32) -> (Vec<Vec3>, Vec<[u32; 3]>) {
        let t = (1.0 + 5f32.sqrt()) / 2.0;
        let mut v: Vec<Vec3> = [
            (-1.0, t, 0.0),
            (1.0, t, 0.0),
            (-1.0, -t, 0.0),
            (1.0, -t, 0.0),
            (0.0, -1.0, t),
            (0.0, 1.0, t),
            (0.0, -1.0, -t),
            (0.0, 1.0, -t),
            (t, 0.0, -1.0),
            (t, 0.0, 1.0),
            (-t, 0.0, -1.0),
            (-t, 0.0, 1.0),
        ]
        .iter()
        .map(|&(x, y, z)| Vec3::new(x, y, z).normalize())
        .collect();
        let mut f: Vec<[u32; 3]> = vec![
            [0, 11, 5],
            [0, 5, 1],
            [0, 1, 7],
            [0, 7, 10],
            [0, 10, 11],
            [1, 5, 9],
            [5, 11, 4],
            [11, 10, 2],
            [10, 7, 6],
            [7, 1, 8],
            [3, 9, 4],
            [3, 4, 2],
            [3, 2, 6],
            [3, 6, 8],
            [3, 8, 9],
            [4, 9, 5],
            [2, 4, 11],
            [6, 2, 10],
            [8, 6, 7],
            [9, 8, 1],
        ];
        for _ in 0..levels {
            let mut cache = std::collections::HashMap::new();
            let mut mid = |a: u32, b: u32, v: &mut Vec<Vec3>| {
                let key = (a.min(b), a.max(b));
                *cache.entry(key).or_insert_with(|| {
                    v.push(((v[a as usize] + v[b as usize]) * 0.5).normalize());
                    v.len() as u32 - 1
                })
            };
            let mut nf = Vec::with_capacity(f.len() * 4);
            for [a, b, c] in f {
                let ab = mid(a, b, &mut v);
                let bc = mid(b, c, &mut v);
                let ca = mid(c, a, &mut v);
                nf.extend([[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]);
            }
            f = nf;
        }
        (v, f)
    }

    fn hits_any(o: Vec3, d: Vec3, v: &[Vec3], f: &[[u32; 3]]) -> bool {
        f.iter().any(|t| {
            intersect_triangle(
                o,
                d,
                f32::INFINITY,
                v[t[0] as usize],
                v[t[1] as usize],
                v[t[2] as usize],
            )
            .is_some()
        })
    }

    #[test]
    fn watertight_closed_icosphere() {
        let (v, f) = icosphere(2);
        let mut rng = Rng::new(42);
        let mut misses = 0;
        let mut n = 0;
        for i in 0..4000 {
            let o = rng.vec(-0.3, 0.3);
            // Aim at vertices and at points on shared edges exactly: the hard cases.
            let tri = f[(rng.next_u64() % f.len() as u64) as usize];
            let (a, b) = (v[tri[0] as usize], v[tri[1] as usize]);
            let target = match i % 3 {
                0 => a,
                1 => a + rng.f32() * (b - a),
                _ => a.lerp(b, 0.5),
            };
            n += 1;
            if !hits_any(o, target - o, &v, &f) {
                misses += 1;
            }
        }
        assert_eq!(misses, 0, "{misses} of {n} rays escaped the closed mesh");
    }

    #[test]
    fn watertight_closed_cube() {
        // A cube of 12 triangles; every ray from inside must hit, including rays through the
        // diagonals (shared edges) and corners (shared vertices).
        let (v, f) = cube();
        let mut rng = Rng::new(7);
        let mut misses = 0;
        let n = 20_000;
        for i in 0..n {
            let o = if i % 4 == 0 {
                Vec3::ZERO
            } else {
                rng.vec(-0.9, 0.9)
            };
            let tri = f[(rng.next_u64() % 12) as usize];
            let (a, c) = (v[tri[0] as usize], v[tri[2] as usize]);
            // Points on the quad diagonal (the edge shared by its two triangles), vertices,
            // and points on the cube's edges.
            let target = match i % 3 {
                0 => a + rng.f32() * (c - a),
                1 => v[(rng.next_u64() % 8) as usize],
                _ => a + rng.f32() * (v[tri[1] as usize] - a),
            };
            if !hits_any(o, target - o, &v, &f) {
                misses += 1;
            }
        }
        assert_eq!(misses, 0, "{misses} of {n} rays escaped the cube");
    }

    #[test]
    fn watertight_fan_over_square() {
        // A fan of triangles around the centre of the unit square at z = 1 (shared edges all
        // pass through the centre vertex). Rays from random origins aimed at the shared edges
        // and at the centre must each hit.
        let c = Vec3::new(0.5, 0.5, 1.0);
        let k = 16;
        let rim: Vec<Vec3> = (0..k)
            .map(|i| {
                let a = i as f32 / k as f32 * std::f32::consts::TAU;
                Vec3::new(0.5 + 0.5 * a.cos(), 0.5 + 0.5 * a.sin(), 1.0)
            })
            .collect();
        let tris: Vec<(Vec3, Vec3, Vec3)> = (0..k).map(|i| (c, rim[i], rim[(i + 1) % k])).collect();
        let mut rng = Rng::new(99);
        let mut misses = 0;
        for i in 0..20_000 {
            let o = Vec3::new(
                rng.range(-2.0, 3.0),
                rng.range(-2.0, 3.0),
                rng.range(-3.0, 0.0),
            );
            let e = rim[i % k];
            let target = if i % 5 == 0 {
                c
            } else {
                c + rng.range(0.01, 0.95) * (e - c)
            };
            let d = target - o;
            if !tris
                .iter()
                .any(|&(p0, p1, p2)| intersect_triangle(o, d, f32::INFINITY, p0, p1, p2).is_some())
            {
                misses += 1;
            }
        }
        assert_eq!(misses, 0);
    }

    #[test]
    fn no_self_intersection_after_robust_offset() {
        // A secondary ray leaving a hit point through pbrt-v4's error-bound offset
        // (gamma(7)·Σ|b_i p_i|, then `offset_ray_origin`) never re-hits its own triangle.
        use crate::geometry::offset_ray_origin;
        let mut rng = Rng::new(5);
        let mut spawned = 0;
        for _ in 0..20_000 {
            let c = rng.vec(-1000.0, 1000.0);
            let s = rng.range(0.01, 10.0);
            let (p0, p1, p2) = (
                c + s * rng.vec(-1.0, 1.0),
                c + s * rng.vec(-1.0, 1.0),
                c + s * rng.vec(-1.0, 1.0),
            );
            let o = c + s * 4.0 * rng.dir();
            let (u, v) = (rng.f32() * 0.5, rng.f32() * 0.5);
            let d = p0 + u * (p1 - p0) + v * (p2 - p0) - o;
            let Some(h) = intersect_triangle(o, d, f32::INFINITY, p0, p1, p2) else {
                continue;
            };
            let p = h.b0 * p0 + h.b1 * p1 + h.b2 * p2;
            let p_err = gamma(7) * ((h.b0 * p0).abs() + (h.b1 * p1).abs() + (h.b2 * p2).abs());
            let n = (p0 - p2).cross(p1 - p2).normalize();
            let w = rng.dir();
            let po = offset_ray_origin(p, p_err, n, w);
            spawned += 1;
            if let Some(h2) = intersect_triangle(po, w, f32::INFINITY, p0, p1, p2) {
                panic!("self-intersection at t = {} (first hit {h:?})", h2.t);
            }
        }
        assert!(spawned > 10_000);
    }
}
