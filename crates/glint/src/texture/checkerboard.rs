//! pbrt-v4 `checkerboard`, 2D (over a texture mapping) and 3D (over texture space), with
//! the closed-form box-filtered antialiasing of pbrt-v4 `Checkerboard()` (the integral of
//! the checker function against the filter footprint; PBR 4th ed. §10.5.1).

use super::{lerp, TexRef, TexValue, TextureEvalContext, TextureMapping2D, TextureMapping3D};

#[derive(Clone, Debug)]
pub enum CheckerMapping {
    /// "dimension" 2.
    D2(TextureMapping2D),
    /// "dimension" 3.
    D3(TextureMapping3D),
}

/// "tex1" (squares with even floor(s)+floor(t)) and "tex2".
#[derive(Clone, Debug)]
pub struct CheckerboardTexture<T: TexValue> {
    pub mapping: CheckerMapping,
    pub tex1: TexRef<T>,
    pub tex2: TexRef<T>,
}

/// ∫ of the ±1 square wave up to x (the 1D checker's antiderivative, up to a constant).
#[inline]
fn d(x: f32) -> f32 {
    let y = x / 2.0 - (x / 2.0).floor() - 0.5;
    x / 2.0 + y * (1.0 - 2.0 * y.abs())
}

/// The ±1 checker function along one axis, box-filtered over [x − r, x + r] (then again,
/// so a triangle filter: the second difference of the antiderivative's antiderivative).
#[inline]
fn bf(x: f32, r: f32) -> f32 {
    if (x - r).floor() == (x + r).floor() {
        return 1.0 - 2.0 * ((x.floor() as i64) & 1) as f32;
    }
    (d(x + r) - 2.0 * d(x) + d(x - r)) / (r * r)
}

/// The weight of tex2 at the lookup: 0 inside a tex1 square, 1 inside a tex2 square, the
/// filtered fraction near edges.
pub fn checkerboard_weight(mapping: &CheckerMapping, ctx: &TextureEvalContext) -> f32 {
    match mapping {
        CheckerMapping::D2(m) => {
            let c = m.map(ctx);
            let ds = 1.5 * c.dsdx.abs().max(c.dsdy.abs());
            let dt = 1.5 * c.dtdx.abs().max(c.dtdy.abs());
            0.5 - bf(c.st.x, ds) * bf(c.st.y, dt) / 2.0
        }
        CheckerMapping::D3(m) => {
            let c = m.map(ctx);
            let dx = 1.5 * c.dpdx.x.abs().max(c.dpdy.x.abs());
            let dy = 1.5 * c.dpdx.y.abs().max(c.dpdy.y.abs());
            let dz = 1.5 * c.dpdx.z.abs().max(c.dpdy.z.abs());
            0.5 - 0.5 * bf(c.p.x, dx) * bf(c.p.y, dy) * bf(c.p.z, dz)
        }
    }
}

impl<T: TexValue> CheckerboardTexture<T> {
    #[inline]
    pub fn evaluate(&self, ctx: &TextureEvalContext) -> T {
        let w = checkerboard_weight(&self.mapping, ctx);
        let t1 = if w != 1.0 {
            self.tex1.evaluate(ctx)
        } else {
            T::splat(0.0)
        };
        let t2 = if w != 0.0 {
            self.tex2.evaluate(ctx)
        } else {
            T::splat(0.0)
        };
        lerp(w, t1, t2)
    }
}
