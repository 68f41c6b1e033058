//! Lambertian reflection and transmission (pbrt-v4 `DiffuseTransmissionBxDF`).

use super::{same_hemisphere, BsdfSample, BxdfFlags};
use crate::math::{sampling, Rgb, INV_PI};
use glam::{Vec2, Vec3};

#[derive(Clone, Copy, Debug)]
pub struct DiffuseTransmissionBxdf {
    pub r: Rgb,
    pub t: Rgb,
}

impl DiffuseTransmissionBxdf {
    #[inline]
    pub fn flags(&self) -> BxdfFlags {
        let mut fl = BxdfFlags::UNSET;
        if !self.r.is_black() {
            fl = fl | BxdfFlags::DIFFUSE_REFLECTION;
        }
        if !self.t.is_black() {
            fl = fl | BxdfFlags::DIFFUSE_TRANSMISSION;
        }
        fl
    }
    #[inline]
    pub fn f(&self, wo: Vec3, wi: Vec3) -> Rgb {
        if same_hemisphere(wo, wi) {
            self.r * INV_PI
        } else {
            self.t * INV_PI
        }
    }
    #[inline]
    fn probs(&self, sf: BxdfFlags) -> (f32, f32) {
        let mut pr = self.r.max_component();
        let mut pt = self.t.max_component();
        if !sf.contains(BxdfFlags::REFLECTION) {
            pr = 0.0;
        }
        if !sf.contains(BxdfFlags::TRANSMISSION) {
            pt = 0.0;
        }
        (pr, pt)
    }
    #[inline]
    pub fn sample_f(&self, wo: Vec3, uc: f32, u: Vec2, sf: BxdfFlags) -> Option<BsdfSample> {
        let (pr, pt) = self.probs(sf);
        if pr == 0.0 && pt == 0.0 {
            return None;
        }
        let mut wi = sampling::sample_cosine_hemisphere(u);
        if uc < pr / (pr + pt) {
            if wo.z < 0.0 {
                wi.z = -wi.z;
            }
            let pdf = sampling::cosine_hemisphere_pdf(wi.z.abs()) * pr / (pr + pt);
            Some(BsdfSample::new(
                self.f(wo, wi),
                wi,
                pdf,
                BxdfFlags::DIFFUSE_REFLECTION,
                1.0,
            ))
        } else {
            if wo.z > 0.0 {
                wi.z = -wi.z;
            }
            let pdf = sampling::cosine_hemisphere_pdf(wi.z.abs()) * pt / (pr + pt);
            Some(BsdfSample::new(
                self.f(wo, wi),
                wi,
                pdf,
                BxdfFlags::DIFFUSE_TRANSMISSION,
                1.0,
            ))
        }
    }
    #[inline]
    pub fn pdf(&self, wo: Vec3, wi: Vec3, sf: BxdfFlags) -> f32 {
        let (pr, pt) = self.probs(sf);
        if pr == 0.0 && pt == 0.0 {
            return 0.0;
        }
        let c = sampling::cosine_hemisphere_pdf(wi.z.abs());
        if same_hemisphere(wo, wi) {
            pr / (pr + pt) * c
        } else {
            pt / (pr + pt) * c
        }
    }
}
