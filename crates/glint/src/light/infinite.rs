//! Uniform environment light (pbrt-v4 `UniformInfiniteLight`).

use super::{LightLeSample, LightLiSample, SceneSphere};
use crate::math::{sampling, Rgb, PI};
use glam::{Vec2, Vec3};

#[derive(Clone, Debug)]
pub struct UniformInfiniteLight {
    pub l: Rgb,
}

impl UniformInfiniteLight {
    /// pbrt-v4: "illuminance" E sets the irradiance on an upward surface, E = π L.
    pub fn new(l: Rgb, scale: f32, illuminance: Option<f32>) -> UniformInfiniteLight {
        let mut s = scale;
        if let Some(e) = illuminance.filter(|&e| e > 0.0) {
            s *= e / PI;
        }
        UniformInfiniteLight { l: l * s }
    }

    #[inline]
    pub fn sample_li(&self, u: Vec2) -> Option<LightLiSample> {
        let wi = sampling::sample_uniform_sphere(u);
        Some(LightLiSample {
            l: self.l,
            wi,
            pdf: sampling::uniform_sphere_pdf(),
            p_light: Vec3::ZERO,
            p_light_error: Vec3::ZERO,
            n_light: Vec3::ZERO,
            at_infinity: true,
        })
    }

    #[inline]
    pub fn pdf_li(&self, _wi: Vec3) -> f32 {
        sampling::uniform_sphere_pdf()
    }

    #[inline]
    pub fn le(&self, _d: Vec3) -> Rgb {
        self.l
    }

    /// pbrt-v4 `UniformInfiniteLight::SampleLe`: a uniform direction, entering through
    /// the disk of the scene's radius facing it.
    #[inline]
    pub fn sample_le(&self, u1: Vec2, u2: Vec2, scene: &SceneSphere) -> Option<LightLeSample> {
        let wi = sampling::sample_uniform_sphere(u1);
        let (ray, pdf_pos) = scene.ray_through_disk(-wi, u2);
        Some(LightLeSample {
            l: self.l,
            ray,
            n: Vec3::ZERO,
            pdf_pos,
            pdf_dir: sampling::uniform_sphere_pdf(),
        })
    }

    pub fn phi(&self, scene_radius: f32) -> Rgb {
        self.l * (4.0 * PI * PI * scene_radius * scene_radius)
    }
}
