//! Directional lights (pbrt-v4 `DistantLight`): radiance arriving from one direction.

use super::{LightLeSample, LightLiSample, LightSampleContext, SceneSphere};
use crate::math::{Rgb, PI};
use glam::{Vec2, Vec3};

#[derive(Clone, Debug)]
pub struct DistantLight {
    /// Unit direction towards the light (pbrt-v4: normalize(from − to)).
    pub w_light: Vec3,
    /// Irradiance on a surface facing the light, E.
    pub l: Rgb,
}

impl DistantLight {
    /// pbrt-v4: "illuminance" sets E on a perpendicular surface.
    pub fn new(w_light: Vec3, l: Rgb, scale: f32, illuminance: Option<f32>) -> DistantLight {
        let mut s = scale;
        if let Some(e) = illuminance.filter(|&e| e > 0.0) {
            s *= e;
        }
        DistantLight {
            w_light: w_light.normalize(),
            l: l * s,
        }
    }

    #[inline]
    pub fn sample_li(&self, ctx: &LightSampleContext) -> Option<LightLiSample> {
        Some(LightLiSample {
            l: self.l,
            wi: self.w_light,
            pdf: 1.0,
            p_light: ctx.p + self.w_light,
            p_light_error: Vec3::ZERO,
            n_light: Vec3::ZERO,
            at_infinity: true,
        })
    }

    /// pbrt-v4 `DistantLight::SampleLe`: parallel rays through the disk of the scene's
    /// radius facing the light.
    #[inline]
    pub fn sample_le(&self, u: Vec2, scene: &SceneSphere) -> Option<LightLeSample> {
        let (ray, pdf_pos) = scene.ray_through_disk(-self.w_light, u);
        Some(LightLeSample {
            l: self.l,
            ray,
            n: Vec3::ZERO,
            pdf_pos,
            pdf_dir: 1.0,
        })
    }

    pub fn phi(&self, scene_radius: f32) -> Rgb {
        self.l * (PI * scene_radius * scene_radius)
    }
}
