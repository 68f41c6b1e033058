//! Spot lights (pbrt-v4 `SpotLight`): a point light restricted to a cone with a smooth
//! falloff between `coneangle − conedelta` and `coneangle`.

use super::{LightLeSample, LightLiSample, LightSampleContext};
use crate::geometry::Ray;
use crate::math::{sampling, Frame, Rgb, PI};
use glam::{Vec2, Vec3};

#[derive(Clone, Debug)]
pub struct SpotLight {
    pub p: Vec3,
    /// Unit axis of the cone (world space).
    pub axis: Vec3,
    pub i: Rgb,
    pub cos_falloff_start: f32,
    pub cos_falloff_end: f32,
}

fn smooth_step(x: f32, a: f32, b: f32) -> f32 {
    if a == b {
        return if x < a { 0.0 } else { 1.0 };
    }
    let t = ((x - a) / (b - a)).clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

impl SpotLight {
    pub fn new(
        p: Vec3,
        axis: Vec3,
        i: Rgb,
        scale: f32,
        power: Option<f32>,
        cone_angle: f32,
        cone_delta: f32,
    ) -> SpotLight {
        let cos_falloff_end = cone_angle.to_radians().cos();
        let cos_falloff_start = (cone_angle - cone_delta).to_radians().cos();
        let mut s = scale;
        if let Some(phi) = power.filter(|&p| p > 0.0) {
            // pbrt-v4: the flux of the smooth-stepped cone.
            let k_e = 2.0
                * PI
                * ((1.0 - cos_falloff_start) + (cos_falloff_start - cos_falloff_end) / 2.0);
            s *= phi / k_e;
        }
        SpotLight {
            p,
            axis: axis.normalize(),
            i: i * s,
            cos_falloff_start,
            cos_falloff_end,
        }
    }

    #[inline]
    pub fn intensity(&self, w_from_light: Vec3) -> Rgb {
        self.i
            * smooth_step(
                w_from_light.dot(self.axis),
                self.cos_falloff_end,
                self.cos_falloff_start,
            )
    }

    #[inline]
    pub fn sample_li(&self, ctx: &LightSampleContext) -> Option<LightLiSample> {
        let d = self.p - ctx.p;
        let dist2 = d.length_squared();
        if dist2 == 0.0 {
            return None;
        }
        let wi = d / dist2.sqrt();
        Some(LightLiSample {
            l: self.intensity(-wi) / dist2,
            wi,
            pdf: 1.0,
            p_light: self.p,
            p_light_error: Vec3::ZERO,
            n_light: Vec3::ZERO,
            at_infinity: false,
        })
    }

    /// pbrt-v4 `SpotLight::SampleLe`: a direction uniform in the whole cone, weighted by
    /// the falloff.
    #[inline]
    pub fn sample_le(&self, u: Vec2) -> Option<LightLeSample> {
        let w = Frame::from_z(self.axis)
            .from_local(sampling::sample_uniform_cone(u, self.cos_falloff_end));
        Some(LightLeSample {
            l: self.intensity(w),
            ray: Ray::new(self.p, w),
            n: Vec3::ZERO,
            pdf_pos: 1.0,
            pdf_dir: sampling::uniform_cone_pdf(self.cos_falloff_end),
        })
    }

    pub fn phi(&self) -> Rgb {
        self.i
            * (2.0
                * PI
                * ((1.0 - self.cos_falloff_start)
                    + (self.cos_falloff_start - self.cos_falloff_end) / 2.0))
    }
}
