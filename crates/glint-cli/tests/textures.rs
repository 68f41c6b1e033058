//! End-to-end texture tests: textured pbrt scenes render the analytic pattern, and alpha
//! cut-outs are invisible and cast no shadow (pbrt-v4 semantics; fractional alpha is a
//! stochastic cut-out with the alpha as its probability).

mod common;
use common::*;
use glint::geometry::Ray;
use glint::glam::Vec3;
use glint::integrator::RayCastAov;
use glint::scene::Scene;
use std::path::Path;

const HEAD: &str = ORTHO_HEAD;

const FLOOR: &str = "Material \"diffuse\" \"rgb reflectance\" [0.5 0.5 0.5]\n\
    Shape \"trianglemesh\" \"point3 P\" [-2 -2 0  2 -2 0  2 2 0  -2 2 0] \"integer indices\" [0 1 2 0 2 3]\n";

fn occluder(z: f32, x0: f32, alpha: &str) -> String {
    format!(
        "Material \"diffuse\" \"rgb reflectance\" [0.1 0.1 0.1]\nShape \"trianglemesh\" \"point3 P\" [{x0} -3 {z}  5 -3 {z}  5 3 {z}  {x0} 3 {z}] \"integer indices\" [0 1 2 0 2 3] {alpha}\n"
    )
}

#[test]
fn alpha_zero_plane_is_invisible_and_casts_no_shadow() {
    let light_above = "LightSource \"distant\" \"point3 from\" [0 0 10] \"point3 to\" [0 0 0] \"rgb L\" [3 3 3]\n";
    let bare = render_str(&format!("{HEAD}{light_above}{FLOOR}"), &Opts::default());
    // A plane between camera, light and floor, covering the whole view.
    let cut = render_str(
        &format!(
            "{HEAD}{light_above}{FLOOR}{}",
            occluder(1.0, -5.0, "\"float alpha\" 0")
        ),
        &Opts::default(),
    );
    assert_eq!(bare.rgb, cut.rgb, "an alpha-0 plane changed the image");
    let opaque = render_str(
        &format!("{HEAD}{light_above}{FLOOR}{}", occluder(1.0, -5.0, "")),
        &Opts::default(),
    );
    assert_ne!(bare.rgb, opaque.rgb, "the opaque plane should be visible");

    // Light at 45° from +x; a plane at z = 1 over x ≥ 1.2, outside the camera's view,
    // shadows the floor where x ≥ 0.2. With alpha 0 it must not.
    let light_slant =
        "LightSource \"distant\" \"point3 from\" [1 0 1] \"point3 to\" [0 0 0] \"rgb L\" [3 3 3]\n";
    let bare = render_str(&format!("{HEAD}{light_slant}{FLOOR}"), &Opts::default());
    let cut = render_str(
        &format!(
            "{HEAD}{light_slant}{FLOOR}{}",
            occluder(1.0, 1.2, "\"float alpha\" 0")
        ),
        &Opts::default(),
    );
    let opaque = render_str(
        &format!("{HEAD}{light_slant}{FLOOR}{}", occluder(1.0, 1.2, "")),
        &Opts::default(),
    );
    assert_eq!(bare.rgb, cut.rgb, "an alpha-0 plane cast a shadow");
    // Analytic: unshadowed floor radiance = (0.5/π)·3·cos 45°; shadowed = 0.
    let lit = 0.5 / std::f32::consts::PI * 3.0 * std::f32::consts::FRAC_1_SQRT_2;
    for j in 0..16 {
        for i in 0..16 {
            // LookAt down −z with y up: picture right is world −x.
            let x = 1.0 - (i as f32 + 0.5) / 8.0;
            let [r, _, _] = opaque.pixel(i, j);
            if x > 0.3 {
                assert_eq!(r, 0.0, "pixel ({i}, {j}) should be in shadow");
            } else if x < 0.1 {
                assert!((r - lit).abs() < 1e-4, "pixel ({i}, {j}): {r} vs {lit}");
            }
            let [r, _, _] = cut.pixel(i, j);
            assert!((r - lit).abs() < 1e-4, "pixel ({i}, {j}): {r} vs {lit}");
        }
    }
}

#[test]
fn fractional_alpha_blocks_with_its_probability() {
    let src = format!(
        "{HEAD}{FLOOR}{}",
        occluder(1.0, -5.0, "\"float alpha\" 0.3")
    );
    let loaded = glint_io::parse_pbrt_str(&src, "t.pbrt", Path::new(".")).unwrap();
    let (scene, _) = Scene::build(&loaded.desc, &Default::default()).unwrap();
    // Vertical segments from the floor through the plane from a grid of origins: each is a
    // Bernoulli(0.3) trial decided by a hash of the ray.
    let n = 100usize;
    let (mut blocked, mut hit_plane) = (0usize, 0usize);
    for a in 0..n {
        for b in 0..n {
            let o = Vec3::new(
                -0.99 + 1.98 * a as f32 / n as f32,
                -0.99 + 1.98 * b as f32 / n as f32,
                0.5,
            );
            let up = Ray {
                o,
                d: Vec3::Z,
                time: 0.0,
            };
            if scene.intersect_p(&up, 10.0, None) {
                blocked += 1;
            }
            let down = Ray {
                o: o + Vec3::Z * 2.0,
                d: -Vec3::Z,
                time: 0.0,
            };
            if let Some(si) = scene.intersect(&down, f32::INFINITY, None) {
                if (si.p.z - 1.0).abs() < 1e-3 {
                    hit_plane += 1;
                }
            }
        }
    }
    let trials = (n * n) as f64;
    let bound = 4.0 * (0.3 * 0.7 / trials).sqrt();
    for (what, k) in [("shadow", blocked), ("camera", hit_plane)] {
        let f = k as f64 / trials;
        eprintln!("{what} rays: blocked fraction {f:.4} of {trials} (want 0.3 ± {bound:.4})");
        assert!(
            (f - 0.3).abs() < bound,
            "{what} rays: blocked fraction {f}, want 0.3 ± {bound}"
        );
    }
}

#[test]
fn cut_out_sphere_shows_its_far_side() {
    // A unit sphere whose near half (z > 0, v > 1/2) has alpha 0 and far half alpha 1:
    // a checkerboard over (u, 2v). pbrt-v4 continues past a rejected hit, so rays from +z
    // meet the inside of the far half, and shadow rays through the hole are blocked there.
    let src = format!(
        "{HEAD}Texture \"a\" \"float\" \"checkerboard\" \"float uscale\" 1 \"float vscale\" 2 \"float tex1\" 1 \"float tex2\" 0\n\
         Material \"diffuse\"\n\
         Shape \"sphere\" \"float radius\" 1 \"texture alpha\" \"a\"\n"
    );
    let loaded = glint_io::parse_pbrt_str(&src, "t.pbrt", Path::new(".")).unwrap();
    let (scene, _) = Scene::build(&loaded.desc, &Default::default()).unwrap();
    let mut checked = 0;
    for k in 0..50 {
        let (x, y) = (-0.7 + 0.028 * k as f32, 0.45 - 0.017 * k as f32);
        let o = Vec3::new(x, y, 5.0);
        let down = Ray {
            o,
            d: -Vec3::Z,
            time: 0.0,
        };
        let si = scene
            .intersect(&down, f32::INFINITY, None)
            .expect("the far half is opaque");
        let far_z = -(1.0 - x * x - y * y).sqrt();
        assert!(
            (si.p.z - far_z).abs() < 1e-4,
            "({x}, {y}): hit z {} vs {far_z}",
            si.p.z
        );
        assert!(
            (si.t - (5.0 - far_z)).abs() < 1e-4,
            "t {} vs {}",
            si.t,
            5.0 - far_z
        );
        assert!(
            scene.intersect_p(&down, 10.0, None),
            "({x}, {y}): not blocked"
        );
        // Stopping short of the far half, the segment sees only the hole.
        assert!(
            !scene.intersect_p(&down, 5.0, None),
            "({x}, {y}): blocked by the hole"
        );
        checked += 1;
    }
    assert_eq!(checked, 50);
    // Alpha 0 everywhere: invisible from outside and from inside.
    let src = format!("{HEAD}Material \"diffuse\"\nShape \"sphere\" \"float alpha\" 0\n");
    let loaded = glint_io::parse_pbrt_str(&src, "t.pbrt", Path::new(".")).unwrap();
    let (scene, _) = Scene::build(&loaded.desc, &Default::default()).unwrap();
    for o in [Vec3::new(0.1, 0.2, 5.0), Vec3::new(0.1, 0.2, 0.0)] {
        let ray = Ray {
            o,
            d: -Vec3::Z,
            time: 0.0,
        };
        assert!(scene.intersect(&ray, f32::INFINITY, None).is_none());
        assert!(!scene.intersect_p(&ray, 10.0, None));
    }
}

#[test]
fn bump_mapping_on_an_instance_matches_the_same_geometry_in_the_world() {
    // d = 0.3 u + 0.2 v on a 2×2 quad: object-space normal ∝ (−0.15, −0.1, 1); rotated 90°
    // about z it is ∝ (0.1, −0.15, 1). The instance's ∂p/∂v and ∂n/∂u, ∂n/∂v must reach the
    // bump map in world space, as pbrt-v4 transforms a SurfaceInteraction.
    let quad = "Texture \"h\" \"float\" \"bilerp\" \"float v00\" 0 \"float v10\" 0.3 \"float v01\" 0.2 \"float v11\" 0.5\n\
        Material \"diffuse\" \"texture displacement\" \"h\"\n\
        Shape \"trianglemesh\" \"point3 P\" [-1 -1 0  1 -1 0  1 1 0  -1 1 0] \"point2 uv\" [0 0 1 0 1 1 0 1] \"integer indices\" [0 1 2 0 2 3]\n";
    let direct = format!("{HEAD}AttributeBegin\nRotate 90 0 0 1\n{quad}AttributeEnd\n");
    let instanced = format!(
        "{HEAD}ObjectBegin \"q\"\n{quad}ObjectEnd\nAttributeBegin\nRotate 90 0 0 1\nObjectInstance \"q\"\nAttributeEnd\n"
    );
    let want = Vec3::new(0.1, -0.15, 1.0).normalize();
    for src in [direct, instanced] {
        let loaded = glint_io::parse_pbrt_str(&src, "t.pbrt", Path::new(".")).unwrap();
        let (scene, _) = Scene::build(&loaded.desc, &Default::default()).unwrap();
        for (x, y) in [(0.3, -0.4), (-0.5, 0.6)] {
            let ray = Ray {
                o: Vec3::new(x, y, 2.0),
                d: -Vec3::Z,
                time: 0.0,
            };
            let mut si = scene.intersect(&ray, f32::INFINITY, None).expect("hit");
            match &scene.materials[si.material as usize] {
                glint::material::Material::Textured(t) => t.shade(&mut si),
                m => panic!("not a textured material: {m:?}"),
            }
            assert!(
                (si.ns - want).abs().max_element() < 1e-4,
                "({x}, {y}): {} vs {want}",
                si.ns
            );
        }
    }
}

#[test]
fn checkerboard_textured_floor_renders_the_pattern() {
    let src = format!(
        "{HEAD}LightSource \"distant\" \"point3 from\" [0 0 10] \"point3 to\" [0 0 0]\n\
         Texture \"c\" \"spectrum\" \"checkerboard\" \"float uscale\" 2 \"float vscale\" 2 \"rgb tex1\" [0.8 0.1 0.1] \"rgb tex2\" [0.1 0.1 0.8]\n\
         Material \"diffuse\" \"texture reflectance\" \"c\"\n\
         Shape \"trianglemesh\" \"point3 P\" [-1 -1 0  1 -1 0  1 1 0  -1 1 0] \"point2 uv\" [0 0 1 0 1 1 0 1] \"integer indices\" [0 1 2 0 2 3]\n"
    );
    let albedo = render_str(
        &src,
        &Opts {
            aov: Some(RayCastAov::Albedo),
            ..Opts::default()
        }
        .integrator("raycast"),
    );
    let mut checked = 0;
    for j in 0..16 {
        for i in 0..16 {
            // Picture right is world −x (LookAt down −z, y up).
            let (x, y) = (1.0 - (i as f32 + 0.5) / 8.0, 1.0 - (j as f32 + 0.5) / 8.0);
            let (s, t) = (x + 1.0, y + 1.0); // 2u, 2v
                                             // Only pixels well inside a square: jitter and the filter footprint stay inside.
            if (s.fract() - 0.5).abs() > 0.26 || (t.fract() - 0.5).abs() > 0.26 {
                continue;
            }
            let even = (s.floor() as i32 + t.floor() as i32) % 2 == 0;
            let want = if even {
                [0.8, 0.1, 0.1]
            } else {
                [0.1, 0.1, 0.8]
            };
            let got = albedo.pixel(i, j);
            for c in 0..3 {
                assert!(
                    (got[c] - want[c]).abs() < 1e-5,
                    "pixel ({i}, {j}): {got:?} vs {want:?}"
                );
            }
            checked += 1;
        }
    }
    assert!(checked >= 64, "{checked}");
    // And the path tracer renders it: finite, and a red square's radiance is
    // 0.8 · E/π with E = 1 under the default distant light.
    let lit = render_str(&src, &Opts::default());
    assert!(lit.rgb.iter().all(|v| v.is_finite()));
    let [r, _, _] = lit.pixel(12, 12); // s = t = 0.4375: tex1
    assert!((r - 0.8 / std::f32::consts::PI).abs() < 1e-4, "{r}");
}

#[test]
fn image_texture_renders_the_decoded_texels() {
    let dir = std::env::temp_dir().join(format!("glint-cli-tex-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    // A 4×4 image of distinct greys, written as an sRGB PNG.
    let lin: Vec<f32> = (0..16).map(|i| (i as f32 + 1.0) / 17.0).collect();
    let mut img = glint_io::image::Image::new(4, 4);
    for (k, v) in lin.iter().enumerate() {
        img.set((k % 4) as u32, (k / 4) as u32, [*v; 3]);
    }
    glint_io::image::write_image(&dir.join("g.png"), &img).unwrap();
    let src = format!(
        "{HEAD}LightSource \"distant\" \"point3 from\" [0 0 10] \"point3 to\" [0 0 0]\n\
         Texture \"g\" \"spectrum\" \"imagemap\" \"string filename\" \"g.png\" \"string filter\" \"point\"\n\
         Material \"diffuse\" \"texture reflectance\" \"g\"\n\
         Shape \"trianglemesh\" \"point3 P\" [-1 -1 0  1 -1 0  1 1 0  -1 1 0] \"point2 uv\" [0 0 1 0 1 1 0 1] \"integer indices\" [0 1 2 0 2 3]\n"
    );
    let path = dir.join("s.pbrt");
    std::fs::write(&path, src).unwrap();
    let o = Opts {
        aov: Some(RayCastAov::Albedo),
        ..Opts::default()
    }
    .integrator("raycast");
    let r = render_file(&path, &o);
    let srgb = |v: f64| {
        if v <= 0.04045 {
            v / 12.92
        } else {
            ((v + 0.055) / 1.055).powf(2.4)
        }
    };
    for j in 0..16usize {
        for i in 0..16usize {
            // Texel column 3 − i/4 (picture right is world −x, u = (x + 1)/2), row j/4 (the
            // image's top row is v = 1, the top of the picture).
            if i % 4 == 0 || i % 4 == 3 || j % 4 == 0 || j % 4 == 3 {
                continue;
            }
            let k = (j / 4) * 4 + (3 - i / 4);
            let byte = glint_io::image::linear_to_srgb8(lin[k]);
            let want = srgb(byte as f64 / 255.0) as f32;
            let got = r.pixel(i, j)[0];
            assert!(
                (got - want).abs() < 1e-5,
                "pixel ({i}, {j}): {got} vs {want}"
            );
        }
    }
}
