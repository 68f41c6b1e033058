//! The sine and cosine of an f64 together, written out so that four of them run in the
//! lanes of AVX registers (`lanes4::sin_cos`), or eight in AVX-512 ones, with exactly the scalar
//! function's operations.
//!
//! The spherical-triangle light sampler takes the sine and cosine of an angle in [0, 2π]
//! for every light sample. glibc's `sincos` spends about a third of its time saving and
//! restoring the rounding mode, and it can only be called lane by lane; this is the
//! classic construction instead: a Cody–Waite reduction by the nearest multiple of π/2
//! (π/2 split in two parts, so the reduced argument is exact to about 2⁻⁸⁰ here), then the
//! minimax polynomials of fdlibm's `__kernel_sin` and `__kernel_cos` on [−π/4, π/4] (Sun
//! Microsystems, 1993; the coefficients below are theirs), whose error is below one ulp.
//! Arguments beyond [`REDUCTION_LIMIT`] in magnitude, and non-finite ones, go to libm.

// The constants are written with fdlibm's published digits, more than an f64 holds, so
// that they can be checked against the source.
#![allow(clippy::excessive_precision)]

/// |x| up to which the two-part reduction is accurate: with k < 2²⁰, k·π/2's first part is
/// exact and the second's rounding stays far below an ulp of the result.
pub const REDUCTION_LIMIT: f64 = 1.0e5;

/// |x| below which sin x rounds to x and cos x to 1 (2⁻²⁷, as fdlibm); it also keeps the
/// sign of −0, which the reduction would lose.
const TINY: f64 = 7.450_580_596_923_828e-9;

const FRAC_2_PI: f64 = std::f64::consts::FRAC_2_PI;
/// π/2's first 33 bits (fdlibm `pio2_1`), so that k·`PIO2_HI` is exact for k < 2²⁰.
const PIO2_HI: f64 = 1.570_796_326_734_125_614_17e+00;
/// π/2 − `PIO2_HI` (fdlibm `pio2_1t`).
const PIO2_LO: f64 = 6.077_100_506_506_192_249_32e-11;

// fdlibm k_sin.c.
const S1: f64 = -1.666_666_666_666_663_243_48e-01;
const S2: f64 = 8.333_333_333_322_489_461_24e-03;
const S3: f64 = -1.984_126_982_985_794_931_34e-04;
const S4: f64 = 2.755_731_370_707_006_767_89e-06;
const S5: f64 = -2.505_076_025_340_686_341_95e-08;
const S6: f64 = 1.589_690_995_211_550_102_21e-10;
// fdlibm k_cos.c.
const C1: f64 = 4.166_666_666_666_660_190_37e-02;
const C2: f64 = -1.388_888_888_887_410_957_49e-03;
const C3: f64 = 2.480_158_728_947_672_941_78e-05;
const C4: f64 = -2.755_731_435_139_066_330_35e-07;
const C5: f64 = 2.087_572_321_298_174_827_90e-09;
const C6: f64 = -1.135_964_755_778_819_482_65e-11;

/// `(sin x, cos x)`, within an ulp of the exact values.
#[inline]
pub fn sin_cos(x: f64) -> (f64, f64) {
    if x.is_nan() || x.abs() > REDUCTION_LIMIT {
        return x.sin_cos();
    }
    if x.abs() < TINY {
        return (x, 1.0);
    }
    let k = (x * FRAC_2_PI).round_ties_even();
    let r = (x - k * PIO2_HI) - k * PIO2_LO;
    let z = r * r;
    let s = r + (z * r) * (S1 + z * (S2 + z * (S3 + z * (S4 + z * (S5 + z * S6)))));
    let w = z * z;
    let cr = z * (C1 + z * (C2 + z * C3)) + (w * w) * (C4 + z * (C5 + z * C6));
    let hz = 0.5 * z;
    let one_minus_hz = 1.0 - hz;
    let c = one_minus_hz + (((1.0 - one_minus_hz) - hz) + z * cr);
    // The quadrant k mod 4, exactly, in f64 (as the lanes compute it).
    let q = k - 4.0 * (k * 0.25).floor();
    let (s, c) = if q == 1.0 || q == 3.0 { (c, s) } else { (s, c) };
    let s = if q >= 2.0 { -s } else { s };
    let c = if q == 1.0 || q == 2.0 { -c } else { c };
    (s, c)
}

/// The lane kernels, written once over [`crate::math::f64_lanes`]' operations and expanded
/// for four lanes (AVX) and eight (AVX-512F): every lane performs the scalar function's
/// IEEE operations in its order, so each result is bit-identical to the scalar one
/// (tested).
macro_rules! lane_kernels {
    ($feature:literal) => {
        /// [`sin_cos`] lane by lane.
        #[target_feature(enable = $feature)]
        #[inline]
        pub fn sin_cos(x: F64) -> (F64, F64) {
            let abs_x = abs(x);
            // `!(|x| <= limit)`, NaN included: such lanes take libm's values.
            let out_of_range = bits(not_le(abs_x, splat(REDUCTION_LIMIT)));
            let k = round_ties_even(mul(x, splat(FRAC_2_PI)));
            let r = sub(sub(x, mul(k, splat(PIO2_HI))), mul(k, splat(PIO2_LO)));
            let z = mul(r, r);
            let poly_s = add(
                splat(S1),
                mul(
                    z,
                    add(
                        splat(S2),
                        mul(
                            z,
                            add(
                                splat(S3),
                                mul(z, add(splat(S4), mul(z, add(splat(S5), mul(z, splat(S6)))))),
                            ),
                        ),
                    ),
                ),
            );
            let s = add(r, mul(mul(z, r), poly_s));
            let w = mul(z, z);
            let cr = add(
                mul(z, add(splat(C1), mul(z, add(splat(C2), mul(z, splat(C3)))))),
                mul(
                    mul(w, w),
                    add(splat(C4), mul(z, add(splat(C5), mul(z, splat(C6))))),
                ),
            );
            let hz = mul(splat(0.5), z);
            let one_minus_hz = sub(splat(1.0), hz);
            let c = add(
                one_minus_hz,
                add(sub(sub(splat(1.0), one_minus_hz), hz), mul(z, cr)),
            );
            let q = sub(k, mul(splat(4.0), floor(mul(k, splat(0.25)))));
            let is = |v: f64| eq(q, splat(v));
            let swap = or(is(1.0), is(3.0));
            let (s, c) = (select(swap, c, s), select(swap, s, c));
            let s = negate_where(ge(q, splat(2.0)), s);
            let c = negate_where(or(is(1.0), is(2.0)), c);
            let tiny = lt(abs_x, splat(TINY));
            let (s, c) = (select(tiny, x, s), select(tiny, splat(1.0), c));
            if out_of_range == 0 {
                return (s, c);
            }
            let (mut sa, mut ca, xa) = (store(s), store(c), store(x));
            for i in 0..N {
                if out_of_range & (1 << i) != 0 {
                    (sa[i], ca[i]) = xa[i].sin_cos();
                }
            }
            (load(sa), load(ca))
        }

        /// [`atan2`] lane by lane (every reduction is computed and the lane's chosen).
        #[target_feature(enable = $feature)]
        #[inline]
        pub fn atan2(y: F64, x: F64) -> F64 {
            let below = |a, b: f64| lt(a, splat(b));
            let r = abs(div(y, x));
            let in_range = and(ge(r, splat(RATIO_MIN)), le(r, splat(RATIO_MAX)));
            let (below_0, below_1, below_2, below_3) = (
                below(r, 0.4375),
                below(r, 0.6875),
                below(r, 1.1875),
                below(r, 2.4375),
            );
            // Numerator and denominator of each reduction, the lane's picked from the top down.
            let num = select(below_3, sub(r, splat(1.5)), splat(-1.0));
            let den = select(below_3, add(splat(1.0), mul(splat(1.5), r)), r);
            let num = select(below_2, sub(r, splat(1.0)), num);
            let den = select(below_2, add(r, splat(1.0)), den);
            let num = select(below_1, sub(mul(splat(2.0), r), splat(1.0)), num);
            let den = select(below_1, add(splat(2.0), r), den);
            let t = select(below_0, r, div(num, den));
            let pick = |v: [f64; 4]| {
                let a = select(
                    below_2,
                    splat(v[1]),
                    select(below_3, splat(v[2]), splat(v[3])),
                );
                select(below_1, splat(v[0]), a)
            };
            let (hi, lo) = (pick(ATAN_HI), pick(ATAN_LO));
            let z = mul(t, t);
            let w = mul(z, z);
            let c = |i: usize| splat(AT[i]);
            let s1 = mul(
                z,
                add(
                    c(0),
                    mul(
                        w,
                        add(
                            c(2),
                            mul(
                                w,
                                add(c(4), mul(w, add(c(6), mul(w, add(c(8), mul(w, c(10))))))),
                            ),
                        ),
                    ),
                ),
            );
            let s2 = mul(
                w,
                add(
                    c(1),
                    mul(
                        w,
                        add(c(3), mul(w, add(c(5), mul(w, add(c(7), mul(w, c(9))))))),
                    ),
                ),
            );
            let s = add(s1, s2);
            let near_zero = sub(t, mul(t, s));
            let reduced = sub(hi, sub(sub(mul(t, s), lo), t));
            let a = select(below_0, near_zero, reduced);
            let x_neg = lt(x, splat(0.0));
            let y_neg = lt(y, splat(0.0));
            let left_up = sub(splat(PI_HI), sub(a, splat(PI_LO)));
            let left_down = sub(sub(a, splat(PI_LO)), splat(PI_HI));
            let right = negate_where(y_neg, a);
            let out = select(x_neg, select(y_neg, left_down, left_up), right);
            let unusual = !bits(in_range) & ((1 << N) - 1);
            if unusual == 0 {
                return out;
            }
            let (mut o, ya, xa) = (store(out), store(y), store(x));
            for i in 0..N {
                if unusual & (1 << i) != 0 {
                    o[i] = ya[i].atan2(xa[i]);
                }
            }
            load(o)
        }
    };
}

/// Four lanes in AVX registers.
#[cfg(target_arch = "x86_64")]
pub(crate) mod lanes4 {
    use super::*;
    use crate::math::f64_lanes::w4::*;
    lane_kernels!("avx");
}

/// Eight lanes in two AVX registers each.
#[cfg(target_arch = "x86_64")]
pub(crate) mod lanes4x2 {
    use super::*;
    use crate::math::f64_lanes::w4x2::*;
    lane_kernels!("avx");
}

/// Eight lanes in AVX-512 registers.
#[cfg(target_arch = "x86_64")]
pub(crate) mod lanes8 {
    use super::*;
    use crate::math::f64_lanes::w8::*;
    lane_kernels!("avx512f");
}

/// `(sin x, cos x)` of an f32: [`sin_cos`] in f64, rounded to f32 (so nearly always the
/// correctly rounded values), and eight at a time in [`sin_cos8_f32`]. The concentric disk
/// mapping, under every cosine-weighted hemisphere sample, takes these.
#[inline]
pub fn sin_cos_f32(x: f32) -> (f32, f32) {
    let (s, c) = sin_cos(x as f64);
    (s as f32, c as f32)
}

/// [`sin_cos_f32`] of eight values, bit-identical lane by lane (tested).
///
/// # Safety
/// The CPU must support AVX.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
#[inline]
pub unsafe fn sin_cos8_f32(
    x: std::arch::x86_64::__m256,
) -> (std::arch::x86_64::__m256, std::arch::x86_64::__m256) {
    use std::arch::x86_64::*;
    let lo = _mm256_cvtps_pd(_mm256_castps256_ps128(x));
    let hi = _mm256_cvtps_pd(_mm256_extractf128_ps::<1>(x));
    let ((s_lo, c_lo), (s_hi, c_hi)) = (lanes4::sin_cos(lo), lanes4::sin_cos(hi));
    let join = |a: __m256d, b: __m256d| {
        _mm256_insertf128_ps::<1>(
            _mm256_castps128_ps256(_mm256_cvtpd_ps(a)),
            _mm256_cvtpd_ps(b),
        )
    };
    (join(s_lo, s_hi), join(c_lo, c_hi))
}

// fdlibm s_atan.c: atan at 0.5, 1, 1.5 and ∞ in two parts (those at 1 and ∞ are π/4 and
// π/2 rounded), and the polynomial.
const ATAN_HI: [f64; 4] = [
    4.636_476_090_008_060_935_15e-01,
    std::f64::consts::FRAC_PI_4,
    9.827_937_232_473_290_540_82e-01,
    std::f64::consts::FRAC_PI_2,
];
const ATAN_LO: [f64; 4] = [
    2.269_877_745_296_168_709_24e-17,
    3.061_616_997_868_383_017_93e-17,
    1.390_331_103_123_099_845_16e-17,
    6.123_233_995_736_766_035_87e-17,
];
const AT: [f64; 11] = [
    3.333_333_333_333_293_180_27e-01,
    -1.999_999_999_987_648_324_76e-01,
    1.428_571_427_250_346_637_11e-01,
    -1.111_111_040_546_235_578_80e-01,
    9.090_887_133_436_506_561_96e-02,
    -7.691_876_205_044_829_994_95e-02,
    6.661_073_137_387_531_206_69e-02,
    -5.833_570_133_790_573_486_45e-02,
    4.976_877_994_615_932_360_17e-02,
    -3.653_157_274_421_691_552_70e-02,
    1.628_582_011_536_578_236_23e-02,
];
/// π in two parts (fdlibm e_atan2.c).
const PI_HI: f64 = std::f64::consts::PI;
const PI_LO: f64 = 1.224_646_799_147_353_177_2e-16;
/// |y/x| outside [2⁻⁶⁰, 2⁶⁰] (zeros, infinities and NaN among it) goes to libm, which
/// treats those ends apart; inside, fdlibm's atan2 is atan(|y/x|) and a quadrant.
const RATIO_MIN: f64 = 8.673_617_379_884_035e-19;
const RATIO_MAX: f64 = 1.152_921_504_606_847e18;

/// atan2(y, x), within an ulp of the exact value: fdlibm's `__ieee754_atan2` for the ratios
/// it sends to its atan kernel, libm's elsewhere. The spherical triangle's solid angle
/// takes it for every light sample; `lanes4::atan2` takes four in AVX lanes, `lanes8::atan2` eight in AVX-512 ones.
#[inline]
pub fn atan2(y: f64, x: f64) -> f64 {
    let r = (y / x).abs();
    if !(RATIO_MIN..=RATIO_MAX).contains(&r) {
        return y.atan2(x);
    }
    // atan(r) for r > 0: the argument reduced around 0, 0.5, 1, 1.5 or ∞ (s_atan.c).
    let (id, t) = if r < 0.4375 {
        (None, r)
    } else if r < 0.6875 {
        (Some(0), (2.0 * r - 1.0) / (2.0 + r))
    } else if r < 1.1875 {
        (Some(1), (r - 1.0) / (r + 1.0))
    } else if r < 2.4375 {
        (Some(2), (r - 1.5) / (1.0 + 1.5 * r))
    } else {
        (Some(3), -1.0 / r)
    };
    let z = t * t;
    let w = z * z;
    let s1 = z * (AT[0] + w * (AT[2] + w * (AT[4] + w * (AT[6] + w * (AT[8] + w * AT[10])))));
    let s2 = w * (AT[1] + w * (AT[3] + w * (AT[5] + w * (AT[7] + w * AT[9]))));
    let a = match id {
        None => t - t * (s1 + s2),
        Some(i) => ATAN_HI[i] - ((t * (s1 + s2) - ATAN_LO[i]) - t),
    };
    match (x < 0.0, y < 0.0) {
        (false, false) => a,
        (false, true) => -a,
        (true, false) => PI_HI - (a - PI_LO),
        (true, true) => (a - PI_LO) - PI_HI,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::XorShift64Star;

    /// |a − b| in units of b's ulp (b the reference).
    fn ulps(a: f64, b: f64) -> f64 {
        let ulp = if b == 0.0 {
            f64::MIN_POSITIVE
        } else {
            (f64::from_bits(b.abs().to_bits() + 1) - b.abs()).abs()
        };
        (a - b).abs() / ulp
    }

    /// `xs` in groups of `N` lanes, the last one padded with its first value; `None` (with
    /// a message) on a CPU without AVX, where the lanes are not used.
    #[cfg(target_arch = "x86_64")]
    fn lane_groups<T: Copy, const N: usize>(xs: &[T]) -> Option<Vec<[T; N]>> {
        if !crate::math::lanes::avx_available() {
            eprintln!("no AVX: the lanes are not used on this CPU");
            return None;
        }
        let group = |c: &[T]| {
            let mut g = [c[0]; N];
            g[..c.len()].copy_from_slice(c);
            g
        };
        Some(xs.chunks(N).map(group).collect())
    }

    fn arguments() -> Vec<f64> {
        let mut rng = XorShift64Star(29);
        let mut xs: Vec<f64> = (0..200_000)
            .map(|i| -20.0 + 40.0 * i as f64 / 200_000.0)
            .collect();
        // The sampler's range, densely, and the quadrant boundaries, exactly and nearby.
        xs.extend((0..200_000).map(|_| rng.next_f32() as f64 * std::f64::consts::TAU));
        for k in -8..=8 {
            let b = k as f64 * std::f64::consts::FRAC_PI_4;
            for d in [-1e-9, -1e-15, 0.0, 1e-15, 1e-9] {
                xs.push(b + d);
            }
        }
        xs.extend([0.0, -0.0, 1e-300, -1e-300, 1e-8, 9.9e4, -9.9e4, 1e5, -1e5]);
        xs.extend([2e5, 1e300, f64::INFINITY, f64::NEG_INFINITY, f64::NAN]);
        xs
    }

    #[test]
    fn within_an_ulp_of_libm() {
        // Relative error where the value is not near a zero of the function; absolute error
        // everywhere (near sin's and cos's zeros the reduced argument's last bits, not the
        // polynomials, set the error, and it is absolute).
        let (mut worst_rel, mut worst_abs) = (0.0f64, 0.0f64);
        for x in arguments() {
            let (s, c) = sin_cos(x);
            let (ls, lc) = x.sin_cos();
            if !x.is_finite() {
                assert!(s.is_nan() && c.is_nan(), "{x}");
                continue;
            }
            for (v, l) in [(s, ls), (c, lc)] {
                if l.abs() >= 1.0 / 1024.0 {
                    worst_rel = worst_rel.max(ulps(v, l));
                }
                worst_abs = worst_abs.max((v - l).abs());
            }
        }
        // fdlibm's kernels are within an ulp of the exact value and glibc's results are
        // correctly rounded, so the two differ by at most one ulp; in absolute terms by at
        // most an ulp of 1/2, the largest ulp below 1 (which no result exceeds).
        assert!(worst_rel <= 1.0, "off by {worst_rel} ulp");
        assert!(worst_abs <= f64::EPSILON / 2.0, "off by {worst_abs}");
    }

    #[test]
    fn signs_and_exact_values() {
        assert_eq!(sin_cos(0.0), (0.0, 1.0));
        assert!(sin_cos(-0.0).0.is_sign_negative());
        let (s, c) = sin_cos(std::f64::consts::FRAC_PI_2);
        assert_eq!(s, 1.0);
        assert!(c.abs() < 1e-16);
        let (s, c) = sin_cos(std::f64::consts::PI);
        assert!(s.abs() < 1e-15 && c == -1.0);
        let (s, c) = sin_cos(-std::f64::consts::FRAC_PI_2);
        assert_eq!(s, -1.0);
        assert!(c.abs() < 1e-16);
    }

    #[test]
    fn f32_values_within_an_ulp_of_libm() {
        let mut rng = XorShift64Star(31);
        let mut worst = 0.0f64;
        for i in 0..400_000 {
            let x = if i % 2 == 0 {
                -4.0 + 8.0 * rng.next_f32()
            } else {
                f32::from_bits(rng.next_u64() as u32 & 0x7fff_ffff)
            };
            if !x.is_finite() {
                continue;
            }
            let (s, c) = sin_cos_f32(x);
            for (v, l) in [(s, x.sin()), (c, x.cos())] {
                if l.abs() >= 1.0 / 1024.0 {
                    let ulp = (f32::from_bits(l.abs().to_bits() + 1) - l.abs()) as f64;
                    worst = worst.max((v as f64 - l as f64).abs() / ulp);
                }
            }
        }
        // Both are within about half an ulp of the exact value.
        assert!(worst <= 1.0, "off by {worst} ulp");
    }

    #[cfg(target_arch = "x86_64")]
    #[test]
    fn eight_f32_lanes_are_the_scalar_ones_bit_for_bit() {
        use std::arch::x86_64::*;
        let xs: Vec<f32> = arguments().into_iter().map(|x| x as f32).collect();
        let Some(groups) = lane_groups::<f32, 8>(&xs) else {
            return;
        };
        for x in groups {
            let (mut s, mut c) = ([0.0f32; 8], [0.0f32; 8]);
            // SAFETY: AVX is available; eight f32 each.
            unsafe {
                let (vs, vc) = sin_cos8_f32(_mm256_loadu_ps(x.as_ptr()));
                _mm256_storeu_ps(s.as_mut_ptr(), vs);
                _mm256_storeu_ps(c.as_mut_ptr(), vc);
            }
            for i in 0..8 {
                let (es, ec) = sin_cos_f32(x[i]);
                assert_eq!(s[i].to_bits(), es.to_bits(), "sin {}", x[i]);
                assert_eq!(c[i].to_bits(), ec.to_bits(), "cos {}", x[i]);
            }
        }
    }

    fn atan2_arguments() -> Vec<(f64, f64)> {
        let mut rng = XorShift64Star(37);
        let mut f = || rng.next_f32() as f64;
        let mut v = Vec::new();
        for _ in 0..200_000 {
            // Every quadrant, ratios over many decades, and the reductions' boundaries.
            let (sy, sx) = (
                if f() < 0.5 { -1.0 } else { 1.0 },
                if f() < 0.5 { -1.0 } else { 1.0 },
            );
            let x = sx * (0.1 + 4.0 * f());
            let r = match (f() * 4.0) as u32 {
                0 => 10f64.powf(-22.0 + 44.0 * f()),
                1 => {
                    [0.4375, 0.6875, 1.1875, 2.4375][(f() * 4.0) as usize]
                        * (1.0 + (f() - 0.5) * 1e-12)
                }
                _ => 3.0 * f(),
            };
            v.push((sy * r * x.abs(), x));
        }
        for y in [
            0.0,
            -0.0,
            1.0,
            -1.0,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
            1e-300,
        ] {
            for x in [
                0.0,
                -0.0,
                1.0,
                -1.0,
                f64::INFINITY,
                f64::NEG_INFINITY,
                f64::NAN,
                1e300,
            ] {
                v.push((y, x));
            }
        }
        v
    }

    #[test]
    fn atan2_within_an_ulp_of_libm() {
        let mut worst = 0.0f64;
        for (y, x) in atan2_arguments() {
            let (a, l) = (atan2(y, x), y.atan2(x));
            if l.is_nan() {
                assert!(a.is_nan(), "atan2({y}, {x})");
                continue;
            }
            worst = worst.max(ulps(a, l));
        }
        // fdlibm's atan2 is within an ulp of the exact value, glibc's correctly rounded.
        assert!(worst <= 1.0, "off by {worst} ulp");
    }

    #[cfg(target_arch = "x86_64")]
    #[test]
    fn four_atan2_lanes_are_the_scalar_ones_bit_for_bit() {
        use std::arch::x86_64::*;
        let Some(groups) = lane_groups::<(f64, f64), 4>(&atan2_arguments()) else {
            return;
        };
        for p in groups {
            let mut out = [0.0f64; 4];
            // SAFETY: AVX is available; four f64 each.
            unsafe {
                let y = _mm256_loadu_pd(p.map(|p| p.0).as_ptr());
                let x = _mm256_loadu_pd(p.map(|p| p.1).as_ptr());
                _mm256_storeu_pd(out.as_mut_ptr(), lanes4::atan2(y, x));
            }
            for i in 0..4 {
                let e = atan2(p[i].0, p[i].1);
                assert_eq!(
                    out[i].to_bits(),
                    e.to_bits(),
                    "atan2({}, {})",
                    p[i].0,
                    p[i].1
                );
            }
        }
    }

    #[cfg(target_arch = "x86_64")]
    #[test]
    fn four_lanes_are_the_scalar_ones_bit_for_bit() {
        use std::arch::x86_64::*;
        let Some(groups) = lane_groups::<f64, 4>(&arguments()) else {
            return;
        };
        for x in groups {
            let (mut s, mut c) = ([0.0f64; 4], [0.0f64; 4]);
            // SAFETY: AVX is available; four f64 each.
            unsafe {
                let (vs, vc) = lanes4::sin_cos(_mm256_loadu_pd(x.as_ptr()));
                _mm256_storeu_pd(s.as_mut_ptr(), vs);
                _mm256_storeu_pd(c.as_mut_ptr(), vc);
            }
            for i in 0..4 {
                let (es, ec) = sin_cos(x[i]);
                assert_eq!(s[i].to_bits(), es.to_bits(), "sin {}", x[i]);
                assert_eq!(c[i].to_bits(), ec.to_bits(), "cos {}", x[i]);
            }
        }
    }

    /// Eight-lane `sin_cos` and `atan2` kernels (on arrays of lanes) against the scalar
    /// functions, bit for bit.
    #[cfg(target_arch = "x86_64")]
    fn eight_lanes_match(
        sin_cos8: impl Fn([f64; 8]) -> ([f64; 8], [f64; 8]),
        atan2_8: impl Fn([f64; 8], [f64; 8]) -> [f64; 8],
    ) {
        let group = |c: &[f64]| std::array::from_fn(|i| c[i.min(c.len() - 1)]);
        for x in arguments().chunks(8).map(group) {
            let (s, c) = sin_cos8(x);
            for i in 0..8 {
                let (es, ec) = sin_cos(x[i]);
                assert_eq!(s[i].to_bits(), es.to_bits(), "sin {}", x[i]);
                assert_eq!(c[i].to_bits(), ec.to_bits(), "cos {}", x[i]);
            }
        }
        let pairs = atan2_arguments();
        for p in pairs.chunks(8) {
            let (y, x): ([f64; 8], [f64; 8]) = (
                std::array::from_fn(|i| p[i.min(p.len() - 1)].0),
                std::array::from_fn(|i| p[i.min(p.len() - 1)].1),
            );
            let out = atan2_8(y, x);
            for i in 0..8 {
                let e = atan2(y[i], x[i]);
                assert_eq!(out[i].to_bits(), e.to_bits(), "atan2({}, {})", y[i], x[i]);
            }
        }
    }

    /// The eight-lane (AVX-512) kernels against the scalar functions, where the CPU has
    /// AVX-512F.
    #[cfg(target_arch = "x86_64")]
    #[test]
    fn eight_lanes_are_the_scalar_ones_bit_for_bit() {
        use crate::math::f64_lanes::w8;
        if !crate::math::lanes::avx512_available() {
            eprintln!("no AVX-512F: the eight-lane kernels are not used on this CPU");
            return;
        }
        // SAFETY (both): AVX-512F is available.
        eight_lanes_match(
            |x| unsafe {
                let (s, c) = lanes8::sin_cos(w8::load(x));
                (w8::store(s), w8::store(c))
            },
            |y, x| unsafe { w8::store(lanes8::atan2(w8::load(y), w8::load(x))) },
        );
    }

    /// The eight-lane kernels in two AVX registers (`lanes4x2`) against the scalar
    /// functions, where the CPU has AVX.
    #[cfg(target_arch = "x86_64")]
    #[test]
    fn two_register_lanes_are_the_scalar_ones_bit_for_bit() {
        use crate::math::f64_lanes::w4x2;
        if !crate::math::lanes::avx_available() {
            eprintln!("no AVX: the two-register kernels are not used on this CPU");
            return;
        }
        // SAFETY (both): AVX is available.
        eight_lanes_match(
            |x| unsafe {
                let (s, c) = lanes4x2::sin_cos(w4x2::load(x));
                (w4x2::store(s), w4x2::store(c))
            },
            |y, x| unsafe { w4x2::store(lanes4x2::atan2(w4x2::load(y), w4x2::load(x))) },
        );
    }
}
