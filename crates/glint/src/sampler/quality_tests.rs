//! Statistical and structural tests of the samplers (fixed seeds, tolerances from the
//! estimators' variances): determinism, (0,m,2)-net stratification, per-pixel
//! stratification, convergence rates and high-dimensional uniformity.

use super::lowdiscrepancy::{sobol_sample, RandomizeStrategy, Scrambler};
use super::*;
use crate::desc::{Randomization, SamplerDesc, SamplerKind};

fn desc(kind: SamplerKind, spp: u32, r: Randomization, seed: u64) -> SamplerDesc {
    SamplerDesc {
        kind,
        spp,
        seed,
        randomization: r,
        ..SamplerDesc::default()
    }
}

fn make(kind: SamplerKind, spp: u32, r: Randomization, seed: u64) -> Sampler {
    Sampler::new(&desc(kind, spp, r, seed), (64, 48), None, None).0
}

/// Every low-discrepancy sampler in every randomization it supports.
fn all_samplers(spp: u32, seed: u64) -> Vec<(String, Sampler)> {
    use Randomization as R;
    let mut v = vec![
        (
            "independent".to_string(),
            make(SamplerKind::Independent, spp, R::Default, seed),
        ),
        (
            "stratified".to_string(),
            Sampler::Stratified(StratifiedSampler::new(4, 4, true, seed)),
        ),
    ];
    let families = [
        (
            SamplerKind::Halton,
            vec![R::None, R::PermuteDigits, R::Owen],
        ),
        (
            SamplerKind::Sobol,
            vec![R::None, R::PermuteDigits, R::FastOwen, R::Owen],
        ),
        (
            SamplerKind::PaddedSobol,
            vec![R::None, R::PermuteDigits, R::FastOwen, R::Owen],
        ),
        (
            SamplerKind::ZSobol,
            vec![R::None, R::PermuteDigits, R::FastOwen, R::Owen],
        ),
    ];
    for (k, rs) in families {
        for r in rs {
            v.push((format!("{k:?}/{r:?}"), make(k.clone(), spp, r, seed)));
        }
    }
    v
}

fn draws(s: &mut Sampler, p: IVec2, index: u32) -> Vec<f32> {
    s.start_pixel_sample(p, index, 0);
    let mut v = vec![s.get_pixel_2d().x];
    for k in 0..40 {
        if k % 3 == 0 {
            let u = s.get_2d();
            v.extend([u.x, u.y]);
        } else {
            v.push(s.get_1d());
        }
    }
    v
}

#[test]
fn values_are_pure_functions_of_pixel_index_and_dimension() {
    for (name, mut s) in all_samplers(16, 7) {
        let a = draws(&mut s, IVec2::new(3, 5), 9);
        let _ = draws(&mut s, IVec2::new(4, 5), 2); // unrelated work in between
        let mut fresh = s.clone();
        let b = draws(&mut fresh, IVec2::new(3, 5), 9);
        assert_eq!(a, b, "{name}");
        let c = draws(&mut s, IVec2::new(3, 5), 10);
        assert_ne!(a, c, "{name}");
        assert!(a.iter().all(|&u| (0.0..1.0).contains(&u)), "{name}");
        // Starting at a dimension gives what drawing up to it gives (samplers without
        // the pixel-sample special case of dimensions 0 and 1).
        if !name.starts_with("Halton") && !name.starts_with("Sobol/") {
            s.start_pixel_sample(IVec2::new(3, 5), 9, 0);
            for _ in 0..5 {
                s.get_1d();
            }
            let x = s.get_1d();
            s.start_pixel_sample(IVec2::new(3, 5), 9, 5);
            assert_eq!(s.get_1d(), x, "{name}");
        }
    }
}

#[test]
fn seeds_change_randomized_samplers() {
    for (name, mut a) in all_samplers(16, 1) {
        if name.ends_with("/None") {
            continue;
        }
        let mut b = all_samplers(16, 2)
            .into_iter()
            .find(|(n, _)| *n == name)
            .unwrap()
            .1;
        assert_ne!(
            draws(&mut a, IVec2::new(1, 1), 3),
            draws(&mut b, IVec2::new(1, 1), 3),
            "{name}"
        );
    }
}

/// Asserts that `pts` (2^m points) have exactly one point in every elementary interval
/// [i/2^a, (i+1)/2^a) × [j/2^(m−a), (j+1)/2^(m−a)) for every a in 0..=m.
fn assert_02_net(pts: &[(f32, f32)], m: u32, what: &str) {
    assert_eq!(pts.len(), 1 << m);
    for a in 0..=m {
        let (nx, ny) = (1usize << a, 1usize << (m - a));
        let mut seen = vec![0u8; 1 << m];
        for &(x, y) in pts {
            let i = (x as f64 * nx as f64) as usize;
            let j = (y as f64 * ny as f64) as usize;
            seen[i + nx * j] += 1;
        }
        assert!(seen.iter().all(|&c| c == 1), "{what}: m {m}, a {a}");
    }
}

#[test]
fn sobol_dims_0_and_1_are_0m2_nets_scrambled_or_not() {
    for s in [
        Scrambler::None,
        Scrambler::BinaryPermute(0x1234_5678),
        Scrambler::FastOwen(0x9e37_79b9),
        Scrambler::Owen(0x7f4a_7c15),
    ] {
        for m in [1, 2, 4, 7, 10, 12] {
            // First 2^m points, and an aligned later block (also a net).
            for block in [0u64, 5] {
                let pts: Vec<(f32, f32)> = (0..1u64 << m)
                    .map(|i| {
                        let a = (block << m) + i;
                        (sobol_sample(a, 0, s), sobol_sample(a, 1, s))
                    })
                    .collect();
                assert_02_net(&pts, m, &format!("{s:?} block {block}"));
            }
        }
    }
}

#[test]
fn per_pixel_2d_samples_are_stratified() {
    // zsobol and paddedsobol: over one pixel's spp samples (spp a power of 4, and 2·4^k
    // as a 2^m net), every 2-D request is a (0, log2 spp, 2)-net; so is the global
    // Sobol' sampler's in-pixel position.
    use Randomization as R;
    for spp in [4u32, 16, 32, 64, 256] {
        let m = spp.trailing_zeros();
        for (kind, r) in [
            (SamplerKind::ZSobol, R::FastOwen),
            (SamplerKind::ZSobol, R::Owen),
            (SamplerKind::ZSobol, R::None),
            (SamplerKind::PaddedSobol, R::FastOwen),
            (SamplerKind::PaddedSobol, R::PermuteDigits),
        ] {
            let mut s = make(kind.clone(), spp, r, 3);
            for p in [IVec2::new(0, 0), IVec2::new(17, 9), IVec2::new(63, 47)] {
                for skip in [0usize, 1, 6] {
                    let pts: Vec<(f32, f32)> = (0..spp)
                        .map(|i| {
                            s.start_pixel_sample(p, i, 0);
                            for _ in 0..skip {
                                s.get_2d();
                            }
                            let u = s.get_2d();
                            (u.x, u.y)
                        })
                        .collect();
                    assert_02_net(
                        &pts,
                        m,
                        &format!("{kind:?}/{r:?} spp {spp} {p} skip {skip}"),
                    );
                }
            }
        }
        let mut s = make(SamplerKind::Sobol, spp, R::FastOwen, 3);
        let pts: Vec<(f32, f32)> = (0..spp)
            .map(|i| {
                s.start_pixel_sample(IVec2::new(5, 7), i, 0);
                let u = s.get_pixel_2d();
                (u.x, u.y)
            })
            .collect();
        assert_02_net(&pts, m, "sobol pixel samples");
    }
}

#[test]
fn zsobol_warns_and_rounds_up_non_power_of_two_counts() {
    let d = desc(SamplerKind::ZSobol, 20, Randomization::Default, 0);
    let (s, w) = Sampler::new(&d, (32, 32), None, None);
    assert_eq!(s.samples_per_pixel(), 32);
    assert_eq!(w.len(), 1, "{w:?}");
    let (s, w) = Sampler::new(&d, (32, 32), None, Some(64));
    assert_eq!(s.samples_per_pixel(), 64);
    assert!(w.is_empty());
    let (s, w) = s.with_spp_checked(100);
    assert_eq!(s.samples_per_pixel(), 128);
    assert!(w.is_some());
    // The others keep the count (sobol and paddedsobol with pbrt-v4's warning).
    for k in [
        SamplerKind::Sobol,
        SamplerKind::PaddedSobol,
        SamplerKind::Halton,
    ] {
        let (s, w) = Sampler::new(
            &desc(k.clone(), 20, Randomization::Default, 0),
            (8, 8),
            None,
            None,
        );
        assert_eq!(s.samples_per_pixel(), 20);
        assert_eq!(
            w.len(),
            usize::from(k != SamplerKind::Halton),
            "{k:?} {w:?}"
        );
    }
    let (_, w) = Sampler::new(
        &desc(SamplerKind::Halton, 16, Randomization::FastOwen, 0),
        (8, 8),
        None,
        None,
    );
    assert_eq!(w.len(), 1);
}

/// ∫∫ (1 + cos 2πx)(1 + sin 2πy) dx dy = 1 over the unit square.
fn f(x: f32, y: f32) -> f64 {
    let (x, y) = (x as f64, y as f64);
    (1.0 + (std::f64::consts::TAU * x).cos()) * (1.0 + (std::f64::consts::TAU * y).sin())
}

/// Least-squares slope of log RMSE against log N.
fn convergence_slope(kind: SamplerKind, r: Randomization) -> (f64, Vec<f64>) {
    convergence_slope_of(|n| make(kind.clone(), n, r, 11))
}

/// [`convergence_slope`] for the sampler `make_n(n)` of n samples per pixel.
fn convergence_slope_of(make_n: impl Fn(u32) -> Sampler) -> (f64, Vec<f64>) {
    let ns = [16u32, 64, 256, 1024, 4096];
    let pixels: Vec<IVec2> = (0..48)
        .map(|i| IVec2::new((i * 7) % 64, (i * 5) % 48))
        .collect();
    let mut rmse = Vec::new();
    for &n in &ns {
        let mut s = make_n(n);
        let mut se = 0.0;
        for &p in &pixels {
            let mut sum = 0.0;
            for i in 0..n {
                // As the render loop: film position, time, lens, then the integrand's pair.
                s.start_pixel_sample(p, i, 0);
                s.get_pixel_2d();
                s.get_1d();
                s.get_2d();
                let u = s.get_2d();
                sum += f(u.x, u.y);
            }
            se += (sum / n as f64 - 1.0).powi(2);
        }
        rmse.push((se / pixels.len() as f64).sqrt());
    }
    let xs: Vec<f64> = ns.iter().map(|&n| (n as f64).ln()).collect();
    let ys: Vec<f64> = rmse.iter().map(|e| e.max(1e-300).ln()).collect();
    let (mx, my) = (xs.iter().sum::<f64>() / 5.0, ys.iter().sum::<f64>() / 5.0);
    let sxy: f64 = xs.iter().zip(&ys).map(|(x, y)| (x - mx) * (y - my)).sum();
    let sxx: f64 = xs.iter().map(|x| (x - mx).powi(2)).sum();
    (sxy / sxx, rmse)
}

fn fmt(e: &[f64]) -> String {
    e.iter()
        .map(|x| format!("{x:.2e}"))
        .collect::<Vec<_>>()
        .join(" ")
}

#[test]
fn convergence_rates() {
    use Randomization as R;
    let (slope, e) = convergence_slope(SamplerKind::Independent, R::Default);
    eprintln!("independent: slope {slope:.3}, rmse {}", fmt(&e));
    assert!((-0.65..-0.35).contains(&slope), "independent slope {slope}");
    // Jittered sampling of a smooth integrand in d dimensions: RMSE ∝ N^(-1/2 - 1/d), so
    // N^-1 in 2-D (independent samples: N^-1/2).
    let (slope, e) = convergence_slope_of(|n| {
        let side = (n as f64).sqrt() as u32;
        Sampler::Stratified(StratifiedSampler::new(side, side, true, 11))
    });
    eprintln!("stratified: slope {slope:.3}, rmse {}", fmt(&e));
    assert!(slope < -0.7, "stratified slope {slope} ({e:?})");
    for (k, r) in [
        (SamplerKind::Halton, R::PermuteDigits),
        (SamplerKind::Halton, R::Owen),
        (SamplerKind::Sobol, R::FastOwen),
        (SamplerKind::Sobol, R::Owen),
        (SamplerKind::PaddedSobol, R::FastOwen),
        (SamplerKind::ZSobol, R::FastOwen),
        (SamplerKind::ZSobol, R::Owen),
        (SamplerKind::ZSobol, R::PermuteDigits),
    ] {
        let (slope, e) = convergence_slope(k.clone(), r);
        eprintln!("{k:?}/{r:?}: slope {slope:.3}, rmse {}", fmt(&e));
        assert!(slope < -0.7, "{k:?}/{r:?} slope {slope} ({e:?})");
    }
}

#[test]
fn high_dimensions_are_uniform() {
    // n draws of one dimension over pixels and sample indices: mean 1/2 and variance 1/12
    // within 4σ of their sampling distributions (σ² = 1/(12n) and 1/(180n)).
    let n = 8192u32;
    for dim in [50u32, 200, 1500] {
        for (name, mut s) in all_samplers(64, 5) {
            let (mut sum, mut sum2) = (0.0f64, 0.0f64);
            for k in 0..n {
                let p = IVec2::new((k / 64 % 64) as i32, (k / 4096) as i32);
                s.start_pixel_sample(p, k % 64, dim);
                let u = s.get_1d() as f64;
                sum += u;
                sum2 += (u - 0.5).powi(2);
            }
            let mean = sum / n as f64;
            let var = sum2 / n as f64;
            let sm = (1.0 / 12.0 / n as f64).sqrt();
            let sv = (1.0 / 180.0 / n as f64).sqrt();
            assert!(
                (mean - 0.5).abs() < 4.0 * sm,
                "{name} dim {dim}: mean {mean}"
            );
            assert!(
                (var - 1.0 / 12.0).abs() < 4.0 * sv,
                "{name} dim {dim}: var {var}"
            );
        }
    }
}

#[test]
fn strategies_resolve_as_pbrt() {
    let s = make(SamplerKind::ZSobol, 16, Randomization::Default, 0);
    assert!(matches!(s, Sampler::ZSobol(ref z) if z.randomize == RandomizeStrategy::FastOwen));
    let s = make(SamplerKind::Halton, 16, Randomization::Default, 0);
    assert!(matches!(s, Sampler::Halton(ref h) if h.randomize == RandomizeStrategy::PermuteDigits));
}

#[test]
fn independent_pairs_are_jointly_uniform() {
    // The independent sampler's get_2d takes both values from one 64-bit mix: the pairs,
    // and each pair with the 1-D value drawn after it, must still fill a 16×16 grid evenly.
    // χ² with 255 degrees of freedom: mean 255, σ = √510 ≈ 22.6; 5σ above the mean is a
    // false alarm rate below 10⁻⁵ (with fixed seeds the test is deterministic anyway).
    let mut s = make(SamplerKind::Independent, 64, Randomization::Default, 11);
    let (n, bins) = (65_536u32, 16usize);
    let mut pair = vec![0u32; bins * bins];
    let mut next = vec![0u32; bins * bins];
    for k in 0..n {
        s.start_pixel_sample(
            IVec2::new((k % 256) as i32, (k / 256 % 16) as i32),
            k / 4096,
            3,
        );
        let u = s.get_2d();
        let w = s.get_1d();
        let b = |x: f32| ((x * bins as f32) as usize).min(bins - 1);
        pair[b(u.x) * bins + b(u.y)] += 1;
        next[b(u.y) * bins + b(w)] += 1;
    }
    // Pearson's statistic from the shared test (no cell is pooled: each expects 256).
    let expected = vec![n as f64 / (bins * bins) as f64; bins * bins];
    let chi2 = |h: &[u32]| {
        let observed: Vec<f64> = h.iter().map(|&c| c as f64).collect();
        crate::math::chi2::chi2_test(&observed, &expected, 5.0).statistic
    };
    let limit = 255.0 + 5.0 * 510f64.sqrt();
    let (a, b) = (chi2(&pair), chi2(&next));
    assert!(a < limit, "χ² of (x, y) pairs {a} ≥ {limit}");
    assert!(b < limit, "χ² of (y, next 1-D) {b} ≥ {limit}");
}
