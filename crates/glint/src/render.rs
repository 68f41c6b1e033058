//! The render loop: passes of increasing sample count over the film's tiles, on rayon.
//!
//! Pass k renders sample indices [start_k, end_k) for every pixel (1, 1, 2, 4, 8, … samples,
//! as pbrt-v4's waves), so progress, previews and partial writes all come from the film
//! between passes. Every random number is a pure function of (seed, pixel, sample index,
//! dimension), and each pixel's sums see its samples in index order, so the image is
//! bit-identical for any thread count, tile size or pass split.

use crate::camera::CameraSample;
use crate::film::{clamp_max_component, Film, Tile};
use crate::integrator::{Integrator, RayCounters, Tracer};
use crate::math::Rgb;
use crate::scene::Scene;
use glam::{IVec2, Vec2};
use rayon::prelude::*;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Mutex;
use std::time::{Duration, Instant};

#[derive(Clone, Debug)]
pub struct RenderOptions {
    pub tile_size: u32,
    /// Count BVH nodes visited and primitives tested per ray.
    pub collect_stats: bool,
    /// Render sample indices [first_sample, first_sample + spp); 0 for a fresh render.
    pub first_sample: u32,
    /// How the path integrator's samples are run; the images are the same either way.
    pub path_loop: PathLoop,
}

/// How [`render`] runs the path integrator (and `volpath` in a scene without media).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum PathLoop {
    /// As a wavefront ([`crate::integrator::wavefront`]) where that is faster
    /// ([`crate::integrator::wavefront::gains_on`]), else one path at a time.
    #[default]
    Auto,
    /// Always as a wavefront.
    Wavefront,
    /// One path at a time, from camera to end.
    OnePath,
}

impl Default for RenderOptions {
    fn default() -> Self {
        RenderOptions {
            tile_size: 16,
            collect_stats: false,
            first_sample: 0,
            path_loop: PathLoop::Auto,
        }
    }
}

#[derive(Clone, Debug, Default)]
pub struct RenderStats {
    pub counters: RayCounters,
    /// Samples whose radiance was NaN or infinite: counted, never added to the film.
    pub nonfinite_samples: u64,
    /// Samples per pixel completed in every pixel.
    pub spp_done: u32,
    pub pixel_samples: u64,
    pub elapsed: Duration,
    pub cancelled: bool,
}

/// Progress as it happens: `on_progress` is called from worker threads after each tile with
/// the pixel samples done so far and the total; `on_pass` on the calling thread after each
/// complete pass, with the film (for previews and partial writes).
pub struct Callbacks<'a> {
    pub on_progress: &'a (dyn Fn(u64, u64, u64) + Sync),
    pub on_pass: &'a mut dyn FnMut(&Film, u32),
}

/// The pass schedule for `spp` samples: 1, 1, 2, 4, … (the last pass takes what is left).
pub fn pass_schedule(spp: u32) -> Vec<(u32, u32)> {
    let mut passes = Vec::new();
    let mut start = 0u32;
    let mut size = 1u32;
    while start < spp {
        let end = (start + size).min(spp);
        passes.push((start, end));
        if start > 0 {
            size = size.saturating_mul(2).min(64);
        }
        start = end;
    }
    passes
}

/// Renders `scene` with `integrator`. Stops early (between tiles) when `cancel` is set; the
/// film then holds every tile completed so far, each pixel normalised by its own weight.
pub fn render(
    scene: &Scene,
    integrator: &Integrator,
    opts: &RenderOptions,
    cancel: &AtomicBool,
    cb: Callbacks,
) -> (Film, RenderStats) {
    if let Integrator::Sppm(sppm) = integrator {
        return sppm.render(scene, opts, cancel, cb);
    }
    let start_time = Instant::now();
    let full = (
        scene.film.x_resolution.max(1),
        scene.film.y_resolution.max(1),
    );
    let bounds = Film::pixel_bounds(full, scene.film.crop_window, scene.film.pixel_bounds);
    let mut film = Film::new(full, bounds, opts.tile_size, scene.film.max_component_value);
    let spp = scene.sampler.samples_per_pixel();
    let total = bounds.area() as u64 * spp as u64;
    let done = AtomicU64::new(0);
    let rays = AtomicU64::new(0);
    let nonfinite = AtomicU64::new(0);
    let counters = Mutex::new(RayCounters::default());
    let mut stats = RenderStats::default();
    let splats = matches!(integrator, Integrator::Bdpt(_)).then(|| SplatBuffer::new(scene, bounds));
    // Paths traced from the lights are one per pixel sample of the rendered region, while
    // the camera's importance is normalised over the full film (pbrt-v4's We): a crop
    // window gets the ratio back.
    let crop_ratio = (full.0 as f64 * full.1 as f64 / bounds.area().max(1) as f64) as f32;

    // The path integrator as a wavefront where it gains: the scene has lights whose samples
    // it batches.
    let wavefront = match integrator {
        Integrator::Path(p) => Some(p.clone()),
        // pbrt-v4's default `volpath` in a scene without media is `path` (as its `li` says).
        Integrator::VolPath(v) if scene.media.is_empty() => Some(v.as_path()),
        _ => None,
    }
    .filter(|_| match opts.path_loop {
        PathLoop::Auto => crate::integrator::wavefront::gains_on(scene),
        PathLoop::Wavefront => true,
        PathLoop::OnePath => false,
    });
    for (s0, s1) in pass_schedule(spp) {
        if cancel.load(Ordering::Relaxed) {
            stats.cancelled = true;
            break;
        }
        let max_cv = film.max_component_value;
        film.tiles.par_iter_mut().for_each(|tile| {
            if cancel.load(Ordering::Relaxed) {
                return;
            }
            let mut tracer = Tracer::new(scene, opts.collect_stats);
            tracer.splats = splats.as_ref();
            let bad = render_tile(
                &mut tracer,
                integrator,
                tile,
                opts.first_sample + s0,
                opts.first_sample + s1,
                wavefront.as_ref(),
                max_cv,
            );
            nonfinite.fetch_add(bad, Ordering::Relaxed);
            let n = tile.bounds.area() as u64 * (s1 - s0) as u64;
            let d = done.fetch_add(n, Ordering::Relaxed) + n;
            let r = rays.fetch_add(tracer.counters.total_rays(), Ordering::Relaxed)
                + tracer.counters.total_rays();
            counters.lock().unwrap().add(&tracer.counters);
            (cb.on_progress)(d, total, r);
        });
        if cancel.load(Ordering::Relaxed) {
            stats.cancelled = true;
            break;
        }
        stats.spp_done = s1;
        if let Some(sp) = &splats {
            film.splats = sp.snapshot(crop_ratio / s1.max(1) as f32);
        }
        (cb.on_pass)(&film, s1);
    }
    stats.counters = *counters.lock().unwrap();
    stats.nonfinite_samples = nonfinite.load(Ordering::Relaxed);
    stats.pixel_samples = done.load(Ordering::Relaxed);
    stats.elapsed = start_time.elapsed();
    (film, stats)
}

/// Light splatted at arbitrary film positions (pbrt-v4 `RGBFilm::AddSplat`): each splat
/// is spread over the pixels its filter covers, with weight f / ∫f, and summed with atomic
/// adds (so the last bits depend on arrival order).
pub struct SplatBuffer {
    bounds: crate::film::Bounds,
    filter: crate::filter::Filter,
    inv_integral: f32,
    max_cv: f32,
    /// Per pixel two words: red and green, then blue and an unused zero, so a pixel takes
    /// two compare-and-swaps rather than three (each is a locked instruction of about 20
    /// cycles, and BDPT splats up to nine pixels per light-tracing vertex).
    rgb: Vec<AtomicU64>,
}

impl SplatBuffer {
    pub fn new(scene: &Scene, bounds: crate::film::Bounds) -> SplatBuffer {
        let integral = scene.filter.integral();
        SplatBuffer {
            bounds,
            filter: scene.filter.clone(),
            inv_integral: if integral > 0.0 { 1.0 / integral } else { 0.0 },
            max_cv: scene.film.max_component_value,
            rgb: (0..2 * bounds.area()).map(|_| AtomicU64::new(0)).collect(),
        }
    }

    /// The pixels (x0..x1, y0..y1) the filter centred at raster position `p` covers,
    /// clipped to the bounds.
    #[inline]
    fn footprint(&self, p: Vec2) -> (i32, i32, i32, i32) {
        let r = self.filter.radius();
        let b = self.bounds;
        let q = p + Vec2::splat(0.5);
        let x0 = ((q.x - r.x).floor() as i32).max(b.x0);
        let x1 = ((q.x + r.x).floor() as i32 + 1).min(b.x1);
        let y0 = ((q.y - r.y).floor() as i32).max(b.y0);
        let y1 = ((q.y + r.y).floor() as i32 + 1).min(b.y1);
        (x0, x1, y0, y1)
    }

    /// Index of pixel (x, y)'s red-and-green word; (x, y) inside the bounds.
    #[inline]
    fn index(&self, x: i32, y: i32) -> usize {
        let b = self.bounds;
        2 * ((y - b.y0) as usize * b.width() as usize + (x - b.x0) as usize)
    }

    /// Starts loading the sums a splat at raster position `p` will add to. Light-tracing
    /// splats land on scattered pixels, so each one's sums are a cache miss (over a third
    /// of `add`'s time on a 1024² BDPT render, `perf annotate`); a caller that knows the
    /// position before it traces the connection's shadow ray lets the two overlap.
    #[inline]
    pub fn prefetch(&self, p: Vec2) {
        let (x0, x1, y0, y1) = self.footprint(p);
        if x0 >= x1 {
            return;
        }
        for y in y0..y1 {
            // A row's sums are contiguous: its first and last cover it for footprints up
            // to 8 pixels wide (64-byte lines, 16 bytes per pixel).
            for i in [self.index(x0, y), self.index(x1 - 1, y) + 1] {
                if let Some(a) = self.rgb.get(i) {
                    crate::prefetch::prefetch_line(a.as_ptr().cast_const().cast());
                }
            }
        }
    }

    /// Adds radiance estimate `l` at raster position `p` (sensor and
    /// "maxcomponentvalue" applied as for camera samples).
    pub fn add(&self, scene: &Scene, p: Vec2, l: Rgb) {
        if !l.is_finite() {
            return;
        }
        let l = clamp_max_component(sensor_rgb(scene, l), self.max_cv);
        let (x0, x1, y0, y1) = self.footprint(p);
        for y in y0..y1 {
            for x in x0..x1 {
                let off = p - Vec2::new(x as f32 + 0.5, y as f32 + 0.5);
                let w = self.filter.evaluate(off) * self.inv_integral;
                if w == 0.0 {
                    continue;
                }
                let i = self.index(x, y);
                atomic_add_f32_pair(&self.rgb[i], w * l[0], w * l[1]);
                atomic_add_f32_pair(&self.rgb[i + 1], w * l[2], 0.0);
            }
        }
    }

    /// The splats so far times `scale`, row-major over the bounds, three values per pixel.
    pub fn snapshot(&self, scale: f32) -> Vec<f32> {
        self.rgb
            .chunks_exact(2)
            .flat_map(|px| {
                let [rg, b] = [0, 1].map(|k| px[k].load(Ordering::Relaxed));
                [rg as u32, (rg >> 32) as u32, b as u32].map(|v| f32::from_bits(v) * scale)
            })
            .collect()
    }
}

/// Adds `v0` and `v1` to the two f32 stored in `a` (low and high half), in one
/// compare-and-swap loop.
#[inline]
pub(crate) fn atomic_add_f32_pair(a: &AtomicU64, v0: f32, v1: f32) {
    let add = |cur: u64| {
        let lo = f32::from_bits(cur as u32) + v0;
        let hi = f32::from_bits((cur >> 32) as u32) + v1;
        Some(u64::from(lo.to_bits()) | (u64::from(hi.to_bits()) << 32))
    };
    // The closure never declines, so the update always succeeds.
    let _ = a.fetch_update(Ordering::Relaxed, Ordering::Relaxed, add);
}

/// Radiance as the film's sensor records it: pbrt-v4's imaging ratio, then its white
/// balance.
#[inline]
pub fn sensor_rgb(scene: &Scene, l: Rgb) -> Rgb {
    let l = l * scene.film.imaging_ratio;
    match &scene.film.white_balance {
        None => l,
        Some(m) => {
            let row = |r: &[f32; 3]| r[0] * l.r + r[1] * l.g + r[2] * l.b;
            Rgb::new(row(&m[0]), row(&m[1]), row(&m[2]))
        }
    }
}

/// Renders sample indices [s0, s1) of every pixel in `tile`; returns the number of
/// non-finite samples discarded.
fn render_tile(
    t: &mut Tracer,
    integrator: &Integrator,
    tile: &mut Tile,
    s0: u32,
    s1: u32,
    wavefront: Option<&crate::integrator::PathIntegrator>,
    max_cv: f32,
) -> u64 {
    if let Some(p) = wavefront {
        return crate::integrator::wavefront::render_tile(p, t, tile, s0, s1, max_cv);
    }
    let scene = t.scene;
    let mut sampler = scene.sampler.clone();
    let mut bad = 0;
    let b = tile.bounds;
    for y in b.y0..b.y1 {
        for x in b.x0..b.x1 {
            for s in s0..s1 {
                let pixel = IVec2::new(x, y);
                let (ray, weight) = start_sample(scene, &mut sampler, pixel, s);
                let l = integrator.li(t, &ray, &mut sampler);
                if !add_sample(scene, tile, pixel, l, weight, max_cv) {
                    bad += 1;
                }
            }
        }
    }
    bad
}

/// Starts pixel sample `s` of `pixel`: the sampler set to it, and the camera ray through
/// the point the filter chose, with that point's filter weight.
#[inline]
pub(crate) fn start_sample(
    scene: &Scene,
    sampler: &mut crate::sampler::Sampler,
    pixel: IVec2,
    s: u32,
) -> (crate::geometry::Ray, f32) {
    let mut ray = crate::geometry::Ray::PLACEHOLDER;
    let weight = start_sample_into(scene, sampler, pixel, s, &mut ray);
    (ray, weight)
}

/// [`start_sample`] with the camera ray written into `ray`, and the weight returned: the
/// wavefront's paths take their rays in place, where a returned ray was copied by wider
/// loads than the stores that wrote it, which cannot forward from them.
#[inline]
pub(crate) fn start_sample_into(
    scene: &Scene,
    sampler: &mut crate::sampler::Sampler,
    pixel: IVec2,
    s: u32,
    ray: &mut crate::geometry::Ray,
) -> f32 {
    let (cs, weight) = camera_sample(scene, sampler, pixel, s);
    *ray = scene.camera.generate_ray(&cs);
    weight
}

/// The first part of [`start_sample_into`]: the sampler set to pixel sample `s` of `pixel`,
/// and the camera sample it draws, with the filter weight of its film point. The wavefront
/// loop makes the rays of its pinhole cameras eight at a time from these
/// ([`crate::camera::perspective_x8`]).
#[inline(always)]
pub(crate) fn camera_sample(
    scene: &Scene,
    sampler: &mut crate::sampler::Sampler,
    pixel: IVec2,
    s: u32,
) -> (CameraSample, f32) {
    sampler.start_pixel_sample(pixel, s, 0);
    let fs = scene.filter.sample(sampler.get_pixel_2d());
    let cs = CameraSample {
        p_film: pixel.as_vec2() + Vec2::splat(0.5) + fs.p,
        time: sampler.get_1d(),
        p_lens: sampler.get_2d(),
    };
    (cs, fs.weight)
}

/// Adds a pixel sample's radiance to the tile; false (and nothing added) when it is not
/// finite.
#[inline]
pub(crate) fn add_sample(
    scene: &Scene,
    tile: &mut Tile,
    pixel: IVec2,
    l: Rgb,
    weight: f32,
    max_cv: f32,
) -> bool {
    if !l.is_finite() {
        return false;
    }
    // pbrt-v4 RGBFilm: sensor RGB (imaging ratio applied) is clamped, then added.
    let l = sensor_rgb(scene, l);
    tile.pixel_mut(pixel.x, pixel.y)
        .add(clamp_max_component(l, max_cv), weight);
    true
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pass_schedule_covers_every_sample_once() {
        for spp in [1, 2, 3, 16, 17, 100, 1000] {
            let p = pass_schedule(spp);
            assert_eq!(p[0].0, 0);
            assert_eq!(p.last().unwrap().1, spp);
            for w in p.windows(2) {
                assert_eq!(w[0].1, w[1].0);
            }
        }
        assert_eq!(pass_schedule(8), vec![(0, 1), (1, 2), (2, 4), (4, 8)]);
    }
}
