//! Area lights with an emission image (pbrt-v4 `AreaLightSource "diffuse" "string filename"`):
//! the radiance at (u, v) is the image at (u, 1 − v) (bilinear, clamped), directly seen and
//! through light sampling; "power" normalises by the image's average luminance; "L" and
//! "filename" together are an error. Also: triangle lights know their plane.

mod common;
use common::*;
use glint::glam::{Vec2, Vec3};
use glint::light::LightSampleContext;
use glint::scene::Scene;
use std::path::{Path, PathBuf};

const HEAD: &str = ORTHO_HEAD;

/// A 2×2 quad at z = 0 facing the camera (+z), uv (0,0) at (−1,−1) and (1,1) at (1,1).
const QUAD: &str = "Shape \"trianglemesh\" \"point3 P\" [-1 -1 0  1 -1 0  1 1 0  -1 1 0] \"point2 uv\" [0 0 1 0 1 1 0 1] \"integer indices\" [0 1 2 0 2 3]\n";

fn temp_dir(tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("glint-emit-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Writes a linear PFM image, rows top first.
fn write_pfm(dir: &Path, name: &str, w: u32, h: u32, texels: &[[f32; 3]]) {
    let mut img = glint_io::image::Image::new(w, h);
    for (k, t) in texels.iter().enumerate() {
        img.set(k as u32 % w, k as u32 / w, *t);
    }
    glint_io::image::write_image(&dir.join(name), &img).unwrap();
}

fn render_in(dir: &Path, src: &str, o: &Opts) -> Rendered {
    let loaded = glint_io::parse_pbrt_str(src, "t.pbrt", dir).unwrap_or_else(|e| panic!("{e}"));
    render_desc(&loaded.desc, o)
}

const RED: [f32; 3] = [1.0, 0.0, 0.0];
const GREEN: [f32; 3] = [0.0, 1.0, 0.0];
const BLUE: [f32; 3] = [0.0, 0.0, 1.0];
const WHITE: [f32; 3] = [1.0, 1.0, 1.0];

#[test]
fn a_visible_emitter_shows_its_image_with_v_flipped() {
    let dir = temp_dir("view");
    // Top row red, green; bottom row blue, white.
    write_pfm(&dir, "e.pfm", 2, 2, &[RED, GREEN, BLUE, WHITE]);
    let src = format!("{HEAD}AttributeBegin\nAreaLightSource \"diffuse\" \"string filename\" \"e.pfm\" \"float scale\" 2\n{QUAD}AttributeEnd\n");
    let img = render_in(&dir, &src, &Opts::default());
    // Picture right is world −x (u near 0); picture top is world +y (v near 1, the image's
    // top row). Corner pixels lie where bilinear clamping gives the texel itself.
    for (i, j, want) in [(15, 0, RED), (0, 0, GREEN), (15, 15, BLUE), (0, 15, WHITE)] {
        let got = img.pixel(i, j);
        for c in 0..3 {
            assert!(
                (got[c] - 2.0 * want[c]).abs() < 1e-6,
                "pixel ({i}, {j}): {got:?}"
            );
        }
    }
    // "power" 10: radiance = texel · Φ / (Ȳ · area · π), with Ȳ the image's average
    // luminance (pbrt-v4 DiffuseAreaLight::Create), applied, as pbrt-v4 does, to each
    // triangle of the mesh with its own area (2).
    let src = format!("{HEAD}AttributeBegin\nAreaLightSource \"diffuse\" \"string filename\" \"e.pfm\" \"float power\" 10\n{QUAD}AttributeEnd\n");
    let img = render_in(&dir, &src, &Opts::default());
    let y_avg = (0.2126 + 0.7152 + 0.0722 + 1.0) / 4.0; // red, green, blue, white
    let k = 10.0 / (y_avg * 2.0 * std::f32::consts::PI);
    let got = img.pixel(0, 15);
    assert!((got[1] - k).abs() < 1e-4 * k, "{got:?} vs {k}");
}

#[test]
fn a_constant_image_lights_the_scene_as_the_same_l() {
    let dir = temp_dir("const");
    write_pfm(&dir, "c.pfm", 1, 1, &[[0.3, 0.6, 0.9]]);
    // A floor lit by a small emitter above it (facing down), seen by the camera.
    let scene = |light: &str| {
        format!(
            "{}Material \"diffuse\" \"rgb reflectance\" [0.5 0.5 0.5]\n\
             Shape \"trianglemesh\" \"point3 P\" [-2 -2 0  2 -2 0  2 2 0  -2 2 0] \"integer indices\" [0 1 2 0 2 3]\n\
             AttributeBegin\nAreaLightSource \"diffuse\" {light}\n\
             Shape \"trianglemesh\" \"point3 P\" [-0.3 -0.3 1  -0.3 0.3 1  0.3 0.3 1  0.3 -0.3 1] \"point2 uv\" [0 0 0 1 1 1 1 0] \"integer indices\" [0 1 2 0 2 3]\n\
             AttributeEnd\n",
            HEAD.replace("\"integer maxdepth\" 1", "\"integer maxdepth\" 3")
        )
    };
    let a = render_in(
        &dir,
        &scene("\"string filename\" \"c.pfm\""),
        &Opts::default(),
    );
    let b = render_in(&dir, &scene("\"rgb L\" [0.3 0.6 0.9]"), &Opts::default());
    assert!(b.rgb.iter().any(|&v| v > 0.01), "the floor is lit");
    // Same random numbers, same paths: only the bilinear weights' rounding differs.
    for (k, (x, y)) in a.rgb.iter().zip(&b.rgb).enumerate() {
        assert!(
            (x - y).abs() <= 1e-5 * y.abs().max(1e-3),
            "value {k}: {x} vs {y}"
        );
    }
}

/// Irradiance at `p` (normal +z) from the scene's lights, estimated with `n` light samples
/// per light: (mean, standard error) per channel.
fn irradiance_estimate(scene: &Scene, p: Vec3, n: usize) -> [(f64, f64); 3] {
    let ctx = LightSampleContext {
        p,
        p_error: Vec3::ZERO,
        n: Vec3::Z,
    };
    let mut state = 0x9e37_79b9_7f4a_7c15u64;
    let mut next = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 40) as f32 / (1u64 << 24) as f32
    };
    let mut out = [(0.0, 0.0); 3];
    for light in &scene.lights {
        let (mut sum, mut sum2) = ([0.0f64; 3], [0.0f64; 3]);
        for _ in 0..n {
            let u = Vec2::new(next(), next());
            if let Some(ls) = light.sample_li(&ctx, u, &scene.shapes) {
                let w = (ls.wi.z.max(0.0) / ls.pdf) as f64;
                for c in 0..3 {
                    let f = ls.l[c] as f64 * w;
                    sum[c] += f;
                    sum2[c] += f * f;
                }
            }
        }
        for c in 0..3 {
            let mean = sum[c] / n as f64;
            let var = (sum2[c] / n as f64 - mean * mean).max(0.0) / n as f64;
            out[c].0 += mean;
            out[c].1 += var; // variances of independent light estimates add
        }
    }
    out.map(|(m, v)| (m, v.sqrt()))
}

#[test]
fn light_samples_see_the_texel_at_their_point() {
    let dir = temp_dir("sample");
    // Left texel red, right texel blue, on a 2×1 light at z = 1 facing down.
    write_pfm(&dir, "rb.pfm", 2, 1, &[RED, BLUE]);
    let src = format!(
        "{HEAD}AttributeBegin\nAreaLightSource \"diffuse\" \"string filename\" \"rb.pfm\"\n\
         Shape \"trianglemesh\" \"point3 P\" [-1 -0.5 1  -1 0.5 1  1 0.5 1  1 -0.5 1] \"point2 uv\" [0 0 0 1 1 1 1 0] \"integer indices\" [0 1 2 0 2 3]\n\
         AttributeEnd\n"
    );
    let loaded = glint_io::parse_pbrt_str(&src, "t.pbrt", &dir).unwrap();
    let (scene, _) = Scene::build(&loaded.desc, &Default::default()).unwrap();
    // Reference by quadrature: u = (x + 1)/2 and the bilinear, clamped image is red 1 for
    // u ≤ 1/4, blue 1 for u ≥ 3/4, linear between. E = ∫ L cosθp cosθl / r² dA.
    let red = |u: f64| ((0.75 - u) / 0.5).clamp(0.0, 1.0);
    for p in [Vec3::new(-0.6, 0.1, 0.0), Vec3::new(0.4, -0.3, 0.3)] {
        let (nx, ny) = (800, 400);
        let (mut er, mut eb) = (0.0f64, 0.0f64);
        for i in 0..nx {
            for j in 0..ny {
                let x = -1.0 + 2.0 * (i as f64 + 0.5) / nx as f64;
                let y = -0.5 + (j as f64 + 0.5) / ny as f64;
                let d = [x - p.x as f64, y - p.y as f64, 1.0 - p.z as f64];
                let r2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
                let cos = d[2] / r2.sqrt(); // both cosines are d.z / r
                let g = cos * cos / r2 * (2.0 / nx as f64) * (1.0 / ny as f64);
                let u = (x + 1.0) / 2.0;
                er += red(u) * g;
                eb += (1.0 - red(u)) * g;
            }
        }
        let est = irradiance_estimate(&scene, p, 100_000);
        for (c, want) in [(0, er), (2, eb)] {
            let (mean, se) = est[c];
            assert!(
                (mean - want).abs() < 4.0 * se,
                "at {p}, channel {c}: {mean} ± {se} vs quadrature {want}"
            );
        }
        assert!(est[1].0 == 0.0, "no green anywhere");
        assert!(
            (er - eb).abs() > 0.1 * er.max(eb),
            "the test point sees unequal halves"
        );
    }
}

#[test]
fn l_with_filename_and_unreadable_images_are_located_errors() {
    let dir = temp_dir("err");
    write_pfm(&dir, "c.pfm", 1, 1, &[[1.0, 1.0, 1.0]]);
    let both = format!(
        "{HEAD}AreaLightSource \"diffuse\" \"rgb L\" [1 1 1]\n  \"string filename\" \"c.pfm\"\n{QUAD}"
    );
    let e = glint_io::parse_pbrt_str(&both, "t.pbrt", &dir)
        .expect_err("L and filename together are an error")
        .to_string();
    assert!(
        e.contains("t.pbrt:9:3") && e.contains("\"L\"") && e.contains("\"filename\""),
        "{e}"
    );
    let missing =
        format!("{HEAD}AreaLightSource \"diffuse\" \"string filename\" \"nope.pfm\"\n{QUAD}");
    let e = glint_io::parse_pbrt_str(&missing, "t.pbrt", &dir)
        .expect_err("a missing image is an error")
        .to_string();
    assert!(e.contains("t.pbrt:8:") && e.contains("nope.pfm"), "{e}");
}

/// Triangle lights get their plane ([`glint::light::LightPlane`]: the constant normal of
/// their samples, and for one-sided ones the early return behind them), per triangle of
/// the mesh, one- or two-sided; a sphere does not.
#[test]
fn triangle_lights_know_their_plane() {
    let dir = temp_dir("plane");
    let sphere = "Shape \"sphere\" \"float radius\" 0.1\n";
    for (light, shape, want) in [
        ("\"rgb L\" [1 1 1]", QUAD, true),
        ("\"rgb L\" [1 1 1] \"bool twosided\" true", QUAD, true),
        ("\"rgb L\" [1 1 1]", sphere, false),
    ] {
        let src = format!(
            "{HEAD}AttributeBegin\nAreaLightSource \"diffuse\" {light}\n{shape}AttributeEnd\n"
        );
        let loaded = glint_io::parse_pbrt_str(&src, "t.pbrt", &dir).unwrap();
        let (scene, _) = Scene::build(&loaded.desc, &Default::default()).unwrap();
        assert!(!scene.lights.is_empty());
        for l in &scene.lights {
            let glint::light::Light::DiffuseArea(al) = l else {
                panic!("{l:?}")
            };
            assert_eq!(al.plane.is_some(), want, "{light} {shape}");
            if let Some(plane) = al.plane {
                // The quad faces +z (towards the camera): behind is −z.
                assert!(plane.is_behind(Vec3::new(0.0, 0.0, -1.0)));
                assert!(!plane.is_behind(Vec3::new(0.0, 0.0, 1.0)));
            }
        }
    }
}
