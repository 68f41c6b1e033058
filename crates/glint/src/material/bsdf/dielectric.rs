//! Smooth dielectric interfaces: Fresnel-weighted specular reflection and refraction, with
//! total internal reflection and the 1/η² radiance scaling on transmission (pbrt-v4
//! `DielectricBxDF`, α = 0).

use super::{fresnel, BsdfSample, LobeKind, TransportMode};
use crate::math::Rgb;
use glam::Vec3;

#[derive(Clone, Copy, Debug)]
pub struct DielectricBxdf {
    pub eta: f32,
}

impl DielectricBxdf {
    #[inline]
    pub fn f(&self, _wo: Vec3, _wi: Vec3, _mode: TransportMode) -> Rgb {
        Rgb::BLACK
    }

    #[inline]
    pub fn sample_f(&self, wo: Vec3, uc: f32, mode: TransportMode) -> Option<BsdfSample> {
        if self.eta == 1.0 {
            // Index-matched: the surface is invisible; pass straight through.
            return Some(BsdfSample {
                f: Rgb::splat(1.0 / wo.z.abs()),
                wi: -wo,
                pdf: 1.0,
                kind: LobeKind::SpecularTransmission,
                eta: 1.0,
            });
        }
        let r = fresnel::fr_dielectric(wo.z, self.eta);
        let t = 1.0 - r;
        if uc < r / (r + t) {
            let wi = Vec3::new(-wo.x, -wo.y, wo.z);
            let f = Rgb::splat(r / wi.z.abs());
            return Some(BsdfSample {
                f,
                wi,
                pdf: r / (r + t),
                kind: LobeKind::SpecularReflection,
                eta: 1.0,
            });
        }
        let (wi, etap) = fresnel::refract(wo, Vec3::Z, self.eta)?;
        let mut ft = t / wi.z.abs();
        if mode == TransportMode::Radiance {
            ft /= etap * etap;
        }
        Some(BsdfSample {
            f: Rgb::splat(ft),
            wi,
            pdf: t / (r + t),
            kind: LobeKind::SpecularTransmission,
            eta: etap,
        })
    }
}
