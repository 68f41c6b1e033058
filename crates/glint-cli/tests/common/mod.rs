//! Shared helpers for glint's end-to-end tests: load a scene (file or text), build it and
//! render it with chosen options, all in-process.

#![allow(dead_code)]

use glint::accel::AccelKind;
use glint::integrator::{Integrator, RayCastAov, RayCounters};
use glint::render::{render, Callbacks, RenderOptions, RenderStats};
use glint::scene::{BuildOptions, Scene};
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

pub fn shared_data(rel: &str) -> PathBuf {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../../shared/data")
        .join(rel);
    assert!(
        p.exists(),
        "test data {} is missing (expected ../shared/data beside the project)",
        p.display()
    );
    p
}

pub fn project_file(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(rel)
}

pub struct Rendered {
    pub width: usize,
    pub height: usize,
    pub rgb: Vec<f32>,
    pub variance: Vec<f32>,
    pub stats: RenderStats,
}

impl Rendered {
    pub fn pixel(&self, x: usize, y: usize) -> [f32; 3] {
        let i = 3 * (y * self.width + x);
        [self.rgb[i], self.rgb[i + 1], self.rgb[i + 2]]
    }
    pub fn counters(&self) -> RayCounters {
        self.stats.counters
    }
}

#[derive(Clone)]
pub struct Opts {
    pub build: BuildOptions,
    pub threads: usize,
    pub tile_size: u32,
    pub aov: Option<RayCastAov>,
    pub stats: bool,
    /// How the path integrator runs (wavefront where it gains, by default).
    pub path_loop: glint::render::PathLoop,
}

impl Default for Opts {
    fn default() -> Self {
        Opts {
            build: BuildOptions::default(),
            threads: 2,
            tile_size: 16,
            aov: None,
            stats: false,
            path_loop: Default::default(),
        }
    }
}

impl Opts {
    pub fn spp(mut self, spp: u32) -> Self {
        self.build.spp = Some(spp);
        self
    }
    pub fn integrator(mut self, name: &str) -> Self {
        self.build.integrator = Some(name.to_string());
        self
    }
    pub fn accel(mut self, a: AccelKind) -> Self {
        self.build.accel = a;
        self
    }
}

pub fn render_desc(desc: &glint::desc::SceneDesc, o: &Opts) -> Rendered {
    let (scene, _warnings) = Scene::build(desc, &o.build).expect("scene builds");
    let (integrator, _) = Integrator::from_desc(&scene.integrator, o.aov).expect("integrator");
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(o.threads)
        .build()
        .unwrap();
    let cancel = AtomicBool::new(false);
    let ropts = RenderOptions {
        tile_size: o.tile_size,
        collect_stats: o.stats,
        first_sample: 0,
        path_loop: o.path_loop,
    };
    let (film, stats) = pool.install(|| {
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
    Rendered {
        width: film.bounds.width() as usize,
        height: film.bounds.height() as usize,
        rgb: film.rgb(),
        variance: film.variance(),
        stats,
    }
}

pub fn render_file(path: &Path, o: &Opts) -> Rendered {
    render_file_with(path, o, |_| {})
}

/// Renders a scene file after `edit` has changed its description (e.g. its sampler).
pub fn render_file_with(
    path: &Path,
    o: &Opts,
    edit: impl FnOnce(&mut glint::desc::SceneDesc),
) -> Rendered {
    let mut loaded =
        glint_io::load_scene(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    edit(&mut loaded.desc);
    render_desc(&loaded.desc, o)
}

pub fn render_str(src: &str, o: &Opts) -> Rendered {
    let loaded = glint_io::parse_pbrt_str(src, "test.pbrt", Path::new("."))
        .unwrap_or_else(|e| panic!("{e}"));
    render_desc(&loaded.desc, o)
}

/// A 16×16 orthographic view of [−1, 1]² from z = 5 down −z (picture right is world −x),
/// 4 spp, box filter, path tracing to depth 1, up to `WorldBegin`.
pub const ORTHO_HEAD: &str = "LookAt 0 0 5  0 0 0  0 1 0\n\
    Camera \"orthographic\" \"float screenwindow\" [-1 1 -1 1]\n\
    Film \"rgb\" \"integer xresolution\" 16 \"integer yresolution\" 16\n\
    Sampler \"independent\" \"integer pixelsamples\" 4\n\
    PixelFilter \"box\"\n\
    Integrator \"path\" \"integer maxdepth\" 1\n\
    WorldBegin\n";

/// Smallest k with P(Binomial(n, p) ≥ k) < alpha.
pub fn binomial_upper(n: usize, p: f64, alpha: f64) -> usize {
    let mut pmf = (1.0 - p).powi(n as i32);
    let mut cdf = pmf;
    let mut k = 0;
    while 1.0 - cdf >= alpha {
        pmf *= (n - k) as f64 / (k + 1) as f64 * p / (1.0 - p);
        cdf += pmf;
        k += 1;
    }
    k + 1
}
