//! Sampling warps from [0,1)^n to common domains, each with its pdf (pbrt-v4 `sampling.h`).

use super::{INV_2PI, INV_4PI, INV_PI, PI};
use glam::{DVec3, Vec2, Vec3};

/// Shirley–Chiu concentric map from the square to the unit disk (pbrt-v4
/// `SampleUniformDiskConcentric`); area-preserving, pdf 1/π.
#[inline]
pub fn sample_uniform_disk_concentric(u: Vec2) -> Vec2 {
    let o = 2.0 * u - Vec2::ONE;
    if o.x == 0.0 && o.y == 0.0 {
        return Vec2::ZERO;
    }
    // Both wedges' angles, then a select: which wedge a sample falls in is a coin toss, so
    // a branch on it mispredicts half the time, and the spare division costs less.
    let x_major = o.x.abs() > o.y.abs();
    let theta_x = (PI / 4.0) * (o.y / o.x);
    let theta_y = PI / 2.0 - (PI / 4.0) * (o.x / o.y);
    let r = if x_major { o.x } else { o.y };
    let theta = if x_major { theta_x } else { theta_y };
    let (sin, cos) = crate::math::trig::sin_cos_f32(theta);
    r * Vec2::new(cos, sin)
}

/// Cosine-weighted hemisphere around +z (Malley's method); pdf cos θ / π.
#[inline]
pub fn sample_cosine_hemisphere(u: Vec2) -> Vec3 {
    let d = sample_uniform_disk_concentric(u);
    let z = (1.0 - d.x * d.x - d.y * d.y).max(0.0).sqrt();
    Vec3::new(d.x, d.y, z)
}

#[inline]
pub fn cosine_hemisphere_pdf(cos_theta: f32) -> f32 {
    cos_theta.max(0.0) * INV_PI
}

#[inline]
pub fn sample_uniform_hemisphere(u: Vec2) -> Vec3 {
    let z = u.x;
    let r = (1.0 - z * z).max(0.0).sqrt();
    let phi = 2.0 * PI * u.y;
    Vec3::new(r * phi.cos(), r * phi.sin(), z)
}

#[inline]
pub fn uniform_hemisphere_pdf() -> f32 {
    INV_2PI
}

#[inline]
pub fn sample_uniform_sphere(u: Vec2) -> Vec3 {
    let z = 1.0 - 2.0 * u.x;
    let r = (1.0 - z * z).max(0.0).sqrt();
    let phi = 2.0 * PI * u.y;
    Vec3::new(r * phi.cos(), r * phi.sin(), z)
}

#[inline]
pub fn uniform_sphere_pdf() -> f32 {
    INV_4PI
}

/// Uniform direction in the cone of half-angle acos(cos_max) around +z; pdf 1/(2π(1−cos_max)).
#[inline]
pub fn sample_uniform_cone(u: Vec2, cos_max: f32) -> Vec3 {
    let cos_t = (1.0 - u.x) + u.x * cos_max;
    let sin_t = (1.0 - cos_t * cos_t).max(0.0).sqrt();
    let phi = u.y * 2.0 * PI;
    Vec3::new(phi.cos() * sin_t, phi.sin() * sin_t, cos_t)
}

#[inline]
pub fn uniform_cone_pdf(cos_max: f32) -> f32 {
    1.0 / (2.0 * PI * (1.0 - cos_max))
}

/// Uniform barycentrics over a triangle (pbrt-v4 `SampleUniformTriangle`, Heitz 2019's
/// low-distortion map); returns (b0, b1, b2).
#[inline]
pub fn sample_uniform_triangle(u: Vec2) -> [f32; 3] {
    let (b0, b1);
    if u.x < u.y {
        b0 = u.x / 2.0;
        b1 = u.y - b0;
    } else {
        b1 = u.y / 2.0;
        b0 = u.x - b1;
    }
    [b0, b1, 1.0 - b0 - b1]
}

/// Power heuristic with β = 2 (Veach 1997, §9.2.4).
#[inline]
pub fn power_heuristic(nf: f32, f_pdf: f32, ng: f32, g_pdf: f32) -> f32 {
    let f = nf * f_pdf;
    let g = ng * g_pdf;
    if f.is_infinite() {
        return 1.0;
    }
    if f == 0.0 && g == 0.0 {
        return 0.0;
    }
    (f * f) / (f * f + g * g)
}

/// Samples the tent function of radius r centred at 0 (used by the triangle filter).
#[inline]
pub fn sample_tent(u: f32, r: f32) -> f32 {
    // Inverse CDF of each half of the tent.
    if u < 0.5 {
        let up = u / 0.5;
        -r + r * up.sqrt()
    } else {
        let up = (u - 0.5) / 0.5;
        r - r * (1.0 - up).sqrt()
    }
}

/// `v` with its component along the unit vector `w` removed (pbrt-v4 `GramSchmidt`).
#[inline]
fn gram_schmidt_d(v: DVec3, w: DVec3) -> DVec3 {
    v - v.dot(w) * w
}

/// Solid angle of the spherical triangle with unit vertex directions a, b, c
/// (Van Oosterom & Strackee 1983, as in pbrt-v4 `SphericalTriangleArea`): accurate for tiny
/// triangles, where the angle-sum formula α + β + γ − π cancels.
#[inline]
fn spherical_triangle_area_d(a: DVec3, b: DVec3, c: DVec3) -> f64 {
    (2.0 * crate::math::trig::atan2(a.dot(b.cross(c)), 1.0 + a.dot(b) + a.dot(c) + b.dot(c))).abs()
}

/// Solid angle of the spherical triangle with unit vertex directions a, b, c
/// (pbrt-v4 `SphericalTriangleArea`, Van Oosterom–Strackee).
#[inline]
pub fn spherical_triangle_area(a: Vec3, b: Vec3, c: Vec3) -> f32 {
    spherical_triangle_area_d(a.as_dvec3(), b.as_dvec3(), c.as_dvec3()) as f32
}

/// Solid angle the triangle `v` subtends from `p` (0 if `p` is on a vertex).
pub fn triangle_solid_angle(v: [Vec3; 3], p: Vec3) -> f32 {
    SphericalTriangle::new(v, p).map_or(0.0, |s| s.solid_angle())
}

/// A triangle as seen from a point: the unit directions to its vertices and the solid angle
/// they span, computed once and shared by the sampling decision, the cos θ warp, sampling
/// (Arvo 1995) and its inversion. In f64: the formulas cancel badly in f32 for small or thin
/// spherical triangles.
#[derive(Clone, Copy, Debug)]
pub struct SphericalTriangle {
    /// Unit directions from the viewpoint to the vertices.
    pub dirs: [DVec3; 3],
    area: f64,
}

impl SphericalTriangle {
    /// `None` when `p` is on a vertex.
    #[inline]
    pub fn new(v: [Vec3; 3], p: Vec3) -> Option<Self> {
        let pd = p.as_dvec3();
        let d = [
            v[0].as_dvec3() - pd,
            v[1].as_dvec3() - pd,
            v[2].as_dvec3() - pd,
        ];
        if d.iter().any(|x| x.length_squared() == 0.0) {
            return None;
        }
        let dirs = [d[0].normalize(), d[1].normalize(), d[2].normalize()];
        let area = spherical_triangle_area_d(dirs[0], dirs[1], dirs[2]);
        Some(SphericalTriangle { dirs, area })
    }

    /// The solid angle Ω in sr.
    #[inline]
    pub fn solid_angle(&self) -> f32 {
        self.area as f32
    }

    /// sin α and cos α of the interior angle at vertex a, the angle between the planes
    /// (a, b) and (a, c), without trigonometry: for unit a, (a×b)×(a×c) = (a·(b×c)) a.
    /// `None` when an edge is degenerate.
    #[inline]
    fn sin_cos_alpha(&self) -> Option<(f64, f64)> {
        let [a, b, c] = self.dirs;
        let (n_ab, n_ac) = (a.cross(b), a.cross(c));
        let len = (n_ab.length_squared() * n_ac.length_squared()).sqrt();
        if len == 0.0 {
            return None;
        }
        Some((a.dot(b.cross(c)).abs() / len, n_ab.dot(n_ac) / len))
    }

    /// Uniform sampling of the solid angle (Arvo 1995; pbrt-v4 `SampleSphericalTriangle`)
    /// of the triangle `v` seen from `p`, the arguments given to [`SphericalTriangle::new`].
    /// Returns the barycentrics of the point hit on the triangle and the pdf 1/Ω, or `None`
    /// for degenerate configurations.
    pub fn sample(&self, v: [Vec3; 3], p: Vec3, u: Vec2) -> Option<([f32; 3], f32)> {
        let [a, b, c] = self.dirs;
        if self.area <= 0.0 {
            return None;
        }
        let (sin_alpha, cos_alpha) = self.sin_cos_alpha()?;
        let pdf = 1.0 / self.area;
        // The sub-triangle (a, b, c') of area A' = u·Ω; Arvo writes its angle sum
        // A' + π, whose sine and cosine are those of A' negated.
        let (s, co) = crate::math::trig::sin_cos((u.x as f64) * self.area);
        let (sin_ap, cos_ap) = (-s, -co);
        // cos β' of the point c' along the arc a–c for the sampled area.
        let sin_phi = -sin_ap * cos_alpha + cos_ap * sin_alpha;
        let cos_phi = -cos_ap * cos_alpha - sin_ap * sin_alpha;
        let k1 = cos_phi - cos_alpha;
        let k2 = sin_phi + sin_alpha * a.dot(b);
        let cos_bp = ((k2 * cos_phi - k1 * sin_phi) * cos_alpha - k2)
            / ((k2 * sin_phi + k1 * cos_phi) * sin_alpha);
        if cos_bp.is_nan() {
            return None;
        }
        let cos_bp = cos_bp.clamp(-1.0, 1.0);
        let sin_bp = (1.0 - cos_bp * cos_bp).max(0.0).sqrt();
        let cp = cos_bp * a + sin_bp * gram_schmidt_d(c, a).normalize_or_zero();
        // Sample the direction along the arc b–c'.
        let cos_t = 1.0 - (u.y as f64) * (1.0 - cp.dot(b));
        let sin_t = (1.0 - cos_t * cos_t).max(0.0).sqrt();
        let w = cos_t * b + sin_t * gram_schmidt_d(cp, b).normalize_or_zero();
        // Barycentrics of the ray (p, w) on the triangle (Möller–Trumbore).
        let [v0, v1, v2] = [v[0].as_dvec3(), v[1].as_dvec3(), v[2].as_dvec3()];
        let e1 = v1 - v0;
        let e2 = v2 - v0;
        let s1 = w.cross(e2);
        let divisor = s1.dot(e1);
        if divisor == 0.0 {
            return Some(([1.0 / 3.0; 3], pdf as f32));
        }
        let s = p.as_dvec3() - v0;
        let mut b1 = (s.dot(s1) / divisor).clamp(0.0, 1.0);
        let mut b2 = (w.dot(s.cross(e1)) / divisor).clamp(0.0, 1.0);
        if b1 + b2 > 1.0 {
            let sum = b1 + b2;
            b1 /= sum;
            b2 /= sum;
        }
        Some(([(1.0 - b1 - b2) as f32, b1 as f32, b2 as f32], pdf as f32))
    }

    /// The sample u in [0,1]² that [`SphericalTriangle::sample`] maps to direction `w`
    /// (Arvo's SphTri.C; pbrt-v4 `InvertSphericalTriangleSample`). u₀ is the share of Ω
    /// in the sub-triangle (a, b, c'), measured directly rather than from angle sums.
    pub fn invert(&self, w: Vec3) -> Vec2 {
        let [a, b, c] = self.dirs;
        if self.area <= 0.0 || self.sin_cos_alpha().is_none() {
            return Vec2::splat(0.5);
        }
        let w = w.as_dvec3().normalize();
        // c' lies where the great circle through b and w meets the arc a–c.
        let mut cp = b.cross(w).cross(c.cross(a)).normalize_or_zero();
        if cp.dot(a + c) < 0.0 {
            cp = -cp;
        }
        let u0 = if a.dot(cp) > 0.99999847691 {
            0.0
        } else {
            spherical_triangle_area_d(a, b, cp) / self.area
        };
        let z = w.dot(b);
        let u1 = (1.0 - z) / (1.0 - cp.dot(b));
        Vec2::new(u0.clamp(0.0, 1.0) as f32, u1.clamp(0.0, 1.0) as f32)
    }
}

/// [`SphericalTriangle::sample`] from scratch.
pub fn sample_spherical_triangle(v: [Vec3; 3], p: Vec3, u: Vec2) -> Option<([f32; 3], f32)> {
    SphericalTriangle::new(v, p)?.sample(v, p, u)
}

/// [`SphericalTriangle::invert`] from scratch.
pub fn invert_spherical_triangle_sample(v: [Vec3; 3], p: Vec3, w: Vec3) -> Vec2 {
    SphericalTriangle::new(v, p).map_or(Vec2::splat(0.5), |s| s.invert(w))
}

/// Samples x in [0,1] with density ∝ lerp(x, a, b) (pbrt-v4 `SampleLinear`).
#[inline]
pub fn sample_linear(u: f32, a: f32, b: f32) -> f32 {
    if u == 0.0 && a == 0.0 {
        return 0.0;
    }
    let x = u * (a + b) / (a + lerp(u, a * a, b * b).sqrt());
    x.min(super::ONE_MINUS_EPSILON)
}

#[inline]
pub fn linear_pdf(x: f32, a: f32, b: f32) -> f32 {
    if !(0.0..=1.0).contains(&x) {
        return 0.0;
    }
    2.0 * lerp(x, a, b) / (a + b)
}

#[inline]
pub fn invert_linear_sample(x: f32, a: f32, b: f32) -> f32 {
    x * (a * (2.0 - x) + b * x) / (a + b)
}

/// Samples [0,1]² with density ∝ the bilinear interpolation of the corner values
/// `w = [f(0,0), f(1,0), f(0,1), f(1,1)]` (pbrt-v4 `SampleBilinear`).
#[inline]
pub fn sample_bilinear(u: Vec2, w: [f32; 4]) -> Vec2 {
    let y = sample_linear(u.y, w[0] + w[1], w[2] + w[3]);
    let x = sample_linear(u.x, lerp(y, w[0], w[2]), lerp(y, w[1], w[3]));
    Vec2::new(x, y)
}

/// Density of [`sample_bilinear`] at p.
#[inline]
pub fn bilinear_pdf(p: Vec2, w: [f32; 4]) -> f32 {
    if !(0.0..=1.0).contains(&p.x) || !(0.0..=1.0).contains(&p.y) {
        return 0.0;
    }
    let sum = w[0] + w[1] + w[2] + w[3];
    if sum == 0.0 {
        return 1.0;
    }
    4.0 * ((1.0 - p.x) * (1.0 - p.y) * w[0]
        + p.x * (1.0 - p.y) * w[1]
        + (1.0 - p.x) * p.y * w[2]
        + p.x * p.y * w[3])
        / sum
}

/// The u that [`sample_bilinear`] maps to p.
#[inline]
pub fn invert_bilinear_sample(p: Vec2, w: [f32; 4]) -> Vec2 {
    Vec2::new(
        invert_linear_sample(p.x, lerp(p.y, w[0], w[2]), lerp(p.y, w[1], w[3])),
        invert_linear_sample(p.y, w[0] + w[1], w[2] + w[3]),
    )
}

#[inline]
fn lerp(t: f32, a: f32, b: f32) -> f32 {
    (1.0 - t) * a + t * b
}

/// Clarberg's equal-area octahedral map from [0,1]² to the unit sphere (pbrt-v4
/// `EqualAreaSquareToSphere`): the square's area maps to solid angle with the constant
/// Jacobian 4π.
pub fn equal_area_square_to_sphere(p: Vec2) -> Vec3 {
    let u = 2.0 * p.x - 1.0;
    let v = 2.0 * p.y - 1.0;
    let up = u.abs();
    let vp = v.abs();
    // r is the signed distance from the diagonal |u| + |v| = 1.
    let signed_distance = 1.0 - (up + vp);
    let d = signed_distance.abs();
    let r = 1.0 - d;
    let phi = (if r == 0.0 { 1.0 } else { (vp - up) / r + 1.0 }) * PI / 4.0;
    let z = (1.0 - r * r).copysign(signed_distance);
    let cos_phi = phi.cos().copysign(u);
    let sin_phi = phi.sin().copysign(v);
    let s = r * (2.0 - r * r).max(0.0).sqrt();
    Vec3::new(cos_phi * s, sin_phi * s, z)
}

/// Inverse of [`equal_area_square_to_sphere`] for a unit vector (pbrt-v4
/// `EqualAreaSphereToSquare`, with an exact arctangent instead of its polynomial).
pub fn equal_area_sphere_to_square(d: Vec3) -> Vec2 {
    let x = d.x.abs();
    let y = d.y.abs();
    let z = d.z.abs();
    let r = (1.0 - z).max(0.0).sqrt();
    let a = x.max(y);
    let b = x.min(y);
    let b = if a == 0.0 { 0.0 } else { b / a };
    let mut phi = b.atan() * 2.0 / PI;
    if x < y {
        phi = 1.0 - phi;
    }
    let mut v = phi * r;
    let mut u = r - v;
    if d.z < 0.0 {
        // Southern hemisphere: mirror across the diagonal.
        std::mem::swap(&mut u, &mut v);
        u = 1.0 - u;
        v = 1.0 - v;
    }
    let u = u.copysign(d.x);
    let v = v.copysign(d.y);
    Vec2::new(0.5 * (u + 1.0), 0.5 * (v + 1.0))
}

/// Maps a point just outside [0,1]² back into it so that the equal-area map stays
/// continuous across the square's edges (pbrt-v4 `WrapEqualAreaSquare`).
pub fn wrap_equal_area_square(mut p: Vec2) -> Vec2 {
    if p.x < 0.0 {
        p.x = -p.x;
        p.y = 1.0 - p.y;
    } else if p.x > 1.0 {
        p.x = 2.0 - p.x;
        p.y = 1.0 - p.y;
    }
    if p.y < 0.0 {
        p.x = 1.0 - p.x;
        p.y = -p.y;
    } else if p.y > 1.0 {
        p.x = 1.0 - p.x;
        p.y = 2.0 - p.y;
    }
    p
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn warps_land_in_their_domains() {
        let n = 64;
        for i in 0..n {
            for j in 0..n {
                let u = Vec2::new((i as f32 + 0.5) / n as f32, (j as f32 + 0.5) / n as f32);
                assert!(sample_uniform_disk_concentric(u).length() <= 1.0 + 1e-6);
                let h = sample_cosine_hemisphere(u);
                assert!(h.z >= 0.0 && (h.length() - 1.0).abs() < 1e-5);
                assert!((sample_uniform_sphere(u).length() - 1.0).abs() < 1e-5);
                let c = sample_uniform_cone(u, 0.9);
                assert!(c.z >= 0.9 - 1e-6);
                let b = sample_uniform_triangle(u);
                assert!(
                    b.iter().all(|&x| x >= -1e-6) && (b.iter().sum::<f32>() - 1.0).abs() < 1e-6
                );
                let t = sample_tent(u.x, 2.0);
                assert!(t.abs() <= 2.0);
            }
        }
    }

    #[test]
    fn cosine_hemisphere_has_mean_cosine_two_thirds() {
        // E[cos θ] under pdf cos θ/π is 2/3; a stratified grid of 256² keeps the
        // quadrature error far below 1e-3.
        let n = 256;
        let mut s = 0.0f64;
        for i in 0..n {
            for j in 0..n {
                let u = Vec2::new((i as f32 + 0.5) / n as f32, (j as f32 + 0.5) / n as f32);
                s += sample_cosine_hemisphere(u).z as f64;
            }
        }
        let mean = s / (n * n) as f64;
        assert!((mean - 2.0 / 3.0).abs() < 1e-3, "{mean}");
    }

    /// SplitMix64: a tiny deterministic generator for the statistical tests.
    struct Rng(u64);
    impl Rng {
        fn next_f32(&mut self) -> f32 {
            self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
            let mut z = self.0;
            z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
            z ^= z >> 31;
            ((z >> 40) as f32 / (1u64 << 24) as f32).min(crate::math::ONE_MINUS_EPSILON)
        }
        fn next_2d(&mut self) -> Vec2 {
            Vec2::new(self.next_f32(), self.next_f32())
        }
    }

    #[test]
    fn equal_area_map_round_trips() {
        let n = 97;
        for i in 0..n {
            for j in 0..n {
                let p = Vec2::new((i as f32 + 0.5) / n as f32, (j as f32 + 0.5) / n as f32);
                let d = equal_area_square_to_sphere(p);
                assert!((d.length() - 1.0).abs() < 1e-5, "{p} -> {d}");
                let q = equal_area_sphere_to_square(d);
                assert!((q - p).abs().max_element() < 2e-5, "{p} -> {d} -> {q}");
            }
        }
        let mut rng = Rng(7);
        for _ in 0..10_000 {
            let d = sample_uniform_sphere(rng.next_2d());
            let e = equal_area_square_to_sphere(equal_area_sphere_to_square(d));
            assert!((e - d).length() < 2e-5, "{d} -> {e}");
        }
        // The poles and the equator land where the octahedral layout puts them.
        assert!((equal_area_sphere_to_square(Vec3::Z) - Vec2::splat(0.5)).length() < 1e-6);
        let s = equal_area_sphere_to_square(-Vec3::Z);
        assert!(s.x.min(1.0 - s.x) < 1e-6 && s.y.min(1.0 - s.y) < 1e-6);
    }

    #[test]
    fn equal_area_map_has_constant_jacobian_4pi() {
        // Central differences in the interior of each smooth piece (the map has kinks on
        // the lines u = ½, v = ½ and on the diamond |2u−1| + |2v−1| = 1).
        let h = 1e-3f32;
        let n = 64;
        let mut checked = 0;
        for i in 0..n {
            for j in 0..n {
                let p = Vec2::new((i as f32 + 0.5) / n as f32, (j as f32 + 0.5) / n as f32);
                let (u, v) = (2.0 * p.x - 1.0, 2.0 * p.y - 1.0);
                let margin = 4.0 * h;
                if u.abs() < margin
                    || v.abs() < margin
                    || (u.abs() + v.abs() - 1.0).abs() < margin
                    || u.abs() > 1.0 - margin
                    || v.abs() > 1.0 - margin
                {
                    continue;
                }
                let du = (equal_area_square_to_sphere(p + Vec2::new(h, 0.0))
                    - equal_area_square_to_sphere(p - Vec2::new(h, 0.0)))
                    / (2.0 * h);
                let dv = (equal_area_square_to_sphere(p + Vec2::new(0.0, h))
                    - equal_area_square_to_sphere(p - Vec2::new(0.0, h)))
                    / (2.0 * h);
                let jac = du.cross(dv).length();
                assert!((jac / (4.0 * PI) - 1.0).abs() < 5e-3, "{p}: {jac}");
                checked += 1;
            }
        }
        assert!(checked > n * n / 2);
    }

    #[test]
    fn equal_area_wrap_is_continuous_across_edges() {
        // A point just outside an edge wraps to a point whose direction is next to the
        // direction of the mirrored point just inside.
        for &(out, inside) in &[
            (Vec2::new(-0.001, 0.3), Vec2::new(0.001, 0.7)),
            (Vec2::new(1.001, 0.2), Vec2::new(0.999, 0.8)),
            (Vec2::new(0.3, -0.001), Vec2::new(0.7, 0.001)),
            (Vec2::new(0.4, 1.001), Vec2::new(0.6, 0.999)),
        ] {
            let w = wrap_equal_area_square(out);
            assert!((w - inside).length() < 1e-6, "{out} -> {w}");
            let a = equal_area_square_to_sphere(w);
            let edge = equal_area_square_to_sphere(out.clamp(Vec2::ZERO, Vec2::ONE));
            // A step of 0.001 in the square moves a direction by at most ~0.01.
            assert!((a - edge).length() < 0.01, "{a} vs {edge}");
        }
    }

    #[test]
    fn spherical_triangle_sampling_inverts_and_has_pdf_one_over_solid_angle() {
        // The octant triangle seen from the origin covers π/2 sr.
        let v = [Vec3::X, Vec3::Y, Vec3::Z];
        assert!((triangle_solid_angle(v, Vec3::ZERO) - PI / 2.0).abs() < 1e-6);
        let v = [
            Vec3::new(-1.0, -0.5, 2.0),
            Vec3::new(1.5, -0.2, 2.5),
            Vec3::new(0.2, 1.0, 1.5),
        ];
        let p = Vec3::new(0.1, 0.0, -0.3);
        let omega = triangle_solid_angle(v, p);
        let n = 33;
        for i in 0..n {
            for j in 0..n {
                let u = Vec2::new((i as f32 + 0.5) / n as f32, (j as f32 + 0.5) / n as f32);
                let (b, pdf) = sample_spherical_triangle(v, p, u).unwrap();
                assert!((pdf * omega - 1.0).abs() < 1e-4);
                assert!(b.iter().all(|&x| (0.0..=1.0).contains(&x)));
                let q = b[0] * v[0] + b[1] * v[1] + b[2] * v[2];
                let w = (q - p).normalize();
                let ui = invert_spherical_triangle_sample(v, p, w);
                assert!((ui - u).abs().max_element() < 1e-3, "{u} -> {ui}");
            }
        }
    }

    #[test]
    fn bilinear_warp_inverts_and_matches_its_pdf() {
        let w = [0.2, 1.5, 0.7, 3.0];
        let mut rng = Rng(3);
        for _ in 0..1000 {
            let u = rng.next_2d();
            let p = sample_bilinear(u, w);
            assert!((invert_bilinear_sample(p, w) - u).abs().max_element() < 1e-4);
        }
        // χ² on an 8×8 grid: the integral of a bilinear function over a cell is its value
        // at the cell centre times the cell area.
        let n = 8;
        let samples = 200_000;
        let mut obs = vec![0.0f64; n * n];
        for _ in 0..samples {
            let p = sample_bilinear(rng.next_2d(), w);
            let (i, j) = (
                ((p.x * n as f32) as usize).min(n - 1),
                ((p.y * n as f32) as usize).min(n - 1),
            );
            obs[j * n + i] += 1.0;
        }
        let exp: Vec<f64> = (0..n * n)
            .map(|k| {
                let c = Vec2::new(
                    ((k % n) as f32 + 0.5) / n as f32,
                    ((k / n) as f32 + 0.5) / n as f32,
                );
                bilinear_pdf(c, w) as f64 / (n * n) as f64 * samples as f64
            })
            .collect();
        let r = crate::math::chi2::chi2_test(&obs, &exp, 5.0);
        assert!(r.passes(0.01), "{r:?}");
    }
}
