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
use crate::memory::vec_with_huge_pages;

/// The SAH cost of one wide node's box test, relative to one leaf packet's triangle test.
pub const NODE_COST: f32 = 0.5;

/// The choices the dynamic programme made, per binary node, for [`Plan::emit`].
struct Plan<'a> {
    bin: &'a Bvh,
    /// Per binary node, entry `j − 1` for `j` = 2…[`WIDTH`] slots: how many of them its first
    /// child takes when the two children share them (cheaper than the node in one slot), or 0
    /// when the node keeps one slot. Entry 0: how many of a wide node's slots its first child
    /// takes when the node is one wide node, or 0 when it is one leaf. Eight bytes a node
    /// rather than its eight costs: the costs are only needed until the parent is planned.
    choice: Vec<[u8; WIDTH]>,
    /// The root's cost in one slot (the tests compare it with the emitted tree's).
    #[cfg_attr(not(test), allow(dead_code))]
    cost: f32,
}

/// Subtrees of at least this many binary nodes plan their two halves in parallel.
const PARALLEL_PLAN: usize = 16 * 1024;

/// A planned subtree: its cost in at most `j` = 1…[`WIDTH`] slots (entry `j − 1`) and how
/// many primitives it holds.
#[derive(Clone, Copy)]
struct Planned {
    cost: [f32; WIDTH],
    count: u32,
}

/// Plans binary node `node` from its children's plans (none for a leaf); writes its choices.
fn plan_node(
    node: &crate::accel::bvh::Node,
    kids: Option<(Planned, Planned)>,
    choice: &mut [u8; WIDTH],
) -> Planned {
    let a = area(&node.bounds());
    let Some((l, r)) = kids else {
        let count = node.count as u32;
        *choice = [0; WIDTH];
        return Planned {
            cost: [a * tests(count); WIDTH],
            count,
        };
    };
    let count = l.count + r.count;
    // The children's cheapest sharing of 2…WIDTH slots, each computed once.
    let open: [(f32, usize); WIDTH] = std::array::from_fn(|i| shared(&l.cost, &r.cost, i + 1));
    let as_node = a * NODE_COST + open[WIDTH - 1].0;
    let as_leaf = a * tests(count);
    let is_leaf = count as usize <= MAX_LEAF_SIZE && as_leaf <= as_node;
    let own = if is_leaf { as_leaf } else { as_node };
    choice[0] = if is_leaf { 0 } else { open[WIDTH - 1].1 as u8 };
    let mut c = [own; WIDTH];
    for j in 2..=WIDTH {
        // False for a NaN cost: the subtree then keeps one slot.
        choice[j - 1] = if open[j - 1].0 < own {
            open[j - 1].1 as u8
        } else {
            0
        };
        c[j - 1] = c[j - 2].min(open[j - 1].0);
    }
    Planned { cost: c, count }
}

/// Plans the binary subtree rooted at node `base`, whose nodes' choices `choice` holds, and
/// returns its plan: large subtrees by halves in parallel (a subtree's nodes are contiguous in
/// the depth-first array: the node, its first child's subtree, its second's), small ones
/// back to front, their plans on a stack (back to front, a node's second subtree is done
/// first, then its first, then the node, which pops the first's plan, then the second's).
fn plan_subtree(
    nodes: &[crate::accel::bvh::Node],
    base: usize,
    choice: &mut [[u8; WIDTH]],
) -> Planned {
    let n = choice.len();
    if n < PARALLEL_PLAN || nodes[base].is_leaf() {
        let mut stack: Vec<Planned> = Vec::with_capacity(64);
        for k in (0..n).rev() {
            let node = &nodes[base + k];
            let kids = (!node.is_leaf()).then(|| {
                let l = stack.pop().expect("a node's first subtree is planned");
                let r = stack.pop().expect("a node's second subtree is planned");
                (l, r)
            });
            stack.push(plan_node(node, kids, &mut choice[k]));
        }
        debug_assert_eq!(stack.len(), 1);
        return stack[0];
    }
    let second = nodes[base].offset as usize - base;
    let (first, rest) = choice.split_at_mut(1);
    let (left, right) = rest.split_at_mut(second - 1);
    let (l, r) = rayon::join(
        || plan_subtree(nodes, base + 1, left),
        || plan_subtree(nodes, base + second, right),
    );
    plan_node(&nodes[base], Some((l, r)), &mut first[0])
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
        let mut choice = vec_with_huge_pages(bin.nodes.len());
        choice.resize(bin.nodes.len(), [0; WIDTH]);
        let root = plan_subtree(&bin.nodes, 0, &mut choice);
        Plan {
            bin,
            choice,
            cost: root.cost[0],
        }
    }

    fn children(&self, i: usize) -> (usize, usize) {
        (i + 1, self.bin.nodes[i].offset as usize)
    }

    /// Whether binary node `i`, in one slot, is a wide node (else a leaf).
    fn is_wide(&self, i: usize) -> bool {
        self.choice[i][0] != 0
    }

    /// The primitives of binary node `i`'s subtree: the first (in `bin.prim_indices`) and
    /// their count, from its first and last leaves.
    fn range(&self, i: usize) -> (u32, u32) {
        let nodes = &self.bin.nodes;
        let (mut first, mut last) = (i, i);
        while !nodes[first].is_leaf() {
            first += 1;
        }
        while !nodes[last].is_leaf() {
            last = nodes[last].offset as usize;
        }
        let start = nodes[first].offset;
        (start, nodes[last].offset + nodes[last].count as u32 - start)
    }

    /// Appends the slots subtree `i` fills when it may take `j` of them: itself, or its
    /// children's slots (the cheaper; itself on a tie).
    fn slots(&self, i: usize, j: usize, out: &mut [usize; WIDTH], len: &mut usize) {
        let k = self.choice[i][j - 1] as usize;
        if j > 1 && k > 0 {
            let (l, r) = self.children(i);
            self.slots(l, k, out, len);
            self.slots(r, j - k, out, len);
            return;
        }
        out[*len] = i;
        *len += 1;
    }

    /// Emits the wide node for binary interior node `i` (a wide node as one slot) and its
    /// subtree; returns its index.
    fn emit(&self, i: usize, out: &mut Collapsed) -> u32 {
        let at = out.nodes.len();
        out.nodes.push(WideNode::EMPTY_NODE);
        let (l, r) = self.children(i);
        let k = self.choice[i][0] as usize;
        let (mut kids, mut len) = ([0; WIDTH], 0);
        self.slots(l, k, &mut kids, &mut len);
        self.slots(r, WIDTH - k, &mut kids, &mut len);
        for (s, &c) in kids[..len].iter().enumerate() {
            let (child, count) = if !self.is_wide(c) {
                let (first, count) = self.range(c);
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
    if bin.nodes.is_empty() {
        return Collapsed {
            nodes: Vec::new(),
            leaves: Vec::new(),
        };
    }
    let plan = Plan::new(bin);
    // Reserved for the most there can be (a wide node per binary interior node, a leaf per
    // binary leaf): growing them instead would copy them and fault in fresh pages each time.
    let binary_leaves = bin.nodes.len().div_ceil(2);
    let mut out = Collapsed {
        nodes: vec_with_huge_pages(binary_leaves),
        leaves: vec_with_huge_pages(binary_leaves),
    };
    if !plan.is_wide(0) {
        // The whole tree is one leaf: a root with one child.
        let mut n = WideNode::EMPTY_NODE;
        n.set_bounds(0, &bin.nodes[0].bounds());
        let (first, count) = plan.range(0);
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
            let planned = plan.cost as f64;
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
