//! Eight diffuse BSDF samples at once: [`Bsdf::sample_f`] of a
//! [`DiffuseBxdf`](super::DiffuseBxdf) (Malley's cosine-weighted hemisphere through the
//! concentric disk, then the shading frame and the geometric-normal check) for eight
//! surfaces in the f32 lanes of AVX registers.
//!
//! Each lane performs exactly the IEEE operations of the scalar code in the same order,
//! the disk's sine and cosine included ([`crate::math::trig::sin_cos8_f32`]), so every
//! sample is bit-identical to the scalar one (tested). The wavefront path loop samples its diffuse
//! surfaces this way: the frame products, the disk's divisions and the square root are a
//! dependent chain per sample, which eight lanes share.

use super::{Bsdf, BsdfSample, Bxdf, BxdfFlags};
use crate::math::INV_PI;
use glam::{Vec2, Vec3};

/// Lanes per call.
pub const LANES: usize = 8;

/// One sample to take: a diffuse BSDF, the outgoing direction (world space) and the 2-D
/// sample number.
#[derive(Clone, Copy)]
pub struct DiffuseQuery<'a> {
    pub bsdf: &'a Bsdf,
    pub wo: Vec3,
    pub u: Vec2,
}

/// Whether [`sample8`] may be called on this CPU.
pub fn available() -> bool {
    crate::math::lanes::avx_available()
}

/// [`Bsdf::sample_f`] for eight queries whose BSDFs are all [`Bxdf::Diffuse`] (panics
/// otherwise), handing the first `n` lanes' samples to `put(lane, sample)`, which stores
/// each where it belongs: an array of eight returned samples was built through an
/// out-of-line closure per lane and copied out by wider loads than its stores.
///
/// # Safety
/// The CPU must support AVX ([`available`]).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
#[inline]
pub unsafe fn sample8(
    q: &[DiffuseQuery; LANES],
    n: usize,
    mut put: impl FnMut(usize, Option<BsdfSample>),
) {
    use crate::math::lanes::f32x8::*;
    use crate::math::lanes::{gather8, gather8_vec3};
    use std::f32::consts::PI;
    type V = V3;
    let wo: V = gather8_vec3!(|k| q[k].wo);
    let fx: V = gather8_vec3!(|k| q[k].bsdf.frame.x);
    let fy: V = gather8_vec3!(|k| q[k].bsdf.frame.y);
    let fz: V = gather8_vec3!(|k| q[k].bsdf.frame.z);
    let ng: V = gather8_vec3!(|k| q[k].bsdf.ng);
    // Frame::to_local.
    let lo = [dot(wo, fx), dot(wo, fy), dot(wo, fz)];
    let zero = splat(0.0);
    // sampling::sample_uniform_disk_concentric: o = 2u − 1, both wedges' angles, a select.
    let o = [
        sub(mul(splat(2.0), gather8!(|k| q[k].u.x)), splat(1.0)),
        sub(mul(splat(2.0), gather8!(|k| q[k].u.y)), splat(1.0)),
    ];
    let centre = and(eq(o[0], zero), eq(o[1], zero));
    let x_major = gt(abs(o[0]), abs(o[1]));
    let theta_x = mul(splat(PI / 4.0), div(o[1], o[0]));
    let theta_y = sub(splat(PI / 2.0), mul(splat(PI / 4.0), div(o[0], o[1])));
    let r = select(x_major, o[0], o[1]);
    // SAFETY: AVX is available (this function's contract).
    let (sin, cos) = unsafe { crate::math::trig::sin_cos8_f32(select(x_major, theta_x, theta_y)) };
    let d = [andnot(centre, mul(r, cos)), andnot(centre, mul(r, sin))];
    // sampling::sample_cosine_hemisphere, on the side of wo (DiffuseBxdf::sample_f).
    let z = sqrt(max(
        sub(sub(splat(1.0), mul(d[0], d[0])), mul(d[1], d[1])),
        zero,
    ));
    let z = xor(z, and(lt(lo[2], zero), splat(-0.0)));
    let pdf = mul(max(abs(z), zero), splat(INV_PI));
    // Frame::from_local: x·wi.x + y·wi.y + z·wi.z.
    let wi: V = [0, 1, 2].map(|c| add(add(mul(fx[c], d[0]), mul(fy[c], d[1])), mul(fz[c], z)));
    // Bsdf::sample_f's checks that do not depend on f: lo.z ≠ 0, pdf ≠ 0, the local
    // wi.z ≠ 0, and both frames agreeing on reflection.
    let same_side_geometric = gt(mul(dot(wo, ng), dot(wi, ng)), zero);
    let same_side_shading = gt(mul(lo[2], z), zero);
    let fail = [
        eq(lo[2], zero),
        eq(pdf, zero),
        eq(z, zero),
        xor(same_side_geometric, same_side_shading),
    ];
    let fail = bits(fail.into_iter().fold(zero, |a, b| or(a, b)));
    let (wi, pdf) = ([0, 1, 2].map(|c| store(wi[c])), store(pdf));
    for (k, q) in q.iter().enumerate().take(n) {
        let Bxdf::Diffuse(b) = &q.bsdf.bxdf else {
            panic!("sample8 takes diffuse BSDFs only");
        };
        let f = b.r * INV_PI;
        let sample = if fail & (1 << k) != 0 || f.is_black() || !f.is_finite() {
            None
        } else {
            Some(BsdfSample::new(
                f,
                Vec3::new(wi[0][k], wi[1][k], wi[2][k]),
                pdf[k],
                BxdfFlags::DIFFUSE_REFLECTION,
                1.0,
            ))
        };
        put(k, sample);
    }
}

/// [`sample8`] for any number of samples, eight at a time: `slots[j]` is (slot, u), whose
/// query is `query(slot, u)` and whose sample goes to `out[slot]`. A last partial batch is
/// padded with its first query. The slots, not the queries, are listed so that the caller
/// can keep the list from round to round while the queries borrow that round's BSDFs.
///
/// # Safety
/// The CPU must support AVX ([`available`]).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
pub unsafe fn sample_batch<'a>(
    slots: &[(usize, Vec2)],
    query: impl Fn(usize, Vec2) -> DiffuseQuery<'a>,
    out: &mut [Option<BsdfSample>],
) {
    for chunk in slots.chunks(LANES) {
        // Written out rather than `array::from_fn`, whose closure stayed a call per lane.
        let mut lanes = [query(chunk[0].0, chunk[0].1); LANES];
        // Indexed: a `skip(1)` adapter stayed a call per lane.
        for k in 1..chunk.len() {
            let (slot, u) = chunk[k];
            lanes[k] = query(slot, u);
        }
        // SAFETY: AVX is available (this function's contract).
        unsafe { sample8(&lanes, chunk.len(), |k, s| out[chunk[k].0] = s) };
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::material::bsdf::{DiffuseBxdf, TransportMode};
    use crate::math::{Rgb, XorShift64Star};

    #[test]
    fn eight_lane_diffuse_samples_are_the_scalar_ones_bit_for_bit() {
        if !available() {
            eprintln!("no AVX: the lanes are not used on this CPU");
            return;
        }
        let mut rng = XorShift64Star(5);
        let (mut sampled, mut rejected) = (0, 0);
        for case in 0..20_000 {
            let bsdfs: Vec<Bsdf> = (0..LANES)
                .map(|_| {
                    let ns = rng.next_unit_vector();
                    // The geometric normal near the shading one, sometimes across it, so
                    // that the frames disagree for some directions.
                    let ng = (ns + 0.7 * rng.next_unit_vector()).normalize_or_zero();
                    let r = match (rng.next_f32() * 8.0) as u32 {
                        0 => Rgb::BLACK,
                        1 => Rgb::new(f32::INFINITY, 0.5, 0.5),
                        _ => Rgb::new(rng.next_f32(), rng.next_f32(), rng.next_f32()),
                    };
                    Bsdf::new(
                        ns,
                        rng.next_unit_vector(),
                        ng,
                        Bxdf::Diffuse(DiffuseBxdf { r }),
                    )
                })
                .collect();
            let q: [DiffuseQuery; LANES] = std::array::from_fn(|k| {
                let u = match (rng.next_f32() * 16.0) as u32 {
                    0 => Vec2::splat(0.5), // the disk's centre
                    1 => Vec2::new(0.5, rng.next_f32()),
                    2 => Vec2::new(rng.next_f32(), 0.5),
                    3 => Vec2::new(0.0, rng.next_f32()),
                    _ => Vec2::new(rng.next_f32(), rng.next_f32()),
                };
                // Now and then wo in the shading plane (its local z is zero).
                let wo = if rng.next_f32() < 0.02 {
                    bsdfs[k].frame.x
                } else {
                    rng.next_unit_vector()
                };
                DiffuseQuery {
                    bsdf: &bsdfs[k],
                    wo,
                    u,
                }
            });
            let mut lanes = [None; LANES];
            // SAFETY: AVX is available.
            unsafe { sample8(&q, LANES, |k, s| lanes[k] = s) };
            for (k, (lane, q)) in lanes.iter().zip(&q).enumerate() {
                let one = q.bsdf.sample_f(q.wo, 0.5, q.u, TransportMode::Radiance);
                assert_eq!(
                    format!("{lane:?}"),
                    format!("{one:?}"),
                    "case {case} lane {k}: wo {:?} u {:?} {:?}",
                    q.wo,
                    q.u,
                    q.bsdf
                );
                if one.is_some() {
                    sampled += 1;
                } else {
                    rejected += 1;
                }
            }
        }
        // Both outcomes, in proportions the inputs make: a quarter of the BSDFs are black
        // or infinite, and about a third of the rest see the frames disagree.
        assert!(
            sampled > 60_000 && rejected > 30_000,
            "{sampled} sampled, {rejected} rejected"
        );
    }
}
