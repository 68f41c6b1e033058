//! BSDF benchmarks: `Bsdf::sample_f`, `Bsdf::f` and `Bsdf::pdf` (world-space, as the
//! integrators call them) for the diffuse, rough conductor, smooth and rough dielectric and
//! coated-diffuse (stochastic layered) BxDFs, over fixed pseudo-random directions and samples.
//!
//! `cargo bench -p glint --bench bsdf`

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use glint::glam::{Vec2, Vec3};
use glint::material::bsdf::{
    CoatedDiffuseBxdf, ConductorBxdf, DielectricBxdf, DiffuseBxdf, TrowbridgeReitz,
};
use glint::material::{Bsdf, Bxdf, TransportMode};
use glint::math::{Rgb, XorShift64Star};
use std::hint::black_box;

struct Rng(XorShift64Star);
impl Rng {
    fn f32(&mut self) -> f32 {
        self.0.next_f32()
    }
    /// A direction in the upper hemisphere of the z axis (the surface below is z = 0).
    fn upper(&mut self) -> Vec3 {
        loop {
            let v = Vec3::new(2.0 * self.f32() - 1.0, 2.0 * self.f32() - 1.0, self.f32());
            let l = v.length_squared();
            if l > 1e-4 && l <= 1.0 && v.z > 0.05 {
                return v / l.sqrt();
            }
        }
    }
}

const N: usize = 1024;

fn bsdfs() -> Vec<(&'static str, Bsdf)> {
    let rough = TrowbridgeReitz::new(0.2, 0.2);
    let glass = DielectricBxdf::new(1.5, TrowbridgeReitz::new(0.0, 0.0));
    let frame = |bxdf| Bsdf::new(Vec3::Z, Vec3::X, Vec3::Z, bxdf);
    vec![
        (
            "diffuse",
            frame(Bxdf::Diffuse(DiffuseBxdf {
                r: Rgb::new(0.5, 0.4, 0.3),
            })),
        ),
        (
            "conductor_rough",
            frame(Bxdf::Conductor(ConductorBxdf::new(
                Rgb::new(0.2, 0.9, 1.1),
                Rgb::new(3.9, 2.4, 2.2),
                rough,
            ))),
        ),
        ("dielectric_smooth", frame(Bxdf::Dielectric(glass))),
        (
            "dielectric_rough",
            frame(Bxdf::Dielectric(DielectricBxdf::new(1.5, rough))),
        ),
        (
            "coated_diffuse",
            frame(Bxdf::CoatedDiffuse(CoatedDiffuseBxdf::new(
                glass,
                DiffuseBxdf {
                    r: Rgb::new(0.5, 0.4, 0.3),
                },
                0.01,
                Rgb::new(0.0, 0.0, 0.0),
                0.0,
                10,
                1,
            ))),
        ),
    ]
}

fn bench_bsdf(c: &mut Criterion) {
    let mut rng = Rng(XorShift64Star(0x5eed));
    let wo: Vec<Vec3> = (0..N).map(|_| rng.upper()).collect();
    let wi: Vec<Vec3> = (0..N).map(|_| rng.upper()).collect();
    let u: Vec<(f32, Vec2)> = (0..N)
        .map(|_| (rng.f32(), Vec2::new(rng.f32(), rng.f32())))
        .collect();
    let mut g = c.benchmark_group("bsdf");
    g.throughput(Throughput::Elements(N as u64));
    for (name, bsdf) in bsdfs() {
        g.bench_function(format!("{name}_sample_f"), |b| {
            b.iter(|| {
                let mut n = 0u32;
                for (w, (uc, u2)) in wo.iter().zip(&u) {
                    let s = bsdf.sample_f(*w, *uc, *u2, TransportMode::Radiance);
                    n += s.is_some() as u32;
                }
                black_box(n)
            })
        });
        g.bench_function(format!("{name}_f_pdf"), |b| {
            b.iter(|| {
                let mut sum = 0.0f32;
                for (o, i) in wo.iter().zip(&wi) {
                    let f = bsdf.f(*o, *i, TransportMode::Radiance);
                    sum += f.max_component() + bsdf.pdf(*o, *i);
                }
                black_box(sum)
            })
        });
    }
    g.finish();
}

criterion_group!(benches, bench_bsdf);
criterion_main!(benches);
