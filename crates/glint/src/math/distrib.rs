//! Tabulated distributions: piecewise-constant 1-D and 2-D (pbrt-v4 `PiecewiseConstant1D`,
//! `PiecewiseConstant2D`, util/sampling.h), with sampling, pdf and inverse.
//!
//! Used by the pixel filters' importance sampling (`filter::FilterSampler`) and meant for
//! environment-map importance sampling. Semantics follow pbrt-v4:
//! * the tabulated function's absolute value is used (`|f|`), and the pdf is with respect to
//!   the domain's measure (length in 1-D, area in 2-D);
//! * a function that is zero everywhere gives a uniform CDF (its pdf is still reported as 0);
//! * `sample` picks the largest bin whose CDF start is ≤ u, so zero-valued bins are never
//!   chosen for u in [0, 1).
//!
//! Differences from pbrt-v4 (accuracy only): the CDF is accumulated in f64 before being
//! stored as f32, and NaN entries are treated as 0.

use glam::Vec2;

/// A sample of a [`PiecewiseConstant1D`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sample1D {
    /// The sampled point in [min, max].
    pub x: f32,
    /// Its density with respect to length.
    pub pdf: f32,
    /// The bin it fell in.
    pub offset: usize,
}

/// A sample of a [`PiecewiseConstant2D`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sample2D {
    /// The sampled point in the domain.
    pub p: Vec2,
    /// Its density with respect to area.
    pub pdf: f32,
    /// The (column, row) of the cell it fell in.
    pub offset: [usize; 2],
}

/// Longest CDF that [`PiecewiseConstant1D`] searches by counting instead of bisecting.
const SCAN_MAX_ENTRIES: usize = 129;

/// A piecewise-constant function on [min, max] with `n` equal bins, and the distribution
/// proportional to its absolute value.
#[derive(Clone, Debug, PartialEq)]
pub struct PiecewiseConstant1D {
    func: Vec<f32>,
    cdf: Vec<f32>,
    min: f32,
    max: f32,
    func_int: f32,
}

impl PiecewiseConstant1D {
    /// The distribution of `|f|` over [0, 1].
    pub fn new(f: &[f32]) -> PiecewiseConstant1D {
        PiecewiseConstant1D::with_domain(f, 0.0, 1.0)
    }

    /// The distribution of `|f|` over [min, max]. An empty `f` is treated as one zero bin.
    pub fn with_domain(f: &[f32], min: f32, max: f32) -> PiecewiseConstant1D {
        let func: Vec<f32> = if f.is_empty() {
            vec![0.0]
        } else {
            f.iter()
                .map(|v| if v.is_nan() { 0.0 } else { v.abs() })
                .collect()
        };
        let n = func.len();
        let mut acc = vec![0.0f64; n + 1];
        let dx = (max as f64 - min as f64) / n as f64;
        for i in 1..=n {
            acc[i] = acc[i - 1] + func[i - 1] as f64 * dx;
        }
        let total = acc[n];
        let cdf: Vec<f32> = if total == 0.0 {
            (0..=n).map(|i| i as f32 / n as f32).collect()
        } else {
            acc.iter().map(|&c| (c / total) as f32).collect()
        };
        PiecewiseConstant1D {
            func,
            cdf,
            min,
            max,
            func_int: total as f32,
        }
    }

    /// ∫ |f| over the domain.
    pub fn integral(&self) -> f32 {
        self.func_int
    }

    /// The number of bins.
    pub fn size(&self) -> usize {
        self.func.len()
    }

    /// The tabulated |f|.
    pub fn func(&self) -> &[f32] {
        &self.func
    }

    /// The CDF at the bin edges (`size() + 1` values, 0 to 1).
    pub fn cdf(&self) -> &[f32] {
        &self.cdf
    }

    pub fn domain(&self) -> (f32, f32) {
        (self.min, self.max)
    }

    /// Largest `i` in [0, n−1] with `cdf[i] <= u` (pbrt-v4 `FindInterval`).
    #[inline]
    fn find_interval(&self, u: f32) -> usize {
        // The first index where cdf[i] > u. The CDF never decreases, so that is also the
        // number of entries <= u: for short tables (pixel filters have 33 to 129 entries;
        // every camera sample searches two) counting them is a few vector compares, where
        // a binary search is a chain of dependent loads.
        let first_greater = if self.cdf.len() <= SCAN_MAX_ENTRIES {
            self.cdf.iter().map(|&c| u32::from(c <= u)).sum::<u32>() as usize
        } else {
            self.cdf.partition_point(|&c| c <= u)
        };
        first_greater.saturating_sub(1).min(self.func.len() - 1)
    }

    /// Samples x ∝ |f| from u in [0, 1).
    #[inline]
    pub fn sample(&self, u: f32) -> Sample1D {
        let o = self.find_interval(u);
        let mut du = u - self.cdf[o];
        let width = self.cdf[o + 1] - self.cdf[o];
        if width > 0.0 {
            du /= width;
        }
        let pdf = if self.func_int > 0.0 {
            self.func[o] / self.func_int
        } else {
            0.0
        };
        let t = (o as f32 + du) / self.size() as f32;
        Sample1D {
            x: crate::math::lerp(t, self.min, self.max),
            pdf,
            offset: o,
        }
    }

    /// The density of [`sample`](Self::sample) at x (0 outside the domain).
    #[inline]
    pub fn pdf(&self, x: f32) -> f32 {
        if !(x >= self.min && x <= self.max) || self.func_int <= 0.0 {
            return 0.0;
        }
        let c = (x - self.min) / (self.max - self.min) * self.size() as f32;
        let o = (c as usize).min(self.size() - 1);
        self.func[o] / self.func_int
    }

    /// The u that [`sample`](Self::sample) maps to x; `None` outside the domain.
    #[inline]
    pub fn invert(&self, x: f32) -> Option<f32> {
        if !(x >= self.min && x <= self.max) {
            return None;
        }
        let c = (x - self.min) / (self.max - self.min) * self.size() as f32;
        let o = (c as usize).min(self.size() - 1);
        let delta = c - o as f32;
        Some(crate::math::lerp(delta, self.cdf[o], self.cdf[o + 1]))
    }
}

/// A piecewise-constant function on a rectangle with `nu × nv` equal cells (row-major, `nu`
/// values per row, rows along the second coordinate), and the distribution ∝ its absolute
/// value: marginal in v, conditional in u.
#[derive(Clone, Debug, PartialEq)]
pub struct PiecewiseConstant2D {
    min: Vec2,
    max: Vec2,
    conditional: Vec<PiecewiseConstant1D>,
    marginal: PiecewiseConstant1D,
}

impl PiecewiseConstant2D {
    /// `f` has `nu * nv` values, `f[v * nu + u]`; the domain is [min, max]. Panics if the
    /// length is wrong (a programming error, not user input); `nu` or `nv` of 0 is taken as 1.
    pub fn new(f: &[f32], nu: usize, nv: usize, min: Vec2, max: Vec2) -> PiecewiseConstant2D {
        assert_eq!(
            f.len(),
            nu * nv,
            "PiecewiseConstant2D: {} values for {nu}x{nv}",
            f.len()
        );
        let (nu, nv) = (nu.max(1), nv.max(1));
        let zeros;
        let f = if f.is_empty() {
            zeros = vec![0.0; nu * nv];
            &zeros[..]
        } else {
            f
        };
        let conditional: Vec<PiecewiseConstant1D> = (0..nv)
            .map(|v| PiecewiseConstant1D::with_domain(&f[v * nu..(v + 1) * nu], min.x, max.x))
            .collect();
        let marginal_func: Vec<f32> = conditional.iter().map(|c| c.integral()).collect();
        let marginal = PiecewiseConstant1D::with_domain(&marginal_func, min.y, max.y);
        PiecewiseConstant2D {
            min,
            max,
            conditional,
            marginal,
        }
    }

    /// The unit square [0, 1]².
    pub fn new_unit(f: &[f32], nu: usize, nv: usize) -> PiecewiseConstant2D {
        PiecewiseConstant2D::new(f, nu, nv, Vec2::ZERO, Vec2::ONE)
    }

    /// ∫∫ |f| over the domain.
    pub fn integral(&self) -> f32 {
        self.marginal.integral()
    }

    pub fn resolution(&self) -> (usize, usize) {
        (self.conditional[0].size(), self.conditional.len())
    }

    pub fn domain(&self) -> (Vec2, Vec2) {
        (self.min, self.max)
    }

    /// Samples p ∝ |f| from u in [0, 1)².
    #[inline]
    pub fn sample(&self, u: Vec2) -> Sample2D {
        let m = self.marginal.sample(u.y);
        let c = self.conditional[m.offset].sample(u.x);
        Sample2D {
            p: Vec2::new(c.x, m.x),
            pdf: c.pdf * m.pdf,
            offset: [c.offset, m.offset],
        }
    }

    /// The density of [`sample`](Self::sample) at p (0 outside the domain).
    #[inline]
    pub fn pdf(&self, p: Vec2) -> f32 {
        let o = (p - self.min) / (self.max - self.min);
        if !(o.x >= 0.0 && o.x <= 1.0 && o.y >= 0.0 && o.y <= 1.0) {
            return 0.0;
        }
        let (nu, nv) = self.resolution();
        let iu = ((o.x * nu as f32) as usize).min(nu - 1);
        let iv = ((o.y * nv as f32) as usize).min(nv - 1);
        let int = self.marginal.integral();
        if int > 0.0 {
            self.conditional[iv].func()[iu] / int
        } else {
            0.0
        }
    }

    /// The u that [`sample`](Self::sample) maps to p; `None` outside the domain.
    #[inline]
    pub fn invert(&self, p: Vec2) -> Option<Vec2> {
        let m_inv = self.marginal.invert(p.y)?;
        let p1o = (p.y - self.min.y) / (self.max.y - self.min.y);
        if !(0.0..=1.0).contains(&p1o) {
            return None;
        }
        let nv = self.conditional.len();
        let offset = ((p1o * nv as f32) as usize).min(nv - 1);
        let c_inv = self.conditional[offset].invert(p.x)?;
        Some(Vec2::new(c_inv, m_inv))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// PCG32 (O'Neill), for reproducible test samples.
    struct Pcg(u64);
    impl Pcg {
        fn next_u32(&mut self) -> u32 {
            let old = self.0;
            self.0 = old
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let xorshifted = (((old >> 18) ^ old) >> 27) as u32;
            xorshifted.rotate_right((old >> 59) as u32)
        }
        fn uniform(&mut self) -> f32 {
            (self.next_u32() >> 8) as f32 * (1.0 / 16_777_216.0)
        }
    }

    /// Upper 1e-4 quantile of χ² with k degrees of freedom (Wilson–Hilferty).
    fn chi2_crit(k: f64) -> f64 {
        let z = 3.719; // one-sided N(0,1) quantile at 1e-4
        k * (1.0 - 2.0 / (9.0 * k) + z * (2.0 / (9.0 * k)).sqrt()).powi(3)
    }

    #[test]
    fn one_d_frequencies_match_function_chi2() {
        let f: Vec<f32> = (0..16)
            .map(|i| match i {
                3 | 9 => 0.0,
                _ => 0.2 + ((i * 7) % 5) as f32,
            })
            .collect();
        let d = PiecewiseConstant1D::with_domain(&f, -1.0, 3.0);
        let total: f32 = f.iter().sum();
        assert!((d.integral() - total * 4.0 / 16.0).abs() < 1e-5);
        let n = 200_000usize;
        let mut counts = [0usize; 16];
        let mut rng = Pcg(0x1234_5678);
        for _ in 0..n {
            let s = d.sample(rng.uniform());
            assert!((-1.0..=3.0).contains(&s.x));
            let bin = (((s.x + 1.0) / 4.0 * 16.0) as usize).min(15);
            assert_eq!(bin, s.offset, "x {} in bin {}", s.x, s.offset);
            assert!((s.pdf - d.pdf(s.x)).abs() < 1e-6);
            counts[bin] += 1;
        }
        let mut chi2 = 0.0f64;
        let mut dof = 0;
        for (i, &c) in counts.iter().enumerate() {
            let expect = n as f64 * f[i] as f64 / total as f64;
            if expect == 0.0 {
                assert_eq!(c, 0, "zero bin {i} sampled");
                continue;
            }
            chi2 += (c as f64 - expect).powi(2) / expect;
            dof += 1;
        }
        assert!(
            chi2 < chi2_crit((dof - 1) as f64),
            "chi2 {chi2} dof {}",
            dof - 1
        );
        // The pdf integrates to 1.
        let s: f32 = f.iter().map(|&v| v / d.integral() * 0.25).sum();
        assert!((s - 1.0).abs() < 1e-5);
    }

    #[test]
    fn one_d_invert_undoes_sample() {
        let f = [0.5f32, 2.0, 0.0, 1.0, 3.5, 0.25];
        let d = PiecewiseConstant1D::with_domain(&f, 2.0, 5.0);
        let mut rng = Pcg(7);
        for _ in 0..10_000 {
            let u = rng.uniform();
            let s = d.sample(u);
            let back = d.invert(s.x).unwrap();
            assert!((back - u).abs() < 2e-6, "u {u} -> x {} -> {back}", s.x);
        }
        assert_eq!(d.invert(1.9), None);
        assert_eq!(d.invert(5.1), None);
        assert_eq!(d.pdf(6.0), 0.0);
    }

    #[test]
    fn zero_and_degenerate_functions() {
        let d = PiecewiseConstant1D::new(&[0.0, 0.0, 0.0, 0.0]);
        assert_eq!(d.integral(), 0.0);
        let s = d.sample(0.6);
        assert!((s.x - 0.6).abs() < 1e-6 && s.pdf == 0.0);
        let d = PiecewiseConstant1D::new(&[]);
        assert_eq!(d.size(), 1);
        let s = d.sample(0.3);
        assert!(s.x.is_finite());
        let d = PiecewiseConstant1D::new(&[f32::NAN, 1.0, -1.0]);
        assert!((d.integral() - 2.0 / 3.0).abs() < 1e-6);
        // Negative values are sampled by magnitude.
        assert!((d.pdf(0.9) - 1.5).abs() < 1e-5);
    }

    /// Counting the CDF entries <= u (short tables) finds the interval bisection finds,
    /// including at the CDF's own values, in flat runs of zero-valued bins, and at 0 and
    /// just below 1, for sizes on both sides of the switch.
    #[test]
    fn counted_search_matches_bisection() {
        let mut rng = Pcg(0x0dd_ba11);
        for n in [1, 2, 7, 32, 48, 64, 127, 128, 129, 200] {
            let f: Vec<f32> = (0..n)
                .map(|_| {
                    let v = rng.uniform();
                    if v < 0.3 {
                        0.0
                    } else {
                        v
                    }
                })
                .collect();
            let d = PiecewiseConstant1D::new(&f);
            let bisect = |u: f32| {
                let first_greater = d.cdf.partition_point(|&c| c <= u);
                first_greater.saturating_sub(1).min(n - 1)
            };
            let mut us: Vec<f32> = (0..2000).map(|_| rng.uniform()).collect();
            us.extend(d.cdf.iter().copied());
            us.extend([0.0, crate::math::ONE_MINUS_EPSILON, f32::NAN]);
            for u in us {
                assert_eq!(d.find_interval(u), bisect(u), "n {n} u {u}");
            }
        }
    }

    #[test]
    fn two_d_frequencies_match_function_chi2() {
        let (nu, nv) = (8usize, 5usize);
        let f: Vec<f32> = (0..nu * nv)
            .map(|i| {
                let (u, v) = (i % nu, i / nu);
                if (u + v) % 7 == 0 {
                    0.0
                } else {
                    1.0 + (u as f32 - 3.0).abs() * (v as f32 + 0.5)
                }
            })
            .collect();
        let (lo, hi) = (Vec2::new(-2.0, 1.0), Vec2::new(2.0, 3.5));
        let d = PiecewiseConstant2D::new(&f, nu, nv, lo, hi);
        let cell = (hi - lo) / Vec2::new(nu as f32, nv as f32);
        let total: f64 = f.iter().map(|&v| v as f64).sum();
        assert!((d.integral() as f64 - total * (cell.x * cell.y) as f64).abs() < 1e-4);
        let n = 300_000usize;
        let mut counts = vec![0usize; nu * nv];
        let mut rng = Pcg(99);
        for _ in 0..n {
            let u = Vec2::new(rng.uniform(), rng.uniform());
            let s = d.sample(u);
            let [iu, iv] = s.offset;
            let o = (s.p - lo) / cell;
            assert_eq!(
                ((o.x as usize).min(nu - 1), (o.y as usize).min(nv - 1)),
                (iu, iv)
            );
            assert!((s.pdf - d.pdf(s.p)).abs() <= 1e-5 * s.pdf);
            let back = d.invert(s.p).unwrap();
            assert!(
                (back - u).abs().max_element() < 1e-5,
                "{u} -> {} -> {back}",
                s.p
            );
            counts[iv * nu + iu] += 1;
        }
        let mut chi2 = 0.0;
        let mut dof = 0;
        for (i, &c) in counts.iter().enumerate() {
            let expect = n as f64 * f[i] as f64 / total;
            if expect == 0.0 {
                assert_eq!(c, 0);
                continue;
            }
            chi2 += (c as f64 - expect).powi(2) / expect;
            dof += 1;
        }
        assert!(
            chi2 < chi2_crit((dof - 1) as f64),
            "chi2 {chi2} dof {}",
            dof - 1
        );
        assert_eq!(d.pdf(Vec2::new(3.0, 2.0)), 0.0);
        assert_eq!(d.invert(Vec2::new(0.0, 4.0)), None);
    }
}
