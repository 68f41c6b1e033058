//! A thin dielectric slab (pbrt-v4 `ThinDielectricBxDF`): specular reflection and
//! straight-through transmission, with the inter-reflections inside the slab summed in
//! closed form: R' = R + T²R/(1 − R²), T' = 1 − R'.

use super::{fresnel, BsdfSample, BxdfFlags};
use crate::math::Rgb;
use glam::Vec3;

#[derive(Clone, Copy, Debug)]
pub struct ThinDielectricBxdf {
    pub eta: f32,
}

impl ThinDielectricBxdf {
    #[inline]
    pub fn flags(&self) -> BxdfFlags {
        BxdfFlags::REFLECTION | BxdfFlags::TRANSMISSION | BxdfFlags::SPECULAR
    }

    /// (R', T') for the slab at |cos θ|.
    #[inline]
    pub fn r_t(&self, abs_cos: f32) -> (f32, f32) {
        let mut r = fresnel::fr_dielectric(abs_cos, self.eta);
        let mut t = 1.0 - r;
        if r < 1.0 {
            r += t * t * r / (1.0 - r * r);
            t = 1.0 - r;
        }
        (r, t)
    }

    #[inline]
    pub fn sample_f(&self, wo: Vec3, uc: f32, sf: BxdfFlags) -> Option<BsdfSample> {
        let (r, t) = self.r_t(wo.z.abs());
        let (pr, pt) = super::lobe_probabilities(r, t, sf)?;
        if uc < pr / (pr + pt) {
            let wi = Vec3::new(-wo.x, -wo.y, wo.z);
            Some(BsdfSample::new(
                Rgb::splat(r / wi.z.abs()),
                wi,
                pr / (pr + pt),
                BxdfFlags::SPECULAR_REFLECTION,
                1.0,
            ))
        } else {
            let wi = -wo;
            Some(BsdfSample::new(
                Rgb::splat(t / wi.z.abs()),
                wi,
                pt / (pr + pt),
                BxdfFlags::SPECULAR_TRANSMISSION,
                1.0,
            ))
        }
    }
}
