//! Leaf packets of four triangles in structure-of-arrays layout, tested against one ray with
//! one SIMD instruction sequence (Wald et al. 2008 §4; Embree's `Triangle4`).
//!
//! The test is pbrt-v4's watertight one ([`WatertightRay::intersect`]), lane by lane with the
//! same IEEE operations in the same order, so every lane's decision, distance and barycentrics
//! are bit-identical to the scalar test's. The per-ray axis permutation costs nothing here: it
//! only chooses which rows of the packet are loaded as x, y and z. Edge functions are f32; the
//! rare packet where one rounds to zero recomputes those lanes in f64, two lanes per SSE2
//! register, as the scalar test does.
//!
//! Lanes are visited as consecutive scalar tests would visit them: a lane whose distance
//! passed against the packet's starting `t_max` is re-checked against the `t_max` lowered by
//! earlier lanes of the same packet (the only condition that depends on it), so the closest
//! hit, and the lane chosen among equal distances, are exactly the scalar loop's.

use super::OTHER;
use crate::shape::triangle::{TriangleHit, WatertightRay};
use glam::Vec3;

/// Lanes per packet.
pub const LANES: usize = 4;

/// Marks an unused lane (the last packet of a leaf whose size is not a multiple of four).
/// Its vertices are NaN, which no lane test accepts.
pub(crate) const PAD: u32 = u32::MAX;

/// A triangle handed to the BVH build: its vertices and, when it belongs to an indexed mesh,
/// `(mesh, vertex indices)`, so that its vertices are stored once for all triangles sharing
/// them (`mesh` is a small dense id, such as the mesh's index in the scene; equal ids and
/// indices must mean equal positions).
#[derive(Clone, Copy, Debug)]
pub struct TriangleRef {
    pub v: [Vec3; 3],
    pub shared: Option<(u32, [u32; 3])>,
}

impl From<[Vec3; 3]> for TriangleRef {
    fn from(v: [Vec3; 3]) -> Self {
        TriangleRef { v, shared: None }
    }
}

/// A packet of four triangles in the [`Layout::Shared`] layout: `v[vertex][lane]` is the index of that vertex in the
/// BVH's [`Vertices`], then each lane's primitive index ([`OTHER`] set for a primitive that is
/// not a stored triangle, [`PAD`] for an unused lane; both point at the NaN vertex 0). 64
/// bytes, one cache line: 16 per lane, where a copy of the vertices would take 36.
#[derive(Clone, Copy, Debug)]
#[repr(C, align(64))]
pub(crate) struct Tri4i {
    pub v: [[u32; LANES]; 3],
    pub prim: [u32; LANES],
}

const _: () = assert!(std::mem::size_of::<Tri4i>() == 64);

impl Tri4i {
    pub(crate) const EMPTY: Tri4i = Tri4i {
        v: [[0; LANES]; 3],
        prim: [PAD; LANES],
    };
}

/// The vertex positions a BVH's packets index: three floats per vertex; vertex 0 is NaN (no
/// lane test accepts it), and one float of padding at the end lets a 16-byte load read the
/// last vertex. Vertices shared by triangles of one mesh are stored once, in the order the
/// leaves first use them, so a leaf's vertices sit close together.
#[derive(Clone, Debug)]
pub(crate) struct Vertices(Vec<f32>);

impl Vertices {
    /// The vertices in `coords`: the NaN vertex, three floats per vertex, one of padding.
    pub(crate) fn from_coords(coords: Vec<f32>) -> Vertices {
        debug_assert!(coords.len() % 3 == 1 && coords[..3].iter().all(|c| c.is_nan()));
        debug_assert_eq!(coords.last(), Some(&0.0));
        Vertices(coords)
    }

    pub(crate) fn as_slice(&self) -> &[f32] {
        &self.0
    }

    pub(crate) fn memory_bytes(&self) -> usize {
        self.0.capacity() * std::mem::size_of::<f32>()
    }

    /// Where vertex `i`'s coordinates start (for prefetching; not dereferenced).
    #[inline(always)]
    pub(crate) fn ptr(&self, i: u32) -> *const f32 {
        self.0.as_ptr().wrapping_add(3 * i as usize)
    }

    #[inline(always)]
    pub(crate) fn get(&self, i: u32) -> Vec3 {
        let i = 3 * i as usize;
        Vec3::new(self.0[i], self.0[i + 1], self.0[i + 2])
    }
}

/// Four triangles' vertices, stored (the [`Layout::Copies`] packets) or gathered for one test:
/// `v[vertex][axis]` holds that coordinate of the four lanes' vertices (structure of arrays),
/// then each lane's primitive index ([`OTHER`] set for a primitive that is not a stored
/// triangle, [`PAD`] for an unused lane; their vertices are NaN). 160 bytes, 40 per lane.
#[derive(Clone, Copy, Debug)]
#[repr(C, align(32))]
pub(crate) struct Tri4 {
    pub v: [[[f32; LANES]; 3]; 3],
    pub prim: [u32; LANES],
}

const _: () = assert!(std::mem::size_of::<Tri4>() == 160);

/// How a wide BVH stores its leaves' triangles.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Layout {
    /// Each packet holds copies of its four triangles' vertices ([`Tri4`], 40 bytes per
    /// triangle): one contiguous read per packet, the fastest to trace.
    #[default]
    Copies,
    /// Each packet holds vertex indices into one array of the BVH's vertices, shared vertices
    /// stored once ([`Tri4i`], 16 bytes per triangle plus 12 per vertex: about 22 per
    /// triangle for a closed mesh): a gather and a second memory access per packet, for about
    /// 35 % less BVH memory (Embree's compact `Triangle4i` layout is the same trade).
    Shared,
}

/// Scenes of this many triangles or more get [`Layout::Shared`] by default. The copies add
/// about 19 bytes per triangle (51.6 against 32.5 B/tri of BVH on the 1.31M icosphere), so
/// from a million triangles on they cost 20 MB and more, and the default layout would miss
/// the 64 B/tri budget a large mesh is held to (issue 5: 69.6 B/tri with the mesh itself,
/// 50.5 shared); below, memory is small and the copies' 10–15 % faster traversal wins
/// (measurements in benches/README.md).
pub const SHARED_LAYOUT_FROM: usize = 1 << 20;

impl Layout {
    /// The layout the default `AccelKind::Bvh` uses for a BVH over `n` primitives.
    pub fn for_triangles(n: usize) -> Layout {
        if n >= SHARED_LAYOUT_FROM {
            Layout::Shared
        } else {
            Layout::Copies
        }
    }
}

impl Tri4 {
    pub(crate) const EMPTY: Tri4 = Tri4 {
        v: [[[f32::NAN; LANES]; 3]; 3],
        prim: [PAD; LANES],
    };

    /// Stores `v` (a triangle's vertices, or `None` for another primitive) in lane `lane`.
    pub(crate) fn set(&mut self, lane: usize, prim: u32, v: Option<[Vec3; 3]>) {
        match v {
            Some(v) => {
                for (k, p) in v.iter().enumerate() {
                    for a in 0..3 {
                        self.v[k][a][lane] = p[a];
                    }
                }
                self.prim[lane] = prim;
            }
            None => self.prim[lane] = prim | OTHER,
        }
    }

    /// Lane `lane`'s vertices.
    #[inline(always)]
    pub(crate) fn vertices(&self, lane: usize) -> [Vec3; 3] {
        let p = |k: usize| Vec3::new(self.v[k][0][lane], self.v[k][1][lane], self.v[k][2][lane]);
        [p(0), p(1), p(2)]
    }

    /// Whether lane `lane` holds a stored triangle.
    #[inline(always)]
    pub(crate) fn is_triangle(&self, lane: usize) -> bool {
        self.prim[lane] & OTHER == 0
    }
}

/// The packet's vertices, lane by lane.
#[inline(always)]
pub(crate) fn gather_scalar(p: &Tri4i, verts: &Vertices) -> Tri4 {
    let mut out = Tri4 {
        v: [[[0.0; LANES]; 3]; 3],
        prim: p.prim,
    };
    for k in 0..3 {
        for lane in 0..LANES {
            let v = verts.get(p.v[k][lane]);
            for a in 0..3 {
                out.v[k][a][lane] = v[a];
            }
        }
    }
    out
}

/// The closest hit of the packet's triangles with `t < *t_max` as a scalar loop over the lanes
/// would find it, lowering `*t_max` at each accepted lane: returns the last accepted lane (the
/// closest) and its hit. With `any`, returns at the first accepted lane.
#[inline(always)]
pub(crate) fn intersect4_scalar(
    r: &WatertightRay,
    p: &Tri4,
    t_max: &mut f32,
    any: bool,
) -> Option<(usize, TriangleHit)> {
    let mut best = None;
    for lane in 0..LANES {
        if !p.is_triangle(lane) {
            continue;
        }
        let [a, b, c] = p.vertices(lane);
        if let Some(h) = r.intersect(*t_max, a, b, c) {
            *t_max = h.t;
            best = Some((lane, h));
            if any {
                break;
            }
        }
    }
    best
}

/// Packets 0 and 1 of a pair tested one after the other by `test(packet, t_max)`, as a scalar
/// loop over their lanes would: the second packet's lanes numbered 4–7, and not tested once
/// `any` has a hit. The reference order the eight-lane test reproduces.
#[inline(always)]
pub(crate) fn in_sequence(
    t_max: &mut f32,
    any: bool,
    mut test: impl FnMut(usize, &mut f32) -> Option<(usize, TriangleHit)>,
) -> Option<(usize, TriangleHit)> {
    let first = test(0, t_max);
    if any && first.is_some() {
        return first;
    }
    test(1, t_max).map(|(lane, h)| (lane + LANES, h)).or(first)
}

/// The SSE2 version of [`intersect4_scalar`] (same result, bit for bit).
#[cfg(target_arch = "x86_64")]
#[inline(always)]
pub(crate) fn intersect4_sse(
    r: &WatertightRay,
    p: &Tri4,
    t_max: &mut f32,
    any: bool,
) -> Option<(usize, TriangleHit)> {
    use std::arch::x86_64::*;
    // SAFETY: SSE is part of the x86_64 baseline; the loads read 16-byte rows of a
    // 16-byte-aligned `Tri4` at 16-byte offsets.
    let rows = unsafe { p.v.map(|k| k.map(|a| _mm_load_ps(a.as_ptr()))) };
    intersect_rows_sse(r, &rows, t_max, any)
}

/// [`intersect4_sse`] of a [`Tri4i`] packet: its vertices are gathered into registers (four
/// 16-byte loads and a 4×4 transpose per vertex slot) and tested without a round trip through
/// memory.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
pub(crate) fn intersect4i_sse(
    r: &WatertightRay,
    p: &Tri4i,
    verts: &Vertices,
    t_max: &mut f32,
    any: bool,
) -> Option<(usize, TriangleHit)> {
    use std::arch::x86_64::*;
    let base = verts.0.as_ptr();
    let n = verts.0.len();
    let slot = |k: usize| {
        // SAFETY: every index in a packet numbers a stored vertex (or is 0), so
        // floats `3i..3i + 4` exist (the array keeps one float of padding after the last
        // vertex); SSE is part of the x86_64 baseline.
        unsafe {
            let load = |lane: usize| {
                let i = 3 * p.v[k][lane] as usize;
                debug_assert!(i + 4 <= n);
                _mm_loadu_ps(base.add(i))
            };
            let (a0, a1, a2, a3) = (load(0), load(1), load(2), load(3));
            let t0 = _mm_unpacklo_ps(a0, a1); // x0 x1 y0 y1
            let t1 = _mm_unpacklo_ps(a2, a3); // x2 x3 y2 y3
            let t2 = _mm_unpackhi_ps(a0, a1); // z0 z1 . .
            let t3 = _mm_unpackhi_ps(a2, a3); // z2 z3 . .
            [
                _mm_movelh_ps(t0, t1),
                _mm_movehl_ps(t1, t0),
                _mm_movelh_ps(t2, t3),
            ]
        }
    };
    let _ = n;
    intersect_rows_sse(r, &[slot(0), slot(1), slot(2)], t_max, any)
}

/// The packet test on vertex rows in registers (`rows[vertex][axis]`): dispatches once on the
/// ray's dominant axis so that the permutation is a choice of registers at compile time.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn intersect_rows_sse(
    r: &WatertightRay,
    rows: &[[std::arch::x86_64::__m128; 3]; 3],
    t_max: &mut f32,
    any: bool,
) -> Option<(usize, TriangleHit)> {
    if !r.valid {
        return None;
    }
    // kx, ky follow kz cyclically (`WatertightRay::new`).
    match r.kz {
        0 => intersect_perm_sse::<1, 2, 0>(r, rows, t_max, any),
        1 => intersect_perm_sse::<2, 0, 1>(r, rows, t_max, any),
        _ => intersect_perm_sse::<0, 1, 2>(r, rows, t_max, any),
    }
}

#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn intersect_perm_sse<const KX: usize, const KY: usize, const KZ: usize>(
    r: &WatertightRay,
    rows: &[[std::arch::x86_64::__m128; 3]; 3],
    t_max: &mut f32,
    any: bool,
) -> Option<(usize, TriangleHit)> {
    use crate::math::gamma;
    use std::arch::x86_64::*;
    debug_assert_eq!((r.kx as usize, r.ky as usize, r.kz as usize), (KX, KY, KZ));
    // SAFETY: SSE and SSE2 are part of the x86_64 baseline (register-only arithmetic and
    // stores to local arrays).
    unsafe {
        let o = [r.o.x, r.o.y, r.o.z];
        let (ox, oy, oz) = (_mm_set1_ps(o[KX]), _mm_set1_ps(o[KY]), _mm_set1_ps(o[KZ]));
        let (sx, sy, sz) = (_mm_set1_ps(r.sx), _mm_set1_ps(r.sy), _mm_set1_ps(r.sz));
        // Translate to the ray origin, permute (register choice), shear x and y.
        let vertex = |k: usize| {
            let z = _mm_sub_ps(rows[k][KZ], oz);
            let x = _mm_add_ps(_mm_sub_ps(rows[k][KX], ox), _mm_mul_ps(sx, z));
            let y = _mm_add_ps(_mm_sub_ps(rows[k][KY], oy), _mm_mul_ps(sy, z));
            (x, y, z)
        };
        let (p0x, p0y, p0z) = vertex(0);
        let (p1x, p1y, p1z) = vertex(1);
        let (p2x, p2y, p2z) = vertex(2);

        let dop = |a: __m128, b: __m128, c: __m128, d: __m128| {
            _mm_sub_ps(_mm_mul_ps(a, b), _mm_mul_ps(c, d))
        };
        let mut e0 = dop(p1x, p2y, p1y, p2x);
        let mut e1 = dop(p2x, p0y, p2y, p0x);
        let mut e2 = dop(p0x, p1y, p0y, p1x);
        let zero = _mm_setzero_ps();
        let on_edge = _mm_or_ps(
            _mm_or_ps(_mm_cmpeq_ps(e0, zero), _mm_cmpeq_ps(e1, zero)),
            _mm_cmpeq_ps(e2, zero),
        );
        if _mm_movemask_ps(on_edge) != 0 {
            // a·b − c·d in f64, two lanes at a time, for the lanes with an edge function of 0.
            let dop64 = |a: __m128, b: __m128, c: __m128, d: __m128| {
                let lo = |v: __m128| _mm_cvtps_pd(v);
                let hi = |v: __m128| _mm_cvtps_pd(_mm_movehl_ps(v, v));
                let l = _mm_sub_pd(_mm_mul_pd(lo(a), lo(b)), _mm_mul_pd(lo(c), lo(d)));
                let h = _mm_sub_pd(_mm_mul_pd(hi(a), hi(b)), _mm_mul_pd(hi(c), hi(d)));
                _mm_movelh_ps(_mm_cvtpd_ps(l), _mm_cvtpd_ps(h))
            };
            let blend = |f64v: __m128, f32v: __m128| {
                _mm_or_ps(_mm_and_ps(on_edge, f64v), _mm_andnot_ps(on_edge, f32v))
            };
            e0 = blend(dop64(p1x, p2y, p1y, p2x), e0);
            e1 = blend(dop64(p2x, p0y, p2y, p0x), e1);
            e2 = blend(dop64(p0x, p1y, p0y, p1x), e2);
        }

        let any_neg = _mm_or_ps(
            _mm_or_ps(_mm_cmplt_ps(e0, zero), _mm_cmplt_ps(e1, zero)),
            _mm_cmplt_ps(e2, zero),
        );
        let any_pos = _mm_or_ps(
            _mm_or_ps(_mm_cmpgt_ps(e0, zero), _mm_cmpgt_ps(e1, zero)),
            _mm_cmpgt_ps(e2, zero),
        );
        let det = _mm_add_ps(_mm_add_ps(e0, e1), e2);
        let det_neg = _mm_cmplt_ps(det, zero);
        let det_pos = _mm_cmpgt_ps(det, zero);
        // Edge signs agree, and det is neither 0 nor NaN.
        let mut ok = _mm_andnot_ps(_mm_and_ps(any_neg, any_pos), _mm_or_ps(det_neg, det_pos));
        if _mm_movemask_ps(ok) == 0 {
            return None;
        }

        let (z0, z1, z2) = (
            _mm_mul_ps(p0z, sz),
            _mm_mul_ps(p1z, sz),
            _mm_mul_ps(p2z, sz),
        );
        let ts = _mm_add_ps(
            _mm_add_ps(_mm_mul_ps(e0, z0), _mm_mul_ps(e1, z1)),
            _mm_mul_ps(e2, z2),
        );
        let tmax = _mm_set1_ps(*t_max);
        let tmd = _mm_mul_ps(tmax, det);
        let reject_neg = _mm_and_ps(
            det_neg,
            _mm_or_ps(_mm_cmpge_ps(ts, zero), _mm_cmplt_ps(ts, tmd)),
        );
        let reject_pos = _mm_and_ps(
            det_pos,
            _mm_or_ps(_mm_cmple_ps(ts, zero), _mm_cmpgt_ps(ts, tmd)),
        );
        ok = _mm_andnot_ps(_mm_or_ps(reject_neg, reject_pos), ok);
        let inv_det = _mm_div_ps(_mm_set1_ps(1.0), det);
        let t = _mm_mul_ps(ts, inv_det);
        // t is not NaN and t < t_max.
        ok = _mm_and_ps(ok, _mm_cmplt_ps(t, tmax));
        if _mm_movemask_ps(ok) == 0 {
            return None;
        }

        // t must exceed a conservative bound on its rounding error (pbrt-v4 §6.8.4).
        let abs = |v: __m128| _mm_andnot_ps(_mm_set1_ps(-0.0), v);
        let max3 = |a: __m128, b: __m128, c: __m128| _mm_max_ps(_mm_max_ps(abs(a), abs(b)), abs(c));
        let max_zt = max3(z0, z1, z2);
        let max_xt = max3(p0x, p1x, p2x);
        let max_yt = max3(p0y, p1y, p2y);
        let g = |n: i32| _mm_set1_ps(gamma(n));
        let delta_z = _mm_mul_ps(g(3), max_zt);
        let delta_x = _mm_mul_ps(g(5), _mm_add_ps(max_xt, max_zt));
        let delta_y = _mm_mul_ps(g(5), _mm_add_ps(max_yt, max_zt));
        let delta_e = _mm_mul_ps(
            _mm_set1_ps(2.0),
            _mm_add_ps(
                _mm_add_ps(
                    _mm_mul_ps(_mm_mul_ps(g(2), max_xt), max_yt),
                    _mm_mul_ps(delta_y, max_xt),
                ),
                _mm_mul_ps(delta_x, max_yt),
            ),
        );
        let max_e = max3(e0, e1, e2);
        let delta_t = _mm_mul_ps(
            _mm_mul_ps(
                _mm_set1_ps(3.0),
                _mm_add_ps(
                    _mm_add_ps(
                        _mm_mul_ps(_mm_mul_ps(g(3), max_e), max_zt),
                        _mm_mul_ps(delta_e, max_zt),
                    ),
                    _mm_mul_ps(delta_z, max_e),
                ),
            ),
            abs(inv_det),
        );
        ok = _mm_and_ps(ok, _mm_cmpgt_ps(t, delta_t));
        let mut mask = _mm_movemask_ps(ok) as u32;
        if mask == 0 {
            return None;
        }

        let store = |v: __m128| {
            let mut a = [0.0f32; LANES];
            _mm_storeu_ps(a.as_mut_ptr(), v);
            a
        };
        let (t, ts, det, inv) = (store(t), store(ts), store(det), store(inv_det));
        let (e0, e1, e2) = (store(e0), store(e1), store(e2));
        let mut best = None;
        while mask != 0 {
            let i = mask.trailing_zeros() as usize;
            mask &= mask - 1;
            // Re-check what depends on t_max against the t_max lowered by earlier lanes.
            let tmd = *t_max * det[i];
            if (det[i] < 0.0 && ts[i] < tmd) || (det[i] > 0.0 && ts[i] > tmd) || t[i] >= *t_max {
                continue;
            }
            *t_max = t[i];
            best = Some((
                i,
                TriangleHit {
                    t: t[i],
                    b0: e0[i] * inv[i],
                    b1: e1[i] * inv[i],
                    b2: e2[i] * inv[i],
                },
            ));
            if any {
                break;
            }
        }
        best
    }
}

/// Two consecutive packets of a leaf tested as eight AVX lanes (packet `p0`'s lanes 0–3, then
/// `p1`'s as 4–7): the same IEEE operations as [`intersect4_sse`] on each lane, and the lanes
/// visited in the order the two SSE tests would visit them, so the result (lane, hit, lowered
/// `t_max`) is bit-identical to testing `p0` and then `p1`. A packet pair where an edge
/// function rounds to zero takes exactly that path (the f64 recomputation stays in SSE).
///
/// # Safety
/// The CPU must support AVX.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
#[inline]
pub(crate) unsafe fn intersect8_avx(
    r: &WatertightRay,
    p0: &Tri4,
    p1: &Tri4,
    t_max: &mut f32,
    any: bool,
) -> Option<(usize, TriangleHit)> {
    use std::arch::x86_64::*;
    if !r.valid {
        return None;
    }
    // SAFETY: `Tri4` is 32-byte aligned with 16-byte rows at 16-byte offsets.
    let row = |k: usize, a: usize| unsafe {
        _mm256_loadu2_m128(p1.v[k][a].as_ptr(), p0.v[k][a].as_ptr())
    };
    let rows = [
        [row(0, 0), row(0, 1), row(0, 2)],
        [row(1, 0), row(1, 1), row(1, 2)],
        [row(2, 0), row(2, 1), row(2, 2)],
    ];
    // SAFETY (all three): AVX is available (this function's contract). The body returns
    // `None` before it lowers `t_max`.
    let found = unsafe {
        match r.kz {
            0 => intersect_perm_avx::<1, 2, 0>(r, &rows, t_max, any),
            1 => intersect_perm_avx::<2, 0, 1>(r, &rows, t_max, any),
            _ => intersect_perm_avx::<0, 1, 2>(r, &rows, t_max, any),
        }
    };
    match found {
        Some(hit) => hit,
        // An edge function of 0 somewhere: the SSE path, packet by packet.
        None => in_sequence(t_max, any, |k, t| intersect4_sse(r, [p0, p1][k], t, any)),
    }
}

/// The eight-lane body of [`intersect8_avx`]: `None` when an edge function is exactly zero in
/// some lane (the caller then takes the SSE path), else the result.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
#[inline]
unsafe fn intersect_perm_avx<const KX: usize, const KY: usize, const KZ: usize>(
    r: &WatertightRay,
    rows: &[[std::arch::x86_64::__m256; 3]; 3],
    t_max: &mut f32,
    any: bool,
) -> Option<Option<(usize, TriangleHit)>> {
    use crate::math::gamma;
    use std::arch::x86_64::*;
    debug_assert_eq!((r.kx as usize, r.ky as usize, r.kz as usize), (KX, KY, KZ));
    // The comparisons are the ordered ones of the SSE test (`cmpltps` and friends: false
    // when either side is NaN).
    let lt = |a: __m256, b: __m256| _mm256_cmp_ps::<_CMP_LT_OQ>(a, b);
    let gt = |a: __m256, b: __m256| _mm256_cmp_ps::<_CMP_GT_OQ>(a, b);
    let le = |a: __m256, b: __m256| _mm256_cmp_ps::<_CMP_LE_OQ>(a, b);
    let ge = |a: __m256, b: __m256| _mm256_cmp_ps::<_CMP_GE_OQ>(a, b);
    let eq = |a: __m256, b: __m256| _mm256_cmp_ps::<_CMP_EQ_OQ>(a, b);
    let o = [r.o.x, r.o.y, r.o.z];
    let (ox, oy, oz) = (
        _mm256_set1_ps(o[KX]),
        _mm256_set1_ps(o[KY]),
        _mm256_set1_ps(o[KZ]),
    );
    let (sx, sy, sz) = (
        _mm256_set1_ps(r.sx),
        _mm256_set1_ps(r.sy),
        _mm256_set1_ps(r.sz),
    );
    let vertex = |k: usize| {
        let z = _mm256_sub_ps(rows[k][KZ], oz);
        let x = _mm256_add_ps(_mm256_sub_ps(rows[k][KX], ox), _mm256_mul_ps(sx, z));
        let y = _mm256_add_ps(_mm256_sub_ps(rows[k][KY], oy), _mm256_mul_ps(sy, z));
        (x, y, z)
    };
    let (p0x, p0y, p0z) = vertex(0);
    let (p1x, p1y, p1z) = vertex(1);
    let (p2x, p2y, p2z) = vertex(2);
    let dop = |a: __m256, b: __m256, c: __m256, d: __m256| {
        _mm256_sub_ps(_mm256_mul_ps(a, b), _mm256_mul_ps(c, d))
    };
    let e0 = dop(p1x, p2y, p1y, p2x);
    let e1 = dop(p2x, p0y, p2y, p0x);
    let e2 = dop(p0x, p1y, p0y, p1x);
    let zero = _mm256_setzero_ps();
    let on_edge = _mm256_or_ps(_mm256_or_ps(eq(e0, zero), eq(e1, zero)), eq(e2, zero));
    if _mm256_movemask_ps(on_edge) != 0 {
        return None;
    }
    let any_neg = _mm256_or_ps(_mm256_or_ps(lt(e0, zero), lt(e1, zero)), lt(e2, zero));
    let any_pos = _mm256_or_ps(_mm256_or_ps(gt(e0, zero), gt(e1, zero)), gt(e2, zero));
    let det = _mm256_add_ps(_mm256_add_ps(e0, e1), e2);
    let det_neg = lt(det, zero);
    let det_pos = gt(det, zero);
    let mut ok = _mm256_andnot_ps(
        _mm256_and_ps(any_neg, any_pos),
        _mm256_or_ps(det_neg, det_pos),
    );
    if _mm256_movemask_ps(ok) == 0 {
        return Some(None);
    }
    let (z0, z1, z2) = (
        _mm256_mul_ps(p0z, sz),
        _mm256_mul_ps(p1z, sz),
        _mm256_mul_ps(p2z, sz),
    );
    let ts = _mm256_add_ps(
        _mm256_add_ps(_mm256_mul_ps(e0, z0), _mm256_mul_ps(e1, z1)),
        _mm256_mul_ps(e2, z2),
    );
    let tmax = _mm256_set1_ps(*t_max);
    let tmd = _mm256_mul_ps(tmax, det);
    let reject_neg = _mm256_and_ps(det_neg, _mm256_or_ps(ge(ts, zero), lt(ts, tmd)));
    let reject_pos = _mm256_and_ps(det_pos, _mm256_or_ps(le(ts, zero), gt(ts, tmd)));
    ok = _mm256_andnot_ps(_mm256_or_ps(reject_neg, reject_pos), ok);
    let inv_det = _mm256_div_ps(_mm256_set1_ps(1.0), det);
    let t = _mm256_mul_ps(ts, inv_det);
    ok = _mm256_and_ps(ok, lt(t, tmax));
    if _mm256_movemask_ps(ok) == 0 {
        return Some(None);
    }
    // The rounding-error bound on t (pbrt-v4 §6.8.4), as in the SSE test.
    let abs = |v: __m256| _mm256_andnot_ps(_mm256_set1_ps(-0.0), v);
    let max3 =
        |a: __m256, b: __m256, c: __m256| _mm256_max_ps(_mm256_max_ps(abs(a), abs(b)), abs(c));
    let max_zt = max3(z0, z1, z2);
    let max_xt = max3(p0x, p1x, p2x);
    let max_yt = max3(p0y, p1y, p2y);
    let g = |n: i32| _mm256_set1_ps(gamma(n));
    let delta_z = _mm256_mul_ps(g(3), max_zt);
    let delta_x = _mm256_mul_ps(g(5), _mm256_add_ps(max_xt, max_zt));
    let delta_y = _mm256_mul_ps(g(5), _mm256_add_ps(max_yt, max_zt));
    let delta_e = _mm256_mul_ps(
        _mm256_set1_ps(2.0),
        _mm256_add_ps(
            _mm256_add_ps(
                _mm256_mul_ps(_mm256_mul_ps(g(2), max_xt), max_yt),
                _mm256_mul_ps(delta_y, max_xt),
            ),
            _mm256_mul_ps(delta_x, max_yt),
        ),
    );
    let max_e = max3(e0, e1, e2);
    let delta_t = _mm256_mul_ps(
        _mm256_mul_ps(
            _mm256_set1_ps(3.0),
            _mm256_add_ps(
                _mm256_add_ps(
                    _mm256_mul_ps(_mm256_mul_ps(g(3), max_e), max_zt),
                    _mm256_mul_ps(delta_e, max_zt),
                ),
                _mm256_mul_ps(delta_z, max_e),
            ),
        ),
        abs(inv_det),
    );
    ok = _mm256_and_ps(ok, gt(t, delta_t));
    let mut mask = _mm256_movemask_ps(ok) as u32;
    if mask == 0 {
        return Some(None);
    }
    let store = |v: __m256| {
        let mut a = [0.0f32; 2 * LANES];
        // SAFETY: eight floats into an eight-float array.
        unsafe { _mm256_storeu_ps(a.as_mut_ptr(), v) };
        a
    };
    let (t, ts, det, inv) = (store(t), store(ts), store(det), store(inv_det));
    let (e0, e1, e2) = (store(e0), store(e1), store(e2));
    let mut best = None;
    while mask != 0 {
        let i = mask.trailing_zeros() as usize;
        mask &= mask - 1;
        // Re-check what depends on t_max against the t_max lowered by earlier lanes.
        let tmd = *t_max * det[i];
        if (det[i] < 0.0 && ts[i] < tmd) || (det[i] > 0.0 && ts[i] > tmd) || t[i] >= *t_max {
            continue;
        }
        *t_max = t[i];
        best = Some((
            i,
            TriangleHit {
                t: t[i],
                b0: e0[i] * inv[i],
                b1: e1[i] * inv[i],
                b2: e2[i] * inv[i],
            },
        ));
        if any {
            break;
        }
    }
    Some(best)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::accel::bvh::tests::Rng;

    /// Packets of triangles that share vertices and edges (a fan), some lanes padded or
    /// marked as other primitives, against rays aimed at vertices, edge midpoints and random
    /// points, with `t_max` values around the hits: the SSE packet test must agree with the
    /// lane-by-lane scalar test bit for bit (lane, t, barycentrics, lowered t_max).
    #[cfg(target_arch = "x86_64")]
    #[test]
    fn sse_packet_test_matches_the_scalar_lane_loop() {
        let mut rng = Rng::new(7);
        let mut v3 = |s: f32| Vec3::new(rng.range(-s, s), rng.range(-s, s), rng.range(-s, s));
        let mut checked = 0;
        let mut hits = 0;
        for case in 0..4000 {
            let centre = v3(1.0);
            let ring: Vec<Vec3> = (0..5).map(|_| centre + v3(1.0)).collect();
            let mut p = Tri4::EMPTY;
            let mut tris = Vec::new();
            for lane in 0..LANES {
                let t = [centre, ring[lane], ring[lane + 1]];
                match (case + lane) % 7 {
                    0 => p.set(lane, lane as u32, None),
                    1 if lane > 0 => {} // padding
                    _ => {
                        p.set(lane, lane as u32, Some(t));
                        tris.push(t);
                    }
                }
            }
            let o = v3(3.0);
            for target in 0..6 {
                let aim = match target {
                    0 => centre,
                    1 => ring[1],
                    2 => (centre + ring[2]) * 0.5,
                    3 => (ring[1] + ring[2]) * 0.5,
                    _ => centre + v3(0.5),
                };
                let r = WatertightRay::new(o, aim - o);
                for t_max in [f32::INFINITY, 1.0, 0.999_999, 1.000_001, 0.5, 2.0] {
                    for any in [false, true] {
                        let (mut ts, mut tv) = (t_max, t_max);
                        let s = intersect4_scalar(&r, &p, &mut ts, any);
                        let v = intersect4_sse(&r, &p, &mut tv, any);
                        assert_eq!(s, v, "case {case} target {target} t_max {t_max}");
                        assert_eq!(ts.to_bits(), tv.to_bits());
                        checked += 1;
                        hits += s.is_some() as u32;
                    }
                }
            }
        }
        // The cases must exercise both outcomes.
        assert!(hits > checked / 10 && hits < checked, "{hits} of {checked}");
    }

    /// The eight-lane AVX test of two packets against the scalar lane loop over both, in
    /// order, on fans like the SSE test's: rays through shared vertices and edges make edge
    /// functions exactly zero (the SSE fallback), the others take the AVX lanes; the lane
    /// found, the hit and the lowered t_max must agree bit for bit.
    #[cfg(target_arch = "x86_64")]
    #[test]
    fn avx_pair_test_matches_the_scalar_lane_loop() {
        if !std::arch::is_x86_feature_detected!("avx") {
            return;
        }
        let mut rng = Rng::new(11);
        let mut v3 = |s: f32| Vec3::new(rng.range(-s, s), rng.range(-s, s), rng.range(-s, s));
        let (mut checked, mut hits, mut second) = (0, 0, 0);
        for case in 0..3000 {
            let centre = v3(1.0);
            let ring: Vec<Vec3> = (0..9).map(|_| centre + v3(1.0)).collect();
            let mut p = [Tri4::EMPTY, Tri4::EMPTY];
            for lane in 0..2 * LANES {
                let t = [centre, ring[lane], ring[lane + 1]];
                let (k, l) = (lane / LANES, lane % LANES);
                match (case + lane) % 9 {
                    0 => p[k].set(l, lane as u32, None),
                    1 if lane > 0 => {} // padding
                    _ => p[k].set(l, lane as u32, Some(t)),
                }
            }
            // Every fourth case starts on a lane's triangle, where only the error bound on t
            // rejects the self-hit.
            let on = (case / 2 % LANES) + LANES * (case % 2);
            let o = if case % 4 == 3 {
                0.2 * centre + 0.3 * ring[on] + 0.5 * ring[on + 1]
            } else {
                v3(3.0)
            };
            for target in 0..7 {
                let aim = match target {
                    0 => centre,
                    1 => ring[5],
                    2 => (centre + ring[6]) * 0.5,
                    3 => (ring[1] + ring[2]) * 0.5,
                    _ => centre + v3(0.5),
                };
                let r = WatertightRay::new(o, aim - o);
                for t_max in [f32::INFINITY, 1.0, 0.999_999, 1.000_001, 0.5, 2.0] {
                    for any in [false, true] {
                        let (mut ts, mut tv) = (t_max, t_max);
                        let s =
                            in_sequence(&mut ts, any, |k, t| intersect4_scalar(&r, &p[k], t, any));
                        // SAFETY: AVX was detected above.
                        let v = unsafe { intersect8_avx(&r, &p[0], &p[1], &mut tv, any) };
                        assert_eq!(s, v, "case {case} target {target} t_max {t_max}");
                        assert_eq!(ts.to_bits(), tv.to_bits());
                        checked += 1;
                        hits += s.is_some() as u32;
                        second += matches!(s, Some((l, _)) if l >= LANES) as u32;
                    }
                }
            }
        }
        assert!(hits > checked / 10 && hits < checked, "{hits} of {checked}");
        assert!(
            second > hits / 10,
            "the second packet won {second} of {hits}"
        );
    }
}
