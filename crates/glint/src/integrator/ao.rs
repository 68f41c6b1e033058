//! Ambient occlusion (pbrt-v4 `AOIntegrator`): the fraction of the hemisphere above the first
//! hit that is open within `maxdistance`, cosine-weighted, as radiance of a white sky.

use super::Tracer;
use crate::geometry::Ray;
use crate::material::Material;
use crate::math::{sampling, Frame, Rgb, INV_PI};
use crate::sampler::Sampler;

#[derive(Clone, Debug)]
pub struct AmbientOcclusionIntegrator {
    pub cos_sample: bool,
    pub max_distance: f32,
}

impl AmbientOcclusionIntegrator {
    pub fn li(&self, t: &mut Tracer, ray: &Ray, sampler: &mut Sampler) -> Rgb {
        let mut ray = *ray;
        for _ in 0..64 {
            let Some(si) = t.intersect(&ray, f32::INFINITY) else {
                return Rgb::BLACK;
            };
            let m = t.scene.material_at(&si);
            if let Material::Interface = m {
                ray = si.spawn_ray(ray.d);
                continue;
            }
            // Face the normal towards the viewer, as pbrt-v4 does.
            let n = if si.n.dot(si.wo) < 0.0 { -si.n } else { si.n };
            let u = sampler.get_2d();
            let (local, pdf) = if self.cos_sample {
                let w = sampling::sample_cosine_hemisphere(u);
                (w, sampling::cosine_hemisphere_pdf(w.z))
            } else {
                (
                    sampling::sample_uniform_hemisphere(u),
                    sampling::uniform_hemisphere_pdf(),
                )
            };
            if pdf == 0.0 {
                return Rgb::BLACK;
            }
            let wi = Frame::from_z(n).from_local(local);
            let r = si.spawn_ray(wi);
            if t.occluded(&r, self.max_distance) {
                return Rgb::BLACK;
            }
            return Rgb::splat(wi.dot(n) * INV_PI / pdf);
        }
        Rgb::BLACK
    }
}
