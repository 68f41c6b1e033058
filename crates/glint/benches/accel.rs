//! Acceleration-structure benchmarks: the slab test, ray–triangle tests (watertight vs
//! Möller–Trumbore), BVH build and BVH traversal on a random triangle soup.
//!
//! `cargo bench -p glint --bench accel`

use criterion::{criterion_group, criterion_main, BatchSize, Criterion, Throughput};
use glint::accel::bvh::RayBoxTest;
use glint::accel::{Accel, AccelKind};
use glint::geometry::{Aabb, Ray};
use glint::glam::Vec3;
use glint::shape::triangle::{intersect_triangle, intersect_triangle_moller_trumbore};
use std::hint::black_box;

struct Rng(u64);
impl Rng {
    fn next_u64(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }
    fn f32(&mut self) -> f32 {
        (self.next_u64() >> 40) as f32 / (1u64 << 24) as f32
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
    let mut rng = Rng(1);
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
    g.finish();
}

fn bench_bvh(c: &mut Criterion) {
    let mut rng = Rng(2);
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
    g.finish();
}

criterion_group!(benches, bench_primitives, bench_bvh);
criterion_main!(benches);
