//! Statistical tests of every BxDF: χ² goodness of fit of `sample_f` against `pdf`,
//! agreement of sampled f/pdf with `f`/`pdf`, expectation tests for the stochastic layered
//! BxDFs, white-furnace energy bounds and reciprocity. Fixed seeds throughout; acceptance
//! levels come from the χ² distribution (overall significance 0.01, Šidák-corrected for
//! the number of χ² tests in this file).

use super::chi2::{chi2_cdf, chi2_test, gauss_legendre, sidak, Grid};
use super::rng::Pcg32;
use super::*;
use crate::math::sampling;
use crate::math::Rgb;

/// χ² tests run in this file: 30 histogram tests + 21 layered expectation tests.
const N_TESTS: usize = 51;
const ALPHA: f64 = 0.01;

fn dir(theta_deg: f32) -> Vec3 {
    let (t, p) = (theta_deg.to_radians(), 0.3f32);
    Vec3::new(t.sin() * p.cos(), t.sin() * p.sin(), t.cos())
}

fn cu() -> (Rgb, Rgb) {
    (Rgb::new(0.2, 0.92, 1.1), Rgb::new(3.9, 2.45, 2.14))
}

fn conductor(ax: f32, ay: f32) -> Bxdf {
    let (eta, k) = cu();
    Bxdf::Conductor(ConductorBxdf::new(eta, k, TrowbridgeReitz::new(ax, ay)))
}

fn dielectric(alpha: f32, eta: f32) -> Bxdf {
    Bxdf::Dielectric(DielectricBxdf::new(eta, TrowbridgeReitz::new(alpha, alpha)))
}

const ANGLES: [f32; 3] = [10.0, 45.0, 80.0];

/// Histogram of `sample_f` directions vs n·∫pdf over a 20×40 grid (k×k Gauss–Legendre
/// nodes per cell; the rough dielectric's pdf has creases where microfacets turn
/// back-facing, which need k = 24 to integrate to the statistics' precision); also checks every
/// sample's f and pdf against `f` and `pdf`.
fn chi2_case(name: &str, b: &Bxdf, seed: u64, k: usize) -> Vec<String> {
    let grid = Grid {
        theta_res: 20,
        phi_res: 40,
    };
    let n = 200_000usize;
    let mut fails = Vec::new();
    for (ai, &th) in ANGLES.iter().enumerate() {
        let wo = dir(th);
        let mut rng = Pcg32::new(seed, ai as u64);
        let mut obs = vec![0.0f64; grid.len()];
        let mut worst = 0.0f32;
        for _ in 0..n {
            let uc = rng.uniform();
            let u = Vec2::new(rng.uniform(), rng.uniform());
            let Some(s) = b.sample_f(wo, uc, u, TransportMode::Radiance) else {
                continue;
            };
            if s.pdf == 0.0 || s.f.is_black() || s.is_specular() {
                continue;
            }
            obs[grid.cell(s.wi)] += 1.0;
            let p = b.pdf(wo, s.wi);
            let f = b.f(wo, s.wi, TransportMode::Radiance);
            let rel = |a: f32, c: f32| (a - c).abs() / a.abs().max(c.abs()).max(1e-6);
            worst = worst
                .max(rel(p, s.pdf))
                .max(rel(f.r, s.f.r))
                .max(rel(f.b, s.f.b));
        }
        if worst > 2e-3 {
            fails.push(format!(
                "{name} θo={th}: sample_f vs f/pdf rel. error {worst}"
            ));
        }
        let exp = grid.integrate(k, |w| b.pdf(wo, w) as f64 * n as f64);
        match chi2_test(&obs, &exp, n, 5.0) {
            Ok(r) => {
                eprintln!(
                    "chi2 {name} θo={th}: χ²={:.1} dof={} p={:.4}",
                    r.stat, r.dof, r.p_value
                );
                if r.p_value < sidak(ALPHA, N_TESTS) {
                    fails.push(format!("{name} θo={th}: rejected, {r:?}"));
                }
            }
            Err(e) => fails.push(format!("{name} θo={th}: {e}")),
        }
    }
    fails
}

fn check(fails: Vec<String>) {
    assert!(fails.is_empty(), "{}", fails.join("\n"));
}

#[test]
fn chi2_diffuse_and_diffuse_transmission() {
    let mut f = chi2_case(
        "diffuse",
        &Bxdf::Diffuse(DiffuseBxdf { r: Rgb::splat(0.5) }),
        1,
        8,
    );
    f.extend(chi2_case(
        "diffusetransmission",
        &Bxdf::DiffuseTransmission(DiffuseTransmissionBxdf {
            r: Rgb::splat(0.3),
            t: Rgb::new(0.6, 0.5, 0.4),
        }),
        2,
        8,
    ));
    check(f);
}

#[test]
fn chi2_rough_conductor() {
    let mut f = Vec::new();
    for (i, &(ax, ay)) in [(0.1f32, 0.1f32), (0.3, 0.3), (0.7, 0.7), (0.1, 0.5)]
        .iter()
        .enumerate()
    {
        f.extend(chi2_case(
            &format!("conductor α={ax}×{ay}"),
            &conductor(ax, ay),
            10 + i as u64,
            12,
        ));
    }
    check(f);
}

#[test]
fn chi2_rough_dielectric() {
    let mut f = Vec::new();
    let mut seed = 20;
    for alpha in [0.1f32, 0.5] {
        for eta in [1.5f32, 1.0 / 1.5] {
            seed += 1;
            f.extend(chi2_case(
                &format!("dielectric α={alpha} η={eta:.3}"),
                &dielectric(alpha, eta),
                seed,
                24,
            ));
        }
    }
    check(f);
}

/// The layered BxDFs' `pdf` is pbrt-v4's deliberate approximation of the density of
/// `sample_f`, so a histogram test against it does not apply. What must hold is that
/// sample_f's weights f·|cos|/pdf and the stochastic `f` estimate the same BSDF: per cell
/// of a 16×16 grid (12×12 Gauss–Legendre nodes per cell), E[weight·1{ωi ∈ cell}] = ∫cell f |cos| dω. Both sides are estimated
/// with their variances (the quadrature's from pairs of evaluations at nearly coincident
/// directions, whose hashed random walks are independent), and Σ z² over cells is
/// χ²-distributed. `maxdepth` is raised to 100 so the two walks' different truncation
/// points (pbrt-v4's f reaches one bounce further than its Sample_f) do not matter.
fn layered_case(name: &str, b: &Bxdf, seed: u64) -> Vec<String> {
    let grid = Grid {
        theta_res: 16,
        phi_res: 16,
    };
    let n = 100_000usize;
    let mut fails = Vec::new();
    for (ai, &th) in ANGLES.iter().enumerate() {
        let wo = dir(th);
        let mut rng = Pcg32::new(seed, ai as u64);
        let (mut s1, mut s2, mut cnt) = (
            vec![0.0f64; grid.len()],
            vec![0.0f64; grid.len()],
            vec![0usize; grid.len()],
        );
        for _ in 0..n {
            let uc = rng.uniform();
            let u = Vec2::new(rng.uniform(), rng.uniform());
            let Some(s) = b.sample_f(wo, uc, u, TransportMode::Radiance) else {
                continue;
            };
            if s.pdf == 0.0 || s.is_specular() {
                continue;
            }
            let w = (s.f.average() * s.wi.z.abs() / s.pdf) as f64;
            let c = grid.cell(s.wi);
            s1[c] += w;
            s2[c] += w * w;
            cnt[c] += 1;
        }
        let (nodes, weights) = gauss_legendre(12);
        let dt = std::f64::consts::PI / grid.theta_res as f64;
        let dp = 2.0 * std::f64::consts::PI / grid.phi_res as f64;
        let (mut stat, mut dof) = (0.0f64, 0usize);
        for i in 0..grid.theta_res {
            for j in 0..grid.phi_res {
                let c = i * grid.phi_res + j;
                if cnt[c] < 30 {
                    continue;
                }
                let (mut q, mut qv) = (0.0f64, 0.0f64);
                for (x, wx) in nodes.iter().zip(&weights) {
                    let theta = (i as f64 + 0.5 + 0.5 * x) * dt;
                    for (y, wy) in nodes.iter().zip(&weights) {
                        let phi = (j as f64 + 0.5 + 0.5 * y) * dp;
                        let at = |t: f64| {
                            Vec3::new(
                                (t.sin() * phi.cos()) as f32,
                                (t.sin() * phi.sin()) as f32,
                                t.cos() as f32,
                            )
                        };
                        let (w1, w2) = (at(theta), at(theta + 1e-4));
                        let fa = b.f(wo, w1, TransportMode::Radiance).average() as f64;
                        let fb = b.f(wo, w2, TransportMode::Radiance).average() as f64;
                        let k = wx * wy * 0.25 * dt * dp * theta.sin() * theta.cos().abs();
                        q += k * 0.5 * (fa + fb);
                        qv += k * k * (fa - fb) * (fa - fb) / 4.0;
                    }
                }
                let mean = s1[c] / n as f64;
                let var_s = (s2[c] / n as f64 - mean * mean) / n as f64;
                let var = var_s + qv;
                if var <= 0.0 {
                    continue;
                }
                stat += (mean - q) * (mean - q) / var;
                dof += 1;
            }
        }
        let p = 1.0 - chi2_cdf(stat, dof);
        eprintln!("layered {name} θo={th}: Σz²={stat:.1} cells={dof} p={p:.4}");
        if dof < 10 || p < sidak(ALPHA, N_TESTS) {
            fails.push(format!(
                "{name} θo={th}: Σz²={stat:.1} over {dof} cells, p={p:.2e}"
            ));
        }
    }
    fails
}

fn coated_diffuse(alpha: f32, albedo: f32, g: f32) -> Bxdf {
    Bxdf::CoatedDiffuse(LayeredBxdf::new(
        DielectricBxdf::new(1.5, TrowbridgeReitz::new(alpha, alpha)),
        DiffuseBxdf {
            r: Rgb::new(0.7, 0.5, 0.3),
        },
        0.1,
        Rgb::splat(albedo),
        g,
        100,
        1,
    ))
}

fn coated_conductor(top_alpha: f32, alpha: f32) -> Bxdf {
    let (eta, k) = cu();
    Bxdf::CoatedConductor(LayeredBxdf::new(
        DielectricBxdf::new(1.5, TrowbridgeReitz::new(top_alpha, top_alpha)),
        ConductorBxdf::new(eta / 1.5, k / 1.5, TrowbridgeReitz::new(alpha, alpha)),
        0.01,
        Rgb::BLACK,
        0.0,
        100,
        1,
    ))
}

#[test]
fn layered_sample_f_and_f_agree_in_expectation() {
    let mut f = Vec::new();
    f.extend(layered_case(
        "coateddiffuse smooth",
        &coated_diffuse(0.0, 0.0, 0.0),
        31,
    ));
    f.extend(layered_case(
        "coateddiffuse α=0.3 medium",
        &coated_diffuse(0.3, 0.6, 0.4),
        32,
    ));
    f.extend(layered_case(
        "coateddiffuse α=0.3",
        &coated_diffuse(0.3, 0.0, 0.4),
        32,
    ));
    f.extend(layered_case(
        "coateddiffuse smooth medium",
        &coated_diffuse(0.0, 0.6, 0.4),
        32,
    ));
    f.extend(layered_case(
        "coateddiffuse smooth medium g=0",
        &coated_diffuse(0.0, 0.6, 0.0),
        32,
    ));
    f.extend(layered_case(
        "coatedconductor smooth/α=0.3",
        &coated_conductor(0.0, 0.3),
        33,
    ));
    f.extend(layered_case(
        "coatedconductor α=0.2/α=0.5",
        &coated_conductor(0.2, 0.5),
        34,
    ));
    check(f);
}

/// Mean and standard error of the single-sample albedo estimator f·|cos|/pdf.
fn albedo(b: &Bxdf, wo: Vec3, mode: TransportMode, n: usize, seed: u64) -> (f64, f64, f32) {
    let mut rng = Pcg32::new(seed, 0);
    let (mut s1, mut s2, mut wmax) = (0.0f64, 0.0f64, 0.0f32);
    for _ in 0..n {
        let uc = rng.uniform();
        let u = Vec2::new(rng.uniform(), rng.uniform());
        if let Some(s) = b.sample_f(wo, uc, u, mode) {
            if s.pdf > 0.0 {
                let w = s.f.max_component() * s.wi.z.abs() / s.pdf;
                wmax = wmax.max(w);
                s1 += w as f64;
                s2 += (w * w) as f64;
            }
        }
    }
    let m = s1 / n as f64;
    (
        m,
        ((s2 / n as f64 - m * m).max(0.0) / n as f64).sqrt(),
        wmax,
    )
}

#[test]
fn white_furnace_energy_bounds() {
    let imp = TransportMode::Importance;
    // Lambertian: every weight is exactly R.
    let (m, _, wmax) = albedo(
        &Bxdf::Diffuse(DiffuseBxdf { r: Rgb::splat(0.8) }),
        dir(30.0),
        imp,
        10_000,
        1,
    );
    assert!((m - 0.8).abs() < 1e-5 && (wmax - 0.8).abs() < 1e-5);
    // Smooth dielectric: R + T = 1 exactly per sample in Importance mode.
    for th in ANGLES {
        for eta in [1.5f32, 1.0 / 1.5] {
            let (m, sd, wmax) = albedo(&dielectric(0.0, eta), dir(th), imp, 10_000, 2);
            assert!(
                (m - 1.0).abs() < 1e-5 && sd < 1e-5 && wmax < 1.0 + 1e-5,
                "η {eta} θ {th}: {m}"
            );
        }
    }
    // Rough conductor with |F| ≈ 1 (η = 1, k = 1000) and rough dielectrics in Importance
    // mode: VNDF sampling makes every weight F·G/G1 ≤ 1 (energy is lost, never gained),
    // and at α = 0.1 almost nothing is lost at moderate angles.
    let mirror = |a: f32| {
        Bxdf::Conductor(ConductorBxdf::new(
            Rgb::WHITE,
            Rgb::splat(1000.0),
            TrowbridgeReitz::new(a, a),
        ))
    };
    for th in ANGLES {
        for b in [
            mirror(0.1),
            mirror(0.7),
            dielectric(0.1, 1.5),
            dielectric(0.5, 1.5),
            dielectric(0.1, 1.0 / 1.5),
            dielectric(0.5, 1.0 / 1.5),
        ] {
            let (m, sd, wmax) = albedo(&b, dir(th), imp, 50_000, 3);
            assert!(wmax <= 1.0 + 1e-4, "{b:?} θ {th}: weight {wmax} > 1");
            assert!(m <= 1.0 + 4.0 * sd, "{b:?} θ {th}: albedo {m} ± {sd}");
        }
        if th <= 45.0 {
            for b in [
                mirror(0.1),
                dielectric(0.1, 1.5),
                dielectric(0.1, if th < 30.0 { 1.0 / 1.5 } else { 1.5 }),
            ] {
                let (m, _, _) = albedo(&b, dir(th), imp, 50_000, 4);
                assert!(m > 0.97, "{b:?} θ {th}: albedo {m} at α = 0.1");
            }
        }
    }
    // Coated diffuse with a white base and no medium: at most 1, and (thin coat, deep walk)
    // the loss is only the escape-limited absorption, so well above the base-only bound.
    for th in ANGLES {
        let b = Bxdf::CoatedDiffuse(LayeredBxdf::new(
            DielectricBxdf::smooth(1.5),
            DiffuseBxdf { r: Rgb::WHITE },
            1e-4,
            Rgb::BLACK,
            0.0,
            100,
            1,
        ));
        let (m, sd, _) = albedo(&b, dir(th), TransportMode::Radiance, 100_000, 5);
        eprintln!("coateddiffuse white furnace θo={th}: {m:.4} ± {sd:.4}");
        assert!(m <= 1.0 + 4.0 * sd && m > 0.9, "θ {th}: albedo {m} ± {sd}");
    }
}

#[test]
fn reflection_is_reciprocal() {
    let bs = [
        Bxdf::Diffuse(DiffuseBxdf { r: Rgb::splat(0.5) }),
        conductor(0.3, 0.3),
        conductor(0.1, 0.5),
        dielectric(0.3, 1.5),
        dielectric(0.3, 1.0 / 1.5),
        Bxdf::DiffuseTransmission(DiffuseTransmissionBxdf {
            r: Rgb::splat(0.3),
            t: Rgb::splat(0.6),
        }),
    ];
    let mut rng = Pcg32::new(9, 9);
    for b in &bs {
        for _ in 0..2000 {
            let a = sampling::sample_uniform_hemisphere(Vec2::new(rng.uniform(), rng.uniform()));
            let c = sampling::sample_uniform_hemisphere(Vec2::new(rng.uniform(), rng.uniform()));
            let (f1, f2) = (
                b.f(a, c, TransportMode::Radiance),
                b.f(c, a, TransportMode::Radiance),
            );
            for k in 0..3 {
                assert!(
                    (f1[k] - f2[k]).abs() <= 1e-4 * f1[k].abs().max(1e-3),
                    "{b:?}: {f1:?} vs {f2:?}"
                );
            }
        }
    }
}

#[test]
fn flags_and_specular_lobes() {
    assert!(dielectric(0.0, 1.5).is_specular());
    assert!(!dielectric(0.2, 1.5).is_specular());
    assert!(conductor(0.0, 0.0).is_specular() && !conductor(0.0, 0.3).is_specular());
    assert!(Bxdf::ThinDielectric(ThinDielectricBxdf { eta: 1.5 }).is_specular());
    assert!(!coated_diffuse(0.0, 0.0, 0.0).is_specular());
    assert!(coated_conductor(0.0, 0.0).is_specular() && !coated_conductor(0.0, 0.2).is_specular());
    let bsdf = |b| Bsdf::new(Vec3::Z, Vec3::X, Vec3::Z, b);
    let wo = dir(40.0);
    assert_eq!(
        bsdf(dielectric(0.2, 1.5))
            .specular_lobes(wo, TransportMode::Radiance)
            .1,
        0
    );
    assert_eq!(
        bsdf(dielectric(0.0, 1.5))
            .specular_lobes(wo, TransportMode::Radiance)
            .1,
        2
    );
    // Thin dielectric: R' + T' = 1 and R' = R + T²R/(1 − R²).
    let thin = Bxdf::ThinDielectric(ThinDielectricBxdf { eta: 1.5 });
    let (l, n) = bsdf(thin).specular_lobes(wo, TransportMode::Radiance);
    assert_eq!(n, 2);
    let r = fresnel::fr_dielectric(wo.z, 1.5);
    let want = r + (1.0 - r) * (1.0 - r) * r / (1.0 - r * r);
    assert!((l[0].1.r - want).abs() < 1e-6 && (l[0].1.r + l[1].1.r - 1.0).abs() < 1e-6);
    assert!((l[1].0 + wo).length() < 1e-6);
    // An all-delta coated conductor's Whitted lobe equals the random walk's mean weight.
    let cc = coated_conductor(0.0, 0.0);
    let (l, n) = bsdf(cc).specular_lobes(wo, TransportMode::Radiance);
    assert_eq!(n, 1);
    let (m, sd, _) = albedo(&cc, wo, TransportMode::Radiance, 200_000, 6);
    let want = l[0].1.max_component() as f64;
    assert!(
        (m - want).abs() < 4.0 * sd + 1e-4,
        "walk {m} ± {sd} vs closed form {want}"
    );
}

#[test]
fn smooth_dielectric_sampling_is_unchanged() {
    // η = 1 passes straight through; TIR from inside beyond the critical angle.
    let b = dielectric(0.0, 1.0);
    let s = b
        .sample_f(dir(30.0), 0.5, Vec2::ZERO, TransportMode::Radiance)
        .unwrap();
    assert_eq!(s.kind, LobeKind::SpecularTransmission);
    assert!((s.wi + dir(30.0)).length() < 1e-6);
    let b = dielectric(0.0, 1.5);
    let inside = -dir(50.0);
    let s = b
        .sample_f(inside, 0.99, Vec2::ZERO, TransportMode::Radiance)
        .unwrap();
    assert_eq!(s.kind, LobeKind::SpecularReflection);
    assert_eq!(s.pdf, 1.0);
}

#[test]
fn f_pdf_is_f_and_pdf_mode_bit_for_bit() {
    let bxdfs = [
        Bxdf::Diffuse(DiffuseBxdf { r: Rgb::splat(0.5) }),
        conductor(0.3, 0.1),
        dielectric(0.3, 1.5),
        dielectric(0.0, 1.5),
        Bxdf::DiffuseTransmission(DiffuseTransmissionBxdf {
            r: Rgb::splat(0.3),
            t: Rgb::splat(0.6),
        }),
        coated_diffuse(0.2, 0.5, 0.0),
        coated_conductor(0.1, 0.3),
    ];
    // A shading normal tilted from the geometric one, so that some pairs are rejected
    // because the two disagree about reflection against transmission.
    let ns = Vec3::new(0.3, -0.2, 1.0).normalize();
    let ng = Vec3::new(0.0, 0.1, 1.0).normalize();
    let mut rng = Pcg32::new(11, 3);
    let mut rejected = 0;
    for bxdf in bxdfs {
        let bsdf = Bsdf::new(ns, Vec3::new(1.0, 0.2, 0.0), ng, bxdf);
        for _ in 0..4000 {
            let mut u = || Vec2::new(rng.uniform(), rng.uniform());
            let wo = sampling::sample_uniform_sphere(u());
            let wi = sampling::sample_uniform_sphere(u());
            for mode in [TransportMode::Radiance, TransportMode::Importance] {
                let (f, pdf) = bsdf.f_pdf(wo, wi, mode);
                let (f0, pdf0) = (bsdf.f(wo, wi, mode), bsdf.pdf_mode(wo, wi, mode));
                let bits = |c: Rgb| [c[0].to_bits(), c[1].to_bits(), c[2].to_bits()];
                assert_eq!(bits(f), bits(f0), "{bxdf:?} {wo:?} {wi:?}");
                assert_eq!(pdf.to_bits(), pdf0.to_bits(), "{bxdf:?} {wo:?} {wi:?}");
                rejected += (f0.is_black() && pdf0 == 0.0) as usize;
            }
        }
    }
    assert!(
        rejected > 0,
        "no pair was rejected: the test misses that branch"
    );
}
