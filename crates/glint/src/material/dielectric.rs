//! pbrt-v4 `dielectric`: glass-like interfaces with index of refraction η, smooth or
//! Trowbridge–Reitz rough.

use super::bsdf::{Bxdf, DielectricBxdf, TrowbridgeReitz};

#[derive(Clone, Debug)]
pub struct DielectricMaterial {
    pub eta: f32,
    pub distrib: TrowbridgeReitz,
}

impl DielectricMaterial {
    /// A smooth dielectric.
    pub fn smooth(eta: f32) -> DielectricMaterial {
        DielectricMaterial {
            eta,
            distrib: TrowbridgeReitz::SMOOTH,
        }
    }

    #[inline]
    pub fn bxdf(&self) -> Bxdf {
        Bxdf::Dielectric(DielectricBxdf::new(self.eta, self.distrib))
    }
}
