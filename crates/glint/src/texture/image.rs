//! pbrt-v4 `imagemap`: an image looked up through a MIP map, "scale"d and optionally
//! "invert"ed (pbrt-v4 `SpectrumImageTexture` / `FloatImageTexture`).

use super::{MipMap, TextureEvalContext, TextureMapping2D};
use crate::math::Rgb;
use glam::Vec2;
use std::sync::Arc;

#[derive(Clone, Debug)]
pub struct ImageTexture {
    pub mapping: TextureMapping2D,
    pub mipmap: Arc<MipMap>,
    /// "scale" 1.
    pub scale: f32,
    /// "invert" false: 1 − value (after scaling), clamped at zero.
    pub invert: bool,
}

impl ImageTexture {
    #[inline]
    pub fn evaluate(&self, ctx: &TextureEvalContext) -> Rgb {
        let mut c = self.mapping.map(ctx);
        // Images are stored top row first; t runs upwards.
        c.st.y = 1.0 - c.st.y;
        let v = self
            .mipmap
            .filter(c.st, Vec2::new(c.dsdx, c.dtdx), Vec2::new(c.dsdy, c.dtdy))
            * self.scale;
        let v = if self.invert { Rgb::WHITE - v } else { v };
        v.map(|x| x.max(0.0))
    }
}
