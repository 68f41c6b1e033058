//! The BVH against the O(n) baseline on real scanned meshes (Stanford bunny and dragon):
//! identical closest hits (primitive and bit-identical t) and identical any-hit answers, for
//! the wide BVH (closure and inline-triangle paths) and the binary BVH.

use glint::accel::{Accel, AccelKind, TraversalStats};
use glint::geometry::{Aabb, Ray};
use glint::glam::Vec3;
use glint::math::XorShift64Star;
use glint::shape::triangle::intersect_triangle;
use std::path::Path;

const DATA: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../../shared/data/meshes/");

/// [`XorShift64Star`] from a fixed seed, with the draws these tests need.
struct Rng(XorShift64Star);
impl Rng {
    fn new(seed: u64) -> Rng {
        Rng(XorShift64Star(seed))
    }
    fn next_u64(&mut self) -> u64 {
        self.0.next_u64()
    }
    fn f32(&mut self) -> f32 {
        self.0.next_f32()
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next_u64() % n as u64) as usize
    }
    fn vec(&mut self, a: Vec3, b: Vec3) -> Vec3 {
        a + (b - a) * Vec3::new(self.f32(), self.f32(), self.f32())
    }
    fn dir(&mut self) -> Vec3 {
        loop {
            let v = self.vec(Vec3::splat(-1.0), Vec3::splat(1.0));
            let l = v.length_squared();
            if l > 1e-4 && l <= 1.0 {
                return v / l.sqrt();
            }
        }
    }
}

type Tri = [Vec3; 3];

fn load(rel: &str) -> Vec<Tri> {
    let path = Path::new(DATA).join(rel);
    assert!(
        path.exists(),
        "test mesh {} is missing (expected the shared data folder next to the project)",
        path.display()
    );
    let mesh = glint_io::ply::read_ply(&path)
        .unwrap_or_else(|e| panic!("reading {}: {e}", path.display()));
    assert!(
        !mesh.indices.is_empty(),
        "{} has no triangles",
        path.display()
    );
    mesh.indices
        .chunks_exact(3)
        .map(|t| {
            [
                mesh.positions[t[0] as usize],
                mesh.positions[t[1] as usize],
                mesh.positions[t[2] as usize],
            ]
        })
        .collect()
}

fn rays(rng: &mut Rng, tris: &[Tri], b: Aabb, n: usize) -> Vec<(Ray, f32)> {
    let ext = b.diagonal();
    let (lo, hi) = (b.min - 0.5 * ext, b.max + 0.5 * ext);
    (0..n)
        .map(|i| {
            let t = tris[rng.below(tris.len())];
            let centroid = (t[0] + t[1] + t[2]) / 3.0;
            let (o, d) = match i % 5 {
                // Random origin around the mesh, random direction.
                0 => (rng.vec(lo, hi), rng.dir()),
                // Aimed at a triangle's centroid.
                1 => {
                    let o = rng.vec(lo, hi);
                    (o, centroid - o)
                }
                // Aimed at a vertex (shared by several triangles).
                2 => {
                    let o = rng.vec(lo, hi);
                    (o, t[rng.below(3)] - o)
                }
                // From inside the bounds.
                3 => (rng.vec(b.min, b.max), rng.dir()),
                // Axis-parallel through a vertex's coordinates (box planes: 0·∞ cases).
                _ => {
                    let axis = rng.below(3);
                    let mut d = Vec3::ZERO;
                    d[axis] = if rng.f32() < 0.5 { 1.0 } else { -1.0 };
                    let mut o = t[0];
                    o[axis] = if d[axis] > 0.0 { lo[axis] } else { hi[axis] };
                    (o, d)
                }
            };
            let t_max = if i % 3 == 0 {
                rng.f32() * 2.0 * ext.length() / d.length()
            } else {
                f32::INFINITY
            };
            (Ray::new(o, d), t_max)
        })
        .collect()
}

fn closest(
    accel: &Accel,
    tris: &[Tri],
    r: &Ray,
    t_max: f32,
    s: Option<&mut TraversalStats>,
) -> Option<(u32, f32)> {
    let mut best = None;
    accel.closest_hit(r, t_max, s, |p, t| {
        let [a, b, c] = tris[p as usize];
        intersect_triangle(r.o, r.d, *t, a, b, c)
            .map(|h| {
                *t = h.t;
                best = Some((p, h.t));
            })
            .is_some()
    });
    best
}

fn any(accel: &Accel, tris: &[Tri], r: &Ray, t_max: f32) -> bool {
    accel.any_hit(r, t_max, None, |p, t| {
        let [a, b, c] = tris[p as usize];
        intersect_triangle(r.o, r.d, t, a, b, c).is_some()
    })
}

/// Compares the BVH with the baseline on one ray; returns whether it hit.
struct Ctx<'a> {
    rel: &'a str,
    bvh: &'a Accel,
    lin: &'a Accel,
    /// The wide BVH with the triangles stored in it, tested inline.
    inline: &'a Accel,
    /// The binary BVH.
    bin: &'a Accel,
    tris: &'a [Tri],
}

/// `got` must be the baseline's closest hit `want`: bit-identical t, and the same primitive
/// unless another one hits at exactly that t (a tie at a shared edge or vertex).
fn same_hit(
    rel: &str,
    tris: &[Tri],
    r: &Ray,
    t_max: f32,
    got: Option<(u32, f32)>,
    want: Option<(u32, f32)>,
) {
    match (got, want) {
        (Some((pg, tg)), Some((pw, tw))) => {
            assert_eq!(
                tg.to_bits(),
                tw.to_bits(),
                "{rel}: t differs for {r:?}: {got:?} vs {want:?}"
            );
            if pg != pw {
                let [a, b, c] = tris[pg as usize];
                let h = intersect_triangle(r.o, r.d, t_max, a, b, c).unwrap();
                assert_eq!(
                    h.t.to_bits(),
                    tw.to_bits(),
                    "{rel}: {r:?}: {got:?} vs {want:?}"
                );
            }
        }
        (None, None) => {}
        _ => panic!("{rel}: closest hits differ for {r:?} (t_max {t_max}): {got:?} vs {want:?}"),
    }
}

fn compare(
    ctx: &Ctx,
    r: &Ray,
    t_max: f32,
    stats: &mut TraversalStats,
    check_linear_any: bool,
) -> bool {
    let Ctx {
        rel,
        bvh,
        lin,
        inline,
        bin,
        tris,
    } = *ctx;
    let hb = closest(bvh, tris, r, t_max, Some(stats));
    let hl = closest(lin, tris, r, t_max, None);
    match (hb, hl) {
        (Some((pb, tb)), Some((pl, tl))) => {
            assert_eq!(
                tb.to_bits(),
                tl.to_bits(),
                "{rel}: t differs for {r:?}: {hb:?} vs {hl:?}"
            );
            if pb != pl {
                // A tie between triangles meeting at the hit point.
                let [a, b, c] = tris[pl as usize];
                let h = intersect_triangle(r.o, r.d, t_max, a, b, c).unwrap();
                assert_eq!(
                    h.t.to_bits(),
                    tb.to_bits(),
                    "{rel}: {r:?}: {hb:?} vs {hl:?}"
                );
            }
        }
        (None, None) => {}
        _ => panic!(
            "{rel}: closest hits differ for {r:?} (t_max {t_max}): bvh {hb:?}, linear {hl:?}"
        ),
    }
    // The inline-triangle path (what the renderer uses) and the binary BVH.
    let hi = inline
        .closest_hit_triangles(r, t_max, None, |_, _| panic!("all primitives are stored"))
        .map(|(p, h)| (p, h.expect("a triangle hit").t));
    same_hit(rel, tris, r, t_max, hi, hl);
    same_hit(rel, tris, r, t_max, closest(bin, tris, r, t_max, None), hl);
    assert_eq!(
        inline.any_hit_triangles(r, t_max, None, |_, _| panic!()),
        hl.is_some(),
        "{rel}: inline any-hit for {r:?}"
    );
    let ab = any(bvh, tris, r, t_max);
    assert_eq!(
        ab,
        hb.is_some(),
        "{rel}: any-hit vs closest for {r:?} (t_max {t_max})"
    );
    // (`hb` already equals the baseline's closest hit; the baseline's own any-hit, which
    // scans every triangle on a miss, is checked on a quarter of the rays to keep this fast.)
    if check_linear_any {
        assert_eq!(
            ab,
            any(lin, tris, r, t_max),
            "{rel}: any-hit differs for {r:?}"
        );
    }
    ab
}

fn check_mesh(rel: &str, n_rays: usize) {
    let tris = load(rel);
    let bounds: Vec<Aabb> = tris
        .iter()
        .map(|t| Aabb::new(t[0], t[1]).union_point(t[2]))
        .collect();
    let t0 = std::time::Instant::now();
    let bvh = Accel::build(AccelKind::Bvh, &bounds);
    let build = t0.elapsed();
    let lin = Accel::build(AccelKind::None, &bounds);
    let bin = Accel::build(AccelKind::Bvh2, &bounds);
    let inline = Accel::build_with_triangles(AccelKind::Bvh, &bounds, |i| Some(tris[i as usize]));
    assert!(
        matches!(&bvh, Accel::Wide(_)) && matches!(&inline, Accel::Wide(w) if w.has_triangles())
    );
    let info = bvh.info();
    eprintln!("{rel}: {} triangles, build {build:?}, {info:?}", tris.len());
    assert_eq!(info.prim_count, tris.len());
    assert_eq!(bvh.bounds(), lin.bounds());

    let mut rng = Rng::new(0x5eed ^ tris.len() as u64);
    let rays = rays(&mut rng, &tris, bvh.bounds(), n_rays);
    // The linear baseline is slow; spread the rays over the available cores.
    let threads = std::thread::available_parallelism()
        .map_or(2, |n| n.get())
        .min(8);
    let results: Vec<(usize, TraversalStats)> = std::thread::scope(|s| {
        let handles: Vec<_> = rays
            .chunks(n_rays.div_ceil(threads))
            .map(|chunk| {
                let ctx = Ctx {
                    rel,
                    bvh: &bvh,
                    lin: &lin,
                    inline: &inline,
                    bin: &bin,
                    tris: &tris,
                };
                s.spawn(move || {
                    let mut stats = TraversalStats::default();
                    let hits = chunk
                        .iter()
                        .enumerate()
                        .filter(|(i, (r, t_max))| compare(&ctx, r, *t_max, &mut stats, i % 4 == 0))
                        .count();
                    (hits, stats)
                })
            })
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    let hits: usize = results.iter().map(|r| r.0).sum();
    let mut stats = TraversalStats::default();
    for r in &results {
        stats += r.1;
    }
    eprintln!(
        "{rel}: {hits}/{n_rays} rays hit; per ray {:.1} nodes, {:.1} triangles",
        stats.nodes_visited as f64 / n_rays as f64,
        stats.prims_tested as f64 / n_rays as f64
    );
    assert!(hits > n_rays / 5, "{rel}: only {hits} of {n_rays} rays hit");
    assert!(
        stats.prims_tested < 200 * n_rays as u64,
        "{rel}: the BVH tests too many triangles ({stats:?})"
    );
}

#[test]
fn bvh_matches_linear_on_bunny() {
    check_mesh("stanford-bunny/bun_zipper.ply", 1500);
}

#[test]
fn bvh_matches_linear_on_dragon() {
    check_mesh("stanford-dragon/dragon_vrip_res3.ply", 1500);
}
