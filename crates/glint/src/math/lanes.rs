//! Helpers shared by the kernels that run eight renderer records in AVX lanes
//! (`shape::mesh_x8`, `material::bsdf::diffuse_x8`, `light::bounds`).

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
