//! Lambertian reflection (pbrt-v4 `DiffuseBxDF`), two-sided.

use super::{same_hemisphere, BsdfSample, BxdfFlags};
use crate::math::{sampling, Rgb, INV_PI};
use glam::{Vec2, Vec3};

#[derive(Clone, Copy, Debug)]
pub struct DiffuseBxdf {
    pub r: Rgb,
}

impl DiffuseBxdf {
    #[inline]
    pub fn flags(&self) -> BxdfFlags {
        if self.r.is_black() {
            BxdfFlags::UNSET
        } else {
            BxdfFlags::DIFFUSE_REFLECTION
        }
    }
    #[inline]
    pub fn f(&self, wo: Vec3, wi: Vec3) -> Rgb {
        if !same_hemisphere(wo, wi) {
            return Rgb::BLACK;
        }
        self.r * INV_PI
    }
    #[inline]
    pub fn sample_f(&self, wo: Vec3, u: Vec2, sf: BxdfFlags) -> Option<BsdfSample> {
        if !sf.contains(BxdfFlags::REFLECTION) {
            return None;
        }
        let mut wi = sampling::sample_cosine_hemisphere(u);
        if wo.z < 0.0 {
            wi.z = -wi.z;
        }
        let pdf = sampling::cosine_hemisphere_pdf(wi.z.abs());
        Some(BsdfSample::new(
            self.r * INV_PI,
            wi,
            pdf,
            BxdfFlags::DIFFUSE_REFLECTION,
            1.0,
        ))
    }
    #[inline]
    pub fn pdf(&self, wo: Vec3, wi: Vec3, sf: BxdfFlags) -> f32 {
        if !sf.contains(BxdfFlags::REFLECTION) || !same_hemisphere(wo, wi) {
            return 0.0;
        }
        sampling::cosine_hemisphere_pdf(wi.z.abs())
    }
}
