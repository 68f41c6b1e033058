//! The triangle (tent) filter (pbrt-v4 `TriangleFilter`): max(0, rx − |x|)·max(0, ry − |y|),
//! sampled exactly by the tent's inverse CDF.

use super::FilterSample;
use crate::math::sampling::sample_tent;
use glam::Vec2;

#[derive(Clone, Debug, PartialEq)]
pub struct TriangleFilter {
    radius: Vec2,
}

impl TriangleFilter {
    /// pbrt-v4 default radius 2.
    pub fn new(radius: Vec2) -> TriangleFilter {
        TriangleFilter { radius }
    }

    #[inline]
    pub fn radius(&self) -> Vec2 {
        self.radius
    }

    #[inline]
    pub fn evaluate(&self, p: Vec2) -> f32 {
        (self.radius.x - p.x.abs()).max(0.0) * (self.radius.y - p.y.abs()).max(0.0)
    }

    #[inline]
    pub fn integral(&self) -> f32 {
        self.radius.x * self.radius.x * self.radius.y * self.radius.y
    }

    /// Samples ∝ the tent; weight 1 (= f/(pdf·integral), pbrt-v4's normalisation).
    #[inline]
    pub fn sample(&self, u: Vec2) -> FilterSample {
        FilterSample {
            p: Vec2::new(
                sample_tent(u.x, self.radius.x),
                sample_tent(u.y, self.radius.y),
            ),
            weight: 1.0,
        }
    }
}
