//! Volumetric path tracing (pbrt-v4 `VolPathIntegrator`'s light transport: next-event
//! estimation through media and interfaces, MIS with BSDF and phase-function sampling,
//! Russian roulette; depth counts surface and medium scattering alike).
//!
//! Each ray carries the medium it is in. Along a segment through a medium a scattering
//! distance is sampled (see `medium/homogeneous.rs` for the RGB channel MIS); a scattering
//! event there samples the lights (weighted by the transmittance to them) and the
//! Henyey–Greenstein phase function, otherwise the path goes on at the surface with the
//! segment's transmittance weight. Surfaces with the interface material only change the
//! medium. Media that emit add their emission along every segment in closed form.
//!
//! A scene without media is handed to the path integrator, which computes the same thing
//! without the medium bookkeeping.

use super::{EmissionMis, PathIntegrator, Tracer};
use crate::geometry::interaction::SHADOW_EPSILON;
use crate::geometry::{Ray, SurfaceInteraction};
use crate::light::{LightLiSample, LightSampleContext};
use crate::material::bsdf::phase::HgPhase;
use crate::material::{Bsdf, TransportMode};
use crate::math::{sampling::power_heuristic, Rgb};
use crate::medium::MediumEvent;
use crate::sampler::Sampler;
use glam::Vec3;

#[derive(Clone, Debug)]
pub struct VolPathIntegrator {
    pub max_depth: u32,
    pub regularize: bool,
}

/// Where a path vertex scatters: on a surface with its BSDF, or inside a medium.
enum Vertex<'a> {
    Surface(&'a SurfaceInteraction, &'a Bsdf),
    Medium { p: Vec3, wo: Vec3, phase: HgPhase },
}

/// Interface crossings one path may make without scattering before it is dropped.
const MAX_SKIPS: u32 = 256;

impl VolPathIntegrator {
    /// The path integrator this one is in a scene without media.
    pub fn as_path(&self) -> PathIntegrator {
        PathIntegrator {
            max_depth: self.max_depth,
            regularize: self.regularize,
        }
    }

    pub fn li(&self, t: &mut Tracer, camera_ray: &Ray, sampler: &mut Sampler) -> Rgb {
        let scene = t.scene;
        if scene.media.is_empty() {
            return self.as_path().li(t, camera_ray, sampler);
        }
        let mut l = Rgb::BLACK;
        let mut beta = Rgb::WHITE;
        let mut ray = *camera_ray;
        let mut medium = scene.camera_medium;
        let mut depth = 0u32;
        let mut specular_bounce = false;
        let mut any_non_specular = false;
        let mut eta_scale = 1.0f32;
        let mut prev_ctx: Option<LightSampleContext> = None;
        let mut prev_pdf = 0.0f32;
        let mut skips = 0u32;
        loop {
            let hit = t.intersect(&ray, f32::INFINITY);
            if let Some(m) = scene.media.get(medium as usize) {
                let len = ray.d.length();
                let dist = hit.as_ref().map_or(f32::INFINITY, |s| s.t * len);
                if m.is_emissive() {
                    l += beta * m.emission(dist);
                }
                let (uc, ud) = (sampler.get_1d(), sampler.get_1d());
                match m.sample(dist, uc, ud) {
                    MediumEvent::Scatter { t: ts, weight } => {
                        beta *= weight;
                        if beta.is_black() || depth == self.max_depth {
                            break;
                        }
                        depth += 1;
                        let wo = -ray.d / len;
                        let p = ray.o + wo * -ts;
                        let phase = m.phase();
                        let v = Vertex::Medium { p, wo, phase };
                        l += beta * self.sample_ld(t, &v, medium, sampler);
                        let (wi, pdf) = phase.sample_p(wo, sampler.get_2d());
                        // Henyey–Greenstein is sampled exactly: p / pdf = 1.
                        prev_pdf = pdf;
                        specular_bounce = false;
                        any_non_specular = true;
                        prev_ctx = Some(LightSampleContext {
                            p,
                            p_error: Vec3::ZERO,
                            n: Vec3::ZERO,
                        });
                        t.counters.indirect_rays += 1;
                        ray = Ray::new(p, wi);
                        if !self.roulette(&mut beta, eta_scale, depth, sampler) {
                            break;
                        }
                        continue;
                    }
                    MediumEvent::Pass { weight } => {
                        beta *= weight;
                        if beta.is_black() {
                            break;
                        }
                    }
                }
            }
            let mis = EmissionMis {
                unweighted: depth == 0 || specular_bounce,
                prev: prev_ctx.as_ref(),
                prev_pdf,
            };
            let Some(mut si) = hit else {
                l += beta * mis.escaped(scene, &ray);
                break;
            };
            l += beta * mis.area(scene, &ray, &si);
            let m = scene.material_at(&si);
            let Some(mut bsdf) = m.bsdf(&mut si) else {
                // An interface: only the medium changes.
                skips += 1;
                if skips > MAX_SKIPS {
                    break;
                }
                medium = t.medium_after(&si, ray.d, medium);
                ray = si.spawn_ray(ray.d);
                continue;
            };
            if depth == self.max_depth {
                break;
            }
            depth += 1;
            if self.regularize && any_non_specular {
                bsdf.regularize();
            }
            if !bsdf.bxdf.is_specular() {
                let v = Vertex::Surface(&si, &bsdf);
                l += beta * self.sample_ld(t, &v, medium, sampler);
            }
            let uc = sampler.get_1d();
            let u = sampler.get_2d();
            let Some(bs) = bsdf.sample_f(si.wo, uc, u, TransportMode::Radiance) else {
                break;
            };
            beta *= bs.f * bs.wi.dot(si.ns).abs() / bs.pdf;
            prev_pdf = if bs.pdf_is_proportional {
                bsdf.pdf(si.wo, bs.wi)
            } else {
                bs.pdf
            };
            specular_bounce = bs.kind.is_specular();
            any_non_specular |= !specular_bounce;
            if bs.kind.is_transmission() {
                eta_scale *= bs.eta * bs.eta;
            }
            prev_ctx = Some(LightSampleContext::from_interaction(&si));
            t.counters.indirect_rays += 1;
            medium = t.medium_after(&si, bs.wi, medium);
            ray = si.spawn_ray(bs.wi);
            if !self.roulette(&mut beta, eta_scale, depth, sampler) {
                break;
            }
        }
        l
    }

    /// pbrt-v4's Russian roulette on the throughput with refraction's radiance scaling
    /// removed, after the first two vertices; false ends the path.
    #[inline]
    fn roulette(&self, beta: &mut Rgb, eta_scale: f32, depth: u32, sampler: &mut Sampler) -> bool {
        let max = (*beta * eta_scale).max_component();
        if max < 1.0 && depth > 1 {
            let q = (1.0 - max).max(0.0);
            if sampler.get_1d() < q {
                return false;
            }
            *beta /= 1.0 - q;
        }
        !beta.is_black()
    }

    /// One light sample at a surface or medium vertex, attenuated by the media and
    /// interfaces on the way, with MIS against BSDF or phase sampling.
    fn sample_ld(&self, t: &mut Tracer, v: &Vertex, medium: u32, sampler: &mut Sampler) -> Rgb {
        let scene = t.scene;
        let ctx = match v {
            Vertex::Surface(si, _) => LightSampleContext::from_interaction(si),
            Vertex::Medium { p, .. } => LightSampleContext {
                p: *p,
                p_error: Vec3::ZERO,
                n: Vec3::ZERO,
            },
        };
        let ul = sampler.get_1d();
        let u = sampler.get_2d();
        let Some((li, p_choose)) = scene.light_sampler.sample(&ctx, ul) else {
            return Rgb::BLACK;
        };
        let light = &scene.lights[li as usize];
        let Some(ls) = light.sample_li_mis(&ctx, u, &scene.shapes) else {
            return Rgb::BLACK;
        };
        let (f, scatter_pdf) = match v {
            Vertex::Surface(si, bsdf) => {
                let (f, pdf) = bsdf.f_pdf(si.wo, ls.wi, TransportMode::Radiance);
                (f * ls.wi.dot(si.ns).abs(), pdf)
            }
            Vertex::Medium { wo, phase, .. } => {
                let p = phase.p(*wo, ls.wi);
                (Rgb::splat(p), p)
            }
        };
        if f.is_black() {
            return Rgb::BLACK;
        }
        let tr = self.transmittance_to(t, v, &ls, medium);
        if tr.is_black() {
            return Rgb::BLACK;
        }
        let p_l = p_choose * ls.pdf;
        let w = if light.is_delta() {
            1.0
        } else {
            power_heuristic(1.0, p_l, 1.0, scatter_pdf)
        };
        f * tr * ls.l * (w / p_l)
    }

    /// Transmittance from the vertex to the light sample.
    fn transmittance_to(&self, t: &mut Tracer, v: &Vertex, ls: &LightLiSample, medium: u32) -> Rgb {
        let (ray, start_medium) = match v {
            Vertex::Surface(si, _) => {
                let m = t.medium_after(si, ls.wi, medium);
                let r = if ls.at_infinity {
                    si.spawn_ray(ls.wi)
                } else if ls.n_light == Vec3::ZERO {
                    si.spawn_ray_to(ls.p_light)
                } else {
                    si.spawn_ray_to_surface(ls.p_light, ls.p_light_error, ls.n_light)
                };
                (r, m)
            }
            Vertex::Medium { p, .. } => {
                let r = if ls.at_infinity {
                    Ray::new(*p, ls.wi)
                } else {
                    let pt = if ls.n_light == Vec3::ZERO {
                        ls.p_light
                    } else {
                        crate::geometry::offset_ray_origin(
                            ls.p_light,
                            ls.p_light_error,
                            ls.n_light,
                            *p - ls.p_light,
                        )
                    };
                    Ray::new(*p, pt - *p)
                };
                (r, medium)
            }
        };
        let t_end = if ls.at_infinity {
            f32::INFINITY
        } else {
            1.0 - SHADOW_EPSILON
        };
        t.transmittance(ray, t_end, start_medium)
    }
}
