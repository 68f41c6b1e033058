//! pbrt-v4 `marble`: sin of (y + variation·fBm) through a cubic Bézier colour spline.

use super::noise::fbm;
use super::{TextureEvalContext, TextureMapping3D};
use crate::math::Rgb;

/// "octaves" 8, "roughness" 0.5 (ω), "scale" 1, "variation" 0.2.
#[derive(Clone, Debug)]
pub struct MarbleTexture {
    pub mapping: TextureMapping3D,
    pub octaves: i32,
    pub omega: f32,
    pub scale: f32,
    pub variation: f32,
}

const COLORS: [Rgb; 9] = [
    Rgb::new(0.58, 0.58, 0.6),
    Rgb::new(0.58, 0.58, 0.6),
    Rgb::new(0.58, 0.58, 0.6),
    Rgb::new(0.5, 0.5, 0.5),
    Rgb::new(0.6, 0.59, 0.58),
    Rgb::new(0.58, 0.58, 0.6),
    Rgb::new(0.58, 0.58, 0.6),
    Rgb::new(0.2, 0.2, 0.33),
    Rgb::new(0.58, 0.58, 0.6),
];

/// de Casteljau evaluation of a cubic Bézier segment.
fn cubic_bezier(cp: &[Rgb], u: f32) -> Rgb {
    let l = |a: Rgb, b: Rgb| a * (1.0 - u) + b * u;
    let (a, b, c) = (l(cp[0], cp[1]), l(cp[1], cp[2]), l(cp[2], cp[3]));
    let (d, e) = (l(a, b), l(b, c));
    l(d, e)
}

impl MarbleTexture {
    pub fn evaluate(&self, ctx: &TextureEvalContext) -> Rgb {
        let c = self.mapping.map(ctx);
        let p = c.p * self.scale;
        let marble = p.y
            + self.variation
                * fbm(
                    p,
                    self.scale * c.dpdx,
                    self.scale * c.dpdy,
                    self.omega,
                    self.octaves,
                );
        let t = 0.5 + 0.5 * marble.sin();
        let n_seg = (COLORS.len() - 3) as i32;
        let first = ((t * n_seg as f32).floor() as i32).clamp(0, n_seg - 1);
        let t = t * n_seg as f32 - first as f32;
        cubic_bezier(&COLORS[first as usize..first as usize + 4], t) * 1.5
    }
}
