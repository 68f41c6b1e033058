//! Four or eight triangle-light samples at once: pbrt-v4's spherical-triangle sampling
//! (Arvo 1995, `SampleSphericalTriangle`, with its bilinear cos θ warp) for four receivers,
//! the f64 arithmetic in the four lanes of AVX registers and the warp's f32 arithmetic in
//! SSE ones ([`sample4`]), or for eight in AVX-512 and AVX registers ([`sample8`]) or in
//! two AVX registers per f64 value ([`sample4x2`]; the kernel is written once, over
//! `math::f64_lanes`). The lanes go on to the sampled point, its
//! error bound and the direction and distance to it ([`Sampled`]), in f32 as the scalar code.
//!
//! Each lane performs exactly the IEEE operations of the scalar code
//! ([`crate::math::sampling::SphericalTriangle::new`] and `::sample`) in the same order,
//! without fused multiply–adds, and the transcendental functions (`atan2`, the sine and
//! cosine) are [`crate::math::trig`]'s in lanes, so every lane's result is bit-identical to
//! the scalar sampler's (tested). The comparisons, `clamp`s and the fallbacks of
//! `normalize_or_zero` are written as lane masks and blends that reproduce the scalar
//! branches, signed zeros included. What this buys is throughput: the sampler's chain of
//! f64 divisions and square roots runs for four receivers in the time of about one. Eight
//! lanes (AVX-512, AMD Zen 5) took the sampler from 9.5 % to 7.7 % of cornell-256's
//! profile, 2–4 % of its render time: less than twice the four lanes' throughput. Without
//! AVX-512 (AMD Zen 2), eight lanes as two interleaved halves of four keep more of the
//! chain's divisions and square roots in flight than four at a time: 1.5 % of the render
//! time.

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
    /// Barycentrics of the sampled point and its pdf (the warp's times 1/Ω), and what the
    /// light sample goes on to compute from them ([`Sampled::new`]), here in lanes as well.
    Sampled(Sampled),
}

/// A spherical sample's point on the triangle: its barycentrics `b` and density `pdf`,
/// the point `p` with its error bound `p_error` (pbrt-v4's `Triangle::Sample`: Σ bᵢvᵢ and
/// γ₆ Σ |bᵢvᵢ|), and the unit direction `wi` and distance `dist` from the receiver to it
/// (`d / |d|` and `|d|` for d = p − receiver). The last two are a square root and three
/// divisions in a row per sample, the longest chain of the light sample's epilogue.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sampled {
    pub b: [f32; 3],
    pub pdf: f32,
    pub p: Vec3,
    pub p_error: Vec3,
    pub wi: Vec3,
    pub dist: f32,
}

impl Sampled {
    /// The sample at barycentrics `b` of the triangle `v`, seen from `receiver`, as the
    /// scalar code computes it (the lanes repeat these operations in this order).
    #[inline(always)]
    pub fn new(b: [f32; 3], pdf: f32, v: [Vec3; 3], receiver: Vec3) -> Sampled {
        let (p, err) = crate::shape::triangle::barycentric_point(b, v);
        let d = p - receiver;
        let dist = d.length();
        Sampled {
            b,
            pdf,
            p,
            p_error: crate::math::gamma(6) * err,
            wi: d / dist,
            dist,
        }
    }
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
        Some((b, tri_pdf)) => SphericalLane::Sampled(Sampled::new(b, pdf * tri_pdf, q.v, q.p)),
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

/// `[body(0), body(1), body(2)]` for `|k| body`, written out in place: `array::map` is
/// generic code compiled without the kernels' target features, so the closures it calls
/// (the kernels' lane operations) could not be inlined into it and ran as calls passing
/// vectors through memory (a third of the sampler's time on AMD Zen 2).
macro_rules! each3 {
    (|$k:ident| $body:expr) => {{
        [
            {
                let $k: usize = 0;
                $body
            },
            {
                let $k: usize = 1;
                $body
            },
            {
                let $k: usize = 2;
                $body
            },
        ]
    }};
}

/// The sampler's lanes, written once over [`crate::math::f64_lanes`]' operations and
/// expanded for four lanes (AVX), eight in two AVX registers and eight in AVX-512F ones.
macro_rules! spherical_kernel {
    ($feature:literal, $trig:ident) => {
        /// [`sample1`] for N queries.
        #[target_feature(enable = $feature)]
        pub fn sample(q: &[TriangleQuery; N]) -> [SphericalLane; N] {
            use crate::math::trig::$trig as trig;
            // Lane i's vector f(i) in f64, built in registers (`gather`), without copying the
            // queries' fields into arrays first. A generic function, not a closure over
            // `&dyn Fn`: the fields were read through indirect calls.
            #[inline]
            #[target_feature(enable = $feature)]
            fn vec(f: impl Fn(usize) -> Vec3) -> V3 {
                [
                    gather(|i| f(i).x as f64),
                    gather(|i| f(i).y as f64),
                    gather(|i| f(i).z as f64),
                ]
            }

            // SphericalTriangle::new.
            let p = vec(|i| q[i].p);
            let v = [vec(|i| q[i].v[0]), vec(|i| q[i].v[1]), vec(|i| q[i].v[2])];
            let d = each3!(|k| vsub(v[k], p));
            let zero = splat(0.0);
            let on_vertex = or(
                or(eq(dot(d[0], d[0]), zero), eq(dot(d[1], d[1]), zero)),
                eq(dot(d[2], d[2]), zero),
            );
            let [a, b, c] = each3!(|k| scale_r(d[k], length_recip(d[k])));
            let triple = dot(a, cross(b, c));
            let ab = dot(a, b);
            let denom = add(add(add(splat(1.0), ab), dot(a, c)), dot(b, c));
            let area = abs(mul(splat(2.0), trig::atan2(triple, denom)));

            // The solid-angle range, lane by lane.
            let area_l = store(area);
            let on_vertex = bits(on_vertex);
            let mut by_area = [false; N];
            for (i, by_area) in by_area.iter_mut().enumerate() {
                *by_area = on_vertex & (1 << i) != 0
                    || !(MIN_SPHERICAL_SAMPLE_AREA..=MAX_SPHERICAL_SAMPLE_AREA)
                        .contains(&(area_l[i] as f32));
            }

            // The cos θ warp ([`warp`]) in f32 lanes: `cos_warp`, `sample_bilinear`,
            // `bilinear_pdf`.
            let n = vec(|i| q[i].n);
            // f32::max(x, 0.01) and f32::min(x, 1 − ε/2) as maxps/minps: the second operand
            // when x is NaN, as Rust's `max`/`min` return the non-NaN one.
            let corner = |nd: F64| fmax(to_f32(abs(nd)), fs(0.01));
            let (c0, c1, c2) = (corner(dot(n, a)), corner(dot(n, b)), corner(dot(n, c)));
            let w = [c1, c1, c0, c2];
            let lerp = |t: F32, a: F32, b: F32| fadd(fmul(fsub(fs(1.0), t), a), fmul(t, b));
            let sample_linear = |u: F32, a: F32, b: F32| {
                let x = fdiv(
                    fmul(u, fadd(a, b)),
                    fadd(a, fsqrt(lerp(u, fmul(a, a), fmul(b, b)))),
                );
                let x = fmin(x, fs(crate::math::ONE_MINUS_EPSILON));
                let at_zero = fand(feq(u, fs(0.0)), feq(a, fs(0.0)));
                fselect(at_zero, fs(0.0), x)
            };
            let (ux, uy) = (fgather(|i| q[i].u.x), fgather(|i| q[i].u.y));
            let wy = sample_linear(uy, fadd(w[0], w[1]), fadd(w[2], w[3]));
            let wx = sample_linear(ux, lerp(wy, w[0], w[2]), lerp(wy, w[1], w[3]));
            let in_unit = |x: F32| fand(fle(fs(0.0), x), fle(x, fs(1.0)));
            let sum = fadd(fadd(fadd(w[0], w[1]), w[2]), w[3]);
            let (mx, my) = (fsub(fs(1.0), wx), fsub(fs(1.0), wy));
            let terms = fadd(
                fadd(
                    fadd(fmul(fmul(mx, my), w[0]), fmul(fmul(wx, my), w[1])),
                    fmul(fmul(mx, wy), w[2]),
                ),
                fmul(fmul(wx, wy), w[3]),
            );
            let wpdf = fselect(feq(sum, fs(0.0)), fs(1.0), fdiv(fmul(fs(4.0), terms), sum));
            let wpdf = fzero_unless(wpdf, fand(in_unit(wx), in_unit(wy)));
            // Receivers without a normal keep u and a pdf of 1.
            let n_zero = |k: usize| feq(fgather(|i| q[i].n[k]), fs(0.0));
            let no_n = fand(fand(n_zero(0), n_zero(1)), n_zero(2));
            let ux = fselect(no_n, ux, wx);
            let uy = fselect(no_n, uy, wy);
            let warp_pdf = fselect(no_n, fs(1.0), wpdf);

            // SphericalTriangle::sample.
            let n_ab = cross(a, b);
            let n_ac = cross(a, c);
            let len = sqrt(mul(dot(n_ab, n_ab), dot(n_ac, n_ac)));
            let sin_alpha = div(abs(triple), len);
            let cos_alpha = div(dot(n_ab, n_ac), len);
            let pdf = div(splat(1.0), area);
            let (s, co) = trig::sin_cos(mul(to_f64(ux), area));
            let (sin_ap, cos_ap) = (neg(s), neg(co));
            let sin_phi = add(mul(neg(sin_ap), cos_alpha), mul(cos_ap, sin_alpha));
            let cos_phi = sub(mul(neg(cos_ap), cos_alpha), mul(sin_ap, sin_alpha));
            let k1 = sub(cos_phi, cos_alpha);
            let k2 = add(sin_phi, mul(sin_alpha, ab));
            let cos_bp = div(
                sub(mul(sub(mul(k2, cos_phi), mul(k1, sin_phi)), cos_alpha), k2),
                mul(add(mul(k2, sin_phi), mul(k1, cos_phi)), sin_alpha),
            );
            let cos_bp_nan = is_nan(cos_bp);
            let cos_bp = clamp(cos_bp, -1.0, 1.0);
            let sin_bp = sqrt(max(sub(splat(1.0), mul(cos_bp, cos_bp)), zero));
            let gs = |v: V3, w: V3| vsub(v, scale(dot(v, w), w));
            let cp = vadd(scale(cos_bp, a), scale(sin_bp, normalize_or_zero(gs(c, a))));
            let cos_t = sub(splat(1.0), mul(to_f64(uy), sub(splat(1.0), dot(cp, b))));
            let sin_t = sqrt(max(sub(splat(1.0), mul(cos_t, cos_t)), zero));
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
            // A triangle seen edge-on (Möller–Trumbore's divisor 0): its centre.
            let flat = eq(divisor, zero);
            let third = splat((1.0f32 / 3.0) as f64);
            let b = [b0, b1, b2];
            let b = each3!(|k| to_f32(select(flat, third, b[k])));
            let pdf = fstore(fmul(warp_pdf, to_f32(pdf)));
            let failed = bits(or(or(le(area, zero), eq(len, zero)), cos_bp_nan));
            // Sampled::new in f32 lanes (the vertices and receiver are f32 values, exact
            // in f64 and back): the point, its error bound, the direction and distance.
            let v32 = each3!(|k| each3!(|c| to_f32(v[k][c])));
            let bv = each3!(|k| each3!(|c| fmul(b[k], v32[k][c])));
            let pl = each3!(|c| fadd(fadd(bv[0][c], bv[1][c]), bv[2][c]));
            let g6 = fs(crate::math::gamma(6));
            let p_error = each3!(|c| {
                let sum = fadd(fadd(fabs(bv[0][c]), fabs(bv[1][c])), fabs(bv[2][c]));
                fmul(g6, sum)
            });
            let d = each3!(|c| fsub(pl[c], to_f32(p[c])));
            let dist = fsqrt(fadd(
                fadd(fmul(d[0], d[0]), fmul(d[1], d[1])),
                fmul(d[2], d[2]),
            ));
            let wi = each3!(|c| fstore(fdiv(d[c], dist)));
            let b = each3!(|k| fstore(b[k]));
            let pl = each3!(|c| fstore(pl[c]));
            let p_error = each3!(|c| fstore(p_error[c]));
            let dist = fstore(dist);
            let v3 = |a: &[[f32; N]; 3], i: usize| Vec3::new(a[0][i], a[1][i], a[2][i]);
            let mut out = [SphericalLane::Failed; N];
            for (i, out) in out.iter_mut().enumerate() {
                *out = if by_area[i] {
                    SphericalLane::ByArea
                } else if failed & (1 << i) != 0 {
                    SphericalLane::Failed
                } else {
                    SphericalLane::Sampled(Sampled {
                        b: [b[0][i], b[1][i], b[2][i]],
                        pdf: pdf[i],
                        p: v3(&pl, i),
                        p_error: v3(&p_error, i),
                        wi: v3(&wi, i),
                        dist: dist[i],
                    })
                };
            }
            out
        }
    };
}

/// Four lanes in AVX registers.
#[cfg(target_arch = "x86_64")]
mod lanes4 {
    use super::*;
    use crate::math::f64_lanes::w4::*;
    spherical_kernel!("avx", lanes4);
}

/// Eight lanes in two AVX registers each.
#[cfg(target_arch = "x86_64")]
mod lanes4x2 {
    use super::*;
    use crate::math::f64_lanes::w4x2::*;
    spherical_kernel!("avx", lanes4x2);
}

/// Eight lanes in AVX-512 registers.
#[cfg(target_arch = "x86_64")]
mod lanes8 {
    use super::*;
    use crate::math::f64_lanes::w8::*;
    spherical_kernel!("avx512f", lanes8);
}

/// [`sample1`] for four queries (the light samples take [`sample4x2`] or [`sample8`]; this
/// width is kept tested as the kernel's narrowest expansion).
///
/// # Safety
/// The CPU must support AVX ([`available`]).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
pub unsafe fn sample4(q: &[TriangleQuery; 4]) -> [SphericalLane; 4] {
    lanes4::sample(q)
}

/// Whether [`sample8`] may be called on this CPU and is worth it there
/// ([`crate::math::lanes::avx512_preferred`]).
pub fn available8() -> bool {
    crate::math::lanes::avx512_preferred()
}

/// [`sample1`] for eight queries.
///
/// # Safety
/// The CPU must support AVX-512F ([`crate::math::lanes::avx512_available`]).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
pub unsafe fn sample8(q: &[TriangleQuery; 8]) -> [SphericalLane; 8] {
    lanes8::sample(q)
}

/// [`sample1`] for eight queries, in two halves of four AVX lanes interleaved.
///
/// # Safety
/// The CPU must support AVX ([`available`]).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
pub unsafe fn sample4x2(q: &[TriangleQuery; 8]) -> [SphericalLane; 8] {
    lanes4x2::sample(q)
}

/// The scalar sampler's four results, for CPUs without AVX.
pub fn sample4_scalar(q: &[TriangleQuery; 4]) -> [SphericalLane; 4] {
    std::array::from_fn(|i| sample1(&q[i]))
}
