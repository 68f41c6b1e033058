//! pbrt-v4 `bilerp`: bilinear interpolation of four corner values over st ∈ [0, 1]².

use super::{TexValue, TextureEvalContext, TextureMapping2D};

/// "v00" (s = 0, t = 0), "v10" (s = 1), "v01" (t = 1), "v11".
#[derive(Clone, Debug)]
pub struct BilerpTexture<T: TexValue> {
    pub mapping: TextureMapping2D,
    pub v00: T,
    pub v01: T,
    pub v10: T,
    pub v11: T,
}

impl<T: TexValue> BilerpTexture<T> {
    #[inline]
    pub fn evaluate(&self, ctx: &TextureEvalContext) -> T {
        let c = self.mapping.map(ctx);
        let (s, t) = (c.st.x, c.st.y);
        self.v00 * ((1.0 - s) * (1.0 - t))
            + self.v10 * (s * (1.0 - t))
            + self.v01 * ((1.0 - s) * t)
            + self.v11 * (s * t)
    }
}
