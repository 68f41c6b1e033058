//! pbrt-v4 `dots`: polka dots of radius 0.35 placed by noise in unit cells of st.

use super::noise::noise;
use super::{TexRef, TexValue, TextureEvalContext, TextureMapping2D};
use glam::Vec2;

#[derive(Clone, Debug)]
pub struct DotsTexture<T: TexValue> {
    pub mapping: TextureMapping2D,
    pub inside: TexRef<T>,
    pub outside: TexRef<T>,
}

/// pbrt-v4 `InsidePolkaDot`: a cell holds a dot where noise at its centre is positive; the
/// dot's centre is jittered by noise within the cell.
pub fn inside_polka_dot(st: Vec2) -> bool {
    let s_cell = (st.x + 0.5).floor();
    let t_cell = (st.y + 0.5).floor();
    if noise(s_cell + 0.5, t_cell + 0.5, 0.5) > 0.0 {
        let radius = 0.35f32;
        let max_shift = 0.5 - radius;
        let s_center = s_cell + max_shift * noise(s_cell + 1.5, t_cell + 2.8, 0.5);
        let t_center = t_cell + max_shift * noise(s_cell + 4.5, t_cell + 9.8, 0.5);
        let d = st - Vec2::new(s_center, t_center);
        return d.length_squared() < radius * radius;
    }
    false
}

impl<T: TexValue> DotsTexture<T> {
    #[inline]
    pub fn evaluate(&self, ctx: &TextureEvalContext) -> T {
        let c = self.mapping.map(ctx);
        if inside_polka_dot(c.st) {
            self.inside.evaluate(ctx)
        } else {
            self.outside.evaluate(ctx)
        }
    }
}
