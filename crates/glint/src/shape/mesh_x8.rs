//! Eight triangle hits' interaction records at once: [`Mesh::interaction`] followed by the
//! test of [`SurfaceInteraction::adapt_shading_normal`], for eight hits (of any meshes) in
//! the eight f32 lanes of AVX registers.
//!
//! Each lane performs exactly the IEEE operations of the scalar code in the same order
//! (glam's `Vec3` arithmetic is plain f32 arithmetic, component by component, and Rust
//! contracts nothing into fused multiply–adds), so every record is bit-identical to the
//! scalar one (tested). Branches become lane masks; the rare ones, a degenerate uv
//! parameterisation or a tangent that needs a fallback, are not written twice: such lanes
//! are reported and the caller runs the scalar code for them, as it does for the bend of
//! a shading normal. What this buys is throughput: the record's three normalisations and
//! eight divisions, a chain of long latencies per hit, run for eight hits in the time of
//! about one. The wavefront path loop builds its records this way (`Scene::intersect_many`).

use super::mesh::{Mesh, DEFAULT_UVS};
use crate::geometry::{Ray, SurfaceInteraction};
use crate::shape::triangle::TriangleHit;
use glam::{Vec2, Vec3};

/// Lanes per call.
pub const LANES: usize = 8;

/// One hit whose record is wanted: the mesh, its triangle, the ray and the hit the
/// watertight test found. The ray is borrowed where it lies: a copy of it, made just after
/// its fields were written, was reloaded by wider loads than their stores.
#[derive(Clone, Copy)]
pub struct MeshHit<'a> {
    pub mesh: &'a Mesh,
    pub tri: u32,
    pub ray: &'a Ray,
    pub hit: TriangleHit,
}

/// The records of eight hits, lane by lane: see [`Records::fill`].
pub struct Records {
    p: [[f32; LANES]; 3],
    p_error: [[f32; LANES]; 3],
    n: [[f32; LANES]; 3],
    ns: [[f32; LANES]; 3],
    uv: [[f32; LANES]; 2],
    dpdu: [[f32; LANES]; 3],
    dpdv: [[f32; LANES]; 3],
    dndu: [[f32; LANES]; 3],
    dndv: [[f32; LANES]; 3],
    wo: [[f32; LANES]; 3],
    /// Bit k: lane k took a branch the lanes do not run (the caller uses the scalar code).
    scalar: u32,
    /// Bit k: lane k's shading normal must be bent
    /// ([`SurfaceInteraction::adapt_shading_normal`] changes it).
    bend: u32,
}

impl Records {
    /// Writes lane `k`'s record into `si`, as [`Mesh::interaction`] returns it for `q` (the
    /// query of lane `k`), and says whether [`SurfaceInteraction::adapt_shading_normal`]
    /// changes it (where it does not, calling it leaves the record as it is). `None`, with
    /// `si` untouched, where that lane must run the scalar code. In place, because the
    /// record is 224 bytes and moving it costs a copy.
    #[inline(always)]
    pub fn fill(&self, k: usize, q: &MeshHit, si: &mut SurfaceInteraction) -> Option<bool> {
        if self.scalar & (1 << k) != 0 {
            return None;
        }
        let v = |a: &[[f32; LANES]; 3]| Vec3::new(a[0][k], a[1][k], a[2][k]);
        si.p = v(&self.p);
        si.p_error = v(&self.p_error);
        si.n = v(&self.n);
        si.ns = v(&self.ns);
        si.uv = Vec2::new(self.uv[0][k], self.uv[1][k]);
        si.dpdu = v(&self.dpdu);
        si.wo = v(&self.wo);
        si.t = q.hit.t;
        si.material = 0;
        si.area_light = SurfaceInteraction::NO_LIGHT;
        si.medium_interface = u32::MAX;
        si.time = q.ray.time;
        si.dpdv = v(&self.dpdv);
        si.dndu = v(&self.dndu);
        si.dndv = v(&self.dndv);
        si.dpdx = Vec3::ZERO;
        si.dpdy = Vec3::ZERO;
        (si.dudx, si.dvdx, si.dudy, si.dvdy) = (0.0, 0.0, 0.0, 0.0);
        si.tangent = if q.mesh.tangents.is_empty() {
            glam::Vec4::ZERO
        } else {
            q.mesh.tangent_of(q.tri, &q.hit)
        };
        Some(self.bend & (1 << k) != 0)
    }
}

/// Whether [`interactions8`] may be called on this CPU.
pub fn available() -> bool {
    crate::math::lanes::avx_available()
}

/// Where each lane's inputs are: its triangle's three vertex positions, uvs and vertex
/// normals (zero for a mesh without normals, pbrt-v4's default uvs for one without uvs).
struct Sources<'a> {
    p: [[&'a Vec3; 3]; LANES],
    uv: [[&'a Vec2; 3]; LANES],
    vn: [[&'a Vec3; 3]; LANES],
}

impl<'a> Sources<'a> {
    #[inline(always)]
    fn of(q: &[MeshHit<'a>; LANES]) -> Self {
        const NO_NORMAL: Vec3 = Vec3::ZERO;
        let mut s = Sources {
            p: [[&NO_NORMAL; 3]; LANES],
            uv: [[&DEFAULT_UVS[0]; 3]; LANES],
            vn: [[&NO_NORMAL; 3]; LANES],
        };
        for (k, q) in q.iter().enumerate() {
            let m = q.mesh;
            let idx = m.triangle_indices(q.tri).map(|i| i as usize);
            for j in 0..3 {
                s.p[k][j] = &m.positions[idx[j]];
                s.uv[k][j] = if m.uvs.is_empty() {
                    &DEFAULT_UVS[j]
                } else {
                    &m.uvs[idx[j]]
                };
                if !m.normals.is_empty() {
                    s.vn[k][j] = &m.normals[idx[j]];
                }
            }
        }
        s
    }
}

/// The records of the eight hits `q` ([`Records::fill`] writes them out).
///
/// # Safety
/// The CPU must support AVX ([`available`]).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
pub unsafe fn interactions8(q: &[MeshHit; LANES]) -> Records {
    use crate::math::lanes::f32x8::*;
    use crate::math::lanes::{gather8, gather8_vec3};
    use std::arch::x86_64::__m256;
    type V = V3;
    // The inputs are gathered into registers lane by lane (`gather8!`): eight scalar
    // stores read back as one vector would wait for the stores to retire.
    let src = Sources::of(q);
    let vdiv = |a: V, s: __m256| [div(a[0], s), div(a[1], s), div(a[2], s)];
    let vxor = |a: V, s: __m256| [xor(a[0], s), xor(a[1], s), xor(a[2], s)];
    let vselect = |m: __m256, a: V, b: V| {
        [
            select(m, a[0], b[0]),
            select(m, a[1], b[1]),
            select(m, a[2], b[2]),
        ]
    };
    let vand = |a: V, m: __m256| [and(a[0], m), and(a[1], m), and(a[2], m)];
    let length_recip = |a: V| div(splat(1.0), sqrt(dot(a, a)));
    // Vec3::normalize_or_zero: a·(1/|a|) where 1/|a| is finite and positive, else zero.
    let normalize_or_zero = |a: V| {
        let rcp = length_recip(a);
        let ok = and(lt(abs(rcp), splat(f32::INFINITY)), gt(rcp, splat(0.0)));
        vand(scale(rcp, a), ok)
    };
    let finite = |a: V| {
        let inf = splat(f32::INFINITY);
        and(
            and(lt(abs(a[0]), inf), lt(abs(a[1]), inf)),
            lt(abs(a[2]), inf),
        )
    };
    let zero = splat(0.0);
    let is_zero = |a: V| and(and(eq(a[0], zero), eq(a[1], zero)), eq(a[2], zero));
    let out3 = |a: V| [store(a[0]), store(a[1]), store(a[2])];

    let p = [
        gather8_vec3!(|k| src.p[k][0]),
        gather8_vec3!(|k| src.p[k][1]),
        gather8_vec3!(|k| src.p[k][2]),
    ];
    let b = [
        gather8!(|k| q[k].hit.b0),
        gather8!(|k| q[k].hit.b1),
        gather8!(|k| q[k].hit.b2),
    ];
    // barycentric_point: Σ bᵢ·vᵢ and Σ |bᵢ·vᵢ|, left to right.
    let bp = [scale(b[0], p[0]), scale(b[1], p[1]), scale(b[2], p[2])];
    let mut p_hit = [zero; 3];
    let mut err = [zero; 3];
    for c in 0..3 {
        p_hit[c] = add(add(bp[0][c], bp[1][c]), bp[2][c]);
        err[c] = add(add(abs(bp[0][c]), abs(bp[1][c])), abs(bp[2][c]));
    }
    let p_error = scale(splat(crate::math::gamma(7)), err);
    let uv = [
        [gather8!(|k| src.uv[k][0].x), gather8!(|k| src.uv[k][0].y)],
        [gather8!(|k| src.uv[k][1].x), gather8!(|k| src.uv[k][1].y)],
        [gather8!(|k| src.uv[k][2].x), gather8!(|k| src.uv[k][2].y)],
    ];
    let uv_hit = [0, 1].map(|c| {
        add(
            add(mul(b[0], uv[0][c]), mul(b[1], uv[1][c])),
            mul(b[2], uv[2][c]),
        )
    });
    let dp02 = vsub(p[0], p[2]);
    let dp12 = vsub(p[1], p[2]);
    // Mesh::geometric_normal, then the interpolated vertex normal where there is one.
    let flip = gather8!(|k| if q[k].mesh.flip_normals { -0.0 } else { 0.0 });
    let mut n = vxor(normalize_or_zero(cross(dp02, dp12)), flip);
    let has_vn = gather8!(|k| {
        f32::from_bits(if q[k].mesh.normals.is_empty() {
            0
        } else {
            u32::MAX
        })
    });
    let vn = [
        gather8_vec3!(|k| src.vn[k][0]),
        gather8_vec3!(|k| src.vn[k][1]),
        gather8_vec3!(|k| src.vn[k][2]),
    ];
    let bvn = [scale(b[0], vn[0]), scale(b[1], vn[1]), scale(b[2], vn[2])];
    let interpolated =
        normalize_or_zero([0, 1, 2].map(|c| add(add(bvn[0][c], bvn[1][c]), bvn[2][c])));
    let take = andnot(is_zero(interpolated), has_vn);
    let ns = vselect(take, interpolated, n);
    let turn = and(take, lt(dot(n, interpolated), zero));
    n = vselect(turn, vxor(n, splat(-0.0)), n);
    // ∂p/∂u, ∂p/∂v from the uv parameterisation.
    let duv02 = [sub(uv[0][0], uv[2][0]), sub(uv[0][1], uv[2][1])];
    let duv12 = [sub(uv[1][0], uv[2][0]), sub(uv[1][1], uv[2][1])];
    let det = sub(mul(duv02[0], duv12[1]), mul(duv02[1], duv12[0]));
    let dpdu = vdiv(vsub(scale(duv12[1], dp02), scale(duv02[1], dp12)), det);
    let dpdv = vdiv(vsub(scale(duv02[0], dp12), scale(duv12[0], dp02)), det);
    // The scalar code's fallbacks: a degenerate parameterisation (whose dp/du is zero),
    // or a dp/du or dp/dv along n or not finite.
    let degenerate = [
        lt(abs(det), splat(1e-9)),
        eq(dot(cross(dpdu, n), cross(dpdu, n)), zero),
        not(finite(dpdu)),
        eq(dot(cross(dpdv, n), cross(dpdv, n)), zero),
        not(finite(dpdv)),
    ];
    let scalar = degenerate.into_iter().fold(zero, |a, b| or(a, b));
    // Mesh::normal_derivatives (its own degenerate case, |det| < 1e-32, is a lane above).
    let dn1 = vsub(vn[0], vn[2]);
    let dn2 = vsub(vn[1], vn[2]);
    let dndu = vand(
        vdiv(vsub(scale(duv12[1], dn1), scale(duv02[1], dn2)), det),
        has_vn,
    );
    let dndv = vand(
        vdiv(vsub(scale(duv02[0], dn2), scale(duv12[0], dn1)), det),
        has_vn,
    );
    // SurfaceInteraction::new: wo = −normalize(d).
    let d = gather8_vec3!(|k| q[k].ray.d);
    let wo = vxor(scale(length_recip(d), d), splat(-0.0));
    // SurfaceInteraction::adapt_shading_normal's test, on the side of the surface wo is on.
    let s = select(lt(dot(wo, n), zero), splat(-1.0), splat(1.0));
    let (ng, nss) = (scale(s, n), scale(s, ns));
    let k2 = mul(splat(2.0), dot(wo, nss));
    let r = vsub(scale(k2, nss), wo);
    let bend = not_ge(dot(r, ng), splat(0.01));
    Records {
        p: out3(p_hit),
        p_error: out3(p_error),
        n: out3(n),
        ns: out3(ns),
        uv: [store(uv_hit[0]), store(uv_hit[1])],
        dpdu: out3(dpdu),
        dpdv: out3(dpdv),
        dndu: out3(dndu),
        dndv: out3(dndv),
        wo: out3(wo),
        scalar: bits(scalar),
        bend: bits(bend),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::XorShift64Star;

    /// A random triangle mesh of one triangle with every kind of input a scene has: with
    /// and without uvs and vertex normals (some of them degenerate: repeated uvs, zero or
    /// reversed normals), flipped normals, tangents, and degenerate triangles.
    fn random_mesh(rng: &mut XorShift64Star) -> Mesh {
        let mut f = || rng.next_f32();
        let v3 = |f: &mut dyn FnMut() -> f32| Vec3::new(f(), f(), f()) * 4.0 - 2.0;
        let mut positions: Vec<Vec3> = (0..3).map(|_| v3(&mut f)).collect();
        let kind = f();
        if kind < 0.03 {
            positions[2] = positions[1]; // two vertices in one place
        } else if kind < 0.06 {
            positions[2] = positions[0] + (positions[1] - positions[0]) * 0.5; // collinear
        }
        let uvs = match (f() * 4.0) as u32 {
            0 => Vec::new(),
            1 => vec![Vec2::new(0.3, 0.3); 3], // a degenerate parameterisation
            _ => (0..3).map(|_| Vec2::new(f(), f()) * 2.0).collect(),
        };
        let normals = match (f() * 5.0) as u32 {
            0 | 1 => Vec::new(),
            2 => vec![Vec3::ZERO; 3],
            _ => {
                let g = (positions[0] - positions[2]).cross(positions[1] - positions[2]);
                let s = if f() < 0.5 { 1.0 } else { -1.0 };
                (0..3)
                    .map(|_| (g.normalize_or_zero() * s + (v3(&mut f)) * 0.6).normalize_or_zero())
                    .collect()
            }
        };
        let tangents = if f() < 0.2 {
            (0..3)
                .map(|_| v3(&mut f).normalize_or_zero().extend(1.0))
                .collect()
        } else {
            Vec::new()
        };
        Mesh {
            positions,
            normals,
            uvs,
            indices: vec![0, 1, 2],
            tangents,
            flip_normals: f() < 0.5,
        }
    }

    /// A hit on `mesh`'s triangle from a random direction (not always unit length), at
    /// random barycentrics; the interaction record does not need it to be a real hit.
    fn random_hit(rng: &mut XorShift64Star) -> (Ray, TriangleHit) {
        let mut f = || rng.next_f32();
        let (b0, b1) = (f(), f());
        let (b0, b1) = if b0 + b1 > 1.0 {
            (1.0 - b0, 1.0 - b1)
        } else {
            (b0, b1)
        };
        let d = Vec3::new(f(), f(), f()) * 2.0 - 1.0;
        let d = if f() < 0.5 {
            d.normalize_or_zero()
        } else {
            d * 3.0
        };
        let mut ray = Ray::new(Vec3::ZERO, d);
        ray.time = f();
        let hit = TriangleHit {
            t: f() * 10.0,
            b0,
            b1,
            b2: 1.0 - b0 - b1,
        };
        (ray, hit)
    }

    #[test]
    fn eight_lane_records_are_the_scalar_ones_bit_for_bit() {
        if !available() {
            eprintln!("no AVX: the lanes are not used on this CPU");
            return;
        }
        let mut rng = XorShift64Star(17);
        let (mut in_lanes, mut bent, mut declined) = (0, 0, 0);
        for case in 0..20_000 {
            let meshes: Vec<Mesh> = (0..LANES).map(|_| random_mesh(&mut rng)).collect();
            let hits: [(Ray, TriangleHit); LANES] = std::array::from_fn(|_| random_hit(&mut rng));
            let q: [MeshHit; LANES] = std::array::from_fn(|k| MeshHit {
                mesh: &meshes[k],
                tri: 0,
                ray: &hits[k].0,
                hit: hits[k].1,
            });
            // SAFETY: AVX is available.
            let records = unsafe { interactions8(&q) };
            for (k, q) in q.iter().enumerate() {
                let scalar = q.mesh.interaction(q.tri, q.ray, &q.hit);
                let mut adapted = scalar;
                adapted.adapt_shading_normal();
                // The slot starts with another record, as the wavefront's do.
                let mut si = adapted;
                si.p = Vec3::splat(7.0);
                si.dndu = Vec3::splat(-3.0);
                si.tangent = glam::Vec4::ONE;
                let Some(bend) = records.fill(k, q, &mut si) else {
                    declined += 1;
                    continue;
                };
                in_lanes += 1;
                let what = || format!("case {case} lane {k}: {:?} {:?}", q.mesh, q.hit);
                assert_eq!(format!("{si:?}"), format!("{scalar:?}"), "{}", what());
                let changes = format!("{adapted:?}") != format!("{scalar:?}");
                assert_eq!(bend, changes, "{}", what());
                bent += bend as u32;
            }
        }
        // Every kind of lane was seen: records in lanes, bent normals and declined lanes.
        // Only the degenerate inputs may be declined: a quarter of the meshes repeat their
        // uvs and 6 % of the triangles are degenerate, 31 % of the 160 000 lanes.
        assert!(
            in_lanes > 100_000 && bent > 1_000 && declined > 1_000 && declined < 56_000,
            "{in_lanes} in lanes, {bent} bent, {declined} declined"
        );
    }
}
