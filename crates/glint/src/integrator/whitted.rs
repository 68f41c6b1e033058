//! Whitted ray tracing (Whitted 1980, with pbrt-v3's `WhittedIntegrator` counting): direct
//! light from every light with shadow rays at each hit, plus recursive perfect reflection and
//! refraction weighted by exact Fresnel, down to `maxdepth`.
//!
//! Depth: the camera ray has depth 0 and each specular child depth + 1; a ray is traced only
//! if its depth < maxdepth, so surface vertices 1…maxdepth are shaded.

use super::Tracer;
use crate::geometry::{Ray, SurfaceInteraction};
use crate::light::LightSampleContext;
use crate::material::{Material, TransportMode};
use crate::math::Rgb;
use crate::sampler::Sampler;

#[derive(Clone, Debug)]
pub struct WhittedIntegrator {
    pub max_depth: u32,
    /// Shadow rays per area (or infinite) light at each shaded point; delta lights need one.
    pub light_samples: u32,
}

impl WhittedIntegrator {
    pub fn li(&self, t: &mut Tracer, ray: &Ray, sampler: &mut Sampler) -> Rgb {
        if self.max_depth == 0 {
            return Rgb::BLACK;
        }
        self.trace(t, ray, 0, sampler)
    }

    fn trace(&self, t: &mut Tracer, ray: &Ray, depth: u32, sampler: &mut Sampler) -> Rgb {
        let mut ray = *ray;
        // Interfaces do not count as a bounce.
        let mut si = loop {
            let Some(si) = t.intersect(&ray, f32::INFINITY) else {
                return t.scene.escaped(ray.d);
            };
            if let Material::Interface = t.scene.materials[si.material as usize] {
                ray = si.spawn_ray(ray.d);
                continue;
            }
            break si;
        };
        let scene = t.scene;
        let mut l = Rgb::BLACK;
        if si.area_light != u32::MAX {
            l += scene.lights[si.area_light as usize].l(si.n, si.uv, si.wo);
        }
        let m = scene.material_at(&si);
        let Some(bsdf) = m.bsdf(&mut si) else {
            return l;
        };

        if !bsdf.bxdf.is_specular() {
            l += self.direct(t, &si, &bsdf, sampler);
        }

        if depth + 1 < self.max_depth {
            let (lobes, n) = bsdf.specular_lobes(si.wo, TransportMode::Radiance);
            for &(wi, weight) in &lobes[..n] {
                if weight.is_black() {
                    continue;
                }
                t.counters.indirect_rays += 1;
                let child = si.spawn_ray(wi);
                l += weight * self.trace(t, &child, depth + 1, sampler);
            }
        }
        l
    }

    /// Σ over lights of f · L · |cos θ| · V; area and infinite lights averaged over
    /// `light_samples` shadow rays.
    fn direct(
        &self,
        t: &mut Tracer,
        si: &SurfaceInteraction,
        bsdf: &crate::material::Bsdf,
        sampler: &mut Sampler,
    ) -> Rgb {
        let scene = t.scene;
        let ctx = LightSampleContext::from_interaction(si);
        let mut l = Rgb::BLACK;
        for light in &scene.lights {
            let n = if light.is_delta() {
                1
            } else {
                self.light_samples
            };
            let mut sum = Rgb::BLACK;
            for _ in 0..n {
                let u = sampler.get_2d();
                let Some(ls) = light.sample_li(&ctx, u, &scene.shapes) else {
                    continue;
                };
                let f = bsdf.f(si.wo, ls.wi, TransportMode::Radiance) * ls.wi.dot(si.ns).abs();
                if f.is_black() || !t.unoccluded(si, &ls) {
                    continue;
                }
                sum += f * ls.l / ls.pdf;
            }
            l += sum / n as f32;
        }
        l
    }
}
