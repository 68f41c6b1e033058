//! `glint render`.

use anyhow::{bail, Context, Result};
use clap::{Args, ValueEnum};
use glint::accel::AccelKind;
use glint::film::Film;
use glint::integrator::{Integrator, RayCastAov};
use glint::render::{render, Callbacks, RenderOptions};
use glint::scene::{BuildOptions, Scene};
use glint_io::image::{write_exr_layers, write_image, Image};
use indicatif::{ProgressBar, ProgressStyle};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Instant;

#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum AccelArg {
    /// Bounding volume hierarchy (binned SAH, 8-wide): O(log n) per ray. Leaves hold copies
    /// of their triangles' vertices, or from a million triangles on share them (as
    /// bvh-shared).
    Bvh,
    /// The same BVH with vertex copies in its leaves at any size: fastest, most memory.
    BvhCopies,
    /// The same BVH storing each shared mesh vertex once at any size: about 35 % less BVH
    /// memory, a little slower.
    BvhShared,
    /// No acceleration: test every primitive, O(n) per ray.
    None,
}

impl AccelArg {
    pub fn kind(self) -> AccelKind {
        match self {
            AccelArg::Bvh => AccelKind::Bvh,
            AccelArg::BvhCopies => AccelKind::BvhCopies,
            AccelArg::BvhShared => AccelKind::BvhShared,
            AccelArg::None => AccelKind::None,
        }
    }
}

#[derive(Args)]
pub struct RenderArgs {
    /// Scene file (pbrt-v4 format).
    pub scene: PathBuf,
    /// Output image; the extension picks the format (.exr linear float, .png sRGB 8-bit,
    /// .pfm). Defaults to the scene's Film "filename".
    #[arg(short, long)]
    pub output: Option<PathBuf>,
    /// Samples per pixel (overrides the scene's sampler).
    #[arg(long)]
    pub spp: Option<u32>,
    /// Integrator: raycast, whitted, ambientocclusion, path, simplepath, volpath, bdpt, sppm
    /// (overrides the scene's).
    #[arg(long)]
    pub integrator: Option<String>,
    /// Debug view for the raycast integrator: shaded, normal, depth or albedo.
    #[arg(long)]
    pub aov: Option<String>,
    /// Maximum path depth (overrides the integrator's "maxdepth").
    #[arg(long)]
    pub max_depth: Option<i32>,
    /// Worker threads (default: all cores).
    #[arg(long)]
    pub threads: Option<usize>,
    /// Seed for the sampler (overrides the scene's).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Acceleration structure.
    #[arg(long, value_enum, default_value = "bvh")]
    pub accel: AccelArg,
    /// Tile size in pixels.
    #[arg(long, default_value_t = 16)]
    pub tile_size: u32,
    /// Report rays/s, BVH nodes visited and primitives tested per ray.
    #[arg(long)]
    pub stats: bool,
    /// Also write the per-pixel sample variance as an EXR layer "variance" (.exr only).
    #[arg(long)]
    pub variance: bool,
    /// No progress bar.
    #[arg(short, long)]
    pub quiet: bool,
}

pub fn load(scene: &Path, quiet: bool) -> Result<glint_io::LoadedScene> {
    let t0 = Instant::now();
    let loaded = glint_io::load_scene(scene).map_err(|e| anyhow::anyhow!("{e}"))?;
    for w in &loaded.warnings {
        eprintln!("{w}");
    }
    if !quiet {
        eprintln!("parsed {} in {:.2?}", scene.display(), t0.elapsed());
    }
    Ok(loaded)
}

pub fn run(a: RenderArgs) -> Result<ExitCode> {
    let aov = a
        .aov
        .as_deref()
        .map(str::parse::<RayCastAov>)
        .transpose()
        .map_err(anyhow::Error::msg)?;
    if aov.is_some() && a.integrator.as_deref().is_some_and(|i| i != "raycast") {
        bail!("--aov applies to the raycast integrator only");
    }
    let integrator_name = a
        .integrator
        .clone()
        .or_else(|| aov.map(|_| "raycast".to_string()));
    let output = match &a.output {
        Some(o) => o.clone(),
        None => PathBuf::new(),
    };
    let threads = a.threads.unwrap_or(0);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .context("creating the thread pool")?;
    pool.install(|| run_in_pool(a, aov, integrator_name, output))
}

fn run_in_pool(
    a: RenderArgs,
    aov: Option<RayCastAov>,
    integrator_name: Option<String>,
    output: PathBuf,
) -> Result<ExitCode> {
    let loaded = load(&a.scene, a.quiet)?;
    let output = if output.as_os_str().is_empty() {
        PathBuf::from(&loaded.desc.film.filename)
    } else {
        output
    };
    check_output_ext(&output)?;
    if a.variance
        && !output
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("exr"))
    {
        bail!("--variance needs an .exr output");
    }
    let opts = BuildOptions {
        accel: a.accel.kind(),
        spp: a.spp,
        seed: a.seed,
        integrator: integrator_name,
        max_depth: a.max_depth,
    };
    let t0 = Instant::now();
    let (scene, warnings) =
        Scene::build(&loaded.desc, &opts).map_err(|e| anyhow::anyhow!("{e}"))?;
    for w in &warnings {
        eprintln!("{w}");
    }
    let (integrator, note) = Integrator::from_desc(&scene.integrator, aov).map_err(|e| {
        let loc = &scene.integrator.loc;
        if loc.file.is_empty() {
            anyhow::anyhow!("{e}")
        } else {
            anyhow::anyhow!("{loc}: {e}")
        }
    })?;
    if let Some(n) = note {
        eprintln!("warning: {n}");
    }
    let spp = scene.sampler.samples_per_pixel();
    let full = (scene.film.x_resolution, scene.film.y_resolution);
    if !a.quiet {
        eprintln!(
            "built scene in {:.2?}: {} primitives, {} lights; rendering {}x{} at {} spp with {}",
            t0.elapsed(),
            scene.prims.len(),
            scene.lights.len(),
            full.0,
            full.1,
            spp,
            scene.integrator.name
        );
    }

    let cancel = Arc::new(AtomicBool::new(false));
    {
        let c = cancel.clone();
        // A second Ctrl-C while the partial image is written is left to the default handler.
        let _ = ctrlc::set_handler(move || {
            if c.swap(true, Ordering::SeqCst) {
                std::process::exit(130);
            }
        });
    }
    let bar = if a.quiet {
        ProgressBar::hidden()
    } else {
        ProgressBar::new(1)
    };
    bar.set_style(
        ProgressStyle::with_template(
            "{bar:40.cyan/blue} {percent:>3}% {elapsed_precise} ETA {eta_precise} {msg}",
        )
        .unwrap()
        .progress_chars("=> "),
    );
    let t_render = Instant::now();
    let on_progress = |done: u64, total: u64, rays: u64| {
        bar.set_length(total);
        bar.set_position(done);
        let secs = t_render.elapsed().as_secs_f64().max(1e-6);
        bar.set_message(format!("{:.2} Mrays/s", rays as f64 / secs / 1e6));
    };
    let mut on_pass = |_film: &Film, _spp: u32| {};
    let ropts = RenderOptions {
        tile_size: a.tile_size.max(1),
        collect_stats: a.stats,
        first_sample: 0,
        path_loop: Default::default(),
    };
    let (film, stats) = render(
        &scene,
        &integrator,
        &ropts,
        &cancel,
        Callbacks {
            on_progress: &on_progress,
            on_pass: &mut on_pass,
        },
    );
    bar.finish_and_clear();

    write_film(&film, &output, a.variance)?;
    let secs = stats.elapsed.as_secs_f64().max(1e-9);
    let rays = stats.counters.total_rays();
    if !a.quiet || a.stats {
        eprintln!(
            "rendered in {:.2?}: {:.3} M samples/s, {:.3} Mrays/s; wrote {}",
            stats.elapsed,
            stats.pixel_samples as f64 / secs / 1e6,
            rays as f64 / secs / 1e6,
            output.display()
        );
    }
    if a.stats {
        let c = &stats.counters;
        let traced = (c.camera_rays + c.indirect_rays + c.shadow_rays).max(1) as f64;
        eprintln!(
            "rays: {} camera, {} indirect, {} shadow; per ray: {:.1} nodes visited, {:.1} primitives tested",
            c.camera_rays,
            c.indirect_rays,
            c.shadow_rays,
            c.traversal.nodes_visited as f64 / traced,
            c.traversal.prims_tested as f64 / traced
        );
    }
    if stats.nonfinite_samples > 0 {
        eprintln!(
            "warning: {} samples had NaN or infinite radiance and were discarded",
            stats.nonfinite_samples
        );
    }
    if stats.cancelled {
        eprintln!(
            "interrupted after {} of {} samples per pixel; wrote the partial image",
            stats.spp_done, spp
        );
        return Ok(ExitCode::from(130));
    }
    Ok(ExitCode::SUCCESS)
}

fn check_output_ext(p: &Path) -> Result<()> {
    let ext = p
        .extension()
        .and_then(|e| e.to_str())
        .map(|e| e.to_ascii_lowercase());
    match ext.as_deref() {
        Some("exr" | "png" | "pfm") => Ok(()),
        _ => bail!(
            "cannot write {}: the output must end in .exr, .png or .pfm",
            p.display()
        ),
    }
}

pub fn film_image(film: &Film, data: Vec<f32>) -> Image {
    Image {
        width: film.bounds.width() as u32,
        height: film.bounds.height() as u32,
        data,
    }
}

fn write_film(film: &Film, output: &Path, variance: bool) -> Result<()> {
    let img = film_image(film, film.rgb());
    if variance {
        let var = film_image(film, film.variance());
        write_exr_layers(output, &[("", &img), ("variance", &var)])
    } else {
        write_image(output, &img)
    }
    .with_context(|| format!("writing {}", output.display()))
}
