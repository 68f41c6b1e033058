//! An image's alpha channel as a float texture: the cut-outs of glTF `alphaMode` and MTL
//! `map_d`. Not a pbrt-v4 texture. What pbrt-v4 does with an RGBA file (src/pbrt/util/
//! mipmap.cpp, image.cpp): `MIPMap::CreateFromFile` keeps R, G, B, A only when some alpha
//! is not 1 (else R, G, B); a float `imagemap` (`FloatImageTexture`) filters through
//! `MIPMap::Texel<Float>` / `Bilerp<Float>`, which read channel 0, i.e. red (Y for grey
//! files). (`ReadPNG` keeps A for RGBA PNGs in current pbrt-v4 and drops it in older
//! revisions; grey+alpha PNGs are read as grey.) So pbrt-v4 never cuts out by an image's
//! alpha: the pbrt reader keeps building `ImageTexture`s (channel 0), and this type
//! exists for the formats that define alpha. pbrt-v4 passes 8-bit alpha
//! through the image's colour encoding like the colour channels (`Image::GetChannels`);
//! glint does not: alpha is coverage, read as a/255. The lookup is the same MIP-mapped
//! filter as `ImageTexture`, on a one-float-per-texel pyramid.

use super::{MipMap, TextureEvalContext, TextureMapping2D};
use glam::Vec2;
use std::sync::Arc;

#[derive(Clone, Debug)]
pub struct AlphaImageTexture {
    pub mapping: TextureMapping2D,
    pub mipmap: Arc<MipMap<f32>>,
    /// Multiplies the filtered alpha (glTF `baseColorFactor.a`, MTL `d`).
    pub scale: f32,
    /// glTF 2.0 §3.9.4 `alphaMode` MASK: the scaled alpha is compared with `alphaCutoff`
    /// after filtering (1 if ≥ cutoff, else 0), so edges stay hard.
    pub cutoff: Option<f32>,
}

impl AlphaImageTexture {
    #[inline]
    pub fn evaluate(&self, ctx: &TextureEvalContext) -> f32 {
        let mut c = self.mapping.map(ctx);
        // Images are stored top row first; t runs upwards (as `ImageTexture`).
        c.st.y = 1.0 - c.st.y;
        let a = self
            .mipmap
            .filter(c.st, Vec2::new(c.dsdx, c.dtdx), Vec2::new(c.dsdy, c.dtdy))
            * self.scale;
        match self.cutoff {
            Some(cut) => {
                if a >= cut {
                    1.0
                } else {
                    0.0
                }
            }
            None => a.clamp(0.0, 1.0),
        }
    }
}
