//! An 8-wide BVH collapsed from the binned-SAH binary [`Bvh`] (Wald, Benthin and Boulos 2008,
//! "Getting rid of packets"; Dammertz et al. 2008, "Shallow bounding volume hierarchies for
//! fast SIMD ray tracing of incoherent rays"; Embree's BVH8).
//!
//! Each [`WideNode`] stores the boxes of its (up to) [`WIDTH`] = 8 children as
//! structure-of-arrays lanes, so one SIMD sequence ([`simd`]: one AVX pass, or two SSE ones)
//! slab-tests all of them against a ray. Leaves are not nodes: a child slot is either an
//! interior node or a leaf range of primitives, which keeps the node count at about a
//! seventh of the binary tree's. Eight children instead of four (measured in
//! benches/README.md): 30 % fewer node visits per ray and 5–15 % more rays per second. Traversal ([`traverse`]) visits hit
//! children nearest first from a small fixed stack, culls stack entries that are farther than
//! the closest hit found so far, and stops at the first hit for shadow rays.
//!
//! For triangle meshes the structure also holds the triangles' vertices in leaf order, four
//! per SIMD packet ([`tri4`]; [`WideBvh::build_with_triangles`]), so the closest-hit loop
//! tests a leaf's triangles four at a time with the watertight test hoisted per ray
//! ([`WatertightRay`]); other primitives (quadrics) are still handed to a closure. Hits are
//! bit-identical to `intersect_triangle` on the same vertices. The binary build's SAH charges
//! a leaf one test per packet (`⌈n / 4⌉`), as Embree's does.
//!
//! Collapse ([`collapse`]): a fine binary tree (leaves of at most one packet) is collapsed by
//! dynamic programming over its SAH costs (Ylitie et al. 2017), which chooses the wide nodes
//! and the leaves (at most [`MAX_LEAF_SIZE`] primitives, merged from the binary tree's) at
//! once; a greedy collapse (Wald et al. 2008 §3: open the largest child until eight) keeps the
//! binary builder's leaves, which a binary SAH chooses too coarse where big flat primitives
//! meet (a room's walls). The leaves' packets are then built in parallel ([`pack`]).
//!
//! [`WatertightRay`]: crate::shape::triangle::WatertightRay

mod collapse;
mod pack;
pub mod simd;
#[cfg(target_arch = "x86_64")]
mod stream;
#[cfg(target_arch = "x86_64")]
mod stream8;
mod traverse;
pub(crate) mod tri4;

#[cfg(test)]
mod tests;

pub use simd::Kernel;

use super::bvh::{Bvh, MAX_DEPTH, MAX_LEAF_SIZE, TRAVERSAL_COST};
use super::AccelInfo;
use crate::geometry::Aabb;
use crate::memory::{back_with_huge_pages, collect_with_huge_pages};
use glam::Vec3;
use pack::VertexKeys;
pub use tri4::{Layout, TriangleRef, SHARED_LAYOUT_FROM};
use tri4::{Tri4, Tri4i, Vertices, LANES};

/// Children per node (the SIMD width of the box test).
pub const WIDTH: usize = 8;
/// Shared-layout vertex arrays from this size on are prefetched during traversal: below it
/// they stay in a core's L2 cache (2 MiB on the project's machine), where the prefetches are
/// only extra instructions (+10 % per coherent ray on the 82k icosphere, measured with
/// callgrind); above it they hide a dependent miss per leaf (benches/README.md).
pub(crate) const PREFETCH_VERTICES_FROM: usize = 2 << 20;

/// Low bits of a child's `count` word that hold a leaf's primitive count (at most
/// [`MAX_LEAF_SIZE`]).
pub(crate) const COUNT_BITS: u32 = 4;
const _: () = assert!(MAX_LEAF_SIZE < 1 << COUNT_BITS);

/// The primitive count of a child's `count` word (0 for an interior node).
#[inline(always)]
pub(crate) fn leaf_count(word: u32) -> u32 {
    word & ((1 << COUNT_BITS) - 1)
}

/// The vertex hint of a leaf's `count` word: the highest stored vertex its packets use, or 0
/// when there is none (copied vertices, or more vertices than the word can name).
#[inline(always)]
pub(crate) fn vertex_hint(word: u32) -> u32 {
    word >> COUNT_BITS
}
/// Marks an empty child slot.
pub(crate) const EMPTY: u32 = u32::MAX;
/// Set in `prims` for a primitive that is not a stored triangle (tested by the closure).
pub(crate) const OTHER: u32 = 1 << 31;
/// Traversal stack entries: at most `WIDTH - 1` pending siblings per level of a tree no
/// deeper than the binary tree ([`MAX_DEPTH`]), plus the root.
pub(crate) const STACK: usize = (WIDTH - 1) * MAX_DEPTH + 1;

/// [`WIDTH`] child boxes as SoA lanes (`b[axis]` = min, `b[3 + axis]` = max), then per child
/// either an interior node index (`count == 0`) or a leaf's first packet and its `count`
/// word: the primitive count in the low [`COUNT_BITS`] bits ([`leaf_count`]) and, in the
/// [`Layout::Shared`] layout, the highest stored vertex the leaf uses above them
/// ([`vertex_hint`]), so that traversal can fetch the leaf's vertices while it fetches its
/// packets instead of after. 256 bytes: four cache lines, aligned (the rows are 32-byte
/// aligned for AVX).
#[derive(Clone, Copy, Debug)]
#[repr(C, align(64))]
pub struct WideNode {
    pub b: [[f32; WIDTH]; 6],
    pub child: [u32; WIDTH],
    pub count: [u32; WIDTH],
}

const _: () = assert!(std::mem::size_of::<WideNode>() == 64 * WIDTH / 2);

impl WideNode {
    /// No children: empty boxes (min = +∞, max = −∞) never pass the slab test.
    const EMPTY_NODE: WideNode = WideNode {
        b: [
            [f32::INFINITY; WIDTH],
            [f32::INFINITY; WIDTH],
            [f32::INFINITY; WIDTH],
            [f32::NEG_INFINITY; WIDTH],
            [f32::NEG_INFINITY; WIDTH],
            [f32::NEG_INFINITY; WIDTH],
        ],
        child: [EMPTY; WIDTH],
        count: [0; WIDTH],
    };

    /// A node whose children have the given boxes (at most [`WIDTH`]) and no subtrees: for
    /// benchmarks and tests of the box test.
    pub fn from_boxes(boxes: &[Aabb]) -> WideNode {
        let mut n = WideNode::EMPTY_NODE;
        for (i, b) in boxes.iter().take(WIDTH).enumerate() {
            n.set_bounds(i, b);
            n.child[i] = 0;
            n.count[i] = 1;
        }
        n
    }

    fn set_bounds(&mut self, i: usize, b: &Aabb) {
        for k in 0..3 {
            self.b[k][i] = b.min[k];
            self.b[3 + k][i] = b.max[k];
        }
    }

    pub(crate) fn child_bounds(&self, i: usize) -> Aabb {
        Aabb {
            min: Vec3::new(self.b[0][i], self.b[1][i], self.b[2][i]),
            max: Vec3::new(self.b[3][i], self.b[4][i], self.b[5][i]),
        }
    }
}

/// The most primitives a leaf of the binary tree that is collapsed holds (one packet): the
/// collapse merges them into leaves of up to [`MAX_LEAF_SIZE`] where that is cheaper.
const FINE_LEAF: usize = LANES;

/// The SAH traversal cost of that binary tree, relative to one packet test: low, so that it
/// offers the collapse the splits of one packet into smaller leaves where their boxes are
/// smaller (two walls of a room, which one box around both hides), and not zero, which on
/// cornell-256 gains nothing over 0.1 and splits more packets than the collapse merges
/// back (the 82k icosphere: 65.5 against 58.2 bytes per triangle; benches/README.md).
const FINE_TRAVERSAL_COST: f32 = 0.1;

/// The leaf packets, in one of the two [`Layout`]s.
#[derive(Clone, Debug)]
pub(crate) enum Packets {
    Copies(Vec<Tri4>),
    Shared {
        packets: Vec<Tri4i>,
        verts: Vertices,
    },
}

impl Default for Packets {
    fn default() -> Self {
        Packets::Copies(Vec::new())
    }
}

impl Packets {
    /// The primitive indices of packet `i`'s lanes.
    #[inline(always)]
    pub(crate) fn prims(&self, i: usize) -> &[u32; LANES] {
        match self {
            Packets::Copies(p) => &p[i].prim,
            Packets::Shared { packets, .. } => &packets[i].prim,
        }
    }

    #[cfg(test)]
    pub(crate) fn len(&self) -> usize {
        match self {
            Packets::Copies(p) => p.len(),
            Packets::Shared { packets, .. } => packets.len(),
        }
    }

    fn memory_bytes(&self) -> usize {
        match self {
            Packets::Copies(p) => p.capacity() * std::mem::size_of::<Tri4>(),
            Packets::Shared { packets, verts } => {
                packets.capacity() * std::mem::size_of::<Tri4i>() + verts.memory_bytes()
            }
        }
    }
}

/// The 8-wide BVH.
#[derive(Clone, Debug, Default)]
pub struct WideBvh {
    /// Node 0 is the root (absent when there are no primitives).
    pub(crate) nodes: Vec<WideNode>,
    /// Leaf packets: a leaf of `count` primitives starting at packet `child` holds them in
    /// lane order in packets `child..child + ⌈count / 4⌉`, the last one padded.
    pub(crate) prims: Packets,
    /// Whether any record holds a triangle.
    has_tris: bool,
    /// Whether any record holds another primitive (tested by the closure).
    has_others: bool,
    /// Whether traversal prefetches shared-layout leaves' vertices ([`PREFETCH_VERTICES_FROM`]).
    pub(crate) vertex_prefetch: bool,
    pub(crate) kernel: Kernel,
    bounds: Aabb,
    prim_count: usize,
    leaf_count: usize,
    max_depth: usize,
    sah_cost: f32,
}

impl WideBvh {
    /// Builds over primitive bounds only; every primitive is tested by the closure.
    pub fn build(bounds: &[Aabb]) -> WideBvh {
        Self::build_with_triangles(bounds, |_| None::<TriangleRef>)
    }

    /// Builds over primitive bounds; `triangle(i)` gives primitive `i`'s vertices if it is a
    /// triangle, which are then stored in leaf order and tested inline by
    /// [`WideBvh::closest_hit_triangles`] / [`WideBvh::any_hit_triangles`]. Degenerate
    /// triangles (which `intersect_triangle` never hits) and primitives with empty or NaN
    /// bounds are left out.
    ///
    /// A triangle given with its vertex identities ([`TriangleRef::shared`]) shares stored
    /// vertices with the other triangles of its mesh; one given by positions alone gets its own.
    pub fn build_with_triangles<T: Into<TriangleRef> + Send>(
        bounds: &[Aabb],
        triangle: impl Fn(u32) -> Option<T> + Sync,
    ) -> WideBvh {
        Self::build_with_layout(bounds, triangle, Layout::Copies)
    }

    /// As [`WideBvh::build_with_triangles`] with the given leaf [`Layout`].
    pub fn build_with_layout<T: Into<TriangleRef> + Send>(
        bounds: &[Aabb],
        triangle: impl Fn(u32) -> Option<T> + Sync,
        layout: Layout,
    ) -> WideBvh {
        assert!(
            bounds.len() < OTHER as usize,
            "too many primitives for one BVH"
        );
        use rayon::prelude::*;
        // Which primitives are triangles, and whether any is degenerate (those are left out
        // of the tree). The triangles themselves are fetched once the leaf order is known.
        // For the shared layout, this reads each primitive's vertex keys too: here, in the
        // order the caller stores them, reading them is cheap, and the packing needs them.
        const TRI: u8 = 1;
        const OTHER_PRIM: u8 = 2;
        const DEGENERATE: u8 = 4;
        let kind_of = |k: &VertexKeys| match k.mesh {
            pack::NOT_TRIANGLE => OTHER_PRIM,
            pack::DEGENERATE => TRI | DEGENERATE,
            _ => TRI,
        };
        let kind = |i: u32| kind_of(&VertexKeys::of(triangle(i).map(Into::into)));
        let keys: Option<Vec<VertexKeys>> = matches!(layout, Layout::Shared).then(|| {
            collect_with_huge_pages(
                (0..bounds.len() as u32)
                    .into_par_iter()
                    .map(|i| VertexKeys::of(triangle(i).map(Into::into))),
            )
        });
        let kinds = match &keys {
            Some(keys) => keys.par_iter().map(kind_of).reduce(|| 0, |a, b| a | b),
            None => (0..bounds.len() as u32)
                .into_par_iter()
                .map(kind)
                .reduce(|| 0, |a, b| a | b),
        };
        let (has_tris, has_others) = (kinds & TRI != 0, kinds & OTHER_PRIM != 0);
        let filtered: Vec<Aabb>;
        let bounds = if kinds & DEGENERATE != 0 {
            let degenerate = |i: usize| match &keys {
                Some(keys) => keys[i].mesh == pack::DEGENERATE,
                None => kind(i as u32) & DEGENERATE != 0,
            };
            filtered = collect_with_huge_pages(bounds.par_iter().enumerate().map(|(i, b)| {
                if degenerate(i) {
                    Aabb::EMPTY
                } else {
                    *b
                }
            }));
            &filtered[..]
        } else {
            bounds
        };
        // A fine binary tree, whose nodes and leaves the collapse chooses from.
        let bin = Bvh::build_with_leaf_size(bounds, FINE_TRAVERSAL_COST, LANES as u32, FINE_LEAF);
        let bounds_all = bin.bounds();
        let collapse::Collapsed { mut nodes, leaves } = collapse::collapse(&bin);
        // The leaves packed in parallel, their triangles fetched as they are.
        let packed = pack::pack(
            bin.prim_indices(),
            &leaves,
            |i| triangle(i).map(Into::into),
            layout,
            keys,
        );
        drop(bin);
        // Leaf children name their leaf until now: their first packet and vertex hint.
        for n in nodes.iter_mut() {
            for i in 0..WIDTH {
                if n.child[i] != EMPTY && n.count[i] > 0 {
                    let (at, hint) = packed.leaves[n.child[i] as usize];
                    n.child[i] = at;
                    n.count[i] |= hint << COUNT_BITS;
                }
            }
        }
        nodes.shrink_to_fit();
        let prims = packed.prims;
        let mut w = WideBvh {
            nodes,
            prims,
            has_tris,
            has_others,
            vertex_prefetch: false,
            kernel: Kernel::detect(),
            bounds: bounds_all,
            prim_count: bounds.len(),
            leaf_count: leaves.len(),
            max_depth: 0,
            sah_cost: 0.0,
        };
        // Read at random by incoherent rays: see `memory.rs`.
        back_with_huge_pages(&w.nodes);
        match &w.prims {
            Packets::Copies(p) => back_with_huge_pages(p),
            Packets::Shared { packets, verts } => {
                back_with_huge_pages(packets);
                back_with_huge_pages(verts.as_slice());
            }
        }
        w.vertex_prefetch = match &w.prims {
            Packets::Shared { verts, .. } => verts.memory_bytes() >= PREFETCH_VERTICES_FROM,
            Packets::Copies(_) => false,
        };
        w.max_depth = if w.nodes.is_empty() { 0 } else { w.depth(0) };
        w.sah_cost = w.compute_sah();
        w
    }

    /// The box-test kernel in use.
    pub fn kernel(&self) -> Kernel {
        self.kernel
    }

    /// Selects the box-test kernel (the portable one is always available; the others only
    /// where the CPU has them, else this returns false and keeps the current one).
    pub fn set_kernel(&mut self, k: Kernel) -> bool {
        if k.available() {
            self.kernel = k;
            true
        } else {
            false
        }
    }

    #[inline]
    pub fn bounds(&self) -> Aabb {
        self.bounds
    }

    #[inline]
    pub fn prim_count(&self) -> usize {
        self.prim_count
    }

    /// Whether triangle vertices are stored (so the `_triangles` queries test them inline).
    pub fn has_triangles(&self) -> bool {
        self.has_tris
    }

    fn depth(&self, n: usize) -> usize {
        let node = &self.nodes[n];
        (0..WIDTH)
            .filter(|&i| node.child[i] != EMPTY && node.count[i] == 0)
            .map(|i| 1 + self.depth(node.child[i] as usize))
            .max()
            .unwrap_or(0)
    }

    /// SAH cost with the binary tree's constants: each interior node costs
    /// [`TRAVERSAL_COST`] weighted by its area (one SIMD test for all children).
    fn compute_sah(&self) -> f32 {
        let ra = self.bounds.surface_area();
        if self.nodes.is_empty() {
            return 0.0;
        }
        if ra.is_nan() || ra <= 0.0 || !ra.is_finite() {
            return self.prim_count as f32;
        }
        let mut cost = TRAVERSAL_COST as f64; // the root
        for n in &self.nodes {
            for i in 0..WIDTH {
                if n.child[i] == EMPTY {
                    continue;
                }
                let a = (n.child_bounds(i).surface_area() / ra) as f64;
                cost += a * if n.count[i] > 0 {
                    leaf_count(n.count[i]) as f64
                } else {
                    TRAVERSAL_COST as f64
                };
            }
        }
        cost as f32
    }

    pub fn info(&self) -> AccelInfo {
        let leaf_prims: usize = self
            .nodes
            .iter()
            .flat_map(|n| n.count.iter())
            .map(|&c| leaf_count(c) as usize)
            .sum();
        AccelInfo {
            prim_count: self.prim_count,
            node_count: self.nodes.len(),
            leaf_count: self.leaf_count,
            max_depth: self.max_depth,
            memory_bytes: self.nodes.capacity() * std::mem::size_of::<WideNode>()
                + self.prims.memory_bytes(),
            avg_leaf_size: if self.leaf_count > 0 {
                leaf_prims as f32 / self.leaf_count as f32
            } else {
                0.0
            },
            sah_cost: self.sah_cost,
            layout: Some(match self.prims {
                Packets::Copies(_) => Layout::Copies,
                Packets::Shared { .. } => Layout::Shared,
            }),
        }
    }
}
