//! Rays `o + t·d` and pbrt-v4's robust origin offset for secondary rays.

use crate::math::{next_float_down, next_float_up};
use glam::Vec3;

#[derive(Clone, Copy, Debug)]
pub struct Ray {
    pub o: Vec3,
    /// Not necessarily normalised; `t` is measured in units of `|d|`.
    pub d: Vec3,
    pub time: f32,
}

impl Ray {
    /// A valid ray that fills unused places of fixed-size ray arrays.
    pub const PLACEHOLDER: Ray = Ray {
        o: Vec3::ZERO,
        d: Vec3::Z,
        time: 0.0,
    };

    #[inline]
    pub fn new(o: Vec3, d: Vec3) -> Ray {
        Ray { o, d, time: 0.0 }
    }
    #[inline]
    pub fn at(&self, t: f32) -> Vec3 {
        self.o + self.d * t
    }
}

/// Offsets `p` (with absolute error bound `p_err`) along the geometric normal `n` to the side
/// `w` points to, far enough that a ray leaving it cannot re-hit the surface it starts on,
/// then rounds away from `p` (pbrt-v4 §6.8.6, `OffsetRayOrigin`). This replaces a fixed
/// epsilon: the offset scales with the floating-point error of the hit point itself.
#[inline]
pub fn offset_ray_origin(p: Vec3, p_err: Vec3, n: Vec3, w: Vec3) -> Vec3 {
    let d = n.abs().dot(p_err);
    offset_round(p, d * n, w.dot(n) < 0.0)
}

/// `offset` negated when `flip`, added to `p`, each component then one ulp further away from
/// `p`: without branches where SSE2 is (every x86-64), else as pbrt-v4 writes it.
#[inline(always)]
fn offset_round(p: Vec3, offset: Vec3, flip: bool) -> Vec3 {
    #[cfg(target_arch = "x86_64")]
    {
        // SAFETY: SSE2 is part of x86-64.
        unsafe { offset_round_sse2(p, offset, flip) }
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        offset_round_scalar(p, offset, flip)
    }
}

/// [`offset_round`] as pbrt-v4 writes it, with a branch per component.
#[cfg_attr(target_arch = "x86_64", allow(dead_code))]
#[inline]
fn offset_round_scalar(p: Vec3, offset: Vec3, flip: bool) -> Vec3 {
    let offset = if flip { -offset } else { offset };
    let mut po = p + offset;
    for i in 0..3 {
        if offset[i] > 0.0 {
            po[i] = next_float_up(po[i]);
        } else if offset[i] < 0.0 {
            po[i] = next_float_down(po[i]);
        }
    }
    po
}

/// [`offset_round_scalar`] without branches, the three components in SSE2 lanes: the same
/// values, bit for bit (tested), where the scalar code's per-component branches, whose
/// direction follows the normal's signs, were mispredicted on every other surface.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
unsafe fn offset_round_sse2(p: Vec3, offset: Vec3, flip: bool) -> Vec3 {
    use std::arch::x86_64::*;
    let o = _mm_setr_ps(offset.x, offset.y, offset.z, 0.0);
    // The sign flip as a mask too: as a branch it followed the surfaces' orientations.
    let flip = _mm_castsi128_ps(_mm_set1_epi32(-(flip as i32)));
    let o = _mm_xor_ps(o, _mm_and_ps(_mm_set1_ps(-0.0), flip));
    let v = _mm_add_ps(_mm_setr_ps(p.x, p.y, p.z, 0.0), o);
    let r = round_away_sse2(v, o);
    let mut out = [0.0f32; 4];
    _mm_storeu_ps(out.as_mut_ptr(), r);
    Vec3::new(out[0], out[1], out[2])
}

/// Each lane of `v` (an offset point p + o) one ulp further in the direction of its offset
/// `o`: `next_float_up` where o > 0, `next_float_down` where o < 0, unchanged where o is zero
/// or NaN. The two become integer steps of the bit patterns by ±1, chosen by sign masks.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
unsafe fn round_away_sse2(
    v: std::arch::x86_64::__m128,
    o: std::arch::x86_64::__m128,
) -> std::arch::x86_64::__m128 {
    use std::arch::x86_64::*;
    let sign = _mm_set1_ps(-0.0);
    let zero = _mm_setzero_ps();
    let select = |m: __m128, a: __m128, b: __m128| _mm_or_ps(_mm_and_ps(m, a), _mm_andnot_ps(m, b));
    let is_zero = _mm_cmpeq_ps(v, zero);
    let two = _mm_set1_epi32(2);
    let one = _mm_set1_epi32(1);
    // next_float_up: −0 taken as +0; one step up the bit pattern from v ≥ 0, down below it;
    // +∞ kept.
    let vu = _mm_andnot_ps(_mm_and_ps(is_zero, sign), v);
    let ge = _mm_castps_si128(_mm_cmpge_ps(vu, zero));
    let stepped = _mm_add_epi32(
        _mm_castps_si128(vu),
        _mm_sub_epi32(_mm_and_si128(ge, two), one),
    );
    let up = select(
        _mm_cmpeq_ps(vu, _mm_set1_ps(f32::INFINITY)),
        vu,
        _mm_castsi128_ps(stepped),
    );
    // next_float_down: +0 taken as −0; one step down the bit pattern from v > 0, up below
    // it; −∞ kept.
    let vd = _mm_or_ps(v, _mm_and_ps(is_zero, sign));
    let gt = _mm_castps_si128(_mm_cmpgt_ps(vd, zero));
    let stepped = _mm_add_epi32(
        _mm_castps_si128(vd),
        _mm_sub_epi32(one, _mm_and_si128(gt, two)),
    );
    let down = select(
        _mm_cmpeq_ps(vd, _mm_set1_ps(f32::NEG_INFINITY)),
        vd,
        _mm_castsi128_ps(stepped),
    );
    select(
        _mm_cmpgt_ps(o, zero),
        up,
        select(_mm_cmplt_ps(o, zero), down, v),
    )
}

/// [`offset_ray_origin`] for eight points at once, lane by lane the same values (tested):
/// `p`, `p_err`, `n` and `w` hold the eight points' components. The rounding runs on the
/// two halves of each component in SSE2 lanes (AVX has no eight-lane integer steps).
///
/// # Safety
/// The CPU must support AVX.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
#[inline]
pub(crate) unsafe fn offset_ray_origin8(
    p: crate::math::lanes::f32x8::V3,
    p_err: crate::math::lanes::f32x8::V3,
    n: crate::math::lanes::f32x8::V3,
    w: crate::math::lanes::f32x8::V3,
) -> crate::math::lanes::f32x8::V3 {
    use crate::math::lanes::f32x8::*;
    use std::arch::x86_64::*;
    let d = dot([abs(n[0]), abs(n[1]), abs(n[2])], p_err);
    let flip = and(lt(dot(w, n), splat(0.0)), splat(-0.0));
    [0, 1, 2].map(|c| {
        let o = xor(mul(d, n[c]), flip);
        let v = add(p[c], o);
        // SAFETY: SSE2 is part of x86-64.
        let (lo, hi) = unsafe {
            (
                round_away_sse2(_mm256_castps256_ps128(v), _mm256_castps256_ps128(o)),
                round_away_sse2(_mm256_extractf128_ps::<1>(v), _mm256_extractf128_ps::<1>(o)),
            )
        };
        _mm256_set_m128(hi, lo)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The branch-free rounding is pbrt-v4's, bit for bit (NaN for NaN): on signed zeros,
    /// infinities, NaN, the smallest subnormals, the largest finite values and random
    /// values, with offsets of every sign (zero and NaN included).
    #[test]
    fn offset_rounding_is_the_scalar_one() {
        let special = [
            0.0,
            -0.0,
            f32::INFINITY,
            f32::NEG_INFINITY,
            f32::NAN,
            f32::from_bits(1),
            -f32::from_bits(1),
            f32::MAX,
            -f32::MAX,
            f32::MIN_POSITIVE,
            1.0,
            -1.0,
        ];
        let offsets = [
            1e-6,
            -1e-6,
            0.0,
            -0.0,
            f32::NAN,
            f32::INFINITY,
            -f32::from_bits(1),
        ];
        let mut cases = Vec::new();
        for &a in &special {
            for &o in &offsets {
                cases.push((a, o));
            }
        }
        // Random bit patterns: every sign, exponent and mantissa.
        let mut rng = crate::math::XorShift64Star(0x2545_f491_4f6c_dd1d);
        let mut next = || f32::from_bits((rng.next_u64() >> 32) as u32);
        for _ in 0..20_000 {
            let (a, o) = (next(), next());
            cases.push((a, o));
            cases.push((a, o * 1e-30));
        }
        for w in cases.chunks(3) {
            let get = |k: usize| w.get(k).copied().unwrap_or((0.5, -0.25));
            let p = Vec3::new(get(0).0, get(1).0, get(2).0);
            let off = Vec3::new(get(0).1, get(1).1, get(2).1);
            for flip in [false, true] {
                let want = offset_round_scalar(p, off, flip);
                let got = offset_round(p, off, flip);
                for k in 0..3 {
                    // A NaN's sign is not kept by either (the compiler may turn p + (−o)
                    // into p − o); any NaN matches any other.
                    let same = got[k].to_bits() == want[k].to_bits()
                        || (got[k].is_nan() && want[k].is_nan());
                    assert!(
                        same,
                        "p {p:?} offset {off:?} flip {flip}: {got:?} against {want:?}"
                    );
                }
            }
        }
    }

    /// The eight-lane offset is the scalar one, lane by lane, on random points, errors,
    /// normals and directions (exact zeros among them).
    #[cfg(target_arch = "x86_64")]
    #[test]
    fn eight_lane_offsets_are_the_scalar_ones() {
        if !crate::math::lanes::avx_available() {
            eprintln!("no AVX: the lanes are not used on this CPU");
            return;
        }
        let mut rng = crate::math::XorShift64Star(11);
        let mut v = |scale: f32| {
            let x = rng.next_f32();
            if x < 0.05 {
                0.0
            } else {
                (rng.next_f32() - 0.5) * scale
            }
        };
        for case in 0..5_000 {
            let mut q = [[Vec3::ZERO; 4]; 8];
            for lane in q.iter_mut() {
                *lane = [
                    Vec3::new(v(20.0), v(20.0), v(20.0)),
                    Vec3::new(v(1e-5), v(1e-5), v(1e-5)).abs(),
                    Vec3::new(v(2.0), v(2.0), v(2.0)).normalize_or_zero(),
                    Vec3::new(v(2.0), v(2.0), v(2.0)),
                ];
            }
            let get = |j: usize| {
                let f = |c: usize| {
                    // SAFETY: AVX is available (checked above).
                    unsafe {
                        std::arch::x86_64::_mm256_setr_ps(
                            q[0][j][c], q[1][j][c], q[2][j][c], q[3][j][c], q[4][j][c], q[5][j][c],
                            q[6][j][c], q[7][j][c],
                        )
                    }
                };
                [f(0), f(1), f(2)]
            };
            // SAFETY: AVX is available (checked above).
            let got = unsafe { offset_ray_origin8(get(0), get(1), get(2), get(3)) };
            // SAFETY: as above.
            let got = got.map(|c| unsafe { crate::math::lanes::f32x8::store(c) });
            for (k, lane) in q.iter().enumerate() {
                let want = offset_ray_origin(lane[0], lane[1], lane[2], lane[3]);
                for c in 0..3 {
                    assert_eq!(
                        got[c][k].to_bits(),
                        want[c].to_bits(),
                        "case {case} lane {k}: {lane:?}"
                    );
                }
            }
        }
    }
}
