//! pbrt-v4 `scale`: "tex" × "scale" (a float texture).

use super::{FloatTexture, TexRef, TexValue, TextureEvalContext};
use std::sync::Arc;

#[derive(Clone, Debug)]
pub struct ScaleTexture<T: TexValue> {
    pub tex: TexRef<T>,
    pub scale: Arc<FloatTexture>,
}

impl<T: TexValue> ScaleTexture<T> {
    #[inline]
    pub fn evaluate(&self, ctx: &TextureEvalContext) -> T {
        let sc = self.scale.evaluate(ctx);
        // pbrt-v4 skips the texture when the scale is zero.
        if sc == 0.0 {
            return T::splat(0.0);
        }
        self.tex.evaluate(ctx) * sc
    }
}
