//! Acceleration structures over primitive bounding boxes.
//!
//! The accelerators know nothing about shapes: they are built from one [`Aabb`] per primitive
//! and, during traversal, call back into a closure with the index of each candidate primitive
//! (an index into the `bounds` slice given to [`Accel::build`]). The closure performs the
//! actual intersection test. Traversal allocates nothing and dispatches statically.
//!
//! - [`Bvh`]: binned-SAH bounding volume hierarchy, built in parallel, flattened into a
//!   depth-first array of 32-byte nodes.
//! - [`Linear`]: the O(n) baseline that tests every primitive.

pub mod bvh;
pub mod linear;

pub use bvh::Bvh;
pub use linear::Linear;

use crate::geometry::{Aabb, Ray};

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
    #[default]
    Bvh,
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
}

/// An acceleration structure: a closed set, dispatched by `match`.
#[derive(Clone, Debug)]
pub enum Accel {
    Bvh(Bvh),
    Linear(Linear),
}

impl Accel {
    /// Builds the structure of the given kind over one bounding box per primitive.
    pub fn build(kind: AccelKind, bounds: &[Aabb]) -> Accel {
        match kind {
            AccelKind::Bvh => Accel::Bvh(Bvh::build(bounds)),
            AccelKind::None => Accel::Linear(Linear::build(bounds)),
        }
    }

    /// The bounds of all primitives ([`Aabb::EMPTY`] when there are none).
    #[inline]
    pub fn bounds(&self) -> Aabb {
        match self {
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
            Accel::Bvh(b) => b.any_hit(ray, t_max, stats, hit),
            Accel::Linear(l) => l.any_hit(ray, t_max, stats, hit),
        }
    }

    pub fn info(&self) -> AccelInfo {
        match self {
            Accel::Bvh(b) => b.info(),
            Accel::Linear(l) => l.info(),
        }
    }

    /// Number of primitives the structure was built over.
    #[inline]
    pub fn prim_count(&self) -> usize {
        match self {
            Accel::Bvh(b) => b.prim_count(),
            Accel::Linear(l) => l.prim_count(),
        }
    }
}
