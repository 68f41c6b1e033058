//! The comparison rules against numbers computed by the Python originals
//! (`refs/whitted/crosscheck.py` and `refs/tools/ztest.py`, numpy float64) on the shared
//! reference images. The expected values were printed by those scripts (numpy 2, OpenEXR 3.5)
//! and pasted here; agreement is to ~1e-12 relative (summation order differs).

use glint_io::image::{read_image, Image};
use glint_io::imagecmp::{
    whitted_compare, ztest, LabelMask, WhittedMeasures, WhittedTier, ZTestParams, ZTestReport,
};
use std::path::{Path, PathBuf};

fn data(rel: &str) -> PathBuf {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../../shared/data")
        .join(rel);
    assert!(p.exists(), "test data missing: {}", p.display());
    p
}

fn load(rel: &str) -> Image {
    read_image(&data(rel)).unwrap_or_else(|e| panic!("{e}"))
}

fn scaled(img: &Image, s: f32) -> Image {
    let mut out = img.clone();
    out.data.iter_mut().for_each(|v| *v *= s);
    out
}

#[track_caller]
fn close(name: &str, got: f64, want: f64) {
    let tol = 1e-10 * want.abs().max(1e-6);
    assert!(
        (got - want).abs() <= tol,
        "{name}: got {got:e}, python {want:e}"
    );
}

struct Want {
    pass_frac: f64,
    pass_frac_blur3: f64,
    mean_rel_err: f64,
    mean_rel_err_per_channel: [f64; 3],
    ratio_of_means: [f64; 3],
    rmse: f64,
    mean_ref: [f64; 3],
    mean_test: [f64; 3],
    lit_mask_mismatch_frac: f64,
    regions: &'static [(&'static str, usize, f64, f64, [f64; 3])],
    failed64: &'static [&'static str],
    failed256: &'static [&'static str],
}

fn check_whitted(reference: &Image, test: &Image, w: &Want) {
    let mask = LabelMask::from_png(&data("refs/whitted/ref_mask.png")).unwrap();
    let r64 = whitted_compare(reference, test, Some(&mask), Some(WhittedTier::Spp64)).unwrap();
    let r256 = whitted_compare(reference, test, Some(&mask), Some(WhittedTier::Spp256)).unwrap();
    let m: &WhittedMeasures = &r64.measures;
    close("pass_frac", m.pass_frac, w.pass_frac);
    close("pass_frac_blur3", m.pass_frac_blur3, w.pass_frac_blur3);
    close("mean_rel_err", m.mean_rel_err, w.mean_rel_err);
    close("rmse", m.rmse, w.rmse);
    close(
        "lit_mask_mismatch_frac",
        m.lit_mask_mismatch_frac,
        w.lit_mask_mismatch_frac,
    );
    for c in 0..3 {
        close(
            "mean_rel_err_per_channel",
            m.mean_rel_err_per_channel[c],
            w.mean_rel_err_per_channel[c],
        );
        close("ratio_of_means", m.ratio_of_means[c], w.ratio_of_means[c]);
        close("mean_ref", m.mean_ref[c], w.mean_ref[c]);
        close("mean_test", m.mean_test[c], w.mean_test[c]);
    }
    assert_eq!(m.regions.len(), w.regions.len());
    for (g, (name, px, pf, mre, ratio)) in m.regions.iter().zip(w.regions) {
        assert_eq!((g.name, g.pixels), (*name, *px));
        close("region pass_frac", g.pass_frac, *pf);
        close("region mean_rel_err", g.mean_rel_err, *mre);
        for (got, want) in g.ratio_of_means.iter().zip(ratio) {
            close("region ratio", *got, *want);
        }
    }
    assert_eq!(r64.failed, w.failed64);
    assert_eq!(r256.failed, w.failed256);
    assert_eq!(r64.passed, w.failed64.is_empty());
    assert_eq!(r256.passed, w.failed256.is_empty());
}

/// README "Accuracy of ref.exr": ref_ss16 against ref gives mean_rel_err 0.00031, 99.4% pass,
/// regions prism 0.0008, globe 0.0002, mirror 0.0022.
#[test]
fn whitted_ss16_against_ref_matches_python_and_readme() {
    let (r, t) = (
        load("refs/whitted/ref.exr"),
        load("refs/whitted/ref_ss16.exr"),
    );
    let rep = whitted_compare(&r, &t, None, Some(WhittedTier::Spp256)).unwrap();
    assert!((rep.measures.mean_rel_err - 0.00031).abs() < 0.000005);
    assert!((rep.measures.pass_frac - 0.994).abs() < 0.0005);
    check_whitted(
        &r,
        &t,
        &Want {
            pass_frac: 0.9939583333333334,
            pass_frac_blur3: 0.9995833333333334,
            mean_rel_err: 0.00030763609367441666,
            mean_rel_err_per_channel: [
                0.00032678878572646247,
                0.00029580543528148935,
                0.0002972251253572473,
            ],
            ratio_of_means: [0.9999828046078588, 0.9999868391142716, 0.9999793222603798],
            rmse: 0.00031607319767320007,
            mean_ref: [
                0.13367052226252227,
                0.12216158221442679,
                0.10708882857449183,
            ],
            mean_test: [
                0.13366822374547424,
                0.12215997445980285,
                0.10708661421957832,
            ],
            lit_mask_mismatch_frac: 0.00026041666666666666,
            regions: &[
                (
                    "prism",
                    1068,
                    0.9915730337078652,
                    0.0007853943424771761,
                    [0.9998232118806438, 1.0000585335876468, 0.9999495903832034],
                ),
                (
                    "glass",
                    1226,
                    0.9991843393148451,
                    0.00022706535389791792,
                    [0.9999651240030523, 0.9999617163000505, 0.9999415112793868],
                ),
                (
                    "mirror",
                    1487,
                    0.9623402824478816,
                    0.0022166230247669793,
                    [0.9999082849668635, 0.999838908982899, 0.9997846105047151],
                ),
            ],
            failed64: &[],
            failed256: &[],
        },
    );
}

/// pbrt-v4's direct-lighting render against the numpy one (README cross-check 1a).
#[test]
fn whitted_direct_crosscheck_matches_python() {
    let (r, t) = (
        load("refs/whitted/check_direct_ref.exr"),
        load("refs/whitted/check_direct_pbrt.exr"),
    );
    check_whitted(
        &r,
        &t,
        &Want {
            pass_frac: 0.9725520833333333,
            pass_frac_blur3: 0.994375,
            mean_rel_err: 0.0038803960070793327,
            mean_rel_err_per_channel: [
                0.0029140272501448545,
                0.0021043563930786026,
                0.0070368863601949555,
            ],
            ratio_of_means: [0.9999178825935148, 0.9999453248922517, 0.9996217263611634],
            rmse: 0.0010142746606250854,
            mean_ref: [
                0.11326759840851765,
                0.10551639686881269,
                0.09404735507827884,
            ],
            mean_test: [
                0.11325829716709752,
                0.10551062774844468,
                0.09401177944305042,
            ],
            lit_mask_mismatch_frac: 0.00010416666666666667,
            regions: &[],
            failed64: &[],
            failed256: &["mean_rel_err"],
        },
    );
}

/// A 1% too bright image fails the ratio criteria (and regions) as crosscheck.py says.
#[test]
fn whitted_scaled_image_fails_like_python() {
    let (r, t) = (
        load("refs/whitted/ref.exr"),
        load("refs/whitted/ref_ss16.exr"),
    );
    check_whitted(
        &r,
        &scaled(&t, 1.01),
        &Want {
            pass_frac: 0.9929166666666667,
            pass_frac_blur3: 0.99875,
            mean_rel_err: 0.010121703391494291,
            mean_rel_err_per_channel: [
                0.01013172254428368,
                0.010116644083404853,
                0.010114968680558802,
            ],
            ratio_of_means: [1.009982623072641, 1.0099866974035725, 1.009979106237258],
            rmse: 0.0017514974187164824,
            mean_ref: [
                0.13367052226252227,
                0.12216158221442679,
                0.10708882857449183,
            ],
            mean_test: [0.1350049047021921, 0.1233815729703439, 0.10815747937166019],
            lit_mask_mismatch_frac: 0.0005729166666666667,
            regions: &[
                (
                    "prism",
                    1068,
                    0.9897003745318352,
                    0.01026738874292374,
                    [1.0098214366237266, 1.0100591104613497, 1.0099490754586082],
                ),
                (
                    "glass",
                    1226,
                    0.9975530179445351,
                    0.00998924739045114,
                    [1.009964765127028, 1.0099613219218815, 1.0099409177534338],
                ),
                (
                    "mirror",
                    1487,
                    0.9623402824478816,
                    0.01094578890475723,
                    [1.0099073591596797, 1.0098372871743018, 1.0097824486971583],
                ),
            ],
            failed64: &[
                "mean_rel_err",
                "ratio_of_means R,G,B",
                "prism ratio_of_means R,G,B",
            ],
            failed256: &[
                "mean_rel_err",
                "ratio_of_means R,G,B",
                "prism mean_rel_err",
                "prism ratio_of_means R,G,B",
                "glass mean_rel_err",
                "glass ratio_of_means R,G,B",
                "mirror ratio_of_means R,G,B",
            ],
        },
    );
}

struct ZWant {
    frac_absz_gt3: f64,
    frac_absz_gt4: f64,
    max_z: f64,
    sidak_z_crit: f64,
    sidak_rejections: usize,
    channel_pixels: usize,
    block8_frac_absz_gt3: f64,
    block8_max_z: f64,
    image_mean_z_rgb: [f64; 3],
}

fn check_z(g: &ZTestReport, w: &ZWant) {
    close("frac_absz_gt3", g.frac_absz_gt3, w.frac_absz_gt3);
    close("frac_absz_gt4", g.frac_absz_gt4, w.frac_absz_gt4);
    close("max_z", g.max_z, w.max_z);
    // Our erf differs from libm's by ~1 ulp; Newton's answer moves by far less than 1e-9.
    assert!(
        (g.sidak_z_crit - w.sidak_z_crit).abs() < 1e-9,
        "{} {}",
        g.sidak_z_crit,
        w.sidak_z_crit
    );
    assert_eq!(g.sidak_rejections, w.sidak_rejections);
    assert_eq!(g.channel_pixels, w.channel_pixels);
    close(
        "block8_frac_absz_gt3",
        g.block8_frac_absz_gt3,
        w.block8_frac_absz_gt3,
    );
    close("block8_max_z", g.block8_max_z, w.block8_max_z);
    for c in 0..3 {
        close("image_mean_z", g.image_mean_z_rgb[c], w.image_mean_z_rgb[c]);
    }
}

const SPP_CORNELL: f64 = 32768.0; // refs/cornell/meta.json

/// Cornell reference against itself x1.01 (f32), 64 spp, ref_var standing in for the test's.
#[test]
fn ztest_scaled_cornell_matches_python() {
    let (r, v) = (
        load("refs/cornell/ref.exr"),
        load("refs/cornell/ref_var.exr"),
    );
    let t = scaled(&r, 1.01);
    let g = ztest(&r, &v, SPP_CORNELL, &t, None, 64.0, ZTestParams::default()).unwrap();
    check_z(
        &g,
        &ZWant {
            frac_absz_gt3: 0.0029296875,
            frac_absz_gt4: 0.0029296875,
            max_z: 10.000004470578089,
            sidak_z_crit: 5.195222999683365,
            sidak_rejections: 144,
            channel_pixels: 49152,
            block8_frac_absz_gt3: 0.0078125,
            block8_max_z: 3.510093504991088,
            image_mean_z_rgb: [9.70476728471443, 9.226520119691873, 8.076075099066351],
        },
    );
    assert_eq!(g.zmap.len(), 128 * 128 * 3);
}

/// A different scene (spheres, with its own variance at 1024 spp) is rejected everywhere.
#[test]
fn ztest_wrong_scene_matches_python() {
    let (r, v) = (
        load("refs/cornell/ref.exr"),
        load("refs/cornell/ref_var.exr"),
    );
    let (t, tv) = (
        load("refs/spheres/ref.exr"),
        load("refs/spheres/ref_var.exr"),
    );
    let g = ztest(
        &r,
        &v,
        SPP_CORNELL,
        &t,
        Some(&tv),
        1024.0,
        ZTestParams::default(),
    )
    .unwrap();
    check_z(
        &g,
        &ZWant {
            frac_absz_gt3: 0.9935506184895834,
            frac_absz_gt4: 0.9908243815104166,
            max_z: 47412.138406024904,
            sidak_z_crit: 5.195222999683365,
            sidak_rejections: 48511,
            channel_pixels: 49152,
            block8_frac_absz_gt3: 1.0,
            block8_max_z: 143927.18037449557,
            image_mean_z_rgb: [1959.191094836639, 3041.546339830116, 5402.044571541743],
        },
    );
}
