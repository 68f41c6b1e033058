//! The Gaussian filter (pbrt-v4 `GaussianFilter`): per axis max(0, g(x) − g(r)) with
//! g the normal density of standard deviation σ (default 0.5), so it reaches 0 at the radius;
//! sampled through its tabulated values.

use super::{FilterSample, FilterSampler};
use glam::Vec2;

#[derive(Clone, Debug, PartialEq)]
pub struct GaussianFilter {
    radius: Vec2,
    sigma: f32,
    exp_x: f32,
    exp_y: f32,
    sampler: FilterSampler,
}

/// The normal density with mean `mu` and standard deviation `sigma` (pbrt-v4 `Gaussian`).
#[inline]
pub fn gaussian(x: f32, mu: f32, sigma: f32) -> f32 {
    1.0 / (2.0 * std::f32::consts::PI * sigma * sigma).sqrt()
        * (-(x - mu) * (x - mu) / (2.0 * sigma * sigma)).exp()
}

/// ∫_{x0}^{x1} of [`gaussian`] (pbrt-v4 `GaussianIntegral`), evaluated in f64.
pub fn gaussian_integral(x0: f32, x1: f32, mu: f32, sigma: f32) -> f32 {
    let s = sigma as f64 * std::f64::consts::SQRT_2;
    (0.5 * (erf((mu as f64 - x0 as f64) / s) - erf((mu as f64 - x1 as f64) / s))) as f32
}

use crate::math::erf::erf;

impl GaussianFilter {
    /// pbrt-v4 defaults: radius 1.5, σ = 0.5.
    pub fn new(radius: Vec2, sigma: f32) -> GaussianFilter {
        let exp_x = gaussian(radius.x, 0.0, sigma);
        let exp_y = gaussian(radius.y, 0.0, sigma);
        let sampler = FilterSampler::new(radius, |p| eval(sigma, exp_x, exp_y, p));
        GaussianFilter {
            radius,
            sigma,
            exp_x,
            exp_y,
            sampler,
        }
    }

    #[inline]
    pub fn radius(&self) -> Vec2 {
        self.radius
    }

    pub fn sigma(&self) -> f32 {
        self.sigma
    }

    #[inline]
    pub fn evaluate(&self, p: Vec2) -> f32 {
        eval(self.sigma, self.exp_x, self.exp_y, p)
    }

    #[inline]
    pub fn integral(&self) -> f32 {
        let (r, s) = (self.radius, self.sigma);
        (gaussian_integral(-r.x, r.x, 0.0, s) - 2.0 * r.x * self.exp_x)
            * (gaussian_integral(-r.y, r.y, 0.0, s) - 2.0 * r.y * self.exp_y)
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
fn eval(sigma: f32, exp_x: f32, exp_y: f32, p: Vec2) -> f32 {
    (gaussian(p.x, 0.0, sigma) - exp_x).max(0.0) * (gaussian(p.y, 0.0, sigma) - exp_y).max(0.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn erf_known_values() {
        // CPython math.erf.
        for (x, e) in [
            (0.5, 0.520_499_877_813_046_5),
            (1.999, 0.995_301_556_651_370_5),
            (2.0, 0.995_322_265_018_952_7),
            (3.0, 0.999_977_909_503_001_4),
            (-1.5, -0.966_105_146_475_310_8),
        ] {
            assert!((erf(x) - e).abs() < 2e-15, "erf({x}) = {}", erf(x));
        }
        assert_eq!(erf(0.0), 0.0);
    }
}
