//! Binned-SAH BVH construction.
//!
//! Each node bins its primitives' centroids into [`BINS`] equal intervals of the centroid
//! bounds on all three axes, evaluates the surface area heuristic at every bin boundary and
//! splits at the cheapest one, or makes a leaf when that is cheaper (and the node holds at most
//! the leaf size asked for, [`MAX_LEAF_SIZE`] or fewer primitives). Nodes of at most
//! [`EXACT_BELOW`] primitives evaluate the SAH exactly instead, between the primitives sorted
//! by centroid. When the SAH cannot split (all centroids coincide, or the node has no area) a
//! node that is too big for a leaf is split at the median by count. Subtrees
//! above [`PARALLEL_SUBTREE`] primitives are built with `rayon::join`, and nodes above
//! [`PARALLEL_BINNING`] primitives bin and bound in parallel chunks; smaller subtrees are
//! built sequentially straight into flat node arrays, and smaller nodes hand their halves the
//! halves' bounds (from the bins) and centroid bounds (gathered while partitioning), so that
//! each level reads the primitives twice (binning, partition) rather than three times. The
//! tree is then flattened depth-first into [`Node`]s. The tree does not depend on the
//! thread count.

use super::{Bvh, Node, MAX_DEPTH, MAX_LEAF_SIZE};
use crate::geometry::Aabb;
use crate::memory::collect_with_huge_pages;
use glam::{Vec3, Vec4};
use rayon::prelude::*;

/// Centroid bins per axis.
const BINS: usize = 16;
/// Subtrees at least this big are built in parallel.
const PARALLEL_SUBTREE: usize = 4096;
/// Nodes at least this big compute bounds and bins in parallel.
const PARALLEL_BINNING: usize = 64 * 1024;
const CHUNK: usize = 16 * 1024;

/// A primitive as the builder moves it: its box in two SIMD registers, 32 bytes (not 40 with
/// a stored centroid; the centroid is one addition away), its index in the unused `w` lanes:
/// the low 23 bits in `lo.w`'s mantissa, the high 9 in `hi.w`'s, each with the exponent of
/// 1.0, so that those lanes hold normal floats in [1, 2) and the arithmetic done on them
/// alongside `x`, `y`, `z` never meets a denormal (which costs a microcode assist on some
/// CPUs).
#[derive(Clone, Copy)]
struct Prim {
    lo: Vec4,
    hi: Vec4,
}

impl Prim {
    fn new(b: &Aabb, index: u32) -> Prim {
        let w = |bits: u32| f32::from_bits(0x3F80_0000 | bits);
        Prim {
            lo: b.min.extend(w(index & 0x7F_FFFF)),
            hi: b.max.extend(w(index >> 23)),
        }
    }
    #[inline]
    fn index(&self) -> u32 {
        (self.lo.w.to_bits() & 0x7F_FFFF) | ((self.hi.w.to_bits() & 0x1FF) << 23)
    }
    /// Twice the centroid. Bins, sorts and medians by centroid give the same answers on
    /// doubled centroids: doubling is exact, and so are the halved bin scale and the doubled
    /// centroid bounds.
    #[inline]
    fn center2(&self) -> Vec4 {
        self.lo + self.hi
    }
}

/// A box being grown, in SIMD registers (`w` lanes unused). Bounds are free of NaN (`build`
/// drops such primitives), so the SIMD min/max gives the bounds `Aabb::union` would, up to
/// the sign of a zero, which no surface area sees. Doubled centroids can be NaN (a box from
/// −∞ to +∞): [`Box4::grow_point`] ignores those.
#[derive(Clone, Copy)]
struct Box4 {
    lo: Vec4,
    hi: Vec4,
}

impl Box4 {
    const EMPTY: Box4 = Box4 {
        lo: Vec4::INFINITY,
        hi: Vec4::NEG_INFINITY,
    };
    #[inline(always)]
    fn grow(&mut self, lo: Vec4, hi: Vec4) {
        self.lo = self.lo.min(lo);
        self.hi = self.hi.max(hi);
    }
    #[inline(always)]
    fn union(mut self, o: &Box4) -> Box4 {
        self.grow(o.lo, o.hi);
        self
    }
    /// Grows the box to `c`; a NaN lane of `c` leaves it as it was (SSE's min and max return
    /// their second operand when either is NaN).
    #[inline(always)]
    fn grow_point(&mut self, c: Vec4) {
        self.lo = c.min(self.lo);
        self.hi = c.max(self.hi);
    }
    /// [`Aabb::surface_area`] of the box, non-empty, with the same operations.
    #[inline(always)]
    fn surface_area(&self) -> f32 {
        let d = self.hi - self.lo;
        2.0 * (d.x * d.y + d.y * d.z + d.z * d.x)
    }
    fn aabb(&self) -> Aabb {
        // An empty box's (+∞, −∞) is `Aabb::EMPTY`.
        Aabb {
            min: self.lo.truncate(),
            max: self.hi.truncate(),
        }
    }
}

enum BuildNode {
    Leaf {
        bounds: Aabb,
        first: u32,
        count: u32,
    },
    Interior {
        bounds: Aabb,
        axis: u8,
        children: Box<(BuildNode, BuildNode)>,
        /// The first child's subtree's node count (where the second starts when flat).
        first_nodes: usize,
    },
    /// A subtree built sequentially, already flat ([`build_flat`]): its interior nodes'
    /// offsets count from its own first node.
    Flat(Vec<Node>),
}

/// Node count, leaf count and max depth of a subtree.
#[derive(Clone, Copy, Default)]
struct Counts {
    nodes: usize,
    leaves: usize,
    depth: usize,
}

impl Counts {
    /// A leaf at `depth`.
    fn leaf(depth: usize) -> Counts {
        Counts {
            nodes: 1,
            leaves: 1,
            depth,
        }
    }
    /// An interior node over subtrees `l` and `r`.
    fn interior(l: Counts, r: Counts) -> Counts {
        Counts {
            nodes: 1 + l.nodes + r.nodes,
            leaves: l.leaves + r.leaves,
            depth: l.depth.max(r.depth),
        }
    }
}

pub(super) fn build(bounds: &[Aabb], traversal_cost: f32, block: u32, max_leaf: usize) -> Bvh {
    assert!((1..=MAX_LEAF_SIZE).contains(&max_leaf));
    assert!(
        bounds.len() < u32::MAX as usize,
        "too many primitives for one BVH"
    );
    let keep = |b: &Aabb| !b.is_empty() && !b.min.is_nan() && !b.max.is_nan();
    // Infinite bounds are kept: their centroids are infinite or NaN, which the bins clamp
    // into the end bins and the centroid bounds ignore.
    let prim = |(i, b): (usize, &Aabb)| Prim::new(b, i as u32);
    let make = |(i, b): (usize, &Aabb)| keep(b).then(|| prim((i, b)));
    // Usually every primitive is kept: then the array is written in place, in parallel.
    let mut prims: Vec<Prim> = if bounds.len() < PARALLEL_BINNING {
        bounds.iter().enumerate().filter_map(make).collect()
    } else if bounds.par_iter().all(keep) {
        collect_with_huge_pages(bounds.par_iter().enumerate().map(prim))
    } else {
        bounds.par_iter().enumerate().filter_map(make).collect()
    };

    if prims.is_empty() {
        return Bvh {
            prim_count: bounds.len(),
            ..Bvh::default()
        };
    }

    let cost = Cost {
        traversal: traversal_cost,
        block: block.max(1),
        max_leaf,
    };
    let (root, counts) = build_node(&mut prims, 0, 0, cost, None);
    // Zeroed (fresh pages, faulted in as `flatten` writes them, on both sides of each join).
    let mut nodes = vec![Node::default(); counts.nodes];
    flatten(&root, &mut nodes, 0);
    drop_tree(root);
    let prim_indices = prims.iter().map(Prim::index).collect();
    Bvh {
        nodes,
        prim_indices,
        prim_count: bounds.len(),
        leaf_count: counts.leaves,
        max_depth: counts.depth,
    }
}

/// Frees the temporary tree, the two halves of the root in parallel.
fn drop_tree(n: BuildNode) {
    if let BuildNode::Interior { children, .. } = n {
        let (a, b) = *children;
        rayon::join(|| drop(a), || drop(b));
    }
}

/// Writes the subtree `n` depth first into `out`, which is exactly its size and starts at
/// node `idx` of the whole array; the two halves of an interior node in parallel (a serial
/// copy of a large tree's nodes took a twentieth of its build).
fn flatten(n: &BuildNode, out: &mut [Node], idx: usize) {
    match n {
        BuildNode::Leaf {
            bounds,
            first,
            count,
        } => {
            out[0] = Node {
                min: bounds.min.to_array(),
                max: bounds.max.to_array(),
                offset: *first,
                count: *count as u16,
                axis: 0,
                _pad: 0,
            }
        }
        BuildNode::Interior {
            bounds,
            axis,
            children,
            first_nodes,
        } => {
            let first = *first_nodes;
            out[0] = Node {
                min: bounds.min.to_array(),
                max: bounds.max.to_array(),
                offset: (idx + 1 + first) as u32,
                count: 0,
                axis: *axis,
                _pad: 0,
            };
            let (l, r) = out[1..].split_at_mut(first);
            rayon::join(
                || flatten(&children.0, l, idx + 1),
                || flatten(&children.1, r, idx + 1 + first),
            );
        }
        BuildNode::Flat(nodes) => {
            debug_assert_eq!(out.len(), nodes.len());
            for (o, n) in out.iter_mut().zip(nodes) {
                *o = *n;
                if !n.is_leaf() {
                    o.offset += idx as u32;
                }
            }
        }
    }
}

/// Bounds of the primitives and of their doubled centroids.
fn node_bounds(prims: &[Prim]) -> (Box4, Box4) {
    let fold = |(mut b, mut c): (Box4, Box4), p: &Prim| {
        b.grow(p.lo, p.hi);
        c.grow_point(p.center2());
        (b, c)
    };
    let merge = |(b0, c0): (Box4, Box4), (b1, c1): (Box4, Box4)| (b0.union(&b1), c0.union(&c1));
    if prims.len() >= PARALLEL_BINNING {
        prims
            .par_chunks(CHUNK)
            .map(|c| c.iter().fold((Box4::EMPTY, Box4::EMPTY), fold))
            .reduce(|| (Box4::EMPTY, Box4::EMPTY), merge)
    } else {
        prims.iter().fold((Box4::EMPTY, Box4::EMPTY), fold)
    }
}

/// Maps (doubled) centroids to bins on each axis; identical arithmetic is used for binning
/// and for partitioning, so a primitive always lands on the side its bin was counted on.
#[derive(Clone, Copy)]
struct BinMap {
    /// The centroid bounds' minimum and the bins per unit on each axis (0 for an axis
    /// without extent), in SIMD registers (`w` 0).
    min_a: Vec4,
    scale_a: Vec4,
}

impl BinMap {
    fn new(cb: &Box4) -> BinMap {
        let cb = cb.aabb();
        let ext = cb.diagonal();
        let mut scale = Vec3::ZERO;
        for k in 0..3 {
            if ext[k] > 0.0 {
                scale[k] = BINS as f32 / ext[k];
            }
        }
        BinMap {
            min_a: cb.min.extend(0.0),
            scale_a: scale.extend(0.0),
        }
    }
    /// The bin of doubled centroid `c` on `axis` (the tests' reference for [`BinMap::bins3`]
    /// and [`BinMap::goes_left`]).
    #[cfg(test)]
    fn bin(&self, c: Vec4, axis: usize) -> usize {
        // Clamped first, in floats (NaN → 0: `max` returns the other operand), so the last
        // boundary maps into the last bin and the conversion is a plain truncation.
        let v = ((c[axis] - self.min_a[axis]) * self.scale_a[axis])
            .max(0.0)
            .min((BINS - 1) as f32);
        v as u32 as usize
    }
    /// Whether doubled centroid `c` falls in bin `split` or below on `axis` (`limit` is
    /// `split + 1` in every lane): the bin is at most `split` exactly when the scaled offset
    /// (the same IEEE operations as the binning's) is below `split + 1`, or NaN (bin 0). No
    /// clamp, no conversion, and no jump to pick the axis's lane, which made the partition
    /// the build's costliest loop.
    #[inline(always)]
    fn goes_left(&self, c: Vec4, axis: usize, limit: Vec4) -> bool {
        let v = (c - self.min_a) * self.scale_a;
        v.cmpge(limit).bitmask() & (1 << axis) == 0
    }
    /// [`BinMap::bin`] on all three axes at once: the same IEEE operations lane by lane (the
    /// SIMD `max` also returns its second operand, 0, for NaN), so the same bins.
    #[inline]
    fn bins3(&self, c: Vec4) -> [usize; 3] {
        let v = ((c - self.min_a) * self.scale_a)
            .max(Vec4::ZERO)
            .min(Vec4::splat((BINS - 1) as f32));
        #[cfg(target_arch = "x86_64")]
        {
            use std::arch::x86_64::{_mm_cvttps_epi32, _mm_storeu_si128};
            let mut lanes = [0u32; 4];
            // SAFETY: SSE2 is part of x86_64; the store writes 16 bytes into `lanes`, which
            // has 16. Every lane, `w` too, was clamped into [0, BINS − 1] (NaN to 0), where
            // truncation is exact.
            unsafe {
                _mm_storeu_si128(
                    lanes.as_mut_ptr().cast(),
                    _mm_cvttps_epi32(std::arch::x86_64::__m128::from(v)),
                );
            }
            [lanes[0] as usize, lanes[1] as usize, lanes[2] as usize]
        }
        #[cfg(not(target_arch = "x86_64"))]
        {
            [
                v.x as u32 as usize,
                v.y as u32 as usize,
                v.z as u32 as usize,
            ]
        }
    }
}

/// A bin while primitives are added: its bounds as a [`Box4`], two min/max instructions per
/// primitive where `Aabb::grow` takes six scalar selects.
#[derive(Clone, Copy)]
struct BinAcc {
    b: Box4,
    count: u32,
}

type BinAccs = [[BinAcc; BINS]; 3];

const EMPTY_ACC: BinAcc = BinAcc {
    b: Box4::EMPTY,
    count: 0,
};

/// Primitives from this many on are binned into two sets of bins, alternately, merged at the
/// end: consecutive primitives often fall into the same bins, and with one set each would
/// wait for the previous one's update of them.
const TWO_BIN_SETS_FROM: usize = 256;

const _: () = assert!(BINS.is_power_of_two());

/// Bins `prims` into `bins` (which start empty). Filled in place: returned by value, the
/// 2.3 KB of bins were copied three times per node.
fn bin_prims(prims: &[Prim], map: &BinMap, bins: &mut BinAccs) {
    #[inline(always)]
    fn add(bins: &mut BinAccs, p: &Prim, map: &BinMap) {
        for (axis, &i) in map.bins3(p.center2()).iter().enumerate() {
            // `i` is below BINS already (clamped); the mask tells the compiler so, which
            // drops a bounds check per axis.
            let b = &mut bins[axis][i & (BINS - 1)];
            b.count += 1;
            b.b.grow(p.lo, p.hi);
        }
    }
    let bin_chunk = |chunk: &[Prim], bins: &mut BinAccs| {
        if chunk.len() < TWO_BIN_SETS_FROM {
            for p in chunk {
                add(bins, p, map);
            }
            return;
        }
        let mut other: BinAccs = [[EMPTY_ACC; BINS]; 3];
        let pairs = chunk.chunks_exact(2);
        for p in pairs.remainder() {
            add(bins, p, map);
        }
        for pair in pairs {
            add(bins, &pair[0], map);
            add(&mut other, &pair[1], map);
        }
        merge_bins(bins, &other);
    };
    if prims.len() >= PARALLEL_BINNING {
        *bins = prims
            .par_chunks(CHUNK)
            .map(|chunk| {
                let mut b = [[EMPTY_ACC; BINS]; 3];
                bin_chunk(chunk, &mut b);
                b
            })
            .reduce(
                || [[EMPTY_ACC; BINS]; 3],
                |mut a, b| {
                    merge_bins(&mut a, &b);
                    a
                },
            );
    } else {
        bin_chunk(prims, bins);
    }
}

fn merge_bins(a: &mut BinAccs, b: &BinAccs) {
    for (a, b) in a.iter_mut().flatten().zip(b.iter().flatten()) {
        a.count += b.count;
        a.b = a.b.union(&b.b);
    }
}

/// SAH constants: the cost of a traversal step relative to one leaf test, and how many
/// primitives one leaf test covers (1, or 4 for leaves tested four triangles at a time, where a
/// leaf of 5 costs as much as one of 8: Embree's "blocks" SAH).
#[derive(Clone, Copy)]
struct Cost {
    traversal: f32,
    block: u32,
    /// The most primitives a leaf may hold (at most [`MAX_LEAF_SIZE`]).
    max_leaf: usize,
}

impl Cost {
    /// Leaf tests for `n` primitives.
    #[inline]
    fn tests(self, n: u32) -> f32 {
        n.div_ceil(self.block) as f32
    }
}

/// The cheapest SAH split: (cost, axis, last bin on the left side).
fn best_split(bins: &BinAccs, map: &BinMap, area: f32, c: Cost) -> Option<(f32, usize, usize)> {
    let mut best: Option<(f32, usize, usize)> = None;
    for (axis, bins) in bins.iter().enumerate() {
        if map.scale_a[axis] == 0.0 {
            continue;
        }
        // Right-to-left sweep: cost contribution of the right side for a split after bin i.
        let mut right = [0.0f32; BINS];
        let mut b = Box4::EMPTY;
        let mut n = 0u32;
        for i in (1..BINS).rev() {
            b = b.union(&bins[i].b);
            n += bins[i].count;
            right[i - 1] = if n > 0 {
                c.tests(n) * b.surface_area()
            } else {
                f32::NAN
            };
        }
        let mut b = Box4::EMPTY;
        let mut n = 0u32;
        for i in 0..BINS - 1 {
            b = b.union(&bins[i].b);
            n += bins[i].count;
            if n == 0 || right[i].is_nan() {
                continue;
            }
            let cost = c.traversal + (c.tests(n) * b.surface_area() + right[i]) / area;
            if !matches!(best, Some((c, _, _)) if c <= cost) {
                best = Some((cost, axis, i));
            }
        }
    }
    best
}

/// Lomuto partition: moves the elements satisfying `pred` to the front; returns their count.
/// `seen(p, front)` is told each element's side (the halves' centroid bounds are gathered
/// there; a no-op compiles away).
fn partition(
    prims: &mut [Prim],
    pred: impl Fn(&Prim) -> bool,
    mut seen: impl FnMut(&Prim, bool),
) -> usize {
    let mut i = 0;
    for j in 0..prims.len() {
        let front = pred(&prims[j]);
        seen(&prims[j], front);
        if front {
            prims.swap(i, j);
            i += 1;
        }
    }
    i
}

fn ceil_log2(n: usize) -> usize {
    if n <= 1 {
        0
    } else {
        (usize::BITS - (n - 1).leading_zeros()) as usize
    }
}

fn leaf(bounds: Aabb, first: usize, count: usize, depth: usize) -> (BuildNode, Counts) {
    debug_assert!(count > 0 && count <= MAX_LEAF_SIZE);
    (
        BuildNode::Leaf {
            bounds,
            first: first as u32,
            count: count as u32,
        },
        Counts::leaf(depth),
    )
}

/// How a node over some primitives is built.
enum Split {
    Leaf(Aabb),
    /// Split into `prims[..mid]` and `prims[mid..]` (already partitioned) along `axis`;
    /// with the halves' bounds and centroid bounds where the split found them.
    Interior {
        bounds: Aabb,
        axis: usize,
        mid: usize,
        halves: Option<[(Box4, Box4); 2]>,
    },
}

/// Nodes with at most this many primitives are split by an exact sweep ([`split_exact`]).
const EXACT_BELOW: usize = 8;

/// `f`'s bits as an integer whose order is `f32::total_cmp`'s (the same transform: negative
/// floats' magnitude bits flipped).
#[inline(always)]
fn total_order_key(f: f32) -> i32 {
    let b = f.to_bits() as i32;
    b ^ ((((b >> 31) as u32) >> 1) as i32)
}

/// [`split`] for a small node: the SAH at every position between the primitives sorted
/// by centroid on each axis, which for a few primitives is both exact and cheaper than
/// binning. Leaf when that is no more expensive, as the binned split decides.
fn split_exact(prims: &mut [Prim], ct: Cost, bounds: Aabb) -> Split {
    let n = prims.len();
    debug_assert!((2..=EXACT_BELOW).contains(&n));
    let area = bounds.surface_area();
    let mut order = [[0u8; EXACT_BELOW]; 3];
    // The doubled centroids as integers that order as `f32::total_cmp` orders the floats:
    // computed once each, not twice per comparison (with a jump to pick the axis's lane).
    let mut keys = [[0i32; EXACT_BELOW]; 3];
    for (k, p) in prims.iter().enumerate() {
        let c = p.center2();
        keys[0][k] = total_order_key(c.x);
        keys[1][k] = total_order_key(c.y);
        keys[2][k] = total_order_key(c.z);
    }
    let mut best: Option<(f32, usize, usize)> = None;
    for (axis, order) in order.iter_mut().enumerate() {
        let order = &mut order[..n];
        for (i, o) in order.iter_mut().enumerate() {
            *o = i as u8;
        }
        // Insertion sort (stable: equal centroids keep their order), for a handful.
        let key = |o: u8| keys[axis][o as usize];
        for i in 1..n {
            let mut j = i;
            while j > 0 && key(order[j - 1]) > key(order[j]) {
                order.swap(j - 1, j);
                j -= 1;
            }
        }
        let mut right = [0.0f32; EXACT_BELOW];
        let mut b = Box4::EMPTY;
        for i in (1..n).rev() {
            let p = &prims[order[i] as usize];
            b.grow(p.lo, p.hi);
            right[i] = ct.tests((n - i) as u32) * b.surface_area();
        }
        let mut b = Box4::EMPTY;
        for i in 1..n {
            let p = &prims[order[i - 1] as usize];
            b.grow(p.lo, p.hi);
            let cost = ct.traversal + (ct.tests(i as u32) * b.surface_area() + right[i]) / area;
            if !matches!(best, Some((c, _, _)) if c <= cost) {
                best = Some((cost, axis, i));
            }
        }
    }
    let Some((cost, axis, mid)) = best else {
        return Split::Leaf(bounds);
    };
    if n <= ct.max_leaf && ct.tests(n as u32) <= cost {
        return Split::Leaf(bounds);
    }
    let mut sorted = [prims[0]; EXACT_BELOW];
    for (s, &o) in sorted.iter_mut().zip(&order[axis][..n]) {
        *s = prims[o as usize];
    }
    prims.copy_from_slice(&sorted[..n]);
    let halves = [&prims[..mid], &prims[mid..]].map(node_bounds);
    Split::Interior {
        bounds,
        axis,
        mid,
        halves: Some(halves),
    }
}

/// Decides the node over `prims` (at `depth`) and, for an interior node, partitions them.
/// `nb`: their bounds and centroid bounds, if known.
fn split(prims: &mut [Prim], depth: usize, ct: Cost, nb: Option<(Box4, Box4)>) -> Split {
    let n = prims.len();
    let (bounds, cbounds) = nb.unwrap_or_else(|| node_bounds(prims));
    let bounds = bounds.aabb();
    if n == 1 {
        return Split::Leaf(bounds);
    }

    let area = bounds.surface_area();
    // Each exact split takes at least one primitive off: `n` levels at most from here.
    if n <= EXACT_BELOW && depth + n < MAX_DEPTH && area > 0.0 && area.is_finite() {
        return split_exact(prims, ct, bounds);
    }
    let map = BinMap::new(&cbounds);
    // Depth guard: if a median split would be needed from here to keep every leaf within
    // MAX_DEPTH, stop using the SAH (which may split unevenly).
    let median_depth = ceil_log2(n.div_ceil(ct.max_leaf));
    let sah_allowed = depth + median_depth + 1 < MAX_DEPTH;

    let axis = cbounds.aabb().max_extent_axis();
    if sah_allowed && area > 0.0 && area.is_finite() && map.scale_a != Vec4::ZERO {
        let mut bins = [[EMPTY_ACC; BINS]; 3];
        bin_prims(prims, &map, &mut bins);
        if let Some((cost, a, split)) = best_split(&bins, &map, area, ct) {
            let leaf_cost = ct.tests(n as u32);
            if n <= ct.max_leaf && leaf_cost <= cost {
                return Split::Leaf(bounds);
            }
            let limit = Vec4::splat((split + 1) as f32);
            let goes_left = |p: &Prim| map.goes_left(p.center2(), a, limit);
            // Small nodes also gather their halves' centroid bounds while partitioning, and
            // take the halves' bounds from the bins, sparing each half a pass over its
            // primitives. Large ones leave that to the halves, which do it in parallel.
            let (m, halves) = if n < PARALLEL_BINNING {
                let (mut front_cb, mut back_cb) = (Box4::EMPTY, Box4::EMPTY);
                let m = partition(prims, goes_left, |p, front| {
                    let side = if front { &mut front_cb } else { &mut back_cb };
                    side.grow_point(p.center2());
                });
                let side = |bins: &[BinAcc]| bins.iter().fold(Box4::EMPTY, |b, x| b.union(&x.b));
                let (lb, rb) = (side(&bins[a][..=split]), side(&bins[a][split + 1..]));
                (m, Some([(lb, front_cb), (rb, back_cb)]))
            } else {
                (partition(prims, goes_left, |_, _| {}), None)
            };
            debug_assert!(m > 0 && m < n);
            if m > 0 && m < n {
                return Split::Interior {
                    bounds,
                    axis: a,
                    mid: m,
                    halves,
                };
            }
        }
    }
    if n <= ct.max_leaf {
        return Split::Leaf(bounds);
    }
    // Median split by count along the widest centroid axis.
    let mid = n / 2;
    prims.select_nth_unstable_by(mid, |a, b| a.center2()[axis].total_cmp(&b.center2()[axis]));
    Split::Interior {
        bounds,
        axis,
        mid,
        halves: None,
    }
}

/// Builds the subtree over `prims`, which start at `first` in the whole primitive array:
/// large subtrees as a tree whose halves are built in parallel, small ones sequentially and
/// flat ([`build_flat`]), with no allocation per node.
fn build_node(
    prims: &mut [Prim],
    first: usize,
    depth: usize,
    ct: Cost,
    nb: Option<(Box4, Box4)>,
) -> (BuildNode, Counts) {
    if prims.len() < PARALLEL_SUBTREE {
        let mut nodes = Vec::new();
        let counts = build_flat(prims, first, depth, ct, nb, &mut nodes);
        return (BuildNode::Flat(nodes), counts);
    }
    match split(prims, depth, ct, nb) {
        Split::Leaf(bounds) => leaf(bounds, first, prims.len(), depth),
        Split::Interior {
            bounds,
            axis,
            mid,
            halves,
        } => {
            let (left, right) = prims.split_at_mut(mid);
            let (lb, rb) = (halves.map(|h| h[0]), halves.map(|h| h[1]));
            let ((l, lc), (r, rc)) = rayon::join(
                || build_node(left, first, depth + 1, ct, lb),
                || build_node(right, first + mid, depth + 1, ct, rb),
            );
            (
                BuildNode::Interior {
                    bounds,
                    axis: axis as u8,
                    children: Box::new((l, r)),
                    first_nodes: lc.nodes,
                },
                Counts::interior(lc, rc),
            )
        }
    }
}

/// Builds the subtree over `prims` (starting at `first`) sequentially, appending its nodes
/// to `out` depth first; an interior node's `offset` is its second child's index in `out`.
fn build_flat(
    prims: &mut [Prim],
    first: usize,
    depth: usize,
    ct: Cost,
    nb: Option<(Box4, Box4)>,
    out: &mut Vec<Node>,
) -> Counts {
    let node = |b: &Aabb, offset: u32, count: usize, axis: usize| Node {
        min: b.min.to_array(),
        max: b.max.to_array(),
        offset,
        count: count as u16,
        axis: axis as u8,
        _pad: 0,
    };
    match split(prims, depth, ct, nb) {
        Split::Leaf(bounds) => {
            debug_assert!(!prims.is_empty() && prims.len() <= MAX_LEAF_SIZE);
            out.push(node(&bounds, first as u32, prims.len(), 0));
            Counts::leaf(depth)
        }
        Split::Interior {
            bounds,
            axis,
            mid,
            halves,
        } => {
            let at = out.len();
            out.push(node(&bounds, 0, 0, axis));
            let (left, right) = prims.split_at_mut(mid);
            let (lb, rb) = (halves.map(|h| h[0]), halves.map(|h| h[1]));
            let lc = build_flat(left, first, depth + 1, ct, lb, out);
            out[at].offset = out.len() as u32;
            let rc = build_flat(right, first + mid, depth + 1, ct, rb, out);
            Counts::interior(lc, rc)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The clamped truncation picks the bin the saturating conversion did: `as usize` (NaN
    /// and negatives to 0), then the last boundary and beyond into the last bin.
    #[test]
    fn bin_matches_the_saturating_conversion() {
        let map = BinMap::new(&Box4 {
            lo: Vec4::new(-1.0, -1.0, -1.0, 1.0),
            hi: Vec4::new(1.0, 3.0, 1e30, 1.5),
        });
        let mut xs = vec![
            f32::NAN,
            f32::INFINITY,
            f32::NEG_INFINITY,
            -0.0,
            0.0,
            f32::MIN_POSITIVE,
            f32::MAX,
            f32::MIN,
            -1.0,
            1.0,
            3.0,
            1e30,
        ];
        let mut rng = crate::math::rng::XorShift64Star(3);
        xs.extend((0..10_000).map(|_| (rng.next_f32() * 2.4 - 1.2) * 4.0));
        for &x in &xs {
            // `w` as a primitive's doubled centroid has it: a float in [2, 4).
            let c = Vec3::splat(x).extend(3.0);
            for axis in 0..3 {
                let reference =
                    (((c[axis] - map.min_a[axis]) * map.scale_a[axis]) as usize).min(BINS - 1);
                assert_eq!(map.bin(c, axis), reference, "x = {x}, axis {axis}");
            }
        }
        // The three-lane form picks each axis's bin, with a different value on each axis.
        for (i, &x) in xs.iter().enumerate() {
            let (y, z) = (xs[(i * 7 + 3) % xs.len()], xs[(i * 13 + 5) % xs.len()]);
            let c = Vec4::new(x, y, z, 3.0);
            let expected = [map.bin(c, 0), map.bin(c, 1), map.bin(c, 2)];
            assert_eq!(map.bins3(c), expected, "c = {c}");
            // The partition's side agrees with the bin for every split.
            for split in 0..BINS - 1 {
                let limit = Vec4::splat((split + 1) as f32);
                for (axis, &bin) in expected.iter().enumerate() {
                    assert_eq!(
                        map.goes_left(c, axis, limit),
                        bin <= split,
                        "c = {c}, axis {axis}, split {split}"
                    );
                }
            }
        }
    }

    /// The integer keys order floats as `total_cmp` does, NaN, infinities and signed zeros too.
    #[test]
    fn total_order_keys_sort_as_total_cmp() {
        let mut rng = crate::math::rng::XorShift64Star(9);
        let mut xs = vec![
            f32::NAN,
            -f32::NAN,
            f32::INFINITY,
            f32::NEG_INFINITY,
            0.0,
            -0.0,
        ];
        xs.extend([
            f32::MIN_POSITIVE,
            -f32::MIN_POSITIVE,
            1e-45,
            -1e-45,
            f32::MAX,
            f32::MIN,
        ]);
        xs.extend((0..500).map(|_| (rng.next_f32() - 0.5) * 1e3));
        for &a in &xs {
            for &b in &xs {
                assert_eq!(
                    total_order_key(a).cmp(&total_order_key(b)),
                    a.total_cmp(&b),
                    "{a} against {b}"
                );
            }
        }
    }

    /// A primitive keeps its index (every bit of it, split over the two `w` lanes), its box
    /// and its doubled centroid; the `w` lanes are normal floats whatever the index.
    #[test]
    fn prims_keep_index_box_and_centroid() {
        let b = Aabb::new(Vec3::new(-1.5, 0.25, 3.0), Vec3::new(2.0, 0.5, 1e20));
        for index in [
            0,
            1,
            0x7F_FFFF,
            0x80_0000,
            0x1234_5678,
            u32::MAX - 1,
            u32::MAX,
        ] {
            let p = Prim::new(&b, index);
            assert_eq!(p.index(), index);
            assert_eq!((p.lo.truncate(), p.hi.truncate()), (b.min, b.max));
            assert_eq!(p.center2().truncate(), b.min + b.max);
            assert!(p.lo.w.is_normal() && p.hi.w.is_normal() && p.center2().w.is_normal());
        }
    }
}
