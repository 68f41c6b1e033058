//! BVH against the linear baseline on random triangle soups, plus structural checks.

use super::{Bvh, MAX_DEPTH, MAX_LEAF_SIZE};
use crate::accel::{Accel, AccelKind, TraversalStats};
use crate::geometry::{Aabb, Ray};
use crate::math::XorShift64Star;
use crate::shape::triangle::intersect_triangle;
use glam::Vec3;

/// [`XorShift64Star`] from a fixed seed, with the draws these tests need.
pub(crate) struct Rng(XorShift64Star);
impl Rng {
    pub(crate) fn new(seed: u64) -> Rng {
        Rng(XorShift64Star(seed))
    }
    pub(crate) fn next_u64(&mut self) -> u64 {
        self.0.next_u64()
    }
    pub(crate) fn f32(&mut self) -> f32 {
        self.0.next_f32()
    }
    pub(crate) fn range(&mut self, a: f32, b: f32) -> f32 {
        a + (b - a) * self.f32()
    }
    pub(crate) fn below(&mut self, n: usize) -> usize {
        (self.next_u64() % n as u64) as usize
    }
    pub(crate) fn vec(&mut self, a: Vec3, b: Vec3) -> Vec3 {
        Vec3::new(
            self.range(a.x, b.x),
            self.range(a.y, b.y),
            self.range(a.z, b.z),
        )
    }
    pub(crate) fn dir(&mut self) -> Vec3 {
        loop {
            let v = self.vec(Vec3::splat(-1.0), Vec3::splat(1.0));
            let l = v.length_squared();
            if l > 1e-4 && l <= 1.0 {
                return v / l.sqrt();
            }
        }
    }
}

pub(crate) type Tri = [Vec3; 3];

pub(crate) fn tri_bounds(t: &Tri) -> Aabb {
    Aabb::new(t[0], t[1]).union_point(t[2])
}

/// A soup of `n` triangles: clustered small ones, some long thin ones, a few big ones.
pub(crate) fn soup(rng: &mut Rng, n: usize) -> Vec<Tri> {
    let centres: Vec<Vec3> = (0..8)
        .map(|_| rng.vec(Vec3::splat(-10.0), Vec3::splat(10.0)))
        .collect();
    (0..n)
        .map(|i| {
            let (c, s) = match i % 10 {
                0 => (rng.vec(Vec3::splat(-10.0), Vec3::splat(10.0)), 5.0),
                1 | 2 => (rng.vec(Vec3::splat(-10.0), Vec3::splat(10.0)), 0.5),
                _ => {
                    let c = centres[rng.below(centres.len())];
                    (c + rng.vec(Vec3::splat(-2.0), Vec3::splat(2.0)), 0.3)
                }
            };
            let p0 = c + s * rng.vec(Vec3::splat(-1.0), Vec3::splat(1.0));
            let p1 = c + s * rng.vec(Vec3::splat(-1.0), Vec3::splat(1.0));
            let p2 = if i % 17 == 0 {
                // Long and thin.
                p0 + 20.0 * (p1 - p0) + 0.01 * rng.dir()
            } else {
                c + s * rng.vec(Vec3::splat(-1.0), Vec3::splat(1.0))
            };
            [p0, p1, p2]
        })
        .collect()
}

pub(crate) fn closest(accel: &Accel, tris: &[Tri], ray: &Ray, t_max: f32) -> Option<(u32, f32)> {
    let mut best = None;
    let found = accel.closest_hit(ray, t_max, None, |p, t| {
        let [a, b, c] = tris[p as usize];
        match intersect_triangle(ray.o, ray.d, *t, a, b, c) {
            Some(h) => {
                *t = h.t;
                best = Some((p, h.t));
                true
            }
            None => false,
        }
    });
    assert_eq!(found, best.is_some());
    best
}

pub(crate) fn any(accel: &Accel, tris: &[Tri], ray: &Ray, t_max: f32) -> bool {
    accel.any_hit(ray, t_max, None, |p, t| {
        let [a, b, c] = tris[p as usize];
        intersect_triangle(ray.o, ray.d, t, a, b, c).is_some()
    })
}

/// Checks that the BVH and the linear baseline agree on `ray`.
pub(crate) fn compare(bvh: &Accel, lin: &Accel, tris: &[Tri], ray: &Ray, t_max: f32) -> bool {
    let hb = closest(bvh, tris, ray, t_max);
    let hl = closest(lin, tris, ray, t_max);
    match (hb, hl) {
        (Some((pb, tb)), Some((pl, tl))) => {
            assert_eq!(
                tb.to_bits(),
                tl.to_bits(),
                "t differs: {ray:?} {hb:?} {hl:?}"
            );
            if pb != pl {
                // A tie: both primitives must hit at exactly this t.
                let [a, b, c] = tris[pb as usize];
                let h = intersect_triangle(ray.o, ray.d, t_max, a, b, c).unwrap();
                assert_eq!(h.t.to_bits(), tb.to_bits(), "{ray:?} {hb:?} {hl:?}");
            }
        }
        (None, None) => {}
        _ => panic!("closest hits differ for {ray:?} (t_max {t_max}): bvh {hb:?}, linear {hl:?}"),
    }
    let ab = any(bvh, tris, ray, t_max);
    let al = any(lin, tris, ray, t_max);
    assert_eq!(ab, al, "any-hit differs for {ray:?} (t_max {t_max})");
    assert_eq!(ab, hb.is_some(), "any-hit vs closest for {ray:?}");
    hb.is_some()
}

pub(crate) fn random_rays(rng: &mut Rng, tris: &[Tri], bounds: Aabb, n: usize) -> Vec<(Ray, f32)> {
    let ext = bounds.diagonal();
    let lo = bounds.min - 0.25 * ext;
    let hi = bounds.max + 0.25 * ext;
    (0..n)
        .map(|i| {
            let mut o = rng.vec(lo, hi);
            let mut d = match i % 4 {
                // Aimed at a random triangle's interior.
                0 => {
                    let t = tris[rng.below(tris.len())];
                    let (u, v) = (rng.f32(), rng.f32());
                    let (u, v) = if u + v > 1.0 {
                        (1.0 - u, 1.0 - v)
                    } else {
                        (u, v)
                    };
                    t[0] + u * (t[1] - t[0]) + v * (t[2] - t[0]) - o
                }
                // Aimed at a random vertex.
                1 => tris[rng.below(tris.len())][rng.below(3)] - o,
                _ => rng.dir(),
            };
            if i % 7 == 0 {
                // Axis-parallel, possibly with the origin exactly on a box plane.
                let axis = rng.below(3);
                let v = tris[rng.below(tris.len())][rng.below(3)];
                let mut dd = Vec3::ZERO;
                dd[axis] = if rng.f32() < 0.5 { 1.0 } else { -1.0 };
                d = dd;
                for k in 0..3 {
                    if k != axis && rng.f32() < 0.7 {
                        o[k] = v[k];
                    }
                }
            } else if i % 11 == 0 {
                // One zero component (ray parallel to a coordinate plane).
                d[rng.below(3)] = 0.0;
                if d == Vec3::ZERO {
                    d = Vec3::X;
                }
            }
            if i % 5 == 0 {
                d *= rng.range(0.01, 100.0);
            }
            let t_max = match i % 3 {
                0 => rng.range(0.0, 2.0) * ext.length() / d.length(),
                _ => f32::INFINITY,
            };
            (Ray::new(o, d), t_max)
        })
        .collect()
}

fn check_soup(seed: u64, n_tris: usize, n_rays: usize) {
    let mut rng = Rng::new(seed);
    let tris = soup(&mut rng, n_tris);
    let bounds: Vec<Aabb> = tris.iter().map(tri_bounds).collect();
    let bvh = Accel::build(AccelKind::Bvh2, &bounds);
    let lin = Accel::build(AccelKind::None, &bounds);
    assert_eq!(bvh.bounds(), lin.bounds());
    if let Accel::Bvh(b) = &bvh {
        validate(b, &bounds);
    }
    let rays = random_rays(&mut rng, &tris, bvh.bounds(), n_rays);
    let hits = rays
        .iter()
        .filter(|(r, t)| compare(&bvh, &lin, &tris, r, *t))
        .count();
    assert!(hits > n_rays / 10, "only {hits} of {n_rays} rays hit");
}

/// Structural invariants: children inside parents, leaves within size and depth limits,
/// every primitive in exactly one leaf, leaves' boxes bounding their primitives.
fn validate(bvh: &Bvh, bounds: &[Aabb]) {
    let info = bvh.info();
    assert_eq!(info.node_count, bvh.nodes.len());
    assert!(info.max_depth < MAX_DEPTH);
    let mut seen = vec![0u32; bounds.len()];
    let contains = |outer: &Aabb, inner: &Aabb| {
        outer.min.cmple(inner.min).all() && outer.max.cmpge(inner.max).all()
    };
    let mut leaves = 0;
    // (node, depth)
    let mut stack = vec![(0usize, 0usize)];
    while let Some((i, depth)) = stack.pop() {
        let n = bvh.nodes[i];
        assert!(depth <= info.max_depth);
        if n.is_leaf() {
            leaves += 1;
            assert!(n.count as usize <= MAX_LEAF_SIZE);
            for &p in &bvh.prim_indices[n.offset as usize..(n.offset + n.count as u32) as usize] {
                seen[p as usize] += 1;
                assert!(contains(&n.bounds(), &bounds[p as usize]));
            }
        } else {
            let (a, b) = (i + 1, n.offset as usize);
            assert!(b > a && b < bvh.nodes.len());
            assert!(contains(&n.bounds(), &bvh.nodes[a].bounds()));
            assert!(contains(&n.bounds(), &bvh.nodes[b].bounds()));
            stack.push((a, depth + 1));
            stack.push((b, depth + 1));
        }
    }
    assert_eq!(leaves, info.leaf_count);
    assert!(
        seen.iter().all(|&c| c == 1),
        "a primitive is missing or duplicated"
    );
}

#[test]
fn bvh_matches_linear_small_soup() {
    check_soup(1, 50, 3000);
}

#[test]
fn bvh_matches_linear_medium_soup() {
    check_soup(2, 2000, 4000);
}

#[test]
fn bvh_matches_linear_large_soup_parallel_build() {
    // Above the parallel-binning threshold.
    let mut rng = Rng::new(3);
    let tris = soup(&mut rng, 70_000);
    let bounds: Vec<Aabb> = tris.iter().map(tri_bounds).collect();
    let bvh = Accel::build(AccelKind::Bvh2, &bounds);
    let lin = Accel::build(AccelKind::None, &bounds);
    if let Accel::Bvh(b) = &bvh {
        validate(b, &bounds);
    }
    for (r, t) in random_rays(&mut rng, &tris, bvh.bounds(), 300) {
        compare(&bvh, &lin, &tris, &r, t);
    }
}

#[test]
fn rays_from_inside() {
    let mut rng = Rng::new(4);
    let tris = soup(&mut rng, 1000);
    let bounds: Vec<Aabb> = tris.iter().map(tri_bounds).collect();
    let bvh = Accel::build(AccelKind::Bvh2, &bounds);
    let lin = Accel::build(AccelKind::None, &bounds);
    let b = bvh.bounds();
    for i in 0..3000 {
        let o = rng.vec(b.min, b.max);
        let d = rng.dir();
        let t_max = if i % 2 == 0 {
            rng.range(0.0, 10.0)
        } else {
            f32::INFINITY
        };
        compare(&bvh, &lin, &tris, &Ray::new(o, d), t_max);
    }
}

#[test]
fn deterministic_build() {
    let mut rng = Rng::new(5);
    let tris = soup(&mut rng, 20_000);
    let bounds: Vec<Aabb> = tris.iter().map(tri_bounds).collect();
    let a = Bvh::build(&bounds);
    let b = Bvh::build(&bounds);
    assert_eq!(a.prim_indices, b.prim_indices);
    assert_eq!(a.info(), b.info());
}

#[test]
fn empty_and_single() {
    let empty = Accel::build(AccelKind::Bvh2, &[]);
    let ray = Ray::new(Vec3::ZERO, Vec3::X);
    assert!(empty.bounds().is_empty());
    assert!(!empty.closest_hit(&ray, f32::INFINITY, None, |_, _| panic!()));
    assert!(!empty.any_hit(&ray, f32::INFINITY, None, |_, _| panic!()));
    assert_eq!(empty.info().node_count, 0);

    let tri = [
        Vec3::new(2.0, -1.0, -1.0),
        Vec3::new(2.0, 1.0, -1.0),
        Vec3::new(2.0, 0.0, 1.0),
    ];
    let one = Accel::build(AccelKind::Bvh2, &[tri_bounds(&tri)]);
    assert_eq!(one.info().node_count, 1);
    assert_eq!(one.info().leaf_count, 1);
    assert_eq!(closest(&one, &[tri], &ray, f32::INFINITY), Some((0, 2.0)));
    assert_eq!(closest(&one, &[tri], &ray, 1.5), None);
    assert!(any(&one, &[tri], &ray, f32::INFINITY));
    assert!(!any(
        &one,
        &[tri],
        &Ray::new(Vec3::ZERO, -Vec3::X),
        f32::INFINITY
    ));
}

#[test]
fn identical_centroids_and_flat_bounds() {
    // 100 copies of the same triangle (identical centroids), flat in x: the builder must
    // split by count, and every copy must remain reachable.
    let tri = [
        Vec3::new(0.0, -1.0, -1.0),
        Vec3::new(0.0, 1.0, -1.0),
        Vec3::new(0.0, 0.0, 1.0),
    ];
    let tris = vec![tri; 100];
    let bounds: Vec<Aabb> = tris.iter().map(tri_bounds).collect();
    let bvh = Bvh::build(&bounds);
    validate(&bvh, &bounds);
    let accel = Accel::Bvh(bvh);
    // Axis-parallel ray with its origin on the box's plane in y and z (0 · ∞ cases).
    let ray = Ray::new(Vec3::new(-1.0, 0.0, -1.0 + 1e-3), Vec3::X);
    let mut count = 0;
    accel.any_hit(&ray, f32::INFINITY, None, |_, _| {
        count += 1;
        false
    });
    assert_eq!(count, 100, "every copy offered");
    assert_eq!(
        closest(&accel, &tris, &ray, f32::INFINITY).map(|h| h.1),
        Some(1.0)
    );
    // Origin exactly on the slab plane of the (flat) box and direction zero on that axis.
    let ray = Ray::new(Vec3::new(0.0, -2.0, 0.0), Vec3::Y);
    let mut offered = 0;
    accel.closest_hit(&ray, f32::INFINITY, None, |_, _| {
        offered += 1;
        false
    });
    assert_eq!(offered, 100, "0·∞ in the slab test must not cull");
    // A point-like primitive (zero-area box) is still offered.
    let p = Aabb::from_point(Vec3::new(1.0, 2.0, 3.0));
    let pts = Accel::build(AccelKind::Bvh2, &[p; 20]);
    let mut offered = 0;
    pts.any_hit(
        &Ray::new(Vec3::new(1.0, 2.0, 0.0), Vec3::Z),
        10.0,
        None,
        |_, _| {
            offered += 1;
            false
        },
    );
    assert_eq!(offered, 20);
}

#[test]
fn empty_and_nan_bounds_are_skipped() {
    let good = Aabb::new(Vec3::splat(-1.0), Vec3::splat(1.0));
    let nan = Aabb {
        min: Vec3::splat(f32::NAN),
        max: Vec3::splat(f32::NAN),
    };
    let bvh = Bvh::build(&[Aabb::EMPTY, good, nan, good]);
    assert_eq!(bvh.prim_count(), 4);
    let mut seen = vec![];
    bvh.any_hit(
        &Ray::new(Vec3::new(0.0, 0.0, -5.0), Vec3::Z),
        100.0,
        None,
        |p, _| {
            seen.push(p);
            false
        },
    );
    seen.sort();
    assert_eq!(seen, vec![1, 3]);
}

#[test]
fn depth_is_bounded_on_pathological_input() {
    // Nested boxes with exponentially growing sizes along a line: SAH likes peeling one
    // primitive per level, which the depth guard must stop.
    let bounds: Vec<Aabb> = (0..20_000)
        .map(|i| {
            let s = 1.0005f32.powi(i);
            let c = Vec3::new(s, 0.0, 0.0);
            Aabb::new(c - Vec3::splat(s * 0.01), c + Vec3::splat(s * 0.01))
        })
        .collect();
    let bvh = Bvh::build(&bounds);
    validate(&bvh, &bounds);
    assert!(bvh.info().max_depth < MAX_DEPTH);
}

#[test]
fn stats_count_and_do_not_change_results() {
    let mut rng = Rng::new(6);
    let tris = soup(&mut rng, 5000);
    let bounds: Vec<Aabb> = tris.iter().map(tri_bounds).collect();
    let bvh = Accel::build(AccelKind::Bvh2, &bounds);
    let lin = Accel::build(AccelKind::None, &bounds);
    let rays = random_rays(&mut rng, &tris, bvh.bounds(), 1000);
    let mut sb = TraversalStats::default();
    let mut sl = TraversalStats::default();
    for (r, t) in &rays {
        let f = |p: u32, t: &mut f32| {
            let [a, b, c] = tris[p as usize];
            intersect_triangle(r.o, r.d, *t, a, b, c)
                .map(|h| *t = h.t)
                .is_some()
        };
        let with = bvh.closest_hit(r, *t, Some(&mut sb), f);
        let without = bvh.closest_hit(r, *t, None, f);
        assert_eq!(with, without);
        lin.closest_hit(r, *t, Some(&mut sl), f);
    }
    assert_eq!(sl.prims_tested, 5000 * rays.len() as u64);
    assert_eq!(sl.nodes_visited, 0);
    assert!(sb.nodes_visited > 0);
    assert!(
        sb.prims_tested * 20 < sl.prims_tested,
        "BVH tests too many primitives: {sb:?} vs {sl:?}"
    );
}

#[test]
fn info_is_consistent() {
    let mut rng = Rng::new(7);
    let tris = soup(&mut rng, 10_000);
    let bounds: Vec<Aabb> = tris.iter().map(tri_bounds).collect();
    let info = Accel::build(AccelKind::Bvh2, &bounds).info();
    assert_eq!(info.prim_count, 10_000);
    assert_eq!(info.node_count, 2 * info.leaf_count - 1);
    assert!(info.avg_leaf_size >= 1.0 && info.avg_leaf_size <= MAX_LEAF_SIZE as f32);
    assert!((info.avg_leaf_size * info.leaf_count as f32 - 10_000.0).abs() < 1.0);
    assert!(info.memory_bytes >= info.node_count * 32 + 10_000 * 4);
    assert!(info.sah_cost > 0.0 && info.sah_cost < 10_000.0);
}
