//! Stochastic progressive photon mapping against analytic answers: direct lighting from
//! its camera pass, and a caustic (light → mirror → diffuse floor) that only its photons
//! carry, Z-tested over independent seeds.

mod common;

use common::{render_str, Opts};
use std::f64::consts::PI;

/// A point light 1 above a diffuse floor (ρ = 0.5), seen straight down by an
/// orthographic camera whose one pixel covers 2·10⁻³ around (0.3, 0, 0).
#[test]
fn camera_pass_gives_lamberts_direct_lighting() {
    let src = "LookAt 0.3 0 0.5  0.3 0 0  0 1 0\n\
        Camera \"orthographic\" \"float screenwindow\" [-0.001 0.001 -0.001 0.001]\n\
        Film \"rgb\" \"integer xresolution\" 1 \"integer yresolution\" 1\n\
        Sampler \"independent\" \"integer pixelsamples\" 16\n\
        PixelFilter \"box\"\n\
        Integrator \"sppm\" \"float radius\" 0.01 \"integer photonsperiteration\" 200000\n\
        WorldBegin\n\
        LightSource \"point\" \"point3 from\" [0 0 1] \"rgb I\" [2 2 2]\n\
        Material \"diffuse\" \"rgb reflectance\" [0.5 0.5 0.5]\n\
        Shape \"disk\" \"float radius\" 5\n";
    let r = render_str(src, &Opts::default());
    // L = ρ/π · I cos θ / d². Photons add nothing: the floor is their only surface, and
    // SPPM leaves first hits to the camera pass (some 70 photons land within the radius
    // over the 16 iterations, so counting them would double the value).
    let d2 = 0.3f64 * 0.3 + 1.0;
    let exact = 0.5 / PI * 2.0 * (1.0 / d2.sqrt()) / d2;
    let got = r.pixel(0, 0)[1] as f64;
    // E varies by O((10⁻³)²) relative over the pixel; the rest is f32 round-off.
    assert!(
        (got / exact - 1.0).abs() < 1e-4,
        "SPPM direct lighting {got}, Lambert {exact}"
    );
    assert_eq!(r.stats.nonfinite_samples, 0);
}

/// A 5° spot light at (0, 0, 0.5) aims up at a mirror (conductor with k = 10⁴, R = 1 to
/// 10⁻⁸) at z = 1, which reflects it onto a diffuse floor (ρ = 0.5) at z = 0. The floor
/// at P = (1, 0, 0) sees the light's image at (0, 0, 1.5): E = I cos θ / d², no direct
/// light (the cone points away from the floor), and no interreflection (the mirror disk,
/// radius 0.25 around (1/3, 0, 1), sends nothing from P back to P).
fn caustic_scene(seed: u32) -> String {
    format!(
        "LookAt 1 0 0.5  1 0 0  0 1 0\n\
        Camera \"orthographic\" \"float screenwindow\" [-0.01 0.01 -0.01 0.01]\n\
        Film \"rgb\" \"integer xresolution\" 1 \"integer yresolution\" 1\n\
        Sampler \"independent\" \"integer pixelsamples\" 32 \"integer seed\" {seed}\n\
        PixelFilter \"box\"\n\
        Integrator \"sppm\" \"float radius\" 0.01 \"integer photonsperiteration\" 20000\n\
            \"integer maxdepth\" 4 \"integer seed\" {seed}\n\
        WorldBegin\n\
        LightSource \"spot\" \"point3 from\" [0 0 0.5] \"point3 to\" [0.333333 0 1]\n\
            \"float coneangle\" 5 \"float conedelta\" 0 \"rgb I\" [1 1 1]\n\
        AttributeBegin\n\
          Material \"conductor\" \"rgb eta\" [1 1 1] \"rgb k\" [10000 10000 10000]\n\
          Translate 0.333333 0 1\n\
          Shape \"disk\" \"float radius\" 0.25\n\
        AttributeEnd\n\
        Material \"diffuse\" \"rgb reflectance\" [0.5 0.5 0.5]\n\
        Translate 1 0 0\n\
        Shape \"disk\" \"float radius\" 0.4\n"
    )
}

#[test]
fn photons_carry_a_mirror_caustic_to_its_analytic_irradiance() {
    let (d2, h) = (1.0f64 + 1.5 * 1.5, 1.5f64);
    let exact = 0.5 / PI * (h / d2.sqrt()) / d2;
    let k = 8;
    let vals: Vec<f64> = (0..k)
        .map(|s| render_str(&caustic_scene(s), &Opts::default()).pixel(0, 0)[1] as f64)
        .collect();
    let mean = vals.iter().sum::<f64>() / k as f64;
    let var = vals.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (k - 1) as f64;
    let se = (var / k as f64).sqrt();
    println!("caustic: {mean:.6} ± {se:.6} (runs {vals:?}), exact {exact:.6}");
    // Student's t with 7 degrees of freedom: |t| > 4 has probability 0.5 %. The radius
    // kernel's bias is second order in r = 0.01 (E is smooth at P): ~10⁻⁴ relative.
    assert!(se > 0.0 && se < 0.05 * exact, "noise {se} vs {exact}");
    assert!(
        (mean - exact).abs() <= 4.0 * se,
        "SPPM caustic {mean} ± {se}, analytic {exact}"
    );
}

/// The path tracer cannot find this caustic (a point-like light seen only via a mirror
/// from a diffuse surface): the same scene renders black, which is why SPPM exists.
#[test]
fn the_path_tracer_misses_the_caustic() {
    let r = render_str(&caustic_scene(0), &Opts::default().integrator("path"));
    assert_eq!(r.pixel(0, 0), [0.0, 0.0, 0.0]);
}
