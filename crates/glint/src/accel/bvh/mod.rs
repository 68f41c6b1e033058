//! Bounding volume hierarchy: binned-SAH build ([`build`]), a flat depth-first array of
//! 32-byte nodes (this file), and stack-based front-to-back traversal ([`traverse`]).

mod build;
mod traverse;

pub use traverse::RayBoxTest;

#[cfg(test)]
pub(crate) mod tests;

use super::AccelInfo;
use crate::geometry::Aabb;
use glam::Vec3;

/// Relative cost of one traversal step (one node's box test) against one primitive test (1).
pub const TRAVERSAL_COST: f32 = 1.0;
/// The most primitives a leaf holds.
pub const MAX_LEAF_SIZE: usize = 8;
/// The traversal stack's size; the builder guarantees no leaf is deeper than this.
pub const MAX_DEPTH: usize = 64;

/// A flattened node: 32 bytes, aligned so that two share a 64-byte cache line.
///
/// Interior nodes have `count == 0`; their first child follows them in the array and
/// `offset` is the index of the second child. Leaves have `count > 0` primitives starting at
/// `prim_indices[offset]`.
#[derive(Clone, Copy, Debug, Default)]
#[repr(C, align(32))]
pub(crate) struct Node {
    pub min: [f32; 3],
    pub offset: u32,
    pub max: [f32; 3],
    pub count: u16,
    /// Split axis of an interior node (0, 1, 2).
    pub axis: u8,
    pub _pad: u8,
}

const _: () = assert!(std::mem::size_of::<Node>() == 32);

impl Node {
    #[inline]
    pub fn bounds(&self) -> Aabb {
        Aabb {
            min: Vec3::from_array(self.min),
            max: Vec3::from_array(self.max),
        }
    }
    #[inline]
    pub fn is_leaf(&self) -> bool {
        self.count > 0
    }
}

/// A bounding volume hierarchy over primitive bounding boxes.
#[derive(Clone, Debug, Default)]
pub struct Bvh {
    pub(crate) nodes: Vec<Node>,
    /// Leaf primitive ranges index this array, which holds the original primitive indices.
    pub(crate) prim_indices: Vec<u32>,
    prim_count: usize,
    leaf_count: usize,
    max_depth: usize,
}

impl Bvh {
    /// Builds a BVH over `bounds` (one box per primitive). Primitives with empty or NaN bounds
    /// can never be hit and are left out.
    pub fn build(bounds: &[Aabb]) -> Bvh {
        build::build(bounds, TRAVERSAL_COST, 1, MAX_LEAF_SIZE)
    }

    /// As [`Bvh::build`] with another SAH traversal cost (relative to one primitive test):
    /// a higher cost makes larger leaves.
    pub fn build_with_cost(bounds: &[Aabb], traversal_cost: f32) -> Bvh {
        build::build(bounds, traversal_cost, 1, MAX_LEAF_SIZE)
    }

    /// As [`Bvh::build_with_cost`] for leaves that are tested `block` primitives at a time
    /// (the SAH charges a leaf of `n` primitives `⌈n / block⌉` tests) and hold at most
    /// `max_leaf` (≤ [`MAX_LEAF_SIZE`]): the fine tree the wide BVH's collapse chooses its
    /// leaves from.
    pub fn build_with_leaf_size(
        bounds: &[Aabb],
        traversal_cost: f32,
        block: u32,
        max_leaf: usize,
    ) -> Bvh {
        build::build(bounds, traversal_cost, block, max_leaf)
    }

    /// The bounds of all primitives ([`Aabb::EMPTY`] when there are none).
    #[inline]
    pub fn bounds(&self) -> Aabb {
        self.nodes.first().map_or(Aabb::EMPTY, |n| n.bounds())
    }

    /// Number of primitives the BVH was built over (including any it left out).
    #[inline]
    pub fn prim_count(&self) -> usize {
        self.prim_count
    }

    /// The primitive order of the leaves: a caller may reorder its primitives by this
    /// permutation for locality.
    pub fn prim_indices(&self) -> &[u32] {
        &self.prim_indices
    }

    pub fn info(&self) -> AccelInfo {
        let leaf_prims: usize = self
            .nodes
            .iter()
            .filter(|n| n.is_leaf())
            .map(|n| n.count as usize)
            .sum();
        AccelInfo {
            prim_count: self.prim_count,
            node_count: self.nodes.len(),
            leaf_count: self.leaf_count,
            max_depth: self.max_depth,
            memory_bytes: self.nodes.capacity() * std::mem::size_of::<Node>()
                + self.prim_indices.capacity() * std::mem::size_of::<u32>(),
            avg_leaf_size: if self.leaf_count > 0 {
                leaf_prims as f32 / self.leaf_count as f32
            } else {
                0.0
            },
            sah_cost: self.sah_cost(),
            layout: None,
        }
    }

    /// SAH cost of the tree, relative to the root's surface area.
    fn sah_cost(&self) -> f32 {
        let Some(root) = self.nodes.first() else {
            return 0.0;
        };
        let ra = root.bounds().surface_area();
        if ra <= 0.0 {
            return self.prim_count as f32;
        }
        let mut cost = 0.0f64;
        for n in &self.nodes {
            let a = (n.bounds().surface_area() / ra) as f64;
            cost += if n.is_leaf() {
                a * n.count as f64
            } else {
                a * TRAVERSAL_COST as f64
            };
        }
        cost as f32
    }
}
