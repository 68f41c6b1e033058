//! Leaf packing: the primitives of the wide BVH's leaves into SIMD packets of four, in
//! parallel. Leaves are packed in the order of their primitives (the binary tree's
//! depth-first order), each leaf's packets contiguous. In the shared layout, mesh vertices
//! are stored once, in the order the leaves first use them (the order a sequential pass
//! would meet them), so that a leaf's own vertices are the last it names and those it
//! shares with earlier leaves sit just below ([`super::vertex_hint`]).

use super::tri4::{Tri4, Tri4i, TriangleRef, Vertices, LANES};
use super::{Layout, Packets, COUNT_BITS, OTHER};
use crate::memory::collect_with_huge_pages;
use crate::shape::triangle::is_degenerate;
use rayon::prelude::*;
use std::sync::atomic::{AtomicU32, Ordering::Relaxed};

/// Triangles per parallel task of the vertex numbering.
const CHUNK: usize = 16 * 1024;

/// A mesh vertex's first use not found yet.
const UNSEEN: u32 = u32::MAX;

/// Packed leaves: the packets, and for each leaf its first packet and its vertex hint (0
/// for hints too large for the count word).
pub(super) struct Packed {
    pub prims: Packets,
    pub leaves: Vec<(u32, u32)>,
}

/// What the vertex numbering needs of a primitive: its mesh (or [`NOT_TRIANGLE`],
/// [`UNINDEXED`], [`DEGENERATE`]) and its vertex indices in that mesh. A quarter of a
/// [`TriangleRef`]'s size: the vertices themselves are fetched again where they are stored.
#[derive(Clone, Copy)]
pub(super) struct VertexKeys {
    pub mesh: u32,
    idx: [u32; 3],
}

/// [`VertexKeys::mesh`] of a primitive that is not a stored triangle.
pub(super) const NOT_TRIANGLE: u32 = u32::MAX;
/// [`VertexKeys::mesh`] of a triangle without mesh indices (or with a mesh number too large
/// to key, which then stores its own vertices too).
const UNINDEXED: u32 = u32::MAX - 1;
/// [`VertexKeys::mesh`] of a degenerate triangle, which the tree leaves out.
pub(super) const DEGENERATE: u32 = u32::MAX - 2;

impl VertexKeys {
    pub(super) fn of(t: Option<TriangleRef>) -> VertexKeys {
        let (mesh, idx) = match t {
            None => (NOT_TRIANGLE, [0; 3]),
            Some(TriangleRef { v: [a, b, c], .. }) if is_degenerate(a, b, c) => {
                (DEGENERATE, [0; 3])
            }
            Some(TriangleRef {
                shared: Some((mesh, idx)),
                ..
            }) if mesh < DEGENERATE => (mesh, idx),
            Some(_) => (UNINDEXED, [0; 3]),
        };
        VertexKeys { mesh, idx }
    }
}

/// Packs `leaves` (each its first primitive in `prims` and its count, in storage order);
/// `prims` holds the primitive indices in leaf order (the binary tree's `prim_indices`) and
/// `triangle` gives a primitive's triangle, `None` for those that are not stored triangles.
/// Triangles are fetched as they are packed rather than gathered into leaf order first: a
/// copy of every triangle would be the build's largest temporary array, and faulting in its
/// fresh pages cost more than fetching again. The shared layout takes each primitive's
/// [`VertexKeys`] by primitive index, which the caller read already (`keys_by_prim`, `Some`
/// for that layout).
pub(super) fn pack(
    prims: &[u32],
    leaves: &[(u32, u32)],
    triangle: impl Fn(u32) -> Option<TriangleRef> + Sync,
    layout: Layout,
    keys_by_prim: Option<Vec<VertexKeys>>,
) -> Packed {
    // Each leaf's first packet, and each packet's first primitive and lane count.
    let mut packets: Vec<(u32, u32)> = Vec::new();
    let mut leaf_packets: Vec<std::ops::Range<usize>> = Vec::with_capacity(leaves.len());
    for &(first, count) in leaves {
        let at = packets.len();
        for start in (first..first + count).step_by(LANES) {
            packets.push((start, (first + count - start).min(LANES as u32)));
        }
        leaf_packets.push(at..packets.len());
    }
    let mut leaves: Vec<(u32, u32)> = leaf_packets.iter().map(|r| (r.start as u32, 0)).collect();
    let prims = match layout {
        Layout::Copies => Packets::Copies(collect_with_huge_pages(packets.par_iter().map(
            |&(start, lanes)| {
                let mut p = Tri4::EMPTY;
                for lane in 0..lanes as usize {
                    let prim = prims[start as usize + lane];
                    p.set(lane, prim, triangle(prim).map(|t| t.v));
                }
                p
            },
        ))),
        Layout::Shared => {
            // In leaf order: from the keys by primitive, one cache line each, rather than by
            // fetching each triangle again (its indices and three vertices, scattered).
            let by_prim = keys_by_prim.expect("the shared layout's keys are read with the kinds");
            let keys: Vec<VertexKeys> =
                collect_with_huge_pages(prims.par_iter().map(|&i| by_prim[i as usize]));
            drop(by_prim);
            let numbering = number_vertices(&keys, |at| triangle(prims[at]).map(|t| t.v));
            let packets = collect_with_huge_pages(packets.par_iter().map(|&(start, lanes)| {
                let mut p = Tri4i::EMPTY;
                for lane in 0..lanes as usize {
                    let at = start as usize + lane;
                    if keys[at].mesh == NOT_TRIANGLE {
                        p.prim[lane] = prims[at] | OTHER;
                        continue;
                    }
                    p.prim[lane] = prims[at];
                    for k in 0..3 {
                        p.v[k][lane] = numbering.index(at, &keys[at], k);
                    }
                }
                p
            }));
            let hints: Vec<u32> = leaf_packets
                .par_iter()
                .map(|range| {
                    let top = packets[range.clone()]
                        .iter()
                        .flat_map(|p| p.v.iter().flatten())
                        .max()
                        .copied()
                        .unwrap_or(0);
                    if top < 1 << (32 - COUNT_BITS) {
                        top
                    } else {
                        0
                    }
                })
                .collect();
            for (leaf, hint) in leaves.iter_mut().zip(hints) {
                leaf.1 = hint;
            }
            Packets::Shared {
                packets,
                verts: numbering.verts,
            }
        }
    };
    Packed { prims, leaves }
}

/// The shared layout's vertices and how packets name them.
struct Numbering {
    verts: Vertices,
    /// Per mesh: where its vertices' keys start.
    base: Vec<u32>,
    /// Per mesh vertex key: its stored number.
    number: Vec<AtomicU32>,
    /// Per triangle without mesh indices (all of them, or none when every triangle has
    /// indices): its three stored numbers.
    own: Vec<[u32; 3]>,
}

impl Numbering {
    /// The stored number of vertex `k` of the triangle at `at` (whose keys are `t`).
    #[inline]
    fn index(&self, at: usize, t: &VertexKeys, k: usize) -> u32 {
        if t.mesh == UNINDEXED {
            self.own[at][k]
        } else {
            self.number[(self.base[t.mesh as usize] + t.idx[k]) as usize].load(Relaxed)
        }
    }
}

/// The shared layout's vertices: each mesh vertex once, in the order of first use (triangle
/// by triangle in `keys`' order, its vertices in order), after the NaN vertex 0; a triangle
/// without mesh indices stores its three. `vertices(at)`: the vertices of the triangle at
/// `at`, fetched for those that store a new one.
fn number_vertices(
    keys: &[VertexKeys],
    vertices: impl Fn(usize) -> Option<[glam::Vec3; 3]> + Sync,
) -> Numbering {
    // A flat key per mesh vertex: meshes numbered after one another.
    let mut base: Vec<u32> = Vec::new();
    let mut unshared = false;
    for t in keys {
        match t.mesh {
            NOT_TRIANGLE | DEGENERATE => {}
            UNINDEXED => unshared = true,
            mesh => {
                let m = mesh as usize;
                if m >= base.len() {
                    base.resize(m + 1, 0);
                }
                base[m] = base[m].max(t.idx.iter().max().map_or(0, |&i| i.saturating_add(1)));
            }
        }
    }
    let mut total_keys = 0u64;
    for b in base.iter_mut() {
        let n = *b as u64;
        *b = total_keys.min(u32::MAX as u64) as u32;
        total_keys += n;
    }
    assert!(
        total_keys < u32::MAX as u64,
        "too many mesh vertices for one BVH"
    );
    let indexed = |t: &VertexKeys| t.mesh < DEGENERATE;
    let key = |t: &VertexKeys, k: usize| (base[t.mesh as usize] + t.idx[k]) as usize;

    // The first triangle using each mesh vertex.
    let first: Vec<AtomicU32> = (0..total_keys)
        .into_par_iter()
        .map(|_| UNSEEN.into())
        .collect();
    keys.par_iter().enumerate().for_each(|(at, t)| {
        if indexed(t) {
            for k in 0..3 {
                first[key(t, k)].fetch_min(at as u32, Relaxed);
            }
        }
    });
    // Which of a triangle's vertices it is the first to use (the first of equal indices).
    let new_at = |at: usize| -> [bool; 3] {
        let t = &keys[at];
        match t.mesh {
            NOT_TRIANGLE | DEGENERATE => [false; 3],
            UNINDEXED => [true; 3],
            _ => std::array::from_fn(|k| {
                first[key(t, k)].load(Relaxed) == at as u32 && !t.idx[..k].contains(&t.idx[k])
            }),
        }
    };
    // New vertices per chunk, and so where each chunk's are stored.
    let chunks = keys.len().div_ceil(CHUNK);
    let counts: Vec<usize> = (0..chunks)
        .into_par_iter()
        .map(|c| {
            (c * CHUNK..keys.len().min((c + 1) * CHUNK))
                .map(|at| new_at(at).iter().filter(|&&n| n).count())
                .sum()
        })
        .collect();
    let total: usize = counts.iter().sum();
    // The NaN vertex, the new ones, and a float of padding (see `Vertices`).
    let mut coords: Vec<f32> =
        collect_with_huge_pages((0..3 * (total + 1) + 1).into_par_iter().map(|_| 0.0));
    coords[..3].fill(f32::NAN);
    let mut slices = Vec::with_capacity(chunks);
    let mut rest = &mut coords[3..3 + 3 * total];
    let mut starts = Vec::with_capacity(chunks);
    let mut next = 1u32;
    for &n in &counts {
        let (s, r) = std::mem::take(&mut rest).split_at_mut(3 * n);
        slices.push(s);
        rest = r;
        starts.push(next);
        next += n as u32;
    }
    // Number the new vertices and store them. The first user of a mesh vertex records its
    // number under the vertex's key (exactly one triangle does; `first`, which other chunks
    // are still reading, stays as it is); a triangle without indices keeps its own.
    let number: Vec<AtomicU32> = (0..total_keys).into_par_iter().map(|_| 0.into()).collect();
    let mut own = if unshared {
        vec![[0u32; 3]; keys.len()]
    } else {
        Vec::new()
    };
    let own_chunks: Vec<&mut [[u32; 3]]> = if unshared {
        own.chunks_mut(CHUNK).collect()
    } else {
        (0..chunks).map(|_| &mut [][..]).collect()
    };
    own_chunks
        .into_par_iter()
        .zip(slices)
        .zip(starts)
        .enumerate()
        .for_each(|(c, ((own, out), start))| {
            let mut n = start;
            let mut out = out.chunks_exact_mut(3);
            for at in c * CHUNK..keys.len().min((c + 1) * CHUNK) {
                let new = new_at(at);
                if !new.contains(&true) {
                    continue;
                }
                let Some(v) = vertices(at) else { continue };
                let t = &keys[at];
                for (k, new) in new.into_iter().enumerate() {
                    if !new {
                        continue;
                    }
                    if let Some(o) = out.next() {
                        o.copy_from_slice(&v[k].to_array());
                    }
                    if t.mesh == UNINDEXED {
                        own[at - c * CHUNK][k] = n;
                    } else {
                        number[key(t, k)].store(n, Relaxed);
                    }
                    n += 1;
                }
            }
        });
    Numbering {
        verts: Vertices::from_coords(coords),
        base,
        number,
        own,
    }
}

#[cfg(test)]
mod tests {
    use super::super::tri4::PAD;
    use super::super::WideBvh;
    use super::*;
    use crate::accel::bvh::tests::tri_bounds;
    use glam::Vec3;
    use std::collections::HashMap;

    /// A grid of `w` × `h` quads (two triangles each) with shared vertex indices.
    fn grid(w: u32, h: u32, z: f32) -> (Vec<Vec3>, Vec<[u32; 3]>) {
        let v = (0..=h)
            .flat_map(|y| (0..=w).map(move |x| Vec3::new(x as f32, y as f32, z + 0.01 * x as f32)))
            .collect();
        let at = |x: u32, y: u32| y * (w + 1) + x;
        let f = (0..h)
            .flat_map(|y| {
                (0..w).flat_map(move |x| {
                    [
                        [at(x, y), at(x + 1, y), at(x + 1, y + 1)],
                        [at(x, y), at(x + 1, y + 1), at(x, y + 1)],
                    ]
                })
            })
            .collect();
        (v, f)
    }

    /// The parallel numbering stores each mesh vertex once and each index-less triangle's
    /// three, in the order of first use over the packets as laid out, and every packet lane
    /// names its triangle's own vertices; over several chunks, two meshes with overlapping
    /// index ranges, index-less triangles and other primitives.
    #[test]
    fn shared_vertices_are_numbered_in_order_of_first_use() {
        let (va, fa) = grid(120, 90, 0.0);
        let (vb, fb) = grid(80, 70, 5.0);
        // Triangles with or without their mesh and indices; `None`: another primitive.
        let mut prims: Vec<Option<TriangleRef>> = Vec::new();
        for (i, f) in fa.iter().enumerate() {
            prims.push(Some(TriangleRef {
                v: f.map(|k| va[k as usize]),
                shared: (i % 11 != 0).then_some((0, *f)),
            }));
            if i % 97 == 0 {
                prims.push(None);
            }
        }
        for f in &fb {
            prims.push(Some(TriangleRef {
                v: f.map(|k| vb[k as usize]),
                shared: Some((3, *f)),
            }));
        }
        assert!(prims.len() > 2 * CHUNK);
        let bounds: Vec<_> = prims
            .iter()
            .enumerate()
            .map(|(i, p)| match p {
                Some(t) => tri_bounds(&t.v),
                // Another primitive: a small box of its own.
                None => crate::geometry::Aabb::new(
                    Vec3::new(i as f32 * 1e-3, -3.0, -3.0),
                    Vec3::new(i as f32 * 1e-3 + 0.1, -2.9, -2.9),
                ),
            })
            .collect();
        let w = WideBvh::build_with_layout(&bounds, |i| prims[i as usize], Layout::Shared);
        let Packets::Shared { packets, verts } = &w.prims else {
            panic!("shared layout")
        };
        let mut next = 1u32;
        let mut of_key: HashMap<(u32, u32), u32> = HashMap::new();
        let mut unshared = 0;
        for p in packets {
            for lane in 0..LANES {
                let prim = p.prim[lane];
                if prim == PAD || prim & OTHER != 0 {
                    assert!(prim == PAD || prims[(prim & !OTHER) as usize].is_none());
                    continue;
                }
                let TriangleRef { v, shared } = prims[prim as usize].expect("a triangle");
                for k in 0..3 {
                    let n = p.v[k][lane];
                    assert_eq!(verts.get(n), v[k], "prim {prim} vertex {k}");
                    // Either a vertex met before or the next new one.
                    assert!(n <= next, "vertex {n} before {next}");
                    if n == next {
                        next += 1;
                    }
                    match shared {
                        Some((mesh, idx)) => {
                            assert_eq!(*of_key.entry((mesh, idx[k])).or_insert(n), n);
                        }
                        None => unshared += 1,
                    }
                }
            }
        }
        // The NaN vertex, each used mesh vertex once, three per index-less triangle.
        let stored = (verts.memory_bytes() / 4 - 1) / 3;
        assert_eq!(stored, 1 + of_key.len() + unshared);
        assert_eq!(next as usize, stored);
        assert!(verts.get(0).is_nan());
    }
}
