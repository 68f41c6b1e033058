//! Sixteen rays traced together through a small wide BVH, one ray per AVX-512 lane: each
//! child box is slab-tested against all sixteen at once and so is each leaf triangle, the
//! lanes whose rays reach a node travelling with it as a mask (ray streams: Wald et al.
//! 2001, "Interactive rendering with coherent ray tracing"; Barringer and Akenine-Möller
//! 2014, "Dynamic ray stream traversal"). The wavefront path loop's batched queries
//! ([`WideBvh::closest_triangles_many`], [`WideBvh::any_triangles_many`]) use it. In a
//! small tree most rays of a group visit most nodes anyway, and a sixteen-lane test of one
//! triangle costs about what one ray's four-lane packet test does, while the per-ray
//! traversal's set-up, stack and branches (mispredicted: which children an incoherent ray
//! hits is random) are paid once per group. On cornell-256 (3 nodes) only 3.3 of the 16
//! lanes of a triangle test are in use on average, and it is still the faster way; the
//! per-ray traversal wins again from a few hundred nodes ([`STREAM_MAX_NODES`]).
//!
//! The results are the per-ray traversal's, bit for bit (tested). Each lane runs pbrt-v4's
//! watertight test with the IEEE operations of the packet kernels ([`super::tri4`]), its
//! axis permutation chosen per lane by mask blends instead of per ray by register choice.
//! A shadow ray's verdict (is any triangle accepted below its fixed `t_max`?) does not
//! depend on the order triangles are tested in. A closest hit does, through ties: which of
//! two triangles at the same distance wins, and the tests against a `t_max` lowered by an
//! earlier hit, whose rounding can decide differently within a few ulps. So a lane that
//! sees two candidates within [`NEAR`] (relative) of each other is handed back to the
//! caller, and so is one that meets an edge function of exactly zero (the packet kernels'
//! f64 path) or a ray the per-ray traversal rejects up front (non-finite, no direction);
//! the caller traces those one ray at a time. On cornell-256 that is 1.25 % of the closest
//! hits, nearly all of them on the floor where the boxes' bottom faces lie in its plane.

use super::tri4::{Tri4, LANES, PAD};
use super::{leaf_count, Packets, WideBvh, EMPTY, STACK, WIDTH};
use crate::geometry::Ray;
use crate::math::gamma;
use crate::shape::triangle::TriangleHit;
#[cfg(doc)]
use crate::shape::triangle::WatertightRay;
use std::arch::x86_64::*;
use std::mem::MaybeUninit;

/// Rays per stream (the lanes of an AVX-512 register).
pub const RAYS: usize = 16;

/// Trees of at most this many nodes are traced as streams (where the CPU prefers AVX-512).
/// Beyond, a group's rays part ways and the lanes of each test are mostly idle: measured on
/// cornell-256 with an icosphere added (benches/README.md), streams were 8–10 % faster per
/// sample with trees of 7, 22, 67 and 73 nodes, 2–3 % slower with 290 and 4–11 % with 1100.
pub const STREAM_MAX_NODES: usize = 128;

/// Candidates closer than this (relative) to a lane's closest hit so far make the lane's
/// result order-dependent (see the module comment): `2⁻¹⁶`, far above the few ulps by which
/// the tests against `t_max` can differ, far below the gap between surfaces that do not
/// overlap.
pub(super) const NEAR: f32 = 1.0 / 65536.0;

/// Sixteen rays prepared for the box and triangle tests: the fields of
/// [`super::simd::RayBoxes`] and [`WatertightRay`], lane by lane.
struct Rays16 {
    o: [__m512; 3],
    inv_d: [__m512; 3],
    inv_far: [__m512; 3],
    /// Lanes whose direction is negative on each axis (the near plane is the box's max).
    neg: [__mmask16; 3],
    /// Lanes whose dominant axis is x (kz = 0) or y (kz = 1); the others' is z.
    kz0: __mmask16,
    kz1: __mmask16,
    sx: __m512,
    sy: __m512,
    sz: __m512,
    /// Lanes the stream traces; the others are handed back.
    ok: __mmask16,
}

impl Rays16 {
    /// The rays at the 16 addresses `ptrs` (lanes 0–7, 8–15; lanes outside `active` may
    /// repeat any valid address and are left off), computed in lanes: each lane's values
    /// are the ones the per-ray traversal computes for its ray ([`super::simd::RayBoxes`],
    /// [`WatertightRay::new`], `is_finite_ray`), by the same IEEE operations. Gathered, not
    /// built per ray in arrays: sixteen rays' scalar set-up written lane by lane and read
    /// back as vectors waited on store forwarding (7 % of cornell-256's time in `perf`).
    #[target_feature(enable = "avx512f")]
    #[inline]
    unsafe fn gather(ptrs: [__m512i; 2], active: __mmask16) -> Rays16 {
        let field = |at: usize| {
            // SAFETY: every lane's address is a live `Ray`, `at` the offset of one of its
            // f32 fields (absolute addresses from a null base).
            let (lo, hi) = unsafe {
                (
                    _mm512_i64gather_ps::<1>(ptrs[0], at as *const f32),
                    _mm512_i64gather_ps::<1>(ptrs[1], at as *const f32),
                )
            };
            join(lo, hi)
        };
        let (at_o, at_d) = (std::mem::offset_of!(Ray, o), std::mem::offset_of!(Ray, d));
        let o = [0, 1, 2].map(|c| field(at_o + 4 * c));
        let d = [0, 1, 2].map(|c| field(at_d + 4 * c));
        let (zero, one) = (_mm512_setzero_ps(), _mm512_set1_ps(1.0));
        // RayBoxes::new: 1/d (Vec3::recip), the enlarged far reciprocal, the signs.
        let inv_d = d.map(|x| _mm512_div_ps(one, x));
        let scale = _mm512_set1_ps(super::simd::scale());
        let inv_far = inv_d.map(|x| _mm512_mul_ps(x, scale));
        let neg = inv_d.map(|x| _mm512_cmp_ps_mask::<_CMP_LT_OQ>(x, zero));
        // WatertightRay::new: kz = max_dimension(|d|), then d permuted and the shear.
        let ad = d.map(|x| _mm512_abs_ps(x));
        let gt = |a, b| _mm512_cmp_ps_mask::<_CMP_GT_OQ>(a, b);
        let (x_y, x_z, y_z) = (gt(ad[0], ad[1]), gt(ad[0], ad[2]), gt(ad[1], ad[2]));
        let (kz0, kz1) = (x_y & x_z, !x_y & y_z);
        let pick = |x, y, z| _mm512_mask_blend_ps(kz0, _mm512_mask_blend_ps(kz1, z, y), x);
        let (dx, dy, dz) = (
            pick(d[1], d[2], d[0]),
            pick(d[2], d[0], d[1]),
            pick(d[0], d[1], d[2]),
        );
        let negate = |x: __m512| {
            _mm512_castsi512_ps(_mm512_xor_si512(
                _mm512_castps_si512(x),
                _mm512_set1_epi32(i32::MIN),
            ))
        };
        let valid = _mm512_cmp_ps_mask::<_CMP_NEQ_UQ>(dz, zero);
        let inf = _mm512_set1_ps(f32::INFINITY);
        let finite = |x: __m512| _mm512_cmp_ps_mask::<_CMP_LT_OQ>(_mm512_abs_ps(x), inf);
        let all_finite = o.iter().chain(&d).fold(active, |m, &x| m & finite(x));
        Rays16 {
            o,
            inv_d,
            inv_far,
            neg,
            kz0,
            kz1,
            sx: _mm512_div_ps(negate(dx), dz),
            sy: _mm512_div_ps(negate(dy), dz),
            sz: _mm512_div_ps(one, dz),
            ok: valid & all_finite,
        }
    }

    /// `rays` (1 to 16 of them).
    #[target_feature(enable = "avx512f")]
    #[inline]
    unsafe fn new(rays: &[&Ray]) -> Rays16 {
        let n = rays.len();
        debug_assert!((1..=RAYS).contains(&n));
        let active = ((1u32 << n) - 1) as u16;
        let first = _mm512_set1_epi64(rays[0] as *const Ray as i64);
        let p = rays.as_ptr().cast::<i64>();
        // SAFETY: the masked loads read only the first `n` pointers of `rays`.
        let ptrs = unsafe {
            [
                _mm512_mask_loadu_epi64(first, active as u8, p),
                _mm512_mask_loadu_epi64(first, (active >> 8) as u8, p.add(8)),
            ]
        };
        unsafe { Rays16::gather(ptrs, active) }
    }

    /// `rays` (1 to 16 of them), and their extents (lanes past them: 0).
    #[target_feature(enable = "avx512f")]
    #[inline]
    unsafe fn with_extents(rays: &[(&Ray, f32)]) -> (Rays16, __m512) {
        let n = rays.len();
        debug_assert!((1..=RAYS).contains(&n));
        const _: () = assert!(std::mem::size_of::<(&Ray, f32)>() == 16);
        let active = ((1u32 << n) - 1) as u16;
        let first = _mm512_set1_epi64(rays[0].0 as *const Ray as i64);
        // The pairs as 64-bit words: the reference, then the extent in the low half of the
        // next (where the tuple's layout puts them; checked below).
        let at_ray = std::mem::offset_of!((&Ray, f32), 0);
        let at_t = std::mem::offset_of!((&Ray, f32), 1);
        debug_assert!(at_ray == 0 && at_t == 8);
        let p = rays.as_ptr().cast::<i64>();
        // Words 0, 2, … 14 of two registers of pairs: the references; 1, 3, … 15: the extents.
        let evens = _mm512_setr_epi64(0, 2, 4, 6, 8, 10, 12, 14);
        let odds = _mm512_setr_epi64(1, 3, 5, 7, 9, 11, 13, 15);
        let half = |h: usize| {
            let m = (active >> (8 * h)) as u8;
            let lo_mask = (m & 0x0f) as u32;
            let hi_mask = (m >> 4) as u32;
            // Pair k occupies words 2k and 2k + 1; the mask keeps the reads in bounds.
            let spread = |m4: u32| {
                let mut w = 0u8;
                for k in 0..4 {
                    if m4 & (1 << k) != 0 {
                        w |= 3 << (2 * k);
                    }
                }
                w
            };
            // SAFETY: only the words of the first `n` pairs are read.
            let (a, b) = unsafe {
                (
                    _mm512_maskz_loadu_epi64(spread(lo_mask), p.add(16 * h)),
                    _mm512_maskz_loadu_epi64(spread(hi_mask), p.add(16 * h + 8)),
                )
            };
            let ptrs = _mm512_mask_blend_epi64(m, first, _mm512_permutex2var_epi64(a, evens, b));
            let t = _mm512_cvtepi64_epi32(_mm512_permutex2var_epi64(a, odds, b));
            (ptrs, t)
        };
        let ((p0, t0), (p1, t1)) = (half(0), half(1));
        let t = _mm512_castsi512_ps(_mm512_inserti64x4::<1>(_mm512_castsi256_si512(t0), t1));
        (unsafe { Rays16::gather([p0, p1], active) }, t)
    }
}

/// Two halves of eight lanes as one register of sixteen.
#[target_feature(enable = "avx512f")]
#[inline]
fn join(lo: __m256, hi: __m256) -> __m512 {
    _mm512_castpd_ps(_mm512_insertf64x4::<1>(
        _mm512_castps_pd(_mm512_castps256_ps512(lo)),
        _mm256_castps_pd(hi),
    ))
}

/// The lanes of `m` whose ray enters child `i` of `node` before `t1` (per lane), as
/// [`super::simd::test_avx`] decides for one ray: the same operations, the near and far
/// planes chosen per lane.
#[target_feature(enable = "avx512f")]
#[inline]
unsafe fn box_lanes(
    r: &Rays16,
    node: &super::WideNode,
    i: usize,
    t1: __m512,
    m: __mmask16,
) -> __mmask16 {
    let mut t0 = _mm512_setzero_ps();
    let mut t1 = t1;
    for k in 0..3 {
        let lo = _mm512_set1_ps(node.b[k][i]);
        let hi = _mm512_set1_ps(node.b[3 + k][i]);
        let near = _mm512_mask_blend_ps(r.neg[k], lo, hi);
        let far = _mm512_mask_blend_ps(r.neg[k], hi, lo);
        let tn = _mm512_mul_ps(_mm512_sub_ps(near, r.o[k]), r.inv_d[k]);
        let tf = _mm512_mul_ps(_mm512_sub_ps(far, r.o[k]), r.inv_far[k]);
        // As maxps/minps: the second operand when the first is NaN.
        t0 = _mm512_max_ps(tn, t0);
        t1 = _mm512_min_ps(tf, t1);
    }
    _mm512_mask_cmp_ps_mask::<_CMP_LE_OQ>(m, t0, t1)
}

/// One triangle against the lanes `m`: what [`super::tri4`]'s kernels compute for it, lane
/// by lane against each lane's `t_max`.
struct TriangleLanes {
    /// Lanes whose test accepts the triangle below their `t_max`.
    accept: __mmask16,
    /// Lanes where the triangle is a hit at some distance (the tests that do not involve
    /// `t_max`).
    candidate: __mmask16,
    /// Lanes with an edge function of exactly zero.
    on_edge: __mmask16,
    t: __m512,
    e: [__m512; 3],
    inv_det: __m512,
}

#[target_feature(enable = "avx512f")]
#[inline]
unsafe fn triangle_lanes(
    r: &Rays16,
    p: &Tri4,
    lane: usize,
    t_max: __m512,
    m: __mmask16,
) -> TriangleLanes {
    let zero = _mm512_setzero_ps();
    let lt = |a, b| _mm512_mask_cmp_ps_mask::<_CMP_LT_OQ>(m, a, b);
    let gt = |a, b| _mm512_mask_cmp_ps_mask::<_CMP_GT_OQ>(m, a, b);
    let le = |a, b| _mm512_mask_cmp_ps_mask::<_CMP_LE_OQ>(m, a, b);
    let ge = |a, b| _mm512_mask_cmp_ps_mask::<_CMP_GE_OQ>(m, a, b);
    let eq = |a, b| _mm512_mask_cmp_ps_mask::<_CMP_EQ_OQ>(m, a, b);
    // Vertex k translated to each lane's origin, permuted and sheared.
    let vertex = |k: usize| {
        let d = [0, 1, 2].map(|a| _mm512_sub_ps(_mm512_set1_ps(p.v[k][a][lane]), r.o[a]));
        let pick = |x: __m512, y: __m512, z: __m512| {
            _mm512_mask_blend_ps(r.kz0, _mm512_mask_blend_ps(r.kz1, z, y), x)
        };
        // (kx, ky, kz) = (1, 2, 0) where kz = 0, (2, 0, 1) where kz = 1, else (0, 1, 2).
        let px = pick(d[1], d[2], d[0]);
        let py = pick(d[2], d[0], d[1]);
        let pz = pick(d[0], d[1], d[2]);
        let x = _mm512_add_ps(px, _mm512_mul_ps(r.sx, pz));
        let y = _mm512_add_ps(py, _mm512_mul_ps(r.sy, pz));
        (x, y, pz)
    };
    let (p0x, p0y, p0z) = vertex(0);
    let (p1x, p1y, p1z) = vertex(1);
    let (p2x, p2y, p2z) = vertex(2);
    let dop = |a, b, c, d| _mm512_sub_ps(_mm512_mul_ps(a, b), _mm512_mul_ps(c, d));
    let e0 = dop(p1x, p2y, p1y, p2x);
    let e1 = dop(p2x, p0y, p2y, p0x);
    let e2 = dop(p0x, p1y, p0y, p1x);
    let on_edge = eq(e0, zero) | eq(e1, zero) | eq(e2, zero);
    let any_neg = lt(e0, zero) | lt(e1, zero) | lt(e2, zero);
    let any_pos = gt(e0, zero) | gt(e1, zero) | gt(e2, zero);
    let det = _mm512_add_ps(_mm512_add_ps(e0, e1), e2);
    let (det_neg, det_pos) = (lt(det, zero), gt(det, zero));
    let sides = !(any_neg & any_pos) & (det_neg | det_pos);
    let (z0, z1, z2) = (
        _mm512_mul_ps(p0z, r.sz),
        _mm512_mul_ps(p1z, r.sz),
        _mm512_mul_ps(p2z, r.sz),
    );
    let ts = _mm512_add_ps(
        _mm512_add_ps(_mm512_mul_ps(e0, z0), _mm512_mul_ps(e1, z1)),
        _mm512_mul_ps(e2, z2),
    );
    let tmd = _mm512_mul_ps(t_max, det);
    let behind = (det_neg & ge(ts, zero)) | (det_pos & le(ts, zero));
    let beyond = (det_neg & lt(ts, tmd)) | (det_pos & gt(ts, tmd));
    let inv_det = _mm512_div_ps(_mm512_set1_ps(1.0), det);
    let t = _mm512_mul_ps(ts, inv_det);
    // The rounding-error bound on t (pbrt-v4 §6.8.4), as in the packet kernels.
    let abs = |v| _mm512_abs_ps(v);
    let max3 = |a, b, c| _mm512_max_ps(_mm512_max_ps(abs(a), abs(b)), abs(c));
    let max_zt = max3(z0, z1, z2);
    let max_xt = max3(p0x, p1x, p2x);
    let max_yt = max3(p0y, p1y, p2y);
    let g = |n: i32| _mm512_set1_ps(gamma(n));
    let mul = |a, b| _mm512_mul_ps(a, b);
    let add = |a, b| _mm512_add_ps(a, b);
    let delta_z = mul(g(3), max_zt);
    let delta_x = mul(g(5), add(max_xt, max_zt));
    let delta_y = mul(g(5), add(max_yt, max_zt));
    let delta_e = mul(
        _mm512_set1_ps(2.0),
        add(
            add(mul(mul(g(2), max_xt), max_yt), mul(delta_y, max_xt)),
            mul(delta_x, max_yt),
        ),
    );
    let max_e = max3(e0, e1, e2);
    let delta_t = mul(
        mul(
            _mm512_set1_ps(3.0),
            add(
                add(mul(mul(g(3), max_e), max_zt), mul(delta_e, max_zt)),
                mul(delta_z, max_e),
            ),
        ),
        abs(inv_det),
    );
    let candidate = sides & !behind & gt(t, delta_t);
    TriangleLanes {
        accept: candidate & !beyond & lt(t, t_max),
        candidate,
        on_edge,
        t,
        e: [e0, e1, e2],
        inv_det,
    }
}

/// A node visit waiting on the stack: the node and the lanes that entered it.
#[derive(Clone, Copy)]
struct Pending {
    node: u32,
    lanes: __mmask16,
}

/// The children of `node` (an interior node) that lanes `m` enter before `t1`: leaves are
/// handed to `leaf(first packet, count, lanes)` at once, interior nodes pushed.
#[target_feature(enable = "avx512f")]
#[inline]
unsafe fn visit_children(
    r: &Rays16,
    node: &super::WideNode,
    t1: __m512,
    m: __mmask16,
    stack: &mut [MaybeUninit<Pending>],
    sp: &mut usize,
    mut leaf: impl FnMut(usize, usize, __mmask16),
) {
    for i in 0..WIDTH {
        if node.child[i] == EMPTY {
            continue;
        }
        let hit = box_lanes(r, node, i, t1, m);
        if hit == 0 {
            continue;
        }
        let count = leaf_count(node.count[i]) as usize;
        if count > 0 {
            leaf(node.child[i] as usize, count, hit);
        } else {
            stack[*sp].write(Pending {
                node: node.child[i],
                lanes: hit,
            });
            *sp += 1;
        }
    }
}

/// The traversal both queries share: the tree's nodes from the root, each visited by the
/// lanes that entered it and that `live(state)` still traces, each child's box tested
/// against `t1(state)`, and each triangle of a leaf handed to `triangle(state, packet,
/// lane, lanes)` with the lanes that reached it and are still live. The steps are closures
/// over one `state`, not methods of a trait, so that they inline here with their AVX-512
/// intrinsics (closures take this function's target features; trait methods would not).
#[target_feature(enable = "avx512f")]
#[inline]
unsafe fn traverse<S>(
    bvh: &WideBvh,
    r: &Rays16,
    root: __mmask16,
    state: &mut S,
    live: impl Fn(&S) -> __mmask16,
    t1: impl Fn(&S) -> __m512,
    mut triangle: impl FnMut(&mut S, &Tri4, usize, __mmask16),
) {
    let Packets::Copies(packets) = &bvh.prims else {
        unreachable!("streams need copied packets")
    };
    // Not zeroed (3.6 KiB, a fifth of the time of a group's traversal): only entries below
    // `sp` are read, and each was written first.
    let mut stack = [const { MaybeUninit::<Pending>::uninit() }; STACK + WIDTH];
    stack[0].write(Pending {
        node: 0,
        lanes: root,
    });
    let mut sp = 1;
    while sp > 0 {
        sp -= 1;
        // SAFETY: every slot below `sp` was written before `sp` passed it.
        let Pending { node, lanes } = unsafe { stack[sp].assume_init() };
        let m = lanes & live(state);
        if m == 0 {
            continue;
        }
        let node = &bvh.nodes[node as usize];
        let t1 = t1(state);
        visit_children(r, node, t1, m, &mut stack, &mut sp, |first, count, hit| {
            for (k, p) in packets[first..first + count.div_ceil(LANES)]
                .iter()
                .enumerate()
            {
                for lane in 0..LANES.min(count - LANES * k) {
                    let m = hit & live(state);
                    if m == 0 || p.prim[lane] == PAD {
                        continue;
                    }
                    triangle(state, p, lane, m);
                }
            }
        });
    }
}

/// A closest-hit stream's state: each lane's closest hit so far (distance, edge functions,
/// reciprocal determinant, primitive), the lanes that found one, and the lanes handed back.
struct Closest {
    best: __m512,
    best_e: [__m512; 3],
    best_inv: __m512,
    best_prim: __m512i,
    found: __mmask16,
    redo: __mmask16,
}

impl WideBvh {
    /// Whether [`WideBvh::closest_triangles_many`] and [`WideBvh::any_triangles_many`] trace
    /// this tree as streams: triangles only, copied packets, at most [`STREAM_MAX_NODES`]
    /// nodes, and a CPU that prefers AVX-512 ([`crate::math::lanes::avx512_preferred`]).
    pub(crate) fn streams(&self) -> bool {
        self.triangles_only()
            && self.kernel == super::Kernel::Avx
            && matches!(self.prims, Packets::Copies(_))
            && !self.nodes.is_empty()
            && self.nodes.len() <= STREAM_MAX_NODES
            && crate::math::lanes::avx512_preferred()
    }

    /// The closest hits of `rays` (1 to 16 of them) below `t_max` into `out`, as
    /// [`WideBvh::closest_hit_triangles`] finds them; returns the lanes (bit per ray) it
    /// leaves to the caller (see the module comment), whose `out` entries are unspecified.
    ///
    /// # Safety
    /// The CPU must support AVX-512F, and [`WideBvh::streams`] must accept the tree.
    #[target_feature(enable = "avx512f")]
    pub(crate) unsafe fn closest_stream(
        &self,
        rays: &[&Ray],
        t_max: f32,
        out: &mut [Option<(u32, TriangleHit)>],
    ) -> u16 {
        let n = rays.len();
        let r = Rays16::new(rays);
        let lanes = ((1u32 << n) - 1) as u16;
        if t_max.is_nan() || t_max <= 0.0 {
            return lanes;
        }
        let mut c = Closest {
            best: _mm512_set1_ps(t_max),
            best_e: [_mm512_setzero_ps(); 3],
            best_inv: _mm512_setzero_ps(),
            best_prim: _mm512_set1_epi32(-1),
            found: 0,
            redo: lanes & !r.ok,
        };
        let margin = _mm512_set1_ps(1.0 + 2.0 * NEAR);
        let inf = _mm512_set1_ps(f32::INFINITY);
        traverse(
            self,
            &r,
            lanes & r.ok,
            &mut c,
            |c| !c.redo,
            // Boxes entered beyond a lane's closest hit by more than the margin hold no
            // candidate near it.
            |c| _mm512_mul_ps(c.best, margin),
            |c, p, lane, m| {
                let h = triangle_lanes(&r, p, lane, c.best, m);
                let finite = _mm512_mask_cmp_ps_mask::<_CMP_LT_OQ>(m, c.best, inf);
                let gap = _mm512_abs_ps(_mm512_sub_ps(h.t, c.best));
                let near = h.candidate
                    & finite
                    & _mm512_mask_cmp_ps_mask::<_CMP_LE_OQ>(
                        m,
                        gap,
                        _mm512_mul_ps(c.best, _mm512_set1_ps(NEAR)),
                    );
                c.redo |= h.on_edge | near;
                let a = h.accept;
                c.best = _mm512_mask_blend_ps(a, c.best, h.t);
                for (b, e) in c.best_e.iter_mut().zip(h.e) {
                    *b = _mm512_mask_blend_ps(a, *b, e);
                }
                c.best_inv = _mm512_mask_blend_ps(a, c.best_inv, h.inv_det);
                c.best_prim =
                    _mm512_mask_blend_epi32(a, c.best_prim, _mm512_set1_epi32(p.prim[lane] as i32));
                c.found |= a;
            },
        );
        let Closest {
            best,
            best_e,
            best_inv,
            best_prim,
            found,
            redo,
        } = c;
        let store = |v: __m512| {
            let mut a = [0.0f32; RAYS];
            // SAFETY: 16 floats into a 16-float array.
            unsafe { _mm512_storeu_ps(a.as_mut_ptr(), v) };
            a
        };
        let (t, inv) = (store(best), store(best_inv));
        let e = best_e.map(store);
        let mut prim = [0u32; RAYS];
        _mm512_storeu_si512(prim.as_mut_ptr().cast(), best_prim);
        for (l, o) in out.iter_mut().enumerate().take(n) {
            *o = (found & (1 << l) != 0).then(|| {
                (
                    prim[l],
                    TriangleHit {
                        t: t[l],
                        b0: e[0][l] * inv[l],
                        b1: e[1][l] * inv[l],
                        b2: e[2][l] * inv[l],
                    },
                )
            });
        }
        redo
    }

    /// Whether each `(ray, t_max)` of `rays` (1 to 16 of them) hits a triangle below its
    /// `t_max`, into `out`, as [`WideBvh::any_hit_triangles`] decides; returns the lanes it
    /// leaves to the caller, whose `out` entries are unspecified.
    ///
    /// # Safety
    /// As for [`WideBvh::closest_stream`].
    #[target_feature(enable = "avx512f")]
    pub(crate) unsafe fn any_stream(&self, rays: &[(&Ray, f32)], out: &mut [bool]) -> u16 {
        let n = rays.len();
        let (r, t_max) = Rays16::with_extents(rays);
        let lanes = ((1u32 << n) - 1) as u16;
        // NaN or non-positive extents: the per-ray traversal returns at once; left to it.
        let positive = _mm512_mask_cmp_ps_mask::<_CMP_GT_OQ>(lanes, t_max, _mm512_setzero_ps());
        // (lanes handed back, lanes that hit)
        let mut state: (__mmask16, __mmask16) = (lanes & !(r.ok & positive), 0);
        traverse(
            self,
            &r,
            lanes & !state.0,
            &mut state,
            |&(redo, hit)| !(redo | hit),
            |_| t_max,
            |(redo, hit), p, lane, m| {
                let h = triangle_lanes(&r, p, lane, t_max, m);
                *redo |= h.on_edge;
                *hit |= h.accept & !h.on_edge;
            },
        );
        let (redo, hit) = state;
        for (l, o) in out.iter_mut().enumerate().take(n) {
            *o = hit & (1 << l) != 0;
        }
        // A hit is final even where another triangle met an edge: the verdict is an "or".
        redo & !hit
    }
}
