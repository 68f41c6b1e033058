//! pbrt-v4 `wrinkled`: turbulence over texture space ("octaves" 8, "roughness" 0.5 = ω).

use super::noise::turbulence;
use super::{TextureEvalContext, TextureMapping3D};

#[derive(Clone, Debug)]
pub struct WrinkledTexture {
    pub mapping: TextureMapping3D,
    pub octaves: i32,
    pub omega: f32,
}

impl WrinkledTexture {
    #[inline]
    pub fn evaluate(&self, ctx: &TextureEvalContext) -> f32 {
        let c = self.mapping.map(ctx);
        turbulence(c.p, c.dpdx, c.dpdy, self.omega, self.octaves)
    }
}
