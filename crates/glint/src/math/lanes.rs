//! Helpers shared by the kernels that run eight renderer records in AVX lanes
//! (`shape::mesh_x8`, `material::bsdf::diffuse_x8`, `light::bounds`).

/// Whether this CPU has AVX, which every kernel in lanes needs.
pub fn avx_available() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        // The macro caches the CPU's answer itself.
        std::arch::is_x86_feature_detected!("avx")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// Whether this CPU has AVX-512F, which the eight-lane f64 kernels
/// (`math::f64_lanes::w8`) need.
pub fn avx512_available() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::arch::is_x86_feature_detected!("avx512f")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// Whether the eight-lane kernels should run: AVX-512F on a CPU that also has AVX-512 IFMA,
/// which Intel's Skylake-SP and Cascade Lake lack. Those lower the core's clock for
/// 512-bit floating-point work for milliseconds after it (the AVX-512 "license" levels),
/// which a kernel called thousands of times a second would keep in force for the whole
/// render; Ice Lake and later Intel cores, and AMD's Zen 4 and 5, have IFMA and little or
/// no such penalty. (Measured on the AMD Zen 5 only.)
pub fn avx512_preferred() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        avx512_available() && std::arch::is_x86_feature_detected!("avx512ifma")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// The AVX vector whose lane k is the expression `$e` with `$k` bound to k, for k in 0..8:
/// `gather8!(|k| q[k].x)`. A macro rather than a function taking a closure, because the
/// compiler does not always inline closures called from `#[target_feature]` functions,
/// and a call per lane would cost more than the lanes save. It must be used inside a
/// function compiled with AVX enabled.
macro_rules! gather8 {
    (|$k:ident| $e:expr) => {
        std::arch::x86_64::_mm256_set_ps(
            { let $k: usize = 7; $e },
            { let $k: usize = 6; $e },
            { let $k: usize = 5; $e },
            { let $k: usize = 4; $e },
            { let $k: usize = 3; $e },
            { let $k: usize = 2; $e },
            { let $k: usize = 1; $e },
            { let $k: usize = 0; $e },
        )
    };
}

/// `[x, y, z]` as three [`gather8!`] vectors of the `Vec3` expression `$e`.
macro_rules! gather8_vec3 {
    (|$k:ident| $e:expr) => {
        [
            $crate::math::lanes::gather8!(|$k| $e.x),
            $crate::math::lanes::gather8!(|$k| $e.y),
            $crate::math::lanes::gather8!(|$k| $e.z),
        ]
    };
}

#[cfg(target_arch = "x86_64")]
pub(crate) use {gather8, gather8_vec3};

/// Eight f32 lanes of an AVX register: the operations the eight-lane kernels are written in,
/// each one IEEE operation per lane (no fused multiply–adds), so that a kernel that performs
/// the scalar code's operations in its order is bit-identical to it. Safe to call from
/// functions compiled with AVX enabled (`#[target_feature(enable = "avx")]`).
#[cfg(target_arch = "x86_64")]
pub(crate) mod f32x8 {
    use std::arch::x86_64::*;

    /// Three lanes vectors: x, y and z of eight `Vec3`s.
    pub type V3 = [__m256; 3];

    macro_rules! binary {
        ($($name:ident = $op:ident;)*) => {$(
            #[inline]
            #[target_feature(enable = "avx")]
            pub fn $name(a: __m256, b: __m256) -> __m256 {
                $op(a, b)
            }
        )*};
    }
    binary! {
        add = _mm256_add_ps;
        sub = _mm256_sub_ps;
        mul = _mm256_mul_ps;
        div = _mm256_div_ps;
        and = _mm256_and_ps;
        or = _mm256_or_ps;
        xor = _mm256_xor_ps;
        // `maxps`: the second operand where either is NaN (`x.max(0.0)` is `max(x, 0)`).
        max = _mm256_max_ps;
    }

    macro_rules! compare {
        ($($name:ident = $pred:ident;)*) => {$(
            #[inline]
            #[target_feature(enable = "avx")]
            pub fn $name(a: __m256, b: __m256) -> __m256 {
                _mm256_cmp_ps::<$pred>(a, b)
            }
        )*};
    }
    // The ordered comparisons are false where either side is NaN, as Rust's `<` is.
    compare! {
        lt = _CMP_LT_OQ;
        gt = _CMP_GT_OQ;
        le = _CMP_LE_OQ;
        ge = _CMP_GE_OQ;
        eq = _CMP_EQ_OQ;
        // !(a >= b): true for NaN, as a scalar `if a >= b { return }` falls through.
        not_ge = _CMP_NGE_UQ;
    }

    #[inline]
    #[target_feature(enable = "avx")]
    pub fn splat(x: f32) -> __m256 {
        _mm256_set1_ps(x)
    }
    #[inline]
    #[target_feature(enable = "avx")]
    pub fn sqrt(a: __m256) -> __m256 {
        _mm256_sqrt_ps(a)
    }
    #[inline]
    #[target_feature(enable = "avx")]
    pub fn abs(a: __m256) -> __m256 {
        _mm256_andnot_ps(splat(-0.0), a)
    }
    /// `!a & b`, bit by bit.
    #[inline]
    #[target_feature(enable = "avx")]
    pub fn andnot(a: __m256, b: __m256) -> __m256 {
        _mm256_andnot_ps(a, b)
    }
    /// Every bit flipped (a mask's complement).
    #[inline]
    #[target_feature(enable = "avx")]
    pub fn not(a: __m256) -> __m256 {
        _mm256_xor_ps(a, _mm256_castsi256_ps(_mm256_set1_epi32(-1)))
    }
    /// `mask ? a : b`, lane by lane.
    #[inline]
    #[target_feature(enable = "avx")]
    pub fn select(mask: __m256, a: __m256, b: __m256) -> __m256 {
        _mm256_blendv_ps(b, a, mask)
    }
    /// Bit k set where lane k's mask is.
    #[inline]
    #[target_feature(enable = "avx")]
    pub fn bits(m: __m256) -> u32 {
        _mm256_movemask_ps(m) as u32
    }
    /// The lanes as an array.
    #[inline]
    #[target_feature(enable = "avx")]
    pub fn store(a: __m256) -> [f32; 8] {
        let mut out = [0.0f32; 8];
        // SAFETY: `out` holds eight f32.
        unsafe { _mm256_storeu_ps(out.as_mut_ptr(), a) };
        out
    }
    /// glam's `Vec3::dot`: (x·x′ + y·y′) + z·z′.
    #[inline]
    #[target_feature(enable = "avx")]
    pub fn dot(a: V3, b: V3) -> __m256 {
        add(add(mul(a[0], b[0]), mul(a[1], b[1])), mul(a[2], b[2]))
    }
    /// glam's `Vec3::cross`, its operands in its order.
    #[inline]
    #[target_feature(enable = "avx")]
    pub fn cross(a: V3, b: V3) -> V3 {
        [
            sub(mul(a[1], b[2]), mul(b[1], a[2])),
            sub(mul(a[2], b[0]), mul(b[2], a[0])),
            sub(mul(a[0], b[1]), mul(b[0], a[1])),
        ]
    }
    #[inline]
    #[target_feature(enable = "avx")]
    pub fn vsub(a: V3, b: V3) -> V3 {
        [sub(a[0], b[0]), sub(a[1], b[1]), sub(a[2], b[2])]
    }
    /// f32 · Vec3 and Vec3 · f32 (the same products: IEEE multiplication commutes).
    #[inline]
    #[target_feature(enable = "avx")]
    pub fn scale(s: __m256, a: V3) -> V3 {
        [mul(s, a[0]), mul(s, a[1]), mul(s, a[2])]
    }
}
