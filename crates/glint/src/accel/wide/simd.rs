//! The wide ray–box slab test of one node's [`WIDTH`] children (Kay and Kajiya 1986; Williams et
//! al. 2005 for the sign trick), as AVX intrinsics (all eight at once), SSE intrinsics (two
//! groups of four) and a portable scalar loop, all performing exactly the same IEEE
//! operations in the same order, so they give bit-identical masks and distances.
//!
//! The far distance of each slab is enlarged (pbrt-v4 §6.8.2 multiplies it by `1 + 2γ(3)`) so
//! rounding cannot make a grazing ray miss. Here the enlargement is folded into a second
//! reciprocal direction, `inv_far = 1/d · (1 + 2γ(4))`, computed once per ray: rounding that
//! product costs one more `u = 2⁻²⁴` of relative error, and the margin `2γ(4) ≈ 8u` still
//! covers the `γ(3)` error of each of the near and far distances plus it (`6u + u`). A slab distance is NaN only for `0 · ∞` (a ray lying in a
//! slab plane with a zero direction component); `max(tn, t0)` / `min(tf, t1)` are written so
//! that a NaN leaves the interval unchanged, exactly as `maxps`/`minps` return their second
//! operand when the first is NaN.

use super::tri4::{gather_scalar, intersect4_scalar, Tri4, Tri4i, Vertices};
use super::{WideNode, WIDTH};
use crate::geometry::Ray;
use crate::math::gamma;
use crate::shape::triangle::{TriangleHit, WatertightRay};

/// Which box-test implementation traversal uses.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Kernel {
    /// Portable scalar code (always compiled, always available).
    #[default]
    Scalar,
    /// SSE (`std::arch::x86_64`, part of the x86_64 baseline).
    Sse,
    /// AVX (`std::arch::x86_64`), selected at run time by `is_x86_feature_detected!`: the
    /// traversal loop is compiled a second time with AVX enabled.
    Avx,
}

impl Kernel {
    /// The fastest kernel this CPU supports.
    pub fn detect() -> Kernel {
        if Kernel::Avx.available() {
            Kernel::Avx
        } else if Kernel::Sse.available() {
            Kernel::Sse
        } else {
            Kernel::Scalar
        }
    }

    pub fn available(self) -> bool {
        match self {
            Kernel::Scalar => true,
            Kernel::Sse => {
                #[cfg(target_arch = "x86_64")]
                {
                    std::arch::is_x86_feature_detected!("sse2")
                }
                #[cfg(not(target_arch = "x86_64"))]
                {
                    false
                }
            }
            Kernel::Avx => {
                #[cfg(target_arch = "x86_64")]
                {
                    std::arch::is_x86_feature_detected!("avx")
                }
                #[cfg(not(target_arch = "x86_64"))]
                {
                    false
                }
            }
        }
    }
}

/// A ray prepared for slab tests: origin, reciprocal direction, and for each axis which of
/// the node's SoA rows (`min` = `axis`, `max` = `3 + axis`) is the near and the far plane.
#[derive(Clone, Copy, Debug)]
pub struct RayBoxes {
    pub o: [f32; 3],
    pub inv_d: [f32; 3],
    /// `inv_d` times the far-distance enlargement.
    pub inv_far: [f32; 3],
    pub near: [usize; 3],
    pub far: [usize; 3],
    /// Whether the direction is negative on each axis.
    pub neg: [bool; 3],
}

/// The far-distance enlargement `1 + 2γ(4)` (constant-folded).
#[inline(always)]
pub(super) fn scale() -> f32 {
    1.0 + 2.0 * gamma(4)
}

impl RayBoxes {
    #[inline(always)]
    pub fn new(ray: &Ray) -> RayBoxes {
        // 1/±0 = ±∞: axis-parallel rays need no special case beyond the NaN handling.
        let inv_d = ray.d.recip().to_array();
        let neg = [inv_d[0] < 0.0, inv_d[1] < 0.0, inv_d[2] < 0.0];
        let mut near = [0; 3];
        let mut far = [0; 3];
        for k in 0..3 {
            (near[k], far[k]) = if neg[k] { (3 + k, k) } else { (k, 3 + k) };
        }
        RayBoxes {
            o: ray.o.to_array(),
            inv_d,
            // Written out: `[f32; 3]::map` is sometimes left uninlined.
            inv_far: [inv_d[0] * scale(), inv_d[1] * scale(), inv_d[2] * scale()],
            near,
            far,
            neg,
        }
    }
}

/// Slab-tests the four child boxes of `n` against `[0, t_max]`: returns the mask of children
/// hit (bit i for child i) and each child's entry distance (meaningful where hit).
#[inline(always)]
pub fn test_scalar(r: &RayBoxes, n: &WideNode, t_max: f32) -> (u32, [f32; WIDTH]) {
    let mut mask = 0;
    let mut t_near = [0.0; WIDTH];
    #[allow(clippy::needless_range_loop)] // `i` is a SIMD lane of every row
    for i in 0..WIDTH {
        let mut t0 = 0.0f32;
        let mut t1 = t_max;
        for k in 0..3 {
            let tn = (n.b[r.near[k]][i] - r.o[k]) * r.inv_d[k];
            let tf = (n.b[r.far[k]][i] - r.o[k]) * r.inv_far[k];
            t0 = if tn > t0 { tn } else { t0 };
            t1 = if tf < t1 { tf } else { t1 };
        }
        if t0 <= t1 {
            mask |= 1 << i;
        }
        t_near[i] = t0;
    }
    (mask, t_near)
}

/// The SSE version of [`test_scalar`].
#[cfg(target_arch = "x86_64")]
#[inline(always)]
pub fn test_sse(r: &RayBoxes, n: &WideNode, t_max: f32) -> (u32, [f32; WIDTH]) {
    use std::arch::x86_64::*;
    // SAFETY: SSE and SSE2 are part of the x86_64 baseline (every x86_64 CPU has them, and
    // `Kernel::Sse` is only selected after `is_x86_feature_detected!` confirmed it); the loads
    // read the 16-byte-aligned rows of `WideNode` (align 64, rows of 16 bytes at 16-byte offsets).
    unsafe {
        let mut mask = 0u32;
        let mut t_near = [0.0f32; WIDTH];
        for h in 0..WIDTH / 4 {
            let mut t0 = _mm_setzero_ps();
            let mut t1 = _mm_set1_ps(t_max);
            for k in 0..3 {
                let o = _mm_set1_ps(r.o[k]);
                let inv = _mm_set1_ps(r.inv_d[k]);
                let inv_far = _mm_set1_ps(r.inv_far[k]);
                let near = _mm_load_ps(n.b[r.near[k]].as_ptr().add(4 * h));
                let far = _mm_load_ps(n.b[r.far[k]].as_ptr().add(4 * h));
                let tn = _mm_mul_ps(_mm_sub_ps(near, o), inv);
                let tf = _mm_mul_ps(_mm_sub_ps(far, o), inv_far);
                t0 = _mm_max_ps(tn, t0);
                t1 = _mm_min_ps(tf, t1);
            }
            mask |= (_mm_movemask_ps(_mm_cmple_ps(t0, t1)) as u32) << (4 * h);
            _mm_storeu_ps(t_near.as_mut_ptr().add(4 * h), t0);
        }
        (mask, t_near)
    }
}

/// The AVX version of [`test_scalar`]: eight children per instruction sequence.
///
/// # Safety
/// The CPU must support AVX (`Kernel::Avx.available()`).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
#[inline]
pub unsafe fn test_avx(r: &RayBoxes, n: &WideNode, t_max: f32) -> (u32, [f32; WIDTH]) {
    use std::arch::x86_64::*;
    let mut mask = 0u32;
    let mut t_near = [0.0f32; WIDTH];
    for h in 0..WIDTH / 8 {
        let mut t0 = _mm256_setzero_ps();
        let mut t1 = _mm256_set1_ps(t_max);
        for k in 0..3 {
            let o = _mm256_set1_ps(r.o[k]);
            let inv = _mm256_set1_ps(r.inv_d[k]);
            let inv_far = _mm256_set1_ps(r.inv_far[k]);
            // SAFETY: rows of `WideNode` are 32-byte aligned (align 64, 32-byte rows).
            let near = unsafe { _mm256_load_ps(n.b[r.near[k]].as_ptr().add(8 * h)) };
            let far = unsafe { _mm256_load_ps(n.b[r.far[k]].as_ptr().add(8 * h)) };
            let tn = _mm256_mul_ps(_mm256_sub_ps(near, o), inv);
            let tf = _mm256_mul_ps(_mm256_sub_ps(far, o), inv_far);
            // As maxps/minps: the second operand when the first is NaN.
            t0 = _mm256_max_ps(tn, t0);
            t1 = _mm256_min_ps(tf, t1);
        }
        mask |= (_mm256_movemask_ps(_mm256_cmp_ps::<_CMP_LE_OQ>(t0, t1)) as u32) << (8 * h);
        // SAFETY: 8 floats at 8h within t_near.
        unsafe { _mm256_storeu_ps(t_near.as_mut_ptr().add(8 * h), t0) };
    }
    (mask, t_near)
}

/// A compile-time choice of kernel, so the traversal loop is monomorphised per kernel and the
/// dispatch happens once per ray: the box test and the leaf packets' triangle test.
pub(crate) trait BoxTest {
    fn test(r: &RayBoxes, n: &WideNode, t_max: f32) -> (u32, [f32; WIDTH]);
    /// The closest (or, with `any`, the first) hit among a packet's triangles. The SIMD
    /// kernels share the SSE2 packet test (part of the x86_64 baseline); the scalar kernel
    /// overrides it with the lane loop it is bit-identical to.
    #[inline(always)]
    fn triangles(
        r: &WatertightRay,
        p: &Tri4,
        t_max: &mut f32,
        any: bool,
    ) -> Option<(usize, TriangleHit)> {
        #[cfg(target_arch = "x86_64")]
        {
            super::tri4::intersect4_sse(r, p, t_max, any)
        }
        #[cfg(not(target_arch = "x86_64"))]
        {
            intersect4_scalar(r, p, t_max, any)
        }
    }
    /// [`BoxTest::triangles`] of two consecutive packets of a leaf, `p0`'s lanes numbered
    /// 0–3 and `p1`'s 4–7: the same result as testing `p0` and then `p1`, which is what this
    /// default does; the AVX kernel tests all eight lanes at once.
    #[inline(always)]
    fn triangles2(
        r: &WatertightRay,
        p0: &Tri4,
        p1: &Tri4,
        t_max: &mut f32,
        any: bool,
    ) -> Option<(usize, TriangleHit)> {
        super::tri4::in_sequence(t_max, any, |k, t| Self::triangles(r, [p0, p1][k], t, any))
    }
    /// [`BoxTest::triangles`] for a packet of the shared-vertex layout.
    #[inline(always)]
    fn triangles_shared(
        r: &WatertightRay,
        p: &Tri4i,
        verts: &Vertices,
        t_max: &mut f32,
        any: bool,
    ) -> Option<(usize, TriangleHit)> {
        #[cfg(target_arch = "x86_64")]
        {
            super::tri4::intersect4i_sse(r, p, verts, t_max, any)
        }
        #[cfg(not(target_arch = "x86_64"))]
        {
            intersect4_scalar(r, &gather_scalar(p, verts), t_max, any)
        }
    }
}

pub(crate) struct ScalarTest;
impl BoxTest for ScalarTest {
    #[inline(always)]
    fn test(r: &RayBoxes, n: &WideNode, t_max: f32) -> (u32, [f32; WIDTH]) {
        test_scalar(r, n, t_max)
    }
    #[inline(always)]
    fn triangles(
        r: &WatertightRay,
        p: &Tri4,
        t_max: &mut f32,
        any: bool,
    ) -> Option<(usize, TriangleHit)> {
        intersect4_scalar(r, p, t_max, any)
    }
    #[inline(always)]
    fn triangles_shared(
        r: &WatertightRay,
        p: &Tri4i,
        verts: &Vertices,
        t_max: &mut f32,
        any: bool,
    ) -> Option<(usize, TriangleHit)> {
        intersect4_scalar(r, &gather_scalar(p, verts), t_max, any)
    }
}

#[cfg(target_arch = "x86_64")]
pub(crate) struct SseTest;
#[cfg(target_arch = "x86_64")]
impl BoxTest for SseTest {
    #[inline(always)]
    fn test(r: &RayBoxes, n: &WideNode, t_max: f32) -> (u32, [f32; WIDTH]) {
        test_sse(r, n, t_max)
    }
}

#[cfg(target_arch = "x86_64")]
pub(crate) struct AvxTest;
#[cfg(target_arch = "x86_64")]
impl BoxTest for AvxTest {
    #[inline(always)]
    fn test(r: &RayBoxes, n: &WideNode, t_max: f32) -> (u32, [f32; WIDTH]) {
        // SAFETY: `AvxTest` is only used by `WideBvh::traverse_avx`, which runs after
        // `Kernel::Avx.available()` confirmed AVX.
        unsafe { test_avx(r, n, t_max) }
    }
    #[inline(always)]
    fn triangles2(
        r: &WatertightRay,
        p0: &Tri4,
        p1: &Tri4,
        t_max: &mut f32,
        any: bool,
    ) -> Option<(usize, TriangleHit)> {
        // SAFETY: as for `test`.
        unsafe { super::tri4::intersect8_avx(r, p0, p1, t_max, any) }
    }
}
