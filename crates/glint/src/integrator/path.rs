//! Unidirectional path tracing with next-event estimation and multiple importance sampling
//! (Veach 1997 ch. 9; pbrt-v4 `PathIntegrator`, whose depth counting and Russian roulette it
//! follows: emission is collected at vertices 1…maxdepth+1, light samples at 1…maxdepth).

use super::{EmissionMis, Tracer};
use crate::geometry::{Ray, SurfaceInteraction};
use crate::light::LightSampleContext;
use crate::material::{Bsdf, TransportMode};
use crate::math::{sampling::power_heuristic, Rgb};
use crate::sampler::Sampler;

#[derive(Clone, Debug)]
pub struct PathIntegrator {
    pub max_depth: u32,
    pub regularize: bool,
}

impl PathIntegrator {
    pub fn li(&self, t: &mut Tracer, camera_ray: &Ray, sampler: &mut Sampler) -> Rgb {
        let scene = t.scene;
        let mut l = Rgb::BLACK;
        let mut beta = Rgb::WHITE;
        let mut ray = *camera_ray;
        let mut depth = 0u32;
        let mut specular_bounce = false;
        let mut eta_scale = 1.0f32;
        let mut prev_ctx: Option<LightSampleContext> = None;
        let mut prev_pdf = 0.0f32;
        let mut any_non_specular = false;
        loop {
            let mis = EmissionMis {
                unweighted: depth == 0 || specular_bounce,
                prev: prev_ctx.as_ref(),
                prev_pdf,
            };
            // Borrowed in place: moving the interaction out of the Option copies it.
            let mut hit = t.intersect(&ray, f32::INFINITY);
            let Some(si) = hit.as_mut() else {
                l += beta * mis.escaped(scene, &ray);
                break;
            };
            l += beta * mis.area(scene, &ray, si);
            let m = scene.material_at(si);
            let Some(mut bsdf) = m.bsdf(si) else {
                // Interface: continue through without counting a bounce.
                ray = si.spawn_ray(ray.d);
                continue;
            };
            if depth == self.max_depth {
                break;
            }
            depth += 1;
            // pbrt-v4 "regularize": widen near-specular lobes after a diffuse or glossy
            // bounce, trading bias for fewer fireflies from caustic paths.
            if self.regularize && any_non_specular {
                bsdf.regularize();
            }

            if !bsdf.bxdf.is_specular() {
                l += beta * sample_ld(t, si, &bsdf, sampler);
            }

            let uc = sampler.get_1d();
            let u = sampler.get_2d();
            let Some(bs) = bsdf.sample_f(si.wo, uc, u, TransportMode::Radiance) else {
                break;
            };
            beta *= bs.f * bs.wi.dot(si.ns).abs() / bs.pdf;
            // Layered BSDFs return a sampling weight whose pdf is only proportional to the
            // true density; MIS needs the density itself.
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
            prev_ctx = Some(LightSampleContext::from_interaction(si));
            t.counters.indirect_rays += 1;
            ray = si.spawn_ray(bs.wi);

            // Russian roulette on the throughput with the radiance scaling of refraction
            // removed (pbrt-v4), after the first two vertices.
            let rr_beta = beta * eta_scale;
            let max = rr_beta.max_component();
            if max < 1.0 && depth > 1 {
                let q = (1.0 - max).max(0.0);
                if sampler.get_1d() < q {
                    break;
                }
                beta /= 1.0 - q;
            }
            if beta.is_black() {
                break;
            }
        }
        l
    }
}

/// One light sample with MIS against BSDF sampling (pbrt-v4 `PathIntegrator::SampleLd`).
pub fn sample_ld(
    t: &mut Tracer,
    si: &SurfaceInteraction,
    bsdf: &Bsdf,
    sampler: &mut Sampler,
) -> Rgb {
    let scene = t.scene;
    let ctx = LightSampleContext::from_interaction(si);
    let ul = sampler.get_1d();
    let u = sampler.get_2d();
    let Some((li, p_choose)) = scene.light_sampler.sample(&ctx, ul) else {
        return Rgb::BLACK;
    };
    let light = &scene.lights[li as usize];
    let Some(ls) = light.sample_li_mis(&ctx, u, &scene.shapes) else {
        return Rgb::BLACK;
    };
    let f = bsdf.f(si.wo, ls.wi, TransportMode::Radiance) * ls.wi.dot(si.ns).abs();
    if f.is_black() || !t.unoccluded(si, &ls) {
        return Rgb::BLACK;
    }
    let p_l = p_choose * ls.pdf;
    if light.is_delta() {
        f * ls.l / p_l
    } else {
        let p_b = bsdf.pdf(si.wo, ls.wi);
        f * ls.l * (power_heuristic(1.0, p_l, 1.0, p_b) / p_l)
    }
}
