//! pbrt-v4 `diffuse`: Lambertian reflectance.

use super::bsdf::{Bxdf, DiffuseBxdf};
use crate::math::Rgb;

#[derive(Clone, Debug)]
pub struct DiffuseMaterial {
    pub reflectance: Rgb,
}

impl DiffuseMaterial {
    #[inline]
    pub fn bxdf(&self) -> Bxdf {
        Bxdf::Diffuse(DiffuseBxdf {
            r: self.reflectance.map(|x| x.clamp(0.0, 1.0)),
        })
    }
}
