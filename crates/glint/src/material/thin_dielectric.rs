//! pbrt-v4 `thindielectric`: a thin slab of glass (windows, bubbles).

use super::bsdf::{Bxdf, ThinDielectricBxdf};

#[derive(Clone, Debug)]
pub struct ThinDielectricMaterial {
    pub eta: f32,
}

impl ThinDielectricMaterial {
    #[inline]
    pub fn bxdf(&self) -> Bxdf {
        Bxdf::ThinDielectric(ThinDielectricBxdf { eta: self.eta })
    }
}
