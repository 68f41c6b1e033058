//! pbrt-v4 `dielectric`: glass-like interfaces with index of refraction η.

use super::bsdf::{Bxdf, DielectricBxdf};

#[derive(Clone, Debug)]
pub struct DielectricMaterial {
    pub eta: f32,
}

impl DielectricMaterial {
    #[inline]
    pub fn bxdf(&self) -> Bxdf {
        Bxdf::Dielectric(DielectricBxdf { eta: self.eta })
    }
}
