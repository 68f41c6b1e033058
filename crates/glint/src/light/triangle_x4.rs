//! Four triangle-light samples at once: pbrt-v4's spherical-triangle sampling (Arvo 1995,
//! `SampleSphericalTriangle`, with its bilinear cos θ warp) for four receivers, the f64
//! arithmetic in the four lanes of AVX registers, the warp's f32 arithmetic in SSE ones.
//!
//! Each lane performs exactly the IEEE operations of the scalar code
//! ([`crate::math::sampling::SphericalTriangle::new`] and `::sample`) in the same order,
//! without fused multiply–adds, and the transcendental functions (`atan2`, the sine and
//! cosine) are [`crate::math::trig`]'s in lanes, so every lane's result is bit-identical to
//! the scalar sampler's (tested). The comparisons, `clamp`s and the fallbacks of
//! `normalize_or_zero` are written as lane masks and blends that reproduce the scalar
//! branches, signed zeros included. What this buys is throughput: the sampler's chain of
//! f64 divisions and square roots runs for four receivers in the time of about one.

use super::area::{cos_warp, MAX_SPHERICAL_SAMPLE_AREA, MIN_SPHERICAL_SAMPLE_AREA};
use glam::{Vec2, Vec3};

/// One receiver's request: the light triangle's vertices `v`, the receiver point `p`, its
/// geometric normal `n` (zero: no cos θ warp) and the sample `u`.
#[derive(Clone, Copy, Debug, Default)]
pub struct TriangleQuery {
    pub v: [Vec3; 3],
    pub p: Vec3,
    pub n: Vec3,
    pub u: Vec2,
}

/// What the scalar sampler's first part decides for one lane, before its epilogue
/// (barycentric point, error bounds, normal) runs per lane.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SphericalLane {
    /// Outside pbrt-v4's solid-angle range (or on a vertex): sample by area.
    ByArea,
    /// Spherical sampling failed for this sample.
    Failed,
    /// Barycentrics of the sampled point, and its pdf (the warp's times 1/Ω).
    Sampled { b: [f32; 3], pdf: f32 },
}

/// Whether [`sample4`] may be called on this CPU.
pub fn available() -> bool {
    crate::math::lanes::avx_available()
}

/// The scalar sampler's first part for one lane: what [`sample4`] computes four at a time.
#[inline(always)]
pub fn sample1(q: &TriangleQuery) -> SphericalLane {
    use crate::math::sampling::SphericalTriangle;
    let Some(st) = SphericalTriangle::new(q.v, q.p) else {
        return SphericalLane::ByArea;
    };
    if !(MIN_SPHERICAL_SAMPLE_AREA..=MAX_SPHERICAL_SAMPLE_AREA).contains(&st.solid_angle()) {
        return SphericalLane::ByArea;
    }
    let (u, pdf) = warp(q, st.dirs.map(|d| q.n.as_dvec3().dot(d)));
    match st.sample(q.v, q.p, u) {
        Some((b, tri_pdf)) => SphericalLane::Sampled {
            b,
            pdf: pdf * tri_pdf,
        },
        None => SphericalLane::Failed,
    }
}

/// The cos θ warp of `q.u` from n·ω towards the three vertices, and its pdf.
#[inline(always)]
fn warp(q: &TriangleQuery, n_dot: [f64; 3]) -> (Vec2, f32) {
    if q.n == Vec3::ZERO {
        return (q.u, 1.0);
    }
    let w = cos_warp(n_dot);
    let u = crate::math::sampling::sample_bilinear(q.u, w);
    (u, crate::math::sampling::bilinear_pdf(u, w))
}

/// [`sample1`] for four queries.
///
/// # Safety
/// The CPU must support AVX ([`available`]).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
pub unsafe fn sample4(q: &[TriangleQuery; 4]) -> [SphericalLane; 4] {
    use std::arch::x86_64::*;
    type V = [__m256d; 3];
    // SAFETY: four f64 are read.
    let load = |x: [f64; 4]| unsafe { _mm256_loadu_pd(x.as_ptr()) };
    let splat = |x: f64| _mm256_set1_pd(x);
    let add = |a: __m256d, b: __m256d| _mm256_add_pd(a, b);
    let sub = |a: __m256d, b: __m256d| _mm256_sub_pd(a, b);
    let mul = |a: __m256d, b: __m256d| _mm256_mul_pd(a, b);
    let div = |a: __m256d, b: __m256d| _mm256_div_pd(a, b);
    let neg = |a: __m256d| _mm256_xor_pd(a, splat(-0.0));
    let abs = |a: __m256d| _mm256_andnot_pd(splat(-0.0), a);
    // `mask ? a : b`
    let select = |mask: __m256d, a: __m256d, b: __m256d| _mm256_blendv_pd(b, a, mask);
    let lt = |a: __m256d, b: __m256d| _mm256_cmp_pd::<_CMP_LT_OQ>(a, b);
    let gt = |a: __m256d, b: __m256d| _mm256_cmp_pd::<_CMP_GT_OQ>(a, b);
    let le = |a: __m256d, b: __m256d| _mm256_cmp_pd::<_CMP_LE_OQ>(a, b);
    let eq = |a: __m256d, b: __m256d| _mm256_cmp_pd::<_CMP_EQ_OQ>(a, b);
    let or = |a: __m256d, b: __m256d| _mm256_or_pd(a, b);
    let and = |a: __m256d, b: __m256d| _mm256_and_pd(a, b);
    let bits = |m: __m256d| _mm256_movemask_pd(m) as u32;
    let unpack = |a: __m256d| {
        let mut out = [0.0f64; 4];
        // SAFETY: `out` holds four f64.
        unsafe { _mm256_storeu_pd(out.as_mut_ptr(), a) };
        out
    };
    // f64::clamp: `if x < lo { lo }`, then `if x > hi { hi }`; NaN and −0 pass unchanged.
    let clamp = |x: __m256d, lo: f64, hi: f64| {
        let x = select(lt(x, splat(lo)), splat(lo), x);
        select(gt(x, splat(hi)), splat(hi), x)
    };
    let dot = |a: V, b: V| add(add(mul(a[0], b[0]), mul(a[1], b[1])), mul(a[2], b[2]));
    let cross = |a: V, b: V| {
        [
            sub(mul(a[1], b[2]), mul(b[1], a[2])),
            sub(mul(a[2], b[0]), mul(b[2], a[0])),
            sub(mul(a[0], b[1]), mul(b[0], a[1])),
        ]
    };
    let vsub = |a: V, b: V| [sub(a[0], b[0]), sub(a[1], b[1]), sub(a[2], b[2])];
    let vadd = |a: V, b: V| [add(a[0], b[0]), add(a[1], b[1]), add(a[2], b[2])];
    let scale = |s: __m256d, a: V| [mul(s, a[0]), mul(s, a[1]), mul(s, a[2])];
    let scale_r = |a: V, s: __m256d| [mul(a[0], s), mul(a[1], s), mul(a[2], s)];
    let length_recip = |a: V| div(splat(1.0), _mm256_sqrt_pd(dot(a, a)));
    // DVec3::normalize_or_zero: a·(1/|a|) where 1/|a| is finite and positive, else zero.
    let normalize_or_zero = |a: V| {
        let rcp = length_recip(a);
        let ok = and(lt(abs(rcp), splat(f64::INFINITY)), gt(rcp, splat(0.0)));
        let n = scale_r(a, rcp);
        [and(n[0], ok), and(n[1], ok), and(n[2], ok)]
    };
    // Lane i's vector x[i] in f64.
    let vec =
        |x: [Vec3; 4]| -> V { [0, 1, 2].map(|k| load(std::array::from_fn(|i| x[i][k] as f64))) };

    // SphericalTriangle::new.
    let p = vec(q.map(|q| q.p));
    let v = [0, 1, 2].map(|k| vec(q.map(|q| q.v[k])));
    let d = v.map(|vk| vsub(vk, p));
    let zero = splat(0.0);
    let on_vertex = or(
        or(eq(dot(d[0], d[0]), zero), eq(dot(d[1], d[1]), zero)),
        eq(dot(d[2], d[2]), zero),
    );
    let [a, b, c] = d.map(|dk| scale_r(dk, length_recip(dk)));
    let triple = dot(a, cross(b, c));
    let ab = dot(a, b);
    let denom = add(add(add(splat(1.0), ab), dot(a, c)), dot(b, c));
    // SAFETY: AVX is available (this function's contract).
    let area = abs(mul(splat(2.0), unsafe {
        crate::math::trig::atan2_4(triple, denom)
    }));

    // The solid-angle range, lane by lane.
    let area_l = unpack(area);
    let on_vertex = bits(on_vertex);
    let by_area: [bool; 4] = std::array::from_fn(|i| {
        on_vertex & (1 << i) != 0
            || !(MIN_SPHERICAL_SAMPLE_AREA..=MAX_SPHERICAL_SAMPLE_AREA)
                .contains(&(area_l[i] as f32))
    });

    // The cos θ warp ([`warp`]) in f32 lanes: `cos_warp`, `sample_bilinear`, `bilinear_pdf`.
    let n = vec(q.map(|q| q.n));
    let fs = |x: f32| _mm_set1_ps(x);
    let (fadd, fsub, fmul, fdiv) = (
        |a: __m128, b: __m128| _mm_add_ps(a, b),
        |a: __m128, b: __m128| _mm_sub_ps(a, b),
        |a: __m128, b: __m128| _mm_mul_ps(a, b),
        |a: __m128, b: __m128| _mm_div_ps(a, b),
    );
    // f32::max(x, 0.01) and f32::min(x, 1 − ε/2) as maxps/minps: the second operand when
    // x is NaN, as Rust's `max`/`min` return the non-NaN one.
    let corner = |nd: __m256d| _mm_max_ps(_mm256_cvtpd_ps(abs(nd)), fs(0.01));
    let (c0, c1, c2) = (corner(dot(n, a)), corner(dot(n, b)), corner(dot(n, c)));
    let w = [c1, c1, c0, c2];
    let lerp = |t: __m128, a: __m128, b: __m128| fadd(fmul(fsub(fs(1.0), t), a), fmul(t, b));
    let sample_linear = |u: __m128, a: __m128, b: __m128| {
        let x = fdiv(
            fmul(u, fadd(a, b)),
            fadd(a, _mm_sqrt_ps(lerp(u, fmul(a, a), fmul(b, b)))),
        );
        let x = _mm_min_ps(x, fs(crate::math::ONE_MINUS_EPSILON));
        let at_zero = _mm_and_ps(_mm_cmpeq_ps(u, fs(0.0)), _mm_cmpeq_ps(a, fs(0.0)));
        _mm_blendv_ps(x, fs(0.0), at_zero)
    };
    // SAFETY: four f32 are read.
    let load_ps = |x: [f32; 4]| unsafe { _mm_loadu_ps(x.as_ptr()) };
    let (ux, uy) = (load_ps(q.map(|q| q.u.x)), load_ps(q.map(|q| q.u.y)));
    let wy = sample_linear(uy, fadd(w[0], w[1]), fadd(w[2], w[3]));
    let wx = sample_linear(ux, lerp(wy, w[0], w[2]), lerp(wy, w[1], w[3]));
    let in_unit = |x: __m128| _mm_and_ps(_mm_cmple_ps(fs(0.0), x), _mm_cmple_ps(x, fs(1.0)));
    let sum = fadd(fadd(fadd(w[0], w[1]), w[2]), w[3]);
    let (mx, my) = (fsub(fs(1.0), wx), fsub(fs(1.0), wy));
    let terms = fadd(
        fadd(
            fadd(fmul(fmul(mx, my), w[0]), fmul(fmul(wx, my), w[1])),
            fmul(fmul(mx, wy), w[2]),
        ),
        fmul(fmul(wx, wy), w[3]),
    );
    let wpdf = _mm_blendv_ps(
        fdiv(fmul(fs(4.0), terms), sum),
        fs(1.0),
        _mm_cmpeq_ps(sum, fs(0.0)),
    );
    let wpdf = _mm_and_ps(wpdf, _mm_and_ps(in_unit(wx), in_unit(wy)));
    // Receivers without a normal keep u and a pdf of 1.
    let n_zero = |k: usize| _mm_cmpeq_ps(load_ps(q.map(|q| q.n[k])), fs(0.0));
    let no_n = _mm_and_ps(_mm_and_ps(n_zero(0), n_zero(1)), n_zero(2));
    let ux = _mm_blendv_ps(wx, ux, no_n);
    let uy = _mm_blendv_ps(wy, uy, no_n);
    let warp_pdf = _mm_blendv_ps(wpdf, fs(1.0), no_n);

    // SphericalTriangle::sample.
    let n_ab = cross(a, b);
    let n_ac = cross(a, c);
    let len = _mm256_sqrt_pd(mul(dot(n_ab, n_ab), dot(n_ac, n_ac)));
    let sin_alpha = div(abs(triple), len);
    let cos_alpha = div(dot(n_ab, n_ac), len);
    let pdf = div(splat(1.0), area);
    // SAFETY: AVX is available (this function's contract).
    let (s, co) = unsafe { crate::math::trig::sin_cos4(mul(_mm256_cvtps_pd(ux), area)) };
    let (sin_ap, cos_ap) = (neg(s), neg(co));
    let sin_phi = add(mul(neg(sin_ap), cos_alpha), mul(cos_ap, sin_alpha));
    let cos_phi = sub(mul(neg(cos_ap), cos_alpha), mul(sin_ap, sin_alpha));
    let k1 = sub(cos_phi, cos_alpha);
    let k2 = add(sin_phi, mul(sin_alpha, ab));
    let cos_bp = div(
        sub(mul(sub(mul(k2, cos_phi), mul(k1, sin_phi)), cos_alpha), k2),
        mul(add(mul(k2, sin_phi), mul(k1, cos_phi)), sin_alpha),
    );
    let cos_bp_nan = _mm256_cmp_pd::<_CMP_UNORD_Q>(cos_bp, cos_bp);
    let cos_bp = clamp(cos_bp, -1.0, 1.0);
    let sin_bp = _mm256_sqrt_pd(_mm256_max_pd(sub(splat(1.0), mul(cos_bp, cos_bp)), zero));
    let gs = |v: V, w: V| vsub(v, scale(dot(v, w), w));
    let cp = vadd(scale(cos_bp, a), scale(sin_bp, normalize_or_zero(gs(c, a))));
    let cos_t = sub(
        splat(1.0),
        mul(_mm256_cvtps_pd(uy), sub(splat(1.0), dot(cp, b))),
    );
    let sin_t = _mm256_sqrt_pd(_mm256_max_pd(sub(splat(1.0), mul(cos_t, cos_t)), zero));
    let w = vadd(scale(cos_t, b), scale(sin_t, normalize_or_zero(gs(cp, b))));
    // Barycentrics of the ray (p, w) on the triangle (Möller–Trumbore).
    let e1 = vsub(v[1], v[0]);
    let e2 = vsub(v[2], v[0]);
    let s1 = cross(w, e2);
    let divisor = dot(s1, e1);
    let s = vsub(p, v[0]);
    let b1 = clamp(div(dot(s, s1), divisor), 0.0, 1.0);
    let b2 = clamp(div(dot(w, cross(s, e1)), divisor), 0.0, 1.0);
    let sum = add(b1, b2);
    let over = gt(sum, splat(1.0));
    let b1 = select(over, div(b1, sum), b1);
    let b2 = select(over, div(b2, sum), b2);
    let b0 = sub(sub(splat(1.0), b1), b2);
    let to_f32_ps = |x: __m128| {
        let mut out = [0.0f32; 4];
        // SAFETY: `out` holds four f32.
        unsafe { _mm_storeu_ps(out.as_mut_ptr(), x) };
        out
    };
    let to_f32 = |x: __m256d| {
        let mut out = [0.0f32; 4];
        // SAFETY: `out` holds four f32.
        unsafe { _mm_storeu_ps(out.as_mut_ptr(), _mm256_cvtpd_ps(x)) };
        out
    };
    let (b0, b1, b2) = (to_f32(b0), to_f32(b1), to_f32(b2));
    let pdf = to_f32_ps(_mm_mul_ps(warp_pdf, _mm256_cvtpd_ps(pdf)));
    let failed = bits(or(or(le(area, zero), eq(len, zero)), cos_bp_nan));
    let flat = bits(eq(divisor, zero));
    std::array::from_fn(|i| {
        if by_area[i] {
            SphericalLane::ByArea
        } else if failed & (1 << i) != 0 {
            SphericalLane::Failed
        } else {
            let b = if flat & (1 << i) != 0 {
                [1.0 / 3.0; 3]
            } else {
                [b0[i], b1[i], b2[i]]
            };
            SphericalLane::Sampled { b, pdf: pdf[i] }
        }
    })
}

/// The scalar sampler's four results, for CPUs without AVX.
pub fn sample4_scalar(q: &[TriangleQuery; 4]) -> [SphericalLane; 4] {
    std::array::from_fn(|i| sample1(&q[i]))
}
