//! The path integrator run as a wavefront: many paths in flight per thread, advanced
//! together one stage at a time (find every path's next vertex, shade them all, take all
//! their light samples, make their next rays, trace their shadow rays), instead of one
//! path from camera to end before the next (Laine, Karras and Aila 2013, "Megakernels
//! considered harmful"; pbrt-v4's GPU integrator and Mitsuba 3's vectorised variants are
//! built this way). Each stage then sees a batch of like work, which is what SIMD kernels
//! need, and that is where this loop gains over the one-path-at-a-time one (benches/README.md
//! has the figures): the triangle hits' interaction records run eight at a time in AVX lanes
//! ([`crate::scene::Scene::intersect_many`]), the light BVH weighs eight receivers at once
//! ([`crate::light::LightSampler::sample_many`]), the spherical-triangle light samples run
//! four at a time ([`crate::light::sample_li_mis_batch`]), the diffuse BSDF samples eight
//! at a time ([`crate::material::bsdf::diffuse_x8`]) and so do the diffuse surfaces' shadow
//! tests (`path_x8.rs`).
//!
//! Every path is exactly [`PathIntegrator::li`]'s: the parts of the same
//! [`PathIntegrator::step`], each path with its own sampler state drawing the same numbers,
//! its shadow ray traced before its next ray. Results are added to the film in pixel and
//! sample order once a chunk of pixel samples is done, as the one-path-at-a-time loop adds
//! them, so the image is bit-identical to that loop's (tested).

use super::path::{
    light_sample_numbers, shadow_test, PathIntegrator, PathState, Shade, ShadowTest,
};
use super::path_x8::{self, ShadowQuery};
use super::Tracer;
use crate::camera::CameraSample;
use crate::film::Tile;
use crate::geometry::{Ray, SurfaceInteraction};
use crate::light::{sample_li_mis_batch, LiRequest, LightSampleContext};
use crate::material::bsdf::diffuse_x8::{self, DiffuseQuery};
use crate::material::bsdf::{Bxdf, TransportMode};
use crate::material::Bsdf;
use crate::math::Rgb;
use crate::render::{add_sample, camera_sample};
use glam::IVec2;

/// Paths in flight per thread: enough for batched stages to fill their SIMD lanes many
/// times over, few enough that the paths' state, hit records and BSDFs stay in the
/// core's L2 cache. On AMD Zen 2, whose streams and light samples run eight lanes at a
/// time, 128 was 2 % faster on cornell-256 than 64 (best of 8 alternated runs: 0.965 →
/// 1.014 M samples per CPU-second; 32: 4 % slower; 256: as 128); on Zen 5 (sixteen-ray
/// streams) 128 and 256 were measured no faster than 64.
pub const PATHS_IN_FLIGHT: usize = 128;

/// Pixel samples whose results are kept until the film takes them in order.
const CHUNK: usize = 16 * PATHS_IN_FLIGHT;

struct Lane {
    path: PathState,
    sampler: crate::sampler::Sampler,
    /// Index of the pixel sample in the chunk.
    job: usize,
    weight: f32,
    shadow: Option<ShadowTest>,
}

/// The shadow tests of the first `n` diffuse light samples `qs` (of slots `slots`), eight
/// at a time in SIMD lanes ([`path_x8::shadow8`]).
fn flush_shadows(
    qs: &[ShadowQuery; path_x8::LANES],
    slots: &[usize; path_x8::LANES],
    n: usize,
    lanes: &mut [Lane],
) {
    #[cfg(target_arch = "x86_64")]
    // SAFETY: queries are only batched where `path_x8::available()`, i.e. with AVX.
    unsafe {
        path_x8::shadow8(qs, n, |k, test| lanes[slots[k]].shadow = test)
    };
    #[cfg(not(target_arch = "x86_64"))]
    let _ = (qs, slots, n, lanes);
}

/// The slots `i` (in order) where `pred(i)`, and how many: each slot's index is written and
/// the count advanced by the predicate's value, so no branch depends on it.
#[inline(always)]
fn slots_where(pred: impl Fn(usize) -> bool) -> ([u8; PATHS_IN_FLIGHT], usize) {
    const _: () = assert!(PATHS_IN_FLIGHT <= 256);
    let mut list = [0u8; PATHS_IN_FLIGHT];
    let mut n = 0;
    for i in 0..PATHS_IN_FLIGHT {
        // n ≤ i: the write stays within the list.
        list[n.min(PATHS_IN_FLIGHT - 1)] = i as u8;
        n += pred(i) as usize;
    }
    (list, n)
}

/// Whether the wavefront loop is faster than one path at a time on `scene`: where some of
/// its light samples run in SIMD lanes (triangle lights without an emission image, on a
/// CPU with AVX). Elsewhere its stages only add overhead: 6 % on `refs/spheres` (a
/// sphere light and an infinite light).
pub fn gains_on(scene: &crate::scene::Scene) -> bool {
    use crate::light::{area::AreaShape, Light};
    crate::light::triangle_lanes::available()
        && scene.lights.iter().any(|l| {
            matches!(l, Light::DiffuseArea(a)
                if matches!(a.shape, AreaShape::Triangle { .. }) && a.image.is_none())
        })
}

/// Renders sample indices [s0, s1) of every pixel in `tile` with `p`, as `render`'s
/// one-path-at-a-time loop does; returns the number of non-finite samples discarded.
pub(crate) fn render_tile(
    p: &PathIntegrator,
    t: &mut Tracer,
    tile: &mut Tile,
    s0: u32,
    s1: u32,
    max_cv: f32,
) -> u64 {
    let scene = t.scene;
    let b = tile.bounds;
    let per_pixel = (s1 - s0) as usize;
    let total = b.area() * per_pixel;
    // Pixel sample `j` of the tile: pixels in row order, each pixel's samples in order.
    let job_at = |j: usize| {
        let (pixel, s) = (j / per_pixel, (j % per_pixel) as u32);
        let w = b.width() as usize;
        (
            IVec2::new(b.x0 + (pixel % w) as i32, b.y0 + (pixel / w) as i32),
            s0 + s,
        )
    };
    // Fixed slots, each with its own sampler, refilled in place as their paths end: moving
    // paths in and out of a list copies them each time, skipping idle slots costs less.
    let mut lanes: Vec<Lane> = (0..PATHS_IN_FLIGHT)
        .map(|_| Lane {
            path: PathState::new(&crate::geometry::Ray::new(glam::Vec3::ZERO, glam::Vec3::Z)),
            sampler: scene.sampler.clone(),
            job: 0,
            weight: 0.0,
            shadow: None,
        })
        .collect();
    let mut active = [false; PATHS_IN_FLIGHT];
    let mut hits: Vec<Option<SurfaceInteraction>> = vec![None; PATHS_IN_FLIGHT];
    // One slot more than the chunk: stage 6 writes every slot's result, the unfinished
    // ones' into the last (see there).
    let mut results = vec![(Rgb::BLACK, 0.0f32); CHUNK.min(total) + 1];
    let scratch = results.len() - 1;
    let mut bsdfs: Vec<Option<Bsdf>> = vec![None; PATHS_IN_FLIGHT];
    let (mut reqs, mut asked, mut samples) = (Vec::new(), Vec::new(), Vec::new());
    // A fixed array, not a `Vec`, whose entries are written in place (see stage 2): the
    // receivers waited in stack slots written by narrow stores, and the copies' wider loads
    // could not forward from them (1 % of cornell-256's time in `perf`).
    let no_receiver = LightSampleContext {
        p: glam::Vec3::ZERO,
        p_error: glam::Vec3::ZERO,
        n: glam::Vec3::ZERO,
    };
    let mut choices = [(0, no_receiver, 0.0); PATHS_IN_FLIGHT];
    let mut n_choices;
    let mut chosen = [None; PATHS_IN_FLIGHT];
    let mut light_u = [glam::Vec2::ZERO; PATHS_IN_FLIGHT];
    let mut bsdf_samples = [None; PATHS_IN_FLIGHT];
    let mut diffuse = Vec::with_capacity(PATHS_IN_FLIGHT);
    let pinhole = crate::camera::perspective_x8::takes(&scene.camera);
    let mut starting = [(0, CameraSample::default()); PATHS_IN_FLIGHT];
    let mut bad = 0;
    let mut chunk_start = 0;
    while chunk_start < total {
        let chunk_end = (chunk_start + CHUNK).min(total);
        let mut next = chunk_start;
        loop {
            // Start the chunk's next pixel samples in the idle slots; a pinhole camera's
            // rays are made after, eight at a time.
            let mut n_starting = 0;
            for (i, (lane, on)) in lanes.iter_mut().zip(active.iter_mut()).enumerate() {
                if *on || next == chunk_end {
                    continue;
                }
                let (pixel, s) = job_at(next);
                let (cs, weight) = camera_sample(scene, &mut lane.sampler, pixel, s);
                lane.weight = weight;
                if pinhole.is_some() {
                    lane.path.restart(|_| ());
                    starting[n_starting] = (i, cs);
                    n_starting += 1;
                } else {
                    lane.path
                        .restart(|ray| *ray = scene.camera.generate_ray(&cs));
                }
                t.counters.camera_rays += 1;
                lane.job = next - chunk_start;
                *on = true;
                next += 1;
            }
            #[cfg(target_arch = "x86_64")]
            if let Some(c) = pinhole {
                use crate::camera::perspective_x8::{rays8, LANES};
                for group in starting[..n_starting].chunks(LANES) {
                    // A partial group's idle lanes repeat its first sample.
                    let samples = std::array::from_fn(|k| group[k.min(group.len() - 1)].1);
                    // SAFETY: `takes` accepted the camera, so AVX is available.
                    unsafe {
                        rays8(c, &samples, group.len(), |k, ray| {
                            lanes[group[k].0].path.ray = ray
                        })
                    };
                }
            }
            if !active.contains(&true) {
                break;
            }
            // Stage 1: every path's next vertex. The camera rays are traced first, in the
            // order their pixel samples were started, so that the BVH's ray streams group
            // each pixel's rays, which meet the same few triangles; bounce rays, whose
            // directions are random, follow.
            let (camera, n_camera) = slots_where(|i| active[i] & (lanes[i].path.depth() == 0));
            let (bounce, n_bounce) = slots_where(|i| active[i] & (lanes[i].path.depth() != 0));
            let slots = camera[..n_camera].iter().chain(&bounce[..n_bounce]);
            let rays = slots.map(|&i| (i as usize, &lanes[i as usize].path.ray));
            t.intersect_many(rays, f32::INFINITY, &mut hits);
            // Stage 2: shade it, drawing the numbers of its light sample.
            let mut done = [false; PATHS_IN_FLIGHT];
            n_choices = 0;
            for (i, lane) in lanes.iter_mut().enumerate() {
                bsdfs[i] = None;
                if !active[i] {
                    continue;
                }
                lane.shadow = None;
                match p.shade(t, &mut lane.path, hits[i].as_mut(), &mut bsdfs[i]) {
                    Shade::Ended => done[i] = true,
                    Shade::PassedThrough => {}
                    Shade::Surface {
                        si, wants_light, ..
                    } => {
                        if wants_light {
                            // `light_numbers`, the receiver copied straight from the hit into
                            // its entry: built first, it waited in stack slots (narrow
                            // stores) copied by wider loads, which cannot forward from them.
                            let (ul, u) = light_sample_numbers(&mut lane.sampler);
                            let entry = &mut choices[n_choices];
                            entry.1.p = si.p;
                            entry.1.p_error = si.p_error;
                            entry.1.n = si.n;
                            (entry.0, entry.2) = (i, ul);
                            n_choices += 1;
                            light_u[i] = u;
                        }
                    }
                }
            }
            // Stage 3: the lights chosen, eight receivers at a time in the light BVH.
            let choices = &choices[..n_choices];
            scene.light_sampler.sample_many(choices, &mut chosen);
            reqs.clear();
            asked.clear();
            for (i, ctx, _) in choices {
                if let Some((light, p_choose)) = chosen[*i] {
                    let u = light_u[*i];
                    reqs.push(LiRequest {
                        light,
                        ctx: *ctx,
                        u,
                    });
                    asked.push((*i, p_choose));
                }
            }
            // Stage 4: all the light samples at once, and their shadow rays: the diffuse
            // surfaces' eight at a time in SIMD lanes.
            sample_li_mis_batch(&scene.lights, &scene.shapes, &reqs, &mut samples);
            let lanes8 = path_x8::available();
            let mut batch8: Option<([ShadowQuery; path_x8::LANES], [usize; path_x8::LANES])> = None;
            let mut n8 = 0;
            for ((req, &(i, p_choose)), ls) in reqs.iter().zip(&asked).zip(&samples) {
                if let (Some(ls), Some(si), Some(bsdf)) = (ls, &hits[i], &bsdfs[i]) {
                    let light = &scene.lights[req.light as usize];
                    match path_x8::takes(bsdf, light, ls).filter(|_| lanes8) {
                        Some(r) => {
                            let q = ShadowQuery {
                                si,
                                bsdf,
                                r,
                                ls,
                                p_choose,
                                beta: lanes[i].path.beta(),
                            };
                            // Lazily: the first query fills every lane, so that a partial
                            // batch's idle lanes hold a valid one.
                            #[allow(clippy::unnecessary_lazy_evaluations)]
                            let (qs, slots) = batch8
                                .get_or_insert_with(|| ([q; path_x8::LANES], [i; path_x8::LANES]));
                            (qs[n8], slots[n8]) = (q, i);
                            n8 += 1;
                            if n8 == path_x8::LANES {
                                flush_shadows(qs, slots, n8, &mut lanes);
                                n8 = 0;
                            }
                        }
                        None => {
                            lanes[i].shadow =
                                shadow_test(scene, &lanes[i].path, si, bsdf, (req, p_choose), ls)
                        }
                    }
                }
            }
            if let (Some((qs, slots)), true) = (&batch8, n8 > 0) {
                flush_shadows(qs, slots, n8, &mut lanes);
            }
            // Stage 5: the next rays, from BSDF samples taken with `next_ray`'s numbers;
            // the diffuse surfaces' eight at a time in SIMD lanes. The slots with a surface
            // are listed first, without branching on each: which slots have one is random,
            // and the two loops' tests of every slot were mispredicted.
            let (shaded, n_shaded) = slots_where(|i| hits[i].is_some() & bsdfs[i].is_some());
            let batch = diffuse_x8::available();
            diffuse.clear();
            for &i in &shaded[..n_shaded] {
                let (i, lane) = (i as usize, &mut lanes[i as usize]);
                if let (Some(si), Some(bsdf)) = (&hits[i], &bsdfs[i]) {
                    let uc = lane.sampler.get_1d();
                    let u = lane.sampler.get_2d();
                    if batch && matches!(bsdf.bxdf, Bxdf::Diffuse(_)) {
                        diffuse.push((i, u));
                    } else {
                        bsdf_samples[i] = bsdf.sample_f(si.wo, uc, u, TransportMode::Radiance);
                    }
                }
            }
            #[cfg(target_arch = "x86_64")]
            if !diffuse.is_empty() {
                let query = |i: usize, u| DiffuseQuery {
                    bsdf: bsdfs[i].as_ref().expect("a diffuse slot has its BSDF"),
                    wo: hits[i].as_ref().expect("a diffuse slot has its hit").wo,
                    u,
                };
                // SAFETY: `batch` is only true where AVX is available.
                unsafe { diffuse_x8::sample_batch(&diffuse, query, &mut bsdf_samples) };
            }
            for &i in &shaded[..n_shaded] {
                let (i, lane) = (i as usize, &mut lanes[i as usize]);
                if let (Some(si), Some(bsdf)) = (&hits[i], &bsdfs[i]) {
                    let bs = bsdf_samples[i].take();
                    done[i] = p.follow_sample(t, &mut lane.path, si, bsdf, bs, &mut lane.sampler);
                }
            }
            // Stage 6: the shadow rays, traced together; the ended paths' results are kept.
            // The slots with a shadow ray are listed first (as in stage 5).
            let (shadowed, m) = slots_where(|i| lanes[i].shadow.is_some());
            let mut shadow_rays = [(&Ray::PLACEHOLDER, 0.0); PATHS_IN_FLIGHT];
            for (ray, &i) in shadow_rays.iter_mut().zip(&shadowed[..m]) {
                if let Some(s) = &lanes[i as usize].shadow {
                    *ray = (&s.ray, s.t_max);
                }
            }
            let mut blocked = [false; PATHS_IN_FLIGHT];
            t.occluded_many(&shadow_rays[..m], &mut blocked);
            for (&i, &blocked) in shadowed[..m].iter().zip(&blocked) {
                let lane = &mut lanes[i as usize];
                // Read in place: a copy out of the slot is reloaded at once by wider loads.
                if let Some(s) = &lane.shadow {
                    if !blocked {
                        lane.path.l += s.l;
                    }
                }
                lane.shadow = None;
            }
            // Every slot's result is written, an unfinished path's into the scratch slot
            // (overwritten, never read), and `active` updated by a mask: which paths ended
            // is random, and a branch on it was mispredicted.
            for (i, lane) in lanes.iter().enumerate() {
                let slot = if done[i] { lane.job } else { scratch };
                results[slot] = (lane.path.l, lane.weight);
                active[i] &= !done[i];
            }
        }
        for (k, &(l, weight)) in results[..chunk_end - chunk_start].iter().enumerate() {
            let (pixel, _) = job_at(chunk_start + k);
            if !add_sample(scene, tile, pixel, l, weight, max_cv) {
                bad += 1;
            }
        }
        chunk_start = chunk_end;
    }
    bad
}
