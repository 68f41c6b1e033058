//! Convergence: the error of a Monte Carlo estimate falls as N^−1/2 with independent samples
//! and faster with low-discrepancy ones on a smooth integrand.
//!
//! Scene: a diffuse plane (albedo a) under a spherical light (radiance L, radius R, centre at
//! height h), seen by an orthographic camera between them that samples each pixel at its
//! centre. With light sampling only (`simplepath`, maxdepth 1) each pixel estimates the
//! direct light at one point, whose exact value is a·L·R²·h/d³ (d the distance to the light's
//! centre; the sphere is entirely above the horizon). The integrand over the light's cone of
//! directions is smooth, so QMC pays.

mod common;
use common::*;

const RES: usize = 24;
const HALF: f32 = 2.0; // screen window half-size in world units
const A: f32 = 0.6;
const L: f32 = 5.0;
const R: f32 = 0.5;
const H: f32 = 1.5;

fn scene(sampler: &str, spp: u32) -> String {
    format!(
        r#"LookAt 0 0.8 0  0 0 0  0 0 1
Camera "orthographic" "float screenwindow" [-{HALF} {HALF} -{HALF} {HALF}]
Film "rgb" "integer xresolution" [{RES}] "integer yresolution" [{RES}]
Sampler "{sampler}" "integer pixelsamples" [{spp}]
PixelFilter "box" "float xradius" [0.00001] "float yradius" [0.00001]
Integrator "simplepath" "integer maxdepth" [1]
WorldBegin
AttributeBegin
  AreaLightSource "diffuse" "rgb L" [{L} {L} {L}]
  Material "diffuse" "rgb reflectance" [0 0 0]
  Translate 0 {H} 0
  Shape "sphere" "float radius" [{R}]
AttributeEnd
Material "diffuse" "rgb reflectance" [{A} {A} {A}]
Shape "trianglemesh" "point3 P" [-10 0 -10  10 0 -10  10 0 10  -10 0 10] "integer indices" [0 1 2 0 2 3]
"#
    )
}

/// Exact radiance of pixel (i, j): its centre sees the plane point (x, 0, z).
fn exact(i: usize, j: usize) -> f32 {
    // Camera right is world +x, camera up world +z (LookAt down −y with up +z).
    let x = -HALF + 2.0 * HALF * (i as f32 + 0.5) / RES as f32;
    let z = HALF - 2.0 * HALF * (j as f32 + 0.5) / RES as f32;
    let d = (x * x + H * H + z * z).sqrt();
    A * L * R * R * H / (d * d * d)
}

fn rmse(sampler: &str, spp: u32) -> f64 {
    let img = render_str(&scene(sampler, spp), &Opts::default());
    let mut se = 0.0f64;
    for j in 0..RES {
        for i in 0..RES {
            let e = (img.pixel(i, j)[1] - exact(i, j)) as f64;
            se += e * e;
        }
    }
    (se / (RES * RES) as f64).sqrt()
}

/// Least-squares slope of log(rmse) against log(N).
fn slope(sampler: &str, spps: &[u32]) -> f64 {
    let pts: Vec<(f64, f64)> = spps
        .iter()
        .map(|&n| ((n as f64).ln(), rmse(sampler, n).ln()))
        .collect();
    let mx = pts.iter().map(|p| p.0).sum::<f64>() / pts.len() as f64;
    let my = pts.iter().map(|p| p.1).sum::<f64>() / pts.len() as f64;
    let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let sxx: f64 = pts.iter().map(|p| (p.0 - mx).powi(2)).sum();
    sxy / sxx
}

#[test]
fn the_scene_is_what_the_formula_says() {
    // Many independent samples land on the exact answer: the formula and the camera
    // mapping agree with the renderer, so the slopes below measure convergence only.
    let img = render_str(&scene("independent", 4096), &Opts::default());
    for (i, j) in [(0, 0), (RES / 2, RES / 2), (3, RES - 2)] {
        let got = img.pixel(i, j)[1];
        let want = exact(i, j);
        assert!(
            (got - want).abs() < 0.01 * want,
            "pixel ({i},{j}): {got} vs {want}"
        );
    }
}

#[test]
fn independent_sampling_converges_as_inverse_square_root() {
    // With 576 pixels the RMSE at each N has ≈ 3% relative noise, so the fitted slope over
    // N = 4…1024 has a standard deviation of ≈ 0.008: ±0.05 is a 6σ band.
    let s = slope("independent", &[4, 16, 64, 256, 1024]);
    assert!((s + 0.5).abs() < 0.05, "slope {s:.3}");
}

#[test]
fn zsobol_converges_measurably_faster() {
    let s = slope("zsobol", &[4, 16, 64, 256, 1024]);
    eprintln!("zsobol slope {s:.3}");
    assert!(s < -0.7, "slope {s:.3}");
    let h = slope("halton", &[4, 16, 64, 256, 1024]);
    eprintln!("halton slope {h:.3}");
    assert!(h < -0.7, "slope {h:.3}");
}
