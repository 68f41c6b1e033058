//! The wide BVH against the linear baseline (closure and inline-triangle paths), the SSE
//! kernel against the portable one, watertightness through the BVH, and structure checks.

use super::simd::{test_scalar, RayBoxes};
use super::tri4::{LANES, PAD};
use super::{Kernel, Layout, Packets, TriangleRef, WideBvh, WideNode, EMPTY, OTHER, WIDTH};
use crate::accel::bvh::tests::{any, closest, compare, random_rays, soup, tri_bounds, Rng, Tri};
use crate::accel::bvh::MAX_LEAF_SIZE;
use crate::accel::{Accel, AccelKind, TraversalStats};
use crate::geometry::{Aabb, Ray};
use crate::shape::triangle::{intersect_triangle, TriangleHit};
use glam::Vec3;

fn build_tris(tris: &[Tri]) -> WideBvh {
    let bounds: Vec<Aabb> = tris.iter().map(tri_bounds).collect();
    WideBvh::build_with_triangles(&bounds, |i| Some(tris[i as usize]))
}

/// The shared-vertex layout over `tris`, each triangle naming its own three vertices.
fn build_tris_shared(tris: &[Tri], bounds: &[Aabb]) -> WideBvh {
    WideBvh::build_with_layout(
        bounds,
        |i| {
            Some(TriangleRef {
                v: tris[i as usize],
                shared: Some((0, [3 * i, 3 * i + 1, 3 * i + 2])),
            })
        },
        Layout::Shared,
    )
}

/// Closest hit through the inline-triangle path: (prim, t, full hit).
fn closest_inline(w: &WideBvh, ray: &Ray, t_max: f32) -> Option<(u32, TriangleHit)> {
    w.closest_hit_triangles(ray, t_max, None, |_, _| panic!("no other primitives"))
        .map(|(p, h)| (p, h.expect("a triangle hit")))
}

/// Structural invariants: each primitive in exactly one leaf, leaves within size, child
/// boxes bounding their subtrees and primitives, no empty slot before a used one.
fn validate(w: &WideBvh, bounds: &[Aabb]) {
    let mut seen = vec![0u32; bounds.len()];
    let mut stack = vec![(0usize, Aabb::EMPTY, false)];
    while let Some((n, parent, check)) = stack.pop() {
        let node = &w.nodes[n];
        let mut used = 0;
        for i in 0..WIDTH {
            if node.child[i] == EMPTY {
                assert!(node.child[i + 1..].iter().all(|&c| c == EMPTY));
                break;
            }
            used += 1;
            let b = node.child_bounds(i);
            if check {
                assert_eq!(parent.union(&b), parent, "child box outside its parent");
            }
            let c = node.child[i] as usize;
            if node.count[i] > 0 {
                let n = super::leaf_count(node.count[i]) as usize;
                assert!(n > 0 && n <= MAX_LEAF_SIZE);
                let lanes = (c..c + n.div_ceil(LANES)).flat_map(|i| *w.prims.prims(i));
                for (k, prim) in lanes.enumerate() {
                    // Lanes past the leaf's count are padding, and only those.
                    assert_eq!(prim == PAD, k >= n, "padding lanes: lane {k} of {n}");
                    if prim == PAD {
                        continue;
                    }
                    let p = (prim & !OTHER) as usize;
                    seen[p] += 1;
                    assert_eq!(b.union(&bounds[p]), b, "primitive outside its leaf box");
                }
                // The prefetch hint names the leaf's highest stored vertex (shared layout).
                let top = match &w.prims {
                    Packets::Copies(_) => 0,
                    Packets::Shared { packets, .. } => packets[c..c + n.div_ceil(LANES)]
                        .iter()
                        .flat_map(|p| p.v.iter().flatten())
                        .copied()
                        .max()
                        .unwrap_or(0),
                };
                assert_eq!(super::vertex_hint(node.count[i]), top, "vertex hint");
            } else {
                stack.push((c, b, true));
            }
        }
        assert!(used >= 1);
    }
    for (i, &s) in seen.iter().enumerate() {
        let ok = !bounds[i].is_empty() && !bounds[i].min.is_nan() && !bounds[i].max.is_nan();
        assert_eq!(s, ok as u32, "primitive {i} appears {s} times");
    }
}

fn check_soup(seed: u64, n_tris: usize, n_rays: usize) {
    let mut rng = Rng::new(seed);
    let tris = soup(&mut rng, n_tris);
    let bounds: Vec<Aabb> = tris.iter().map(tri_bounds).collect();
    let wide = Accel::build(AccelKind::Bvh, &bounds);
    let lin = Accel::build(AccelKind::None, &bounds);
    let Accel::Wide(w) = &wide else {
        panic!("the default accelerator is the wide BVH")
    };
    validate(w, &bounds);
    let inline = build_tris(&tris);
    validate(&inline, &bounds);
    let mut scalar = inline.clone();
    assert!(scalar.set_kernel(Kernel::Scalar));
    // `inline` has the best kernel (AVX where available); SSE is always there on x86_64.
    let mut sse = inline.clone();
    sse.set_kernel(Kernel::Sse);
    let shared = build_tris_shared(&tris, &bounds);
    validate(&shared, &bounds);
    let mut shared_scalar = shared.clone();
    assert!(shared_scalar.set_kernel(Kernel::Scalar));
    let rays = random_rays(&mut rng, &tris, wide.bounds(), n_rays);
    let mut hits = 0;
    for (r, t) in &rays {
        // Closure path against the baseline (prim and bit-identical t, ties allowed; any hit).
        if compare(&wide, &lin, &tris, r, *t) {
            hits += 1;
        }
        // The inline path returns the very same primitive and hit as the closure path.
        let c = closest(&wide, &tris, r, *t);
        let i = closest_inline(&inline, r, *t);
        assert_eq!(c, i.map(|(p, h)| (p, h.t)), "inline vs closure for {r:?}");
        if let Some((p, h)) = i {
            let [a, b, cc] = tris[p as usize];
            assert_eq!(Some(h), intersect_triangle(r.o, r.d, *t, a, b, cc));
        }
        assert_eq!(
            inline.any_hit_triangles(r, *t, None, |_, _| panic!()),
            c.is_some()
        );
        // The portable kernel gives the same answers and visits the same nodes.
        let (mut s1, mut s2) = (TraversalStats::default(), TraversalStats::default());
        let a = inline.closest_hit_triangles(r, *t, Some(&mut s1), |_, _| false);
        let b = scalar.closest_hit_triangles(r, *t, Some(&mut s2), |_, _| false);
        assert_eq!(a, b, "SIMD vs scalar kernel for {r:?}");
        assert_eq!(s1, s2);
        let mut s4 = TraversalStats::default();
        assert_eq!(
            sse.closest_hit_triangles(r, *t, Some(&mut s4), |_, _| false),
            a
        );
        assert_eq!(s4, s1);
        // Both layouts, both kernels: the same answers and the same work.
        for w in [&shared, &shared_scalar] {
            let mut s3 = TraversalStats::default();
            assert_eq!(
                w.closest_hit_triangles(r, *t, Some(&mut s3), |_, _| false),
                a
            );
            assert_eq!(s3, s1);
            assert_eq!(w.any_hit_triangles(r, *t, None, |_, _| false), c.is_some());
        }
        assert_eq!(
            scalar.any_hit_triangles(r, *t, None, |_, _| false),
            c.is_some()
        );
    }
    assert!(hits > n_rays / 10, "only {hits} of {n_rays} rays hit");
}

/// The batched queries give each ray exactly its one-ray answer, with every kernel and
/// both layouts, including rays that hit nothing by rule (non-finite origin or direction,
/// zero direction) and extents that admit nothing (0, negative, NaN).
#[test]
fn batched_queries_match_one_ray_at_a_time() {
    let mut rng = Rng::new(11);
    let tris = soup(&mut rng, 300);
    let bounds: Vec<Aabb> = tris.iter().map(tri_bounds).collect();
    let world = bounds.iter().fold(Aabb::EMPTY, |a, b| a.union(b));
    let mut rays = random_rays(&mut rng, &tris, world, 2000);
    let inward = (world.centroid() - world.min).normalize();
    for (o, d) in [
        (Vec3::splat(f32::NAN), inward),
        (world.min, Vec3::new(f32::NAN, 1.0, 1.0)),
        (Vec3::new(f32::INFINITY, 0.0, 0.0), inward),
        (world.min, Vec3::new(1.0, f32::NEG_INFINITY, 0.0)),
        (world.centroid(), Vec3::ZERO),
    ] {
        rays.push((Ray::new(o, d), f32::INFINITY));
    }
    for t in [0.0, -1.0, f32::NAN] {
        rays.push((Ray::new(world.min, inward), t));
    }
    let copies = build_tris(&tris);
    let shared = build_tris_shared(&tris, &bounds);
    let mut tested = 0;
    for layout in [copies, shared] {
        assert!(layout.triangles_only());
        for kernel in [Kernel::Avx, Kernel::Sse, Kernel::Scalar] {
            let mut w = layout.clone();
            if !w.set_kernel(kernel) {
                continue;
            }
            let any: Vec<(&Ray, f32)> = rays.iter().map(|(r, t)| (r, *t)).collect();
            let mut blocked = vec![false; rays.len()];
            w.any_triangles_many(&any, &mut blocked);
            for (&(r, t), &b) in any.iter().zip(&blocked) {
                assert_eq!(
                    b,
                    w.any_hit_triangles(r, t, None, |_, _| false),
                    "{kernel:?} {r:?}"
                );
            }
            let refs: Vec<&Ray> = rays.iter().map(|(r, _)| r).collect();
            for t_max in [f32::INFINITY, 2.0, 0.0, f32::NAN] {
                let mut hits = vec![None; rays.len()];
                w.closest_triangles_many(&refs, t_max, &mut hits);
                for (r, h) in refs.iter().zip(&hits) {
                    assert_eq!(*h, closest_inline(&w, r, t_max), "{kernel:?} {r:?}");
                }
                tested += hits.iter().filter(|h| h.is_some()).count();
            }
            assert!(blocked.iter().any(|&b| b) && blocked.iter().any(|&b| !b));
        }
    }
    assert!(tested > 1000, "only {tested} hits compared");
}

#[test]
fn wide_matches_linear_small_soup() {
    check_soup(1, 50, 4000);
}

#[test]
fn wide_matches_linear_medium_soup() {
    check_soup(2, 3000, 4000);
}

#[test]
fn wide_matches_linear_large_soup_parallel_build() {
    check_soup(3, 150_000, 1500);
}

#[test]
fn simd_and_scalar_box_tests_are_bit_identical() {
    if !Kernel::Sse.available() {
        return;
    }
    #[cfg(target_arch = "x86_64")]
    {
        let mut rng = Rng::new(11);
        let specials = [0.0, -0.0, 1.0, -1.0, f32::INFINITY, f32::NEG_INFINITY];
        for i in 0..200_000 {
            let mut n = WideNode::EMPTY_NODE;
            for c in 0..WIDTH {
                if i % 13 == 0 && c == 3 {
                    continue; // an empty slot
                }
                let a = rng.vec(Vec3::splat(-2.0), Vec3::splat(2.0));
                let b = rng.vec(Vec3::splat(-2.0), Vec3::splat(2.0));
                n.set_bounds(c, &Aabb::new(a, b));
            }
            let mut o = rng.vec(Vec3::splat(-3.0), Vec3::splat(3.0));
            let mut d = rng.dir();
            if i % 3 == 0 {
                // Zero components and origins exactly on box planes: the 0·∞ = NaN cases.
                let k = rng.below(3);
                d[k] = specials[rng.below(2)];
                o[k] = n.b[rng.below(6)][rng.below(WIDTH)];
            }
            let r = RayBoxes::new(&Ray::new(o, d));
            let t_max = if i % 2 == 0 {
                f32::INFINITY
            } else {
                rng.range(0.0, 4.0)
            };
            let (ms, ts) = test_scalar(&r, &n, t_max);
            let mut kernels = vec![super::simd::test_sse(&r, &n, t_max)];
            if Kernel::Avx.available() {
                // SAFETY: AVX is available.
                kernels.push(unsafe { super::simd::test_avx(&r, &n, t_max) });
            }
            for (mv, tv) in kernels {
                assert_eq!(ms, mv);
                for c in 0..WIDTH {
                    if ms & (1 << c) != 0 {
                        assert_eq!(ts[c].to_bits(), tv[c].to_bits());
                    }
                }
            }
        }
    }
}

#[test]
fn mixed_triangles_and_other_primitives() {
    // Every third primitive is "not a triangle": the BVH hands it to the closure, which tests
    // it (with the same triangle test). Results must equal the linear scan.
    let mut rng = Rng::new(21);
    let tris = soup(&mut rng, 4000);
    let bounds: Vec<Aabb> = tris.iter().map(tri_bounds).collect();
    let w = WideBvh::build_with_triangles(&bounds, |i| (i % 3 != 0).then(|| tris[i as usize]));
    let lin = Accel::build(AccelKind::None, &bounds);
    let rays = random_rays(&mut rng, &tris, w.bounds(), 3000);
    let mut others = 0;
    for (r, t) in &rays {
        let mut other_t = None;
        let got = w.closest_hit_triangles(r, *t, None, |p, tm| {
            assert_eq!(p % 3, 0, "a stored triangle was handed to the closure");
            let [a, b, c] = tris[p as usize];
            match intersect_triangle(r.o, r.d, *tm, a, b, c) {
                Some(h) => {
                    *tm = h.t;
                    other_t = Some(h.t);
                    true
                }
                None => false,
            }
        });
        let got = got.map(|(p, h)| {
            (
                p,
                match h {
                    Some(h) => h.t,
                    None => {
                        others += 1;
                        other_t.unwrap()
                    }
                },
            )
        });
        let want = closest(&lin, &tris, r, *t);
        assert_eq!(
            got.map(|g| g.1.to_bits()),
            want.map(|w| w.1.to_bits()),
            "{r:?}"
        );
        let any_w = w.any_hit_triangles(r, *t, None, |p, tm| {
            let [a, b, c] = tris[p as usize];
            intersect_triangle(r.o, r.d, tm, a, b, c).is_some()
        });
        assert_eq!(any_w, want.is_some());
    }
    assert!(
        others > 10,
        "the closure path was hardly exercised ({others})"
    );
}

#[test]
fn empty_one_triangle_and_degenerate() {
    let empty = WideBvh::build_with_triangles(&[], |_| None::<Tri>);
    let ray = Ray::new(Vec3::ZERO, Vec3::X);
    assert!(empty.bounds().is_empty());
    assert!(closest_inline(&empty, &ray, f32::INFINITY).is_none());
    assert!(!empty.any_hit_triangles(&ray, f32::INFINITY, None, |_, _| panic!()));
    assert_eq!(empty.info().node_count, 0);

    let tri = [
        Vec3::new(2.0, -1.0, -1.0),
        Vec3::new(2.0, 1.0, -1.0),
        Vec3::new(2.0, 0.0, 1.0),
    ];
    let one = build_tris(&[tri]);
    assert_eq!(one.info().node_count, 1);
    assert_eq!(one.info().leaf_count, 1);
    let (p, h) = closest_inline(&one, &ray, f32::INFINITY).unwrap();
    assert_eq!((p, h.t), (0, 2.0));
    assert!(closest_inline(&one, &ray, 1.5).is_none());
    assert!(
        closest_inline(&one, &ray, 2.0).is_none(),
        "t < t_max is strict"
    );
    assert!(one.any_hit_triangles(&ray, f32::INFINITY, None, |_, _| panic!()));
    assert!(!one.any_hit_triangles(
        &Ray::new(Vec3::ZERO, -Vec3::X),
        f32::INFINITY,
        None,
        |_, _| panic!()
    ));
    // Closure API on the same structure.
    let a = Accel::Wide(one);
    assert_eq!(closest(&a, &[tri], &ray, f32::INFINITY), Some((0, 2.0)));
    assert!(any(&a, &[tri], &ray, f32::INFINITY));

    // A degenerate (collinear) triangle next to a good one is left out; the good one still hits.
    let bad = [
        Vec3::new(2.0, 0.0, 0.0),
        Vec3::new(2.0, 1.0, 0.0),
        Vec3::new(2.0, 2.0, 0.0),
    ];
    let w = build_tris(&[bad, tri]);
    assert_eq!(w.prims.len(), 1);
    assert_eq!(closest_inline(&w, &ray, f32::INFINITY).unwrap().0, 1);
    // The same in the shared layout, whose vertex keys mark the degenerate one; its vertices
    // (indices 3, 4, 5 of the mesh) are not stored.
    let pair = [bad, tri];
    let bounds: Vec<Aabb> = pair.iter().map(tri_bounds).collect();
    let w = WideBvh::build_with_layout(
        &bounds,
        |i| {
            Some(TriangleRef {
                v: pair[i as usize],
                shared: Some((0, [0, 1, 2].map(|k| 3 * (1 - i) + k))),
            })
        },
        Layout::Shared,
    );
    let Packets::Shared { packets, verts } = &w.prims else {
        panic!("shared layout")
    };
    assert_eq!(packets.len(), 1);
    assert_eq!(
        (verts.memory_bytes() / 4 - 1) / 3,
        1 + 3,
        "the NaN vertex and three"
    );
    assert_eq!(closest_inline(&w, &ray, f32::INFINITY).unwrap().0, 1);
}

/// Rays from inside a closed mesh aimed exactly at shared vertices and edges must all hit
/// (the watertight test through the BVH; a box test that lost grazing rays would show here).
fn assert_watertight(v: &[Vec3], f: &[[u32; 3]], seed: u64, n: usize, spread: f32) {
    let tris: Vec<Tri> = f
        .iter()
        .map(|t| [v[t[0] as usize], v[t[1] as usize], v[t[2] as usize]])
        .collect();
    let copies = build_tris(&tris);
    let bounds: Vec<Aabb> = tris.iter().map(tri_bounds).collect();
    // The shared-vertex layout with the mesh's real sharing (each vertex stored once).
    let shared = WideBvh::build_with_layout(
        &bounds,
        |i| {
            Some(TriangleRef {
                v: tris[i as usize],
                shared: Some((7, f[i as usize])),
            })
        },
        Layout::Shared,
    );
    let Packets::Shared { verts, .. } = &shared.prims else {
        panic!("shared layout")
    };
    // Every vertex of the closed mesh once, plus the NaN vertex 0.
    assert_eq!(verts.memory_bytes(), (3 * (v.len() + 1) + 1) * 4);
    for w in [copies, shared] {
        check_watertight(&w, &tris, seed, n, spread);
    }
}

fn check_watertight(w: &WideBvh, tris: &[Tri], seed: u64, n: usize, spread: f32) {
    let w = w.clone();
    let mut scalar = w.clone();
    scalar.set_kernel(Kernel::Scalar);
    let mut rng = Rng::new(seed);
    let mut misses = 0;
    for i in 0..n {
        let o = rng.vec(Vec3::splat(-spread), Vec3::splat(spread));
        let t = tris[rng.below(tris.len())];
        let target = match i % 4 {
            0 => t[rng.below(3)],
            1 => t[0] + rng.f32() * (t[1] - t[0]),
            2 => t[1].lerp(t[2], 0.5),
            _ => t[2] + rng.f32() * (t[0] - t[2]),
        };
        let mut d = target - o;
        let k = rng.below(3);
        if i % 5 == 0 && target[k].abs() > 0.05 {
            // Axis-parallel from an inside origin that shares the target's other coordinates.
            let mut o2 = target;
            o2[k] = 0.0;
            d = Vec3::ZERO;
            d[k] = if target[k] > 0.0 { 1.0 } else { -1.0 };
            let r = Ray::new(o2, d);
            if closest_inline(&w, &r, f32::INFINITY).is_none()
                || closest_inline(&scalar, &r, f32::INFINITY).is_none()
            {
                misses += 1;
            }
            continue;
        }
        let r = Ray::new(o, d);
        if closest_inline(&w, &r, f32::INFINITY).is_none()
            || closest_inline(&scalar, &r, f32::INFINITY).is_none()
            || !w.any_hit_triangles(&r, f32::INFINITY, None, |_, _| false)
        {
            misses += 1;
        }
    }
    assert_eq!(misses, 0, "{misses} of {n} rays escaped the closed mesh");
}

#[test]
fn watertight_icosphere_through_the_bvh() {
    let (v, f) = crate::shape::triangle::tests::icosphere(4);
    assert_watertight(&v, &f, 31, 30_000, 0.3);
}

#[test]
fn watertight_cube_through_the_bvh() {
    let (v, f) = crate::shape::triangle::tests::cube();
    assert_watertight(&v, &f, 32, 20_000, 0.9);
}

#[test]
fn ordered_traversal_visits_fewer_nodes_than_binary() {
    // Not a timing test: a structural property. The wide tree has fewer nodes than the binary
    // one, and a closest-hit query visits fewer nodes.
    let mut rng = Rng::new(41);
    let tris = soup(&mut rng, 20_000);
    let bounds: Vec<Aabb> = tris.iter().map(tri_bounds).collect();
    let bin = Accel::build(AccelKind::Bvh2, &bounds);
    let w = Accel::build(AccelKind::Bvh, &bounds);
    let (bi, wi) = (bin.info(), w.info());
    assert!(wi.avg_leaf_size > bi.avg_leaf_size);
    assert!(wi.node_count * 2 < bi.node_count, "{wi:?} vs {bi:?}");
    let rays = random_rays(&mut rng, &tris, w.bounds(), 2000);
    let (mut sb, mut sw) = (TraversalStats::default(), TraversalStats::default());
    for (r, t) in &rays {
        let f = |p: u32, t: &mut f32| {
            let [a, b, c] = tris[p as usize];
            intersect_triangle(r.o, r.d, *t, a, b, c)
                .map(|h| *t = h.t)
                .is_some()
        };
        bin.closest_hit(r, *t, Some(&mut sb), f);
        w.closest_hit(r, *t, Some(&mut sw), f);
    }
    assert!(sw.nodes_visited * 2 < sb.nodes_visited, "{sw:?} vs {sb:?}");
}

/// The default kind keeps vertex copies below `SHARED_LAYOUT_FROM` triangles and shares
/// vertices from there on; the explicit kinds ignore size.
#[test]
fn default_layout_follows_size() {
    use crate::accel::SHARED_LAYOUT_FROM;
    assert_eq!(
        Layout::for_triangles(SHARED_LAYOUT_FROM - 1),
        Layout::Copies
    );
    assert_eq!(Layout::for_triangles(SHARED_LAYOUT_FROM), Layout::Shared);
    // A grid of small triangles, SHARED_LAYOUT_FROM of them.
    let side = 1usize << 10;
    let n = SHARED_LAYOUT_FROM;
    let tri = |i: u32| {
        let (x, y) = ((i as usize % side) as f32, (i as usize / side) as f32);
        [
            Vec3::new(x, y, 0.0),
            Vec3::new(x + 0.9, y, 0.0),
            Vec3::new(x, y + 0.9, 0.5),
        ]
    };
    let bounds: Vec<Aabb> = (0..n as u32).map(|i| tri_bounds(&tri(i))).collect();
    let layout = |kind, bounds: &[Aabb]| {
        Accel::build_with_triangles(kind, bounds, |i| Some(tri(i)))
            .info()
            .layout
    };
    assert_eq!(layout(AccelKind::Bvh, &bounds), Some(Layout::Shared));
    assert_eq!(
        layout(AccelKind::Bvh, &bounds[..1000]),
        Some(Layout::Copies)
    );
    assert_eq!(
        layout(AccelKind::BvhCopies, &bounds[..1000]),
        Some(Layout::Copies)
    );
    assert_eq!(
        layout(AccelKind::BvhShared, &bounds[..1000]),
        Some(Layout::Shared)
    );
    assert_eq!(layout(AccelKind::Bvh2, &bounds[..1000]), None);
}

/// Six walls of a room (two triangles each) around two small boxes that stand a little
/// off the floor (so that no face of theirs lies in a wall's flat box): the walls' boxes
/// are flat, any two of them span the room, so a binary SAH keeps them in room-sized
/// leaves; the collapse gives each wall a leaf of its own (cornell-256's case).
#[test]
fn room_walls_get_leaves_of_their_own() {
    let quad =
        |o: Vec3, u: Vec3, v: Vec3| -> [Tri; 2] { [[o, o + u, o + u + v], [o, o + u + v, o + v]] };
    // The six faces of the box at corner `o` with edges `a`, `b` (horizontal) and `h`.
    let cuboid = |o: Vec3, a: Vec3, b: Vec3, h: Vec3| {
        [
            quad(o, a, b),
            quad(o + h, a, b),
            quad(o, a, h),
            quad(o + b, a, h),
            quad(o, b, h),
            quad(o + a, b, h),
        ]
    };
    let mut tris: Vec<Tri> = Vec::new();
    let room = cuboid(
        Vec3::splat(-1.0),
        Vec3::X * 2.0,
        Vec3::Z * 2.0,
        Vec3::Y * 2.0,
    );
    tris.extend(room.iter().flatten());
    let walls = tris.len();
    for (o, s) in [
        (Vec3::new(-0.6, -0.9, -0.5), 0.5),
        (Vec3::new(0.2, -0.9, 0.1), 0.3),
    ] {
        let boxed = cuboid(o, Vec3::X * s, Vec3::Z * s, Vec3::Y * 2.0 * s);
        tris.extend(boxed.iter().flatten());
    }
    let w = build_tris(&tris);
    let Packets::Copies(packets) = &w.prims else {
        panic!("a small mesh has the copies layout")
    };
    // Each leaf's primitives.
    let mut leaves: Vec<Vec<u32>> = Vec::new();
    for n in &w.nodes {
        for i in 0..WIDTH {
            let count = super::leaf_count(n.count[i]) as usize;
            if n.child[i] == EMPTY || count == 0 {
                continue;
            }
            let first = n.child[i] as usize;
            let mut held: Vec<u32> = packets[first..first + count.div_ceil(LANES)]
                .iter()
                .flat_map(|p| p.prim)
                .filter(|&p| p != PAD)
                .collect();
            held.sort();
            leaves.push(held);
        }
    }
    assert_eq!(leaves.iter().map(Vec::len).sum::<usize>(), tris.len());
    for wall in 0..walls / 2 {
        let (a, b) = (2 * wall as u32, 2 * wall as u32 + 1);
        let leaf = leaves.iter().find(|l| l.contains(&a)).expect("in a leaf");
        assert_eq!(leaf, &vec![a, b], "wall {wall} shares its leaf");
    }
}

/// A Cornell box as 32 triangles: five walls of the unit room, a light quad under the
/// ceiling and two boxes turned about y (the kind of tree [`WideBvh::streams`] traces).
#[cfg(target_arch = "x86_64")]
fn cornell_room() -> Vec<Tri> {
    let quad = |a: Vec3, b: Vec3, c: Vec3, d: Vec3| [[a, b, c], [a, c, d]];
    let mut tris = Vec::new();
    let v = |x, y, z| Vec3::new(x, y, z);
    tris.extend(quad(
        v(-1., 0., -1.),
        v(-1., 0., 1.),
        v(1., 0., 1.),
        v(1., 0., -1.),
    ));
    tris.extend(quad(
        v(1., 2., 1.),
        v(-1., 2., 1.),
        v(-1., 2., -1.),
        v(1., 2., -1.),
    ));
    tris.extend(quad(
        v(-1., 0., -1.),
        v(1., 0., -1.),
        v(1., 2., -1.),
        v(-1., 2., -1.),
    ));
    tris.extend(quad(
        v(-1., 0., -1.),
        v(-1., 2., -1.),
        v(-1., 2., 1.),
        v(-1., 0., 1.),
    ));
    tris.extend(quad(
        v(1., 0., -1.),
        v(1., 0., 1.),
        v(1., 2., 1.),
        v(1., 2., -1.),
    ));
    tris.extend(quad(
        v(-0.24, 1.98, -0.22),
        v(0.23, 1.98, -0.22),
        v(0.23, 1.98, 0.16),
        v(-0.24, 1.98, 0.16),
    ));
    for (centre, half, height, turn) in [
        (v(0.33, 0.0, 0.37), 0.3, 0.6, 0.29f32),
        (v(-0.34, 0.0, -0.29), 0.3, 1.2, -0.29),
    ] {
        let (s, c) = turn.sin_cos();
        let at = |x: f32, y: f32, z: f32| centre + v(c * x - s * z, y, s * x + c * z);
        let corner = |i: usize, y: f32| {
            let (x, z) = [(-half, -half), (half, -half), (half, half), (-half, half)][i];
            at(x, y, z)
        };
        for i in 0..4 {
            let j = (i + 1) % 4;
            tris.extend(quad(
                corner(i, 0.0),
                corner(j, 0.0),
                corner(j, height),
                corner(i, height),
            ));
        }
        tris.extend(quad(
            corner(0, height),
            corner(1, height),
            corner(2, height),
            corner(3, height),
        ));
    }
    assert_eq!(tris.len(), 32);
    tris
}

/// Rays a path tracer makes in `tris`: from points on the triangles (barely off them, as
/// bounce and shadow rays start) in random directions, towards other triangles' points,
/// exactly at vertices and along shared edges (where hits tie), axis-parallel ones, and
/// the kinds the per-ray traversal rejects up front.
#[cfg(target_arch = "x86_64")]
fn path_rays(rng: &mut Rng, tris: &[Tri], n: usize) -> Vec<(Ray, f32)> {
    let point = |rng: &mut Rng, t: &Tri| {
        let (u, v) = (rng.f32(), rng.f32());
        let (u, v) = if u + v > 1.0 {
            (1.0 - u, 1.0 - v)
        } else {
            (u, v)
        };
        t[0] + u * (t[1] - t[0]) + v * (t[2] - t[0])
    };
    let mut rays = Vec::new();
    for i in 0..n {
        let from = tris[rng.below(tris.len())];
        let lift = (from[1] - from[0]).cross(from[2] - from[0]).normalize() * 1e-4;
        let o = point(rng, &from) + if i % 2 == 0 { lift } else { -lift };
        let to = tris[rng.below(tris.len())];
        let d = match i % 8 {
            0..=2 => rng.vec(Vec3::splat(-1.0), Vec3::splat(1.0)),
            3 | 4 => point(rng, &to) - o,
            5 => to[rng.below(3)] - o,
            6 => 0.5 * (to[0] + to[1]) - o,
            _ => {
                let mut d = Vec3::ZERO;
                d[rng.below(3)] = if rng.f32() < 0.5 { -1.0 } else { 1.0 };
                d
            }
        };
        let t_max = match i % 5 {
            0 => 1.0 - 1e-4,
            1 => rng.range(0.0, 3.0),
            _ => f32::INFINITY,
        };
        rays.push((Ray::new(o, d), t_max));
    }
    let inward = Vec3::new(0.1, 0.5, 0.2);
    for (o, d) in [
        (Vec3::splat(f32::NAN), inward),
        (Vec3::ZERO, Vec3::new(f32::NAN, 1.0, 1.0)),
        (Vec3::new(f32::INFINITY, 0.0, 0.0), inward),
        (Vec3::ONE, Vec3::ZERO),
    ] {
        rays.push((Ray::new(o, d), f32::INFINITY));
    }
    for t in [0.0, -1.0, f32::NAN] {
        rays.push((Ray::new(Vec3::new(0.0, 1.0, 0.9), -inward), t));
    }
    rays
}

/// Where the CPU prefers AVX-512, small trees are traced sixteen rays at a time
/// (`stream.rs`): every closest hit (primitive, distance, barycentrics) and every shadow
/// verdict is the per-ray traversal's, bit for bit, for groups of every size, and the
/// lanes handed back to the per-ray traversal (ties, exact edges, rejected rays) are few
/// but do occur.
#[cfg(target_arch = "x86_64")]
#[test]
fn streams_are_the_per_ray_traversal_bit_for_bit() {
    if !crate::math::lanes::avx512_preferred() {
        eprintln!("no AVX-512 (with IFMA): small trees are traced one ray at a time here");
        return;
    }
    streams_match_per_ray(
        super::stream::RAYS,
        // SAFETY: the CPU prefers AVX-512, and `streams_match_per_ray` checked the tree.
        |w, rays, t_max, out| unsafe { w.closest_stream(rays, t_max, out) as u32 },
        |w, pairs, out| unsafe { w.any_stream(pairs, out) as u32 },
    );
}

/// Elsewhere, with AVX2, eight rays at a time (`stream8.rs`), with the same guarantees.
#[cfg(target_arch = "x86_64")]
#[test]
fn eight_ray_streams_are_the_per_ray_traversal_bit_for_bit() {
    if !std::arch::is_x86_feature_detected!("avx2") {
        eprintln!("no AVX2: small trees are traced one ray at a time here");
        return;
    }
    streams_match_per_ray(
        super::stream8::RAYS,
        // SAFETY: the CPU has AVX2, and `streams_match_per_ray` checked the tree.
        |w, rays, t_max, out| unsafe { w.closest_stream8(rays, t_max, out) },
        |w, pairs, out| unsafe { w.any_stream8(pairs, out) },
    );
}

/// What the two stream tests check, with streams of up to `width` rays traced by
/// `closest` and `any` (which return the lanes they hand back).
#[cfg(target_arch = "x86_64")]
fn streams_match_per_ray(
    width: usize,
    closest: impl Fn(&WideBvh, &[&Ray], f32, &mut [Option<(u32, TriangleHit)>]) -> u32,
    any: impl Fn(&WideBvh, &[(&Ray, f32)], &mut [bool]) -> u32,
) {
    let bits = |h: Option<(u32, TriangleHit)>| {
        h.map(|(p, h)| (p, [h.t, h.b0, h.b1, h.b2].map(f32::to_bits)))
    };
    let mut rng = Rng::new(29);
    let (mut hits, mut blocked) = (0usize, 0usize);
    // Lanes and lanes handed back, of ordinary rays (random directions and points) and of
    // the others (aimed at vertices and edges, axis-parallel, rejected).
    let (mut lanes, mut handed_back) = ([0usize; 2], [0usize; 2]);
    let scenes = [cornell_room(), soup(&mut rng, 24), soup(&mut rng, 60)];
    for tris in &scenes {
        let w = build_tris(tris);
        assert!(w.streams() || w.streams8(), "{} nodes", w.nodes.len());
        const N: usize = 6000;
        let rays = path_rays(&mut rng, tris, N);
        let ordinary = |i: usize| (i < N && i % 8 < 5) as usize;
        let mut tally = |start: usize, n: usize, redo: u32| {
            for l in 0..n {
                let k = 1 - ordinary(start + l);
                lanes[k] += 1;
                handed_back[k] += (redo >> l & 1) as usize;
            }
        };
        let mut start = 0;
        while start < rays.len() {
            let n = (1 + rng.below(width)).min(rays.len() - start);
            let group = &rays[start..start + n];
            let refs: Vec<&Ray> = group.iter().map(|(r, _)| r).collect();
            let pairs: Vec<(&Ray, f32)> = group.iter().map(|(r, t)| (r, *t)).collect();
            for t_max in [f32::INFINITY, group[0].1] {
                let mut got = vec![None; n];
                let redo = closest(&w, &refs, t_max, &mut got);
                let mut all = vec![None; n];
                w.closest_triangles_many(&refs, t_max, &mut all);
                for (l, r) in refs.iter().enumerate() {
                    let want = bits(closest_inline(&w, r, t_max));
                    assert_eq!(bits(all[l]), want, "{r:?} below {t_max}");
                    if redo & (1 << l) == 0 {
                        assert_eq!(bits(got[l]), want, "{r:?} below {t_max} (in lanes)");
                    }
                    hits += want.is_some() as usize;
                }
                tally(start, n, redo);
            }
            let mut got = vec![false; n];
            let redo = any(&w, &pairs, &mut got);
            let mut all = vec![false; n];
            w.any_triangles_many(&pairs, &mut all);
            for (l, &(r, t)) in pairs.iter().enumerate() {
                let want = w.any_hit_triangles(r, t, None, |_, _| false);
                assert_eq!(all[l], want, "{r:?} below {t}");
                if redo & (1 << l) == 0 {
                    assert_eq!(got[l], want, "{r:?} below {t} (in lanes)");
                }
                blocked += want as usize;
            }
            tally(start, n, redo);
            start += n;
        }
    }
    // Both outcomes of both queries. Of the ordinary rays, fewer than one in 500 is
    // handed back; of the others many are (they tie, or meet an edge function of exactly
    // zero, as rays along an axis do at axis-aligned walls), so the per-ray fallback ran.
    assert!(
        hits > 20_000 && blocked > 5_000,
        "{hits} hits, {blocked} blocked"
    );
    assert!(
        handed_back[0] * 500 < lanes[0] && handed_back[1] > 1000,
        "{handed_back:?} of {lanes:?} lanes handed back"
    );
}
