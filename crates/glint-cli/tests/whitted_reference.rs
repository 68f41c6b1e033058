//! `whitted` against the independent Whitted reference (../shared/data/refs/whitted): a TIR
//! prism, a point light inside a glass globe (1/η² radiance scaling) and a mirror corridor
//! (the maxdepth count), judged by the calibrated rule of refs/whitted/README.md.

mod common;
use common::*;
use glint_io::image::{read_image, Image};
use glint_io::imagecmp::{whitted_compare, LabelMask, WhittedTier};

#[test]
fn whitted_matches_independent_reference_at_64_spp() {
    let scene = shared_data("refs/whitted/scene.pbrt");
    let reference = read_image(&shared_data("refs/whitted/ref.exr")).expect("reference image");
    let mask = LabelMask::from_png(&shared_data("refs/whitted/ref_mask.png")).expect("region mask");
    // The scene file asks for 64 spp with the independent sampler: the rule's default tier.
    let img = render_file(&scene, &Opts::default());
    assert_eq!((img.width, img.height), (160, 120));
    let test = Image {
        width: img.width as u32,
        height: img.height as u32,
        data: img.rgb.clone(),
    };
    let report = whitted_compare(&reference, &test, Some(&mask), Some(WhittedTier::Spp64)).unwrap();
    for c in &report.verdict {
        eprintln!(
            "{:<40} {:>24} {:>16} {}",
            c.criterion,
            c.value,
            c.limit,
            if c.passed { "ok" } else { "FAIL" }
        );
    }
    assert!(report.passed, "failed: {:?}", report.failed);
    assert_eq!(img.stats.nonfinite_samples, 0);
}
