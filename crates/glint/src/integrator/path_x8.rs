//! Eight diffuse vertices' light samples turned into shadow tests at once: the rest of
//! pbrt-v4's `SampleLd` ([`super::path::shadow_test`]: the BSDF value and density towards
//! the light, the cosine, the power heuristic, the shadow segment with both ends offset)
//! for eight paths in the f32 lanes of AVX registers.
//!
//! Each lane performs exactly the IEEE operations of the scalar code in the same order, so
//! every shadow test is bit-identical to the scalar one (tested). The wavefront path loop
//! runs its diffuse surfaces' light samples this way when the light is an area light whose
//! sample lies on a surface ([`takes`]); the others, and CPUs without AVX, run the scalar
//! code. What eight lanes share is each sample's chain of dependent operations: two frame
//! products, the heuristic's divisions, and the two origin offsets with their roundings.

use super::path::ShadowTest;
use crate::geometry::SurfaceInteraction;
use crate::light::{Light, LightLiSample};
use crate::material::bsdf::Bxdf;
use crate::material::Bsdf;
use crate::math::Rgb;

/// Lanes per call.
pub const LANES: usize = 8;

/// One light sample to finish: the path's vertex, its diffuse BSDF's reflectance, the
/// light's sample and the probability of having chosen that light, and the path's
/// throughput.
#[derive(Clone, Copy)]
pub struct ShadowQuery<'a> {
    pub si: &'a SurfaceInteraction,
    pub bsdf: &'a Bsdf,
    pub r: Rgb,
    pub ls: &'a LightLiSample,
    pub p_choose: f32,
    pub beta: Rgb,
}

/// Whether [`shadow8`] may be called on this CPU.
pub fn available() -> bool {
    crate::math::lanes::avx_available()
}

/// The diffuse reflectance of `bsdf` when [`shadow8`] takes the sample `ls` of `light` at
/// it: a diffuse BSDF, a light that is not a delta light, and a sample on a surface at a
/// finite distance (the shadow segment offset at both ends).
#[inline]
pub fn takes(bsdf: &Bsdf, light: &Light, ls: &LightLiSample) -> Option<Rgb> {
    match &bsdf.bxdf {
        Bxdf::Diffuse(b)
            if !light.is_delta() && !ls.at_infinity && ls.n_light != glam::Vec3::ZERO =>
        {
            Some(b.r)
        }
        _ => None,
    }
}

/// [`super::path::shadow_test`] for eight queries that [`takes`] accepted, handing the
/// first `n` lanes' results to `put(lane, test)`.
///
/// # Safety
/// The CPU must support AVX ([`available`]).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
#[inline]
pub unsafe fn shadow8(
    q: &[ShadowQuery; LANES],
    n: usize,
    mut put: impl FnMut(usize, Option<ShadowTest>),
) {
    use crate::geometry::interaction::SHADOW_EPSILON;
    use crate::math::lanes::f32x8::*;
    use crate::math::lanes::{gather8, gather8_vec3};
    use crate::math::INV_PI;
    type V = V3;
    let zero = splat(0.0);
    let wo: V = gather8_vec3!(|k| q[k].si.wo);
    let wi: V = gather8_vec3!(|k| q[k].ls.wi);
    let fz: V = gather8_vec3!(|k| q[k].bsdf.frame.z);
    let ng: V = gather8_vec3!(|k| q[k].bsdf.ng);
    // Bsdf::f_pdf: the local z of both directions, the two frames' verdicts on reflection.
    let (lo_z, li_z) = (dot(wo, fz), dot(wi, fz));
    let same_side_geometric = gt(mul(dot(wo, ng), dot(wi, ng)), zero);
    let same_side_shading = gt(mul(lo_z, li_z), zero);
    let agree = not(xor(same_side_geometric, same_side_shading));
    // DiffuseBxdf::f and ::pdf, which are zero out of the hemisphere (the shading verdict).
    let valid = and(andnot(eq(lo_z, zero), agree), same_side_shading);
    let f = [
        gather8!(|k| q[k].r.r),
        gather8!(|k| q[k].r.g),
        gather8!(|k| q[k].r.b),
    ]
    .map(|c| and(mul(c, splat(INV_PI)), valid));
    let p_b = and(mul(max(abs(li_z), zero), splat(INV_PI)), valid);
    // f·|wi·ns|, and the test `contribution` ends on when it is black.
    let ns: V = gather8_vec3!(|k| q[k].si.ns);
    let cos = abs(dot(wi, ns));
    let f = f.map(|c| mul(c, cos));
    let black = and(and(eq(f[0], zero), eq(f[1], zero)), eq(f[2], zero));
    // SpawnRayTo between the two surfaces: each end offset towards the other.
    let p: V = gather8_vec3!(|k| q[k].si.p);
    let p_light: V = gather8_vec3!(|k| q[k].ls.p_light);
    let o = crate::geometry::ray::offset_ray_origin8(
        p,
        gather8_vec3!(|k| q[k].si.p_error),
        gather8_vec3!(|k| q[k].si.n),
        vsub(p_light, p),
    );
    let p_to = crate::geometry::ray::offset_ray_origin8(
        p_light,
        gather8_vec3!(|k| q[k].ls.p_light_error),
        gather8_vec3!(|k| q[k].ls.n_light),
        vsub(o, p_light),
    );
    let d = vsub(p_to, o);
    // The power heuristic (β = 2) of p_l against p_b, over p_l (power_heuristic's cases:
    // 1 for an infinite p_l, 0 where both are 0).
    let p_l = mul(gather8!(|k| q[k].p_choose), gather8!(|k| q[k].ls.pdf));
    let (ff, gg) = (mul(p_l, p_l), mul(p_b, p_b));
    let w = div(ff, add(ff, gg));
    let w = andnot(and(eq(p_l, zero), eq(p_b, zero)), w);
    let w = select(eq(abs(p_l), splat(f32::INFINITY)), splat(1.0), w);
    let scale = div(w, p_l);
    let l = [
        gather8!(|k| q[k].ls.l.r),
        gather8!(|k| q[k].ls.l.g),
        gather8!(|k| q[k].ls.l.b),
    ];
    let beta = [
        gather8!(|k| q[k].beta.r),
        gather8!(|k| q[k].beta.g),
        gather8!(|k| q[k].beta.b),
    ];
    let contribution = [0, 1, 2].map(|c| store(mul(beta[c], mul(mul(f[c], l[c]), scale))));
    let (o, d) = (o.map(|c| store(c)), d.map(|c| store(c)));
    let black = bits(black);
    for (k, q) in q.iter().enumerate().take(n) {
        let test = (black & (1 << k) == 0).then(|| ShadowTest {
            ray: crate::geometry::Ray {
                o: glam::Vec3::new(o[0][k], o[1][k], o[2][k]),
                d: glam::Vec3::new(d[0][k], d[1][k], d[2][k]),
                time: q.si.time,
            },
            t_max: 1.0 - SHADOW_EPSILON,
            l: Rgb::new(contribution[0][k], contribution[1][k], contribution[2][k]),
        });
        put(k, test);
    }
}

#[cfg(all(test, target_arch = "x86_64"))]
mod tests {
    use super::*;
    use crate::geometry::Ray;
    use crate::material::bsdf::DiffuseBxdf;
    use crate::math::XorShift64Star;
    use glam::{Vec2, Vec3};

    /// Every lane's shadow test is the scalar `contribution`'s, bit for bit (its ray, extent
    /// and radiance, or none), on random receivers, shading normals tilted off the
    /// geometric ones, light samples above and below both, black and infinite
    /// reflectances, and zero, tiny, huge and infinite densities.
    #[test]
    fn eight_lane_shadow_tests_are_the_scalar_ones_bit_for_bit() {
        if !available() {
            eprintln!("no AVX: the lanes are not used on this CPU");
            return;
        }
        let mut rng = XorShift64Star(17);
        let (mut some, mut none) = (0, 0);
        for case in 0..10_000 {
            let mut sis = Vec::new();
            let mut bsdfs = Vec::new();
            let mut lss = Vec::new();
            let mut extra = Vec::new();
            for _ in 0..LANES {
                let n = rng.next_unit_vector();
                let ns = (n + 0.5 * rng.next_unit_vector()).normalize_or_zero();
                let p = 4.0 * rng.next_unit_vector() * rng.next_f32();
                let ray = Ray::new(p + rng.next_unit_vector(), rng.next_unit_vector());
                let err = Vec3::splat(1e-6 * rng.next_f32());
                let mut si = SurfaceInteraction::new(
                    &ray,
                    1.0,
                    (p, err),
                    (n, ns),
                    Vec2::ZERO,
                    rng.next_unit_vector(),
                );
                si.time = rng.next_f32();
                let r = match (rng.next_f32() * 8.0) as u32 {
                    0 => Rgb::BLACK,
                    1 => Rgb::new(f32::INFINITY, 0.5, 0.5),
                    _ => Rgb::new(rng.next_f32(), rng.next_f32(), rng.next_f32()),
                };
                let bsdf = Bsdf::new(ns, si.dpdu, n, Bxdf::Diffuse(DiffuseBxdf { r }));
                let p_light = p + 3.0 * rng.next_unit_vector();
                let wi = (p_light - p).normalize();
                let pdf = match (rng.next_f32() * 10.0) as u32 {
                    0 => 0.0,
                    1 => f32::INFINITY,
                    2 => 1e-30,
                    3 => 1e30,
                    _ => 10.0 * rng.next_f32(),
                };
                let ls = LightLiSample {
                    l: Rgb::new(5.0 * rng.next_f32(), 3.0, rng.next_f32()),
                    wi,
                    pdf,
                    p_light,
                    p_light_error: Vec3::splat(1e-6 * rng.next_f32()),
                    n_light: rng.next_unit_vector(),
                    at_infinity: false,
                };
                let p_choose = if rng.next_f32() < 0.05 {
                    0.0
                } else {
                    rng.next_f32()
                };
                let beta = Rgb::new(rng.next_f32(), rng.next_f32(), 2.0 * rng.next_f32());
                sis.push(si);
                bsdfs.push(bsdf);
                lss.push(ls);
                extra.push((r, p_choose, beta));
            }
            let q: [ShadowQuery; LANES] = std::array::from_fn(|k| ShadowQuery {
                si: &sis[k],
                bsdf: &bsdfs[k],
                r: extra[k].0,
                ls: &lss[k],
                p_choose: extra[k].1,
                beta: extra[k].2,
            });
            let mut got = [None; LANES];
            // SAFETY: AVX is available (checked above).
            unsafe { shadow8(&q, LANES, |k, t| got[k] = t) };
            for (k, q) in q.iter().enumerate() {
                let want = super::super::path::contribution(q.si, q.bsdf, false, q.p_choose, q.ls)
                    .map(|(ray, t_max, ld)| ShadowTest {
                        ray,
                        t_max,
                        l: q.beta * ld,
                    });
                assert_eq!(
                    format!("{:?}", got[k]),
                    format!("{want:?}"),
                    "case {case} lane {k}"
                );
                if want.is_some() {
                    some += 1;
                } else {
                    none += 1;
                }
            }
        }
        // Both outcomes, in the proportions the inputs make: about half the samples are
        // below the surface or on the other side of the two frames.
        assert!(
            some > 20_000 && none > 20_000,
            "{some} tests, {none} without"
        );
    }
}
