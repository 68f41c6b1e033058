//! Eight rays traced together through a small wide BVH, one ray per AVX lane: the ray
//! streams of [`super::stream`] for CPUs without AVX-512 (AMD Zen 2 and 3, Intel before
//! Ice Lake). The traversal is that module's, step for step: each child box slab-tested
//! against all eight rays at once, each leaf triangle too, the lanes whose rays reach a node
//! travelling with it as a bit mask. AVX has no mask registers, so comparisons give vector
//! masks, which the blends take, and `movemask` turns them into the bits that steer the
//! traversal.
//!
//! The results are the per-ray traversal's, bit for bit (tested), by the same means as the
//! sixteen-lane streams: each lane performs the packet kernels' IEEE operations, and a lane
//! whose closest hit could depend on the order of the tests (two candidates within
//! [`super::stream::NEAR`], an edge function of exactly zero, a ray the per-ray traversal
//! rejects up front) is handed back to the caller, who traces it one ray at a time.

use super::stream::NEAR;
use super::tri4::{Tri4, LANES, PAD};
use super::{leaf_count, Packets, WideBvh, EMPTY, STACK, WIDTH};
use crate::geometry::Ray;
use crate::math::gamma;
use crate::math::lanes::f32x8::{abs, add, and, andnot, bits, eq, ge, gt, le, lt, mul, or, store};
use crate::shape::triangle::TriangleHit;
use std::arch::x86_64::*;
use std::mem::MaybeUninit;

/// Rays per stream (the f32 lanes of an AVX register).
pub const RAYS: usize = 8;

/// Eight rays prepared for the box and triangle tests: the fields of
/// [`super::simd::RayBoxes`] and [`crate::shape::triangle::WatertightRay`], lane by lane;
/// the per-lane choices (signs, dominant axis) as vector masks.
struct Rays8 {
    o: [__m256; 3],
    inv_d: [__m256; 3],
    inv_far: [__m256; 3],
    /// Lanes whose direction is negative on each axis (the near plane is the box's max).
    neg: [__m256; 3],
    /// Lanes whose dominant axis is x (kz = 0) or y (kz = 1); the others' is z.
    kz0: __m256,
    kz1: __m256,
    sx: __m256,
    sy: __m256,
    sz: __m256,
    /// Lanes the stream traces; the others are handed back.
    ok: u32,
}

/// Four f32 from each of eight addresses, as four registers whose lane k holds address
/// k's values (a 4×4 transpose in each half): the rays' fields read with sixteen loads,
/// not lane by lane.
///
/// # Safety
/// Each address must be valid for reading 16 bytes.
#[target_feature(enable = "avx2")]
#[inline]
unsafe fn columns(at: &[*const f32; RAYS]) -> [__m256; 4] {
    // SAFETY: the caller's contract.
    let row = |k: usize| unsafe { _mm256_loadu2_m128(at[k + 4], at[k]) };
    let (r0, r1, r2, r3) = (row(0), row(1), row(2), row(3));
    let (t0, t1) = (_mm256_unpacklo_ps(r0, r1), _mm256_unpackhi_ps(r0, r1));
    let (t2, t3) = (_mm256_unpacklo_ps(r2, r3), _mm256_unpackhi_ps(r2, r3));
    [
        _mm256_shuffle_ps::<0b01_00_01_00>(t0, t2),
        _mm256_shuffle_ps::<0b11_10_11_10>(t0, t2),
        _mm256_shuffle_ps::<0b01_00_01_00>(t1, t3),
        _mm256_shuffle_ps::<0b11_10_11_10>(t1, t3),
    ]
}

/// The vector mask whose lane k is all ones where bit k of `m` is set.
#[target_feature(enable = "avx2")]
#[inline]
fn lanes_of(m: u32) -> __m256 {
    let bit = _mm256_setr_epi32(1, 2, 4, 8, 16, 32, 64, 128);
    let set = _mm256_and_si256(_mm256_set1_epi32(m as i32), bit);
    _mm256_castsi256_ps(_mm256_cmpeq_epi32(set, bit))
}

impl Rays8 {
    /// `rays` (1 to 8 of them; the idle lanes repeat the first), computed in lanes: each
    /// lane's values are the ones the per-ray traversal computes for its ray
    /// ([`super::simd::RayBoxes`], `WatertightRay::new`, `is_finite_ray`), by the same IEEE
    /// operations.
    #[target_feature(enable = "avx2")]
    #[inline]
    unsafe fn new(rays: &[&Ray]) -> Rays8 {
        let n = rays.len();
        debug_assert!((1..=RAYS).contains(&n));
        let active = (1u32 << n) - 1;
        let ray = |k: usize| rays[if k < n { k } else { 0 }];
        // o.x, o.y, o.z, d.x and d.x, d.y, d.z, time: 16 bytes within the ray each (checked
        // at compile time: `Ray`'s field order is the compiler's).
        const _: () = {
            let size = std::mem::size_of::<Ray>();
            assert!(std::mem::offset_of!(Ray, o) + 16 <= size);
            assert!(std::mem::offset_of!(Ray, d) + 16 <= size);
        };
        // (A loop, not `array::from_fn`: that generic code is compiled without AVX and would
        // call this function's closure out of line.)
        let (mut at_o, mut at_d) = ([std::ptr::null(); RAYS], [std::ptr::null(); RAYS]);
        for k in 0..RAYS {
            at_o[k] = std::ptr::addr_of!(ray(k).o).cast::<f32>();
            at_d[k] = std::ptr::addr_of!(ray(k).d).cast::<f32>();
        }
        // SAFETY: 16 bytes from the start of a ray's `o` or `d` lie within the ray.
        let ([ox, oy, oz, _], [dx, dy, dz, _]) = unsafe { (columns(&at_o), columns(&at_d)) };
        let (o, d) = ([ox, oy, oz], [dx, dy, dz]);
        let (zero, one) = (_mm256_setzero_ps(), _mm256_set1_ps(1.0));
        // RayBoxes::new: 1/d (Vec3::recip), the enlarged far reciprocal, the signs.
        let inv_d = [
            _mm256_div_ps(one, d[0]),
            _mm256_div_ps(one, d[1]),
            _mm256_div_ps(one, d[2]),
        ];
        let scale = _mm256_set1_ps(super::simd::scale());
        let inv_far = [
            _mm256_mul_ps(inv_d[0], scale),
            _mm256_mul_ps(inv_d[1], scale),
            _mm256_mul_ps(inv_d[2], scale),
        ];
        let neg = [lt(inv_d[0], zero), lt(inv_d[1], zero), lt(inv_d[2], zero)];
        // WatertightRay::new: kz = max_dimension(|d|), then d permuted and the shear.
        let ad = [abs(d[0]), abs(d[1]), abs(d[2])];
        let (x_y, x_z, y_z) = (gt(ad[0], ad[1]), gt(ad[0], ad[2]), gt(ad[1], ad[2]));
        let (kz0, kz1) = (and(x_y, x_z), andnot(x_y, y_z));
        let pick = |x, y, z| _mm256_blendv_ps(_mm256_blendv_ps(z, y, kz1), x, kz0);
        let (dx, dy, dz) = (
            pick(d[1], d[2], d[0]),
            pick(d[2], d[0], d[1]),
            pick(d[0], d[1], d[2]),
        );
        let negate = |x| _mm256_xor_ps(x, _mm256_set1_ps(-0.0));
        let valid = _mm256_cmp_ps::<_CMP_NEQ_UQ>(dz, zero);
        let inf = _mm256_set1_ps(f32::INFINITY);
        let finite = |x| lt(abs(x), inf);
        let all_finite = and(
            and(and(finite(o[0]), finite(o[1])), finite(o[2])),
            and(and(finite(d[0]), finite(d[1])), finite(d[2])),
        );
        Rays8 {
            o,
            inv_d,
            inv_far,
            neg,
            kz0,
            kz1,
            sx: _mm256_div_ps(negate(dx), dz),
            sy: _mm256_div_ps(negate(dy), dz),
            sz: _mm256_div_ps(one, dz),
            ok: bits(and(valid, all_finite)) & active,
        }
    }
}

/// The lanes of `m` whose ray enters child `i` of `node` before `t1` (per lane), as
/// [`super::simd::test_avx`] decides for one ray: the same operations, the near and far
/// planes chosen per lane.
#[target_feature(enable = "avx2")]
#[inline]
fn box_lanes(r: &Rays8, node: &super::WideNode, i: usize, t1: __m256, m: u32) -> u32 {
    let mut t0 = _mm256_setzero_ps();
    let mut t1 = t1;
    for k in 0..3 {
        let lo = _mm256_set1_ps(node.b[k][i]);
        let hi = _mm256_set1_ps(node.b[3 + k][i]);
        let near = _mm256_blendv_ps(lo, hi, r.neg[k]);
        let far = _mm256_blendv_ps(hi, lo, r.neg[k]);
        let tn = _mm256_mul_ps(_mm256_sub_ps(near, r.o[k]), r.inv_d[k]);
        let tf = _mm256_mul_ps(_mm256_sub_ps(far, r.o[k]), r.inv_far[k]);
        // As maxps/minps: the second operand when the first is NaN.
        t0 = _mm256_max_ps(tn, t0);
        t1 = _mm256_min_ps(tf, t1);
    }
    bits(le(t0, t1)) & m
}

/// One triangle against the lanes `m`: what [`super::tri4`]'s kernels compute for it, lane
/// by lane against each lane's `t_max`; the masks are vector masks, zero outside `m`.
struct TriangleLanes {
    /// Lanes whose test accepts the triangle below their `t_max`.
    accept: __m256,
    /// Lanes where the triangle is a hit at some distance (the tests that do not involve
    /// `t_max`).
    candidate: __m256,
    /// Lanes with an edge function of exactly zero.
    on_edge: __m256,
    t: __m256,
    e: [__m256; 3],
    inv_det: __m256,
}

#[target_feature(enable = "avx2")]
#[inline]
fn triangle_lanes(r: &Rays8, p: &Tri4, lane: usize, t_max: __m256, m: u32) -> TriangleLanes {
    let zero = _mm256_setzero_ps();
    let pick = |x, y, z| _mm256_blendv_ps(_mm256_blendv_ps(z, y, r.kz1), x, r.kz0);
    // Vertex k translated to each lane's origin, permuted and sheared.
    let vertex = |k: usize| {
        let d = |a: usize| _mm256_sub_ps(_mm256_set1_ps(p.v[k][a][lane]), r.o[a]);
        let (d0, d1, d2) = (d(0), d(1), d(2));
        // (kx, ky, kz) = (1, 2, 0) where kz = 0, (2, 0, 1) where kz = 1, else (0, 1, 2).
        let px = pick(d1, d2, d0);
        let py = pick(d2, d0, d1);
        let pz = pick(d0, d1, d2);
        let x = _mm256_add_ps(px, _mm256_mul_ps(r.sx, pz));
        let y = _mm256_add_ps(py, _mm256_mul_ps(r.sy, pz));
        (x, y, pz)
    };
    let (p0x, p0y, p0z) = vertex(0);
    let (p1x, p1y, p1z) = vertex(1);
    let (p2x, p2y, p2z) = vertex(2);
    let dop = |a, b, c, d| _mm256_sub_ps(_mm256_mul_ps(a, b), _mm256_mul_ps(c, d));
    let e0 = dop(p1x, p2y, p1y, p2x);
    let e1 = dop(p2x, p0y, p2y, p0x);
    let e2 = dop(p0x, p1y, p0y, p1x);
    let m = lanes_of(m);
    let on_edge = and(m, or(or(eq(e0, zero), eq(e1, zero)), eq(e2, zero)));
    let any_neg = or(or(lt(e0, zero), lt(e1, zero)), lt(e2, zero));
    let any_pos = or(or(gt(e0, zero), gt(e1, zero)), gt(e2, zero));
    let det = _mm256_add_ps(_mm256_add_ps(e0, e1), e2);
    let (det_neg, det_pos) = (lt(det, zero), gt(det, zero));
    let sides = andnot(and(any_neg, any_pos), or(det_neg, det_pos));
    let (z0, z1, z2) = (
        _mm256_mul_ps(p0z, r.sz),
        _mm256_mul_ps(p1z, r.sz),
        _mm256_mul_ps(p2z, r.sz),
    );
    let ts = _mm256_add_ps(
        _mm256_add_ps(_mm256_mul_ps(e0, z0), _mm256_mul_ps(e1, z1)),
        _mm256_mul_ps(e2, z2),
    );
    let tmd = _mm256_mul_ps(t_max, det);
    let behind = or(and(det_neg, ge(ts, zero)), and(det_pos, le(ts, zero)));
    let beyond = or(and(det_neg, lt(ts, tmd)), and(det_pos, gt(ts, tmd)));
    let inv_det = _mm256_div_ps(_mm256_set1_ps(1.0), det);
    let t = _mm256_mul_ps(ts, inv_det);
    // The rounding-error bound on t (pbrt-v4 §6.8.4), as in the packet kernels.
    let max3 = |a, b, c| _mm256_max_ps(_mm256_max_ps(abs(a), abs(b)), abs(c));
    let max_zt = max3(z0, z1, z2);
    let max_xt = max3(p0x, p1x, p2x);
    let max_yt = max3(p0y, p1y, p2y);
    let g = |n: i32| _mm256_set1_ps(gamma(n));
    let delta_z = mul(g(3), max_zt);
    let delta_x = mul(g(5), add(max_xt, max_zt));
    let delta_y = mul(g(5), add(max_yt, max_zt));
    let delta_e = mul(
        _mm256_set1_ps(2.0),
        add(
            add(mul(mul(g(2), max_xt), max_yt), mul(delta_y, max_xt)),
            mul(delta_x, max_yt),
        ),
    );
    let max_e = max3(e0, e1, e2);
    let delta_t = mul(
        mul(
            _mm256_set1_ps(3.0),
            add(
                add(mul(mul(g(3), max_e), max_zt), mul(delta_e, max_zt)),
                mul(delta_z, max_e),
            ),
        ),
        abs(inv_det),
    );
    let candidate = and(andnot(behind, and(m, sides)), gt(t, delta_t));
    TriangleLanes {
        accept: and(andnot(beyond, candidate), lt(t, t_max)),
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
    lanes: u32,
}

/// [`super::stream`]'s traversal in eight lanes: the tree's nodes from the root, each
/// visited by the lanes that entered it and that `live(state)` still traces, each child's
/// box tested against `t1(state)`, and each triangle of a leaf handed to `triangle(state,
/// packet, lane, lanes)` with the lanes that reached it and are still live.
#[target_feature(enable = "avx2")]
#[inline]
fn traverse<S>(
    bvh: &WideBvh,
    r: &Rays8,
    root: u32,
    state: &mut S,
    live: impl Fn(&S) -> u32,
    t1: impl Fn(&S) -> __m256,
    mut triangle: impl FnMut(&mut S, &Tri4, usize, u32),
) {
    let Packets::Copies(packets) = &bvh.prims else {
        unreachable!("streams need copied packets")
    };
    // Not zeroed: only entries below `sp` are read, and each was written first.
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
        for i in 0..WIDTH {
            if node.child[i] == EMPTY {
                continue;
            }
            let hit = box_lanes(r, node, i, t1, m);
            if hit == 0 {
                continue;
            }
            let count = leaf_count(node.count[i]) as usize;
            if count == 0 {
                stack[sp].write(Pending {
                    node: node.child[i],
                    lanes: hit,
                });
                sp += 1;
                continue;
            }
            let first = node.child[i] as usize;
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
        }
    }
}

/// A closest-hit stream's state: each lane's closest hit so far (distance, edge functions,
/// reciprocal determinant, primitive), the lanes that found one, and the lanes handed back.
struct Closest {
    best: __m256,
    best_e: [__m256; 3],
    best_inv: __m256,
    /// The primitives' indices, as the bits of f32 lanes (blended as floats).
    best_prim: __m256,
    found: u32,
    redo: u32,
}

impl WideBvh {
    /// Whether [`WideBvh::closest_triangles_many`] and [`WideBvh::any_triangles_many`] trace
    /// this tree as eight-ray streams: the trees [`WideBvh::streams`] takes, on a CPU with
    /// AVX2 that does not prefer AVX-512 (where the sixteen-ray streams run).
    pub(crate) fn streams8(&self) -> bool {
        self.triangles_only()
            && self.kernel == super::Kernel::Avx
            && matches!(self.prims, Packets::Copies(_))
            && !self.nodes.is_empty()
            && self.nodes.len() <= super::stream::STREAM_MAX_NODES
            && std::arch::is_x86_feature_detected!("avx2")
            && !crate::math::lanes::avx512_preferred()
    }

    /// The closest hits of `rays` (1 to 8 of them) below `t_max` into `out`, as
    /// [`WideBvh::closest_hit_triangles`] finds them; returns the lanes (bit per ray) it
    /// leaves to the caller (see the module comment), whose `out` entries are unspecified.
    ///
    /// # Safety
    /// The CPU must support AVX2, and the tree must be one [`WideBvh::streams8`] accepts.
    #[target_feature(enable = "avx2")]
    pub(crate) unsafe fn closest_stream8(
        &self,
        rays: &[&Ray],
        t_max: f32,
        out: &mut [Option<(u32, TriangleHit)>],
    ) -> u32 {
        let n = rays.len();
        // SAFETY: AVX2 (this function's contract).
        let r = unsafe { Rays8::new(rays) };
        let lanes = (1u32 << n) - 1;
        if t_max.is_nan() || t_max <= 0.0 {
            return lanes;
        }
        let mut c = Closest {
            best: _mm256_set1_ps(t_max),
            best_e: [_mm256_setzero_ps(); 3],
            best_inv: _mm256_setzero_ps(),
            best_prim: _mm256_castsi256_ps(_mm256_set1_epi32(-1)),
            found: 0,
            redo: lanes & !r.ok,
        };
        let margin = _mm256_set1_ps(1.0 + 2.0 * NEAR);
        let inf = _mm256_set1_ps(f32::INFINITY);
        traverse(
            self,
            &r,
            lanes & r.ok,
            &mut c,
            |c| !c.redo,
            // Boxes entered beyond a lane's closest hit by more than the margin hold no
            // candidate near it.
            |c| _mm256_mul_ps(c.best, margin),
            |c, p, lane, m| {
                let h = triangle_lanes(&r, p, lane, c.best, m);
                let finite = lt(c.best, inf);
                let gap = abs(_mm256_sub_ps(h.t, c.best));
                let close = le(gap, mul(c.best, _mm256_set1_ps(NEAR)));
                let near = and(and(h.candidate, finite), close);
                c.redo |= bits(or(h.on_edge, near));
                let a = h.accept;
                c.best = _mm256_blendv_ps(c.best, h.t, a);
                for (b, e) in c.best_e.iter_mut().zip(h.e) {
                    *b = _mm256_blendv_ps(*b, e, a);
                }
                c.best_inv = _mm256_blendv_ps(c.best_inv, h.inv_det, a);
                let prim = _mm256_castsi256_ps(_mm256_set1_epi32(p.prim[lane] as i32));
                c.best_prim = _mm256_blendv_ps(c.best_prim, prim, a);
                c.found |= bits(a);
            },
        );
        let (t, inv, prim) = (store(c.best), store(c.best_inv), store(c.best_prim));
        let e = [store(c.best_e[0]), store(c.best_e[1]), store(c.best_e[2])];
        for (l, o) in out.iter_mut().enumerate().take(n) {
            *o = (c.found & (1 << l) != 0).then(|| {
                (
                    prim[l].to_bits(),
                    TriangleHit {
                        t: t[l],
                        b0: e[0][l] * inv[l],
                        b1: e[1][l] * inv[l],
                        b2: e[2][l] * inv[l],
                    },
                )
            });
        }
        c.redo
    }

    /// Whether each `(ray, t_max)` of `rays` (1 to 8 of them) hits a triangle below its
    /// `t_max`, into `out`, as [`WideBvh::any_hit_triangles`] decides; returns the lanes it
    /// leaves to the caller, whose `out` entries are unspecified.
    ///
    /// # Safety
    /// As for [`WideBvh::closest_stream8`].
    #[target_feature(enable = "avx2")]
    pub(crate) unsafe fn any_stream8(&self, rays: &[(&Ray, f32)], out: &mut [bool]) -> u32 {
        let n = rays.len();
        debug_assert!((1..=RAYS).contains(&n));
        let mut refs = [rays[0].0; RAYS];
        let mut extents = [0.0f32; RAYS];
        for (k, &(ray, t)) in rays.iter().enumerate() {
            (refs[k], extents[k]) = (ray, t);
        }
        // SAFETY: AVX2 (this function's contract).
        let r = unsafe { Rays8::new(&refs[..n]) };
        // SAFETY: 8 floats.
        let t_max = unsafe { _mm256_loadu_ps(extents.as_ptr()) };
        let lanes = (1u32 << n) - 1;
        // NaN or non-positive extents: the per-ray traversal returns at once; left to it.
        let positive = bits(gt(t_max, _mm256_setzero_ps())) & lanes;
        // (lanes handed back, lanes that hit)
        let mut state: (u32, u32) = (lanes & !(r.ok & positive), 0);
        traverse(
            self,
            &r,
            lanes & !state.0,
            &mut state,
            |&(redo, hit)| !(redo | hit),
            |_| t_max,
            |(redo, hit), p, lane, m| {
                let h = triangle_lanes(&r, p, lane, t_max, m);
                let on_edge = bits(h.on_edge);
                *redo |= on_edge;
                *hit |= bits(h.accept) & !on_edge;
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
