//! Loop subdivision surfaces (pbrt-v4 `LoopSubdivide`, Loop 1987; PBR 3rd ed. §3.8).
//!
//! A load-time conversion: the control mesh is refined `levels` times with Loop's rules
//! (even vertices by the one-ring mask with β(n) = 3/16 for n = 3 and 3/(8n) otherwise,
//! boundary vertices by 1/8·(neighbours) + 3/4·self; odd (edge) vertices by 3/8·(ends) +
//! 1/8·(opposite vertices), boundary edges by their midpoint), then every vertex is pushed to
//! its limit position (one-ring mask with γ(n) = 1/(n + 3/(8β(n))), boundary mask 1/5, 3/5,
//! 1/5) and given the limit surface normal S × T from the tangent masks. The result is a
//! triangle mesh with per-vertex normals, exactly as pbrt-v4 hands it to its `TriangleMesh`.
//!
//! Unlike pbrt-v4 (which assumes a manifold, consistently oriented mesh and may crash
//! otherwise), malformed topology is reported as an error so the caller can fall back.

use crate::desc::TriangleMeshDesc;
use glam::Vec3;
use std::collections::HashMap;

const NONE: u32 = u32::MAX;

#[inline]
fn next(i: usize) -> usize {
    (i + 1) % 3
}
#[inline]
fn prev(i: usize) -> usize {
    (i + 2) % 3
}

/// β(n) of Loop's even-vertex mask.
fn beta(valence: usize) -> f32 {
    if valence == 3 {
        3.0 / 16.0
    } else {
        3.0 / (8.0 * valence as f32)
    }
}

/// γ(n) of the limit-position mask.
fn loop_gamma(valence: usize) -> f32 {
    1.0 / (valence as f32 + 3.0 / (8.0 * beta(valence)))
}

/// Per-level adjacency: the face across each edge, each vertex's one-ring in pbrt-v4's order.
struct Topology {
    /// `nbr[f][k]`: the face across edge (v[k], v[k+1]) of face `f`, or `NONE`.
    nbr: Vec<[u32; 3]>,
    boundary: Vec<bool>,
    /// One-ring neighbours of vertex `v`: `ring[ring_start[v]..ring_start[v + 1]]`.
    ring_start: Vec<usize>,
    ring: Vec<u32>,
}

impl Topology {
    fn ring(&self, v: usize) -> &[u32] {
        &self.ring[self.ring_start[v]..self.ring_start[v + 1]]
    }

    fn build(faces: &[[u32; 3]], n_verts: usize) -> Result<Topology, String> {
        let mut nbr = vec![[NONE; 3]; faces.len()];
        // Undirected edge → (first face, its edge number, how many faces use the edge).
        let mut edges: HashMap<(u32, u32), (u32, u8, u8)> = HashMap::with_capacity(faces.len() * 2);
        let mut start = vec![NONE; n_verts];
        let mut incident = vec![0usize; n_verts];
        for (fi, f) in faces.iter().enumerate() {
            if f[0] == f[1] || f[1] == f[2] || f[0] == f[2] {
                return Err(format!(
                    "face {fi} repeats a vertex ({} {} {})",
                    f[0], f[1], f[2]
                ));
            }
            for k in 0..3 {
                start[f[k] as usize] = fi as u32;
                incident[f[k] as usize] += 1;
                let (a, b) = (f[k], f[next(k)]);
                let key = (a.min(b), a.max(b));
                match edges.get_mut(&key) {
                    None => {
                        edges.insert(key, (fi as u32, k as u8, 1));
                    }
                    Some(e) => {
                        e.2 += 1;
                        if e.2 > 2 {
                            return Err(format!(
                                "edge {a}–{b} is shared by more than two faces (not a manifold)"
                            ));
                        }
                        let (g, gk) = (e.0 as usize, e.1 as usize);
                        if faces[g][gk] == a {
                            return Err(format!(
                                "faces {g} and {fi} traverse edge {a}–{b} in the same direction \
                                 (inconsistent orientation)"
                            ));
                        }
                        nbr[g][gk] = fi as u32;
                        nbr[fi][k] = g as u32;
                    }
                }
            }
        }
        let corner = |f: u32, v: u32| -> usize {
            let face = &faces[f as usize];
            (0..3).find(|&k| face[k] == v).unwrap_or(0)
        };
        let mut boundary = vec![false; n_verts];
        let mut ring_start = Vec::with_capacity(n_verts + 1);
        let mut ring = Vec::with_capacity(faces.len() * 3 + n_verts);
        ring_start.push(0);
        let non_manifold = |v: usize| {
            format!("the faces around vertex {v} do not form a single fan (not a manifold)")
        };
        for v in 0..n_verts {
            let s = start[v];
            if s == NONE {
                ring_start.push(ring.len());
                continue;
            }
            let vv = v as u32;
            // Walk "next face" from the start face: back to it (interior) or off an edge.
            let mut f = s;
            let mut steps = 0;
            loop {
                f = nbr[f as usize][corner(f, vv)];
                steps += 1;
                if f == NONE || f == s || steps > incident[v] {
                    break;
                }
            }
            if f != NONE && f != s {
                return Err(non_manifold(v));
            }
            boundary[v] = f == NONE;
            let before = ring.len();
            if !boundary[v] {
                let mut f = s;
                loop {
                    let c = corner(f, vv);
                    ring.push(faces[f as usize][next(c)]);
                    f = nbr[f as usize][c];
                    if f == s {
                        break;
                    }
                }
                if ring.len() - before != incident[v] {
                    return Err(non_manifold(v));
                }
            } else {
                // To the last face in "next" order, then back through "previous" faces.
                let mut f = s;
                loop {
                    let f2 = nbr[f as usize][corner(f, vv)];
                    if f2 == NONE {
                        break;
                    }
                    f = f2;
                }
                ring.push(faces[f as usize][next(corner(f, vv))]);
                let mut count = 0;
                loop {
                    let c = corner(f, vv);
                    ring.push(faces[f as usize][prev(c)]);
                    count += 1;
                    f = nbr[f as usize][prev(c)];
                    if f == NONE || count > incident[v] {
                        break;
                    }
                }
                if count != incident[v] {
                    return Err(non_manifold(v));
                }
            }
            ring_start.push(ring.len());
        }
        Ok(Topology {
            nbr,
            boundary,
            ring_start,
            ring,
        })
    }

    /// The one-ring mask: (1 − nβ)·v + β·Σ ring.
    fn weight_one_ring(&self, p: &[Vec3], v: usize, beta: f32) -> Vec3 {
        let ring = self.ring(v);
        let mut q = (1.0 - ring.len() as f32 * beta) * p[v];
        for &r in ring {
            q += beta * p[r as usize];
        }
        q
    }

    /// The boundary mask: (1 − 2β)·v + β·(first + last ring vertex).
    fn weight_boundary(&self, p: &[Vec3], v: usize, beta: f32) -> Vec3 {
        let ring = self.ring(v);
        (1.0 - 2.0 * beta) * p[v]
            + beta * p[ring[0] as usize]
            + beta * p[ring[ring.len() - 1] as usize]
    }
}

/// Subdivides the triangle mesh (`indices`, `positions`) `levels` times and returns the mesh
/// of limit-surface positions with limit normals. Vertices no face uses are dropped.
pub fn loop_subdivide(
    levels: u32,
    indices: &[u32],
    positions: &[Vec3],
) -> Result<TriangleMeshDesc, String> {
    if !indices.len().is_multiple_of(3) {
        return Err(format!("{} indices is not a multiple of 3", indices.len()));
    }
    if let Some(&bad) = indices.iter().find(|&&i| i as usize >= positions.len()) {
        return Err(format!(
            "vertex index {bad} out of range ({} vertices)",
            positions.len()
        ));
    }
    if indices.is_empty() {
        return Err("no faces to subdivide".into());
    }
    // Each level multiplies the face count by 4; stop before sizes overflow memory.
    let n_faces = indices.len() / 3;
    let final_faces = (n_faces as u128) << (2 * levels.min(40));
    if levels > 40 || final_faces > 1 << 28 {
        return Err(format!(
            "{levels} levels of subdivision of {n_faces} faces would make {final_faces} triangles"
        ));
    }
    // Compact to the vertices faces use, keeping their order.
    let mut remap = vec![NONE; positions.len()];
    for &i in indices {
        remap[i as usize] = 0;
    }
    let mut p: Vec<Vec3> = Vec::new();
    for (i, r) in remap.iter_mut().enumerate() {
        if *r == 0 {
            *r = p.len() as u32;
            p.push(positions[i]);
        }
    }
    let faces: Vec<[u32; 3]> = indices
        .chunks_exact(3)
        .map(|t| {
            [
                remap[t[0] as usize],
                remap[t[1] as usize],
                remap[t[2] as usize],
            ]
        })
        .collect();

    let mut faces = faces;
    let mut topo = Topology::build(&faces, p.len())?;
    for _ in 0..levels {
        let n = p.len();
        // Even vertices keep their indices; odd vertices follow in face/edge order.
        let mut new_p: Vec<Vec3> = (0..n)
            .map(|v| {
                let valence = topo.ring(v).len();
                if topo.boundary[v] {
                    topo.weight_boundary(&p, v, 1.0 / 8.0)
                } else {
                    topo.weight_one_ring(&p, v, beta(valence))
                }
            })
            .collect();
        let mut edge_vert = vec![[NONE; 3]; faces.len()];
        for fi in 0..faces.len() {
            for k in 0..3 {
                if edge_vert[fi][k] != NONE {
                    continue;
                }
                let f = faces[fi];
                let (a, b) = (f[k] as usize, f[next(k)] as usize);
                let g = topo.nbr[fi][k];
                let q = if g == NONE {
                    0.5 * p[a] + 0.5 * p[b]
                } else {
                    let other = f[prev(k)] as usize;
                    let gf = faces[g as usize];
                    let gk = (0..3)
                        .find(|&j| gf[j] as usize == b && gf[next(j)] as usize == a)
                        .ok_or("inconsistent neighbour")?;
                    let other2 = gf[prev(gk)] as usize;
                    3.0 / 8.0 * p[a]
                        + 3.0 / 8.0 * p[b]
                        + 1.0 / 8.0 * p[other]
                        + 1.0 / 8.0 * p[other2]
                };
                let id = new_p.len() as u32;
                new_p.push(q);
                edge_vert[fi][k] = id;
                if g != NONE {
                    let gf = faces[g as usize];
                    if let Some(gk) =
                        (0..3).find(|&j| gf[j] as usize == b && gf[next(j)] as usize == a)
                    {
                        edge_vert[g as usize][gk] = id;
                    }
                }
            }
        }
        // Child j keeps corner j; child 3 is the middle triangle of the edge vertices.
        let mut new_faces = Vec::with_capacity(faces.len() * 4);
        for (fi, f) in faces.iter().enumerate() {
            let e = edge_vert[fi];
            for j in 0..3 {
                let mut c = [0u32; 3];
                c[j] = f[j];
                c[next(j)] = e[j];
                c[prev(j)] = e[prev(j)];
                new_faces.push(c);
            }
            new_faces.push(e);
        }
        faces = new_faces;
        p = new_p;
        topo = Topology::build(&faces, p.len())?;
    }

    // Push vertices to the limit surface.
    let limit: Vec<Vec3> = (0..p.len())
        .map(|v| {
            if topo.boundary[v] {
                topo.weight_boundary(&p, v, 1.0 / 5.0)
            } else {
                topo.weight_one_ring(&p, v, loop_gamma(topo.ring(v).len()))
            }
        })
        .collect();
    // Limit tangents S, T (interior: cosine/sine masks; boundary: pbrt-v4's masks); N = S × T.
    let normals: Vec<Vec3> = (0..limit.len())
        .map(|v| {
            let ring: Vec<Vec3> = topo.ring(v).iter().map(|&r| limit[r as usize]).collect();
            let n = ring.len();
            let pv = limit[v];
            let (s, t) = if !topo.boundary[v] {
                let mut s = Vec3::ZERO;
                let mut t = Vec3::ZERO;
                for (j, &r) in ring.iter().enumerate() {
                    let th = 2.0 * std::f32::consts::PI * j as f32 / n as f32;
                    s += th.cos() * r;
                    t += th.sin() * r;
                }
                (s, t)
            } else {
                let s = ring[n - 1] - ring[0];
                let t = match n {
                    2 => ring[0] + ring[1] - 2.0 * pv,
                    3 => ring[1] - pv,
                    4 => -ring[0] + 2.0 * ring[1] + 2.0 * ring[2] - ring[3] - 2.0 * pv,
                    _ => {
                        let theta = std::f32::consts::PI / (n - 1) as f32;
                        let mut t = theta.sin() * (ring[0] + ring[n - 1]);
                        for (k, &r) in ring.iter().enumerate().take(n - 1).skip(1) {
                            t += (2.0 * theta.cos() - 2.0) * (k as f32 * theta).sin() * r;
                        }
                        -t
                    }
                };
                (s, t)
            };
            s.cross(t)
        })
        .collect();
    Ok(TriangleMeshDesc {
        tangents: Vec::new(),
        positions: limit,
        normals,
        uvs: Vec::new(),
        indices: faces.iter().flatten().copied().collect(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::HashMap;

    /// A regular tetrahedron centred at the origin, faces wound counter-clockwise seen from
    /// outside (right-hand normals point out).
    fn tetrahedron() -> (Vec<Vec3>, Vec<u32>) {
        let p = vec![
            Vec3::new(1.0, 1.0, 1.0),
            Vec3::new(1.0, -1.0, -1.0),
            Vec3::new(-1.0, 1.0, -1.0),
            Vec3::new(-1.0, -1.0, 1.0),
        ];
        let idx = vec![0, 1, 2, 0, 3, 1, 0, 2, 3, 1, 3, 2];
        (p, idx)
    }

    fn octahedron() -> (Vec<Vec3>, Vec<u32>) {
        let p = vec![Vec3::X, -Vec3::X, Vec3::Y, -Vec3::Y, Vec3::Z, -Vec3::Z];
        let idx = vec![
            0, 2, 4, 2, 1, 4, 1, 3, 4, 3, 0, 4, 2, 0, 5, 1, 2, 5, 3, 1, 5, 0, 3, 5,
        ];
        (p, idx)
    }

    fn face_normal(m: &TriangleMeshDesc, f: usize) -> Vec3 {
        let p = |k: usize| m.positions[m.indices[3 * f + k] as usize];
        (p(1) - p(0)).cross(p(2) - p(0))
    }

    #[test]
    fn control_meshes_are_outward_wound() {
        for (p, idx) in [tetrahedron(), octahedron()] {
            let m = TriangleMeshDesc {
                tangents: Vec::new(),
                positions: p,
                indices: idx,
                ..Default::default()
            };
            for f in 0..m.indices.len() / 3 {
                let c = m.positions[m.indices[3 * f] as usize];
                assert!(face_normal(&m, f).dot(c) > 0.0);
            }
        }
    }

    #[test]
    fn closed_meshes_stay_closed_and_face_counts_are_4_to_the_levels() {
        for (p, idx) in [tetrahedron(), octahedron()] {
            for levels in 0..4 {
                let m = loop_subdivide(levels, &idx, &p).unwrap();
                assert_eq!(m.indices.len() / 3, idx.len() / 3 * 4usize.pow(levels));
                // Every directed edge once and its reverse once: closed and consistently wound.
                let mut directed: HashMap<(u32, u32), u32> = HashMap::new();
                for t in m.indices.chunks_exact(3) {
                    for k in 0..3 {
                        *directed.entry((t[k], t[(k + 1) % 3])).or_default() += 1;
                    }
                }
                for (&(a, b), &c) in &directed {
                    assert_eq!(c, 1, "edge {a}-{b} used {c} times in one direction");
                    assert_eq!(directed.get(&(b, a)), Some(&1), "edge {a}-{b} is open");
                }
                // Euler characteristic of a sphere: V − E + F = 2.
                let (v, e, f) = (m.positions.len(), directed.len() / 2, m.indices.len() / 3);
                assert_eq!(v as i64 - e as i64 + f as i64, 2);
                assert_eq!(m.normals.len(), m.positions.len());
            }
        }
    }

    #[test]
    fn limit_points_follow_the_loop_limit_mask() {
        // Tetrahedron: valence 3, β = 3/16, γ = 1/(3 + 3/(8β)) = 1/5; the ring of v sums to −v,
        // so the limit point is (1 − 3/5)·v + (1/5)·(−v) = v/5. Octahedron: valence 4,
        // β = 3/32, γ = 1/8, ring sums to 0: limit point v/2. The limit point of a control
        // vertex does not depend on how often the mesh was refined first.
        for ((p, idx), scale) in [(tetrahedron(), 0.2f32), (octahedron(), 0.5)] {
            for levels in 0..4 {
                let m = loop_subdivide(levels, &idx, &p).unwrap();
                for (i, &v) in p.iter().enumerate() {
                    let got = m.positions[i];
                    assert!(
                        (got - scale * v).length() < 1e-5,
                        "levels {levels}, vertex {i}: {got} vs {}",
                        scale * v
                    );
                    // By symmetry the limit normal is radial; pbrt-v4's S × T points against
                    // the right-hand winding normal (inwards here).
                    let n = m.normals[i].normalize();
                    assert!((n + v.normalize()).length() < 1e-4, "{n} vs {v}");
                }
            }
        }
    }

    #[test]
    fn all_limit_normals_of_a_convex_mesh_point_inwards() {
        let (p, idx) = octahedron();
        let m = loop_subdivide(3, &idx, &p).unwrap();
        for f in 0..m.indices.len() / 3 {
            let fnorm = face_normal(&m, f).normalize();
            for k in 0..3 {
                let n = m.normals[m.indices[3 * f + k] as usize].normalize();
                assert!(n.dot(fnorm) < -0.9, "face {f}: {n} vs {fnorm}");
            }
        }
        // A subdivided convex mesh stays convex and inside its control hull.
        for v in &m.positions {
            assert!(v.x.abs() + v.y.abs() + v.z.abs() <= 1.0 + 1e-5);
        }
    }

    #[test]
    fn boundary_rules_on_an_open_square() {
        // Square of two triangles, all four vertices on the boundary (valence 3 for 0 and 2,
        // 2 for 1 and 3). Limit boundary mask: 3/5·v + 1/5·(its two boundary neighbours).
        let p = vec![
            Vec3::new(0.0, 0.0, 0.0),
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::new(1.0, 1.0, 0.0),
            Vec3::new(0.0, 1.0, 0.0),
        ];
        let idx = [0, 1, 2, 0, 2, 3];
        let m0 = loop_subdivide(0, &idx, &p).unwrap();
        for i in 0..4 {
            let (a, b) = (p[(i + 1) % 4], p[(i + 3) % 4]);
            let want = 0.6 * p[i] + 0.2 * (a + b);
            assert!((m0.positions[i] - want).length() < 1e-6, "{i}");
        }
        for levels in 0..4 {
            let m = loop_subdivide(levels, &idx, &p).unwrap();
            assert_eq!(m.indices.len() / 3, 2 * 4usize.pow(levels));
            for (v, n) in m.positions.iter().zip(&m.normals) {
                assert_eq!(v.z, 0.0, "a planar mesh stays planar");
                let n = n.normalize();
                assert!(
                    (n - Vec3::new(0.0, 0.0, -1.0)).length() < 1e-4,
                    "{n} at {v}"
                );
            }
            // Boundary edge vertices lie on the square's sides (midpoint rule + boundary mask).
            for v in &m.positions {
                assert!((-1e-6..=1.0 + 1e-6).contains(&v.x) && (-1e-6..=1.0 + 1e-6).contains(&v.y));
            }
        }
    }

    #[test]
    fn malformed_topology_is_an_error_not_a_panic() {
        let p = vec![Vec3::ZERO, Vec3::X, Vec3::Y, Vec3::Z];
        // Repeated vertex.
        assert!(loop_subdivide(1, &[0, 0, 1], &p).is_err());
        // Three faces on one edge.
        assert!(loop_subdivide(1, &[0, 1, 2, 1, 0, 3, 0, 1, 3], &p).is_err());
        // Inconsistent orientation.
        assert!(loop_subdivide(1, &[0, 1, 2, 0, 1, 3], &p).is_err());
        // Out-of-range index, bad count, too many levels.
        assert!(loop_subdivide(1, &[0, 1, 9], &p).is_err());
        assert!(loop_subdivide(1, &[0, 1], &p).is_err());
        assert!(loop_subdivide(30, &[0, 1, 2], &p).is_err());
        // Bow-tie: two fans meeting at vertex 0.
        let p2 = vec![Vec3::ZERO, Vec3::X, Vec3::Y, -Vec3::X, -Vec3::Y];
        assert!(loop_subdivide(1, &[0, 1, 2, 0, 3, 4], &p2).is_err());
    }
}
