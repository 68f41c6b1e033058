//! The collapse of a fine binary BVH into the 8-wide one, by dynamic programming over the
//! binary tree (Ylitie, Karras and Laine 2017, "Efficient incoherent ray traversal on GPUs
//! through compressed wide BVHs", §3.1).
//!
//! Bottom up, every binary node gets the SAH cost of its subtree when it fills at most
//! `j` = 1…[`WIDTH`] child slots of a wide node: one slot as a leaf (at most
//! [`MAX_LEAF_SIZE`] primitives, one test per packet of four) or as a wide node of its own
//! ([`NODE_COST`] plus the cost of its two children sharing eight slots), or more slots by
//! handing its two children `k` and `j − k` of them. Top down, the cheapest choice is
//! emitted. The binary tree is built fine (leaves of at most one packet, split further where
//! that shrinks their boxes), so the collapse decides the leaves as well as the nodes.
//!
//! Why not the greedy collapse (open the child with the largest area until eight): it keeps
//! the binary builder's leaves, and a binary SAH cannot see a split that only pays off two
//! levels down. Four walls of a room in one leaf span the whole room, and so do any two of
//! them, so no binary split of that leaf is cheaper than the leaf; four leaves of one wall
//! each are, once they share a wide node's slots (cornell-256: 22 % fewer instructions per
//! closest hit, 36 % per shadow ray; benches/README.md).

use super::super::bvh::{Bvh, MAX_LEAF_SIZE};
use super::{WideNode, WIDTH};

/// The SAH cost of one wide node's box test, relative to one leaf packet's triangle test.
pub const NODE_COST: f32 = 0.5;

/// The primitives under each binary node and the cheapest costs of its subtree.
struct Plan<'a> {
    bin: &'a Bvh,
    /// Per binary node: the first of its primitives (in `bin.prim_indices`) and their count.
    range: Vec<[u32; 2]>,
    /// Per binary node: the subtree's cost in at most `j + 1` slots.
    cost: Vec<[f32; WIDTH]>,
    /// Per binary node: whether, as one slot, it is a wide node (else a leaf).
    wide: Vec<bool>,
}

/// Subtrees of at least this many binary nodes plan their two halves in parallel.
const PARALLEL_PLAN: usize = 16 * 1024;

/// One binary subtree's share of the plan: the entries of its nodes, which are contiguous
/// in the depth-first array (the node, its first child's subtree, its second's).
struct Part<'p> {
    range: &'p mut [[u32; 2]],
    cost: &'p mut [[f32; WIDTH]],
    wide: &'p mut [bool],
}

impl Part<'_> {
    /// This part split into its first node and the subtrees starting at `at` and after.
    fn split(&mut self, at: usize) -> (Part<'_>, Part<'_>) {
        let (l_range, r_range) = self.range[1..].split_at_mut(at - 1);
        let (l_cost, r_cost) = self.cost[1..].split_at_mut(at - 1);
        let (l_wide, r_wide) = self.wide[1..].split_at_mut(at - 1);
        (
            Part {
                range: l_range,
                cost: l_cost,
                wide: l_wide,
            },
            Part {
                range: r_range,
                cost: r_cost,
                wide: r_wide,
            },
        )
    }
}

/// Plans binary node `node` (entry `k` of `part`) from its children's entries `l` and `r`.
fn plan_node(node: &crate::accel::bvh::Node, part: &mut Part, k: usize, l: usize, r: usize) {
    let a = area(&node.bounds());
    if node.is_leaf() {
        part.range[k] = [node.offset, node.count as u32];
        part.cost[k] = [a * tests(node.count as u32); WIDTH];
        part.wide[k] = false;
        return;
    }
    debug_assert_eq!(part.range[l][0] + part.range[l][1], part.range[r][0]);
    let count = part.range[l][1] + part.range[r][1];
    part.range[k] = [part.range[l][0], count];
    let (cl, cr) = (part.cost[l], part.cost[r]);
    // The children's cheapest sharing of 2…WIDTH slots, each computed once.
    let open: [f32; WIDTH] = std::array::from_fn(|i| shared(&cl, &cr, i + 1).0);
    let as_node = a * NODE_COST + open[WIDTH - 1];
    let as_leaf = a * tests(count);
    let is_leaf = count as usize <= MAX_LEAF_SIZE && as_leaf <= as_node;
    part.wide[k] = !is_leaf;
    let mut c = [if is_leaf { as_leaf } else { as_node }; WIDTH];
    for j in 2..=WIDTH {
        c[j - 1] = c[j - 2].min(open[j - 1]);
    }
    part.cost[k] = c;
}

/// Plans the binary subtree rooted at node `base`, whose nodes' entries `part` holds: large
/// subtrees by halves in parallel, small ones back to front (children follow their parent).
fn plan_subtree(nodes: &[crate::accel::bvh::Node], base: usize, part: &mut Part) {
    let n = part.cost.len();
    if n < PARALLEL_PLAN || nodes[base].is_leaf() {
        for k in (0..n).rev() {
            let node = &nodes[base + k];
            let (l, r) = (k + 1, (node.offset as usize).wrapping_sub(base));
            plan_node(node, part, k, l, r);
        }
        return;
    }
    let second = nodes[base].offset as usize - base;
    {
        let (mut left, mut right) = part.split(second);
        rayon::join(
            || plan_subtree(nodes, base + 1, &mut left),
            || plan_subtree(nodes, base + second, &mut right),
        );
    }
    plan_node(&nodes[base], part, 0, 1, second);
}

/// The wide nodes (node 0 the root) and the leaves in the order their primitives are stored:
/// each leaf's first primitive and count. A leaf child's `child` word holds its index in
/// that list and its `count` word its primitive count, until the leaves are packed.
pub(super) struct Collapsed {
    pub nodes: Vec<WideNode>,
    pub leaves: Vec<(u32, u32)>,
}

/// Leaf tests for `n` primitives (packets of four).
fn tests(n: u32) -> f32 {
    n.div_ceil(super::LANES as u32) as f32
}

/// A box's surface area as a finite cost weight (boxes of unbounded primitives are huge).
fn area(b: &crate::geometry::Aabb) -> f32 {
    let a = b.surface_area();
    if a.is_finite() {
        a
    } else {
        f32::MAX / 64.0
    }
}

/// The cheapest way for two subtrees to share `j` slots (index `j − 1`; one slot cannot hold
/// two subtrees), and how many of them the first takes.
fn shared(l: &[f32; WIDTH], r: &[f32; WIDTH], j: usize) -> (f32, usize) {
    let mut best = (f32::INFINITY, 1);
    for k in 1..j {
        let c = l[k - 1] + r[j - k - 1];
        if c < best.0 {
            best = (c, k);
        }
    }
    best
}

impl<'a> Plan<'a> {
    fn new(bin: &'a Bvh) -> Plan<'a> {
        let n = bin.nodes.len();
        // Zeroed vectors: the allocator's fresh zero pages, touched first by the planning.
        let mut plan = Plan {
            bin,
            range: vec![[0; 2]; n],
            cost: vec![[0.0; WIDTH]; n],
            wide: vec![false; n],
        };
        let mut part = Part {
            range: &mut plan.range,
            cost: &mut plan.cost,
            wide: &mut plan.wide,
        };
        plan_subtree(&bin.nodes, 0, &mut part);
        plan
    }

    fn children(&self, i: usize) -> (usize, usize) {
        (i + 1, self.bin.nodes[i].offset as usize)
    }

    /// Appends the slots subtree `i` fills when it may take `j` of them: itself, or its
    /// children's slots (the cheaper; itself on a tie).
    fn slots(&self, i: usize, j: usize, out: &mut Vec<usize>) {
        if j > 1 && !self.bin.nodes[i].is_leaf() {
            let (l, r) = self.children(i);
            let (c, k) = shared(&self.cost[l], &self.cost[r], j);
            let own = self.cost[i][0];
            // False for a NaN cost: the subtree then keeps one slot.
            if c < own {
                self.slots(l, k, out);
                self.slots(r, j - k, out);
                return;
            }
        }
        out.push(i);
    }

    /// Emits the wide node for binary interior node `i` (not a leaf as one slot) and its
    /// subtree; returns its index.
    fn emit(&self, i: usize, out: &mut Collapsed) -> u32 {
        let at = out.nodes.len();
        out.nodes.push(WideNode::EMPTY_NODE);
        let (l, r) = self.children(i);
        let (_, k) = shared(&self.cost[l], &self.cost[r], WIDTH);
        let mut kids = Vec::with_capacity(WIDTH);
        self.slots(l, k, &mut kids);
        self.slots(r, WIDTH - k, &mut kids);
        debug_assert!(kids.len() <= WIDTH);
        for (s, &c) in kids.iter().enumerate() {
            let (child, count) = if !self.wide[c] {
                let [first, count] = self.range[c];
                out.leaves.push((first, count));
                ((out.leaves.len() - 1) as u32, count)
            } else {
                (self.emit(c, out), 0)
            };
            let w = &mut out.nodes[at];
            w.set_bounds(s, &self.bin.nodes[c].bounds());
            w.child[s] = child;
            w.count[s] = count;
        }
        at as u32
    }
}

/// Collapses `bin` (whose leaves hold at most [`MAX_LEAF_SIZE`] primitives; finer leaves
/// give the collapse more to choose from) into wide nodes.
pub(super) fn collapse(bin: &Bvh) -> Collapsed {
    let mut out = Collapsed {
        nodes: Vec::new(),
        leaves: Vec::new(),
    };
    if bin.nodes.is_empty() {
        return out;
    }
    let plan = Plan::new(bin);
    if !plan.wide[0] {
        // The whole tree is one leaf: a root with one child.
        let mut n = WideNode::EMPTY_NODE;
        n.set_bounds(0, &bin.nodes[0].bounds());
        let [first, count] = plan.range[0];
        out.leaves.push((first, count));
        n.child[0] = 0;
        n.count[0] = count;
        out.nodes.push(n);
    } else {
        plan.emit(0, &mut out);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::accel::bvh::tests::{soup, tri_bounds, Rng, Tri};
    use crate::geometry::Aabb;

    /// The SAH cost of a collapsed tree in the collapse's own terms, in f64: each wide node's
    /// box times [`NODE_COST`], each leaf's box times its packet tests.
    fn cost_of(c: &Collapsed, root: &Aabb) -> f64 {
        let mut sum = NODE_COST as f64 * root.surface_area() as f64;
        for n in &c.nodes {
            for i in 0..WIDTH {
                if n.child[i] == super::super::EMPTY {
                    continue;
                }
                let a = n.child_bounds(i).surface_area() as f64;
                sum += a * if n.count[i] > 0 {
                    tests(n.count[i]) as f64
                } else {
                    NODE_COST as f64
                };
            }
        }
        sum
    }

    /// The greedy collapse of the same binary tree (Wald et al. 2008: open the interior
    /// child with the largest area until eight; binary leaves stay leaves): one of the trees
    /// the dynamic programme chooses among.
    fn greedy(bin: &Bvh) -> Collapsed {
        fn node(bin: &Bvh, i: usize, out: &mut Collapsed) -> u32 {
            let at = out.nodes.len();
            out.nodes.push(WideNode::EMPTY_NODE);
            let nodes = &bin.nodes;
            let kids = |i: usize| (i + 1, nodes[i].offset as usize);
            let (a, b) = kids(i);
            let mut children = vec![a, b];
            while children.len() < WIDTH {
                let open = (0..children.len())
                    .filter(|&j| !nodes[children[j]].is_leaf())
                    .max_by(|&x, &y| {
                        let area = |j: usize| nodes[children[j]].bounds().surface_area();
                        area(x).total_cmp(&area(y))
                    });
                let Some(j) = open else { break };
                let (l, r) = kids(children[j]);
                children[j] = l;
                children.push(r);
            }
            for (s, &c) in children.iter().enumerate() {
                let (child, count) = if nodes[c].is_leaf() {
                    out.leaves.push((nodes[c].offset, nodes[c].count as u32));
                    ((out.leaves.len() - 1) as u32, nodes[c].count as u32)
                } else {
                    (node(bin, c, out), 0)
                };
                let w = &mut out.nodes[at];
                w.set_bounds(s, &nodes[c].bounds());
                w.child[s] = child;
                w.count[s] = count;
            }
            at as u32
        }
        let mut out = Collapsed {
            nodes: Vec::new(),
            leaves: Vec::new(),
        };
        node(bin, 0, &mut out);
        out
    }

    /// The leaves cover every primitive once, each within size (in storage order for the
    /// dynamic programme's, `ordered`).
    fn check_leaves(c: &Collapsed, prims: usize, ordered: bool) {
        let mut leaves = c.leaves.clone();
        if !ordered {
            leaves.sort();
        }
        let mut next = 0;
        for &(first, count) in &leaves {
            assert_eq!(first, next, "{leaves:?}");
            assert!(count >= 1 && count as usize <= MAX_LEAF_SIZE);
            next += count;
        }
        assert_eq!(next as usize, prims);
    }

    /// On soups of several sizes and clusterings, the emitted tree costs what the programme
    /// computed for it (f32 sums against an f64 recount: a relative 1e-5 is ~100 roundings
    /// of f32) and no more than the greedy collapse of the same binary tree, which is among
    /// the trees it chose from. A wrong split of the slots when emitting, or a cost that
    /// missed a term, fails one of the two.
    #[test]
    fn emitted_tree_costs_what_was_planned_and_at_most_the_greedy_one() {
        let mut rng = Rng::new(5);
        for (n, spread) in [(40, 1.0), (700, 1.0), (3000, 0.2), (3000, 3.0)] {
            let mut tris: Vec<Tri> = soup(&mut rng, n);
            for t in tris.iter_mut() {
                for v in t.iter_mut() {
                    *v *= spread;
                }
            }
            let bounds: Vec<Aabb> = tris.iter().map(tri_bounds).collect();
            // The production tree's parameters.
            use super::super::{FINE_LEAF, FINE_TRAVERSAL_COST, LANES};
            let bin =
                Bvh::build_with_leaf_size(&bounds, FINE_TRAVERSAL_COST, LANES as u32, FINE_LEAF);
            let plan = Plan::new(&bin);
            let dp = collapse(&bin);
            check_leaves(&dp, n, true);
            let root = bin.nodes[0].bounds();
            let planned = plan.cost[0][0] as f64;
            let emitted = cost_of(&dp, &root);
            assert!(
                (emitted - planned).abs() <= 1e-5 * planned,
                "{n}: planned {planned}, emitted {emitted}"
            );
            let g = greedy(&bin);
            check_leaves(&g, n, false);
            let greedy_cost = cost_of(&g, &root);
            assert!(
                emitted <= greedy_cost * (1.0 + 1e-5),
                "{n}: {emitted} > greedy {greedy_cost}"
            );
        }
    }
}
