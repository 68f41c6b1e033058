//! Acceleration structures over primitive bounding boxes.
//!
//! The accelerators know nothing about shapes: they are built from one [`Aabb`] per primitive
//! and, during traversal, call back into a closure with the index of each candidate primitive
//! (an index into the `bounds` slice given to [`Accel::build`]). The closure performs the
//! actual intersection test. Traversal allocates nothing and dispatches statically.
//!
//! - [`WideBvh`] (the default): the binary BVH collapsed to 8 children per node, tested with
//!   one SIMD box test per node; it can also store triangle vertices and test them inline
//!   ([`Accel::closest_hit_triangles`]).
//! - [`Bvh`]: binned-SAH bounding volume hierarchy, built in parallel, flattened into a
//!   depth-first array of 32-byte nodes.
//! - [`Linear`]: the O(n) baseline that tests every primitive.

pub mod bvh;
pub mod linear;
pub mod wide;

pub use bvh::Bvh;
pub use linear::Linear;
pub use wide::{Layout, TriangleRef, WideBvh, SHARED_LAYOUT_FROM};

use crate::geometry::{Aabb, Ray};
use crate::shape::triangle::TriangleHit;

/// Counters gathered during traversal when a [`TraversalStats`] is passed in.
#[derive(Clone, Copy, Default, Debug, PartialEq, Eq)]
pub struct TraversalStats {
    /// BVH nodes whose bounds were tested against the ray.
    pub nodes_visited: u64,
    /// Primitives handed to the intersection closure.
    pub prims_tested: u64,
}

impl std::ops::AddAssign for TraversalStats {
    fn add_assign(&mut self, o: TraversalStats) {
        self.nodes_visited += o.nodes_visited;
        self.prims_tested += o.prims_tested;
    }
}

/// Which acceleration structure to build (pbrt-v4's `Accelerator "bvh"`; `None` is the O(n)
/// baseline, useful for testing and for tiny scenes).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum AccelKind {
    /// The 8-wide SIMD BVH ([`WideBvh`]) with four-triangle leaf packets, in the layout
    /// [`Layout::for_triangles`] picks by size: vertex copies below
    /// [`SHARED_LAYOUT_FROM`] triangles, shared vertices from there on.
    #[default]
    Bvh,
    /// The wide BVH with vertex copies in its leaves ([`Layout::Copies`]) whatever its size:
    /// the fastest to trace.
    BvhCopies,
    /// The wide BVH with shared vertices in its leaves ([`Layout::Shared`]) whatever its
    /// size: about 35 % less BVH memory (measured: 51.6 → 32.5 B/tri on a 1.31M-triangle
    /// mesh), 6–13 % slower.
    BvhShared,
    /// The binary BVH it is collapsed from ([`Bvh`]), kept for comparison.
    Bvh2,
    None,
}

/// Structure statistics, for `glint info` and benchmarks.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct AccelInfo {
    pub prim_count: usize,
    pub node_count: usize,
    pub leaf_count: usize,
    /// Depth of the deepest leaf (the root alone has depth 0).
    pub max_depth: usize,
    /// Heap memory held by the structure (nodes and the primitive index array).
    pub memory_bytes: usize,
    /// Mean number of primitives per leaf.
    pub avg_leaf_size: f32,
    /// Surface-area-heuristic cost of the tree (traversal steps weighted by the probability of
    /// reaching each node, with intersection cost 1 per primitive and traversal cost
    /// [`bvh::TRAVERSAL_COST`]); for [`Linear`], the primitive count.
    pub sah_cost: f32,
    /// How a wide BVH stores its leaves' triangles (`None` for the other structures).
    pub layout: Option<Layout>,
}

/// An acceleration structure: a closed set, dispatched by `match`.
#[derive(Clone, Debug)]
pub enum Accel {
    Wide(WideBvh),
    Bvh(Bvh),
    Linear(Linear),
}

impl Accel {
    /// Builds the structure of the given kind over one bounding box per primitive.
    pub fn build(kind: AccelKind, bounds: &[Aabb]) -> Accel {
        Self::build_with_triangles(kind, bounds, |_| None::<TriangleRef>)
    }

    /// As [`Accel::build`]; `triangle(i)` gives primitive `i`'s vertices when it is a
    /// triangle, which [`WideBvh`] stores to test inline (the other kinds ignore them).
    pub fn build_with_triangles<T: Into<TriangleRef> + Send>(
        kind: AccelKind,
        bounds: &[Aabb],
        triangle: impl Fn(u32) -> Option<T> + Sync,
    ) -> Accel {
        match kind {
            AccelKind::Bvh => Accel::Wide(WideBvh::build_with_layout(
                bounds,
                triangle,
                Layout::for_triangles(bounds.len()),
            )),
            AccelKind::BvhCopies => Accel::Wide(WideBvh::build_with_triangles(bounds, triangle)),
            AccelKind::BvhShared => {
                Accel::Wide(WideBvh::build_with_layout(bounds, triangle, Layout::Shared))
            }
            AccelKind::Bvh2 => Accel::Bvh(Bvh::build(bounds)),
            AccelKind::None => Accel::Linear(Linear::build(bounds)),
        }
    }

    /// Closest hit where the accelerator may test triangles itself: `other` has the contract
    /// of [`Accel::closest_hit`]'s closure and must handle every primitive, but a [`WideBvh`]
    /// built with triangles only calls it for the others. Returns the closest primitive with
    /// its triangle hit when the accelerator found it, or with `None` when `other` did (the
    /// closure keeps that hit's data: it is the last one it reported).
    #[inline]
    pub fn closest_hit_triangles<F: FnMut(u32, &mut f32) -> bool>(
        &self,
        ray: &Ray,
        t_max: f32,
        stats: Option<&mut TraversalStats>,
        mut other: F,
    ) -> Option<(u32, Option<TriangleHit>)> {
        if let Accel::Wide(w) = self {
            return w.closest_hit_triangles(ray, t_max, stats, other);
        }
        let mut best = None;
        self.closest_hit(ray, t_max, stats, |p, t| {
            let h = other(p, t);
            if h {
                best = Some((p, None));
            }
            h
        });
        best
    }

    /// Any hit where the accelerator may test triangles itself (see
    /// [`Accel::closest_hit_triangles`]).
    #[inline]
    pub fn any_hit_triangles<F: FnMut(u32, f32) -> bool>(
        &self,
        ray: &Ray,
        t_max: f32,
        stats: Option<&mut TraversalStats>,
        other: F,
    ) -> bool {
        match self {
            Accel::Wide(w) => w.any_hit_triangles(ray, t_max, stats, other),
            _ => self.any_hit(ray, t_max, stats, other),
        }
    }

    /// The bounds of all primitives ([`Aabb::EMPTY`] when there are none).
    #[inline]
    pub fn bounds(&self) -> Aabb {
        match self {
            Accel::Wide(w) => w.bounds(),
            Accel::Bvh(b) => b.bounds(),
            Accel::Linear(l) => l.bounds(),
        }
    }

    /// Closest hit. Calls `hit(prim_index, &mut t_max)` for candidate primitives; the closure
    /// tests the primitive and, if it hits at `t < *t_max`, stores what it needs, sets `*t_max`
    /// to the hit `t` and returns true. Candidates are only offered while their bounds overlap
    /// the current `[0, t_max]` range. Returns whether anything was hit.
    #[inline]
    pub fn closest_hit<F: FnMut(u32, &mut f32) -> bool>(
        &self,
        ray: &Ray,
        t_max: f32,
        stats: Option<&mut TraversalStats>,
        hit: F,
    ) -> bool {
        match self {
            Accel::Wide(w) => w.closest_hit(ray, t_max, stats, hit),
            Accel::Bvh(b) => b.closest_hit(ray, t_max, stats, hit),
            Accel::Linear(l) => l.closest_hit(ray, t_max, stats, hit),
        }
    }

    /// Any hit (shadow rays): calls `hit(prim_index, t_max)` for candidates and stops at the
    /// first for which it returns true. Returns whether one did.
    #[inline]
    pub fn any_hit<F: FnMut(u32, f32) -> bool>(
        &self,
        ray: &Ray,
        t_max: f32,
        stats: Option<&mut TraversalStats>,
        hit: F,
    ) -> bool {
        match self {
            Accel::Wide(w) => w.any_hit(ray, t_max, stats, hit),
            Accel::Bvh(b) => b.any_hit(ray, t_max, stats, hit),
            Accel::Linear(l) => l.any_hit(ray, t_max, stats, hit),
        }
    }

    pub fn info(&self) -> AccelInfo {
        match self {
            Accel::Wide(w) => w.info(),
            Accel::Bvh(b) => b.info(),
            Accel::Linear(l) => l.info(),
        }
    }

    /// Number of primitives the structure was built over.
    #[inline]
    pub fn prim_count(&self) -> usize {
        match self {
            Accel::Wide(w) => w.prim_count(),
            Accel::Bvh(b) => b.prim_count(),
            Accel::Linear(l) => l.prim_count(),
        }
    }
}
