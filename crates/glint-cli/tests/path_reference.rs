//! `path` and `simplepath` against the Mitsuba 3 reference of ../shared/data/refs/cornell
//! (mean of 32768 spp plus per-sample variance), by the Z-tests of refs/README.md.
//!
//! Pass rule: with the render's own per-sample variance, 8×8-block means are close to
//! Gaussian under "unbiased", so the count of block-channels with |z| > 3 is
//! Binomial(n, 0.0027); we require it to be below the 99.9% quantile of that binomial, and
//! each channel's image-mean |z| < 4 (two-sided p ≈ 6e-5). A bias of 1% in the image mean
//! gives z ≈ 20 at this spp, so the rule has power.

mod common;
use common::*;
use glint_io::image::{read_image, Image};
use glint_io::imagecmp::{ztest, ZTestParams, ZTestReport};

fn check_against_reference(scene_dir: &str, integrator: &str, spp: u32) -> ZTestReport {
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
    let mut o = Opts::default().spp(spp).integrator(integrator);
    o.build.seed = Some(7);
    // Independent samples, whatever the file names: then the per-sample variance the film
    // records is exactly the variance of the estimator, and the Z-test is exact.
    let img = render_file_with(&shared_data(&format!("{dir}/scene.pbrt")), &o, |d| {
        d.sampler.kind = glint::desc::SamplerKind::Independent
    });
    let (w, h) = (img.width as u32, img.height as u32);
    let test = Image {
        width: w,
        height: h,
        data: img.rgb.clone(),
    };
    let var = Image {
        width: w,
        height: h,
        data: img.variance.clone(),
    };
    let r = ztest(
        &reference,
        &ref_var,
        spp_ref,
        &test,
        Some(&var),
        spp as f64,
        ZTestParams::default(),
    )
    .unwrap();
    eprintln!(
        "{scene_dir} {integrator} @{spp}: |z|>3 {:.3}%, blocks |z|>3 {:.3}% (max {:.2}), image-mean z {:?}",
        100.0 * r.frac_absz_gt3,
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
    r
}

#[test]
fn binomial_bound_is_sane() {
    // Mean 2.07; the 99.9% tail starts near 9.
    let k = binomial_upper(768, 0.0027, 1e-3);
    assert!((7..=10).contains(&k), "{k}");
}

#[test]
fn path_matches_cornell_reference() {
    check_against_reference("cornell", "path", 128);
}

#[test]
fn simplepath_matches_cornell_reference() {
    check_against_reference("cornell", "simplepath", 128);
}

/// Five BSDFs (diffuse, smooth dielectric, smooth conductor, rough conductor α 0.2, rough
/// dielectric α 0.3) under a sphere light and a constant environment. The reference uses
/// Mitsuba's separable Smith G; glint uses pbrt-v4's height-correlated G, which refs/README.md
/// measures as ≈1% brighter on the rough spheres near their silhouettes — below what this
/// spp resolves (z ≈ 3 needed 1024 spp there).
#[test]
fn path_matches_spheres_reference() {
    check_against_reference("spheres", "path", 128);
}
