//! pbrt-v4 `conductor`: metals given by complex index η + ik, or by a reflectance, on a
//! smooth or Trowbridge–Reitz rough surface.

use super::bsdf::{Bxdf, ConductorBxdf, TrowbridgeReitz};
use crate::math::Rgb;

#[derive(Clone, Debug)]
pub struct ConductorMaterial {
    pub bxdf: ConductorBxdf,
}

impl ConductorMaterial {
    /// A smooth conductor.
    pub fn new(eta: Rgb, k: Rgb, reflectance: Option<Rgb>) -> ConductorMaterial {
        Self::rough(eta, k, reflectance, TrowbridgeReitz::SMOOTH)
    }

    pub fn rough(
        eta: Rgb,
        k: Rgb,
        reflectance: Option<Rgb>,
        distrib: TrowbridgeReitz,
    ) -> ConductorMaterial {
        let (eta, k) = match reflectance {
            Some(r) => ConductorBxdf::eta_k_from_reflectance(r),
            None => (eta, k),
        };
        ConductorMaterial {
            bxdf: ConductorBxdf::new(eta, k, distrib),
        }
    }

    #[inline]
    pub fn bxdf(&self) -> Bxdf {
        Bxdf::Conductor(self.bxdf)
    }
}
