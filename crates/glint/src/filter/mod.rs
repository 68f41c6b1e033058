//! Pixel reconstruction filters (pbrt-v4 `filters.h`): box, triangle, Gaussian,
//! Mitchell–Netravali and Lanczos windowed sinc, as the closed enum [`Filter`].
//!
//! The film places each camera sample at an offset from the pixel centre drawn by
//! [`Filter::sample`] and weights it by [`FilterSample::weight`] (pbrt-v4's "filter importance
//! sampling"): the pixel value is Σ wᵢ·Lᵢ / Σ wᵢ, so only the *relative* weights matter.
//!
//! * Box and triangle are sampled exactly, with weight 1 (pbrt-v4: f/(pdf·∫f) = 1).
//! * Gaussian, Mitchell and Lanczos go through [`FilterSampler`]: f is tabulated at the
//!   centres of a grid of 32 cells per unit radius over [−r, r]² (pbrt-v4's resolution),
//!   a [`PiecewiseConstant2D`] of |f| is sampled, and the weight is f(p)/pdf(p), so
//!   E[weight] = ∫f exactly and negative lobes give negative weights.
//!   (pbrt-v4 returns the *tabulated* value f[cell]/pdf instead, which gives every sample of a
//!   positive filter the same weight but integrates the tabulated rather than the true filter;
//!   the two differ by the grid's quadrature error, far below sampling noise.)

pub mod r#box;
pub mod gaussian;
pub mod lanczos;
pub mod mitchell;
pub mod triangle;

pub use gaussian::GaussianFilter;
pub use lanczos::LanczosSincFilter;
pub use mitchell::MitchellFilter;
pub use r#box::BoxFilter;
pub use triangle::TriangleFilter;

use crate::desc::{FilterDesc, FilterKind};
use crate::math::distrib::PiecewiseConstant2D;
use glam::Vec2;

/// An offset from the pixel centre and the weight of a sample placed there
/// (pbrt-v4 `FilterSample`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FilterSample {
    pub p: Vec2,
    pub weight: f32,
}

/// Tabulated importance sampling of a filter (pbrt-v4 `FilterSampler`).
#[derive(Clone, Debug, PartialEq)]
pub struct FilterSampler {
    radius: Vec2,
    distrib: PiecewiseConstant2D,
}

/// Most cells per axis of a [`FilterSampler`] table (pbrt-v4 has no cap; 1024 is radius 32).
pub const FILTER_TABLE_MAX: usize = 1024;

impl FilterSampler {
    /// Tabulates `f` at the centres of `int(32 r)` cells per axis (at least 1, at most
    /// [`FILTER_TABLE_MAX`]) over [−r, r]².
    pub fn new(radius: Vec2, f: impl Fn(Vec2) -> f32) -> FilterSampler {
        let cells = |r: f32| ((32.0 * r) as usize).clamp(1, FILTER_TABLE_MAX);
        let (nx, ny) = (cells(radius.x), cells(radius.y));
        let mut table = Vec::with_capacity(nx * ny);
        for y in 0..ny {
            for x in 0..nx {
                let t = Vec2::new((x as f32 + 0.5) / nx as f32, (y as f32 + 0.5) / ny as f32);
                table.push(f(-radius + 2.0 * radius * t));
            }
        }
        FilterSampler {
            radius,
            distrib: PiecewiseConstant2D::new(&table, nx, ny, -radius, radius),
        }
    }

    /// Samples p ∝ tabulated |f|; weight f(p)/pdf(p) (0 where the pdf is 0).
    #[inline]
    pub fn sample(&self, u: Vec2, f: impl Fn(Vec2) -> f32) -> FilterSample {
        let s = self.distrib.sample(u);
        let p = s.p.clamp(-self.radius, self.radius);
        let weight = if s.pdf > 0.0 { f(p) / s.pdf } else { 0.0 };
        FilterSample { p, weight }
    }

    /// The density of [`sample`](Self::sample) at p.
    #[inline]
    pub fn pdf(&self, p: Vec2) -> f32 {
        self.distrib.pdf(p)
    }

    pub fn distribution(&self) -> &PiecewiseConstant2D {
        &self.distrib
    }
}

/// The pixel filter: one variant per file of this folder.
#[derive(Clone, Debug, PartialEq)]
pub enum Filter {
    Box(BoxFilter),
    Triangle(TriangleFilter),
    Gaussian(GaussianFilter),
    Mitchell(MitchellFilter),
    LanczosSinc(LanczosSincFilter),
}

impl Filter {
    /// Builds the filter a [`FilterDesc`] describes. A radius component that is not finite
    /// and positive is replaced by the kind's pbrt-v4 default (the importer is expected to have
    /// warned about it); so is a non-finite or non-positive σ or τ.
    pub fn from_desc(d: &FilterDesc) -> Filter {
        let def = d.kind.default_radius();
        let fix = |v: f32| if v.is_finite() && v > 0.0 { v } else { def };
        let r = Vec2::new(fix(d.radius.x), fix(d.radius.y));
        let pos = |v: f32, default: f32| if v.is_finite() && v > 0.0 { v } else { default };
        match d.kind {
            FilterKind::Box => Filter::Box(BoxFilter::new(r)),
            FilterKind::Triangle => Filter::Triangle(TriangleFilter::new(r)),
            FilterKind::Gaussian { sigma } => {
                Filter::Gaussian(GaussianFilter::new(r, pos(sigma, 0.5)))
            }
            FilterKind::Mitchell { b, c } => {
                let fin = |v: f32| if v.is_finite() { v } else { 1.0 / 3.0 };
                Filter::Mitchell(MitchellFilter::new(r, fin(b), fin(c)))
            }
            FilterKind::LanczosSinc { tau } => {
                Filter::LanczosSinc(LanczosSincFilter::new(r, pos(tau, 3.0)))
            }
        }
    }

    #[inline]
    pub fn radius(&self) -> Vec2 {
        match self {
            Filter::Box(f) => f.radius(),
            Filter::Triangle(f) => f.radius(),
            Filter::Gaussian(f) => f.radius(),
            Filter::Mitchell(f) => f.radius(),
            Filter::LanczosSinc(f) => f.radius(),
        }
    }

    /// The filter's value at offset p from the pixel centre.
    #[inline]
    pub fn evaluate(&self, p: Vec2) -> f32 {
        match self {
            Filter::Box(f) => f.evaluate(p),
            Filter::Triangle(f) => f.evaluate(p),
            Filter::Gaussian(f) => f.evaluate(p),
            Filter::Mitchell(f) => f.evaluate(p),
            Filter::LanczosSinc(f) => f.evaluate(p),
        }
    }

    /// ∫ f over [−r, r]².
    #[inline]
    pub fn integral(&self) -> f32 {
        match self {
            Filter::Box(f) => f.integral(),
            Filter::Triangle(f) => f.integral(),
            Filter::Gaussian(f) => f.integral(),
            Filter::Mitchell(f) => f.integral(),
            Filter::LanczosSinc(f) => f.integral(),
        }
    }

    /// Importance-samples an offset from the pixel centre; weight = f(p)/pdf(p) as pbrt-v4
    /// `FilterSample` (1 for box and triangle, whose samples are exactly ∝ f).
    #[inline]
    pub fn sample(&self, u: Vec2) -> FilterSample {
        match self {
            Filter::Box(f) => f.sample(u),
            Filter::Triangle(f) => f.sample(u),
            Filter::Gaussian(f) => f.sample(u),
            Filter::Mitchell(f) => f.sample(u),
            Filter::LanczosSinc(f) => f.sample(u),
        }
    }

    /// pbrt-v4's name of the filter ("box", "triangle", "gaussian", "mitchell", "sinc").
    pub fn name(&self) -> &'static str {
        match self {
            Filter::Box(_) => "box",
            Filter::Triangle(_) => "triangle",
            Filter::Gaussian(_) => "gaussian",
            Filter::Mitchell(_) => "mitchell",
            Filter::LanczosSinc(_) => "sinc",
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::desc::SourceLoc;

    /// PCG32 (O'Neill), for reproducible test samples.
    struct Pcg(u64);
    impl Pcg {
        fn uniform(&mut self) -> f32 {
            let old = self.0;
            self.0 = old
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let x = ((((old >> 18) ^ old) >> 27) as u32).rotate_right((old >> 59) as u32);
            (x >> 8) as f32 * (1.0 / 16_777_216.0)
        }
        fn u2(&mut self) -> Vec2 {
            Vec2::new(self.uniform(), self.uniform())
        }
    }

    fn desc(kind: FilterKind, r: Vec2) -> FilterDesc {
        FilterDesc {
            kind,
            radius: r,
            loc: SourceLoc::default(),
        }
    }

    /// Every kind, at pbrt-v4 defaults and at an anisotropic radius.
    fn all_filters() -> Vec<Filter> {
        let kinds = [
            FilterKind::Box,
            FilterKind::Triangle,
            FilterKind::Gaussian { sigma: 0.5 },
            FilterKind::Mitchell {
                b: 1.0 / 3.0,
                c: 1.0 / 3.0,
            },
            FilterKind::LanczosSinc { tau: 3.0 },
        ];
        let mut out = Vec::new();
        for k in kinds {
            let r = k.default_radius();
            out.push(Filter::from_desc(&desc(k.clone(), Vec2::splat(r))));
            out.push(Filter::from_desc(&desc(k, Vec2::new(r * 0.75, r * 1.25))));
        }
        out.push(Filter::Gaussian(GaussianFilter::new(
            Vec2::new(2.0, 1.0),
            0.8,
        )));
        out.push(Filter::Mitchell(MitchellFilter::new(
            Vec2::splat(2.0),
            0.0,
            0.5,
        )));
        out.push(Filter::LanczosSinc(LanczosSincFilter::new(
            Vec2::splat(2.0),
            2.0,
        )));
        out
    }

    /// ∫f by the midpoint rule on an n×n grid in f64.
    fn quadrature(f: &Filter, n: usize) -> f64 {
        let r = f.radius();
        let mut s = 0.0f64;
        for j in 0..n {
            for i in 0..n {
                let t = Vec2::new((i as f32 + 0.5) / n as f32, (j as f32 + 0.5) / n as f32);
                s += f.evaluate(-r + 2.0 * r * t) as f64;
            }
        }
        s * (4.0 * r.x * r.y) as f64 / (n * n) as f64
    }

    #[test]
    fn integral_matches_quadrature() {
        for f in all_filters() {
            let q = quadrature(&f, 1200);
            let i = f.integral() as f64;
            assert!(
                (q - i).abs() < 2e-4 * i.abs(),
                "{} r {}: integral {i} vs quadrature {q}",
                f.name(),
                f.radius()
            );
        }
    }

    #[test]
    fn mean_weight_is_the_integral() {
        // (a) E[f(p)/pdf(p)] = ∫f for the tabulated filters; box and triangle weights are
        // normalised to 1 (f/(pdf·∫f)), checked for their distribution below.
        let n = 200_000;
        for f in all_filters() {
            let mut rng = Pcg(0xdead_beef ^ f.radius().x.to_bits() as u64);
            let (mut s, mut s2) = (0.0f64, 0.0f64);
            for _ in 0..n {
                let w = f.sample(rng.u2()).weight as f64;
                s += w;
                s2 += w * w;
            }
            let mean = s / n as f64;
            let var = (s2 / n as f64 - mean * mean).max(0.0);
            let se = (var / n as f64).sqrt();
            let expect = match f {
                Filter::Box(_) | Filter::Triangle(_) => 1.0,
                _ => f.integral() as f64,
            };
            // 4 standard errors, plus f32 rounding of the integral itself.
            let tol = 4.0 * se + 1e-5 * expect.abs();
            assert!(
                (mean - expect).abs() <= tol,
                "{} r {}: mean weight {mean} vs {expect} (se {se})",
                f.name(),
                f.radius()
            );
        }
    }

    #[test]
    fn samples_stay_within_radius() {
        // (b), including the corners of the sample square.
        let mut rng = Pcg(5);
        let corners = [
            Vec2::ZERO,
            Vec2::new(0.999_999_9, 0.999_999_9),
            Vec2::new(0.0, 0.999_999_9),
        ];
        for f in all_filters() {
            let r = f.radius();
            let random = (0..20_000).map(|_| rng.u2()).collect::<Vec<_>>();
            for &u in corners.iter().chain(&random) {
                let s = f.sample(u);
                assert!(
                    s.p.x.abs() <= r.x && s.p.y.abs() <= r.y,
                    "{} {}: {}",
                    f.name(),
                    r,
                    s.p
                );
                assert!(s.weight.is_finite());
            }
        }
    }

    #[test]
    fn evaluate_symmetric_zero_outside_and_known_values() {
        // (c)
        let mut rng = Pcg(11);
        for f in all_filters() {
            let r = f.radius();
            for _ in 0..2000 {
                let p = (2.0 * rng.u2() - Vec2::ONE) * r;
                let v = f.evaluate(p);
                for q in [Vec2::new(-p.x, p.y), Vec2::new(p.x, -p.y), -p] {
                    assert_eq!(f.evaluate(q), v, "{} at {p}", f.name());
                }
            }
            assert_eq!(f.evaluate(Vec2::new(r.x * 1.01, 0.0)), 0.0, "{}", f.name());
            assert_eq!(
                f.evaluate(Vec2::new(0.0, r.y * 1.01 + 0.01)),
                0.0,
                "{}",
                f.name()
            );
        }
        let b = BoxFilter::new(Vec2::splat(0.5));
        assert_eq!(b.evaluate(Vec2::new(0.5, -0.5)), 1.0);
        assert_eq!(b.evaluate(Vec2::new(0.2, 0.3)), 1.0);
        assert_eq!(b.integral(), 1.0);
        let t = TriangleFilter::new(Vec2::new(2.0, 1.5));
        assert_eq!(t.evaluate(Vec2::ZERO), 3.0);
        assert_eq!(t.evaluate(Vec2::new(1.0, 0.5)), 1.0);
        assert_eq!(t.integral(), 9.0);
        // Gaussian(0) = (g(0) − g(r))² with g(x) = e^(−x²/2σ²)/√(2πσ²).
        let g = GaussianFilter::new(Vec2::splat(1.5), 0.5);
        let g0 = 1.0 / (2.0 * std::f64::consts::PI * 0.25).sqrt();
        let gr = g0 * (-(1.5f64 * 1.5) / 0.5).exp();
        let want = (g0 - gr) * (g0 - gr);
        assert!((g.evaluate(Vec2::ZERO) as f64 - want).abs() < 1e-6 * want);
        assert_eq!(g.evaluate(Vec2::new(1.5, 0.0)), 0.0);
        // Mitchell(0) = ((6 − 2B)/6)², and the cubic is continuous at |x| = 1.
        let m = MitchellFilter::new(Vec2::splat(2.0), 1.0 / 3.0, 1.0 / 3.0);
        let m0 = (6.0 - 2.0 / 3.0) / 6.0;
        assert!((m.evaluate(Vec2::ZERO) - m0 * m0).abs() < 1e-6);
        let (lo, hi) = (
            mitchell::mitchell_1d(1.0 - 1e-4, 0.3, 0.4),
            mitchell::mitchell_1d(1.0 + 1e-4, 0.3, 0.4),
        );
        assert!((lo - hi).abs() < 1e-3);
        // Lanczos: 1 at the centre, 0 at every nonzero integer.
        let l = LanczosSincFilter::new(Vec2::splat(4.0), 3.0);
        assert_eq!(l.evaluate(Vec2::ZERO), 1.0);
        for k in 1..4 {
            assert!(l.evaluate(Vec2::new(k as f32, 0.0)).abs() < 1e-6);
        }
        assert!(l.evaluate(Vec2::new(1.5, 0.0)) < 0.0, "first negative lobe");
    }

    /// χ² of box and triangle samples on a 10×10 grid against ∫f/∫f over each cell.
    #[test]
    fn box_and_triangle_sample_exactly_chi2() {
        let k = 10usize;
        let n = 200_000usize;
        for f in [
            Filter::Box(BoxFilter::new(Vec2::new(0.5, 1.0))),
            Filter::Triangle(TriangleFilter::new(Vec2::new(2.0, 1.0))),
        ] {
            let r = f.radius();
            let mut counts = vec![0usize; k * k];
            let mut rng = Pcg(42);
            for _ in 0..n {
                let s = f.sample(rng.u2());
                assert_eq!(s.weight, 1.0);
                let t = (s.p + r) / (2.0 * r) * k as f32;
                counts[(t.y as usize).min(k - 1) * k + (t.x as usize).min(k - 1)] += 1;
            }
            // Expected fraction of each cell: separable CDF differences.
            let cdf = |x: f32, r: f32, tent: bool| -> f64 {
                let (x, r) = (x as f64, r as f64);
                if !tent {
                    (x + r) / (2.0 * r)
                } else if x < 0.0 {
                    0.5 * ((x + r) / r).powi(2)
                } else {
                    1.0 - 0.5 * ((r - x) / r).powi(2)
                }
            };
            let tent = matches!(f, Filter::Triangle(_));
            let edge = |i: usize, r: f32| -r + 2.0 * r * i as f32 / k as f32;
            let mut chi2 = 0.0;
            for j in 0..k {
                for i in 0..k {
                    let px = cdf(edge(i + 1, r.x), r.x, tent) - cdf(edge(i, r.x), r.x, tent);
                    let py = cdf(edge(j + 1, r.y), r.y, tent) - cdf(edge(j, r.y), r.y, tent);
                    let e = n as f64 * px * py;
                    chi2 += (counts[j * k + i] as f64 - e).powi(2) / e;
                }
            }
            // 99 degrees of freedom: the 1e-4 upper quantile is about 163.
            assert!(chi2 < 163.0, "{}: chi2 {chi2}", f.name());
        }
    }

    /// Tabulated filters: samples fall in cells in proportion to the tabulated |f|.
    #[test]
    fn tabulated_sampling_chi2() {
        let n = 400_000usize;
        for f in [
            Filter::Gaussian(GaussianFilter::new(Vec2::splat(1.5), 0.5)),
            Filter::Mitchell(MitchellFilter::new(Vec2::splat(2.0), 1.0 / 3.0, 1.0 / 3.0)),
            Filter::LanczosSinc(LanczosSincFilter::new(Vec2::new(2.0, 1.0), 3.0)),
        ] {
            // Coarse 8×8 histogram; expected mass per bin from the distribution's own pdf,
            // summed over the table cells inside it (each bin holds whole cells).
            let r = f.radius();
            let k = 8usize;
            let d = match &f {
                Filter::Gaussian(g) => g.sampler().distribution(),
                Filter::Mitchell(m) => m.sampler().distribution(),
                Filter::LanczosSinc(l) => l.sampler().distribution(),
                _ => unreachable!(),
            };
            let (nx, ny) = d.resolution();
            let mut expect = vec![0.0f64; k * k];
            let cell = 2.0 * r / Vec2::new(nx as f32, ny as f32);
            for y in 0..ny {
                for x in 0..nx {
                    let c = -r + cell * Vec2::new(x as f32 + 0.5, y as f32 + 0.5);
                    let pm = d.pdf(c) as f64 * (cell.x * cell.y) as f64;
                    expect[(y * k / ny) * k + x * k / nx] += pm * n as f64;
                }
            }
            let mut counts = vec![0usize; k * k];
            let mut rng = Pcg(1234);
            for _ in 0..n {
                let s = f.sample(rng.u2());
                let t = (s.p + r) / (2.0 * r) * k as f32;
                counts[(t.y as usize).min(k - 1) * k + (t.x as usize).min(k - 1)] += 1;
            }
            let mut chi2 = 0.0;
            let mut dof = 0usize;
            for (c, e) in counts.iter().zip(&expect) {
                if *e < 5.0 {
                    continue;
                }
                chi2 += (*c as f64 - e).powi(2) / e;
                dof += 1;
            }
            // Wilson–Hilferty 1e-4 upper quantile.
            let kk = (dof - 1) as f64;
            let crit = kk * (1.0 - 2.0 / (9.0 * kk) + 3.719 * (2.0 / (9.0 * kk)).sqrt()).powi(3);
            assert!(chi2 < crit, "{}: chi2 {chi2} > {crit} (dof {kk})", f.name());
        }
    }

    #[test]
    fn from_desc_defaults_and_bad_radius() {
        let f = Filter::from_desc(&FilterDesc::default());
        assert_eq!(f.name(), "gaussian");
        assert_eq!(f.radius(), Vec2::splat(1.5));
        let f = Filter::from_desc(&desc(FilterKind::Box, Vec2::new(f32::NAN, -1.0)));
        assert_eq!(f.radius(), Vec2::splat(0.5));
        let f = Filter::from_desc(&desc(FilterKind::Gaussian { sigma: 0.0 }, Vec2::splat(1.0)));
        assert!(f.integral() > 0.0);
        let f = Filter::from_desc(&desc(
            FilterKind::LanczosSinc { tau: f32::INFINITY },
            Vec2::splat(1e9),
        ));
        assert!(f.sample(Vec2::splat(0.5)).weight.is_finite());
    }
}
