//! The Lanczos windowed-sinc filter (pbrt-v4 `LanczosSincFilter`):
//! WindowedSinc(x, rx, τ)·WindowedSinc(y, ry, τ) with WindowedSinc(x, r, τ) =
//! sinc(x)·sinc(x/τ) for |x| ≤ r, sampled through its tabulated |f|.

use super::{FilterSample, FilterSampler};
use glam::Vec2;

#[derive(Clone, Debug, PartialEq)]
pub struct LanczosSincFilter {
    radius: Vec2,
    tau: f32,
    integral: f32,
    sampler: FilterSampler,
}

/// sin(πx)/(πx), 1 at 0 (pbrt-v4 `Sinc`).
#[inline]
pub fn sinc(x: f32) -> f32 {
    if 1.0 - x * x == 1.0 {
        return 1.0;
    }
    (std::f32::consts::PI * x).sin() / (std::f32::consts::PI * x)
}

/// sinc(x)·sinc(x/τ) inside |x| ≤ radius, 0 outside (pbrt-v4 `WindowedSinc`).
#[inline]
pub fn windowed_sinc(x: f32, radius: f32, tau: f32) -> f32 {
    if x.abs() > radius {
        return 0.0;
    }
    sinc(x) * sinc(x / tau)
}

/// ∫_{−r}^{r} sinc(x)·sinc(x/τ) dx by composite Simpson in f64 (error far below f32's).
fn windowed_sinc_integral(radius: f32, tau: f32) -> f64 {
    let sinc64 = |x: f64| {
        if x.abs() < 1e-8 {
            1.0
        } else {
            (std::f64::consts::PI * x).sin() / (std::f64::consts::PI * x)
        }
    };
    let f = |x: f64| sinc64(x) * sinc64(x / tau as f64);
    let r = radius as f64;
    let n = ((r * 512.0).ceil() as usize).clamp(64, 1 << 16) * 2;
    let h = 2.0 * r / n as f64;
    let mut s = f(-r) + f(r);
    for i in 1..n {
        let x = -r + i as f64 * h;
        s += if i % 2 == 1 { 4.0 } else { 2.0 } * f(x);
    }
    s * h / 3.0
}

impl LanczosSincFilter {
    /// pbrt-v4 defaults: radius 4, τ = 3.
    pub fn new(radius: Vec2, tau: f32) -> LanczosSincFilter {
        let sampler = FilterSampler::new(radius, |p| eval(radius, tau, p));
        let integral =
            (windowed_sinc_integral(radius.x, tau) * windowed_sinc_integral(radius.y, tau)) as f32;
        LanczosSincFilter {
            radius,
            tau,
            integral,
            sampler,
        }
    }

    #[inline]
    pub fn radius(&self) -> Vec2 {
        self.radius
    }

    pub fn tau(&self) -> f32 {
        self.tau
    }

    #[inline]
    pub fn evaluate(&self, p: Vec2) -> f32 {
        eval(self.radius, self.tau, p)
    }

    /// ∫ over [−r, r]², the product of the two 1-D integrals computed by quadrature at
    /// construction (pbrt-v4 estimates it with 64×64 stratified random samples instead).
    #[inline]
    pub fn integral(&self) -> f32 {
        self.integral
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
fn eval(radius: Vec2, tau: f32, p: Vec2) -> f32 {
    windowed_sinc(p.x, radius.x, tau) * windowed_sinc(p.y, radius.y, tau)
}
