//! Bidirectional path tracing (Veach 1997 ch. 10; pbrt-v4 `BDPTIntegrator`, whose vertex
//! densities, connection strategies and MIS weights it follows, media included).
//!
//! Each pixel sample traces a camera subpath and a light subpath (a light chosen by power,
//! a ray from `sample_le`) and combines every prefix pair (s light vertices, t camera
//! vertices) with the balance heuristic, computed from each vertex's forward and reverse
//! area densities as pbrt-v4's `MISWeight` does. Strategies with t = 1 connect a light
//! subpath vertex to the lens and splat onto the film; those find caustics seen directly,
//! including light focused through a glass sphere into fog. Like pbrt-v4 it needs a
//! perspective camera (`Integrator::from_desc` falls back to volpath otherwise), and its
//! random walks do no Russian roulette.

use super::{Tracer, NO_RECEIVER};
use crate::camera::{Camera, PerspectiveCamera};
use crate::geometry::interaction::SHADOW_EPSILON;
use crate::geometry::{Ray, SurfaceInteraction};
use crate::light::{Light, LightSampleContext, SceneSphere};
use crate::material::bsdf::phase::HgPhase;
use crate::material::{Bsdf, TransportMode};
use crate::math::{Rgb, PI};
use crate::medium::{MediumEvent, VACUUM};
use crate::sampler::Sampler;
use glam::{Vec2, Vec3};

#[derive(Clone, Debug)]
pub struct BdptIntegrator {
    pub max_depth: u32,
    pub regularize: bool,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Kind {
    Camera,
    Light,
    Surface,
    Medium,
}

/// A subpath vertex (pbrt-v4 `Vertex`).
#[derive(Clone, Copy, Debug)]
struct Vertex {
    kind: Kind,
    p: Vec3,
    p_error: Vec3,
    /// Geometric normal of vertices on surfaces (surfaces, area lights, a sampled lens
    /// point); zero elsewhere.
    ng: Vec3,
    ns: Vec3,
    wo: Vec3,
    uv: Vec2,
    si: Option<SurfaceInteraction>,
    bsdf: Option<Bsdf>,
    phase: HgPhase,
    /// The medium of the ray that reached the vertex (for medium vertices, theirs; for a
    /// light vertex, the one its ray leaves into).
    medium: u32,
    /// Light vertices: the light (`u32::MAX` for the infinite lights seen by an escaped
    /// ray); surfaces: their area light or `u32::MAX`.
    light: u32,
    /// A light at infinity: the environment seen by an escaped ray, or a distant light.
    infinite: bool,
    beta: Rgb,
    pdf_fwd: f32,
    pdf_rev: f32,
    delta: bool,
}

impl Vertex {
    fn new(kind: Kind, p: Vec3, beta: Rgb, medium: u32) -> Vertex {
        Vertex {
            kind,
            p,
            p_error: Vec3::ZERO,
            ng: Vec3::ZERO,
            ns: Vec3::ZERO,
            wo: Vec3::ZERO,
            uv: Vec2::ZERO,
            si: None,
            bsdf: None,
            phase: HgPhase { g: 0.0 },
            medium,
            light: u32::MAX,
            infinite: false,
            beta,
            pdf_fwd: 0.0,
            pdf_rev: 0.0,
            delta: false,
        }
    }

    #[inline]
    fn on_surface(&self) -> bool {
        self.ng != Vec3::ZERO
    }

    fn is_light(&self) -> bool {
        self.kind == Kind::Light || (self.kind == Kind::Surface && self.light != u32::MAX)
    }

    fn is_delta_light(&self, lights: &[Light]) -> bool {
        self.kind == Kind::Light && self.light != u32::MAX && lights[self.light as usize].is_delta()
    }

    fn is_infinite_light(&self) -> bool {
        self.kind == Kind::Light && self.infinite
    }

    fn connectible(&self, lights: &[Light]) -> bool {
        match self.kind {
            Kind::Medium | Kind::Camera => true,
            Kind::Light => {
                self.light == u32::MAX || !matches!(lights[self.light as usize], Light::Distant(_))
            }
            Kind::Surface => self.bsdf.is_some_and(|b| b.flags().is_non_specular()),
        }
    }

    /// The scattering function towards `next` (pbrt-v4 `Vertex::f`).
    fn f(&self, next: &Vertex, mode: TransportMode) -> Rgb {
        let wi = next.p - self.p;
        if wi.length_squared() == 0.0 {
            return Rgb::BLACK;
        }
        let wi = wi.normalize();
        match self.kind {
            Kind::Surface => self.bsdf.map_or(Rgb::BLACK, |b| b.f(self.wo, wi, mode)),
            Kind::Medium => Rgb::splat(self.phase.p(self.wo, wi)),
            _ => Rgb::BLACK,
        }
    }

    /// A solid-angle density at this vertex as a density per unit area at `next`.
    fn convert_density(&self, pdf: f32, next: &Vertex) -> f32 {
        if next.is_infinite_light() {
            return pdf;
        }
        let w = next.p - self.p;
        let d2 = w.length_squared();
        if d2 == 0.0 {
            return 0.0;
        }
        let mut pdf = pdf / d2;
        if next.on_surface() {
            pdf *= next.ng.dot(w / d2.sqrt()).abs();
        }
        pdf
    }

    /// Emitted radiance from this vertex towards `v`.
    fn le(&self, ctx: &Ctx, v: &Vertex) -> Rgb {
        if !self.is_light() {
            return Rgb::BLACK;
        }
        let w = v.p - self.p;
        if w.length_squared() == 0.0 {
            return Rgb::BLACK;
        }
        let w = w.normalize();
        if self.is_infinite_light() {
            let mut l = Rgb::BLACK;
            for &i in &ctx.scene().infinite_lights {
                l += ctx.scene().lights[i as usize].le(-w);
            }
            l
        } else {
            ctx.scene().lights[self.light as usize].l(self.ng, self.uv, w)
        }
    }
}

/// What the strategies share: the scene, the camera and the film's sample bounds.
struct Ctx<'a> {
    t_scene: &'a crate::scene::Scene,
    camera: &'a PerspectiveCamera,
    sphere: SceneSphere,
    /// Raster positions camera samples can take (pbrt-v4 `Film::SampleBounds`).
    raster_min: Vec2,
    raster_max: Vec2,
}

impl Ctx<'_> {
    fn scene(&self) -> &crate::scene::Scene {
        self.t_scene
    }

    /// The camera's direction density for a ray from its lens point `o` along `w`
    /// (zero off the film).
    fn camera_pdf_dir(&self, o: Vec3, w: Vec3) -> f32 {
        match self.camera.raster_of(o, w) {
            Some((r, cos)) if self.on_film(r) => self.camera.pdf_we(cos).1,
            _ => 0.0,
        }
    }

    fn on_film(&self, r: Vec2) -> bool {
        r.x >= self.raster_min.x
            && r.x <= self.raster_max.x
            && r.y >= self.raster_min.y
            && r.y <= self.raster_max.y
    }

    /// pbrt-v4 `Vertex::PDF`: the area density at `next` of sampling it from `v`, which
    /// was reached from `prev`.
    fn pdf(&self, v: &Vertex, prev: Option<&Vertex>, next: &Vertex) -> f32 {
        if v.kind == Kind::Light {
            return self.pdf_light(v, next);
        }
        let wn = next.p - v.p;
        if wn.length_squared() == 0.0 {
            return 0.0;
        }
        let wn = wn.normalize();
        let wp = match prev {
            Some(pv) => {
                let d = pv.p - v.p;
                if d.length_squared() == 0.0 {
                    return 0.0;
                }
                d.normalize()
            }
            None => Vec3::ZERO,
        };
        let pdf = match v.kind {
            Kind::Camera => self.camera_pdf_dir(v.p, wn),
            Kind::Surface => v.bsdf.map_or(0.0, |b| b.pdf(wp, wn)),
            Kind::Medium => v.phase.p(wp, wn),
            Kind::Light => 0.0,
        };
        v.convert_density(pdf, next)
    }

    /// pbrt-v4 `Vertex::PDFLight`: the area density at `next` of a light subpath leaving
    /// the light vertex (or emitting surface) `v` towards it.
    fn pdf_light(&self, v: &Vertex, next: &Vertex) -> f32 {
        let w = next.p - v.p;
        let d2 = w.length_squared();
        if d2 == 0.0 {
            return 0.0;
        }
        let w = w / d2.sqrt();
        let scene = self.scene();
        let mut pdf = if v.is_infinite_light() {
            1.0 / (PI * self.sphere.radius * self.sphere.radius)
        } else {
            let light = &scene.lights[v.light as usize];
            let (_, pdf_dir) = light.pdf_le(v.ng, w, &scene.shapes, &self.sphere);
            pdf_dir / d2
        };
        if next.on_surface() {
            pdf *= next.ng.dot(w).abs();
        }
        pdf
    }

    /// pbrt-v4 `Vertex::PDFLightOrigin`: the density of choosing the light vertex `v`
    /// itself (light choice times origin density), seen from `next`.
    fn pdf_light_origin(&self, v: &Vertex, next: &Vertex) -> f32 {
        let w = next.p - v.p;
        if w.length_squared() == 0.0 {
            return 0.0;
        }
        let w = w.normalize();
        let scene = self.scene();
        if v.is_infinite_light() {
            return self.infinite_light_density(w);
        }
        let light = &scene.lights[v.light as usize];
        let (pdf_pos, _) = light.pdf_le(v.ng, w, &scene.shapes, &self.sphere);
        pdf_pos * scene.light_sampler.pmf(&NO_RECEIVER, v.light)
    }

    /// pbrt-v4 `InfiniteLightDensity`: Σ over infinite lights of pdf_li(−w) · P(light).
    fn infinite_light_density(&self, w: Vec3) -> f32 {
        let scene = self.scene();
        scene
            .infinite_lights
            .iter()
            .map(|&i| {
                scene.lights[i as usize].pdf_li(
                    &NO_RECEIVER,
                    -w,
                    Vec3::ZERO,
                    Vec3::ZERO,
                    &scene.shapes,
                ) * scene.light_sampler.pmf(&NO_RECEIVER, i)
            })
            .sum()
    }
}

/// (pdf_fwd, pdf_rev, delta) of the camera and light subpaths, reused by every strategy's
/// MIS weight.
type Scratch = (Vec<(f32, f32, bool)>, Vec<(f32, f32, bool)>);

/// A thread's subpaths and MIS scratch, kept between pixel samples: allocating them for
/// each sample was about 1 % of a BDPT render (four allocations per sample, callgrind).
#[derive(Default)]
struct Buffers {
    cam: Vec<Vertex>,
    light: Vec<Vertex>,
    scratch: Scratch,
}

thread_local! {
    static BUFFERS: std::cell::RefCell<Buffers> = std::cell::RefCell::new(Buffers::default());
}

/// Interface crossings one walk may make without scattering before it is dropped.
const MAX_SKIPS: u32 = 256;

impl BdptIntegrator {
    /// The radiance along `camera_ray`; light reaching the film elsewhere through the
    /// t = 1 strategies goes to `t.splats`.
    pub fn li(&self, t: &mut Tracer, camera_ray: &Ray, sampler: &mut Sampler) -> Rgb {
        let scene = t.scene;
        let Camera::Perspective(camera) = &scene.camera else {
            // pbrt-v4's BDPT needs the camera's importance, which only perspective
            // cameras define; the scene build warns.
            return super::VolPathIntegrator {
                max_depth: self.max_depth,
                regularize: self.regularize,
            }
            .li(t, camera_ray, sampler);
        };
        let (center, radius) = if scene.bounds.is_empty() {
            (Vec3::ZERO, 1.0)
        } else {
            scene.bounds.bounding_sphere()
        };
        let full = (
            scene.film.x_resolution.max(1),
            scene.film.y_resolution.max(1),
        );
        let b =
            crate::film::Film::pixel_bounds(full, scene.film.crop_window, scene.film.pixel_bounds);
        let r = scene.filter.radius();
        let ctx = Ctx {
            t_scene: scene,
            camera,
            sphere: SceneSphere { center, radius },
            raster_min: Vec2::new(b.x0 as f32 + 0.5 - r.x, b.y0 as f32 + 0.5 - r.y),
            raster_max: Vec2::new(b.x1 as f32 - 0.5 + r.x, b.y1 as f32 - 0.5 + r.y),
        };
        let max_depth = self.max_depth as usize;
        BUFFERS.with_borrow_mut(|b| {
            let Buffers {
                cam,
                light,
                scratch,
            } = b;
            cam.clear();
            light.clear();
            self.camera_subpath(t, &ctx, camera_ray, sampler, max_depth + 2, cam);
            self.light_subpath(t, &ctx, sampler, max_depth + 1, light);
            self.connect_all(t, &ctx, light, cam, sampler, scratch)
        })
    }

    /// Every connection strategy (s, t) of the two subpaths: the radiance along the camera
    /// ray, the t = 1 strategies splatted.
    fn connect_all(
        &self,
        t: &mut Tracer,
        ctx: &Ctx,
        light: &[Vertex],
        cam: &[Vertex],
        sampler: &mut Sampler,
        scratch: &mut Scratch,
    ) -> Rgb {
        let scene = t.scene;
        let max_depth = self.max_depth as usize;
        let mut l = Rgb::BLACK;
        for tt in 1..=cam.len() {
            for s in 0..=light.len() {
                let depth = s as i64 + tt as i64 - 2;
                if (s == 1 && tt == 1) || depth < 0 || depth > max_depth as i64 {
                    continue;
                }
                let (lp, raster) = self.connect(t, ctx, light, cam, s, tt, sampler, scratch);
                if tt != 1 {
                    l += lp;
                } else if !lp.is_black() {
                    if let (Some(sp), Some(r)) = (t.splats, raster) {
                        sp.add(scene, r, lp);
                    }
                }
            }
        }
        l
    }

    fn camera_subpath(
        &self,
        t: &mut Tracer,
        ctx: &Ctx,
        ray: &Ray,
        sampler: &mut Sampler,
        max_vertices: usize,
        path: &mut Vec<Vertex>,
    ) {
        let scene = t.scene;
        let mut v = Vertex::new(Kind::Camera, ray.o, Rgb::WHITE, scene.camera_medium);
        v.wo = ray.d;
        path.push(v);
        let pdf_dir = ctx.camera_pdf_dir(ray.o, ray.d);
        self.random_walk(
            t,
            ctx,
            *ray,
            scene.camera_medium,
            sampler,
            Rgb::WHITE,
            pdf_dir,
            max_vertices - 1,
            TransportMode::Radiance,
            path,
        );
    }

    fn light_subpath(
        &self,
        t: &mut Tracer,
        ctx: &Ctx,
        sampler: &mut Sampler,
        max_vertices: usize,
        path: &mut Vec<Vertex>,
    ) {
        let scene = t.scene;
        let ul = sampler.get_1d();
        let u0 = sampler.get_2d();
        let u1 = sampler.get_2d();
        let Some((li, p_choose)) = scene.light_sampler.sample(&NO_RECEIVER, ul) else {
            return;
        };
        let light = &scene.lights[li as usize];
        let Some(les) = light.sample_le(u0, u1, &scene.shapes, &ctx.sphere) else {
            return;
        };
        let mi = scene.light_media[li as usize];
        let medium = if les.n != Vec3::ZERO {
            mi.towards(les.n, les.ray.d)
        } else {
            mi.outside
        };
        let light_pdf = p_choose * les.pdf_pos;
        let mut v = Vertex::new(Kind::Light, les.ray.o, les.l, medium);
        v.ng = les.n;
        v.ns = les.n;
        v.light = li;
        v.infinite = matches!(
            light,
            Light::Distant(_) | Light::UniformInfinite(_) | Light::ImageInfinite(_)
        );
        v.pdf_fwd = light_pdf;
        path.push(v);
        let beta = les.flux(p_choose);
        let n = self.random_walk(
            t,
            ctx,
            les.ray,
            medium,
            sampler,
            beta,
            les.pdf_dir,
            max_vertices - 1,
            TransportMode::Importance,
            path,
        );
        // Infinite lights: the first vertex's density is spatial (the disk), the light
        // vertex's the direction's (pbrt-v4).
        if path[0].infinite {
            if n > 0 {
                let mut pdf = les.pdf_pos;
                if path[1].on_surface() {
                    pdf *= les.ray.d.dot(path[1].ng).abs();
                }
                path[1].pdf_fwd = pdf;
            }
            path[0].pdf_fwd = ctx.infinite_light_density(les.ray.d);
        }
    }

    /// pbrt-v4 `RandomWalk`: extends `path` by up to `max_vertices` vertices; returns how
    /// many were added.
    #[allow(clippy::too_many_arguments)]
    fn random_walk(
        &self,
        t: &mut Tracer,
        _ctx: &Ctx,
        mut ray: Ray,
        mut medium: u32,
        sampler: &mut Sampler,
        mut beta: Rgb,
        pdf: f32,
        max_vertices: usize,
        mode: TransportMode,
        path: &mut Vec<Vertex>,
    ) -> usize {
        if max_vertices == 0 {
            return 0;
        }
        let scene = t.scene;
        let mut bounces = 0usize;
        let mut pdf_fwd = pdf;
        let mut any_non_specular = false;
        let mut skips = 0;
        loop {
            if beta.is_black() {
                break;
            }
            let hit = t.intersect(&ray, f32::INFINITY);
            let prev = path.len() - 1;
            if let Some(m) = scene.media.get(medium as usize) {
                let len = ray.d.length();
                let dist = hit.as_ref().map_or(f32::INFINITY, |s| s.t * len);
                let (uc, ud) = (sampler.get_1d(), sampler.get_1d());
                match m.sample(dist, uc, ud) {
                    MediumEvent::Scatter { t: ts, weight } => {
                        beta *= weight;
                        let wo = -ray.d / len;
                        let p = ray.o - wo * ts;
                        let mut v = Vertex::new(Kind::Medium, p, beta, medium);
                        v.wo = wo;
                        v.phase = m.phase();
                        v.pdf_fwd = path[prev].convert_density(pdf_fwd, &v);
                        path.push(v);
                        bounces += 1;
                        if bounces >= max_vertices || beta.is_black() {
                            break;
                        }
                        let (wi, ppdf) = v.phase.sample_p(wo, sampler.get_2d());
                        pdf_fwd = ppdf;
                        any_non_specular = true;
                        let cur = path.len() - 1;
                        path[prev].pdf_rev = path[cur].convert_density(ppdf, &path[prev]);
                        t.counters.indirect_rays += 1;
                        ray = Ray::new(p, wi);
                        continue;
                    }
                    MediumEvent::Pass { weight } => beta *= weight,
                }
                if beta.is_black() {
                    break;
                }
            }
            let Some(mut si) = hit else {
                // Escaped camera rays see the infinite lights (a light vertex one unit out).
                if mode == TransportMode::Radiance {
                    let d = ray.d.normalize();
                    let mut v = Vertex::new(Kind::Light, ray.o + d, beta, medium);
                    v.infinite = true;
                    v.pdf_fwd = pdf_fwd;
                    path.push(v);
                    bounces += 1;
                }
                break;
            };
            let m = scene.material_at(&si);
            let Some(mut bsdf) = m.bsdf(&mut si) else {
                skips += 1;
                if skips > MAX_SKIPS {
                    break;
                }
                medium = t.medium_after(&si, ray.d, medium);
                ray = si.spawn_ray(ray.d);
                continue;
            };
            if self.regularize && any_non_specular {
                bsdf.regularize();
            }
            let mut v = Vertex::new(Kind::Surface, si.p, beta, medium);
            v.p_error = si.p_error;
            v.ng = si.n;
            v.ns = si.ns;
            v.wo = si.wo;
            v.uv = si.uv;
            v.si = Some(si);
            v.bsdf = Some(bsdf);
            v.light = si.area_light;
            v.pdf_fwd = path[prev].convert_density(pdf_fwd, &v);
            path.push(v);
            bounces += 1;
            if bounces >= max_vertices {
                break;
            }
            let uc = sampler.get_1d();
            let u = sampler.get_2d();
            let Some(bs) = bsdf.sample_f(si.wo, uc, u, mode) else {
                break;
            };
            pdf_fwd = if bs.pdf_is_proportional {
                bsdf.pdf_mode(si.wo, bs.wi, mode)
            } else {
                bs.pdf
            };
            any_non_specular |= !bs.kind.is_specular();
            beta *= bs.f * bs.wi.dot(si.ns).abs() / bs.pdf;
            let mut pdf_rev = bsdf.pdf_mode(bs.wi, si.wo, mode.flip());
            let cur = path.len() - 1;
            if bs.kind.is_specular() {
                path[cur].delta = true;
                pdf_rev = 0.0;
                pdf_fwd = 0.0;
            }
            path[prev].pdf_rev = path[cur].convert_density(pdf_rev, &path[prev]);
            t.counters.indirect_rays += 1;
            medium = t.medium_after(&si, bs.wi, medium);
            ray = si.spawn_ray(bs.wi);
        }
        bounces
    }

    /// Transmittance between vertex `a` and the point `b` (with its error bound and
    /// normal, zero normal for points off surfaces; `b_infinite`: a direction).
    fn tr(&self, t: &mut Tracer, a: &Vertex, b: &Vertex) -> Rgb {
        let dir = b.p - a.p;
        let (ray, t_end) = if b.is_infinite_light() {
            let d = dir.normalize();
            let r = match &a.si {
                Some(si) => si.spawn_ray(d),
                None => Ray::new(a.p, d),
            };
            (r, f32::INFINITY)
        } else {
            let target = if b.on_surface() {
                crate::geometry::offset_ray_origin(b.p, b.p_error, b.ng, a.p - b.p)
            } else {
                b.p
            };
            let r = match &a.si {
                Some(si) => {
                    if b.on_surface() {
                        si.spawn_ray_to_surface(b.p, b.p_error, b.ng)
                    } else {
                        si.spawn_ray_to(b.p)
                    }
                }
                None => Ray::new(a.p, target - a.p),
            };
            (r, 1.0 - SHADOW_EPSILON)
        };
        let medium = match &a.si {
            Some(si) => t.medium_after(si, ray.d, a.medium),
            None => a.medium,
        };
        t.transmittance(ray, t_end, medium)
    }

    /// pbrt-v4 `ConnectBDPT`: the (s, t) strategy's contribution (MIS-weighted) and, for
    /// t = 1, the raster position it lands on.
    #[allow(clippy::too_many_arguments)]
    fn connect(
        &self,
        t: &mut Tracer,
        ctx: &Ctx,
        light: &[Vertex],
        cam: &[Vertex],
        s: usize,
        tt: usize,
        sampler: &mut Sampler,
        scratch: &mut Scratch,
    ) -> (Rgb, Option<Vec2>) {
        let scene = t.scene;
        let lights = &scene.lights;
        if tt > 1 && s != 0 && cam[tt - 1].kind == Kind::Light {
            return (Rgb::BLACK, None);
        }
        let mut sampled: Option<Vertex> = None;
        let mut raster = None;
        let mut l = Rgb::BLACK;
        if s == 0 {
            let pt = &cam[tt - 1];
            if pt.is_light() {
                l = pt.le(ctx, &cam[tt - 2]) * pt.beta;
            }
        } else if tt == 1 {
            let qs = &light[s - 1];
            if qs.connectible(lights) {
                let u = sampler.get_2d();
                if let Some(cs) = ctx.camera.sample_wi(qs.p, u) {
                    if ctx.on_film(cs.p_raster) && cs.pdf > 0.0 {
                        let mut v = Vertex::new(
                            Kind::Camera,
                            cs.p_lens,
                            Rgb::splat(cs.we / cs.pdf),
                            scene.camera_medium,
                        );
                        v.ng = cs.n_lens;
                        v.ns = cs.n_lens;
                        l = qs.beta * qs.f(&v, TransportMode::Importance) * v.beta;
                        if qs.on_surface() {
                            l *= cs.wi.dot(qs.ns).abs();
                        }
                        if !l.is_black() {
                            if let Some(sp) = t.splats {
                                sp.prefetch(cs.p_raster);
                            }
                            // From the camera towards the vertex: the lens sits in the
                            // camera's medium.
                            l *= self.tr(t, &v, qs);
                        }
                        raster = Some(cs.p_raster);
                        sampled = Some(v);
                    }
                }
            }
        } else if s == 1 {
            let pt = &cam[tt - 1];
            if pt.connectible(lights) {
                let ul = sampler.get_1d();
                let u = sampler.get_2d();
                if let Some((li, p_choose)) = scene.light_sampler.sample(&NO_RECEIVER, ul) {
                    let light = &lights[li as usize];
                    let lctx = match &pt.si {
                        Some(si) => LightSampleContext::from_interaction(si),
                        None => LightSampleContext {
                            p: pt.p,
                            p_error: Vec3::ZERO,
                            n: Vec3::ZERO,
                        },
                    };
                    if let Some(ls) = light.sample_li(&lctx, u, &scene.shapes) {
                        let mut v = Vertex::new(
                            Kind::Light,
                            if ls.at_infinity {
                                pt.p + ls.wi * (2.0 * ctx.sphere.radius)
                            } else {
                                ls.p_light
                            },
                            ls.l / (ls.pdf * p_choose),
                            VACUUM,
                        );
                        v.p_error = ls.p_light_error;
                        v.ng = ls.n_light;
                        v.ns = ls.n_light;
                        v.light = li;
                        v.infinite = ls.at_infinity;
                        v.pdf_fwd = ctx.pdf_light_origin(&v, pt);
                        l = pt.beta * pt.f(&v, TransportMode::Radiance) * v.beta;
                        if pt.on_surface() {
                            l *= ls.wi.dot(pt.ns).abs();
                        }
                        if !l.is_black() {
                            l *= self.tr(t, pt, &v);
                        }
                        sampled = Some(v);
                    }
                }
            }
        } else {
            let (qs, pt) = (&light[s - 1], &cam[tt - 1]);
            if qs.connectible(lights) && pt.connectible(lights) {
                l = qs.beta
                    * qs.f(pt, TransportMode::Importance)
                    * pt.f(qs, TransportMode::Radiance)
                    * pt.beta;
                if !l.is_black() {
                    let d = qs.p - pt.p;
                    let d2 = d.length_squared();
                    let mut g = 1.0 / d2;
                    let dn = d / d2.sqrt();
                    if qs.on_surface() {
                        g *= qs.ns.dot(dn).abs();
                    }
                    if pt.on_surface() {
                        g *= pt.ns.dot(dn).abs();
                    }
                    l *= self.tr(t, pt, qs) * g;
                }
            }
        }
        if l.is_black() || !l.is_finite() {
            return (Rgb::BLACK, raster);
        }
        let w = self.mis_weight(ctx, light, cam, sampled.as_ref(), s, tt, scratch);
        (l * w, raster)
    }

    /// pbrt-v4 `MISWeight`: the balance heuristic over all strategies that could have made
    /// this path, from the ratios of reverse to forward densities along it.
    #[allow(clippy::too_many_arguments)]
    fn mis_weight(
        &self,
        ctx: &Ctx,
        light: &[Vertex],
        cam: &[Vertex],
        sampled: Option<&Vertex>,
        s: usize,
        tt: usize,
        (cv, lv): &mut Scratch,
    ) -> f32 {
        if s + tt == 2 {
            return 1.0;
        }
        let lights = &ctx.scene().lights;
        // The vertices as this strategy sees them: the sampled endpoint replaces its
        // subpath's last vertex.
        let qs: Option<&Vertex> = match (s, sampled) {
            (0, _) => None,
            (1, Some(v)) => Some(v),
            _ => Some(&light[s - 1]),
        };
        let pt: Option<&Vertex> = match (tt, sampled) {
            (0, _) => None,
            (1, Some(v)) if s != 1 => Some(v),
            _ => Some(&cam[tt - 1]),
        };
        let qs_minus = (s > 1).then(|| &light[s - 2]);
        let pt_minus = (tt > 1).then(|| &cam[tt - 2]);

        // (pdf_fwd, pdf_rev, delta) of both subpaths, with this strategy's updates.
        cv.clear();
        cv.extend(cam[..tt].iter().map(|v| (v.pdf_fwd, v.pdf_rev, v.delta)));
        lv.clear();
        lv.extend(light[..s].iter().map(|v| (v.pdf_fwd, v.pdf_rev, v.delta)));
        if let Some(q) = &qs {
            lv[s - 1] = (q.pdf_fwd, q.pdf_rev, false);
        }
        if let Some(p) = &pt {
            cv[tt - 1] = (p.pdf_fwd, p.pdf_rev, false);
        }
        if let Some(p) = &pt {
            cv[tt - 1].1 = match (&qs, pt_minus) {
                (Some(q), _) => ctx.pdf(q, qs_minus, p),
                (None, Some(pm)) => ctx.pdf_light_origin(p, pm),
                (None, None) => 0.0,
            };
        }
        if let (Some(p), Some(pm)) = (&pt, pt_minus) {
            cv[tt - 2].1 = match &qs {
                Some(q) => ctx.pdf(p, Some(q), pm),
                None => ctx.pdf_light(p, pm),
            };
        }
        if let (Some(q), Some(p)) = (&qs, &pt) {
            lv[s - 1].1 = ctx.pdf(p, pt_minus, q);
        }
        if let (Some(q), Some(qm), Some(p)) = (&qs, qs_minus, &pt) {
            lv[s - 2].1 = ctx.pdf(q, Some(p), qm);
        }

        let remap0 = |f: f32| if f != 0.0 { f } else { 1.0 };
        let mut sum = 0.0f32;
        let mut ri = 1.0f32;
        for i in (1..tt).rev() {
            ri *= remap0(cv[i].1) / remap0(cv[i].0);
            if !cv[i].2 && !cv[i - 1].2 {
                sum += ri;
            }
        }
        ri = 1.0;
        for i in (0..s).rev() {
            ri *= remap0(lv[i].1) / remap0(lv[i].0);
            let delta_light_vertex = if i > 0 {
                lv[i - 1].2
            } else {
                match &qs {
                    Some(q) if s == 1 => q.is_delta_light(lights),
                    _ => light[0].is_delta_light(lights),
                }
            };
            if !lv[i].2 && !delta_light_vertex {
                sum += ri;
            }
        }
        1.0 / (1.0 + sum)
    }
}
