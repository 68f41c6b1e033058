//! Participating media against analytic answers: Beer–Lambert absorption through a slab,
//! emission along a chord of an emitting sphere, and the furnace (a non-absorbing,
//! chromatic, anisotropic scattering sphere under a uniform sky stays exactly as bright as
//! the sky). Z-tests over independent pixels with fixed seeds.

mod common;

use common::{render_str, Opts};

/// Mean and standard error over the pixels of channel `c`.
fn pixel_mean(r: &common::Rendered, c: usize) -> (f64, f64) {
    let v: Vec<f64> = r.rgb.chunks_exact(3).map(|p| p[c] as f64).collect();
    let n = v.len() as f64;
    let mean = v.iter().sum::<f64>() / n;
    let var = v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0);
    (mean, (var / n).sqrt())
}

fn assert_z(name: &str, (mean, se): (f64, f64), exact: f64) {
    println!("{name}: {mean:.5} ± {se:.5}, exact {exact:.5}");
    assert!(
        (mean - exact).abs() <= 4.0 * se + 1e-6,
        "{name}: {mean} ± {se}, exact {exact}"
    );
}

const TOP_DOWN: &str = "LookAt 0 0 5  0 0 0  0 1 0\n\
    Camera \"orthographic\" \"float screenwindow\" [-0.5 0.5 -0.5 0.5]\n\
    Film \"rgb\" \"integer xresolution\" 16 \"integer yresolution\" 16\n\
    PixelFilter \"box\"\n";

#[test]
fn an_absorbing_slab_follows_beer_lambert() {
    // Vacuum above z = 1 and below z = 0, the slab between: the top disk's normal (+z)
    // points away from the slab (inside), the bottom disk's towards it (outside).
    let src = format!(
        "{TOP_DOWN}Sampler \"independent\" \"integer pixelsamples\" 1024\n\
        Integrator \"volpath\" \"integer maxdepth\" 5\n\
        WorldBegin\n\
        MakeNamedMedium \"slab\" \"string type\" \"homogeneous\"\n\
            \"rgb sigma_a\" [0.5 1 2] \"rgb sigma_s\" [0 0 0] \"float scale\" 1\n\
        Material \"interface\"\n\
        AttributeBegin MediumInterface \"slab\" \"\" Translate 0 0 1 Shape \"disk\" \"float radius\" 3 AttributeEnd\n\
        AttributeBegin MediumInterface \"\" \"slab\" Shape \"disk\" \"float radius\" 3 AttributeEnd\n\
        AttributeBegin\n\
          AreaLightSource \"diffuse\" \"rgb L\" [1 1 1]\n\
          Material \"diffuse\" \"rgb reflectance\" [0 0 0]\n\
          Translate 0 0 -0.5 Shape \"disk\" \"float radius\" 3\n\
        AttributeEnd\n"
    );
    let r = render_str(&src, &Opts::default());
    for (c, sigma) in [0.5f64, 1.0, 2.0].into_iter().enumerate() {
        assert_z(&format!("channel {c}"), pixel_mean(&r, c), (-sigma).exp());
    }
}

#[test]
fn an_emitting_sphere_glows_by_its_chord_length() {
    // σ_a = 1, σ_s = 0, Le = (1, 2, 3): along a chord of length c the radiance is
    // Le (1 − e^{−c}) exactly. The pixel covers 10⁻³ around the centre, where c = 2 to
    // within 10⁻⁶.
    let src = "LookAt 0 0 5  0 0 0  0 1 0\n\
        Camera \"orthographic\" \"float screenwindow\" [-0.0005 0.0005 -0.0005 0.0005]\n\
        Film \"rgb\" \"integer xresolution\" 1 \"integer yresolution\" 1\n\
        PixelFilter \"box\"\n\
        Sampler \"independent\" \"integer pixelsamples\" 4\n\
        Integrator \"volpath\"\n\
        WorldBegin\n\
        MakeNamedMedium \"glow\" \"string type\" \"homogeneous\"\n\
            \"rgb sigma_a\" [1 1 1] \"rgb sigma_s\" [0 0 0] \"rgb Le\" [1 2 3]\n\
        MediumInterface \"glow\" \"\"\n\
        Material \"interface\"\n\
        Shape \"sphere\" \"float radius\" 1\n";
    let r = render_str(src, &Opts::default());
    let k = 1.0 - (-2.0f64).exp();
    for (c, le) in [1.0f64, 2.0, 3.0].into_iter().enumerate() {
        let got = r.pixel(0, 0)[c] as f64;
        assert!(
            (got / (le * k) - 1.0).abs() < 1e-4,
            "channel {c}: {got} vs {}",
            le * k
        );
    }
}

/// A sphere of non-absorbing medium in a uniform environment: radiance is L everywhere
/// (nothing is absorbed and the sky is the same from every direction), for any σ_s and g.
/// Scattering, phase sampling, light sampling through the interface and its MIS all have
/// to agree for this to hold; the chromatic σ_s tests the channel MIS of distances.
#[test]
fn a_scattering_sphere_under_a_uniform_sky_passes_the_furnace_test() {
    let src = "LookAt 0 0 5  0 0 0  0 1 0\n\
        Camera \"orthographic\" \"float screenwindow\" [-0.7 0.7 -0.7 0.7]\n\
        Film \"rgb\" \"integer xresolution\" 16 \"integer yresolution\" 16\n\
        PixelFilter \"box\"\n\
        Sampler \"independent\" \"integer pixelsamples\" 256\n\
        Integrator \"volpath\" \"integer maxdepth\" 1000\n\
        WorldBegin\n\
        LightSource \"infinite\" \"rgb L\" [0.8 0.8 0.8]\n\
        MakeNamedMedium \"fog\" \"string type\" \"homogeneous\"\n\
            \"rgb sigma_a\" [0 0 0] \"rgb sigma_s\" [0.5 1 2] \"float g\" 0.6\n\
        MediumInterface \"fog\" \"\"\n\
        Material \"interface\"\n\
        Shape \"sphere\" \"float radius\" 1\n";
    let r = render_str(src, &Opts::default());
    for c in 0..3 {
        assert_z(&format!("furnace channel {c}"), pixel_mean(&r, c), 0.8);
    }
}

/// A camera inside an unbounded medium that absorbs, scatters and emits: in equilibrium
/// L = (σ_a Le + σ_s L) / σ_t, so L = Le in every channel, whatever the albedo and g. This
/// holds only if emission is σ_a Le and scattering events carry σ_s (not σ_t).
#[test]
fn an_unbounded_emitting_medium_sees_its_own_emission() {
    let src = "MediumInterface \"\" \"glow\"\n\
        LookAt 0 0 0  0 0 -1  0 1 0\n\
        Camera \"perspective\" \"float fov\" 60\n\
        Film \"rgb\" \"integer xresolution\" 16 \"integer yresolution\" 16\n\
        PixelFilter \"box\"\n\
        Sampler \"independent\" \"integer pixelsamples\" 64\n\
        Integrator \"volpath\" \"integer maxdepth\" 400\n\
        MakeNamedMedium \"glow\" \"string type\" \"homogeneous\" \"float g\" -0.4\n\
            \"rgb sigma_a\" [0.5 1 0.2] \"rgb sigma_s\" [1 0.5 2] \"rgb Le\" [1 2 3]\n\
        WorldBegin\n";
    let r = render_str(src, &Opts::default());
    for (c, le) in [1.0f64, 2.0, 3.0].into_iter().enumerate() {
        assert_z(&format!("equilibrium channel {c}"), pixel_mean(&r, c), le);
    }
}

/// The furnace test through BDPT with a perspective camera: light subpaths scatter in the
/// fog and connect to camera vertices and to the lens (splats), all of which must add up
/// to the sky's radiance again. A box filter keeps each splat in one pixel, so pixels stay
/// independent estimates.
#[test]
fn bdpt_passes_the_furnace_test() {
    let src = "LookAt 0 0 4  0 0 0  0 1 0\n\
        Camera \"perspective\" \"float fov\" 30\n\
        Film \"rgb\" \"integer xresolution\" 16 \"integer yresolution\" 16\n\
        PixelFilter \"box\"\n\
        Sampler \"independent\" \"integer pixelsamples\" 512\n\
        Integrator \"bdpt\" \"integer maxdepth\" 100\n\
        WorldBegin\n\
        LightSource \"infinite\" \"rgb L\" [0.8 0.8 0.8]\n\
        MakeNamedMedium \"fog\" \"string type\" \"homogeneous\"\n\
            \"rgb sigma_a\" [0 0 0] \"rgb sigma_s\" [0.5 1 1.5] \"float g\" 0.5\n\
        MediumInterface \"fog\" \"\"\n\
        Material \"interface\"\n\
        Shape \"sphere\" \"float radius\" 1\n";
    let r = render_str(src, &Opts::default());
    for c in 0..3 {
        assert_z(&format!("bdpt furnace channel {c}"), pixel_mean(&r, c), 0.8);
    }
}

/// Shadow segments in scenes without interface surfaces take an any-hit shortcut; it must
/// give the transmittance of the full walk (closest hits, each surface's material looked up)
/// bit for bit, in vacuum and in a medium, for bounded and unbounded segments. The walk is
/// forced by a second copy of the scene with one shape made an interface far outside the
/// segments' reach.
#[test]
fn shadow_transmittance_shortcut_matches_the_surface_walk() {
    use glint::geometry::{interaction::SHADOW_EPSILON, Ray};
    use glint::integrator::Tracer;
    use glint::math::rng::XorShift64Star;
    use glint::medium::VACUUM;
    use glint::scene::{BuildOptions, Scene};
    use glint_io::parse_pbrt_str;
    use std::path::Path;

    let scene = |far_shape_material: &str| -> Scene {
        let src = format!(
            "{}\
            MakeNamedMedium \"fog\" \"string type\" \"homogeneous\"\n\
                \"rgb sigma_a\" [0.3 0.6 0.9] \"rgb sigma_s\" [0.2 0.2 0.2] \"float scale\" 1\n\
            Material \"diffuse\"\n\
            AttributeBegin MediumInterface \"fog\" \"\" Shape \"sphere\" \"float radius\" 0.7 AttributeEnd\n\
            AttributeBegin Translate 1.5 0 0 Shape \"disk\" \"float radius\" 0.6 AttributeEnd\n\
            Shape \"trianglemesh\" \"point3 P\" [-2 -2 -1  2 -2 -1  0 2 1] \"integer indices\" [0 1 2]\n\
            AttributeBegin Translate -1.5 1 0 Scale 0.5 0.5 0.5\n\
              Shape \"cylinder\" \"float radius\" 1 \"float zmin\" -1 \"float zmax\" 1\n\
            AttributeEnd\n\
            AttributeBegin {far_shape_material} Translate 100 100 100\n\
              Shape \"sphere\" \"float radius\" 1\n\
            AttributeEnd\n",
            common::ORTHO_HEAD
        );
        let loaded = parse_pbrt_str(&src, "t.pbrt", Path::new(".")).expect("parses");
        Scene::build(&loaded.desc, &BuildOptions::default())
            .expect("builds")
            .0
    };
    let shortcut = scene("");
    let walk = scene("Material \"interface\"");
    assert!(!shortcut.has_interfaces && walk.has_interfaces);
    assert!(!shortcut.media.is_empty());

    let mut rng = XorShift64Star(11);
    let mut point =
        || glint::glam::Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32()) * 6.0 - 3.0;
    let (mut blocked, mut clear, mut attenuated) = (0, 0, 0);
    for k in 0..20_000 {
        let (o, target) = (point(), point());
        let (ray, t_end) = if k % 4 == 0 {
            (Ray::new(o, (target - o).normalize()), f32::INFINITY)
        } else {
            (Ray::new(o, target - o), 1.0 - SHADOW_EPSILON)
        };
        let medium = if k % 2 == 0 { VACUUM } else { 0 };
        let a = Tracer::new(&shortcut, false).transmittance(ray, t_end, medium);
        let b = Tracer::new(&walk, false).transmittance(ray, t_end, medium);
        let bits = |c: glint::math::Rgb| [c.r, c.g, c.b].map(f32::to_bits);
        assert_eq!(bits(a), bits(b), "segment {o} -> {target}, medium {medium}");
        match a {
            c if c.is_black() => blocked += 1,
            c if c == glint::math::Rgb::WHITE => clear += 1,
            _ => attenuated += 1,
        }
    }
    // Every kind of outcome must occur for the comparison to cover it.
    assert!(blocked > 1000 && clear > 1000 && attenuated > 1000);
}
