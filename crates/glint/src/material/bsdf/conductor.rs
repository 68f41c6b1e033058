//! Smooth conductors: perfect specular reflection weighted by the complex Fresnel term
//! (pbrt-v4 `ConductorBxDF` with α = 0).

use super::{fresnel::fr_complex_rgb, BsdfSample, LobeKind};
use crate::math::Rgb;
use glam::Vec3;

#[derive(Clone, Copy, Debug)]
pub struct ConductorBxdf {
    pub eta: Rgb,
    pub k: Rgb,
}

impl ConductorBxdf {
    /// pbrt-v4's artist-friendly path: a reflectance r becomes η = 1, k = 2√r/√(1−r),
    /// which reproduces r at normal incidence.
    pub fn from_reflectance(r: Rgb) -> ConductorBxdf {
        let r = r.map(|x| x.clamp(0.0, 0.9999));
        ConductorBxdf {
            eta: Rgb::WHITE,
            k: r.map(|x| 2.0 * x.sqrt() / (1.0 - x).max(0.0).sqrt()),
        }
    }

    #[inline]
    pub fn f(&self, _wo: Vec3, _wi: Vec3) -> Rgb {
        Rgb::BLACK
    }

    #[inline]
    pub fn sample_f(&self, wo: Vec3) -> Option<BsdfSample> {
        let wi = Vec3::new(-wo.x, -wo.y, wo.z);
        let f = fr_complex_rgb(wi.z.abs(), self.eta, self.k) / wi.z.abs();
        Some(BsdfSample {
            f,
            wi,
            pdf: 1.0,
            kind: LobeKind::SpecularReflection,
            eta: 1.0,
        })
    }
}
