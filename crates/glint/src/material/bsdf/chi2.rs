//! Test-only statistics: the χ² goodness-of-fit harness for BSDF sampling (after
//! pbrt-v4's `bsdfs_test.cpp` and Mitsuba 3's `chi2.py`) and the χ² distribution itself.

use crate::math::PI;
use glam::Vec3;

/// CDF of the χ² distribution with `dof` degrees of freedom (the shared implementation in
/// `math::chi2`).
pub fn chi2_cdf(x: f64, dof: usize) -> f64 {
    if x <= 0.0 || dof == 0 {
        return 0.0;
    }
    crate::math::chi2::chi2_cdf(x, dof as f64)
}

/// Šidák-corrected per-test significance for an overall level `alpha` over `n` tests.
pub fn sidak(alpha: f64, n: usize) -> f64 {
    1.0 - (1.0 - alpha).powf(1.0 / n as f64)
}

#[derive(Debug)]
pub struct Chi2Outcome {
    pub stat: f64,
    pub dof: usize,
    pub p_value: f64,
}

/// The θ×φ grid over the whole sphere (θ from +z).
pub struct Grid {
    pub theta_res: usize,
    pub phi_res: usize,
}

impl Grid {
    pub fn cell(&self, w: Vec3) -> usize {
        let theta = w.z.clamp(-1.0, 1.0).acos();
        let mut phi = w.y.atan2(w.x);
        if phi < 0.0 {
            phi += 2.0 * PI;
        }
        let i = ((theta / PI * self.theta_res as f32) as usize).min(self.theta_res - 1);
        let j = ((phi / (2.0 * PI) * self.phi_res as f32) as usize).min(self.phi_res - 1);
        i * self.phi_res + j
    }
    pub fn len(&self) -> usize {
        self.theta_res * self.phi_res
    }

    /// ∫ over each cell of `g(ω)` dω, by Gauss–Legendre quadrature (`k`×`k` nodes) in
    /// (θ, φ) with the sin θ Jacobian.
    pub fn integrate(&self, k: usize, mut g: impl FnMut(Vec3) -> f64) -> Vec<f64> {
        let (nodes, weights) = gauss_legendre(k);
        let dt = std::f64::consts::PI / self.theta_res as f64;
        let dp = 2.0 * std::f64::consts::PI / self.phi_res as f64;
        let mut out = vec![0.0; self.len()];
        for i in 0..self.theta_res {
            for j in 0..self.phi_res {
                let mut s = 0.0;
                for (a, wa) in nodes.iter().zip(&weights) {
                    let theta = (i as f64 + 0.5 + 0.5 * a) * dt;
                    for (b, wb) in nodes.iter().zip(&weights) {
                        let phi = (j as f64 + 0.5 + 0.5 * b) * dp;
                        let w = Vec3::new(
                            (theta.sin() * phi.cos()) as f32,
                            (theta.sin() * phi.sin()) as f32,
                            theta.cos() as f32,
                        );
                        s += wa * wb * g(w) * theta.sin();
                    }
                }
                out[i * self.phi_res + j] = s * 0.25 * dt * dp;
            }
        }
        out
    }
}

/// Gauss–Legendre nodes and weights on [−1, 1] (Newton on the Legendre recurrence).
pub fn gauss_legendre(n: usize) -> (Vec<f64>, Vec<f64>) {
    let mut x = vec![0.0; n];
    let mut w = vec![0.0; n];
    for i in 0..n {
        let mut z = (std::f64::consts::PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
        let mut dp = 0.0;
        for _ in 0..100 {
            let (mut p0, mut p1) = (1.0, z);
            for k in 2..=n {
                let p2 = ((2 * k - 1) as f64 * z * p1 - (k - 1) as f64 * p0) / k as f64;
                p0 = p1;
                p1 = p2;
            }
            let pn = if n == 1 { z } else { p1 };
            let pn1 = if n == 1 { 1.0 } else { p0 };
            dp = n as f64 * (z * pn - pn1) / (z * z - 1.0);
            let dz = pn / dp;
            z -= dz;
            if dz.abs() < 1e-15 {
                break;
            }
        }
        x[i] = z;
        w[i] = 2.0 / ((1.0 - z * z) * dp * dp);
    }
    (x, w)
}

/// Pearson's χ² of observed vs expected counts, pooling cells with expected count below
/// `min_exp` (pbrt-v4's rule). Samples in a cell of expected count 0 beyond a rounding
/// allowance reject outright.
pub fn chi2_test(obs: &[f64], exp: &[f64], n: usize, min_exp: f64) -> Result<Chi2Outcome, String> {
    let mut idx: Vec<usize> = (0..obs.len()).collect();
    idx.sort_by(|&a, &b| exp[a].partial_cmp(&exp[b]).unwrap());
    let (mut pool_o, mut pool_e, mut stat, mut dof) = (0.0, 0.0, 0.0, 0usize);
    for &c in &idx {
        if exp[c] == 0.0 {
            if obs[c] > n as f64 * 1e-5 {
                return Err(format!("{} samples in a cell of expected count 0", obs[c]));
            }
        } else if exp[c] < min_exp || (pool_e > 0.0 && pool_e < min_exp) {
            pool_o += obs[c];
            pool_e += exp[c];
        } else {
            let d = obs[c] - exp[c];
            stat += d * d / exp[c];
            dof += 1;
        }
    }
    if pool_e > 0.0 || pool_o > 0.0 {
        let d = pool_o - pool_e;
        stat += d * d / pool_e;
        dof += 1;
    }
    if dof < 2 {
        return Err(format!("too few degrees of freedom ({dof})"));
    }
    let dof = dof - 1;
    Ok(Chi2Outcome {
        stat,
        dof,
        p_value: 1.0 - chi2_cdf(stat, dof),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn chi2_cdf_matches_tabulated_quantiles() {
        // Upper 1% points of χ²(k) (standard tables).
        for (k, q) in [
            (1usize, 6.634_897),
            (2, 9.210_340),
            (10, 23.209_251),
            (100, 135.806_723),
        ] {
            assert!(
                (chi2_cdf(q, k) - 0.99).abs() < 1e-6,
                "k {k}: {}",
                chi2_cdf(q, k)
            );
        }
        // Median of χ²(3) = 2.365974.
        assert!((chi2_cdf(2.365_974, 3) - 0.5).abs() < 1e-6);
        assert!((crate::math::chi2::ln_gamma(5.0) - 24f64.ln()).abs() < 1e-12);
        assert!(
            (crate::math::chi2::ln_gamma(0.5) - std::f64::consts::PI.sqrt().ln()).abs() < 1e-12
        );
    }

    #[test]
    fn gauss_legendre_integrates_polynomials_exactly() {
        let (x, w) = gauss_legendre(6);
        let s: f64 = x.iter().zip(&w).map(|(x, w)| w * x.powi(10)).sum();
        assert!((s - 2.0 / 11.0).abs() < 1e-13);
    }

    #[test]
    fn chi2_test_rejects_a_wrong_distribution() {
        // Uniform samples over 10 bins against a skewed expectation.
        let obs = vec![1000.0; 10];
        let exp: Vec<f64> = (0..10).map(|i| 10000.0 * (i as f64 + 0.5) / 50.0).collect();
        let r = chi2_test(&obs, &exp, 10000, 5.0).unwrap();
        assert!(r.p_value < 1e-6);
        let r = chi2_test(&obs, &[1000.0; 10], 10000, 5.0).unwrap();
        assert!(r.p_value > 0.99);
    }
}
