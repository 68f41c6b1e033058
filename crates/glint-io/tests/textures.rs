//! Texture input: sRGB / gamma / linear decoding of texture images against the formulas,
//! TGA and HDR readers, the `Texture` directive's parameters and its located errors.

use glint::desc::*;
use glint_io::image::{read_texture_image, ColorEncoding};
use glint_io::parse_pbrt_str;
use std::path::{Path, PathBuf};

fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("glint-tex-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

const GREYS: [u8; 8] = [0, 1, 10, 11, 50, 128, 200, 255];

/// An 8×1 grey PNG of `GREYS`.
fn grey_png(dir: &Path) -> PathBuf {
    let p = dir.join("greys.png");
    image::GrayImage::from_raw(8, 1, GREYS.to_vec())
        .unwrap()
        .save(&p)
        .unwrap();
    p
}

#[test]
fn srgb_gamma_and_linear_decoding_follow_the_formulas() {
    let dir = temp_dir("enc");
    let p = grey_png(&dir);
    // IEC 61966-2-1: v ≤ 0.04045 → v/12.92, else ((v + 0.055)/1.055)^2.4.
    let srgb = |v: f64| {
        if v <= 0.04045 {
            v / 12.92
        } else {
            ((v + 0.055) / 1.055).powf(2.4)
        }
    };
    let cases: [(ColorEncoding, &dyn Fn(f64) -> f64); 3] = [
        (ColorEncoding::Srgb, &srgb),
        (ColorEncoding::Linear, &|v| v),
        (ColorEncoding::Gamma(2.2), &|v: f64| v.powf(2.2)),
    ];
    for (enc, f) in cases {
        let img = read_texture_image(&p, enc).unwrap();
        assert_eq!((img.width, img.height), (8, 1));
        for (i, &g) in GREYS.iter().enumerate() {
            let want = f(g as f64 / 255.0);
            for c in 0..3 {
                let got = img.data[3 * i + c] as f64;
                assert!(
                    (got - want).abs() <= 1e-6 * want.max(1e-3),
                    "{enc:?} byte {g}: {got} vs {want}"
                );
            }
        }
    }
    assert_eq!(
        ColorEncoding::parse("gamma 2.2"),
        Some(ColorEncoding::Gamma(2.2))
    );
    assert_eq!(ColorEncoding::parse("sRGB"), Some(ColorEncoding::Srgb));
    assert_eq!(ColorEncoding::parse("gamma -1"), None);
    assert_eq!(ColorEncoding::parse("log"), None);
}

#[test]
fn tga_and_hdr_textures_read() {
    let dir = temp_dir("fmt");
    let tga = dir.join("t.tga");
    image::RgbImage::from_raw(2, 1, vec![255, 0, 0, 0, 51, 255])
        .unwrap()
        .save(&tga)
        .unwrap();
    let img = read_texture_image(&tga, ColorEncoding::Linear).unwrap();
    assert_eq!((img.width, img.height), (2, 1));
    assert_eq!(&img.data[..], &[1.0, 0.0, 0.0, 0.0, 0.2, 1.0]);
    let hdr = dir.join("t.hdr");
    let px = vec![
        image::Rgb([0.5f32, 2.0, 8.0]),
        image::Rgb([0.25f32, 0.25, 0.25]),
    ];
    let f = std::fs::File::create(&hdr).unwrap();
    image::codecs::hdr::HdrEncoder::new(f)
        .encode(&px, 2, 1)
        .unwrap();
    // HDR is linear whatever the encoding says; RGBE keeps these powers of two exactly.
    let img = read_texture_image(&hdr, ColorEncoding::Srgb).unwrap();
    assert_eq!(&img.data[..], &[0.5, 2.0, 8.0, 0.25, 0.25, 0.25]);
    let bad = dir.join("t.bmp");
    std::fs::write(&bad, b"BM").unwrap();
    assert!(read_texture_image(&bad, ColorEncoding::Linear)
        .unwrap_err()
        .to_string()
        .contains("unsupported texture image format"));
}

#[test]
fn texture_directive_parameters() {
    let dir = temp_dir("dir");
    grey_png(&dir);
    let src = "WorldBegin\n\
        Texture \"f\" \"float\" \"checkerboard\" \"float uscale\" 4 \"float tex2\" 0.25\n\
        Texture \"img\" \"spectrum\" \"imagemap\" \"string filename\" \"greys.png\" \"string filter\" \"ewa\" \"string wrap\" \"clamp\"\n\
        Texture \"img2\" \"spectrum\" \"imagemap\" \"string filename\" \"greys.png\" \"string encoding\" \"linear\"\n\
        Texture \"img3\" \"float\" \"imagemap\" \"string filename\" \"greys.png\"\n\
        Texture \"s\" \"spectrum\" \"scale\" \"texture tex\" \"img\" \"texture scale\" \"f\"\n\
        Texture \"p\" \"float\" \"ptex\" \"string filename\" \"x.ptx\"\n\
        Material \"conductor\" \"texture roughness\" \"f\" \"texture reflectance\" \"s\" \"texture displacement\" \"f\"\n\
        Shape \"sphere\" \"float alpha\" 0.5\n";
    let s = parse_pbrt_str(src, "t.pbrt", &dir).unwrap_or_else(|e| panic!("{e}"));
    let t = &s.desc.textures;
    assert_eq!(t.len(), 6);
    match &t[0].kind {
        TextureKind::Checkerboard {
            mapping: MappingDesc::Uv { su, .. },
            dimension: 2,
            tex1: TexInput::Value(a),
            tex2: TexInput::Value(b),
        } => {
            assert_eq!(*su, 4.0);
            assert_eq!((a.r, b.r), (1.0, 0.25));
        }
        k => panic!("{k:?}"),
    }
    // The PNG defaults to sRGB; images are shared per (file, encoding).
    let img = |k: &TextureKind| match k {
        TextureKind::ImageMap {
            image,
            filter,
            wrap,
            ..
        } => (image.clone(), *filter, *wrap),
        k => panic!("{k:?}"),
    };
    let (i1, f1, w1) = img(&t[1].kind);
    let (i2, f2, w2) = img(&t[2].kind);
    let (i3, _, _) = img(&t[3].kind);
    assert_eq!((f1, w1), (FilterFunction::Ewa, WrapMode::Clamp));
    assert_eq!((f2, w2), (FilterFunction::Bilinear, WrapMode::Repeat));
    assert!(std::sync::Arc::ptr_eq(&i1, &i3));
    assert!(!std::sync::Arc::ptr_eq(&i1, &i2));
    assert!((i1.rgb[3 * 5] - ((128.0f32 / 255.0 + 0.055) / 1.055).powf(2.4)).abs() < 1e-6);
    assert_eq!(i2.rgb[3 * 5], 128.0 / 255.0);
    assert_eq!(
        t[4].kind,
        TextureKind::Scale {
            tex: TexInput::Texture(1),
            scale: TexInput::Texture(0)
        }
    );
    let m = &s.desc.materials[0].textures;
    assert!(m.params.contains(&("uroughness".into(), 0)));
    assert!(m.params.contains(&("vroughness".into(), 0)));
    assert!(m.params.contains(&("reflectance".into(), 4)));
    assert_eq!(m.displacement, Some(0));
    assert_eq!(s.desc.shapes[0].alpha, Some(TexInput::float(0.5)));
    // ptex is a located warning.
    assert!(s.warnings.iter().any(
        |w| w.to_string().starts_with("t.pbrt:7:1: warning:") && w.to_string().contains("ptex")
    ));
    // And the scene builds.
    glint::scene::Scene::build(&s.desc, &Default::default()).unwrap();
}

fn err(src: &str) -> String {
    match parse_pbrt_str(src, "t.pbrt", Path::new("/nonexistent-dir")) {
        Ok(_) => panic!("expected an error for:\n{src}"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn bad_texture_references_are_located_errors() {
    let cases: [(&str, &str, &str); 7] = [
        (
            "WorldBegin\nMaterial \"diffuse\" \"texture reflectance\" \"nope\"\n",
            "2:20",
            "spectrum texture \"nope\" is not defined",
        ),
        (
            "WorldBegin\nTexture \"f\" \"float\" \"constant\"\nMaterial \"diffuse\"\n  \"texture reflectance\" \"f\"\n",
            "4:3",
            "\"f\" is a float texture, but a spectrum texture is needed",
        ),
        (
            "WorldBegin\nShape \"sphere\" \"texture alpha\" \"a\"\n",
            "2:16",
            "float texture \"a\" is not defined",
        ),
        (
            "WorldBegin\nTexture \"t\" \"vector\" \"constant\"\n",
            "2:13",
            "texture type \"vector\" unknown",
        ),
        (
            "WorldBegin\nTexture \"t\" \"float\" \"imagemap\" \"string filename\" \"x.png\" \"string wrap\" \"mirror\"\n",
            "2:58",
            "wrap mode \"mirror\" unknown",
        ),
        (
            "WorldBegin\nTexture \"t\" \"float\" \"imagemap\" \"string filename\" \"missing.png\"\n",
            "2:1",
            "cannot read",
        ),
        (
            "WorldBegin\nTexture \"t\" \"float\" \"constant\"\nTexture \"t\" \"float\" \"constant\"\n",
            "3:1",
            "redefining float texture \"t\"",
        ),
    ];
    for (src, at, msg) in cases {
        let e = err(src);
        assert!(
            e.starts_with(&format!("t.pbrt:{at}: error: ")) && e.contains(msg),
            "want {at} \"{msg}\", got: {e}"
        );
    }
    // An unknown texture class is a located warning (the texture becomes a constant).
    let s = parse_pbrt_str(
        "WorldBegin\nTexture \"t\" \"float\" \"hexagons\"\n",
        "t.pbrt",
        Path::new("."),
    )
    .unwrap();
    assert!(s.warnings.iter().any(|w| {
        let w = w.to_string();
        w.starts_with("t.pbrt:2:1: warning:") && w.contains("unknown texture class \"hexagons\"")
    }));
}

#[test]
fn obj_map_kd_becomes_an_image_texture_times_kd() {
    let dir = temp_dir("obj");
    grey_png(&dir);
    std::fs::write(
        dir.join("m.mtl"),
        "newmtl a\nKd 0.5 1 0.25\nmap_Kd greys.png\nnewmtl b\nKd 1 1 1\nmap_Kd missing.png\n",
    )
    .unwrap();
    std::fs::write(
        dir.join("q.obj"),
        "mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 1 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nusemtl a\nf 1/1 2/2 3/3\nusemtl b\nf 1/1 3/3 2/2\n",
    )
    .unwrap();
    let l = glint_io::load_scene(&dir.join("q.obj")).unwrap_or_else(|e| panic!("{e}"));
    let a = l
        .desc
        .materials
        .iter()
        .find(|m| m.name.as_deref() == Some("a"))
        .unwrap();
    let (_, t) = &a.textures.params[0];
    let TextureKind::ImageMap { image, .. } = &l.desc.textures[*t as usize].kind else {
        panic!("not an image texture");
    };
    let srgb = |v: f32| ((v + 0.055) / 1.055).powf(2.4);
    let g = srgb(128.0 / 255.0);
    let px = &image.rgb[3 * 5..3 * 5 + 3];
    for (c, kd) in [0.5f32, 1.0, 0.25].iter().enumerate() {
        assert!((px[c] - kd * g).abs() < 1e-6, "{px:?}");
    }
    // The unreadable map is a warning; material b keeps Kd.
    let b = l
        .desc
        .materials
        .iter()
        .find(|m| m.name.as_deref() == Some("b"))
        .unwrap();
    assert!(b.textures.params.is_empty());
    assert!(l
        .warnings
        .iter()
        .any(|w| w.to_string().contains("map_Kd not loaded")));
    glint::scene::Scene::build(&l.desc, &Default::default()).unwrap();
}
