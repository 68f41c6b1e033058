//! Conductors (pbrt-v4 `ConductorBxDF`): the complex Fresnel term on a Trowbridge–Reitz
//! microfacet surface, or perfect specular reflection when effectively smooth.

use super::microfacet::{face_forward, reflect, TrowbridgeReitz};
use super::{fresnel::fr_complex_rgb, same_hemisphere, BsdfSample, BxdfFlags};
use crate::math::Rgb;
use glam::{Vec2, Vec3};

#[derive(Clone, Copy, Debug)]
pub struct ConductorBxdf {
    pub eta: Rgb,
    pub k: Rgb,
    pub distrib: TrowbridgeReitz,
}

impl ConductorBxdf {
    pub fn new(eta: Rgb, k: Rgb, distrib: TrowbridgeReitz) -> ConductorBxdf {
        ConductorBxdf { eta, k, distrib }
    }

    /// pbrt-v4's artist-friendly path: a reflectance r becomes η = 1, k = 2√r/√(1−r),
    /// which reproduces r at normal incidence. Smooth; see `with_distrib`.
    pub fn from_reflectance(r: Rgb) -> ConductorBxdf {
        let (eta, k) = Self::eta_k_from_reflectance(r);
        ConductorBxdf {
            eta,
            k,
            distrib: TrowbridgeReitz::SMOOTH,
        }
    }

    pub fn eta_k_from_reflectance(r: Rgb) -> (Rgb, Rgb) {
        let r = r.map(|x| x.clamp(0.0, 0.9999));
        (
            Rgb::WHITE,
            r.map(|x| 2.0 * x.sqrt() / (1.0 - x).max(0.0).sqrt()),
        )
    }

    pub fn with_distrib(mut self, distrib: TrowbridgeReitz) -> ConductorBxdf {
        self.distrib = distrib;
        self
    }

    #[inline]
    pub fn flags(&self) -> BxdfFlags {
        if self.distrib.effectively_smooth() {
            BxdfFlags::SPECULAR_REFLECTION
        } else {
            BxdfFlags::GLOSSY_REFLECTION
        }
    }

    #[inline]
    pub fn f(&self, wo: Vec3, wi: Vec3) -> Rgb {
        if !same_hemisphere(wo, wi) || self.distrib.effectively_smooth() {
            return Rgb::BLACK;
        }
        let (cos_o, cos_i) = (wo.z.abs(), wi.z.abs());
        if cos_i == 0.0 || cos_o == 0.0 {
            return Rgb::BLACK;
        }
        let wm = wi + wo;
        if wm.length_squared() == 0.0 {
            return Rgb::BLACK;
        }
        let wm = wm.normalize();
        let fr = fr_complex_rgb(wo.dot(wm).abs(), self.eta, self.k);
        fr * (self.distrib.d(wm) * self.distrib.g(wo, wi) / (4.0 * cos_i * cos_o))
    }

    #[inline]
    pub fn sample_f(&self, wo: Vec3, u: Vec2, sf: BxdfFlags) -> Option<BsdfSample> {
        if !sf.contains(BxdfFlags::REFLECTION) {
            return None;
        }
        if self.distrib.effectively_smooth() {
            let wi = Vec3::new(-wo.x, -wo.y, wo.z);
            let f = fr_complex_rgb(wi.z.abs(), self.eta, self.k) / wi.z.abs();
            return Some(BsdfSample::new(
                f,
                wi,
                1.0,
                BxdfFlags::SPECULAR_REFLECTION,
                1.0,
            ));
        }
        if wo.z == 0.0 {
            return None;
        }
        let wm = self.distrib.sample_wm(wo, u);
        let wi = reflect(wo, wm);
        if !same_hemisphere(wo, wi) {
            return None;
        }
        let pdf = self.distrib.pdf(wo, wm) / (4.0 * wo.dot(wm).abs());
        let (cos_o, cos_i) = (wo.z.abs(), wi.z.abs());
        if cos_i == 0.0 || cos_o == 0.0 {
            return None;
        }
        let fr = fr_complex_rgb(wo.dot(wm).abs(), self.eta, self.k);
        let f = fr * (self.distrib.d(wm) * self.distrib.g(wo, wi) / (4.0 * cos_i * cos_o));
        Some(BsdfSample::new(
            f,
            wi,
            pdf,
            BxdfFlags::GLOSSY_REFLECTION,
            1.0,
        ))
    }

    #[inline]
    pub fn pdf(&self, wo: Vec3, wi: Vec3, sf: BxdfFlags) -> f32 {
        if !sf.contains(BxdfFlags::REFLECTION)
            || !same_hemisphere(wo, wi)
            || self.distrib.effectively_smooth()
        {
            return 0.0;
        }
        let wm = wo + wi;
        if wm.length_squared() == 0.0 {
            return 0.0;
        }
        let wm = face_forward(wm.normalize(), Vec3::Z);
        self.distrib.pdf(wo, wm) / (4.0 * wo.dot(wm).abs())
    }
}
