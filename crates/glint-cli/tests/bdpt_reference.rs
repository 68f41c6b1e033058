//! `bdpt` against the Mitsuba 3 references of ../shared/data/refs (cornell: diffuse
//! interreflection under a quad light; spheres: five BSDFs, a sphere light and a constant
//! environment), by the Z-tests of refs/README.md, and against an analytic caustic that
//! only its light-tracing (t = 1) strategies can find.
//!
//! BDPT splats part of its estimate onto other pixels, which the film's per-pixel
//! variance does not see; the test variance therefore comes from K independent renders
//! (per-pixel variance across runs, times the spp of one run, is the per-sample variance
//! the Z-test expects). Pass rule as in path_reference.rs: block-channels with |z| > 3
//! below the 99.9% quantile of Binomial(n, 0.0027), image-mean |z| < 4 per channel.

mod common;
use common::*;
use glint_io::image::{read_image, Image};
use glint_io::imagecmp::{ztest, ZTestParams};
use std::f64::consts::PI;

fn bdpt_matches_reference(scene_dir: &str, spp: u32, runs: u64) {
    let dir = format!("refs/{scene_dir}");
    let reference = read_image(&shared_data(&format!("{dir}/ref.exr"))).unwrap();
    let ref_var = read_image(&shared_data(&format!("{dir}/ref_var.exr"))).unwrap();
    let meta = std::fs::read_to_string(shared_data(&format!("{dir}/meta.json"))).unwrap();
    let spp_ref: f64 = meta
        .split("\"spp\":")
        .nth(1)
        .and_then(|s| s.split(',').next())
        .and_then(|s| s.trim().parse().ok())
        .expect("spp in meta.json");
    let renders: Vec<Rendered> = (0..runs)
        .map(|seed| {
            let mut o = Opts::default().spp(spp).integrator("bdpt");
            o.build.seed = Some(100 + seed);
            render_file_with(&shared_data(&format!("{dir}/scene.pbrt")), &o, |d| {
                d.sampler.kind = glint::desc::SamplerKind::Independent
            })
        })
        .collect();
    let (w, h) = (renders[0].width as u32, renders[0].height as u32);
    let n = renders[0].rgb.len();
    let k = runs as f64;
    let mut mean = vec![0.0f32; n];
    let mut var = vec![0.0f32; n];
    for i in 0..n {
        let m = renders.iter().map(|r| r.rgb[i] as f64).sum::<f64>() / k;
        let v = renders
            .iter()
            .map(|r| (r.rgb[i] as f64 - m).powi(2))
            .sum::<f64>()
            / (k - 1.0);
        mean[i] = m as f32;
        var[i] = (v * spp as f64) as f32;
    }
    let r = ztest(
        &reference,
        &ref_var,
        spp_ref,
        &Image {
            width: w,
            height: h,
            data: mean,
        },
        Some(&Image {
            width: w,
            height: h,
            data: var,
        }),
        k * spp as f64,
        ZTestParams::default(),
    )
    .unwrap();
    eprintln!(
        "{scene_dir} bdpt {runs}x{spp}: blocks |z|>3 {:.3}% (max {:.2}), image-mean z {:?}",
        100.0 * r.block8_frac_absz_gt3,
        r.block8_max_z,
        r.image_mean_z_rgb
    );
    let blocks = (w / 8 * (h / 8) * 3) as usize;
    let limit = binomial_upper(blocks, 0.0027, 1e-3);
    let over = (r.block8_frac_absz_gt3 * blocks as f64).round() as usize;
    assert!(
        over < limit,
        "{over} of {blocks} block-channels have |z| > 3 (limit {limit})"
    );
    for z in r.image_mean_z_rgb {
        assert!(z.abs() < 4.0, "image mean z {z}");
    }
}

#[test]
fn bdpt_matches_cornell_reference() {
    bdpt_matches_reference("cornell", 8, 8);
}

#[test]
fn bdpt_matches_spheres_reference() {
    bdpt_matches_reference("spheres", 16, 8);
}

/// The mirror caustic of sppm.rs seen by a narrow perspective camera: a 1° spot light at
/// (0, 0, 0.5) aims at a mirror at z = 1 that reflects it onto a diffuse floor (ρ = 0.5);
/// at P = (1, 0, 0) the floor's radiance is ρ/π · I cos θ / d² from the light's image at
/// (0, 0, 1.5). No camera path can reach the delta light through the mirror, so all of it
/// comes from light subpaths splatted onto the film (t = 1): this checks the camera's
/// importance, the splat filter weights and their 1/spp scale.
#[test]
fn light_tracing_strategies_carry_a_mirror_caustic() {
    let src = "LookAt 1 0 0.5  1 0 0  0 1 0\n\
        Camera \"perspective\" \"float fov\" 2\n\
        Film \"rgb\" \"integer xresolution\" 8 \"integer yresolution\" 8\n\
        Sampler \"independent\" \"integer pixelsamples\" 256\n\
        PixelFilter \"triangle\"\n\
        Integrator \"bdpt\" \"integer maxdepth\" 3\n\
        WorldBegin\n\
        LightSource \"spot\" \"point3 from\" [0 0 0.5] \"point3 to\" [0.333333 0 1]\n\
            \"float coneangle\" 1 \"float conedelta\" 0 \"rgb I\" [1 1 1]\n\
        AttributeBegin\n\
          Material \"conductor\" \"rgb eta\" [1 1 1] \"rgb k\" [10000 10000 10000]\n\
          Translate 0.333333 0 1\n\
          Shape \"disk\" \"float radius\" 0.25\n\
        AttributeEnd\n\
        Material \"diffuse\" \"rgb reflectance\" [0.5 0.5 0.5]\n\
        Translate 1 0 0\n\
        Shape \"disk\" \"float radius\" 0.4\n";
    let r = render_str(src, &Opts::default());
    let (d2, hgt) = (1.0f64 + 1.5 * 1.5, 1.5f64);
    let exact = 0.5 / PI * (hgt / d2.sqrt()) / d2;
    // The camera sees 2° (0.017 across at 0.5): E varies by ~10⁻⁴ over it. The pixels
    // are independent estimates (each splat spreads over a pixel's neighbours, so take
    // every other pixel in each direction to keep them apart).
    let vals: Vec<f64> = (0..4)
        .flat_map(|y| (0..4).map(move |x| (2 * x, 2 * y)))
        .map(|(x, y)| r.pixel(x, y)[1] as f64)
        .collect();
    let n = vals.len() as f64;
    let mean = vals.iter().sum::<f64>() / n;
    let se = (vals.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0) / n).sqrt();
    println!("bdpt caustic: {mean:.6} ± {se:.6}, exact {exact:.6}");
    assert!(se < 0.05 * exact, "too noisy: {se}");
    assert!((mean - exact).abs() <= 4.0 * se, "{mean} ± {se} vs {exact}");
}

/// Delta lights through every BDPT strategy that can reach them: a diffuse floor (ρ = 0.5)
/// under a distant light (E = 2 cos 30°) and under a point light (I = 3, 1 above the
/// floor), seen straight down by a narrow camera. Light samples (s = 1) and light tracing
/// to the lens (t = 1) both carry this light, so their MIS weights must sum to one:
/// L = ρ/π · E, with E averaged over the camera's footprint for the point light.
#[test]
fn delta_lights_match_lambert_through_all_strategies() {
    let head = "LookAt 0 3 0  0 0 0  0 0 1\n\
        Camera \"perspective\" \"float fov\" 3\n\
        Film \"rgb\" \"integer xresolution\" 8 \"integer yresolution\" 8\n\
        Sampler \"independent\" \"integer pixelsamples\" 64\n\
        PixelFilter \"box\"\n\
        Integrator \"bdpt\" \"integer maxdepth\" 2\n\
        WorldBegin\n\
        Material \"diffuse\" \"rgb reflectance\" [0.5 0.5 0.5]\n\
        AttributeBegin Rotate -90 1 0 0 Shape \"disk\" \"float radius\" 2 AttributeEnd\n";
    // The footprint: ±3 tan 1.5° in x and z; the point light's E = I h / (h² + r²)^{3/2}
    // averaged over it by a 256² midpoint rule.
    let w = 3.0 * 1.5f64.to_radians().tan();
    let k = 256;
    let mut e_point = 0.0;
    for i in 0..k {
        for j in 0..k {
            let x = -w + 2.0 * w * (i as f64 + 0.5) / k as f64;
            let z = -w + 2.0 * w * (j as f64 + 0.5) / k as f64;
            e_point += 3.0 / (1.0 + x * x + z * z).powf(1.5);
        }
    }
    e_point /= (k * k) as f64;
    let cases = [
        (
            "distant",
            "LightSource \"distant\" \"point3 from\" [0 0.866025 0.5] \"point3 to\" [0 0 0] \"rgb L\" [2 2 2]\n",
            2.0 * 0.866025,
        ),
        (
            "point",
            "LightSource \"point\" \"point3 from\" [0 1 0] \"rgb I\" [3 3 3]\n",
            e_point,
        ),
    ];
    for (name, light, e) in cases {
        let r = render_str(&format!("{head}{light}"), &Opts::default());
        let exact = 0.5 / PI * e;
        let v: Vec<f64> = r.rgb.chunks_exact(3).map(|p| p[1] as f64).collect();
        let n = v.len() as f64;
        let mean = v.iter().sum::<f64>() / n;
        let se = (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0) / n).sqrt();
        println!("{name}: {mean:.5} ± {se:.5}, exact {exact:.5}");
        assert!(
            (mean - exact).abs() <= 4.0 * se + 1e-6,
            "{name}: {mean} ± {se} vs {exact}"
        );
    }
}
