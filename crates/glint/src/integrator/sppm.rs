//! Stochastic progressive photon mapping (Hachisuka & Jensen 2009, "Stochastic Progressive
//! Photon Mapping"; pbrt-v4 `SPPMIntegrator`, whose passes, radius update and light
//! transport it follows).
//!
//! Each iteration traces one camera path per pixel through specular surfaces to its first
//! diffuse (or, at the last vertex, glossy) surface, the pixel's *visible point*, adding
//! emission and direct lighting on the way; then shoots photons from the lights and adds
//! each photon that lands within a visible point's radius to that point. Per pixel the
//! radius shrinks as photons arrive (α = 2/3), so the estimate is consistent:
//!
//!   L = Ld / iterations + τ / (N_photons · π r²)
//!
//! This is what renders caustics seen through specular surfaces (light → water → floor →
//! water → eye) that no path tracer samples. Photon deposits are summed with atomic
//! adds in arrival order, so the last bits of an image vary between runs.

use super::{sample_ld, EmissionMis, RayCounters, Tracer, NO_RECEIVER};
use crate::camera::CameraSample;
use crate::film::Film;
use crate::geometry::{Aabb, Ray};
use crate::light::{LightSampleContext, LightSampler, SceneSphere};
use crate::material::{Bsdf, TransportMode};
use crate::math::{Rgb, PI};
use crate::prefetch::prefetch_line;
use crate::render::{atomic_add_f32_pair, sensor_rgb, Callbacks, RenderOptions, RenderStats};
use crate::sampler::lowdiscrepancy::{mix_bits, DigitPermutationTable, PRIME_TABLE_SIZE};
use crate::scene::Scene;
use glam::{IVec2, IVec3, Vec2, Vec3};
use rayon::prelude::*;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Mutex;
use std::time::Instant;

#[derive(Clone, Debug)]
pub struct SppmIntegrator {
    /// "maxdepth" 5: camera path vertices before the visible point, and photon bounces.
    pub max_depth: u32,
    /// "photonsperiteration" −1: photons per iteration, ≤ 0 meaning one per pixel.
    pub photons_per_iteration: i64,
    /// "radius" 1: the initial search radius, in world units.
    pub initial_radius: f32,
    /// "seed": the photons' Halton digit permutations.
    pub seed: u32,
}

/// Where a pixel's camera path ended this iteration.
#[derive(Clone, Copy, Debug)]
struct VisiblePoint {
    p: Vec3,
    wo: Vec3,
    bsdf: Bsdf,
    /// Camera path throughput up to the point.
    beta: Rgb,
}

/// A pixel's state across iterations (pbrt-v4 `SPPMPixel`).
#[derive(Clone, Copy, Debug)]
struct PixelState {
    /// Emission and direct lighting summed over iterations.
    ld: [f64; 3],
    /// Accumulated flux, scaled as the radius shrinks.
    tau: Rgb,
    /// Photons accumulated (fractional: α of each iteration's count is kept).
    n: f32,
    radius: f32,
}

/// The three channels of Φ and the photon count M of every pixel for one iteration, in two
/// 64-bit words per pixel, (r | g) and (b | M), so a deposit is two compare-and-swaps.
struct Deposits {
    words: Vec<[AtomicU64; 2]>,
}

impl Deposits {
    fn new(n: usize) -> Deposits {
        Deposits {
            words: (0..n)
                .map(|_| [AtomicU64::new(0), AtomicU64::new(0)])
                .collect(),
        }
    }

    #[inline]
    fn add(&self, i: usize, v: Rgb) {
        let [rg, bm] = &self.words[i];
        atomic_add_f32_pair(rg, v.r, v.g);
        let add = |cur: u64| {
            let b = f32::from_bits(cur as u32) + v.b;
            Some(u64::from(b.to_bits()) | ((cur >> 32) + 1) << 32)
        };
        // The closure never declines, so the update always succeeds.
        let _ = bm.fetch_update(Ordering::Relaxed, Ordering::Relaxed, add);
    }

    /// Φ and M of pixel `i`, reset to zero for the next iteration.
    fn take(&self, i: usize) -> (Rgb, u32) {
        let [rg, bm] = self.words[i]
            .each_ref()
            .map(|w| w.swap(0, Ordering::Relaxed));
        let f = |bits: u64| f32::from_bits(bits as u32);
        (Rgb::new(f(rg), f(rg >> 32), f(bm)), (bm >> 32) as u32)
    }
}

/// Grid candidates filtered at a time before their contributions are added.
const REACH_CHUNK: usize = 16;

/// Starts loading pixel `i`'s visible point (all its cache lines) and deposit words.
#[inline]
fn prefetch_pixel(vps: &[Option<VisiblePoint>], deposits: &Deposits, i: usize) {
    let vp: *const i8 = (&vps[i] as *const Option<VisiblePoint>).cast();
    let lines = std::mem::size_of::<Option<VisiblePoint>>().div_ceil(64);
    for l in 0..lines {
        prefetch_line(vp.wrapping_add(64 * l));
    }
    prefetch_line((&deposits.words[i] as *const [AtomicU64; 2]).cast());
}

/// A uniform grid over the visible points, hashed into buckets stored compactly: the
/// points whose radius overlaps the cells of bucket b are `items[start[b]..start[b + 1]]`,
/// each with its position and squared radius so the distance test reads only the list
/// (the visible point itself, with its BSDF, is fetched for hits only). One grid is rebuilt
/// in place every iteration, so its buffers are allocated (and their pages faulted in) once.
#[derive(Default)]
struct VisibleGrid {
    bounds: Aabb,
    res: IVec3,
    start: Vec<u32>,
    items: Vec<GridItem>,
}

#[derive(Clone, Copy, Debug)]
struct GridItem {
    p: Vec3,
    r2: f32,
    pixel: u32,
}

/// The grid's items as the threads of [`VisibleGrid::rebuild`] write them: each its own slots.
#[derive(Clone, Copy)]
struct ItemsPtr(*mut GridItem);

impl ItemsPtr {
    /// # Safety
    /// Slot `i` must lie in the items, and no other thread may touch it meanwhile.
    unsafe fn write(self, i: usize, item: GridItem) {
        // SAFETY: the caller's contract.
        unsafe { self.0.add(i).write(item) }
    }
}

// SAFETY: only used for writes to slots that one thread owns (see `VisibleGrid::rebuild`).
unsafe impl Send for ItemsPtr {}
// SAFETY: as above.
unsafe impl Sync for ItemsPtr {}

impl VisibleGrid {
    /// pbrt-v4's grid: the cell size about the largest radius, so a point's sphere covers
    /// at most 3 cells per axis. Returns false when there is no point to find.
    ///
    /// A counting sort without an intermediate list of (bucket, point) pairs: the points'
    /// buckets are counted, then recomputed to place each point, which costs less than
    /// writing and rereading the pairs (about 19 per point); both passes in parallel. The
    /// order of a bucket's items does not matter: a photon adds to each point it finds once,
    /// and a point's sum runs in photon order.
    fn rebuild(&mut self, vps: &[Option<VisiblePoint>], state: &[PixelState]) -> bool {
        let mut bounds = Aabb::EMPTY;
        let mut max_r = 0.0f32;
        for (vp, s) in vps.iter().zip(state) {
            if let Some(vp) = vp {
                let r = Vec3::splat(s.radius);
                bounds = bounds.union(&Aabb::new(vp.p - r, vp.p + r));
                max_r = max_r.max(s.radius);
            }
        }
        if bounds.is_empty() || max_r <= 0.0 {
            return false;
        }
        let diag = bounds.diagonal();
        let max_diag = diag.max_element();
        // Capped so that the cell indices and their products stay far from overflow.
        let base = (max_diag / max_r).clamp(1.0, (1 << 20) as f32) as i32;
        self.res = IVec3::new(
            ((base as f32 * diag.x / max_diag) as i32).max(1),
            ((base as f32 * diag.y / max_diag) as i32).max(1),
            ((base as f32 * diag.z / max_diag) as i32).max(1),
        );
        self.bounds = bounds;
        let n_buckets = vps.len().max(1);
        // A counting sort in parallel: each thread's share of the pixels counts its points per
        // bucket, the counts become each share's first slot per bucket, and each share then
        // places its points. A bucket's items come out in pixel order, as sequentially.
        let shares = rayon::current_num_threads().clamp(1, vps.len().max(1));
        let share_len = vps.len().div_ceil(shares);
        let share = |k: usize| k * share_len..vps.len().min((k + 1) * share_len);
        let mut slots: Vec<Vec<u32>> = (0..shares)
            .into_par_iter()
            .map(|k| {
                let mut count = vec![0u32; n_buckets];
                let mut buf = Vec::new();
                for i in share(k) {
                    if let Some(vp) = &vps[i] {
                        for &b in self.point_buckets(vp.p, state[i].radius, n_buckets, &mut buf) {
                            count[b as usize] += 1;
                        }
                    }
                }
                count
            })
            .collect();
        self.start.clear();
        self.start.reserve(n_buckets + 1);
        self.start.push(0);
        let mut total = 0u32;
        for b in 0..n_buckets {
            for share in slots.iter_mut() {
                let n = share[b];
                share[b] = total;
                total += n;
            }
            self.start.push(total);
        }

        // Every slot is written below, so stale items from the last iteration are harmless.
        let empty = GridItem {
            p: Vec3::ZERO,
            r2: -1.0,
            pixel: 0,
        };
        let mut items = std::mem::take(&mut self.items);
        items.resize(total as usize, empty);
        let dst = ItemsPtr(items.as_mut_ptr());
        slots.into_par_iter().enumerate().for_each(|(k, mut next)| {
            let mut buf = Vec::new();
            for i in share(k) {
                if let Some(vp) = &vps[i] {
                    let r = state[i].radius;
                    let item = GridItem {
                        p: vp.p,
                        r2: r * r,
                        pixel: i as u32,
                    };
                    for &b in self.point_buckets(vp.p, r, n_buckets, &mut buf) {
                        let slot = &mut next[b as usize];
                        // SAFETY: share k's slots for bucket b are the `count` ones from its
                        // first, below `total` (the length of `items`), and no other share's;
                        // each is written once, as the share recounts the same buckets.
                        unsafe { dst.write(*slot as usize, item) };
                        *slot += 1;
                    }
                }
            }
        });
        // Read at random by every photon: see `memory.rs` (after the first iteration the
        // pages are huge already and the advice costs nothing).
        crate::memory::back_with_huge_pages(&items);
        self.items = items;
        true
    }

    /// The buckets of the cells that the sphere of radius `r` about `p` overlaps, sorted,
    /// each once even when two of its cells hash to the same bucket (a photon would
    /// otherwise count twice there); `buf` is scratch space.
    #[inline]
    fn point_buckets<'a>(
        &self,
        p: Vec3,
        r: f32,
        n_buckets: usize,
        buf: &'a mut Vec<u32>,
    ) -> &'a [u32] {
        buf.clear();
        let (lo, _) = self.cell(p - Vec3::splat(r));
        let (hi, _) = self.cell(p + Vec3::splat(r));
        for z in lo.z..=hi.z {
            for y in lo.y..=hi.y {
                for x in lo.x..=hi.x {
                    buf.push(bucket(IVec3::new(x, y, z), n_buckets));
                }
            }
        }
        buf.sort_unstable();
        buf.dedup();
        buf
    }

    /// pbrt-v4 `ToGrid`: the cell of `p`, clamped into the grid, and whether `p` was inside.
    #[inline]
    fn cell(&self, p: Vec3) -> (IVec3, bool) {
        let o = self.bounds.offset(p);
        let mut c = [0i32; 3];
        let mut inside = true;
        for a in 0..3 {
            let v = (self.res[a] as f32 * o[a]).floor();
            let v = if v.is_nan() { -1.0 } else { v };
            inside &= v >= 0.0 && v < self.res[a] as f32;
            c[a] = v.clamp(0.0, (self.res[a] - 1) as f32) as i32;
        }
        (IVec3::from_array(c), inside)
    }

    /// The visible points that may lie within their radius of `p`.
    #[inline]
    fn candidates(&self, p: Vec3) -> &[GridItem] {
        let (c, inside) = self.cell(p);
        if !inside {
            return &[];
        }
        let b = bucket(c, self.start.len() - 1) as usize;
        &self.items[self.start[b] as usize..self.start[b + 1] as usize]
    }
}

#[inline]
fn bucket(c: IVec3, n: usize) -> u32 {
    let key = (c.x as u32 as u64) | ((c.y as u32 as u64) << 21) | ((c.z as u32 as u64) << 42);
    (mix_bits(key) % n as u64) as u32
}

/// The photons' sample values: pbrt-v4's scrambled Halton sequence (random digit
/// permutations seeded by "seed"), index = iteration · photons + photon, with the
/// permutations tabulated for the dimensions a photon path can use. Beyond those (never
/// for the depths of real scenes) values come from a hash.
struct PhotonSequence {
    dims: Vec<DigitPermutationTable>,
    seed: u64,
}

impl PhotonSequence {
    fn new(n_dims: usize, seed: u32) -> PhotonSequence {
        PhotonSequence {
            dims: (0..n_dims.min(PRIME_TABLE_SIZE))
                .map(|d| DigitPermutationTable::new(d, seed))
                .collect(),
            seed: seed as u64,
        }
    }

    /// pbrt-v4 `ScrambledRadicalInverse(dim, index, perm)`.
    #[inline]
    fn sample(&self, dim: usize, a: u64) -> f32 {
        let Some(d) = self.dims.get(dim) else {
            let h = mix_bits(a ^ mix_bits((dim as u64) << 32 ^ self.seed));
            return (h >> 40) as f32 / (1u64 << 24) as f32;
        };
        d.radical_inverse(a)
    }
}

/// One photon's stream of sample values.
struct PhotonSampler<'a> {
    seq: &'a PhotonSequence,
    index: u64,
    dim: usize,
}

impl PhotonSampler<'_> {
    #[inline]
    fn get_1d(&mut self) -> f32 {
        let u = self.seq.sample(self.dim, self.index);
        self.dim += 1;
        u
    }
    #[inline]
    fn get_2d(&mut self) -> Vec2 {
        Vec2::new(self.get_1d(), self.get_1d())
    }
}

/// Interface crossings (surfaces without a BSDF) one path may skip before it is dropped.
const MAX_SKIPS: u32 = 256;

impl SppmIntegrator {
    /// Renders `scene` (its sampler's samples per pixel are the iterations). The film
    /// holds each pixel's estimate once; `on_pass` sees it after iterations 1, 2, 4, …, 64,
    /// then every 64th, and the last (pbrt-v4 writes its image then).
    pub fn render(
        &self,
        scene: &Scene,
        opts: &RenderOptions,
        cancel: &AtomicBool,
        cb: Callbacks,
    ) -> (Film, RenderStats) {
        let start_time = Instant::now();
        let full = (
            scene.film.x_resolution.max(1),
            scene.film.y_resolution.max(1),
        );
        let bounds = Film::pixel_bounds(full, scene.film.crop_window, scene.film.pixel_bounds);
        let (w, h) = (
            bounds.width().max(0) as usize,
            bounds.height().max(0) as usize,
        );
        let n_pixels = w * h;
        let iterations = scene.sampler.samples_per_pixel();
        let photons = if self.photons_per_iteration > 0 {
            self.photons_per_iteration as u64
        } else {
            n_pixels as u64
        };
        let mut state = vec![
            PixelState {
                ld: [0.0; 3],
                tau: Rgb::BLACK,
                n: 0.0,
                radius: self.initial_radius,
            };
            n_pixels
        ];
        let mut vps: Vec<Option<VisiblePoint>> = vec![None; n_pixels];
        let deposits = Deposits::new(n_pixels);
        // Both are read at random by the photons: see `memory.rs`.
        crate::memory::back_with_huge_pages(&vps);
        crate::memory::back_with_huge_pages(&deposits.words);
        let mut grid = VisibleGrid::default();
        // pbrt-v4 shoots photons from lights chosen by power.
        let (center, radius) = if scene.bounds.is_empty() {
            (Vec3::ZERO, 1.0)
        } else {
            scene.bounds.bounding_sphere()
        };
        let sphere = SceneSphere { center, radius };
        let powers: Vec<f32> = scene
            .lights
            .iter()
            .map(|l| l.phi(&scene.shapes, radius).average())
            .collect();
        let shoot = LightSampler::power(&powers);
        let seq = PhotonSequence::new(5 + 4 * self.max_depth as usize, self.seed);

        let counters = Mutex::new(RayCounters::default());
        let nonfinite = AtomicU64::new(0);
        let mut stats = RenderStats::default();
        let total = n_pixels as u64 * iterations as u64;
        let mut rays_so_far = 0u64;

        for iter in 0..iterations {
            if cancel.load(Ordering::Relaxed) {
                stats.cancelled = true;
                break;
            }
            let sample_index = opts.first_sample + iter;
            // 1. Camera paths to the visible points.
            state
                .par_chunks_mut(w.max(1))
                .zip(vps.par_chunks_mut(w.max(1)))
                .enumerate()
                .for_each(|(row, (st, vp))| {
                    let mut t = Tracer::new(scene, opts.collect_stats);
                    let mut sampler = scene.sampler.clone();
                    let y = bounds.y0 + row as i32;
                    let mut bad = 0;
                    for (i, (s, v)) in st.iter_mut().zip(vp.iter_mut()).enumerate() {
                        let p = IVec2::new(bounds.x0 + i as i32, y);
                        sampler.start_pixel_sample(p, sample_index, 0);
                        let ray = self.camera_ray(scene, p, &mut sampler);
                        t.counters.camera_rays += 1;
                        let (l, point) = self.camera_path(&mut t, ray, &mut sampler);
                        if l.is_finite() {
                            let l = sensor_rgb(scene, l);
                            for c in 0..3 {
                                s.ld[c] += l[c] as f64;
                            }
                        } else {
                            bad += 1;
                        }
                        *v = point;
                    }
                    nonfinite.fetch_add(bad, Ordering::Relaxed);
                    counters.lock().unwrap().add(&t.counters);
                });
            if cancel.load(Ordering::Relaxed) {
                stats.cancelled = true;
                break;
            }

            // 2. The grid over them, and 3. photons.
            if grid.rebuild(&vps, &state) {
                const CHUNK: u64 = 4096;
                (0..photons.div_ceil(CHUNK)).into_par_iter().for_each(|c| {
                    if cancel.load(Ordering::Relaxed) {
                        return;
                    }
                    let mut t = Tracer::new(scene, opts.collect_stats);
                    let mut bad = 0;
                    for k in c * CHUNK..((c + 1) * CHUNK).min(photons) {
                        let mut u = PhotonSampler {
                            seq: &seq,
                            index: iter as u64 * photons + k,
                            dim: 0,
                        };
                        bad += self
                            .trace_photon(&mut t, &mut u, &shoot, &sphere, &grid, &vps, &deposits);
                    }
                    nonfinite.fetch_add(bad, Ordering::Relaxed);
                    counters.lock().unwrap().add(&t.counters);
                });
            }
            if cancel.load(Ordering::Relaxed) {
                stats.cancelled = true;
                break;
            }

            // 4. Radius and flux updates (pbrt-v4, Hachisuka & Jensen eq. 6-7, α = 2/3).
            state
                .par_iter_mut()
                .zip(vps.par_iter_mut())
                .enumerate()
                .for_each(|(i, (s, vp))| {
                    let (phi, m) = deposits.take(i);
                    if m > 0 {
                        let gamma = 2.0 / 3.0;
                        let n_new = s.n + gamma * m as f32;
                        let r_new = s.radius * (n_new / (s.n + m as f32)).sqrt();
                        s.tau = (s.tau + phi) * ((r_new * r_new) / (s.radius * s.radius));
                        s.n = n_new;
                        s.radius = r_new;
                    }
                    *vp = None;
                });

            let done_iters = iter + 1;
            stats.spp_done = done_iters;
            let r = counters.lock().unwrap().total_rays();
            rays_so_far = rays_so_far.max(r);
            (cb.on_progress)(n_pixels as u64 * done_iters as u64, total, rays_so_far);
            let write = done_iters == iterations
                || (done_iters <= 64 && done_iters.is_power_of_two())
                || done_iters % 64 == 0;
            if write {
                let film = self.film(scene, full, bounds, opts, &state, done_iters, photons);
                (cb.on_pass)(&film, done_iters);
            }
        }
        let film = self.film(scene, full, bounds, opts, &state, stats.spp_done, photons);
        stats.counters = *counters.lock().unwrap();
        stats.nonfinite_samples = nonfinite.load(Ordering::Relaxed);
        stats.pixel_samples = n_pixels as u64 * stats.spp_done as u64;
        stats.elapsed = start_time.elapsed();
        (film, stats)
    }

    /// The image after `iters` iterations: Ld / iters + τ / (N_p π r²), with the sensor
    /// applied to τ (Ld was converted as it was added).
    #[allow(clippy::too_many_arguments)]
    fn film(
        &self,
        scene: &Scene,
        full: (u32, u32),
        bounds: crate::film::Bounds,
        opts: &RenderOptions,
        state: &[PixelState],
        iters: u32,
        photons: u64,
    ) -> Film {
        let mut film = Film::new(full, bounds, opts.tile_size, f32::INFINITY);
        if iters == 0 {
            return film;
        }
        let w = bounds.width();
        let np = iters as f64 * photons as f64;
        film.tiles.par_iter_mut().for_each(|tile| {
            let b = tile.bounds;
            for y in b.y0..b.y1 {
                for x in b.x0..b.x1 {
                    let s = &state[((y - bounds.y0) * w + (x - bounds.x0)) as usize];
                    let k = 1.0 / (np * PI as f64 * (s.radius as f64).powi(2));
                    let tau = sensor_rgb(scene, s.tau);
                    let l = Rgb::new(
                        (s.ld[0] / iters as f64 + tau.r as f64 * k) as f32,
                        (s.ld[1] / iters as f64 + tau.g as f64 * k) as f32,
                        (s.ld[2] / iters as f64 + tau.b as f64 * k) as f32,
                    );
                    tile.pixel_mut(x, y).add(l, 1.0);
                }
            }
        });
        film
    }

    /// The camera pass alone for one camera ray: the emission and direct lighting its path
    /// gathers up to its visible point, without the photons that light the point.
    pub fn li(&self, t: &mut Tracer, ray: &Ray, sampler: &mut crate::sampler::Sampler) -> Rgb {
        self.camera_path(t, *ray, sampler).0
    }

    /// The camera ray of pixel `p` (pbrt-v4 `GetCameraSample`: the filter importance
    /// sampled, so the film needs no weights).
    fn camera_ray(&self, scene: &Scene, p: IVec2, sampler: &mut crate::sampler::Sampler) -> Ray {
        let fs = scene.filter.sample(sampler.get_pixel_2d());
        let cs = CameraSample {
            p_film: Vec2::new(p.x as f32 + 0.5, p.y as f32 + 0.5) + fs.p,
            time: sampler.get_1d(),
            p_lens: sampler.get_2d(),
        };
        scene.camera.generate_ray(&cs)
    }

    /// Follows a camera ray to its visible point (pbrt-v4's camera pass): returns the
    /// emission and direct lighting gathered on the way, and the point.
    fn camera_path(
        &self,
        t: &mut Tracer,
        mut ray: Ray,
        sampler: &mut crate::sampler::Sampler,
    ) -> (Rgb, Option<VisiblePoint>) {
        let scene = t.scene;
        let mut l = Rgb::BLACK;
        let mut beta = Rgb::WHITE;
        let mut eta_scale = 1.0f32;
        let mut specular_bounce = true;
        let mut bsdf_pdf = 0.0f32;
        let mut prev_ctx: Option<LightSampleContext> = None;
        let mut vp = None;
        let mut depth = 0u32;
        let mut skips = 0u32;
        loop {
            let mis = EmissionMis {
                unweighted: specular_bounce,
                prev: prev_ctx.as_ref(),
                prev_pdf: bsdf_pdf,
            };
            let Some(mut si) = t.intersect(&ray, f32::INFINITY) else {
                l += beta * mis.escaped(scene, &ray);
                break;
            };
            let m = scene.material_at(&si);
            let Some(bsdf) = m.bsdf(&mut si) else {
                skips += 1;
                if skips > MAX_SKIPS {
                    break;
                }
                ray = si.spawn_ray(ray.d);
                continue;
            };
            l += beta * mis.area(scene, &ray, &si);
            // After the visible point the path goes one vertex further only for the
            // emission that completes its direct lighting's MIS.
            if depth == self.max_depth || vp.is_some() {
                break;
            }
            depth += 1;
            if !bsdf.bxdf.is_specular() {
                l += beta * sample_ld(t, &si, &bsdf, sampler);
            }
            let flags = bsdf.flags();
            if flags.is_diffuse() || (flags.is_glossy() && depth == self.max_depth) {
                vp = Some(VisiblePoint {
                    p: si.p,
                    wo: si.wo,
                    bsdf,
                    beta,
                });
            }
            let uc = sampler.get_1d();
            let u = sampler.get_2d();
            let Some(bs) = bsdf.sample_f(si.wo, uc, u, TransportMode::Radiance) else {
                break;
            };
            specular_bounce = bs.kind.is_specular();
            if bs.kind.is_transmission() {
                eta_scale *= bs.eta * bs.eta;
            }
            beta *= bs.f * bs.wi.dot(si.ns).abs() / bs.pdf;
            bsdf_pdf = if bs.pdf_is_proportional {
                bsdf.pdf(si.wo, bs.wi)
            } else {
                bs.pdf
            };
            let rr = (beta * eta_scale).max_component();
            if rr < 1.0 {
                let q = (1.0 - rr).max(0.05);
                if sampler.get_1d() < q {
                    break;
                }
                beta /= 1.0 - q;
            }
            if beta.is_black() {
                break;
            }
            prev_ctx = Some(LightSampleContext::from_interaction(&si));
            t.counters.indirect_rays += 1;
            ray = si.spawn_ray(bs.wi);
        }
        (l, vp)
    }

    /// Shoots one photon and adds it to the visible points it lands near, from its second
    /// surface on (the first is direct lighting, which the camera pass estimates). Returns
    /// the number of non-finite contributions dropped.
    #[allow(clippy::too_many_arguments)]
    fn trace_photon(
        &self,
        t: &mut Tracer,
        u: &mut PhotonSampler,
        shoot: &LightSampler,
        sphere: &SceneSphere,
        grid: &VisibleGrid,
        vps: &[Option<VisiblePoint>],
        deposits: &Deposits,
    ) -> u64 {
        let scene = t.scene;
        let Some((li, p_light)) = shoot.sample(&NO_RECEIVER, u.get_1d()) else {
            return 0;
        };
        let u0 = u.get_2d();
        let u1 = u.get_2d();
        let _time = u.get_1d();
        let Some(les) = scene.lights[li as usize].sample_le(u0, u1, &scene.shapes, sphere) else {
            return 0;
        };
        let mut beta = les.flux(p_light);
        if !beta.is_finite() || beta.is_black() {
            return u64::from(!beta.is_finite());
        }
        let mut ray: Ray = les.ray;
        let mut bad = 0;
        let mut depth = 0;
        let mut skips = 0;
        while depth < self.max_depth {
            t.counters.indirect_rays += 1;
            let Some(mut si) = t.intersect(&ray, f32::INFINITY) else {
                break;
            };
            if depth > 0 {
                let wi = -ray.d;
                // In chunks: first the points in reach, whose visible point and deposit
                // are fetched ahead (each a cache miss at a random pixel), then their
                // contributions, so the misses overlap instead of queueing behind the
                // BSDF evaluations.
                for chunk in grid.candidates(si.p).chunks(REACH_CHUNK) {
                    let mut reached = [0u32; REACH_CHUNK];
                    let mut n = 0;
                    for item in chunk {
                        if item.p.distance_squared(si.p) <= item.r2 {
                            reached[n] = item.pixel;
                            n += 1;
                            prefetch_pixel(vps, deposits, item.pixel as usize);
                        }
                    }
                    for &i in &reached[..n] {
                        let i = i as usize;
                        let Some(vp) = &vps[i] else { continue };
                        let phi = vp.beta * beta * vp.bsdf.f(vp.wo, wi, TransportMode::Radiance);
                        if !phi.is_finite() {
                            bad += 1;
                            continue;
                        }
                        deposits.add(i, phi);
                    }
                }
            }
            let m = scene.material_at(&si);
            let Some(bsdf) = m.bsdf(&mut si) else {
                skips += 1;
                if skips > MAX_SKIPS {
                    break;
                }
                ray = si.spawn_ray(ray.d);
                continue;
            };
            let uc = u.get_1d();
            let u2 = u.get_2d();
            let Some(bs) = bsdf.sample_f(si.wo, uc, u2, TransportMode::Importance) else {
                break;
            };
            let b_new = beta * bs.f * bs.wi.dot(si.ns).abs() / bs.pdf;
            // Russian roulette by the throughput's change (pbrt-v4).
            let q = (1.0 - b_new.max_component() / beta.max_component()).max(0.0);
            if u.get_1d() < q {
                break;
            }
            beta = b_new / (1.0 - q);
            if !beta.is_finite() || beta.is_black() {
                bad += u64::from(!beta.is_finite());
                break;
            }
            ray = si.spawn_ray(bs.wi);
            depth += 1;
        }
        bad
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::material::bsdf::diffuse::DiffuseBxdf;
    use crate::material::Bxdf;
    use crate::math::rng::XorShift64Star;

    /// Every visible point within its radius of a query point is among the grid's
    /// candidates there exactly once, and every candidate is a point of the grid with its
    /// own position and radius: the brute-force search is the oracle.
    #[test]
    fn grid_candidates_hold_each_point_in_reach_once() {
        let mut rng = XorShift64Star(7);
        let mut r = || rng.next_f32();
        let bsdf = Bsdf::new(
            Vec3::Z,
            Vec3::X,
            Vec3::Z,
            Bxdf::Diffuse(DiffuseBxdf { r: Rgb::splat(0.5) }),
        );
        // Clustered and sparse points, some pixels without one, radii from 0.002 to 0.1.
        let n = 3000;
        let mut vps = Vec::with_capacity(n);
        let mut state = Vec::with_capacity(n);
        for i in 0..n {
            let p = if i % 2 == 0 {
                Vec3::new(r(), r(), r()) * 0.2
            } else {
                Vec3::new(r(), r(), r()) * 2.0 - 1.0
            };
            vps.push((i % 7 != 3).then_some(VisiblePoint {
                p,
                wo: Vec3::Z,
                bsdf,
                beta: Rgb::splat(1.0),
            }));
            state.push(PixelState {
                ld: [0.0; 3],
                tau: Rgb::BLACK,
                n: 0.0,
                radius: 0.002 + 0.098 * r() * r(),
            });
        }
        let mut grid = VisibleGrid::default();
        // Rebuilt twice, the second time with smaller radii, as iterations do.
        for pass in 0..2 {
            if pass == 1 {
                for s in &mut state {
                    s.radius *= 0.5;
                }
            }
            assert!(grid.rebuild(&vps, &state));
            let mut found = 0;
            for _ in 0..4000 {
                let q = if r() < 0.5 {
                    Vec3::new(r(), r(), r()) * 0.2
                } else {
                    Vec3::new(r(), r(), r()) * 2.0 - 1.0
                };
                let mut got: Vec<u32> = grid
                    .candidates(q)
                    .iter()
                    .inspect(|it| {
                        let i = it.pixel as usize;
                        let vp = vps[i].as_ref().expect("candidate without a visible point");
                        assert_eq!(it.p, vp.p);
                        assert_eq!(it.r2, state[i].radius * state[i].radius);
                    })
                    .filter(|it| it.p.distance_squared(q) <= it.r2)
                    .map(|it| it.pixel)
                    .collect();
                got.sort_unstable();
                let want: Vec<u32> = (0..n)
                    .filter(|&i| {
                        vps[i].as_ref().is_some_and(|vp| {
                            vp.p.distance_squared(q) <= state[i].radius * state[i].radius
                        })
                    })
                    .map(|i| i as u32)
                    .collect();
                assert_eq!(got, want, "query {q}");
                found += want.len();
            }
            // The queries must actually reach points for the comparison to mean anything.
            assert!(found > 1000, "only {found} points in reach");
        }
    }
}
