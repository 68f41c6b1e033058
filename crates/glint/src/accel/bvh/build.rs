//! Binned-SAH BVH construction.
//!
//! Each node bins its primitives' centroids into [`BINS`] equal intervals of the centroid
//! bounds on all three axes, evaluates the surface area heuristic at every bin boundary and
//! splits at the cheapest one, or makes a leaf when that is cheaper (and the node holds at most
//! [`MAX_LEAF_SIZE`] primitives). When the SAH cannot split (all centroids coincide, or the node
//! has no area) a node that is too big for a leaf is split at the median by count. Subtrees
//! above [`PARALLEL_SUBTREE`] primitives are built with `rayon::join`, and nodes above
//! [`PARALLEL_BINNING`] primitives bin and bound in parallel chunks. The tree is then
//! flattened depth-first into [`Node`]s.

use super::{Bvh, Node, MAX_DEPTH, MAX_LEAF_SIZE};
use crate::geometry::Aabb;
use glam::{Vec3, Vec3A};
use rayon::prelude::*;

/// Centroid bins per axis.
const BINS: usize = 16;
/// Subtrees at least this big are built in parallel.
const PARALLEL_SUBTREE: usize = 4096;
/// Nodes at least this big compute bounds and bins in parallel.
const PARALLEL_BINNING: usize = 64 * 1024;
const CHUNK: usize = 16 * 1024;

#[derive(Clone, Copy)]
struct Prim {
    bounds: Aabb,
    centroid: Vec3,
    index: u32,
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
    },
}

/// Node count, leaf count and max depth of a subtree.
#[derive(Clone, Copy, Default)]
struct Counts {
    nodes: usize,
    leaves: usize,
    depth: usize,
}

#[derive(Clone, Copy)]
struct Bin {
    bounds: Aabb,
    count: u32,
}

impl Default for Bin {
    fn default() -> Self {
        Bin {
            bounds: Aabb::EMPTY,
            count: 0,
        }
    }
}

type Bins = [[Bin; BINS]; 3];

pub(super) fn build(bounds: &[Aabb], traversal_cost: f32, block: u32) -> Bvh {
    assert!(
        bounds.len() < u32::MAX as usize,
        "too many primitives for one BVH"
    );
    let make = |(i, b): (usize, &Aabb)| {
        let ok = !b.is_empty() && !b.min.is_nan() && !b.max.is_nan();
        ok.then(|| {
            let mut c = b.centroid();
            // Infinite bounds: keep the primitive, bin it anywhere.
            for k in 0..3 {
                if !c[k].is_finite() {
                    c[k] = 0.0;
                }
            }
            Prim {
                bounds: *b,
                centroid: c,
                index: i as u32,
            }
        })
    };
    let mut prims: Vec<Prim> = if bounds.len() >= PARALLEL_BINNING {
        bounds.par_iter().enumerate().filter_map(make).collect()
    } else {
        bounds.iter().enumerate().filter_map(make).collect()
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
    };
    let (root, counts) = build_node(&mut prims, 0, 0, cost);
    let mut nodes = Vec::with_capacity(counts.nodes);
    flatten(&root, &mut nodes);
    debug_assert_eq!(nodes.len(), counts.nodes);
    drop_tree(root);
    let prim_indices = prims.iter().map(|p| p.index).collect();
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

fn flatten(n: &BuildNode, out: &mut Vec<Node>) {
    let idx = out.len();
    match n {
        BuildNode::Leaf {
            bounds,
            first,
            count,
        } => out.push(Node {
            min: bounds.min.to_array(),
            max: bounds.max.to_array(),
            offset: *first,
            count: *count as u16,
            axis: 0,
            _pad: 0,
        }),
        BuildNode::Interior {
            bounds,
            axis,
            children,
        } => {
            out.push(Node {
                min: bounds.min.to_array(),
                max: bounds.max.to_array(),
                offset: 0,
                count: 0,
                axis: *axis,
                _pad: 0,
            });
            flatten(&children.0, out);
            out[idx].offset = out.len() as u32;
            flatten(&children.1, out);
        }
    }
}

/// Bounds of the primitives and of their centroids.
fn node_bounds(prims: &[Prim]) -> (Aabb, Aabb) {
    let fold = |(b, c): (Aabb, Aabb), p: &Prim| (b.union(&p.bounds), c.union_point(p.centroid));
    let merge = |(b0, c0): (Aabb, Aabb), (b1, c1): (Aabb, Aabb)| (b0.union(&b1), c0.union(&c1));
    if prims.len() >= PARALLEL_BINNING {
        prims
            .par_chunks(CHUNK)
            .map(|c| c.iter().fold((Aabb::EMPTY, Aabb::EMPTY), fold))
            .reduce(|| (Aabb::EMPTY, Aabb::EMPTY), merge)
    } else {
        prims.iter().fold((Aabb::EMPTY, Aabb::EMPTY), fold)
    }
}

/// Maps centroids to bins on each axis; identical arithmetic is used for binning and for
/// partitioning, so a primitive always lands on the side its bin was counted on.
#[derive(Clone, Copy)]
struct BinMap {
    min: Vec3,
    scale: Vec3,
}

impl BinMap {
    fn new(cb: &Aabb) -> BinMap {
        let ext = cb.diagonal();
        let mut scale = Vec3::ZERO;
        for k in 0..3 {
            if ext[k] > 0.0 {
                scale[k] = BINS as f32 / ext[k];
            }
        }
        BinMap { min: cb.min, scale }
    }
    #[inline]
    fn bin(&self, c: Vec3, axis: usize) -> usize {
        // Clamped first, in floats (NaN → 0: `max` returns the other operand), so the last
        // boundary maps into the last bin and the conversion is a plain truncation: the same
        // bin as a saturating `as usize` then `min`, without its range fix-ups (which cost a
        // seventh of the build: this runs four times per primitive per level).
        let v = ((c[axis] - self.min[axis]) * self.scale[axis])
            .max(0.0)
            .min((BINS - 1) as f32);
        v as u32 as usize
    }
}

/// A bin while primitives are added: its bounds in SIMD registers (`Vec3A`), two min/max
/// instructions per primitive where `Aabb::grow` takes six scalar selects. Bounds are free of
/// NaN (`build` drops such primitives), so the SIMD min/max gives the same bounds, up to the
/// sign of a zero, which no surface area sees; bins only price splits, so the tree is the same.
#[derive(Clone, Copy)]
struct BinAcc {
    lo: Vec3A,
    hi: Vec3A,
    count: u32,
}

type BinAccs = [[BinAcc; BINS]; 3];

const EMPTY_ACC: BinAcc = BinAcc {
    lo: Vec3A::INFINITY,
    hi: Vec3A::NEG_INFINITY,
    count: 0,
};

fn bin_prims(prims: &[Prim], map: &BinMap) -> Bins {
    let bin_chunk = |chunk: &[Prim]| {
        let mut bins: BinAccs = [[EMPTY_ACC; BINS]; 3];
        for p in chunk {
            let (lo, hi) = (Vec3A::from(p.bounds.min), Vec3A::from(p.bounds.max));
            for (axis, axis_bins) in bins.iter_mut().enumerate() {
                let b = &mut axis_bins[map.bin(p.centroid, axis)];
                b.count += 1;
                b.lo = b.lo.min(lo);
                b.hi = b.hi.max(hi);
            }
        }
        bins
    };
    let merge = |mut a: BinAccs, b: BinAccs| {
        for (a, b) in a.iter_mut().flatten().zip(b.iter().flatten()) {
            a.count += b.count;
            a.lo = a.lo.min(b.lo);
            a.hi = a.hi.max(b.hi);
        }
        a
    };
    let accs = if prims.len() >= PARALLEL_BINNING {
        prims
            .par_chunks(CHUNK)
            .map(bin_chunk)
            .reduce(|| [[EMPTY_ACC; BINS]; 3], merge)
    } else {
        bin_chunk(prims)
    };
    // An empty bin's (+∞, −∞) is `Aabb::EMPTY`.
    accs.map(|axis| {
        axis.map(|b| Bin {
            bounds: Aabb {
                min: b.lo.into(),
                max: b.hi.into(),
            },
            count: b.count,
        })
    })
}

/// SAH constants: the cost of a traversal step relative to one leaf test, and how many
/// primitives one leaf test covers (1, or 4 for leaves tested four triangles at a time, where a
/// leaf of 5 costs as much as one of 8: Embree's "blocks" SAH).
#[derive(Clone, Copy)]
struct Cost {
    traversal: f32,
    block: u32,
}

impl Cost {
    /// Leaf tests for `n` primitives.
    #[inline]
    fn tests(self, n: u32) -> f32 {
        n.div_ceil(self.block) as f32
    }
}

/// The cheapest SAH split: (cost, axis, last bin on the left side).
fn best_split(bins: &Bins, map: &BinMap, area: f32, c: Cost) -> Option<(f32, usize, usize)> {
    let mut best: Option<(f32, usize, usize)> = None;
    for (axis, bins) in bins.iter().enumerate() {
        if map.scale[axis] == 0.0 {
            continue;
        }
        // Right-to-left sweep: cost contribution of the right side for a split after bin i.
        let mut right = [0.0f32; BINS];
        let mut b = Aabb::EMPTY;
        let mut n = 0u32;
        for i in (1..BINS).rev() {
            b.grow(&bins[i].bounds);
            n += bins[i].count;
            right[i - 1] = if n > 0 {
                c.tests(n) * b.surface_area()
            } else {
                f32::NAN
            };
        }
        let mut b = Aabb::EMPTY;
        let mut n = 0u32;
        for i in 0..BINS - 1 {
            b.grow(&bins[i].bounds);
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
fn partition(prims: &mut [Prim], pred: impl Fn(&Prim) -> bool) -> usize {
    let mut i = 0;
    for j in 0..prims.len() {
        if pred(&prims[j]) {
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
        Counts {
            nodes: 1,
            leaves: 1,
            depth,
        },
    )
}

/// Builds the subtree over `prims`, which start at `first` in the whole primitive array.
fn build_node(prims: &mut [Prim], first: usize, depth: usize, ct: Cost) -> (BuildNode, Counts) {
    let n = prims.len();
    let (bounds, cbounds) = node_bounds(prims);
    if n == 1 {
        return leaf(bounds, first, n, depth);
    }

    let area = bounds.surface_area();
    let map = BinMap::new(&cbounds);
    // Depth guard: if a median split would be needed from here to keep every leaf within
    // MAX_DEPTH, stop using the SAH (which may split unevenly).
    let median_depth = ceil_log2(n.div_ceil(MAX_LEAF_SIZE));
    let sah_allowed = depth + median_depth + 1 < MAX_DEPTH;

    let mut mid = None;
    let mut axis = cbounds.max_extent_axis();
    if sah_allowed && area > 0.0 && area.is_finite() && map.scale != Vec3::ZERO {
        let bins = bin_prims(prims, &map);
        if let Some((cost, a, split)) = best_split(&bins, &map, area, ct) {
            let leaf_cost = ct.tests(n as u32);
            if n <= MAX_LEAF_SIZE && leaf_cost <= cost {
                return leaf(bounds, first, n, depth);
            }
            let m = partition(prims, |p| map.bin(p.centroid, a) <= split);
            debug_assert!(m > 0 && m < n);
            if m > 0 && m < n {
                mid = Some(m);
                axis = a;
            }
        }
    }
    let mid = match mid {
        Some(m) => m,
        None => {
            if n <= MAX_LEAF_SIZE {
                return leaf(bounds, first, n, depth);
            }
            // Median split by count along the widest centroid axis.
            let m = n / 2;
            prims.select_nth_unstable_by(m, |a, b| a.centroid[axis].total_cmp(&b.centroid[axis]));
            m
        }
    };

    let (left, right) = prims.split_at_mut(mid);
    let ((l, lc), (r, rc)) = if n >= PARALLEL_SUBTREE {
        rayon::join(
            || build_node(left, first, depth + 1, ct),
            || build_node(right, first + mid, depth + 1, ct),
        )
    } else {
        (
            build_node(left, first, depth + 1, ct),
            build_node(right, first + mid, depth + 1, ct),
        )
    };
    (
        BuildNode::Interior {
            bounds,
            axis: axis as u8,
            children: Box::new((l, r)),
        },
        Counts {
            nodes: 1 + lc.nodes + rc.nodes,
            leaves: lc.leaves + rc.leaves,
            depth: lc.depth.max(rc.depth),
        },
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The clamped truncation picks the bin the saturating conversion did: `as usize` (NaN
    /// and negatives to 0), then the last boundary and beyond into the last bin.
    #[test]
    fn bin_matches_the_saturating_conversion() {
        let map = BinMap::new(&Aabb::new(Vec3::splat(-1.0), Vec3::new(1.0, 3.0, 1e30)));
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
            let c = Vec3::splat(x);
            for axis in 0..3 {
                let reference =
                    (((c[axis] - map.min[axis]) * map.scale[axis]) as usize).min(BINS - 1);
                assert_eq!(map.bin(c, axis), reference, "x = {x}, axis {axis}");
            }
        }
    }
}
