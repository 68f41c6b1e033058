//! pbrt-v4 `coateddiffuse` and `coatedconductor`: a dielectric coating over a diffuse or
//! conductor base, with an optional scattering medium between (see `bsdf/layered.rs`).

use super::bsdf::{Bxdf, CoatedConductorBxdf, CoatedDiffuseBxdf};

#[derive(Clone, Debug)]
pub struct CoatedDiffuseMaterial {
    pub bxdf: CoatedDiffuseBxdf,
}

impl CoatedDiffuseMaterial {
    #[inline]
    pub fn bxdf(&self) -> Bxdf {
        Bxdf::CoatedDiffuse(self.bxdf)
    }
}

#[derive(Clone, Debug)]
pub struct CoatedConductorMaterial {
    pub bxdf: CoatedConductorBxdf,
}

impl CoatedConductorMaterial {
    #[inline]
    pub fn bxdf(&self) -> Bxdf {
        Bxdf::CoatedConductor(self.bxdf)
    }
}
