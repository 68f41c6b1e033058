//! pbrt-v4 `conductor`: metals given by complex index η + ik, or by a reflectance.

use super::bsdf::{Bxdf, ConductorBxdf};
use crate::math::Rgb;

#[derive(Clone, Debug)]
pub struct ConductorMaterial {
    pub bxdf: ConductorBxdf,
}

impl ConductorMaterial {
    pub fn new(eta: Rgb, k: Rgb, reflectance: Option<Rgb>) -> ConductorMaterial {
        let bxdf = match reflectance {
            Some(r) => ConductorBxdf::from_reflectance(r),
            None => ConductorBxdf { eta, k },
        };
        ConductorMaterial { bxdf }
    }

    #[inline]
    pub fn bxdf(&self) -> Bxdf {
        Bxdf::Conductor(self.bxdf)
    }
}
