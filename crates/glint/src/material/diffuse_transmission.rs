//! pbrt-v4 `diffusetransmission`: Lambertian reflection and transmission, both scaled by
//! "scale" and clamped to [0, 1].

use super::bsdf::{Bxdf, DiffuseTransmissionBxdf};
use crate::math::Rgb;

#[derive(Clone, Debug)]
pub struct DiffuseTransmissionMaterial {
    pub bxdf: DiffuseTransmissionBxdf,
}

impl DiffuseTransmissionMaterial {
    pub fn new(reflectance: Rgb, transmittance: Rgb, scale: f32) -> DiffuseTransmissionMaterial {
        DiffuseTransmissionMaterial {
            bxdf: DiffuseTransmissionBxdf {
                r: (reflectance * scale).map(|x| x.clamp(0.0, 1.0)),
                t: (transmittance * scale).map(|x| x.clamp(0.0, 1.0)),
            },
        }
    }

    #[inline]
    pub fn bxdf(&self) -> Bxdf {
        Bxdf::DiffuseTransmission(self.bxdf)
    }
}
