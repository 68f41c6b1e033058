//! Ordered traversal of the wide BVH: the children a node's SIMD box test hits are sorted
//! by entry distance and pushed far to near on a fixed stack with their distances; popped
//! entries farther than the closest hit so far are skipped without touching memory. Shadow
//! rays (any hit) skip the sort and return at the first hit.

#[cfg(target_arch = "x86_64")]
use super::simd::{AvxTest, SseTest};
use super::simd::{BoxTest, RayBoxes, ScalarTest};
use super::tri4::{LANES, PAD};
use super::Packets;
use super::{leaf_count, vertex_hint, Kernel, WideBvh, WideNode, EMPTY, OTHER, STACK, WIDTH};
use crate::accel::TraversalStats;
use crate::geometry::Ray;
use crate::prefetch::prefetch_line;
use crate::shape::triangle::{TriangleHit, WatertightRay};
use std::mem::MaybeUninit;

/// Cache lines of vertices fetched ahead for a shared-layout leaf (see
/// [`WideBvh::prefetch_vertices`]).
const VERTEX_LINES: usize = 2;

#[derive(Clone, Copy, Default)]
struct Entry {
    /// Node index (`count == 0`) or first packet of a leaf.
    child: u32,
    /// The node's `count` word (primitive count and vertex hint; see [`WideNode`]).
    count: u32,
    t_near: f32,
}

/// What a leaf visit does with primitives `count` primitives from packet `first`; returns
/// whether one hit (and, for closest hit, has lowered `t_max`). `K` is the traversal's kernel.
trait Leaf {
    fn visit<K: BoxTest>(
        &mut self,
        bvh: &WideBvh,
        first: usize,
        count: usize,
        t_max: &mut f32,
    ) -> bool;
}

/// The packets of a leaf of `count` primitives starting at packet `first`.
#[inline(always)]
fn packets(first: usize, count: usize) -> std::ops::Range<usize> {
    first..first + count.div_ceil(LANES)
}

/// Every primitive through the closure (the generic [`crate::accel::Accel`] interface).
struct ClosureLeaf<F>(F);
impl<F: FnMut(u32, &mut f32) -> bool> Leaf for ClosureLeaf<F> {
    #[inline(always)]
    fn visit<K: BoxTest>(
        &mut self,
        bvh: &WideBvh,
        first: usize,
        count: usize,
        t_max: &mut f32,
    ) -> bool {
        let mut hit = false;
        for i in packets(first, count) {
            for &prim in bvh.prims.prims(i) {
                if prim != PAD {
                    hit |= (self.0)(prim & !OTHER, t_max);
                }
            }
        }
        hit
    }
}

/// Stored triangles inline (four per SIMD test), other primitives through the closure.
/// `best` holds the closest hit: `(prim, Some(hit))` for a triangle, `(prim, None)` for a
/// primitive the closure hit.
struct TriangleLeaf<F> {
    ray: WatertightRay,
    other: F,
    best: Option<(u32, Option<TriangleHit>)>,
    any: bool,
}
impl<F: FnMut(u32, &mut f32) -> bool> Leaf for TriangleLeaf<F> {
    #[inline(always)]
    fn visit<K: BoxTest>(
        &mut self,
        bvh: &WideBvh,
        first: usize,
        count: usize,
        t_max: &mut f32,
    ) -> bool {
        let mut hit = false;
        if let (Packets::Copies(p), false) = (&bvh.prims, bvh.has_others) {
            // Triangles only: the packets two at a time (one eight-lane test with AVX).
            let range = packets(first, count);
            let mut i = range.start;
            while i < range.end {
                let found = if i + 1 < range.end {
                    K::triangles2(&self.ray, &p[i], &p[i + 1], t_max, self.any)
                        .map(|(lane, h)| (p[i + lane / LANES].prim[lane % LANES], h))
                } else {
                    K::triangles(&self.ray, &p[i], t_max, self.any)
                        .map(|(lane, h)| (p[i].prim[lane], h))
                };
                if let Some((prim, h)) = found {
                    self.best = Some((prim, Some(h)));
                    if self.any {
                        return true;
                    }
                    hit = true;
                }
                i += 2;
            }
            return hit;
        }
        for i in packets(first, count) {
            let (hit_lane, prims) = match &bvh.prims {
                Packets::Copies(p) => {
                    let p = &p[i];
                    (K::triangles(&self.ray, p, t_max, self.any), &p.prim)
                }
                Packets::Shared { packets, verts } => {
                    let p = &packets[i];
                    (
                        K::triangles_shared(&self.ray, p, verts, t_max, self.any),
                        &p.prim,
                    )
                }
            };
            if let Some((lane, h)) = hit_lane {
                self.best = Some((prims[lane], Some(h)));
                if self.any {
                    return true;
                }
                hit = true;
            }
            if !bvh.has_others {
                continue;
            }
            for &prim in prims {
                if prim != PAD && prim & OTHER != 0 && (self.other)(prim & !OTHER, t_max) {
                    self.best = Some((prim & !OTHER, None));
                    if self.any {
                        return true;
                    }
                    hit = true;
                }
            }
        }
        hit
    }
}

impl WideBvh {
    /// See [`crate::accel::Accel::closest_hit`].
    #[inline]
    pub fn closest_hit<F: FnMut(u32, &mut f32) -> bool>(
        &self,
        ray: &Ray,
        t_max: f32,
        stats: Option<&mut TraversalStats>,
        hit: F,
    ) -> bool {
        self.dispatch::<false, _>(ray, t_max, stats, &mut ClosureLeaf(hit))
    }

    /// See [`crate::accel::Accel::any_hit`].
    #[inline]
    pub fn any_hit<F: FnMut(u32, f32) -> bool>(
        &self,
        ray: &Ray,
        t_max: f32,
        stats: Option<&mut TraversalStats>,
        mut hit: F,
    ) -> bool {
        let f = move |p: u32, t: &mut f32| hit(p, *t);
        self.dispatch::<true, _>(ray, t_max, stats, &mut ClosureLeaf(f))
    }

    /// Closest hit, testing stored triangles inline (pbrt-v4's watertight test, bit-identical
    /// to `intersect_triangle`) and handing other primitives to `other` (same contract as
    /// [`crate::accel::Accel::closest_hit`]). Returns the closest primitive with its triangle
    /// hit, or with `None` when the closest was one `other` hit (whose data it kept).
    #[inline]
    pub fn closest_hit_triangles<F: FnMut(u32, &mut f32) -> bool>(
        &self,
        ray: &Ray,
        t_max: f32,
        stats: Option<&mut TraversalStats>,
        other: F,
    ) -> Option<(u32, Option<TriangleHit>)> {
        if !self.has_triangles() {
            let mut best = None;
            let mut other = other;
            self.closest_hit(ray, t_max, stats, |p, t| {
                let h = other(p, t);
                if h {
                    best = Some((p, None));
                }
                h
            });
            return best;
        }
        let mut leaf = TriangleLeaf {
            ray: WatertightRay::new(ray.o, ray.d),
            other,
            best: None,
            any: false,
        };
        self.dispatch::<false, _>(ray, t_max, stats, &mut leaf);
        leaf.best
    }

    /// Any hit, stored triangles inline and other primitives through `other(prim, t_max)`.
    #[inline]
    pub fn any_hit_triangles<F: FnMut(u32, f32) -> bool>(
        &self,
        ray: &Ray,
        t_max: f32,
        stats: Option<&mut TraversalStats>,
        mut other: F,
    ) -> bool {
        if !self.has_triangles() {
            return self.any_hit(ray, t_max, stats, other);
        }
        let mut leaf = TriangleLeaf {
            ray: WatertightRay::new(ray.o, ray.d),
            other: move |p: u32, t: &mut f32| other(p, *t),
            best: None,
            any: true,
        };
        self.dispatch::<true, _>(ray, t_max, stats, &mut leaf)
    }

    /// Whether every primitive is a stored triangle, so that the batched queries
    /// ([`WideBvh::closest_triangles_many`], [`WideBvh::any_triangles_many`]) apply.
    #[inline]
    pub fn triangles_only(&self) -> bool {
        self.has_tris && !self.has_others
    }

    /// [`WideBvh::closest_hit_triangles`] for each of `rays` (extent `t_max`) into `out`,
    /// where [`WideBvh::triangles_only`]: the same traversals and hits, in one call. A
    /// small scene's ray costs a few hundred instructions, of which the call, the kernel's
    /// dispatch, the closure layers and loading the tree's fields were about a tenth; here
    /// they are paid once a batch.
    pub fn closest_triangles_many(
        &self,
        rays: &[&Ray],
        t_max: f32,
        out: &mut [Option<(u32, TriangleHit)>],
    ) {
        debug_assert!(self.triangles_only() && out.len() >= rays.len());
        let one =
            |ray: &&Ray| only_triangle(self.closest_hit_triangles(ray, t_max, None, |_, _| false));
        #[cfg(target_arch = "x86_64")]
        if self.streams() {
            // SAFETY: `streams` holds only where the CPU has AVX-512F.
            let stream = |r: &[&Ray], o: &mut _| unsafe { self.closest_stream(r, t_max, o) };
            return in_streams(rays, out, super::stream::RAYS, stream, one);
        }
        #[cfg(target_arch = "x86_64")]
        if self.streams8() {
            // SAFETY: `streams8` holds only where the CPU has AVX2.
            let stream = |r: &[&Ray], o: &mut _| unsafe { self.closest_stream8(r, t_max, o) };
            return in_streams(rays, out, super::stream8::RAYS, stream, one);
        }
        #[cfg(target_arch = "x86_64")]
        if self.kernel == Kernel::Avx {
            // SAFETY: the kernel is only set to Avx where the CPU has AVX.
            return unsafe { self.closest_many_avx(rays, t_max, out) };
        }
        for (ray, o) in rays.iter().zip(out.iter_mut()) {
            *o = one(ray);
        }
    }

    /// [`WideBvh::any_hit_triangles`] for each `(ray, t_max)` of `rays` into `out`, where
    /// [`WideBvh::triangles_only`] (see [`WideBvh::closest_triangles_many`]).
    pub fn any_triangles_many(&self, rays: &[(&Ray, f32)], out: &mut [bool]) {
        debug_assert!(self.triangles_only() && out.len() >= rays.len());
        let one =
            |&(ray, t_max): &(&Ray, f32)| self.any_hit_triangles(ray, t_max, None, |_, _| false);
        #[cfg(target_arch = "x86_64")]
        if self.streams() {
            // SAFETY: `streams` holds only where the CPU has AVX-512F.
            let stream = |r: &[(&Ray, f32)], o: &mut _| unsafe { self.any_stream(r, o) };
            return in_streams(rays, out, super::stream::RAYS, stream, one);
        }
        #[cfg(target_arch = "x86_64")]
        if self.streams8() {
            // SAFETY: `streams8` holds only where the CPU has AVX2.
            let stream = |r: &[(&Ray, f32)], o: &mut _| unsafe { self.any_stream8(r, o) };
            return in_streams(rays, out, super::stream8::RAYS, stream, one);
        }
        #[cfg(target_arch = "x86_64")]
        if self.kernel == Kernel::Avx {
            // SAFETY: the kernel is only set to Avx where the CPU has AVX.
            return unsafe { self.any_many_avx(rays, out) };
        }
        for (r, o) in rays.iter().zip(out.iter_mut()) {
            *o = one(r);
        }
    }

    /// The loop of [`WideBvh::closest_triangles_many`], compiled with AVX.
    ///
    /// # Safety
    /// The CPU must support AVX.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx")]
    unsafe fn closest_many_avx(
        &self,
        rays: &[&Ray],
        t_max: f32,
        out: &mut [Option<(u32, TriangleHit)>],
    ) {
        let mut stats = TraversalStats::default();
        for (ray, o) in rays.iter().zip(out.iter_mut()) {
            let mut leaf = TriangleLeaf {
                ray: WatertightRay::new(ray.o, ray.d),
                other: |_: u32, _: &mut f32| false,
                best: None,
                any: false,
            };
            self.traverse::<false, false, AvxTest, _>(ray, t_max, &mut stats, &mut leaf);
            *o = match &leaf.best {
                Some((prim, Some(h))) => Some((*prim, fields_one_by_one(h))),
                _ => None,
            };
        }
    }

    /// The loop of [`WideBvh::any_triangles_many`], compiled with AVX.
    ///
    /// # Safety
    /// The CPU must support AVX.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx")]
    unsafe fn any_many_avx(&self, rays: &[(&Ray, f32)], out: &mut [bool]) {
        let mut stats = TraversalStats::default();
        for (&(ray, t_max), o) in rays.iter().zip(out.iter_mut()) {
            let mut leaf = TriangleLeaf {
                ray: WatertightRay::new(ray.o, ray.d),
                other: |_: u32, _: &mut f32| false,
                best: None,
                any: true,
            };
            *o = self.traverse::<true, false, AvxTest, _>(ray, t_max, &mut stats, &mut leaf);
        }
    }

    /// Picks the monomorphised loop for the kernel and for whether statistics are kept.
    #[inline(always)]
    fn dispatch<const ANY: bool, L: Leaf>(
        &self,
        ray: &Ray,
        t_max: f32,
        stats: Option<&mut TraversalStats>,
        leaf: &mut L,
    ) -> bool {
        let mut dummy = TraversalStats::default();
        match (self.kernel, stats) {
            #[cfg(target_arch = "x86_64")]
            (Kernel::Sse, Some(s)) => self.traverse::<ANY, true, SseTest, L>(ray, t_max, s, leaf),
            #[cfg(target_arch = "x86_64")]
            (Kernel::Sse, None) => {
                self.traverse::<ANY, false, SseTest, L>(ray, t_max, &mut dummy, leaf)
            }
            // SAFETY: the kernel is only set to Avx where the CPU has AVX (`set_kernel`,
            // `Kernel::detect`).
            #[cfg(target_arch = "x86_64")]
            (Kernel::Avx, Some(s)) => unsafe {
                self.traverse_avx::<ANY, true, L>(ray, t_max, s, leaf)
            },
            #[cfg(target_arch = "x86_64")]
            (Kernel::Avx, None) => unsafe {
                self.traverse_avx::<ANY, false, L>(ray, t_max, &mut dummy, leaf)
            },
            (_, Some(s)) => self.traverse::<ANY, true, ScalarTest, L>(ray, t_max, s, leaf),
            (_, None) => self.traverse::<ANY, false, ScalarTest, L>(ray, t_max, &mut dummy, leaf),
        }
    }

    /// The traversal loop compiled with AVX enabled, so the AVX box test inlines into it.
    ///
    /// # Safety
    /// The CPU must support AVX.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx")]
    unsafe fn traverse_avx<const ANY: bool, const STATS: bool, L: Leaf>(
        &self,
        ray: &Ray,
        t_max: f32,
        stats: &mut TraversalStats,
        leaf: &mut L,
    ) -> bool {
        self.traverse::<ANY, STATS, AvxTest, L>(ray, t_max, stats, leaf)
    }

    /// Hints the cache to load a stack entry's node (all its lines) or leaf records.
    #[inline(always)]
    fn prefetch(&self, e: &Entry) {
        let i = e.child as usize;
        // A node is four lines, a copied packet 160 bytes (three), a shared-vertex packet
        // one (its vertices are found only once it is read; the next packet of the leaf
        // is the second line).
        const NODE_LINES: usize = std::mem::size_of::<WideNode>() / 64;
        let (p, lines): (*const i8, usize) = match &self.prims {
            _ if e.count == 0 => (self.nodes.as_ptr().wrapping_add(i).cast(), NODE_LINES),
            Packets::Copies(p) => (p.as_ptr().wrapping_add(i).cast(), 3),
            Packets::Shared { packets, .. } => (packets.as_ptr().wrapping_add(i).cast(), 2),
        };
        for l in 0..lines {
            prefetch_line(p.wrapping_add(64 * l));
        }
    }

    /// Hints the cache to load the vertices of a shared-layout leaf: the lines holding its
    /// vertex hint and the vertices stored just before it. Vertices are stored in the order
    /// leaves first use them, so a leaf's own are the last ones it names and those it shares
    /// with the leaves before it sit just below; fetching them now overlaps their miss with
    /// the packet's, where the gather would otherwise wait for the packet first.
    #[inline(always)]
    fn prefetch_vertices(&self, word: u32) {
        if let Packets::Shared { verts, .. } = &self.prims {
            let top = verts.ptr(vertex_hint(word));
            for l in 0..VERTEX_LINES {
                prefetch_line(top.wrapping_sub(16 * l).cast());
            }
        }
    }

    /// The traversal loop. `ANY`: unordered, return at the first hit; `STATS`: count (when
    /// false the counters compile away). The entry being visited is kept out of the stack:
    /// a node with one hit child continues with it directly (the common case), one with more
    /// pushes all but the nearest.
    #[inline(always)]
    fn traverse<const ANY: bool, const STATS: bool, K: BoxTest, L: Leaf>(
        &self,
        ray: &Ray,
        mut t_max: f32,
        stats: &mut TraversalStats,
        leaf: &mut L,
    ) -> bool {
        let nodes = &self.nodes[..];
        // A non-finite origin or direction hits nothing (every test would see NaN); excluding
        // it here also means an empty child slot (min +∞, max −∞) can never pass the slab
        // test, since no slab distance can then be NaN for it.
        if nodes.is_empty() || t_max.is_nan() || t_max <= 0.0 || !is_finite_ray(ray) {
            return false;
        }
        let r = RayBoxes::new(ray);
        let shared = self.vertex_prefetch;
        // Not zeroed: initialising 2 KiB per ray costs more than a short traversal. Only
        // entries below `sp` are ever read, and each was written first.
        let mut stack = [const { MaybeUninit::<Entry>::uninit() }; STACK + WIDTH];
        let mut sp = 0usize;
        let mut cur = Entry {
            child: 0,
            count: 0,
            t_near: 0.0,
        };
        let mut found = false;
        'traversal: loop {
            if cur.count > 0 {
                if STATS {
                    stats.prims_tested += leaf_count(cur.count) as u64;
                }
                let count = leaf_count(cur.count) as usize;
                if leaf.visit::<K>(self, cur.child as usize, count, &mut t_max) {
                    if ANY {
                        return true;
                    }
                    found = true;
                }
            } else {
                let node = &nodes[cur.child as usize];
                if STATS {
                    stats.nodes_visited += 1;
                }
                // The child and count words fill the node's last cache line, which only the
                // code after the box test reads: start fetching it with the box rows, so that
                // on incoherent rays its miss overlaps theirs instead of following them.
                prefetch_line(node.child.as_ptr().cast());
                let (mut mask, t_near) = K::test(&r, node, t_max);
                debug_assert_eq!(mask & !node_used_mask(node), 0, "an empty slot passed");
                if shared {
                    // Fetch every hit leaf's vertices now, the one visited next included
                    // (large shared-layout meshes only).
                    let mut m = mask;
                    while m != 0 {
                        let i = m.trailing_zeros() as usize;
                        m &= m - 1;
                        if node.count[i] != 0 {
                            self.prefetch_vertices(node.count[i]);
                        }
                    }
                }
                if mask != 0 {
                    let i = mask.trailing_zeros() as usize;
                    mask &= mask - 1;
                    let first = Entry {
                        child: node.child[i],
                        count: node.count[i],
                        t_near: t_near[i],
                    };
                    if mask == 0 {
                        cur = first;
                        continue 'traversal;
                    }
                    if ANY {
                        while mask != 0 {
                            let i = mask.trailing_zeros() as usize;
                            mask &= mask - 1;
                            stack[sp].write(Entry {
                                child: node.child[i],
                                count: node.count[i],
                                t_near: t_near[i],
                            });
                            sp += 1;
                        }
                        cur = first;
                        continue 'traversal;
                    }
                    let i = mask.trailing_zeros() as usize;
                    let second = Entry {
                        child: node.child[i],
                        count: node.count[i],
                        t_near: t_near[i],
                    };
                    if mask & (mask - 1) == 0 {
                        // Two children (the common case after one): visit the nearer (the
                        // first on a tie, as the sort below), push the other.
                        let (near, far) = if second.t_near < first.t_near {
                            (second, first)
                        } else {
                            (first, second)
                        };
                        // Start fetching the pushed child: it is usually visited soon.
                        self.prefetch(&far);
                        stack[sp].write(far);
                        sp += 1;
                        cur = near;
                        continue 'traversal;
                    }
                    // Sort the hit children far to near (insertion sort of ≤ 4, stable, so
                    // ties keep child order and traversal is deterministic); push all but the
                    // nearest, which is visited next.
                    let mut hits = [first; WIDTH];
                    let mut n = 1;
                    while mask != 0 {
                        let i = mask.trailing_zeros() as usize;
                        mask &= mask - 1;
                        let e = Entry {
                            child: node.child[i],
                            count: node.count[i],
                            t_near: t_near[i],
                        };
                        let mut j = n;
                        while j > 0 && hits[j - 1].t_near < e.t_near {
                            hits[j] = hits[j - 1];
                            j -= 1;
                        }
                        hits[j] = e;
                        n += 1;
                    }
                    cur = hits[n - 1];
                    // Start fetching the next nearest, the first to be popped.
                    self.prefetch(&hits[n - 2]);
                    // A fixed-size copy (the slots past `n - 1` are scratch: the stack has
                    // `WIDTH` spare).
                    for (slot, h) in stack[sp..sp + WIDTH].iter_mut().zip(hits) {
                        slot.write(h);
                    }
                    sp += n - 1;
                    continue 'traversal;
                }
            }
            // Next: the nearest pending entry not entered beyond the closest hit so far.
            loop {
                if sp == 0 {
                    break 'traversal;
                }
                sp -= 1;
                // SAFETY: every slot below `sp` was written before `sp` passed it.
                let e = unsafe { stack[sp].assume_init() };
                if ANY || e.t_near <= t_max {
                    cur = e;
                    break;
                }
            }
        }
        found
    }
}

/// Whether the ray's origin and direction are finite: the largest magnitude's bit pattern
/// below infinity's (NaN's are above). One maximum over the six, where testing each
/// component branched six times per ray.
#[inline(always)]
fn is_finite_ray(ray: &Ray) -> bool {
    let (o, d) = (ray.o, ray.d);
    let bits = [o.x, o.y, o.z, d.x, d.y, d.z].map(|v| v.to_bits() & 0x7fff_ffff);
    bits.into_iter().fold(0, u32::max) < f32::INFINITY.to_bits()
}

/// `rays` traced in groups of `width` by `stream` (results into the group's part of `out`),
/// which returns the lanes (bit per ray) it hands back; those are traced one at a time by
/// `one`.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn in_streams<R, O, M: Into<u32>>(
    rays: &[R],
    out: &mut [O],
    width: usize,
    mut stream: impl FnMut(&[R], &mut [O]) -> M,
    one: impl Fn(&R) -> O,
) {
    for (rays, out) in rays.chunks(width).zip(out.chunks_mut(width)) {
        let mut redo: u32 = stream(rays, out).into();
        while redo != 0 {
            let l = redo.trailing_zeros() as usize;
            redo &= redo - 1;
            out[l] = one(&rays[l]);
        }
    }
}

/// A closest hit of a triangles-only tree: always a stored triangle's.
#[inline(always)]
fn only_triangle(best: Option<(u32, Option<TriangleHit>)>) -> Option<(u32, TriangleHit)> {
    match best {
        Some((prim, Some(h))) => Some((prim, h)),
        _ => None,
    }
}

/// A copy of `h` read a field at a time. The hit a traversal found was written by four
/// scalar stores moments before; one 16-byte load of it cannot be forwarded from them and
/// waits until they reach the cache (about 1 % of cornell-256's time in `perf`). The loads
/// are volatile so that the compiler does not merge them back into one.
#[inline(always)]
fn fields_one_by_one(h: &TriangleHit) -> TriangleHit {
    // SAFETY: each pointer is to a field of a live, aligned reference.
    unsafe {
        TriangleHit {
            t: std::ptr::read_volatile(&h.t),
            b0: std::ptr::read_volatile(&h.b0),
            b1: std::ptr::read_volatile(&h.b1),
            b2: std::ptr::read_volatile(&h.b2),
        }
    }
}

/// Bit `i` set for each used child slot of `n` (for the debug check in traversal).
#[inline(always)]
fn node_used_mask(n: &super::WideNode) -> u32 {
    let mut m = 0;
    for (i, &c) in n.child.iter().enumerate() {
        m |= ((c != EMPTY) as u32) << i;
    }
    m
}
