//! `glint bench`: repeatable throughput measurements.

use anyhow::{Context, Result};
use clap::{Args, Subcommand};
use glint::accel::AccelKind;
use glint::integrator::Integrator;
use glint::render::{render, Callbacks, RenderOptions};
use glint::scene::{BuildOptions, Scene};
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::atomic::AtomicBool;
use std::time::Instant;

#[derive(Subcommand)]
pub enum BenchCommand {
    /// Render a scene several times and report samples/s, rays/s and samples per CPU-second.
    Render(BenchRenderArgs),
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
}

/// CPU time (user + system) of this process so far, in seconds.
fn cpu_seconds() -> f64 {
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

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(|a, b| a.total_cmp(b));
    v[v.len() / 2]
}

pub fn run(cmd: BenchCommand) -> Result<ExitCode> {
    match cmd {
        BenchCommand::Render(a) => render_bench(a),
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
    let ropts = RenderOptions::default();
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
    println!(
        "median: {:.3} M samples/s, {:.3} Mrays/s, {:.3} M samples per CPU-second",
        median(sps),
        median(rps),
        median(spcs)
    );
    Ok(ExitCode::SUCCESS)
}
