//! Uniform environment light (pbrt-v4 `UniformInfiniteLight`).

use super::LightLiSample;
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

    pub fn phi(&self, scene_radius: f32) -> Rgb {
        self.l * (4.0 * PI * PI * scene_radius * scene_radius)
    }
}
