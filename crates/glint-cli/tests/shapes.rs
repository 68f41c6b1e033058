//! End-to-end tests of the bilinear patch and Loop subdivision shapes, the spherical camera
//! and the film's imaging ratio, rendered from pbrt-v4 text or the shared scenes.

mod common;
use common::*;

/// Mean and standard error of pixel (x, y) from the film's per-sample variance.
fn pixel_mean_se(img: &Rendered, x: usize, y: usize, spp: u32, c: usize) -> (f64, f64) {
    let i = 3 * (y * img.width + x) + c;
    (
        img.rgb[i] as f64,
        (img.variance[i] as f64 / spp as f64).sqrt(),
    )
}

/// A one-sided square emitter of radiance L, side 2s, at height h above a diffuse plane of
/// albedo a, facing it, given as a `bilinearmesh`. The point below its centre receives
/// E = 4·L·X/√(1+X²)·atan(X/√(1+X²)), X = s/h (four corner rectangles of the classic
/// point-to-parallel-rectangle formula), so its radiance is a·E/π. Direct lighting only
/// (maxdepth 1); the camera sits between emitter and plane and looks straight down with a
/// near-zero box filter, so the centre pixel sees exactly that point.
#[test]
fn emissive_bilinear_patch_lights_a_plane_as_the_analytic_answer() {
    let (l, a, h, s) = (1.5f64, 0.5f64, 1.0f64, 0.5f64);
    let spp = 4096;
    for (name, shape) in [
        (
            "rectangle",
            // p00, p10, p01, p11 with ∂p/∂u × ∂p/∂v = y × x = −z: facing the plane.
            format!("\"point3 P\" [-{s} -{s} {h}  -{s} {s} {h}  {s} -{s} {h}  {s} {s} {h}]"),
        ),
        (
            "two patches",
            // The same square as two rectangles side by side, with explicit indices.
            format!(
                "\"point3 P\" [-{s} -{s} {h}  -{s} {s} {h}  0 -{s} {h}  0 {s} {h}  {s} -{s} {h}  {s} {s} {h}] \"integer indices\" [0 1 2 3  2 3 4 5]"
            ),
        ),
    ] {
        let src = format!(
            r#"LookAt 0 0 0.5  0 0 0  0 1 0
Camera "perspective" "float fov" [10]
Film "rgb" "integer xresolution" [9] "integer yresolution" [9]
Sampler "independent" "integer pixelsamples" [{spp}]
PixelFilter "box" "float xradius" [0.00001] "float yradius" [0.00001]
Integrator "path" "integer maxdepth" [1]
WorldBegin
AttributeBegin
AreaLightSource "diffuse" "rgb L" [{l} {l} {l}]
Shape "bilinearmesh" {shape}
AttributeEnd
Material "diffuse" "rgb reflectance" [{a} {a} {a}]
Shape "trianglemesh" "point3 P" [-50 -50 0  50 -50 0  50 50 0  -50 50 0] "integer indices" [0 1 2 0 2 3]
"#
        );
        let img = render_str(&src, &Opts::default());
        let x = s / h;
        let q = (1.0 + x * x).sqrt();
        let e = 4.0 * l * x / q * (x / q).atan();
        let want = a * e / std::f64::consts::PI;
        let (mean, se) = pixel_mean_se(&img, 4, 4, spp, 1);
        let z = (mean - want) / se.max(1e-9);
        assert!(z.abs() < 4.0, "{name}: {mean} vs {want} (z = {z:.2}, se {se:.2e})");
    }
}

/// iso and the shutter interval scale the image by pbrt-v4's imaging ratio
/// exposure · ISO / 100: a diffuse plane under a distant light (a·E·cosθ/π, exact with
/// whitted) comes out multiplied by 0.5 · 400 / 100 = 2; "whitebalance" applies its matrix.
#[test]
fn iso_shutter_and_whitebalance_change_the_image_as_pbrt() {
    let (a, e) = (0.5f32, 2.0f32);
    let src = |film: &str, shutter: &str| {
        format!(
            r#"LookAt 0 0 5  0 0 0  0 1 0
Camera "perspective" "float fov" [30] {shutter}
Film "rgb" "integer xresolution" [8] "integer yresolution" [8] {film}
Sampler "independent" "integer pixelsamples" [1]
Integrator "whitted"
WorldBegin
LightSource "distant" "rgb L" [{e} {e} {e}] "point3 from" [0 0 1] "point3 to" [0 0 0]
Material "diffuse" "rgb reflectance" [{a} {a} {a}]
Shape "trianglemesh" "point3 P" [-50 -50 0  50 -50 0  50 50 0  -50 50 0] "integer indices" [0 1 2 0 2 3]
"#
        )
    };
    let base = render_str(&src("", ""), &Opts::default());
    let want = a * e / std::f32::consts::PI;
    assert!((base.pixel(3, 3)[0] - want).abs() < 1e-4 * want);
    let scaled = render_str(
        &src(
            "\"float iso\" [400]",
            "\"float shutteropen\" [0.25] \"float shutterclose\" [0.75]",
        ),
        &Opts::default(),
    );
    for (p, q) in base.rgb.iter().zip(&scaled.rgb) {
        assert!(
            (q - 2.0 * p).abs() < 1e-5 * p.abs().max(1e-3),
            "{q} vs 2·{p}"
        );
    }
    // "whitebalance" multiplies every pixel by the reader's white-balance matrix.
    let wb_src = src("\"float whitebalance\" [3000]", "");
    let m = glint_io::parse_pbrt_str(&wb_src, "t.pbrt", std::path::Path::new("."))
        .unwrap()
        .desc
        .film
        .white_balance
        .unwrap();
    let wb = render_str(&wb_src, &Opts::default());
    let (b, w) = (base.pixel(3, 3), wb.pixel(3, 3));
    for c in 0..3 {
        let want = m[c][0] * b[0] + m[c][1] * b[1] + m[c][2] * b[2];
        assert!(
            (w[c] - want).abs() < 1e-4 * want.abs().max(1e-3),
            "{w:?} vs {want}"
        );
    }
    assert!(
        w[2] > w[0],
        "3000 K white balance makes a neutral surface bluish: {w:?}"
    );
}

/// A spherical camera inside a sphere whose inner wall emits L sees L in every pixel, for
/// both mappings (every pixel's ray hits the wall; none escapes or misses).
#[test]
fn spherical_camera_sees_the_whole_sphere() {
    for mapping in ["equalarea", "equirectangular"] {
        let src = format!(
            r#"LookAt 0.2 -0.1 0.3  1 0 0  0 0 1
Camera "spherical" "string mapping" "{mapping}"
Film "rgb" "integer xresolution" [32] "integer yresolution" [16]
Sampler "independent" "integer pixelsamples" [1]
Integrator "path" "integer maxdepth" [1]
WorldBegin
Material "diffuse" "rgb reflectance" [0 0 0]
AreaLightSource "diffuse" "rgb L" [0.7 0.7 0.7] "bool twosided" true
Shape "sphere" "float radius" [2]
"#
        );
        let img = render_str(&src, &Opts::default());
        for (i, v) in img.rgb.iter().enumerate() {
            assert!((v - 0.7).abs() < 1e-5, "{mapping}: value {i} = {v}");
        }
    }
}

/// killeroo-simple: its two killeroos are `loopsubdiv` shapes. Rendered with the ray-cast
/// integrator, with and without them; they must cover a visible part of the image (the
/// reference picture shows them filling roughly a fifth of the frame).
#[test]
fn killeroo_scene_renders_its_subdivision_surfaces() {
    let path = shared_data("pbrt-v4/pbrt-v4-scenes-killeroos/killeroo-simple.pbrt");
    let small = |d: &mut glint::desc::SceneDesc| {
        d.film.x_resolution = 64;
        d.film.y_resolution = 64;
    };
    let o = Opts::default().spp(1).integrator("raycast");
    let with = render_file_with(&path, &o, small);
    let without = render_file_with(&path, &o, |d| {
        small(d);
        d.shapes.truncate(3);
    });
    let differ = with
        .rgb
        .chunks(3)
        .zip(without.rgb.chunks(3))
        .filter(|(p, q)| p.iter().zip(q.iter()).any(|(a, b)| (a - b).abs() > 1e-3))
        .count();
    let frac = differ as f64 / (64.0 * 64.0);
    assert!(
        (0.05..0.5).contains(&frac),
        "killeroos cover {frac} of the image"
    );
    assert!(with.rgb.iter().all(|v| v.is_finite()));
}
