//! pbrt-v4 `windy`: wave height (fBm, 6 octaves) scaled by a slowly varying wind strength
//! (fBm at 1/10 the frequency, 3 octaves).

use super::noise::fbm;
use super::{TextureEvalContext, TextureMapping3D};

#[derive(Clone, Debug)]
pub struct WindyTexture {
    pub mapping: TextureMapping3D,
}

impl WindyTexture {
    #[inline]
    pub fn evaluate(&self, ctx: &TextureEvalContext) -> f32 {
        let c = self.mapping.map(ctx);
        let wind = fbm(0.1 * c.p, 0.1 * c.dpdx, 0.1 * c.dpdy, 0.5, 3);
        let wave = fbm(c.p, c.dpdx, c.dpdy, 0.5, 6);
        wind.abs() * wave
    }
}
