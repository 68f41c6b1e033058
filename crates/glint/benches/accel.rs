//! Acceleration-structure benchmarks: the slab test (one box, and four boxes with the wide
//! BVH's scalar and SSE kernels), ray–triangle tests (watertight, watertight with the per-ray
//! part hoisted, Möller–Trumbore), BVH build and traversal on a random triangle soup for the
//! binary BVH and the 8-wide BVH (closure path, inline triangles, every kernel).
//!
//! `cargo bench -p glint --bench accel`

use criterion::{criterion_group, criterion_main, BatchSize, Criterion, Throughput};
use glint::accel::bvh::RayBoxTest;
use glint::accel::wide::{simd, Kernel, WideNode};
use glint::accel::{Accel, AccelKind};
use glint::geometry::{Aabb, Ray};
use glint::glam::Vec3;
use glint::math::XorShift64Star;
use glint::shape::triangle::{
    intersect_triangle, intersect_triangle_moller_trumbore, WatertightRay,
};
use std::hint::black_box;

struct Rng(XorShift64Star);
impl Rng {
    fn f32(&mut self) -> f32 {
        self.0.next_f32()
    }
    fn vec(&mut self, a: f32, b: f32) -> Vec3 {
        Vec3::new(self.f32(), self.f32(), self.f32()) * (b - a) + Vec3::splat(a)
    }
    fn dir(&mut self) -> Vec3 {
        loop {
            let v = self.vec(-1.0, 1.0);
            let l = v.length_squared();
            if l > 1e-4 && l <= 1.0 {
                return v / l.sqrt();
            }
        }
    }
}

/// Small triangles scattered through a 20³ box.
fn soup(rng: &mut Rng, n: usize) -> Vec<[Vec3; 3]> {
    (0..n)
        .map(|_| {
            let c = rng.vec(-10.0, 10.0);
            [
                c + rng.vec(-0.3, 0.3),
                c + rng.vec(-0.3, 0.3),
                c + rng.vec(-0.3, 0.3),
            ]
        })
        .collect()
}

fn rays(rng: &mut Rng, n: usize) -> Vec<Ray> {
    (0..n)
        .map(|_| Ray::new(rng.vec(-12.0, 12.0), rng.dir()))
        .collect()
}

fn bench_primitives(c: &mut Criterion) {
    let mut rng = Rng(XorShift64Star(1));
    const N: usize = 1024;
    let boxes: Vec<Aabb> = (0..N)
        .map(|_| Aabb::new(rng.vec(-1.0, 1.0), rng.vec(-1.0, 1.0)))
        .collect();
    let rs: Vec<RayBoxTest> = (0..N)
        .map(|_| RayBoxTest::new(&Ray::new(rng.vec(-3.0, 3.0), rng.dir())))
        .collect();
    let mut g = c.benchmark_group("primitives");
    g.throughput(Throughput::Elements(N as u64));
    g.bench_function("ray_box", |b| {
        b.iter(|| {
            let mut n = 0u32;
            for (r, bx) in rs.iter().zip(&boxes) {
                n += r.hit_aabb(black_box(bx), f32::INFINITY) as u32;
            }
            n
        })
    });
    // Eight boxes per node, one ray per node: the wide BVH's kernels.
    let nodes: Vec<WideNode> = boxes.chunks(8).map(WideNode::from_boxes).collect();
    let rs4: Vec<simd::RayBoxes> = (0..nodes.len())
        .map(|_| simd::RayBoxes::new(&Ray::new(rng.vec(-3.0, 3.0), rng.dir())))
        .collect();
    g.bench_function("ray_box8_scalar", |b| {
        b.iter(|| {
            let mut n = 0u32;
            for (r, nd) in rs4.iter().zip(&nodes) {
                n += simd::test_scalar(r, black_box(nd), f32::INFINITY)
                    .0
                    .count_ones();
            }
            n
        })
    });
    #[cfg(target_arch = "x86_64")]
    if Kernel::Sse.available() {
        g.bench_function("ray_box8_sse", |b| {
            b.iter(|| {
                let mut n = 0u32;
                for (r, nd) in rs4.iter().zip(&nodes) {
                    n += simd::test_sse(r, black_box(nd), f32::INFINITY)
                        .0
                        .count_ones();
                }
                n
            })
        });
    }
    #[cfg(target_arch = "x86_64")]
    if Kernel::Avx.available() {
        g.bench_function("ray_box8_avx", |b| {
            b.iter(|| {
                let mut n = 0u32;
                for (r, nd) in rs4.iter().zip(&nodes) {
                    // SAFETY: AVX is available.
                    n += unsafe { simd::test_avx(r, black_box(nd), f32::INFINITY) }
                        .0
                        .count_ones();
                }
                n
            })
        });
    }
    let tris: Vec<[Vec3; 3]> = (0..N)
        .map(|_| [rng.vec(-1.0, 1.0), rng.vec(-1.0, 1.0), rng.vec(-1.0, 1.0)])
        .collect();
    let trays: Vec<Ray> = (0..N)
        .map(|_| {
            let o = rng.vec(-3.0, 3.0);
            Ray::new(o, rng.vec(-0.5, 0.5) - o)
        })
        .collect();
    type TriFn =
        fn(Vec3, Vec3, f32, Vec3, Vec3, Vec3) -> Option<glint::shape::triangle::TriangleHit>;
    let fns: [(&str, TriFn); 2] = [
        ("triangle_watertight", intersect_triangle),
        (
            "triangle_moller_trumbore",
            intersect_triangle_moller_trumbore,
        ),
    ];
    for (name, f) in fns {
        g.bench_function(name, |b| {
            b.iter(|| {
                let mut n = 0u32;
                for (r, t) in trays.iter().zip(&tris) {
                    n += f(r.o, r.d, f32::INFINITY, t[0], t[1], t[2]).is_some() as u32;
                }
                n
            })
        });
    }
    // The per-ray part computed once per ray, then four triangles (a leaf's worth).
    g.bench_function("triangle_watertight_hoisted_x4", |b| {
        b.iter(|| {
            let mut n = 0u32;
            for (r, t4) in trays.chunks(4).zip(tris.chunks(4)) {
                let w = WatertightRay::new(r[0].o, r[0].d);
                for t in t4 {
                    n += w.intersect(f32::INFINITY, t[0], t[1], t[2]).is_some() as u32;
                }
            }
            n
        })
    });
    g.finish();
}

fn bench_bvh(c: &mut Criterion) {
    let mut rng = Rng(XorShift64Star(2));
    let tris = soup(&mut rng, 200_000);
    let bounds: Vec<Aabb> = tris
        .iter()
        .map(|t| Aabb::new(t[0], t[1]).union_point(t[2]))
        .collect();
    let mut g = c.benchmark_group("bvh");
    g.sample_size(10);
    g.throughput(Throughput::Elements(tris.len() as u64));
    g.bench_function("build_200k", |b| {
        b.iter_batched(
            || (),
            |_| Accel::build(AccelKind::Bvh, black_box(&bounds)),
            BatchSize::LargeInput,
        )
    });
    let bvh = Accel::build(AccelKind::Bvh, &bounds);
    eprintln!("{:?}", bvh.info());
    let rs = rays(&mut rng, 4096);
    g.throughput(Throughput::Elements(rs.len() as u64));
    g.sample_size(20);
    g.bench_function("closest_200k", |b| {
        b.iter(|| {
            let mut n = 0u32;
            for r in &rs {
                n += bvh.closest_hit(r, f32::INFINITY, None, |p, t| {
                    let [a, b, c] = tris[p as usize];
                    intersect_triangle(r.o, r.d, *t, a, b, c)
                        .map(|h| *t = h.t)
                        .is_some()
                }) as u32;
            }
            n
        })
    });
    g.bench_function("any_200k", |b| {
        b.iter(|| {
            let mut n = 0u32;
            for r in &rs {
                n += bvh.any_hit(r, f32::INFINITY, None, |p, t| {
                    let [a, b, c] = tris[p as usize];
                    intersect_triangle(r.o, r.d, t, a, b, c).is_some()
                }) as u32;
            }
            n
        })
    });
    // Binary vs wide, triangles through the closure vs stored inline, SSE vs scalar kernel.
    for (name, kind) in [("bvh2", AccelKind::Bvh2), ("wide", AccelKind::Bvh)] {
        let a = Accel::build(kind, &bounds);
        g.bench_function(format!("closest_200k_{name}_closure"), |b| {
            b.iter(|| {
                let mut n = 0u32;
                for r in &rs {
                    n += a.closest_hit(r, f32::INFINITY, None, |p, t| {
                        let [a, b, c] = tris[p as usize];
                        intersect_triangle(r.o, r.d, *t, a, b, c)
                            .map(|h| *t = h.t)
                            .is_some()
                    }) as u32;
                }
                n
            })
        });
    }
    let mut wide = Accel::build_with_triangles(AccelKind::Bvh, &bounds, |i| Some(tris[i as usize]));
    for k in [Kernel::Avx, Kernel::Sse, Kernel::Scalar] {
        let Accel::Wide(w) = &mut wide else {
            unreachable!()
        };
        if !w.set_kernel(k) {
            continue;
        }
        g.bench_function(format!("closest_200k_wide_inline_{k:?}"), |b| {
            b.iter(|| {
                let mut n = 0u32;
                for r in &rs {
                    n += wide
                        .closest_hit_triangles(r, f32::INFINITY, None, |_, _| false)
                        .is_some() as u32;
                }
                n
            })
        });
        g.bench_function(format!("any_200k_wide_inline_{k:?}"), |b| {
            b.iter(|| {
                let mut n = 0u32;
                for r in &rs {
                    n += wide.any_hit_triangles(r, f32::INFINITY, None, |_, _| false) as u32;
                }
                n
            })
        });
    }
    g.finish();
}

criterion_group!(benches, bench_primitives, bench_bvh);
criterion_main!(benches);
