//! Image reader/writer tests: round trips, the shared reference files, errors.

use glint_io::image::{
    read_exr_layer, read_image, read_png_u8_gray, srgb_decode, srgb_encode, write_exr_layers,
    write_image, Image,
};
use std::path::{Path, PathBuf};

fn data(rel: &str) -> PathBuf {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../../shared/data")
        .join(rel);
    assert!(p.exists(), "test data missing: {}", p.display());
    p
}

fn tmpdir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("glint-image-test-{}-{}", name, std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn ramp(w: u32, h: u32) -> Image {
    let mut img = Image::new(w, h);
    for y in 0..h {
        for x in 0..w {
            let v = (x + 7 * y) as f32 / (w + 7 * h) as f32;
            img.set(
                x,
                y,
                [
                    v,
                    2.0 * v + 0.25,
                    if (x + y) % 3 == 0 { 100.0 } else { -0.5 * v },
                ],
            );
        }
    }
    img
}

fn no_temp_files(dir: &Path) {
    for e in std::fs::read_dir(dir).unwrap() {
        let n = e.unwrap().file_name().to_string_lossy().into_owned();
        assert!(!n.contains(".tmp-"), "temporary file left behind: {n}");
    }
}

#[test]
fn exr_roundtrip_is_exact() {
    let d = tmpdir("exr");
    let img = ramp(13, 7);
    for name in ["a.exr", "b.EXR"] {
        let p = d.join(name);
        write_image(&p, &img).unwrap();
        assert_eq!(read_image(&p).unwrap(), img);
    }
    no_temp_files(&d);
}

#[test]
fn pfm_roundtrip_is_exact_and_bottom_up() {
    let d = tmpdir("pfm");
    let img = ramp(5, 3);
    let p = d.join("a.pfm");
    write_image(&p, &img).unwrap();
    let bytes = std::fs::read(&p).unwrap();
    assert!(bytes.starts_with(b"PF\n5 3\n-1.0\n"));
    // The first stored row is the bottom one.
    let first = f32::from_le_bytes(bytes[12..16].try_into().unwrap());
    assert_eq!(first, img.get(0, 2)[0]);
    assert_eq!(read_image(&p).unwrap(), img);
    no_temp_files(&d);
}

#[test]
fn png_roundtrip_within_quantisation() {
    let d = tmpdir("png");
    let img = ramp(9, 4);
    let p = d.join("a.Png");
    write_image(&p, &img).unwrap();
    let back = read_image(&p).unwrap();
    assert_eq!((back.width, back.height), (9, 4));
    for (a, b) in img.data.iter().zip(&back.data) {
        let expect = a.clamp(0.0, 1.0);
        // Half an 8-bit step in the encoded domain.
        let lo = srgb_decode((srgb_encode(expect) - 0.5 / 255.0).max(0.0));
        let hi = srgb_decode((srgb_encode(expect) + 0.5 / 255.0).min(1.0));
        assert!(*b >= lo - 1e-6 && *b <= hi + 1e-6, "{a} -> {b}");
    }
    no_temp_files(&d);
}

#[test]
fn exr_layers_roundtrip() {
    let d = tmpdir("layers");
    let main = ramp(6, 5);
    let mut var = ramp(6, 5);
    var.data.iter_mut().for_each(|v| *v = v.abs() * 0.1);
    let p = d.join("aov.exr");
    write_exr_layers(&p, &[("", &main), ("variance", &var)]).unwrap();
    assert_eq!(read_image(&p).unwrap(), main);
    assert_eq!(read_exr_layer(&p, "variance").unwrap(), var);
    assert!(read_exr_layer(&p, "albedo")
        .unwrap_err()
        .to_string()
        .contains("variance.R"));
    // Mismatched sizes are refused before anything is written.
    let small = Image::new(2, 2);
    let q = d.join("bad.exr");
    assert!(write_exr_layers(&q, &[("", &main), ("x", &small)]).is_err());
    assert!(!q.exists());
    no_temp_files(&d);
}

#[test]
fn write_replaces_existing_file() {
    let d = tmpdir("replace");
    let p = d.join("x.pfm");
    write_image(&p, &ramp(4, 4)).unwrap();
    write_image(&p, &ramp(2, 3)).unwrap();
    let back = read_image(&p).unwrap();
    assert_eq!((back.width, back.height), (2, 3));
    no_temp_files(&d);
}

#[test]
fn inconsistent_image_is_refused() {
    let d = tmpdir("inconsistent");
    let img = Image {
        width: 3,
        height: 3,
        data: vec![0.0; 5],
    };
    for ext in ["exr", "png", "pfm"] {
        let p = d.join(format!("x.{ext}"));
        let e = write_image(&p, &img).unwrap_err();
        assert!(e.to_string().contains("x."), "{e}");
        assert!(!p.exists());
    }
}

#[test]
fn reference_exrs_load() {
    for (rel, w, h) in [
        ("refs/whitted/ref.exr", 160, 120),
        ("refs/whitted/ref_ss16.exr", 160, 120),
        ("refs/cornell/ref.exr", 128, 128),
        ("refs/cornell/ref_var.exr", 128, 128),
        (
            "cornell-box/bitterli-cornell-box/reference/TungstenRender.exr",
            0,
            0,
        ),
    ] {
        let img = read_image(&data(rel)).unwrap_or_else(|e| panic!("{rel}: {e}"));
        if w > 0 {
            assert_eq!((img.width, img.height), (w, h), "{rel}");
        }
        assert!(img.is_consistent());
        assert!(img.data.iter().all(|v| v.is_finite()), "{rel}");
        let mean = img.data.iter().map(|&v| v as f64).sum::<f64>() / img.data.len() as f64;
        assert!(mean > 1e-3 && mean < 100.0, "{rel}: mean {mean}");
    }
}

#[test]
fn reference_png_matches_its_exr() {
    // ref.png is the clamped sRGB encoding of ref.exr (round to nearest).
    let exr = read_image(&data("refs/whitted/ref.exr")).unwrap();
    let png = read_image(&data("refs/whitted/ref.png")).unwrap();
    assert_eq!((png.width, png.height), (exr.width, exr.height));
    let mut off = 0usize;
    for (a, b) in exr.data.iter().zip(&png.data) {
        let qa = (srgb_encode(a.clamp(0.0, 1.0)) * 255.0).round();
        let qb = (srgb_encode(*b) * 255.0).round();
        if (qa - qb).abs() > 1.0 {
            off += 1;
        }
    }
    assert_eq!(off, 0);
}

#[test]
fn mask_png_loads_with_labels() {
    let (w, h, m) = read_png_u8_gray(&data("refs/whitted/ref_mask.png")).unwrap();
    assert_eq!((w, h, m.len()), (160, 120, 160 * 120));
    for label in [0u8, 1, 2, 4, 6, 8, 255] {
        assert!(m.contains(&label), "label {label} missing");
    }
}

#[test]
fn malformed_files_are_errors_naming_the_file() {
    let d = tmpdir("malformed");
    let good_exr = std::fs::read(data("refs/whitted/ref.exr")).unwrap();
    let good_png = std::fs::read(data("refs/whitted/ref.png")).unwrap();
    let cases: Vec<(&str, Vec<u8>)> = vec![
        ("empty.exr", vec![]),
        ("garbage.exr", b"this is not an exr file at all".to_vec()),
        ("trunc.exr", good_exr[..good_exr.len() / 2].to_vec()),
        ("header.exr", good_exr[..200.min(good_exr.len())].to_vec()),
        ("empty.png", vec![]),
        ("trunc.png", good_png[..good_png.len() / 2].to_vec()),
        ("garbage.png", b"\x89PNG\r\n\x1a\nnonsense".to_vec()),
        ("bad.pfm", b"PF\n3 3\n-1\n\x00\x00".to_vec()),
    ];
    for (name, bytes) in cases {
        let p = d.join(name);
        std::fs::write(&p, &bytes).unwrap();
        let e = read_image(&p).expect_err(name);
        assert!(e.to_string().contains(name), "{name}: {e}");
        if name.ends_with(".png") {
            assert!(read_png_u8_gray(&p).is_err());
        }
    }
    let e = read_image(&d.join("missing.exr")).unwrap_err();
    assert!(e.to_string().contains("missing.exr"));
}

#[test]
fn corrupted_exr_bytes_never_panic() {
    // Flip bytes all over a real file: each read must return (Ok or Err), not panic.
    let good = std::fs::read(data("refs/whitted/ref_ss16.exr")).unwrap();
    let d = tmpdir("fuzz");
    let p = d.join("f.exr");
    let mut state = 0x853c_49e6_748f_ea9bu64;
    for _ in 0..40 {
        let mut b = good.clone();
        for _ in 0..8 {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let i = (state >> 33) as usize % b.len().min(4096);
            b[i] ^= (state >> 17) as u8 | 1;
        }
        std::fs::write(&p, &b).unwrap();
        let _ = read_image(&p);
    }
}
