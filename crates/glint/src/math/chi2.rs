//! Pearson's χ² goodness-of-fit test, for the statistical tests of sampling routines
//! (histogram of samples against the integrated pdf; DESIGN.md "Testing").
//!
//! The χ² distribution's tail is the regularized upper incomplete gamma function
//! Q(k/2, x/2), computed by its series for x < a + 1 and by Lentz's continued fraction
//! otherwise (Numerical Recipes §6.2), in f64.

/// ln Γ(x) for x > 0 (Lanczos approximation, g = 7, n = 9; |error| < 1e-14).
pub fn ln_gamma(x: f64) -> f64 {
    const G: f64 = 7.0;
    const C: [f64; 9] = [
        0.999_999_999_999_809_9,
        676.520_368_121_885_1,
        -1_259.139_216_722_402_8,
        771.323_428_777_653_1,
        -176.615_029_162_140_6,
        12.507_343_278_686_905,
        -0.138_571_095_265_720_12,
        9.984_369_578_019_572e-6,
        1.505_632_735_149_311_6e-7,
    ];
    if x < 0.5 {
        // Reflection formula.
        let pi = std::f64::consts::PI;
        return (pi / (pi * x).sin()).ln() - ln_gamma(1.0 - x);
    }
    let x = x - 1.0;
    let mut a = C[0];
    let t = x + G + 0.5;
    for (i, &c) in C.iter().enumerate().skip(1) {
        a += c / (x + i as f64);
    }
    0.5 * (2.0 * std::f64::consts::PI).ln() + (x + 0.5) * t.ln() - t + a.ln()
}

/// Regularized lower incomplete gamma P(a, x) = γ(a, x)/Γ(a), for a > 0, x ≥ 0.
pub fn gamma_p(a: f64, x: f64) -> f64 {
    if x <= 0.0 {
        return 0.0;
    }
    if x < a + 1.0 {
        gamma_series(a, x)
    } else {
        1.0 - gamma_cf(a, x)
    }
}

/// Regularized upper incomplete gamma Q(a, x) = 1 − P(a, x).
pub fn gamma_q(a: f64, x: f64) -> f64 {
    if x <= 0.0 {
        return 1.0;
    }
    if x < a + 1.0 {
        1.0 - gamma_series(a, x)
    } else {
        gamma_cf(a, x)
    }
}

fn gamma_series(a: f64, x: f64) -> f64 {
    let mut ap = a;
    let mut sum = 1.0 / a;
    let mut del = sum;
    for _ in 0..10_000 {
        ap += 1.0;
        del *= x / ap;
        sum += del;
        if del.abs() < sum.abs() * 1e-15 {
            break;
        }
    }
    sum * (-x + a * x.ln() - ln_gamma(a)).exp()
}

fn gamma_cf(a: f64, x: f64) -> f64 {
    const TINY: f64 = 1e-300;
    let mut b = x + 1.0 - a;
    let mut c = 1.0 / TINY;
    let mut d = 1.0 / b;
    let mut h = d;
    for i in 1..10_000 {
        let an = -(i as f64) * (i as f64 - a);
        b += 2.0;
        d = an * d + b;
        if d.abs() < TINY {
            d = TINY;
        }
        c = b + an / c;
        if c.abs() < TINY {
            c = TINY;
        }
        d = 1.0 / d;
        let del = d * c;
        h *= del;
        if (del - 1.0).abs() < 1e-15 {
            break;
        }
    }
    (-x + a * x.ln() - ln_gamma(a)).exp() * h
}

/// P(X ≤ x) for X ~ χ²(dof).
pub fn chi2_cdf(x: f64, dof: f64) -> f64 {
    gamma_p(0.5 * dof, 0.5 * x)
}

/// P(X > x) for X ~ χ²(dof): the p-value of a χ² statistic x.
pub fn chi2_sf(x: f64, dof: f64) -> f64 {
    gamma_q(0.5 * dof, 0.5 * x)
}

/// The outcome of [`chi2_test`].
#[derive(Clone, Debug)]
pub struct Chi2Result {
    pub statistic: f64,
    /// Degrees of freedom: cells after pooling, minus one.
    pub dof: usize,
    pub p_value: f64,
    /// Cells after pooling.
    pub cells: usize,
    /// Why the test failed outright (samples where the pdf is 0), if it did.
    pub message: Option<String>,
}

impl Chi2Result {
    /// Accept at significance level `alpha`.
    pub fn passes(&self, alpha: f64) -> bool {
        self.message.is_none() && self.p_value >= alpha
    }
}

/// Pearson's χ² test of observed counts against expected counts. The cells with the
/// smallest expected counts (zero included) are pooled into one cell of expected count at
/// least `min_expected` (the classic rule of thumb is 5); samples where the whole
/// distribution expects (practically) none fail the test outright.
pub fn chi2_test(observed: &[f64], expected: &[f64], min_expected: f64) -> Chi2Result {
    assert_eq!(observed.len(), expected.len());
    let total: f64 = observed.iter().sum();
    // Cells in increasing order of expected count; the smallest are pooled together until
    // the pool reaches `min_expected` (Mitsuba's rule), so that cells whose expected count
    // a quadrature puts at zero but which hold a sliver of the domain are absorbed.
    let mut order: Vec<usize> = (0..observed.len()).collect();
    order.sort_by(|&a, &b| expected[a].total_cmp(&expected[b]));
    let (mut pool_obs, mut pool_exp) = (0.0, 0.0);
    let mut stat = 0.0;
    let mut cells = 0usize;
    let mut k = 0;
    while k < order.len() && pool_exp < min_expected {
        pool_obs += observed[order[k]];
        pool_exp += expected[order[k]].max(0.0);
        k += 1;
    }
    if pool_exp <= 1e-9 * total.max(1.0) {
        if pool_obs > 0.0 {
            return Chi2Result {
                statistic: f64::INFINITY,
                dof: 0,
                p_value: 0.0,
                cells: 0,
                message: Some(format!(
                    "{pool_obs} samples in cells whose expected count is {pool_exp:.3e}"
                )),
            };
        }
    } else {
        stat += (pool_obs - pool_exp) * (pool_obs - pool_exp) / pool_exp;
        cells += 1;
    }
    for &i in &order[k..] {
        let (o, e) = (observed[i], expected[i]);
        stat += (o - e) * (o - e) / e;
        cells += 1;
    }
    let dof = cells.saturating_sub(1);
    let p_value = if dof == 0 {
        1.0
    } else {
        chi2_sf(stat, dof as f64)
    };
    Chi2Result {
        statistic: stat,
        dof,
        p_value,
        cells,
        message: None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ln_gamma_matches_factorials() {
        let mut f = 1.0f64;
        for n in 1..20 {
            // Γ(n) = (n−1)!
            assert!((ln_gamma(n as f64) - f.ln()).abs() < 1e-10, "n = {n}");
            f *= n as f64;
        }
        assert!((ln_gamma(0.5) - std::f64::consts::PI.sqrt().ln()).abs() < 1e-12);
    }

    #[test]
    fn chi2_quantiles_match_tables() {
        // Critical values at α = 0.01 and 0.05 (standard tables).
        for (dof, x01, x05) in [
            (1.0, 6.634_897, 3.841_459),
            (10.0, 23.209_25, 18.307_04),
            (100.0, 135.806_7, 124.342_1),
        ] {
            assert!((chi2_sf(x01, dof) - 0.01).abs() < 1e-6, "dof {dof}");
            assert!((chi2_sf(x05, dof) - 0.05).abs() < 1e-6, "dof {dof}");
        }
        // dof = 2 is exponential: P(X > x) = e^{−x/2}.
        for x in [0.1, 1.0, 5.0, 30.0] {
            assert!((chi2_sf(x, 2.0) - (-x / 2.0f64).exp()).abs() < 1e-12);
            assert!((chi2_cdf(x, 2.0) + chi2_sf(x, 2.0) - 1.0).abs() < 1e-12);
        }
    }

    #[test]
    fn test_rejects_samples_in_zero_pdf_cells() {
        let r = chi2_test(&[10.0, 5.0, 1.0], &[0.0, 0.0, 0.0], 5.0);
        assert!(!r.passes(0.01) && r.message.is_some());
        // 60 samples where 1 is expected: pooled with a neighbour, still rejected.
        let r = chi2_test(&[100.0, 100.0, 60.0], &[130.0, 129.0, 1.0], 5.0);
        assert!(!r.passes(0.01), "{r:?}");
        let r = chi2_test(&[100.0, 98.0, 102.0], &[100.0, 100.0, 100.0], 5.0);
        assert!(r.passes(0.01), "{r:?}");
        let r = chi2_test(&[150.0, 50.0, 100.0], &[100.0, 100.0, 100.0], 5.0);
        assert!(!r.passes(0.01), "{r:?}");
    }
}
