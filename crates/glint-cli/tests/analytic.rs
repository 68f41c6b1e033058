//! Scenes with closed-form answers (../shared/data/analytic/ANALYTIC-TESTS.md), rendered
//! end to end from pbrt-v4 text. Deterministic cases are checked to float precision;
//! Monte Carlo cases with a Z-test on the image mean using the film's own variance.

mod common;
use common::*;
use std::f32::consts::PI;

fn rel_err(a: f32, b: f32) -> f32 {
    (a - b).abs() / b.abs().max(1e-12)
}

/// A diffuse plane (albedo a) under a distant light of irradiance E arriving at θ from the
/// normal has radiance a·E·cosθ/π everywhere, from every direction. Far from the origin,
/// the plane also catches self-intersection ("shadow acne"): one self-shadowed pixel would
/// be black.
#[test]
fn diffuse_plane_under_distant_light_is_a_e_cos_over_pi_everywhere() {
    plane_under_distant_light(false);
}

/// The same plane drawn as an object instance (rotated in its definition, then translated,
/// rotated and non-uniformly scaled by the instance, all of which keep the plane y = 0):
/// hits carried back from object space keep their normals and error bounds, so no acne.
#[test]
fn instanced_plane_under_distant_light_is_a_e_cos_over_pi_everywhere() {
    plane_under_distant_light(true);
}

fn plane_under_distant_light(instanced: bool) {
    for (integrator, depth) in [("whitted", 5), ("path", 1), ("path", 5)] {
        for offset in [0.0f32, 3.0e4] {
            let theta = 60f32.to_radians();
            let (a, e) = (0.5f32, 2.0f32);
            let src = format!(
                r#"LookAt {o} 5 {o}  {o} 0 {o}  0 0 1
Camera "perspective" "float fov" [30]
Film "rgb" "integer xresolution" [24] "integer yresolution" [16]
Sampler "independent" "integer pixelsamples" [2]
PixelFilter "box"
Integrator "{integrator}" "integer maxdepth" [{depth}]
WorldBegin
LightSource "distant" "rgb L" [{e} {e} {e}] "point3 from" [0 0 0] "point3 to" [{tx} {ty} 0]
Material "diffuse" "rgb reflectance" [{a} {a} {a}]
{plane}
"#,
                o = offset,
                plane = if instanced {
                    format!(
                        "ObjectBegin \"plane\"\nRotate 37 0 1 0\nShape \"trianglemesh\" \"point3 P\" [-100 0 -100  100 0 -100  100 0 100  -100 0 100] \"integer indices\" [0 1 2 0 2 3]\nObjectEnd\n\
                         Translate {offset} 0 {offset}\nRotate -20 0 1 0\nScale 1.5 3 2\nObjectInstance \"plane\""
                    )
                } else {
                    format!(
                        "Shape \"trianglemesh\" \"point3 P\" [{m} 0 {m}  {p} 0 {m}  {p} 0 {p}  {m} 0 {p}] \"integer indices\" [0 1 2 0 2 3]",
                        m = offset - 100.0,
                        p = offset + 100.0
                    )
                },
                // Light travels from `from` to `to`: down and sideways at θ from the normal.
                tx = theta.sin(),
                ty = -theta.cos(),
            );
            let img = render_str(&src, &Opts::default());
            let want = a * e * theta.cos() / PI;
            for y in 0..img.height {
                for x in 0..img.width {
                    for c in img.pixel(x, y) {
                        assert!(
                            rel_err(c, want) < 1e-4,
                            "{integrator} depth {depth} offset {offset} instanced {instanced}: pixel ({x},{y}) = {c}, want {want}"
                        );
                    }
                }
            }
        }
    }
}

/// A point light of intensity I at height r above a diffuse plane: the point below it has
/// radiance a·I/(π r²). A near-zero box filter radius puts every sample at the pixel centre,
/// so the centre pixel of an odd-sized image sees exactly that point.
#[test]
fn point_light_falls_off_as_inverse_square() {
    for r in [0.5f32, 1.0, 2.0, 4.0] {
        let (a, i) = (0.8f32, 3.0f32);
        let src = format!(
            r#"LookAt 0 10 0  0 0 0  0 0 1
Camera "perspective" "float fov" [10]
Film "rgb" "integer xresolution" [9] "integer yresolution" [9]
Sampler "independent" "integer pixelsamples" [1]
PixelFilter "box" "float xradius" [0.00001] "float yradius" [0.00001]
Integrator "whitted"
WorldBegin
LightSource "point" "rgb I" [{i} {i} {i}] "point3 from" [0 {r} 0]
Material "diffuse" "rgb reflectance" [{a} {a} {a}]
Shape "trianglemesh" "point3 P" [-50 0 -50  50 0 -50  50 0 50  -50 0 50] "integer indices" [0 1 2 0 2 3]
"#
        );
        let img = render_str(&src, &Opts::default());
        let want = a * i / (PI * r * r);
        let got = img.pixel(4, 4)[0];
        assert!(rel_err(got, want) < 1e-4, "r = {r}: {got} vs {want}");
    }
}

/// The camera inside a diffuse sphere of radius R with a point light of intensity I at the
/// centre: every pixel sees direct radiance a·I/(π R²). This needs the far root of the
/// ray–sphere quadratic (the near one is behind the camera).
#[test]
fn camera_inside_sphere_sees_the_far_wall_lit_by_central_point_light() {
    // The scaled case is the unnormalised-direction regression: in the sphere's object
    // space the ray direction has length 1/2, and t must still come out in world units.
    for (radius, scale) in [(1.0f32, 1.0f32), (0.5, 2.0), (3.0, 0.25)] {
        let (a, i) = (0.5f32, PI);
        let src = format!(
            r#"LookAt 0 0 0  0 0 1  0 1 0
Camera "perspective" "float fov" [120]
Film "rgb" "integer xresolution" [16] "integer yresolution" [16]
Sampler "independent" "integer pixelsamples" [1]
PixelFilter "box"
Integrator "whitted"
WorldBegin
LightSource "point" "rgb I" [{i} {i} {i}]
Material "diffuse" "rgb reflectance" [{a} {a} {a}]
Scale {scale} {scale} {scale}
Shape "sphere" "float radius" [{radius}]
"#
        );
        let img = render_str(&src, &Opts::default());
        let r = radius * scale;
        let want = a * i / (PI * r * r);
        for c in img.rgb.chunks(3) {
            assert!(
                rel_err(c[0], want) < 1e-4,
                "radius {radius} scale {scale}: {} vs {want}",
                c[0]
            );
        }
    }
}

/// Gamma and early clamping: the PNG holds the sRGB encoding of the *mean* linear radiance.
/// A light of L = 0.2 seen directly must be stored as round(255·srgb(0.2)) = 124, not
/// 51 (no transfer curve); a pixel whose samples are half 4.0 and half 0.0 averages to 2.0
/// and is stored as 255, where clamping each sample first would give 188.
#[test]
fn png_encodes_the_mean_after_averaging() {
    let src = r#"LookAt 0 0 0  0 0 1  0 1 0
Camera "perspective" "float fov" [10]
Film "rgb" "integer xresolution" [2] "integer yresolution" [1]
Sampler "stratified" "integer xsamples" [16] "integer ysamples" [16] "bool jitter" false
PixelFilter "box"
Integrator "raycast"
WorldBegin
AttributeBegin
  AreaLightSource "diffuse" "rgb L" [0.2 0.2 0.2]
  Material "diffuse" "rgb reflectance" [0 0 0]
  Shape "trianglemesh" "point3 P" [-10 -10 5  0 -10 5  0 10 5  -10 10 5] "integer indices" [0 2 1 0 3 2]
AttributeEnd
AttributeBegin
  AreaLightSource "diffuse" "rgb L" [4 4 4]
  Material "diffuse" "rgb reflectance" [0 0 0]
  # Covers exactly the upper half of the right pixel: y > 0 at z = 5.
  Shape "trianglemesh" "point3 P" [0 0 5  10 0 5  10 10 5  0 10 5] "integer indices" [0 2 1 0 3 2]
AttributeEnd
"#;
    let img = render_str(src, &Opts::default());
    assert!(
        (img.pixel(0, 0)[0] - 0.2).abs() < 1e-6,
        "{:?}",
        img.pixel(0, 0)
    );
    assert!(
        (img.pixel(1, 0)[0] - 2.0).abs() < 1e-6,
        "{:?}",
        img.pixel(1, 0)
    );
    let png = std::env::temp_dir().join(format!("glint-gamma-{}.png", std::process::id()));
    let image = glint_io::image::Image {
        width: 2,
        height: 1,
        data: img.rgb.clone(),
    };
    glint_io::image::write_image(&png, &image).unwrap();
    let back = glint_io::image::read_png_u8_gray(&png).unwrap();
    assert_eq!(back.2, vec![124, 255]);
}

/// Mean of a path-traced image with its standard error from the film's per-pixel variance.
fn mean_and_stderr(img: &Rendered, spp: u32, channel: usize) -> (f64, f64) {
    let n = (img.width * img.height) as f64;
    let mean = img.rgb.chunks(3).map(|c| c[channel] as f64).sum::<f64>() / n;
    // Var(mean of pixel means) = Σ var_i/spp / n².
    let var = img
        .variance
        .chunks(3)
        .map(|c| c[channel] as f64 / spp as f64)
        .sum::<f64>()
        / (n * n);
    (mean, var.sqrt())
}

/// pbrt-v4's integrator test: a point light of intensity π at the centre of an albedo-0.5
/// sphere gives L = 1 with all bounces; with maxdepth N, direct light is collected at
/// vertices 1…N: L = a I/(π R²) · (1 − a^N)/(1 − a).
#[test]
fn point_light_in_closed_sphere_converges_to_geometric_series() {
    let (a, i) = (0.5f64, std::f64::consts::PI);
    let depth = 8;
    let spp = 64;
    let src = format!(
        r#"LookAt 0 0 0  0 0 1  0 1 0
Camera "perspective" "float fov" [90]
Film "rgb" "integer xresolution" [16] "integer yresolution" [16]
Sampler "independent" "integer pixelsamples" [{spp}]
PixelFilter "box"
Integrator "path" "integer maxdepth" [{depth}]
WorldBegin
LightSource "point" "rgb I" [{i} {i} {i}]
Material "diffuse" "rgb reflectance" [{a} {a} {a}]
Shape "sphere" "float radius" [1]
"#
    );
    let img = render_str(&src, &Opts::default());
    let want = a * i / std::f64::consts::PI * (1.0 - a.powi(depth)) / (1.0 - a);
    let (mean, se) = mean_and_stderr(&img, spp, 1);
    let z = (mean - want) / se.max(1e-9);
    assert!(
        z.abs() < 4.0,
        "mean {mean} want {want} (z = {z:.2}, se {se:.2e})"
    );
}

/// The furnace: inside a closed sphere that emits Le and reflects with albedo a, every pixel
/// is Le·(1 − a^(N+1))/(1 − a) with maxdepth N (emission at vertices 1…N+1).
#[test]
fn emissive_furnace_matches_closed_form() {
    let (a, le) = (0.5f64, 0.5f64);
    let depth = 6;
    let spp = 32;
    let src = format!(
        r#"LookAt 0 0 0  0 0 1  0 1 0
Camera "perspective" "float fov" [90]
Film "rgb" "integer xresolution" [16] "integer yresolution" [16]
Sampler "independent" "integer pixelsamples" [{spp}]
PixelFilter "box"
Integrator "path" "integer maxdepth" [{depth}]
WorldBegin
AttributeBegin
  ReverseOrientation
  AreaLightSource "diffuse" "rgb L" [{le} {le} {le}]
  Material "diffuse" "rgb reflectance" [{a} {a} {a}]
  Shape "sphere" "float radius" [2]
AttributeEnd
"#
    );
    let img = render_str(&src, &Opts::default());
    let want = le * (1.0 - a.powi(depth + 1)) / (1.0 - a);
    let (mean, se) = mean_and_stderr(&img, spp, 0);
    let z = (mean - want) / se.max(1e-9);
    assert!(z.abs() < 4.0, "mean {mean} want {want} (z = {z:.2})");
}

/// Two facing mirrors: every camera ray bounces between them until the depth cap, so with
/// maxdepth M each camera ray spawns exactly M − 1 reflection rays, and the render ends.
#[test]
fn facing_mirrors_stop_at_the_depth_cap() {
    for depth in [1u32, 2, 8, 40] {
        let src = format!(
            r#"LookAt 0 0 0  0 0 1  0 1 0
Camera "perspective" "float fov" [2]
Film "rgb" "integer xresolution" [8] "integer yresolution" [8]
Sampler "independent" "integer pixelsamples" [1]
PixelFilter "box"
Integrator "whitted" "integer maxdepth" [{depth}]
WorldBegin
LightSource "point" "rgb I" [1 1 1] "point3 from" [0 0 0.5]
Material "conductor" "rgb reflectance" [0.9 0.9 0.9]
Shape "trianglemesh" "point3 P" [-1e4 -1e4 1  1e4 -1e4 1  1e4 1e4 1  -1e4 1e4 1] "integer indices" [0 1 2 0 2 3]
Shape "trianglemesh" "point3 P" [-1e4 -1e4 -1  1e4 -1e4 -1  1e4 1e4 -1  -1e4 1e4 -1] "integer indices" [0 1 2 0 2 3]
"#
        );
        let img = render_str(&src, &Opts::default());
        let c = img.counters();
        assert_eq!(c.camera_rays, 64);
        assert_eq!(c.indirect_rays, 64 * (depth as u64 - 1), "maxdepth {depth}");
        assert!(
            img.rgb.iter().all(|v| *v == 0.0),
            "nothing emits and the point light is invisible"
        );
    }
}

const SAMPLERS: [&str; 6] = [
    "independent",
    "stratified",
    "halton",
    "sobol",
    "paddedsobol",
    "zsobol",
];

fn sampler_line(name: &str, spp: u32) -> String {
    if name == "stratified" {
        let side = (spp as f64).sqrt() as u32;
        format!(r#"Sampler "stratified" "integer xsamples" [{side}] "integer ysamples" [{side}]"#)
    } else {
        format!(r#"Sampler "{name}" "integer pixelsamples" [{spp}]"#)
    }
}

/// pbrt-v4's integrator test for every sampler: the emissive furnace (Le = 0.5, a = 0.5)
/// and the point light (I = π) at the centre of an albedo-0.5 sphere both give L = 1 with
/// all bounces. The truncation at maxdepth is included in the expected value; the Z-test
/// uses the film's per-sample variance, which for the stratified and low-discrepancy
/// samplers overestimates the error of the mean (so the test is conservative there).
#[test]
fn closed_sphere_scenes_converge_for_every_sampler() {
    let depth = 10;
    let spp = 64;
    for sampler in SAMPLERS {
        for (what, body) in [
            (
                "furnace",
                r#"AttributeBegin
  ReverseOrientation
  AreaLightSource "diffuse" "rgb L" [0.5 0.5 0.5]
  Material "diffuse" "rgb reflectance" [0.5 0.5 0.5]
  Shape "sphere" "float radius" [1]
AttributeEnd"#,
            ),
            (
                "point light",
                r#"LightSource "point" "rgb I" [3.14159265 3.14159265 3.14159265]
Material "diffuse" "rgb reflectance" [0.5 0.5 0.5]
Shape "sphere" "float radius" [1]"#,
            ),
        ] {
            let src = format!(
                "LookAt 0 0 0  0 0 1  0 1 0\nCamera \"perspective\" \"float fov\" [90]\n\
                 Film \"rgb\" \"integer xresolution\" [10] \"integer yresolution\" [10]\n{}\n\
                 PixelFilter \"box\"\nIntegrator \"path\" \"integer maxdepth\" [{depth}]\nWorldBegin\n{body}\n",
                sampler_line(sampler, spp)
            );
            let img = render_str(&src, &Opts::default());
            let a = 0.5f64;
            let want = if what == "furnace" {
                0.5 * (1.0 - a.powi(depth + 1)) / (1.0 - a)
            } else {
                0.5 * (1.0 - a.powi(depth)) / (1.0 - a)
            };
            let (mean, se) = mean_and_stderr(&img, spp, 1);
            let z = (mean - want) / se.max(1e-9);
            assert!(
                z.abs() < 4.0,
                "{sampler} {what}: mean {mean:.5} want {want:.5} (z = {z:.2})"
            );
        }
    }
}

/// The white furnace: under a uniform environment of radiance 1, an object whose BSDF
/// neither absorbs nor emits disappears — every pixel is 1. Rough microfacet models without
/// multiple scattering lose some energy, so they may only come out darker, never brighter.
#[test]
fn white_furnace_energy_conserving_objects_vanish() {
    for (material, conserving) in [
        (r#"Material "diffuse" "rgb reflectance" [1 1 1]"#, true),
        (r#"Material "dielectric" "float eta" [1.5]"#, true),
        (r#"Material "thindielectric" "float eta" [1.5]"#, true),
        (
            r#"Material "conductor" "rgb reflectance" [0.9999 0.9999 0.9999]"#,
            false,
        ),
        (
            r#"Material "dielectric" "float eta" [1.5] "float roughness" [0.3] "bool remaproughness" false"#,
            false,
        ),
        (
            r#"Material "conductor" "rgb eta" [1 1 1] "rgb k" [1000 1000 1000] "float roughness" [0.5] "bool remaproughness" false"#,
            false,
        ),
    ] {
        let spp = 64;
        let src = format!(
            r#"LookAt 0 0 -4  0 0 0  0 1 0
Camera "perspective" "float fov" [20]
Film "rgb" "integer xresolution" [12] "integer yresolution" [12]
Sampler "independent" "integer pixelsamples" [{spp}]
PixelFilter "box"
Integrator "path" "integer maxdepth" [100]
WorldBegin
LightSource "infinite" "rgb L" [1 1 1]
{material}
Shape "sphere" "float radius" [1]
"#
        );
        let img = render_str(&src, &Opts::default());
        let (mean, se) = mean_and_stderr(&img, spp, 1);
        // Smooth specular paths carry exactly 1 and have zero variance: allow float rounding.
        let tol = 4.0 * se + 1e-4;
        if conserving {
            assert!(
                (mean - 1.0).abs() < tol,
                "{material}: mean {mean:.6} ± {se:.2e}"
            );
        } else {
            // Only "never brighter" is a law here; the lower bound just catches a black or
            // broken BSDF (single-scattering GGX loses well under half its energy).
            assert!(
                mean < 1.0 + tol && mean > 0.5,
                "{material}: mean {mean:.6} ± {se:.2e}"
            );
            eprintln!("{material}: white-furnace mean {mean:.4}");
        }
    }
}

/// Shading normals must not let light through a surface: a plane whose vertex normals lean
/// 45° towards +x, lit only by a point light below it and off to the +x side, stays black on
/// top. (Interpolated normals put that light in the "upper" shading hemisphere; only the
/// geometric normal knows it is underneath.)
#[test]
fn tilted_shading_normals_do_not_leak_light_through_a_surface() {
    for integrator in ["whitted", "path", "simplepath"] {
        let src = format!(
            r#"LookAt 0 4 0  0 0 0  0 0 1
Camera "perspective" "float fov" [40]
Film "rgb" "integer xresolution" [16] "integer yresolution" [16]
Sampler "independent" "integer pixelsamples" [4]
Integrator "{integrator}" "integer maxdepth" [3]
WorldBegin
LightSource "point" "rgb I" [50 50 50] "point3 from" [3 -0.5 0]
Material "diffuse" "rgb reflectance" [0.8 0.8 0.8]
Shape "trianglemesh" "point3 P" [-10 0 -10  10 0 -10  10 0 10  -10 0 10]
  "normal N" [0.7071 0.7071 0  0.7071 0.7071 0  0.7071 0.7071 0  0.7071 0.7071 0]
  "integer indices" [0 1 2 0 2 3]
"#
        );
        let img = render_str(&src, &Opts::default());
        let max = img.rgb.iter().cloned().fold(0.0f32, f32::max);
        assert_eq!(
            max, 0.0,
            "{integrator}: light leaked through the plane (max {max})"
        );
    }
}

/// Interpolated normals must not black out silhouettes ("black fringes"): an icosahedron with
/// vertex normals on its circumsphere, white diffuse, in a uniform white environment. Where
/// the camera sees a face at grazing angles the vertex normals lean away from the viewer, so
/// without shading-normal adaptation `wo` falls below the shading hemisphere and those pixels
/// go black (measured: 1.4% of pixels below 0.5, the darkest 0.007). With it, every path
/// escapes to L = 1 after one bounce unless its direction is lost below the geometric plane,
/// a minority of the cosine lobe, so each pixel's mean stays near 1; 0.5 is over six
/// standard errors below the darkest correct pixel (per-sample values are 0 or ≈1).
#[test]
fn interpolated_normals_leave_no_black_fringes_in_a_white_furnace() {
    let t = (1.0 + 5f32.sqrt()) / 2.0;
    let v: Vec<[f32; 3]> = [
        [-1.0, t, 0.0],
        [1.0, t, 0.0],
        [-1.0, -t, 0.0],
        [1.0, -t, 0.0],
        [0.0, -1.0, t],
        [0.0, 1.0, t],
        [0.0, -1.0, -t],
        [0.0, 1.0, -t],
        [t, 0.0, -1.0],
        [t, 0.0, 1.0],
        [-t, 0.0, -1.0],
        [-t, 0.0, 1.0],
    ]
    .iter()
    .map(|p| {
        let l = (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt();
        [p[0] / l, p[1] / l, p[2] / l]
    })
    .collect();
    let faces = "0 11 5 0 5 1 0 1 7 0 7 10 0 10 11 1 5 9 5 11 4 11 10 2 10 7 6 7 1 8 \
                 3 9 4 3 4 2 3 2 6 3 6 8 3 8 9 4 9 5 2 4 11 6 2 10 8 6 7 9 8 1";
    let pts: String = v
        .iter()
        .map(|p| format!("{} {} {} ", p[0], p[1], p[2]))
        .collect();
    let spp = 64;
    let src = format!(
        r#"LookAt 0 0 4  0 0 0  0 1 0
Camera "perspective" "float fov" [40]
Film "rgb" "integer xresolution" [64] "integer yresolution" [64]
Sampler "independent" "integer pixelsamples" [{spp}]
Integrator "path" "integer maxdepth" [20]
WorldBegin
LightSource "infinite" "rgb L" [1 1 1]
Material "diffuse" "rgb reflectance" [1 1 1]
Shape "trianglemesh" "point3 P" [{pts}] "normal N" [{pts}] "integer indices" [{faces}]
"#
    );
    let img = render_str(&src, &Opts::default());
    let mut darkest = (f32::INFINITY, 0, 0);
    for y in 0..img.height {
        for x in 0..img.width {
            let g = img.pixel(x, y)[1];
            if g < darkest.0 {
                darkest = (g, x, y);
            }
        }
    }
    assert!(
        darkest.0 >= 0.5,
        "black fringe: pixel ({}, {}) = {}",
        darkest.1,
        darkest.2,
        darkest.0
    );
}
