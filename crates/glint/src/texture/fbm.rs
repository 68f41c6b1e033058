//! pbrt-v4 `fbm`: fractional Brownian motion over texture space ("octaves" 8,
//! "roughness" 0.5 = ω).

use super::noise::fbm;
use super::{TextureEvalContext, TextureMapping3D};

#[derive(Clone, Debug)]
pub struct FbmTexture {
    pub mapping: TextureMapping3D,
    pub octaves: i32,
    pub omega: f32,
}

impl FbmTexture {
    #[inline]
    pub fn evaluate(&self, ctx: &TextureEvalContext) -> f32 {
        let c = self.mapping.map(ctx);
        fbm(c.p, c.dpdx, c.dpdy, self.omega, self.octaves)
    }
}
