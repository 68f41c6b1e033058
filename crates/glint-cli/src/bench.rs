//! `glint bench`: repeatable throughput measurements (`render`: whole-scene samples per
//! CPU-second; `rays`: closest-hit traversal of a ray batch against one mesh, the figure
//! compared with Embree's `rtcIntersect1` on the very same rays).

use anyhow::{Context, Result};
use clap::{Args, Subcommand, ValueEnum};
use glint::accel::wide::Kernel;
use glint::accel::{Accel, AccelKind, TraversalStats, TriangleRef};
use glint::geometry::{Aabb, Ray};
use glint::glam::Vec3;
use glint::integrator::Integrator;
use glint::math::XorShift64Star;
use glint::render::{render, Callbacks, RenderOptions};
use glint::scene::{BuildOptions, Scene};
use glint::shape::triangle::intersect_triangle;
use glint_io::rawmesh::{RawMesh, RawRays};
use rayon::prelude::*;
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::atomic::AtomicBool;
use std::time::Instant;

#[derive(Subcommand)]
pub enum BenchCommand {
    /// Render a scene several times and report samples/s, rays/s and samples per CPU-second.
    Render(BenchRenderArgs),
    /// Trace closest hits of a ray batch against one mesh: build time, Mrays/s, hits, and
    /// nodes visited / triangles tested per ray.
    Rays(BenchRaysArgs),
}

#[derive(Args)]
pub struct BenchRenderArgs {
    /// Scene file (pbrt-v4 format).
    pub scene: PathBuf,
    /// Timed repetitions (the median is reported).
    #[arg(long, default_value_t = 3)]
    pub repeat: u32,
    /// Samples per pixel (overrides the scene's sampler).
    #[arg(long)]
    pub spp: Option<u32>,
    /// Worker threads (default: all cores).
    #[arg(long)]
    pub threads: Option<usize>,
    /// Integrator (overrides the scene's).
    #[arg(long)]
    pub integrator: Option<String>,
    /// Run the path integrator one path at a time instead of as a wavefront (the same
    /// image; for comparing the two loops' speed).
    #[arg(long)]
    pub one_path_at_a_time: bool,
}

/// CPU time (user + system) of this process so far, in seconds.
pub(crate) fn cpu_seconds() -> f64 {
    // SAFETY: getrusage only writes into the struct we pass.
    unsafe {
        let mut ru: libc::rusage = std::mem::zeroed();
        if libc::getrusage(libc::RUSAGE_SELF, &mut ru) != 0 {
            return f64::NAN;
        }
        let tv = |t: libc::timeval| t.tv_sec as f64 + t.tv_usec as f64 * 1e-6;
        tv(ru.ru_utime) + tv(ru.ru_stime)
    }
}

pub(crate) fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(|a, b| a.total_cmp(b));
    v[v.len() / 2]
}

pub fn run(cmd: BenchCommand) -> Result<ExitCode> {
    match cmd {
        BenchCommand::Render(a) => render_bench(a),
        BenchCommand::Rays(a) => rays_bench(a),
    }
}

fn render_bench(a: BenchRenderArgs) -> Result<ExitCode> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(a.threads.unwrap_or(0))
        .build()
        .context("creating the thread pool")?;
    let threads = pool.current_num_threads();
    let loaded = crate::render::load(&a.scene, true)?;
    let opts = BuildOptions {
        accel: AccelKind::Bvh,
        spp: a.spp,
        seed: None,
        integrator: a.integrator.clone(),
        max_depth: None,
    };
    let t0 = Instant::now();
    let (scene, _) = Scene::build(&loaded.desc, &opts).map_err(|e| anyhow::anyhow!("{e}"))?;
    let build_s = t0.elapsed().as_secs_f64();
    let (integrator, _) =
        Integrator::from_desc(&scene.integrator, None).map_err(anyhow::Error::msg)?;
    println!(
        "scene {}: {}x{} at {} spp, {} maxdepth {}, {} threads; build {:.3} s",
        a.scene.display(),
        scene.film.x_resolution,
        scene.film.y_resolution,
        scene.sampler.samples_per_pixel(),
        scene.integrator.name,
        scene.integrator.max_depth,
        threads,
        build_s
    );
    let cancel = AtomicBool::new(false);
    let ropts = RenderOptions {
        path_loop: if a.one_path_at_a_time {
            glint::render::PathLoop::OnePath
        } else {
            glint::render::PathLoop::Auto
        },
        ..RenderOptions::default()
    };
    let (mut sps, mut rps, mut spcs) = (vec![], vec![], vec![]);
    for i in 0..a.repeat.max(1) {
        let c0 = cpu_seconds();
        let (_film, stats) = pool.install(|| {
            render(
                &scene,
                &integrator,
                &ropts,
                &cancel,
                Callbacks {
                    on_progress: &|_, _, _| {},
                    on_pass: &mut |_, _| {},
                },
            )
        });
        let cpu = cpu_seconds() - c0;
        let wall = stats.elapsed.as_secs_f64();
        let samples = stats.pixel_samples as f64;
        let rays = stats.counters.total_rays() as f64;
        println!(
            "run {}: {:.3} s wall, {:.3} s CPU: {:.3} M samples/s, {:.3} Mrays/s, {:.3} M samples per CPU-second",
            i + 1,
            wall,
            cpu,
            samples / wall / 1e6,
            rays / wall / 1e6,
            samples / cpu / 1e6
        );
        sps.push(samples / wall / 1e6);
        rps.push(rays / wall / 1e6);
        spcs.push(samples / cpu / 1e6);
    }
    let best = |v: &[f64]| v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    // The best run as well: on a shared machine it is the one least disturbed by other
    // tenants, and the figure Mitsuba's benchmark script reports.
    let (best_sps, best_rps, best_spcs) = (best(&sps), best(&rps), best(&spcs));
    println!(
        "median: {:.3} M samples/s, {:.3} Mrays/s, {:.3} M samples per CPU-second",
        median(sps),
        median(rps),
        median(spcs)
    );
    println!(
        "best: {best_sps:.3} M samples/s, {best_rps:.3} Mrays/s, {best_spcs:.3} M samples per CPU-second"
    );
    Ok(ExitCode::SUCCESS)
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum RaysAccel {
    /// The 8-wide SIMD BVH with triangles tested four at a time (the renderer's default:
    /// vertex copies in the leaves, shared vertices from a million triangles on).
    Bvh,
    /// The same with vertex copies in the leaves at any size (`--accel bvh-copies`).
    BvhCopies,
    /// The same with shared vertices in the leaves (`--accel bvh-shared` of `glint render`).
    BvhShared,
    /// The binary binned-SAH BVH, triangles tested through a closure (glint before the wide
    /// BVH, commit 9f69597).
    Bvh2,
    /// Every triangle for every ray (slow: for checking hit counts on small meshes).
    Linear,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum RaysKernel {
    /// The fastest the CPU supports (AVX, else SSE on x86_64).
    Auto,
    Avx,
    Sse,
    /// The portable scalar box test.
    Scalar,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum RayGen {
    Coherent,
    Incoherent,
    Both,
}

/// Ray generators used without `--rays`, with `c`, `r` the centre and radius of the mesh's
/// bounding sphere and a fixed-seed xorshift generator:
///
/// - coherent: a pinhole camera at `c + (0, 0, r / sin 20°)` looking down −z with a 40°
///   vertical field of view (so the bounding sphere fills the frame), one ray per pixel of a
///   square `sqrt(N)`² grid through pixel centres, in scanline order (the camera of
///   `embree_rays.py`, scaled to the mesh);
/// - incoherent: origins uniform on the bounding sphere, directions towards points uniform in
///   the bounding box.
#[derive(Args)]
#[command(verbatim_doc_comment)]
pub struct BenchRaysArgs {
    /// Mesh: `.mesh` (u32 nv, u32 nt, f32[nv*3] positions, u32[nt*3] indices, little-endian),
    /// `.ply` or `.obj`.
    #[arg(long)]
    pub mesh: PathBuf,
    /// Ray batch: `.rays` (u32 n, f32[n*3] origins, f32[n*3] directions). Without it, rays are
    /// generated (see --generate).
    #[arg(long)]
    pub rays: Option<PathBuf>,
    /// Which rays to generate without --rays. Coherent: pinhole camera at c + (0,0,r/sin 20°)
    /// looking down -z, 40° vertical FOV, sqrt(N)² pixel grid (c, r: the mesh's bounding
    /// sphere). Incoherent: origins uniform on the bounding sphere towards points uniform in
    /// the bounding box.
    #[arg(long, value_enum, default_value = "both")]
    pub generate: RayGen,
    /// Number of rays to generate.
    #[arg(long, default_value_t = 1_000_000)]
    pub count: usize,
    /// Seed of the incoherent ray generator.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Tracing threads (default: all cores). The build always uses all cores.
    #[arg(long)]
    pub threads: Option<usize>,
    #[arg(long, value_enum, default_value = "bvh")]
    pub accel: RaysAccel,
    /// Box-test kernel of the wide BVH.
    #[arg(long, value_enum, default_value = "auto")]
    pub kernel: RaysKernel,
    /// Timed passes over the batch (the median is reported, and the fastest as `max_mrays_s`).
    #[arg(long, default_value_t = 3)]
    pub repeat: u32,
}

fn load_mesh(path: &std::path::Path) -> Result<RawMesh> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .unwrap_or("")
        .to_ascii_lowercase();
    match ext.as_str() {
        "mesh" => Ok(glint_io::rawmesh::read_mesh(path)?),
        "ply" => {
            let m = glint_io::ply::read_ply(path)?;
            Ok(RawMesh {
                positions: m.positions,
                indices: m.indices,
            })
        }
        "obj" => {
            let loaded = glint_io::obj::load_obj(path)?;
            let mut out = RawMesh::default();
            for s in &loaded.desc.shapes {
                if let glint::desc::ShapeGeom::TriangleMesh(m) = &s.geom {
                    let base = out.positions.len() as u32;
                    out.positions
                        .extend(m.positions.iter().map(|p| s.world_from_object.point(*p)));
                    out.indices.extend(m.indices.iter().map(|i| base + i));
                }
            }
            Ok(out)
        }
        _ => anyhow::bail!(
            "{}: unknown mesh format (expected .mesh, .ply or .obj)",
            path.display()
        ),
    }
}

/// Uniform on the unit sphere (Archimedes: z uniform in [-1, 1]).
fn sphere_dir(rng: &mut XorShift64Star) -> Vec3 {
    let z = 1.0 - 2.0 * rng.next_f32();
    let phi = std::f32::consts::TAU * rng.next_f32();
    let s = (1.0 - z * z).max(0.0).sqrt();
    Vec3::new(s * phi.cos(), s * phi.sin(), z)
}

fn coherent_rays(b: &Aabb, n: usize) -> RawRays {
    let (c, r) = b.bounding_sphere();
    let half = 20f32.to_radians();
    let eye = c + Vec3::new(0.0, 0.0, r.max(1e-6) / half.sin());
    let side = ((n as f64).sqrt().round() as usize).max(1);
    let tan = half.tan();
    let mut rays = RawRays::default();
    for y in 0..side {
        for x in 0..side {
            let px = ((x as f32 + 0.5) / side as f32 * 2.0 - 1.0) * tan;
            let py = (1.0 - (y as f32 + 0.5) / side as f32 * 2.0) * tan;
            rays.origins.push(eye);
            rays.directions.push(Vec3::new(px, py, -1.0).normalize());
        }
    }
    rays
}

fn incoherent_rays(b: &Aabb, n: usize, seed: u64) -> RawRays {
    let (c, r) = b.bounding_sphere();
    let mut rng = XorShift64Star(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1);
    let mut rays = RawRays::default();
    while rays.origins.len() < n {
        let o = c + r * sphere_dir(&mut rng);
        let t = b.min + b.diagonal() * Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32());
        let d = t - o;
        if d.length_squared() > 0.0 {
            rays.origins.push(o);
            rays.directions.push(d.normalize());
        }
    }
    rays
}

/// One pass over the batch: (hits, sum of hit t, stats). Rays are traced in chunks over the
/// pool's threads.
fn trace(accel: &Accel, mesh: &RawMesh, rays: &[Ray], stats: bool) -> (u64, f64, TraversalStats) {
    let idx = &mesh.indices;
    let pos = &mesh.positions;
    rays.par_chunks(1024)
        .map(|chunk| {
            let mut s = TraversalStats::default();
            let (mut hits, mut tsum) = (0u64, 0f64);
            for r in chunk {
                // What the renderer does through a closure: the mesh's index lookup, then
                // pbrt-v4's watertight test. The wide BVH only calls it for non-triangles.
                let mut t_hit = f32::INFINITY;
                let other = |p: u32, t_max: &mut f32| {
                    let i = 3 * p as usize;
                    let (a, b, c) = (
                        pos[idx[i] as usize],
                        pos[idx[i + 1] as usize],
                        pos[idx[i + 2] as usize],
                    );
                    match intersect_triangle(r.o, r.d, *t_max, a, b, c) {
                        Some(h) => {
                            *t_max = h.t;
                            t_hit = h.t;
                            true
                        }
                        None => false,
                    }
                };
                let st = if stats { Some(&mut s) } else { None };
                if let Some((_, h)) = accel.closest_hit_triangles(r, f32::INFINITY, st, other) {
                    hits += 1;
                    tsum += h.map_or(t_hit, |h| h.t) as f64;
                }
            }
            (hits, tsum, s)
        })
        .reduce(
            || (0, 0.0, TraversalStats::default()),
            |a, b| {
                let mut s = a.2;
                s += b.2;
                (a.0 + b.0, a.1 + b.1, s)
            },
        )
}

fn rays_bench(a: BenchRaysArgs) -> Result<ExitCode> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(a.threads.unwrap_or(0))
        .build()
        .context("creating the thread pool")?;
    let threads = pool.current_num_threads();
    let mesh = load_mesh(&a.mesh)?;
    let nt = mesh.indices.len() / 3;

    let kind = match a.accel {
        RaysAccel::Bvh => AccelKind::Bvh,
        RaysAccel::BvhCopies => AccelKind::BvhCopies,
        RaysAccel::BvhShared => AccelKind::BvhShared,
        RaysAccel::Bvh2 => AccelKind::Bvh2,
        RaysAccel::Linear => AccelKind::None,
    };
    let tri = |t: u32| {
        let i = 3 * t as usize;
        [
            mesh.positions[mesh.indices[i] as usize],
            mesh.positions[mesh.indices[i + 1] as usize],
            mesh.positions[mesh.indices[i + 2] as usize],
        ]
    };
    let t0 = Instant::now();
    let bounds: Vec<Aabb> = (0..nt as u32)
        .into_par_iter()
        .map(|t| {
            let [p0, p1, p2] = tri(t);
            Aabb::from_point(p0).union_point(p1).union_point(p2)
        })
        .collect();
    // With the vertex indices, so the BVH stores each shared vertex once (as for scenes).
    let mut accel = Accel::build_with_triangles(kind, &bounds, |t| {
        let i = 3 * t as usize;
        Some(TriangleRef {
            v: tri(t),
            shared: Some((
                0,
                [mesh.indices[i], mesh.indices[i + 1], mesh.indices[i + 2]],
            )),
        })
    });
    let build_s = t0.elapsed().as_secs_f64();
    drop(bounds);
    let mut kernel = String::from("-");
    if let Accel::Wide(w) = &mut accel {
        let k = match a.kernel {
            RaysKernel::Auto => Kernel::detect(),
            RaysKernel::Avx => Kernel::Avx,
            RaysKernel::Sse => Kernel::Sse,
            RaysKernel::Scalar => Kernel::Scalar,
        };
        if !w.set_kernel(k) {
            anyhow::bail!("the {k:?} kernel is not available on this CPU");
        }
        kernel = format!("{:?}", w.kernel());
    }
    let info = accel.info();
    println!(
        "mesh {}: {} vertices, {} triangles; accel {:?} (kernel {kernel}): build {:.3} s, {} nodes, {} leaves, {:.1} bytes per triangle",
        a.mesh.display(),
        mesh.positions.len(),
        nt,
        a.accel,
        build_s,
        info.node_count,
        info.leaf_count,
        info.memory_bytes as f64 / nt.max(1) as f64
    );

    let batches: Vec<(String, RawRays)> = match &a.rays {
        Some(p) => vec![(p.display().to_string(), glint_io::rawmesh::read_rays(p)?)],
        None => {
            let b = accel.bounds();
            if b.is_empty() {
                anyhow::bail!(
                    "{}: the mesh has no triangles to aim rays at",
                    a.mesh.display()
                );
            }
            let mut v = vec![];
            if a.generate != RayGen::Incoherent {
                v.push(("coherent".to_string(), coherent_rays(&b, a.count)));
            }
            if a.generate != RayGen::Coherent {
                v.push((
                    "incoherent".to_string(),
                    incoherent_rays(&b, a.count, a.seed),
                ));
            }
            v
        }
    };
    for (name, batch) in batches {
        let rays: Vec<Ray> = batch
            .origins
            .iter()
            .zip(&batch.directions)
            .map(|(o, d)| Ray::new(*o, *d))
            .collect();
        if rays.is_empty() {
            anyhow::bail!("{name}: no rays");
        }
        let n = rays.len() as f64;
        // Counters in a separate, untimed pass so that they cannot slow the timed ones.
        let (hits, tsum, s) = pool.install(|| trace(&accel, &mesh, &rays, true));
        let (mut rate, mut per_cpu) = (vec![], vec![]);
        for i in 0..a.repeat.max(1) {
            let c0 = cpu_seconds();
            let w0 = Instant::now();
            let (h, ts, _) = pool.install(|| trace(&accel, &mesh, &rays, false));
            let wall = w0.elapsed().as_secs_f64();
            let cpu = cpu_seconds() - c0;
            if h != hits || ts.to_bits() != tsum.to_bits() {
                anyhow::bail!("pass {} found different hits ({h} vs {hits})", i + 1);
            }
            println!(
                "  {name} pass {}: {:.3} s wall, {:.3} s CPU: {:.2} Mrays/s, {:.2} per thread, {:.2} per CPU-second",
                i + 1,
                wall,
                cpu,
                n / wall / 1e6,
                n / wall / 1e6 / threads as f64,
                n / cpu / 1e6
            );
            rate.push(n / wall / 1e6);
            per_cpu.push(n / cpu / 1e6);
        }
        // The fastest pass too: Embree's script reports its best of `--repeat`, and on a
        // loaded machine a median and a best differ by more than the effects being measured.
        let best = rate.iter().copied().fold(0.0, f64::max);
        let m = median(rate);
        println!(
            "RESULT rays={name} accel={:?} threads={threads} n={} hits={hits} t_sum={tsum:.6e} mrays_per_s={m:.3} per_thread={:.3} per_cpu_s={:.3} nodes_per_ray={:.2} tris_per_ray={:.2} build_s={build_s:.3} max_mrays_s={best:.3}",
            a.accel,
            rays.len(),
            m / threads as f64,
            median(per_cpu),
            s.nodes_visited as f64 / n,
            s.prims_tested as f64 / n,
        );
    }
    Ok(ExitCode::SUCCESS)
}
