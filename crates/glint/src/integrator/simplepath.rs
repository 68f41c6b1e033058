//! pbrt-v4's `SimplePathIntegrator`: the plain path-tracing estimator, kept as a cross-check
//! for `path`. Optionally samples one light uniformly at each vertex ("samplelights") and
//! counts emission only where light sampling could not have found it; no MIS, no Russian
//! roulette.

use super::Tracer;
use crate::geometry::Ray;
use crate::light::LightSampleContext;
use crate::material::TransportMode;
use crate::math::Rgb;
use crate::sampler::Sampler;

#[derive(Clone, Debug)]
pub struct SimplePathIntegrator {
    pub max_depth: u32,
    pub sample_lights: bool,
}

impl SimplePathIntegrator {
    pub fn li(&self, t: &mut Tracer, camera_ray: &Ray, sampler: &mut Sampler) -> Rgb {
        let scene = t.scene;
        let mut l = Rgb::BLACK;
        let mut beta = Rgb::WHITE;
        let mut ray = *camera_ray;
        let mut depth = 0u32;
        // Emission is added on a hit unless a light sample at the previous vertex already
        // accounted for it (pbrt-v4's `specularBounce || !sampleLights`).
        let mut count_emission = true;
        loop {
            let Some(mut si) = t.intersect(&ray, f32::INFINITY) else {
                if count_emission {
                    l += beta * scene.escaped(ray.d);
                }
                break;
            };
            if count_emission && si.area_light != u32::MAX {
                l += beta * scene.lights[si.area_light as usize].l(si.n, si.uv, si.wo);
            }
            let m = scene.material_at(&si);
            let Some(bsdf) = m.bsdf(&mut si) else {
                ray = si.spawn_ray(ray.d);
                continue;
            };
            if depth == self.max_depth {
                break;
            }
            depth += 1;

            if self.sample_lights && !scene.lights.is_empty() {
                // One light, chosen uniformly.
                let n = scene.lights.len();
                let ul = sampler.get_1d();
                let u = sampler.get_2d();
                let li = ((ul * n as f32) as usize).min(n - 1);
                let ctx = LightSampleContext::from_interaction(&si);
                if let Some(ls) = scene.lights[li].sample_li(&ctx, u, &scene.shapes) {
                    let f = bsdf.f(si.wo, ls.wi, TransportMode::Radiance) * ls.wi.dot(si.ns).abs();
                    if !f.is_black() && t.unoccluded(&si, &ls) {
                        l += beta * f * ls.l * (n as f32 / ls.pdf);
                    }
                }
            }

            let uc = sampler.get_1d();
            let u = sampler.get_2d();
            let Some(bs) = bsdf.sample_f(si.wo, uc, u, TransportMode::Radiance) else {
                break;
            };
            beta *= bs.f * bs.wi.dot(si.ns).abs() / bs.pdf;
            count_emission = bs.kind.is_specular() || !self.sample_lights;
            t.counters.indirect_rays += 1;
            ray = si.spawn_ray(bs.wi);
            if beta.is_black() {
                break;
            }
        }
        l
    }
}
