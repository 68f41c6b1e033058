//! The lane operations that the f64 kernels (`math::trig`'s sine, cosine and atan2, the
//! spherical-triangle light sampler in `light::triangle_lanes`) are written in, for two
//! widths: [`w4`], four f64 lanes in AVX registers (with four f32 lanes in SSE ones), and
//! [`w8`], eight f64 lanes in AVX-512 registers (with eight f32 lanes in AVX ones). Each
//! kernel is written once, as a macro body over these names, and expanded in both
//! modules, so the two widths perform the same IEEE operations in the same order (no
//! fused multiply–adds) and their lanes are bit-identical to the scalar code and to each
//! other.
//!
//! Every operation is a safe `#[target_feature]` function, `#[inline]` like the
//! intrinsics themselves, so inside a kernel compiled with the same feature it becomes
//! the single instruction it wraps. Comparisons give a mask (`M64`, `M32`): a vector of
//! all-ones lanes for AVX, a `__mmask8` for AVX-512.

/// Defines the width-independent helpers on top of a module's primitive operations.
macro_rules! derived_ops {
    ($feature:literal) => {
        /// `f64::clamp`: `if x < lo { lo }`, then `if x > hi { hi }`; NaN and −0 pass.
        #[inline]
        #[target_feature(enable = $feature)]
        pub fn clamp(x: F64, lo: f64, hi: f64) -> F64 {
            let x = select(lt(x, splat(lo)), splat(lo), x);
            select(gt(x, splat(hi)), splat(hi), x)
        }
        #[inline]
        #[target_feature(enable = $feature)]
        pub fn neg(a: F64) -> F64 {
            negate_where(all(), a)
        }
        #[inline]
        #[target_feature(enable = $feature)]
        pub fn dot(a: V3, b: V3) -> F64 {
            add(add(mul(a[0], b[0]), mul(a[1], b[1])), mul(a[2], b[2]))
        }
        #[inline]
        #[target_feature(enable = $feature)]
        pub fn cross(a: V3, b: V3) -> V3 {
            [
                sub(mul(a[1], b[2]), mul(b[1], a[2])),
                sub(mul(a[2], b[0]), mul(b[2], a[0])),
                sub(mul(a[0], b[1]), mul(b[0], a[1])),
            ]
        }
        #[inline]
        #[target_feature(enable = $feature)]
        pub fn vsub(a: V3, b: V3) -> V3 {
            [sub(a[0], b[0]), sub(a[1], b[1]), sub(a[2], b[2])]
        }
        #[inline]
        #[target_feature(enable = $feature)]
        pub fn vadd(a: V3, b: V3) -> V3 {
            [add(a[0], b[0]), add(a[1], b[1]), add(a[2], b[2])]
        }
        /// `s * a` (the scalar on the left, as `f64 * DVec3`).
        #[inline]
        #[target_feature(enable = $feature)]
        pub fn scale(s: F64, a: V3) -> V3 {
            [mul(s, a[0]), mul(s, a[1]), mul(s, a[2])]
        }
        /// `a * s` (the scalar on the right, as `DVec3 * f64`).
        #[inline]
        #[target_feature(enable = $feature)]
        pub fn scale_r(a: V3, s: F64) -> V3 {
            [mul(a[0], s), mul(a[1], s), mul(a[2], s)]
        }
        /// `DVec3::length_recip`: 1/√(a·a).
        #[inline]
        #[target_feature(enable = $feature)]
        pub fn length_recip(a: V3) -> F64 {
            div(splat(1.0), sqrt(dot(a, a)))
        }
        /// `DVec3::normalize_or_zero`: a·(1/|a|) where 1/|a| is finite and positive, else 0.
        #[inline]
        #[target_feature(enable = $feature)]
        pub fn normalize_or_zero(a: V3) -> V3 {
            let rcp = length_recip(a);
            let ok = and(lt(abs(rcp), splat(f64::INFINITY)), gt(rcp, splat(0.0)));
            let n = scale_r(a, rcp);
            [
                zero_unless(n[0], ok),
                zero_unless(n[1], ok),
                zero_unless(n[2], ok),
            ]
        }
    };
}

/// The f32 lane operations on eight lanes in an AVX register (`F32`, `M32`), for the
/// modules whose f32 half is eight wide ([`w8`], [`w4x2`]), compiled with `$feature`.
macro_rules! avx_f32_ops {
    ($feature:literal) => {
        #[inline]
        #[target_feature(enable = $feature)]
        pub fn fstore(a: F32) -> [f32; N] {
            let mut out = [0.0; N];
            // SAFETY: `out` holds N f32.
            unsafe { _mm256_storeu_ps(out.as_mut_ptr(), a) };
            out
        }
        #[inline]
        #[target_feature(enable = $feature)]
        pub fn fs(x: f32) -> F32 {
            _mm256_set1_ps(x)
        }
        #[inline]
        #[target_feature(enable = $feature)]
        pub fn fadd(a: F32, b: F32) -> F32 {
            _mm256_add_ps(a, b)
        }
        #[inline]
        #[target_feature(enable = $feature)]
        pub fn fsub(a: F32, b: F32) -> F32 {
            _mm256_sub_ps(a, b)
        }
        #[inline]
        #[target_feature(enable = $feature)]
        pub fn fmul(a: F32, b: F32) -> F32 {
            _mm256_mul_ps(a, b)
        }
        #[inline]
        #[target_feature(enable = $feature)]
        pub fn fdiv(a: F32, b: F32) -> F32 {
            _mm256_div_ps(a, b)
        }
        #[inline]
        #[target_feature(enable = $feature)]
        pub fn fsqrt(a: F32) -> F32 {
            _mm256_sqrt_ps(a)
        }
        /// `b` where either is NaN, as `maxps`.
        #[inline]
        #[target_feature(enable = $feature)]
        pub fn fmax(a: F32, b: F32) -> F32 {
            _mm256_max_ps(a, b)
        }
        /// `b` where either is NaN, as `minps`.
        #[inline]
        #[target_feature(enable = $feature)]
        pub fn fmin(a: F32, b: F32) -> F32 {
            _mm256_min_ps(a, b)
        }
        #[inline]
        #[target_feature(enable = $feature)]
        pub fn feq(a: F32, b: F32) -> M32 {
            _mm256_cmp_ps::<_CMP_EQ_OQ>(a, b)
        }
        #[inline]
        #[target_feature(enable = $feature)]
        pub fn fle(a: F32, b: F32) -> M32 {
            _mm256_cmp_ps::<_CMP_LE_OS>(a, b)
        }
        #[inline]
        #[target_feature(enable = $feature)]
        pub fn fand(a: M32, b: M32) -> M32 {
            _mm256_and_ps(a, b)
        }
        /// `m ? a : b`
        #[inline]
        #[target_feature(enable = $feature)]
        pub fn fselect(m: M32, a: F32, b: F32) -> F32 {
            _mm256_blendv_ps(b, a, m)
        }
        /// `m ? a : 0`
        #[inline]
        #[target_feature(enable = $feature)]
        pub fn fzero_unless(a: F32, m: M32) -> F32 {
            _mm256_and_ps(a, m)
        }
        /// |a|: the sign bit cleared.
        #[inline]
        #[target_feature(enable = $feature)]
        pub fn fabs(a: F32) -> F32 {
            _mm256_andnot_ps(_mm256_set1_ps(-0.0), a)
        }
    };
}

/// Four f64 lanes (AVX), four f32 lanes (SSE); masks are vectors of all-ones lanes.
#[cfg(target_arch = "x86_64")]
pub(crate) mod w4 {
    use std::arch::x86_64::*;

    pub const N: usize = 4;
    pub type F64 = __m256d;
    pub type M64 = __m256d;
    pub type F32 = __m128;
    pub type M32 = __m128;
    /// x, y and z of N vectors.
    pub type V3 = [F64; 3];

    /// Lane i of the result is `f(i)`: built in registers, not stored lane by lane and
    /// loaded back (a wide load of narrow stores waits for them to reach the cache).
    #[inline]
    #[target_feature(enable = "avx")]
    pub fn gather(f: impl Fn(usize) -> f64) -> F64 {
        _mm256_set_pd(f(3), f(2), f(1), f(0))
    }
    /// Lane i of the result is `f(i)`, in f32 (as [`gather`]).
    #[inline]
    #[target_feature(enable = "avx")]
    pub fn fgather(f: impl Fn(usize) -> f32) -> F32 {
        _mm_set_ps(f(3), f(2), f(1), f(0))
    }
    #[inline]
    #[target_feature(enable = "avx")]
    pub fn load(x: [f64; N]) -> F64 {
        // SAFETY: N f64 are read.
        unsafe { _mm256_loadu_pd(x.as_ptr()) }
    }
    #[inline]
    #[target_feature(enable = "avx")]
    pub fn store(a: F64) -> [f64; N] {
        let mut out = [0.0; N];
        // SAFETY: `out` holds N f64.
        unsafe { _mm256_storeu_pd(out.as_mut_ptr(), a) };
        out
    }
    #[inline]
    #[target_feature(enable = "avx")]
    pub fn splat(x: f64) -> F64 {
        _mm256_set1_pd(x)
    }
    #[inline]
    #[target_feature(enable = "avx")]
    pub fn add(a: F64, b: F64) -> F64 {
        _mm256_add_pd(a, b)
    }
    #[inline]
    #[target_feature(enable = "avx")]
    pub fn sub(a: F64, b: F64) -> F64 {
        _mm256_sub_pd(a, b)
    }
    #[inline]
    #[target_feature(enable = "avx")]
    pub fn mul(a: F64, b: F64) -> F64 {
        _mm256_mul_pd(a, b)
    }
    #[inline]
    #[target_feature(enable = "avx")]
    pub fn div(a: F64, b: F64) -> F64 {
        _mm256_div_pd(a, b)
    }
    #[inline]
    #[target_feature(enable = "avx")]
    pub fn sqrt(a: F64) -> F64 {
        _mm256_sqrt_pd(a)
    }
    /// `maxpd`: `b` where either is NaN.
    #[inline]
    #[target_feature(enable = "avx")]
    pub fn max(a: F64, b: F64) -> F64 {
        _mm256_max_pd(a, b)
    }
    #[inline]
    #[target_feature(enable = "avx")]
    pub fn abs(a: F64) -> F64 {
        _mm256_andnot_pd(_mm256_set1_pd(-0.0), a)
    }
    #[inline]
    #[target_feature(enable = "avx")]
    pub fn round_ties_even(a: F64) -> F64 {
        _mm256_round_pd::<{ _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC }>(a)
    }
    #[inline]
    #[target_feature(enable = "avx")]
    pub fn floor(a: F64) -> F64 {
        _mm256_floor_pd(a)
    }
    #[inline]
    #[target_feature(enable = "avx")]
    pub fn lt(a: F64, b: F64) -> M64 {
        _mm256_cmp_pd::<_CMP_LT_OQ>(a, b)
    }
    #[inline]
    #[target_feature(enable = "avx")]
    pub fn gt(a: F64, b: F64) -> M64 {
        _mm256_cmp_pd::<_CMP_GT_OQ>(a, b)
    }
    #[inline]
    #[target_feature(enable = "avx")]
    pub fn le(a: F64, b: F64) -> M64 {
        _mm256_cmp_pd::<_CMP_LE_OQ>(a, b)
    }
    #[inline]
    #[target_feature(enable = "avx")]
    pub fn ge(a: F64, b: F64) -> M64 {
        _mm256_cmp_pd::<_CMP_GE_OQ>(a, b)
    }
    #[inline]
    #[target_feature(enable = "avx")]
    pub fn eq(a: F64, b: F64) -> M64 {
        _mm256_cmp_pd::<_CMP_EQ_OQ>(a, b)
    }
    /// `!(a <= b)`, true where either is NaN.
    #[inline]
    #[target_feature(enable = "avx")]
    pub fn not_le(a: F64, b: F64) -> M64 {
        _mm256_cmp_pd::<_CMP_NLE_UQ>(a, b)
    }
    #[inline]
    #[target_feature(enable = "avx")]
    pub fn is_nan(a: F64) -> M64 {
        _mm256_cmp_pd::<_CMP_UNORD_Q>(a, a)
    }
    #[inline]
    #[target_feature(enable = "avx")]
    pub fn or(a: M64, b: M64) -> M64 {
        _mm256_or_pd(a, b)
    }
    #[inline]
    #[target_feature(enable = "avx")]
    pub fn and(a: M64, b: M64) -> M64 {
        _mm256_and_pd(a, b)
    }
    #[inline]
    #[target_feature(enable = "avx")]
    pub fn all() -> M64 {
        _mm256_castsi256_pd(_mm256_set1_epi64x(-1))
    }
    /// `m ? a : b`
    #[inline]
    #[target_feature(enable = "avx")]
    pub fn select(m: M64, a: F64, b: F64) -> F64 {
        _mm256_blendv_pd(b, a, m)
    }
    /// `m ? a : 0`
    #[inline]
    #[target_feature(enable = "avx")]
    pub fn zero_unless(a: F64, m: M64) -> F64 {
        _mm256_and_pd(a, m)
    }
    /// `m ? −a : a` (the sign bit flipped)
    #[inline]
    #[target_feature(enable = "avx")]
    pub fn negate_where(m: M64, a: F64) -> F64 {
        _mm256_xor_pd(a, _mm256_and_pd(m, _mm256_set1_pd(-0.0)))
    }
    /// Bit i set where lane i of `m` is.
    #[inline]
    #[target_feature(enable = "avx")]
    pub fn bits(m: M64) -> u32 {
        _mm256_movemask_pd(m) as u32
    }
    #[inline]
    #[target_feature(enable = "avx")]
    pub fn to_f32(a: F64) -> F32 {
        _mm256_cvtpd_ps(a)
    }
    #[inline]
    #[target_feature(enable = "avx")]
    pub fn to_f64(a: F32) -> F64 {
        _mm256_cvtps_pd(a)
    }

    #[inline]
    #[target_feature(enable = "avx")]
    pub fn fstore(a: F32) -> [f32; N] {
        let mut out = [0.0; N];
        // SAFETY: `out` holds N f32.
        unsafe { _mm_storeu_ps(out.as_mut_ptr(), a) };
        out
    }
    #[inline]
    #[target_feature(enable = "avx")]
    pub fn fs(x: f32) -> F32 {
        _mm_set1_ps(x)
    }
    #[inline]
    #[target_feature(enable = "avx")]
    pub fn fadd(a: F32, b: F32) -> F32 {
        _mm_add_ps(a, b)
    }
    #[inline]
    #[target_feature(enable = "avx")]
    pub fn fsub(a: F32, b: F32) -> F32 {
        _mm_sub_ps(a, b)
    }
    #[inline]
    #[target_feature(enable = "avx")]
    pub fn fmul(a: F32, b: F32) -> F32 {
        _mm_mul_ps(a, b)
    }
    #[inline]
    #[target_feature(enable = "avx")]
    pub fn fdiv(a: F32, b: F32) -> F32 {
        _mm_div_ps(a, b)
    }
    #[inline]
    #[target_feature(enable = "avx")]
    pub fn fsqrt(a: F32) -> F32 {
        _mm_sqrt_ps(a)
    }
    /// `maxps`: `b` where either is NaN (Rust's `f32::max(a, b)` for a NaN `a`).
    #[inline]
    #[target_feature(enable = "avx")]
    pub fn fmax(a: F32, b: F32) -> F32 {
        _mm_max_ps(a, b)
    }
    /// `minps`: `b` where either is NaN.
    #[inline]
    #[target_feature(enable = "avx")]
    pub fn fmin(a: F32, b: F32) -> F32 {
        _mm_min_ps(a, b)
    }
    #[inline]
    #[target_feature(enable = "avx")]
    pub fn feq(a: F32, b: F32) -> M32 {
        _mm_cmpeq_ps(a, b)
    }
    #[inline]
    #[target_feature(enable = "avx")]
    pub fn fle(a: F32, b: F32) -> M32 {
        _mm_cmple_ps(a, b)
    }
    #[inline]
    #[target_feature(enable = "avx")]
    pub fn fand(a: M32, b: M32) -> M32 {
        _mm_and_ps(a, b)
    }
    /// `m ? a : b`
    #[inline]
    #[target_feature(enable = "avx")]
    pub fn fselect(m: M32, a: F32, b: F32) -> F32 {
        _mm_blendv_ps(b, a, m)
    }
    /// `m ? a : 0`
    #[inline]
    #[target_feature(enable = "avx")]
    pub fn fzero_unless(a: F32, m: M32) -> F32 {
        _mm_and_ps(a, m)
    }
    /// |a|: the sign bit cleared.
    #[inline]
    #[target_feature(enable = "avx")]
    pub fn fabs(a: F32) -> F32 {
        _mm_andnot_ps(_mm_set1_ps(-0.0), a)
    }

    derived_ops!("avx");
}

/// Eight f64 lanes (AVX-512F), eight f32 lanes (AVX); f64 masks are `__mmask8`.
#[cfg(target_arch = "x86_64")]
pub(crate) mod w8 {
    use std::arch::x86_64::*;

    pub const N: usize = 8;
    pub type F64 = __m512d;
    pub type M64 = __mmask8;
    pub type F32 = __m256;
    pub type M32 = __m256;
    /// x, y and z of N vectors.
    pub type V3 = [F64; 3];

    /// Lane i of the result is `f(i)`: built in registers, not stored lane by lane and
    /// loaded back (a wide load of narrow stores waits for them to reach the cache).
    #[inline]
    #[target_feature(enable = "avx512f")]
    pub fn gather(f: impl Fn(usize) -> f64) -> F64 {
        _mm512_set_pd(f(7), f(6), f(5), f(4), f(3), f(2), f(1), f(0))
    }
    /// Lane i of the result is `f(i)`, in f32 (as [`gather`]).
    #[inline]
    #[target_feature(enable = "avx512f")]
    pub fn fgather(f: impl Fn(usize) -> f32) -> F32 {
        _mm256_set_ps(f(7), f(6), f(5), f(4), f(3), f(2), f(1), f(0))
    }
    #[inline]
    #[target_feature(enable = "avx512f")]
    pub fn load(x: [f64; N]) -> F64 {
        // SAFETY: N f64 are read.
        unsafe { _mm512_loadu_pd(x.as_ptr()) }
    }
    #[inline]
    #[target_feature(enable = "avx512f")]
    pub fn store(a: F64) -> [f64; N] {
        let mut out = [0.0; N];
        // SAFETY: `out` holds N f64.
        unsafe { _mm512_storeu_pd(out.as_mut_ptr(), a) };
        out
    }
    #[inline]
    #[target_feature(enable = "avx512f")]
    pub fn splat(x: f64) -> F64 {
        _mm512_set1_pd(x)
    }
    #[inline]
    #[target_feature(enable = "avx512f")]
    pub fn add(a: F64, b: F64) -> F64 {
        _mm512_add_pd(a, b)
    }
    #[inline]
    #[target_feature(enable = "avx512f")]
    pub fn sub(a: F64, b: F64) -> F64 {
        _mm512_sub_pd(a, b)
    }
    #[inline]
    #[target_feature(enable = "avx512f")]
    pub fn mul(a: F64, b: F64) -> F64 {
        _mm512_mul_pd(a, b)
    }
    #[inline]
    #[target_feature(enable = "avx512f")]
    pub fn div(a: F64, b: F64) -> F64 {
        _mm512_div_pd(a, b)
    }
    #[inline]
    #[target_feature(enable = "avx512f")]
    pub fn sqrt(a: F64) -> F64 {
        _mm512_sqrt_pd(a)
    }
    /// `b` where either is NaN, as `maxpd`.
    #[inline]
    #[target_feature(enable = "avx512f")]
    pub fn max(a: F64, b: F64) -> F64 {
        _mm512_max_pd(a, b)
    }
    #[inline]
    #[target_feature(enable = "avx512f")]
    pub fn abs(a: F64) -> F64 {
        _mm512_abs_pd(a)
    }
    #[inline]
    #[target_feature(enable = "avx512f")]
    pub fn round_ties_even(a: F64) -> F64 {
        _mm512_roundscale_pd::<{ _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC }>(a)
    }
    #[inline]
    #[target_feature(enable = "avx512f")]
    pub fn floor(a: F64) -> F64 {
        _mm512_roundscale_pd::<{ _MM_FROUND_TO_NEG_INF | _MM_FROUND_NO_EXC }>(a)
    }
    #[inline]
    #[target_feature(enable = "avx512f")]
    pub fn lt(a: F64, b: F64) -> M64 {
        _mm512_cmp_pd_mask::<_CMP_LT_OQ>(a, b)
    }
    #[inline]
    #[target_feature(enable = "avx512f")]
    pub fn gt(a: F64, b: F64) -> M64 {
        _mm512_cmp_pd_mask::<_CMP_GT_OQ>(a, b)
    }
    #[inline]
    #[target_feature(enable = "avx512f")]
    pub fn le(a: F64, b: F64) -> M64 {
        _mm512_cmp_pd_mask::<_CMP_LE_OQ>(a, b)
    }
    #[inline]
    #[target_feature(enable = "avx512f")]
    pub fn ge(a: F64, b: F64) -> M64 {
        _mm512_cmp_pd_mask::<_CMP_GE_OQ>(a, b)
    }
    #[inline]
    #[target_feature(enable = "avx512f")]
    pub fn eq(a: F64, b: F64) -> M64 {
        _mm512_cmp_pd_mask::<_CMP_EQ_OQ>(a, b)
    }
    /// `!(a <= b)`, true where either is NaN.
    #[inline]
    #[target_feature(enable = "avx512f")]
    pub fn not_le(a: F64, b: F64) -> M64 {
        _mm512_cmp_pd_mask::<_CMP_NLE_UQ>(a, b)
    }
    #[inline]
    #[target_feature(enable = "avx512f")]
    pub fn is_nan(a: F64) -> M64 {
        _mm512_cmp_pd_mask::<_CMP_UNORD_Q>(a, a)
    }
    #[inline]
    #[target_feature(enable = "avx512f")]
    pub fn or(a: M64, b: M64) -> M64 {
        a | b
    }
    #[inline]
    #[target_feature(enable = "avx512f")]
    pub fn and(a: M64, b: M64) -> M64 {
        a & b
    }
    #[inline]
    #[target_feature(enable = "avx512f")]
    pub fn all() -> M64 {
        0xff
    }
    /// `m ? a : b`
    #[inline]
    #[target_feature(enable = "avx512f")]
    pub fn select(m: M64, a: F64, b: F64) -> F64 {
        _mm512_mask_blend_pd(m, b, a)
    }
    /// `m ? a : 0`
    #[inline]
    #[target_feature(enable = "avx512f")]
    pub fn zero_unless(a: F64, m: M64) -> F64 {
        _mm512_maskz_mov_pd(m, a)
    }
    /// `m ? −a : a` (the sign bit flipped)
    #[inline]
    #[target_feature(enable = "avx512f")]
    pub fn negate_where(m: M64, a: F64) -> F64 {
        let sign = _mm512_castpd_si512(_mm512_set1_pd(-0.0));
        let a = _mm512_castpd_si512(a);
        _mm512_castsi512_pd(_mm512_mask_xor_epi64(a, m, a, sign))
    }
    /// Bit i set where lane i of `m` is.
    #[inline]
    #[target_feature(enable = "avx512f")]
    pub fn bits(m: M64) -> u32 {
        m as u32
    }
    #[inline]
    #[target_feature(enable = "avx512f")]
    pub fn to_f32(a: F64) -> F32 {
        _mm512_cvtpd_ps(a)
    }
    #[inline]
    #[target_feature(enable = "avx512f")]
    pub fn to_f64(a: F32) -> F64 {
        _mm512_cvtps_pd(a)
    }

    avx_f32_ops!("avx512f");
    derived_ops!("avx512f");
}

/// Eight f64 lanes as two AVX registers, eight f32 lanes in one (AVX): for CPUs without
/// AVX-512, where the kernels' chains of divisions, square roots and polynomials are
/// latency-bound, two independent halves interleaved keep the divider and the multipliers
/// busier than four lanes at a time. The operations are [`w4`]'s, applied to each half.
#[cfg(target_arch = "x86_64")]
pub(crate) mod w4x2 {
    use std::arch::x86_64::*;

    pub const N: usize = 8;
    pub type F64 = [__m256d; 2];
    pub type M64 = [__m256d; 2];
    pub type F32 = __m256;
    pub type M32 = __m256;
    /// x, y and z of N vectors.
    pub type V3 = [F64; 3];

    /// A lane-wise operation of one or two operands, on both halves.
    macro_rules! halves {
        ($name:ident, $intr:expr) => {
            #[inline]
            #[target_feature(enable = "avx")]
            pub fn $name(a: F64, b: F64) -> F64 {
                [$intr(a[0], b[0]), $intr(a[1], b[1])]
            }
        };
        ($name:ident, $intr:expr, unary) => {
            #[inline]
            #[target_feature(enable = "avx")]
            pub fn $name(a: F64) -> F64 {
                [$intr(a[0]), $intr(a[1])]
            }
        };
    }

    /// Lane i of the result is `f(i)`: built in registers (see [`super::w4::gather`]).
    #[inline]
    #[target_feature(enable = "avx")]
    pub fn gather(f: impl Fn(usize) -> f64) -> F64 {
        [
            _mm256_set_pd(f(3), f(2), f(1), f(0)),
            _mm256_set_pd(f(7), f(6), f(5), f(4)),
        ]
    }
    /// Lane i of the result is `f(i)`, in f32 (as [`gather`]).
    #[inline]
    #[target_feature(enable = "avx")]
    pub fn fgather(f: impl Fn(usize) -> f32) -> F32 {
        _mm256_set_ps(f(7), f(6), f(5), f(4), f(3), f(2), f(1), f(0))
    }
    #[inline]
    #[target_feature(enable = "avx")]
    pub fn load(x: [f64; N]) -> F64 {
        // SAFETY: N f64 are read.
        unsafe {
            [
                _mm256_loadu_pd(x.as_ptr()),
                _mm256_loadu_pd(x.as_ptr().add(4)),
            ]
        }
    }
    #[inline]
    #[target_feature(enable = "avx")]
    pub fn store(a: F64) -> [f64; N] {
        let mut out = [0.0; N];
        // SAFETY: `out` holds N f64.
        unsafe {
            _mm256_storeu_pd(out.as_mut_ptr(), a[0]);
            _mm256_storeu_pd(out.as_mut_ptr().add(4), a[1]);
        }
        out
    }
    #[inline]
    #[target_feature(enable = "avx")]
    pub fn splat(x: f64) -> F64 {
        [_mm256_set1_pd(x); 2]
    }
    halves!(add, _mm256_add_pd);
    halves!(sub, _mm256_sub_pd);
    halves!(mul, _mm256_mul_pd);
    halves!(div, _mm256_div_pd);
    halves!(sqrt, _mm256_sqrt_pd, unary);
    // `b` where either is NaN, as `maxpd`.
    halves!(max, _mm256_max_pd);
    halves!(abs, |a| _mm256_andnot_pd(_mm256_set1_pd(-0.0), a), unary);
    halves!(
        round_ties_even,
        _mm256_round_pd::<{ _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC }>,
        unary
    );
    halves!(floor, _mm256_floor_pd, unary);
    halves!(lt, _mm256_cmp_pd::<_CMP_LT_OQ>);
    halves!(gt, _mm256_cmp_pd::<_CMP_GT_OQ>);
    halves!(le, _mm256_cmp_pd::<_CMP_LE_OQ>);
    halves!(ge, _mm256_cmp_pd::<_CMP_GE_OQ>);
    halves!(eq, _mm256_cmp_pd::<_CMP_EQ_OQ>);
    // `!(a <= b)`, true where either is NaN.
    halves!(not_le, _mm256_cmp_pd::<_CMP_NLE_UQ>);
    halves!(is_nan, |a| _mm256_cmp_pd::<_CMP_UNORD_Q>(a, a), unary);
    halves!(or, _mm256_or_pd);
    halves!(and, _mm256_and_pd);
    #[inline]
    #[target_feature(enable = "avx")]
    pub fn all() -> M64 {
        [_mm256_castsi256_pd(_mm256_set1_epi64x(-1)); 2]
    }
    /// `m ? a : b`
    #[inline]
    #[target_feature(enable = "avx")]
    pub fn select(m: M64, a: F64, b: F64) -> F64 {
        [
            _mm256_blendv_pd(b[0], a[0], m[0]),
            _mm256_blendv_pd(b[1], a[1], m[1]),
        ]
    }
    /// `m ? a : 0`
    #[inline]
    #[target_feature(enable = "avx")]
    pub fn zero_unless(a: F64, m: M64) -> F64 {
        and(a, m)
    }
    /// `m ? −a : a` (the sign bit flipped)
    #[inline]
    #[target_feature(enable = "avx")]
    pub fn negate_where(m: M64, a: F64) -> F64 {
        let flip = |m, a| _mm256_xor_pd(a, _mm256_and_pd(m, _mm256_set1_pd(-0.0)));
        [flip(m[0], a[0]), flip(m[1], a[1])]
    }
    /// Bit i set where lane i of `m` is.
    #[inline]
    #[target_feature(enable = "avx")]
    pub fn bits(m: M64) -> u32 {
        _mm256_movemask_pd(m[0]) as u32 | (_mm256_movemask_pd(m[1]) as u32) << 4
    }
    #[inline]
    #[target_feature(enable = "avx")]
    pub fn to_f32(a: F64) -> F32 {
        _mm256_insertf128_ps::<1>(
            _mm256_castps128_ps256(_mm256_cvtpd_ps(a[0])),
            _mm256_cvtpd_ps(a[1]),
        )
    }
    #[inline]
    #[target_feature(enable = "avx")]
    pub fn to_f64(a: F32) -> F64 {
        [
            _mm256_cvtps_pd(_mm256_castps256_ps128(a)),
            _mm256_cvtps_pd(_mm256_extractf128_ps::<1>(a)),
        ]
    }

    avx_f32_ops!("avx");
    derived_ops!("avx");
}
