//! pbrt-v4 `mix` (blend by a float texture "amount") and `directionmix` (blend by how much
//! the surface normal faces "dir").

use super::{FloatTexture, TexRef, TexValue, TextureEvalContext};
use glam::Vec3;
use std::sync::Arc;

/// (1 − amount)·tex1 + amount·tex2; a texture whose weight is zero is not evaluated.
#[derive(Clone, Debug)]
pub struct MixTexture<T: TexValue> {
    pub tex1: TexRef<T>,
    pub tex2: TexRef<T>,
    pub amount: Arc<FloatTexture>,
}

impl<T: TexValue> MixTexture<T> {
    #[inline]
    pub fn evaluate(&self, ctx: &TextureEvalContext) -> T {
        let amt = self.amount.evaluate(ctx);
        let t1 = if amt != 1.0 {
            self.tex1.evaluate(ctx)
        } else {
            T::splat(0.0)
        };
        let t2 = if amt != 0.0 {
            self.tex2.evaluate(ctx)
        } else {
            T::splat(0.0)
        };
        t1 * (1.0 - amt) + t2 * amt
    }
}

/// amt = |n · dir|: amt·tex1 + (1 − amt)·tex2, `dir` in render space (normalised).
#[derive(Clone, Debug)]
pub struct DirectionMixTexture<T: TexValue> {
    pub tex1: TexRef<T>,
    pub tex2: TexRef<T>,
    pub dir: Vec3,
}

impl<T: TexValue> DirectionMixTexture<T> {
    #[inline]
    pub fn evaluate(&self, ctx: &TextureEvalContext) -> T {
        let amt = ctx.n.dot(self.dir).abs();
        let t1 = if amt != 0.0 {
            self.tex1.evaluate(ctx)
        } else {
            T::splat(0.0)
        };
        let t2 = if amt != 1.0 {
            self.tex2.evaluate(ctx)
        } else {
            T::splat(0.0)
        };
        t1 * amt + t2 * (1.0 - amt)
    }
}
