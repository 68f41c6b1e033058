//! The box filter (pbrt-v4 `BoxFilter`): 1 inside [−r, r]², sampled exactly.

use super::FilterSample;
use glam::Vec2;

#[derive(Clone, Debug, PartialEq)]
pub struct BoxFilter {
    radius: Vec2,
}

impl BoxFilter {
    /// pbrt-v4 default radius 0.5 (one pixel).
    pub fn new(radius: Vec2) -> BoxFilter {
        BoxFilter { radius }
    }

    #[inline]
    pub fn radius(&self) -> Vec2 {
        self.radius
    }

    #[inline]
    pub fn evaluate(&self, p: Vec2) -> f32 {
        if p.x.abs() <= self.radius.x && p.y.abs() <= self.radius.y {
            1.0
        } else {
            0.0
        }
    }

    #[inline]
    pub fn integral(&self) -> f32 {
        2.0 * self.radius.x * 2.0 * self.radius.y
    }

    /// Uniform over the box; weight 1 (= f/(pdf·integral), pbrt-v4's normalisation).
    #[inline]
    pub fn sample(&self, u: Vec2) -> FilterSample {
        let p = Vec2::new(
            crate::math::lerp(u.x, -self.radius.x, self.radius.x),
            crate::math::lerp(u.y, -self.radius.y, self.radius.y),
        );
        FilterSample { p, weight: 1.0 }
    }
}
