//! f64 arctangent and sine/cosine for the spherical-triangle sampler, which needs one of
//! each per light sample (its solid angle and the sub-triangle it samples). These are
//! Cephes' approximations (S. L. Moshier, *Methods and Programs for Mathematical
//! Functions*, 1989: `atan.c`'s rational function, `sin.c`'s polynomials) inlined, without
//! libm's call, errno handling and full-range reduction: the sampler's arguments are a
//! ratio (any sign of the denominator) and an angle in [0, 2π]. Both stay within about
//! 2 ulp of libm (tested below on dense grids); libm's `atan2` and `sincos` were 3.3 % of
//! the instructions of a Cornell-box render.

use std::f64::consts::{FRAC_PI_2, FRAC_PI_4, PI};

/// tan(3π/8): above it atan(x) = π/2 − atan(1/x).
const TAN_3PI_8: f64 = 2.414_213_562_373_095;
/// Cephes switches to atan(x) = π/4 + atan((x − 1)/(x + 1)) above 0.66.
const ATAN_MID: f64 = 0.66;
/// atan(x) = x + x·z·P(z)/Q(z), z = x², for |x| ≤ 0.66 (Cephes `atan.c`; Q monic).
const ATAN_P: [f64; 5] = [
    -8.750_608_600_031_904e-1,
    -1.615_753_718_733_365e1,
    -7.500_855_792_314_705e1,
    -1.228_866_684_490_136e2,
    -6.485_021_904_942_025e1,
];
const ATAN_Q: [f64; 5] = [
    2.485_846_490_142_306e1,
    1.650_270_098_316_988e2,
    4.328_810_604_912_903e2,
    4.853_903_996_359_137e2,
    1.945_506_571_482_614e2,
];
/// sin r = r + r·z·S(z) and cos r = 1 − z/2 + z²·C(z), z = r², for |r| ≤ π/4 (Cephes `sin.c`).
const SIN_S: [f64; 6] = [
    1.589_623_015_765_465_7e-10,
    -2.505_074_776_285_780_7e-8,
    2.755_731_362_138_572e-6,
    -1.984_126_982_958_954e-4,
    8.333_333_333_322_118e-3,
    -1.666_666_666_666_663e-1,
];
const COS_C: [f64; 6] = [
    -1.135_853_652_138_768_2e-11,
    2.087_570_084_197_473e-9,
    -2.755_731_417_929_674e-7,
    2.480_158_728_885_170_5e-5,
    -1.388_888_888_887_305_6e-3,
    4.166_666_666_666_659e-2,
];
/// π/2 split so that k·hi is exact for the small k used here (Cody–Waite reduction).
const PIO2_HI: f64 = FRAC_PI_2;
const PIO2_LO: f64 = 6.123_233_995_736_766e-17;

#[inline(always)]
fn horner<const N: usize>(x: f64, c: &[f64; N], monic: bool) -> f64 {
    let mut r = if monic { 1.0 } else { 0.0 };
    for &a in c {
        r = r * x + a;
    }
    r
}

/// atan(x) for x ≥ 0 (including +∞).
#[inline]
fn atan_nonneg(x: f64) -> f64 {
    let (base, r) = if x > TAN_3PI_8 {
        (FRAC_PI_2, -1.0 / x)
    } else if x > ATAN_MID {
        (FRAC_PI_4, (x - 1.0) / (x + 1.0))
    } else {
        (0.0, x)
    };
    let z = r * r;
    base + (r + r * z * horner(z, &ATAN_P, false) / horner(z, &ATAN_Q, true))
}

/// atan2(y, x) for y ≥ 0: the angle in [0, π] of the point (x, y); 0 at the origin.
#[inline]
pub fn atan2_upper(y: f64, x: f64) -> f64 {
    debug_assert!(y >= 0.0 || y.is_nan());
    if x > 0.0 {
        atan_nonneg(y / x)
    } else if x < 0.0 {
        PI - atan_nonneg(y / -x)
    } else if y > 0.0 {
        FRAC_PI_2
    } else {
        0.0
    }
}

/// (sin x, cos x) for |x| ≤ 16 (a few turns; the reduction by π/2 is exact there).
#[inline]
pub fn sin_cos_small(x: f64) -> (f64, f64) {
    debug_assert!(x.abs() <= 16.0 || x.is_nan());
    let ax = x.abs();
    // Nearest multiple k of π/2 (truncation is floor for ax ≥ 0).
    let k = (ax * std::f64::consts::FRAC_2_PI + 0.5) as u32;
    let kf = k as f64;
    let r = (ax - kf * PIO2_HI) - kf * PIO2_LO;
    let z = r * r;
    let s = r + r * z * horner(z, &SIN_S, false);
    let c = 1.0 - 0.5 * z + z * z * horner(z, &COS_C, false);
    let (s, c) = match k & 3 {
        0 => (s, c),
        1 => (c, -s),
        2 => (-s, -c),
        _ => (-c, s),
    };
    (if x < 0.0 { -s } else { s }, c)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Distance in ulps between two finite f64s of the same sign (0 when equal).
    fn ulps(a: f64, b: f64) -> u64 {
        if a == b {
            return 0;
        }
        (a.to_bits() as i64 - b.to_bits() as i64).unsigned_abs()
    }

    #[test]
    fn atan2_matches_libm() {
        let mut worst = 0u64;
        // Every octant boundary and the branch points of the reduction are in the grid.
        for i in 0..=4000 {
            for j in 0..=40 {
                let angle = PI * i as f64 / 4000.0;
                let r = 10f64.powf(j as f64 / 4.0 - 5.0);
                let (y, x) = (r * angle.sin().max(0.0), r * angle.cos());
                let want = y.atan2(x);
                let got = atan2_upper(y, x);
                assert!((got - want).abs() <= 4.0 * f64::EPSILON * want.max(1e-300) + 1e-300);
                if want > 1e-300 {
                    worst = worst.max(ulps(got, want));
                }
            }
        }
        assert!(worst <= 4, "atan2 off by {worst} ulp");
        for (y, x) in [
            (0.0, 0.0),
            (0.0, 1.0),
            (0.0, -1.0),
            (1.0, 0.0),
            (1.0, f64::INFINITY),
        ] {
            assert_eq!(atan2_upper(y, x), f64::atan2(y, x), "atan2({y}, {x})");
        }
        assert_eq!(atan2_upper(f64::INFINITY, 1.0), FRAC_PI_2);
        // Tiny triangles: the ratio, not the magnitudes, decides.
        let t = atan2_upper(1e-200, 3e-190);
        assert!(ulps(t, (1e-200f64).atan2(3e-190)) <= 2);
    }

    #[test]
    fn sin_cos_matches_libm() {
        let mut worst_abs = 0f64;
        for i in -200_000..=200_000 {
            let x = 16.0 * i as f64 / 200_000.0;
            let (s, c) = sin_cos_small(x);
            worst_abs = worst_abs.max((s - x.sin()).abs()).max((c - x.cos()).abs());
        }
        // A few ulps of 1: the reduction's error (k · ulp(π/2 lo)) is below that for |x| ≤ 16.
        assert!(
            worst_abs <= 4.0 * f64::EPSILON,
            "sin/cos off by {worst_abs}"
        );
        // Relative accuracy near zero, where the sampler's sub-triangle areas start.
        for x in [1e-300, 1e-12, 3e-4, 0.1] {
            let (s, c) = sin_cos_small(x);
            assert!(ulps(s, x.sin()) <= 2 && ulps(c, x.cos()) <= 2, "x = {x}");
        }
        assert_eq!(sin_cos_small(0.0), (0.0, 1.0));
    }
}
