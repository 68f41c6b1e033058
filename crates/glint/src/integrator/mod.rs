//! Integrators: how radiance along a camera ray is estimated. pbrt-v4 `Integrator` names.

pub mod ao;
pub mod bdpt;
pub mod path;
pub(crate) mod path_x8;
pub mod raycast;
pub mod simplepath;
pub mod sppm;
pub mod volpath;
pub mod wavefront;
pub mod whitted;

pub use ao::AmbientOcclusionIntegrator;
pub use bdpt::BdptIntegrator;
pub use path::sample_ld;
pub use path::PathIntegrator;
pub use raycast::{RayCastAov, RayCastIntegrator};
pub use simplepath::SimplePathIntegrator;
pub use sppm::SppmIntegrator;
pub use volpath::VolPathIntegrator;
pub use whitted::WhittedIntegrator;

use crate::accel::TraversalStats;
use crate::desc::IntegratorDesc;
use crate::geometry::Ray;
use crate::math::Rgb;
use crate::sampler::Sampler;
use crate::scene::Scene;

/// Per-thread counters that integrators update as they trace.
#[derive(Clone, Copy, Debug, Default)]
pub struct RayCounters {
    pub camera_rays: u64,
    pub indirect_rays: u64,
    pub shadow_rays: u64,
    pub traversal: TraversalStats,
}

impl RayCounters {
    pub fn total_rays(&self) -> u64 {
        self.camera_rays + self.indirect_rays + self.shadow_rays
    }
    pub fn add(&mut self, o: &RayCounters) {
        self.camera_rays += o.camera_rays;
        self.indirect_rays += o.indirect_rays;
        self.shadow_rays += o.shadow_rays;
        self.traversal.nodes_visited += o.traversal.nodes_visited;
        self.traversal.prims_tested += o.traversal.prims_tested;
    }
}

/// Tracing context handed to integrators: the scene and whether traversal statistics are
/// wanted (they cost a little, so they are off unless `--stats` asks).
pub struct Tracer<'a> {
    pub scene: &'a Scene,
    pub collect_stats: bool,
    pub counters: RayCounters,
    /// Where light found by paths traced from the lights lands on the film (BDPT's
    /// t = 1 strategies); `None` when the integrator does not splat.
    pub splats: Option<&'a crate::render::SplatBuffer>,
}

impl<'a> Tracer<'a> {
    pub fn new(scene: &'a Scene, collect_stats: bool) -> Self {
        Tracer {
            scene,
            collect_stats,
            counters: RayCounters::default(),
            splats: None,
        }
    }

    /// Where the queries count nodes and primitives: the counters with `collect_stats`.
    #[inline(always)]
    fn traversal_stats(&mut self) -> Option<&mut crate::accel::TraversalStats> {
        self.collect_stats.then_some(&mut self.counters.traversal)
    }

    #[inline]
    pub fn intersect(
        &mut self,
        ray: &Ray,
        t_max: f32,
    ) -> Option<crate::geometry::SurfaceInteraction> {
        let scene = self.scene;
        scene.intersect(ray, t_max, self.traversal_stats())
    }

    /// [`Tracer::intersect`] for each `(slot, ray)`, the result in `out[slot]`
    /// ([`crate::scene::Scene::intersect_many`]).
    #[inline]
    pub fn intersect_many<'r>(
        &mut self,
        rays: impl IntoIterator<Item = (usize, &'r Ray)>,
        t_max: f32,
        out: &mut [Option<crate::geometry::SurfaceInteraction>],
    ) {
        let scene = self.scene;
        scene.intersect_many(rays, t_max, out, self.traversal_stats())
    }

    #[inline]
    pub fn occluded(&mut self, ray: &Ray, t_max: f32) -> bool {
        self.counters.shadow_rays += 1;
        let scene = self.scene;
        scene.intersect_p(ray, t_max, self.traversal_stats())
    }

    /// [`Tracer::occluded`] for each `(ray, t_max)` of `rays` into `out`
    /// ([`crate::scene::Scene::intersect_p_many`]).
    #[inline]
    pub fn occluded_many(&mut self, rays: &[(&Ray, f32)], out: &mut [bool]) {
        self.counters.shadow_rays += rays.len() as u64;
        let scene = self.scene;
        scene.intersect_p_many(rays, out, self.traversal_stats())
    }

    /// Whether the segment from a surface point to a light sample is unblocked.
    #[inline]
    pub fn unoccluded(
        &mut self,
        si: &crate::geometry::SurfaceInteraction,
        ls: &crate::light::LightLiSample,
    ) -> bool {
        let (r, t_max) = Self::shadow_ray(si, ls);
        !self.occluded(&r, t_max)
    }

    /// The shadow ray from a surface point to a light sample, and its extent.
    #[inline(always)]
    pub fn shadow_ray(
        si: &crate::geometry::SurfaceInteraction,
        ls: &crate::light::LightLiSample,
    ) -> (Ray, f32) {
        if ls.at_infinity {
            (si.spawn_ray(ls.wi), f32::INFINITY)
        } else {
            let r = if ls.n_light == glam::Vec3::ZERO {
                si.spawn_ray_to(ls.p_light)
            } else {
                si.spawn_ray_to_surface(ls.p_light, ls.p_light_error, ls.n_light)
            };
            (r, 1.0 - crate::geometry::interaction::SHADOW_EPSILON)
        }
    }
}

impl Tracer<'_> {
    /// The medium a ray leaving `si` in direction `w` travels in, coming from `current`.
    #[inline]
    pub fn medium_after(
        &self,
        si: &crate::geometry::SurfaceInteraction,
        w: glam::Vec3,
        current: u32,
    ) -> u32 {
        match self
            .scene
            .medium_interfaces
            .get(si.medium_interface as usize)
        {
            Some(mi) => mi.towards(si.n, w),
            None => current,
        }
    }

    /// Transmittance along the shadow segment `ray` (t < `t_end`, or unbounded for
    /// `t_end` = ∞) starting in `medium`, for scenes with media (pbrt-v4
    /// `TraceTransmittance`): surfaces with the interface material let it through and
    /// change its medium, any other surface blocks it. Homogeneous media attenuate
    /// exactly, exp(−σ_t d) per segment.
    pub fn transmittance(&mut self, mut ray: Ray, mut t_end: f32, mut medium: u32) -> Rgb {
        let scene = self.scene;
        let mut tr = Rgb::WHITE;
        // Without interface surfaces any hit blocks the segment, so an any-hit query (no
        // closest hit, no surface interaction) decides it, and the medium the segment starts
        // in is the only one it crosses.
        if !scene.has_interfaces {
            if self.occluded(&ray, t_end) {
                return Rgb::BLACK;
            }
            if let Some(m) = scene.media.get(medium as usize) {
                tr *= m.transmittance(t_end * ray.d.length());
            }
            return tr;
        }
        let end = t_end.is_finite().then(|| ray.at(t_end));
        for _ in 0..256 {
            self.counters.shadow_rays += 1;
            let hit = self.intersect(&ray, t_end);
            let t = hit.as_ref().map_or(t_end, |s| s.t);
            if let Some(m) = scene.media.get(medium as usize) {
                tr *= m.transmittance(t * ray.d.length());
            }
            let Some(si) = hit else {
                return tr;
            };
            let m = scene.material_at(&si);
            if !matches!(m, crate::material::Material::Interface) || tr.is_black() {
                return Rgb::BLACK;
            }
            medium = self.medium_after(&si, ray.d, medium);
            match end {
                Some(p) => {
                    ray = si.spawn_ray_to(p);
                    t_end = 1.0 - crate::geometry::interaction::SHADOW_EPSILON;
                }
                None => ray = si.spawn_ray(ray.d),
            }
        }
        Rgb::BLACK
    }
}

/// How a path that reached an emitter weights what it sees (pbrt-v4's path integrators):
/// in full after the camera or a specular bounce, otherwise by MIS against the light
/// sample taken at the previous vertex `prev` whose BSDF or phase pdf was `prev_pdf`.
#[derive(Clone, Copy)]
pub(crate) struct EmissionMis<'a> {
    pub unweighted: bool,
    pub prev: Option<&'a crate::light::LightSampleContext>,
    pub prev_pdf: f32,
}

impl EmissionMis<'_> {
    #[inline]
    fn weight(&self, scene: &Scene, light: u32, ray: &Ray, p: glam::Vec3, n: glam::Vec3) -> f32 {
        if self.unweighted {
            return 1.0;
        }
        let Some(ctx) = self.prev else {
            return 0.0;
        };
        let l = &scene.lights[light as usize];
        let p_l =
            scene.light_sampler.pmf(ctx, light) * l.pdf_li_mis(ctx, ray.d, p, n, &scene.shapes);
        crate::math::sampling::power_heuristic(1.0, self.prev_pdf, 1.0, p_l)
    }

    /// Radiance the infinite lights send along the escaping `ray`, weighted.
    pub fn escaped(&self, scene: &Scene, ray: &Ray) -> Rgb {
        let mut l = Rgb::BLACK;
        for &li in &scene.infinite_lights {
            let le = scene.lights[li as usize].le(ray.d);
            l += le * self.weight(scene, li, ray, ray.o, ray.d);
        }
        l
    }

    /// Radiance the area light at the hit `si` sends back along `ray`, weighted.
    pub fn area(&self, scene: &Scene, ray: &Ray, si: &crate::geometry::SurfaceInteraction) -> Rgb {
        if si.area_light == u32::MAX {
            return Rgb::BLACK;
        }
        let le = scene.lights[si.area_light as usize].l(si.n, si.uv, si.wo);
        if le.is_black() {
            return le;
        }
        le * self.weight(scene, si.area_light, ray, si.p, si.n)
    }
}

/// A light-sampling context with no receiver, for light choices that ignore it (power and
/// uniform samplers, tracing from the lights).
pub(crate) const NO_RECEIVER: crate::light::LightSampleContext = crate::light::LightSampleContext {
    p: glam::Vec3::ZERO,
    p_error: glam::Vec3::ZERO,
    n: glam::Vec3::ZERO,
};

/// The closed set of integrators.
#[derive(Clone, Debug)]
pub enum Integrator {
    RayCast(RayCastIntegrator),
    Whitted(WhittedIntegrator),
    AmbientOcclusion(AmbientOcclusionIntegrator),
    Path(PathIntegrator),
    VolPath(VolPathIntegrator),
    /// Splats its light-tracing strategies through `Tracer::splats`.
    Bdpt(BdptIntegrator),
    SimplePath(SimplePathIntegrator),
    /// Renders whole iterations, not pixel samples: `render::render` hands the scene to
    /// its own loop.
    Sppm(SppmIntegrator),
}

/// Names `--integrator` and the `Integrator` directive accept.
pub const INTEGRATOR_NAMES: &[&str] = &[
    "raycast",
    "whitted",
    "ambientocclusion",
    "path",
    "volpath",
    "simplepath",
    "bdpt",
    "sppm",
];

impl Integrator {
    /// Builds an integrator from its description. `aov` selects a raycast debug view.
    /// Returns a message when the named integrator is approximated by another.
    pub fn from_desc(
        d: &IntegratorDesc,
        aov: Option<RayCastAov>,
    ) -> Result<(Integrator, Option<String>), String> {
        let max_depth = d.max_depth.max(0) as u32;
        Ok(match d.name.as_str() {
            "raycast" => (
                Integrator::RayCast(RayCastIntegrator {
                    aov: aov.unwrap_or(RayCastAov::Shaded),
                }),
                None,
            ),
            "whitted" => (
                Integrator::Whitted(WhittedIntegrator {
                    max_depth,
                    light_samples: d_light_samples(d),
                }),
                None,
            ),
            "ambientocclusion" | "ao" => (
                Integrator::AmbientOcclusion(AmbientOcclusionIntegrator {
                    cos_sample: d.cos_sample,
                    max_distance: d.max_distance,
                }),
                None,
            ),
            "path" => (
                Integrator::Path(PathIntegrator {
                    max_depth,
                    regularize: d.regularize,
                }),
                None,
            ),
            "volpath" => (
                Integrator::VolPath(VolPathIntegrator {
                    max_depth,
                    regularize: d.regularize,
                }),
                None,
            ),
            "simplepath" => (
                Integrator::SimplePath(SimplePathIntegrator {
                    max_depth,
                    sample_lights: d.sample_lights,
                }),
                None,
            ),
            "sppm" => (
                Integrator::Sppm(SppmIntegrator {
                    max_depth,
                    photons_per_iteration: d.photons_per_iteration,
                    initial_radius: d.radius,
                    seed: d.seed,
                }),
                None,
            ),
            "bdpt" => (
                Integrator::Bdpt(BdptIntegrator {
                    max_depth,
                    regularize: d.regularize,
                }),
                None,
            ),
            "mlt" | "lightpath" | "randomwalk" | "simplevolpath" => (
                Integrator::VolPath(VolPathIntegrator {
                    max_depth,
                    regularize: d.regularize,
                }),
                Some(format!(
                    "integrator \"{}\" is not implemented yet; using \"volpath\" (the path \
                     integrator with participating media)",
                    d.name
                )),
            ),
            other => {
                return Err(format!(
                    "unknown integrator \"{other}\" (expected one of: {})",
                    INTEGRATOR_NAMES.join(", ")
                ))
            }
        })
    }

    /// Radiance arriving along the camera ray `ray`.
    #[inline]
    pub fn li(&self, t: &mut Tracer, ray: &Ray, sampler: &mut Sampler) -> Rgb {
        t.counters.camera_rays += 1;
        match self {
            Integrator::RayCast(i) => i.li(t, ray),
            Integrator::Whitted(i) => i.li(t, ray, sampler),
            Integrator::AmbientOcclusion(i) => i.li(t, ray, sampler),
            Integrator::Path(i) => i.li(t, ray, sampler),
            Integrator::VolPath(i) => i.li(t, ray, sampler),
            Integrator::Bdpt(i) => i.li(t, ray, sampler),
            Integrator::SimplePath(i) => i.li(t, ray, sampler),
            // `render` runs SPPM's own loop; a caller tracing single camera rays gets its
            // camera pass: emission and direct lighting, without the photons.
            Integrator::Sppm(i) => i.li(t, ray, sampler),
        }
    }
}

fn d_light_samples(d: &IntegratorDesc) -> u32 {
    d.light_samples.max(1)
}
