//! The Mitchell–Netravali filter (pbrt-v4 `MitchellFilter`): the separable cubic
//! Mitchell1D(2x/rx)·Mitchell1D(2y/ry) with parameters B and C (default 1/3, 1/3), sampled
//! through its tabulated |f|.

use super::{FilterSample, FilterSampler};
use glam::Vec2;

#[derive(Clone, Debug, PartialEq)]
pub struct MitchellFilter {
    radius: Vec2,
    b: f32,
    c: f32,
    sampler: FilterSampler,
}

/// The 1-D Mitchell–Netravali cubic on [−2, 2] (zero outside).
#[inline]
pub fn mitchell_1d(x: f32, b: f32, c: f32) -> f32 {
    let x = x.abs();
    if x <= 1.0 {
        ((12.0 - 9.0 * b - 6.0 * c) * x * x * x
            + (-18.0 + 12.0 * b + 6.0 * c) * x * x
            + (6.0 - 2.0 * b))
            * (1.0 / 6.0)
    } else if x <= 2.0 {
        ((-b - 6.0 * c) * x * x * x
            + (6.0 * b + 30.0 * c) * x * x
            + (-12.0 * b - 48.0 * c) * x
            + (8.0 * b + 24.0 * c))
            * (1.0 / 6.0)
    } else {
        0.0
    }
}

impl MitchellFilter {
    /// pbrt-v4 defaults: radius 2, B = C = 1/3.
    pub fn new(radius: Vec2, b: f32, c: f32) -> MitchellFilter {
        let sampler = FilterSampler::new(radius, |p| eval(radius, b, c, p));
        MitchellFilter {
            radius,
            b,
            c,
            sampler,
        }
    }

    #[inline]
    pub fn radius(&self) -> Vec2 {
        self.radius
    }

    pub fn b(&self) -> f32 {
        self.b
    }

    pub fn c(&self) -> f32 {
        self.c
    }

    #[inline]
    pub fn evaluate(&self, p: Vec2) -> f32 {
        eval(self.radius, self.b, self.c, p)
    }

    /// ∫ over [−r, r]²: each 1-D factor integrates to r/2 (the cubic integrates to 1 on
    /// [−2, 2] for every B, C).
    #[inline]
    pub fn integral(&self) -> f32 {
        self.radius.x * self.radius.y / 4.0
    }

    #[inline]
    pub fn sample(&self, u: Vec2) -> FilterSample {
        self.sampler.sample(u, |p| self.evaluate(p))
    }

    /// The tabulated distribution the samples come from.
    pub fn sampler(&self) -> &FilterSampler {
        &self.sampler
    }
}

#[inline]
fn eval(radius: Vec2, b: f32, c: f32, p: Vec2) -> f32 {
    mitchell_1d(2.0 * p.x / radius.x, b, c) * mitchell_1d(2.0 * p.y / radius.y, b, c)
}
