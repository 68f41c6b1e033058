//! Isotropic point lights (pbrt-v4 `PointLight`): radiant intensity I, falling off as 1/r².

use super::{LightLeSample, LightLiSample, LightSampleContext};
use crate::geometry::Ray;
use crate::math::{sampling, Rgb, PI};
use glam::{Vec2, Vec3};

#[derive(Clone, Debug)]
pub struct PointLight {
    pub p: Vec3,
    /// Intensity with `scale` (and `power`) already applied.
    pub i: Rgb,
}

impl PointLight {
    /// pbrt-v4: "power" sets the total flux, Φ = 4π I.
    pub fn new(p: Vec3, i: Rgb, scale: f32, power: Option<f32>) -> PointLight {
        let mut s = scale;
        if let Some(phi) = power.filter(|&p| p > 0.0) {
            s *= phi / (4.0 * PI);
        }
        PointLight { p, i: i * s }
    }

    #[inline]
    pub fn sample_li(&self, ctx: &LightSampleContext) -> Option<LightLiSample> {
        let d = self.p - ctx.p;
        let dist2 = d.length_squared();
        if dist2 == 0.0 {
            return None;
        }
        Some(LightLiSample {
            l: self.i / dist2,
            wi: d / dist2.sqrt(),
            pdf: 1.0,
            p_light: self.p,
            p_light_error: Vec3::ZERO,
            n_light: Vec3::ZERO,
            at_infinity: false,
        })
    }

    /// pbrt-v4 `PointLight::SampleLe`: a uniformly distributed direction.
    #[inline]
    pub fn sample_le(&self, u: Vec2) -> Option<LightLeSample> {
        Some(LightLeSample {
            l: self.i,
            ray: Ray::new(self.p, sampling::sample_uniform_sphere(u)),
            n: Vec3::ZERO,
            pdf_pos: 1.0,
            pdf_dir: sampling::uniform_sphere_pdf(),
        })
    }

    pub fn phi(&self) -> Rgb {
        self.i * (4.0 * PI)
    }
}
