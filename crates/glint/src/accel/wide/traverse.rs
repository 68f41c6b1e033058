//! Ordered traversal of the 4-wide BVH: the children a node's SIMD box test hits are sorted
//! by entry distance and pushed far to near on a fixed stack with their distances; popped
//! entries farther than the closest hit so far are skipped without touching memory. Shadow
//! rays (any hit) skip the sort and return at the first hit.

#[cfg(target_arch = "x86_64")]
use super::simd::SseTest;
use super::simd::{BoxTest, RayBox4, ScalarTest};
use super::{Kernel, WideBvh, EMPTY, OTHER, STACK, WIDTH};
use crate::accel::TraversalStats;
use crate::geometry::Ray;
use crate::shape::triangle::{TriangleHit, WatertightRay};
use std::mem::MaybeUninit;

#[derive(Clone, Copy, Default)]
struct Entry {
    /// Node index (`count == 0`) or first primitive of a leaf.
    child: u32,
    count: u32,
    t_near: f32,
}

/// What a leaf visit does with primitives `first..first + count`; returns whether one hit
/// (and, for closest hit, has lowered `t_max`).
trait Leaf {
    fn visit(&mut self, bvh: &WideBvh, first: usize, count: usize, t_max: &mut f32) -> bool;
}

/// Every primitive through the closure (the generic [`crate::accel::Accel`] interface).
struct ClosureLeaf<F>(F);
impl<F: FnMut(u32, &mut f32) -> bool> Leaf for ClosureLeaf<F> {
    #[inline(always)]
    fn visit(&mut self, bvh: &WideBvh, first: usize, count: usize, t_max: &mut f32) -> bool {
        let mut hit = false;
        for r in &bvh.prims[first..first + count] {
            hit |= (self.0)(r.prim & !OTHER, t_max);
        }
        hit
    }
}

/// Stored triangles inline, other primitives through the closure. `best` holds the closest
/// hit: `(prim, Some(hit))` for a triangle, `(prim, None)` for a primitive the closure hit.
struct TriangleLeaf<F> {
    ray: WatertightRay,
    other: F,
    best: Option<(u32, Option<TriangleHit>)>,
    any: bool,
}
impl<F: FnMut(u32, &mut f32) -> bool> Leaf for TriangleLeaf<F> {
    #[inline(always)]
    fn visit(&mut self, bvh: &WideBvh, first: usize, count: usize, t_max: &mut f32) -> bool {
        let mut hit = false;
        for rec in &bvh.prims[first..first + count] {
            let (p, t) = (rec.prim, &rec.v);
            if p & OTHER != 0 {
                if (self.other)(p & !OTHER, t_max) {
                    self.best = Some((p & !OTHER, None));
                    hit = true;
                }
            } else if let Some(h) = self.ray.intersect(*t_max, t[0], t[1], t[2]) {
                *t_max = h.t;
                self.best = Some((p, Some(h)));
                hit = true;
            }
            if hit && self.any {
                return true;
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
            (_, Some(s)) => self.traverse::<ANY, true, ScalarTest, L>(ray, t_max, s, leaf),
            (_, None) => self.traverse::<ANY, false, ScalarTest, L>(ray, t_max, &mut dummy, leaf),
        }
    }

    /// Hints the cache to load a stack entry's node (both lines) or leaf records.
    #[inline(always)]
    fn prefetch(&self, e: &Entry) {
        #[cfg(target_arch = "x86_64")]
        {
            use std::arch::x86_64::{_mm_prefetch, _MM_HINT_T0};
            let p: *const i8 = if e.count == 0 {
                self.nodes.as_ptr().wrapping_add(e.child as usize).cast()
            } else {
                self.prims.as_ptr().wrapping_add(e.child as usize).cast()
            };
            // SAFETY: prefetching is a hint; it never faults, even on an invalid address.
            unsafe {
                _mm_prefetch::<_MM_HINT_T0>(p);
                _mm_prefetch::<_MM_HINT_T0>(p.wrapping_add(64));
            }
        }
        #[cfg(not(target_arch = "x86_64"))]
        let _ = e;
    }

    /// The traversal loop. `ANY`: unordered, return at the first hit; `STATS`: count (when
    /// false the counters compile away).
    #[inline(always)]
    fn traverse<const ANY: bool, const STATS: bool, K: BoxTest, L: Leaf>(
        &self,
        ray: &Ray,
        mut t_max: f32,
        stats: &mut TraversalStats,
        leaf: &mut L,
    ) -> bool {
        let nodes = &self.nodes[..];
        if nodes.is_empty() || t_max.is_nan() || t_max <= 0.0 {
            return false;
        }
        let r = RayBox4::new(ray);
        // Not zeroed: initialising 2 KiB per ray costs more than a short traversal. Only
        // entries below `sp` are ever read, and each was written first.
        let mut stack = [const { MaybeUninit::<Entry>::uninit() }; STACK + WIDTH];
        stack[0].write(Entry {
            child: 0,
            count: 0,
            t_near: 0.0,
        });
        let mut sp = 1usize;
        let mut found = false;
        while sp > 0 {
            sp -= 1;
            // SAFETY: every slot below `sp` was written (the root above, children below).
            let e = unsafe { stack[sp].assume_init() };
            // The box was entered beyond the closest hit found since it was pushed.
            if !ANY && e.t_near > t_max {
                continue;
            }
            if e.count > 0 {
                if STATS {
                    stats.prims_tested += e.count as u64;
                }
                if leaf.visit(self, e.child as usize, e.count as usize, &mut t_max) {
                    if ANY {
                        return true;
                    }
                    found = true;
                }
                continue;
            }
            let node = &nodes[e.child as usize];
            if STATS {
                stats.nodes_visited += 1;
            }
            let (mut mask, t_near) = K::test(&r, node, t_max);
            if ANY {
                while mask != 0 {
                    let i = mask.trailing_zeros() as usize;
                    mask &= mask - 1;
                    if node.child[i] != EMPTY {
                        stack[sp].write(Entry {
                            child: node.child[i],
                            count: node.count[i],
                            t_near: t_near[i],
                        });
                        sp += 1;
                    }
                }
                continue;
            }
            // Gather the hit children and sort them far to near (insertion sort of ≤ 4,
            // stable, so ties keep child order and traversal is deterministic).
            let mut hits = [Entry::default(); WIDTH];
            let mut n = 0;
            while mask != 0 {
                let i = mask.trailing_zeros() as usize;
                mask &= mask - 1;
                if node.child[i] == EMPTY {
                    continue;
                }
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
            // Start fetching what the nearest child needs; it is visited next.
            if n > 0 {
                self.prefetch(&hits[n - 1]);
            }
            // A fixed-size copy (the slots past `n` are scratch: the stack has `WIDTH` spare).
            for (slot, h) in stack[sp..sp + WIDTH].iter_mut().zip(hits) {
                slot.write(h);
            }
            sp += n;
        }
        found
    }
}
