//! Cut-out alpha from images: glTF `alphaMode` (MASK, BLEND, OPAQUE), MTL `d`/`Tr`/`map_d`,
//! the texture-image reader's alpha channel, and pbrt-v4's float `imagemap` (channel 0).
//!
//! The scenes are written here: a unit quad in z = 0 (uv = xy) whose image's left half
//! has alpha 0 and right half alpha 1, and an opaque quad behind it in z = −1. Rays go
//! straight down from z = 2, so a hit at t = 2 is the front quad and t = 3 the back one.
//! Expected answers are the files' bytes read by hand (texel alpha a/255).

mod common;

use common::XorShift;
use glint::desc::*;
use glint::geometry::Ray;
use glint::glam::Vec3;
use glint::math::Transform;
use glint::scene::Scene;
use std::path::{Path, PathBuf};

fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("glint-alpha-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// An 8×2 RGBA PNG: columns 0–3 have alpha `left`, 4–7 alpha `right`; colour mid grey.
fn write_rgba_png(path: &Path, left: u8, right: u8) {
    image::RgbaImage::from_fn(8, 2, |x, _| {
        image::Rgba([128, 128, 128, if x < 4 { left } else { right }])
    })
    .save(path)
    .unwrap();
}

/// Points on the front quad well inside each half, so that bilinear lookups (texel centres
/// at (i + ½)/8, repeat wrap) only touch texels of that half: x ∈ [0.1, 0.4] reads columns
/// 0–3, x ∈ [0.6, 0.9] columns 4–7.
fn grid(left: bool) -> Vec<(f32, f32)> {
    let mut v = Vec::new();
    for i in 0..7 {
        for j in 0..7 {
            let x = 0.1 + 0.3 * i as f32 / 6.0 + if left { 0.0 } else { 0.5 };
            let y = 0.1 + 0.8 * j as f32 / 6.0;
            v.push((x, y));
        }
    }
    v
}

/// The t of the closest hit of a ray straight down from (x, y, 2).
fn hit_t(scene: &Scene, x: f32, y: f32) -> f32 {
    let ray = Ray::new(Vec3::new(x, y, 2.0), Vec3::new(0.0, 0.0, -1.0));
    scene
        .intersect(&ray, f32::INFINITY, None)
        .expect("the back quad is always there")
        .t
}

/// Asserts that rays over the left half pass the front quad (hit the back one, t = 3) or
/// not, and rays over the right half hit it (t = 2) or not.
fn assert_halves(scene: &Scene, left_passes: bool, right_passes: bool, what: &str) {
    for (left, passes) in [(true, left_passes), (false, right_passes)] {
        for (x, y) in grid(left) {
            let t = hit_t(scene, x, y);
            let want = if passes { 3.0 } else { 2.0 };
            assert!(
                (t - want).abs() < 1e-4,
                "{what}: ray at ({x}, {y}) hit at t = {t}, want {want}"
            );
        }
    }
}

/// An opaque 4×4 quad in z = −1 (material 0), added to a loaded scene.
fn back_quad(loc: &SourceLoc) -> ShapeDesc {
    ShapeDesc {
        geom: ShapeGeom::TriangleMesh(TriangleMeshDesc {
            tangents: Vec::new(),
            positions: vec![
                Vec3::new(-2.0, -2.0, -1.0),
                Vec3::new(2.0, -2.0, -1.0),
                Vec3::new(2.0, 2.0, -1.0),
                Vec3::new(-2.0, 2.0, -1.0),
            ],
            normals: vec![],
            uvs: vec![],
            indices: vec![0, 1, 2, 0, 2, 3],
        }),
        world_from_object: Transform::IDENTITY,
        reverse_orientation: false,
        material: 0,
        area_light: None,
        loc: loc.clone(),
        alpha: None,
        media: Default::default(),
    }
}

fn build(mut desc: SceneDesc) -> Scene {
    let loc = desc.shapes[0].loc.clone();
    desc.shapes.push(back_quad(&loc));
    Scene::build(&desc, &Default::default()).unwrap().0
}

// ---------------------------------------------------------------------------------------
// glTF

/// A unit quad in z = 0 with uv (x, 1 − y) in glTF's convention (v down the image), so
/// image column i covers x ∈ [i/8, (i+1)/8]. `material` is its material's JSON; the
/// texture is `tex.png`.
fn write_quad_gltf(dir: &Path, material: &str) -> PathBuf {
    let bin = common::quad_gltf_buffer();
    std::fs::write(dir.join("quad.bin"), &bin).unwrap();
    let json = format!(
        r#"{{
  "asset": {{"version": "2.0"}},
  "scene": 0,
  "scenes": [{{"nodes": [0]}}],
  "nodes": [{{"mesh": 0}}],
  "meshes": [{{"primitives": [{{"attributes": {{"POSITION": 0, "NORMAL": 1, "TEXCOORD_0": 2}},
                                "indices": 3, "material": 0}}]}}],
  "materials": [{material}],
  "textures": [{{"source": 0, "sampler": 0}}],
  "samplers": [{{}}],
  "images": [{{"uri": "tex.png"}}],
  "buffers": [{{"uri": "quad.bin", "byteLength": 140}}],
  "bufferViews": [
    {{"buffer": 0, "byteOffset": 0, "byteLength": 48}},
    {{"buffer": 0, "byteOffset": 48, "byteLength": 48}},
    {{"buffer": 0, "byteOffset": 96, "byteLength": 32}},
    {{"buffer": 0, "byteOffset": 128, "byteLength": 12}}
  ],
  "accessors": [
    {{"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3",
      "min": [0, 0, 0], "max": [1, 1, 0]}},
    {{"bufferView": 1, "componentType": 5126, "count": 4, "type": "VEC3"}},
    {{"bufferView": 2, "componentType": 5126, "count": 4, "type": "VEC2"}},
    {{"bufferView": 3, "componentType": 5123, "count": 6, "type": "SCALAR"}}
  ]
}}"#
    );
    let p = dir.join("quad.gltf");
    std::fs::write(&p, json).unwrap();
    p
}

/// Loads the glTF quad with texture alpha (`left`, `right`), baseColorFactor.a `factor`
/// and the material fields `extra` (e.g. `"alphaMode": "MASK"`).
fn gltf_scene_f(
    name: &str,
    left: u8,
    right: u8,
    factor: f32,
    extra: &str,
) -> glint_io::LoadedScene {
    let dir = temp_dir(name);
    write_rgba_png(&dir.join("tex.png"), left, right);
    let mat = format!(
        r#"{{"name": "leaf", "pbrMetallicRoughness": {{"baseColorTexture": {{"index": 0}},
             "baseColorFactor": [1, 1, 1, {factor}], "metallicFactor": 0}} {extra}}}"#
    );
    glint_io::gltf::load_gltf(&write_quad_gltf(&dir, &mat)).unwrap()
}

fn gltf_scene(name: &str, left: u8, right: u8, extra: &str) -> glint_io::LoadedScene {
    gltf_scene_f(name, left, right, 1.0, extra)
}

#[test]
fn gltf_mask_cuts_out_where_texture_alpha_is_below_the_cutoff() {
    let l = gltf_scene("mask", 0, 255, r#", "alphaMode": "MASK""#);
    assert_halves(&build(l.desc), true, false, "MASK");
}

#[test]
fn gltf_mask_compares_factor_times_texture_alpha_with_the_cutoff() {
    // Texel alpha 204/255 = 0.8 on the right half, 0 on the left.
    // factor 1, cutoff 0.5 (default): 0.8 ≥ 0.5, the right half is kept.
    let l = gltf_scene("mask-08", 0, 204, r#", "alphaMode": "MASK""#);
    assert_halves(&build(l.desc), true, false, "MASK 0.8 vs 0.5");
    // baseColorFactor.a 0.5: 0.4 < 0.5, cut.
    let l = gltf_scene_f("mask-factor", 0, 204, 0.5, r#", "alphaMode": "MASK""#);
    assert_halves(&build(l.desc), true, true, "MASK 0.4 vs 0.5");
    // alphaCutoff 0.9: 0.8 < 0.9, cut; alphaCutoff 0.7: kept.
    let l = gltf_scene(
        "mask-cut09",
        0,
        204,
        r#", "alphaMode": "MASK", "alphaCutoff": 0.9"#,
    );
    assert_halves(&build(l.desc), true, true, "MASK 0.8 vs 0.9");
    let l = gltf_scene(
        "mask-cut07",
        0,
        204,
        r#", "alphaMode": "MASK", "alphaCutoff": 0.7"#,
    );
    assert_halves(&build(l.desc), true, false, "MASK 0.8 vs 0.7");
}

#[test]
fn gltf_mask_with_a_constant_factor_below_the_cutoff_removes_the_quad() {
    // An RGB texture (no alpha) and baseColorFactor.a 0.3 < 0.5: all cut, with no texture.
    let dir = temp_dir("mask-const");
    image::RgbImage::from_pixel(8, 2, image::Rgb([200, 200, 200]))
        .save(dir.join("tex.png"))
        .unwrap();
    let mat = r#"{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0},
                  "baseColorFactor": [1, 1, 1, 0.3]}, "alphaMode": "MASK"}"#;
    let l = glint_io::gltf::load_gltf(&write_quad_gltf(&dir, mat)).unwrap();
    assert_eq!(l.desc.shapes[0].alpha, Some(TexInput::float(0.0)));
    assert_halves(&build(l.desc), true, true, "MASK constant 0.3");
}

#[test]
fn gltf_blend_with_alpha_zero_and_one_is_deterministic_and_noted() {
    let l = gltf_scene("blend", 0, 255, r#", "alphaMode": "BLEND""#);
    let notes: Vec<_> = l
        .warnings
        .iter()
        .filter(|w| w.message.contains("stochastic"))
        .collect();
    assert_eq!(notes.len(), 1, "{:?}", l.warnings);
    assert!(notes[0].message.contains("BLEND"), "{}", notes[0]);
    assert_halves(&build(l.desc), true, false, "BLEND");
}

#[test]
fn gltf_blend_keeps_a_hit_with_probability_alpha() {
    // Both halves alpha 128/255: each ray keeps the front hit with p = 128/255 (pbrt-v4's
    // stochastic alpha, decided by a hash of the ray). Over N rays at random points with
    // a fixed seed, the kept count is Binomial(N, p): within 4σ of N·p.
    let l = gltf_scene("blend-half", 128, 128, r#", "alphaMode": "BLEND""#);
    let scene = build(l.desc);
    let p = 128.0 / 255.0;
    let n = 4000;
    let mut rng = XorShift(0x9e37_79b9_7f4a_7c15);
    let mut u = || (rng.next() >> 11) as f32 / (1u64 << 53) as f32;
    let mut kept = 0;
    for _ in 0..n {
        let (x, y) = (0.1 + 0.8 * u(), 0.1 + 0.8 * u());
        let t = hit_t(&scene, x, y);
        assert!((t - 2.0).abs() < 1e-4 || (t - 3.0).abs() < 1e-4, "t = {t}");
        if (t - 2.0).abs() < 1e-4 {
            kept += 1;
        }
    }
    let mean = n as f64 * p;
    let sigma = (n as f64 * p * (1.0 - p)).sqrt();
    assert!(
        (kept as f64 - mean).abs() <= 4.0 * sigma,
        "kept {kept} of {n}, want {mean:.1} ± {:.1} (4σ)",
        4.0 * sigma
    );
}

#[test]
fn gltf_opaque_ignores_alpha_and_keeps_no_alpha_plane() {
    for (name, extra) in [
        ("opaque-default", ""),
        ("opaque", r#", "alphaMode": "OPAQUE""#),
    ] {
        let l = gltf_scene(name, 0, 255, extra);
        assert_eq!(l.desc.shapes[0].alpha, None, "{name}");
        // Memory: the base colour image keeps no alpha plane when nothing reads it.
        for t in &l.desc.textures {
            if let TextureKind::ImageMap { image, .. } = &t.kind {
                assert!(image.alpha.is_none(), "{name}: {}", t.name);
            }
        }
        assert_halves(&build(l.desc), false, false, name);
    }
}

#[test]
fn gltf_mask_shares_the_base_colour_image_uvs_and_transform() {
    // KHR_texture_transform offset (0.5, 0) shifts the lookup half an image to the right,
    // for the base colour and its alpha alike: the halves swap.
    let dir = temp_dir("mask-xform");
    write_rgba_png(&dir.join("tex.png"), 0, 255);
    let mat = r#"{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0,
                  "extensions": {"KHR_texture_transform": {"offset": [0.5, 0]}}}},
                  "alphaMode": "MASK"}"#;
    let p = write_quad_gltf(&dir, mat);
    let json = std::fs::read_to_string(&p).unwrap().replacen(
        r#""asset": {"version": "2.0"},"#,
        r#""asset": {"version": "2.0"}, "extensionsUsed": ["KHR_texture_transform"],"#,
        1,
    );
    std::fs::write(&p, json).unwrap();
    let l = glint_io::gltf::load_gltf(&p).unwrap();
    let (base, alpha) = (&l.desc.textures[0], &l.desc.textures[1]);
    let (
        TextureKind::ImageMap {
            mapping: m0,
            image: i0,
            wrap: w0,
            ..
        },
        TextureKind::ImageAlpha {
            mapping: m1,
            image: i1,
            wrap: w1,
            cutoff,
            scale,
            ..
        },
    ) = (&base.kind, &alpha.kind)
    else {
        panic!("textures: {:?}", l.desc.textures);
    };
    assert_eq!((m0, w0), (m1, w1));
    assert!(
        std::sync::Arc::ptr_eq(i0, i1),
        "one image for colour and alpha"
    );
    assert_eq!((*cutoff, *scale), (Some(0.5), 1.0));
    // The alpha plane is the raw bytes / 255 (never sRGB-decoded).
    let a = i0.alpha.as_ref().unwrap();
    assert_eq!(a.len(), 16);
    assert!(a
        .iter()
        .enumerate()
        .all(|(i, &v)| v == if i % 8 < 4 { 0.0 } else { 1.0 }));
    assert_halves(&build(l.desc), false, true, "MASK with offset 0.5");
}

#[test]
fn shadow_rays_pass_through_the_cut_out() {
    let l = gltf_scene("shadow", 0, 255, r#", "alphaMode": "MASK""#);
    let scene = build(l.desc);
    // From between the quads (z = −0.5) up through the front quad to z = 1.
    for (left, occluded) in [(true, false), (false, true)] {
        for (x, y) in grid(left) {
            let ray = Ray::new(Vec3::new(x, y, -0.5), Vec3::new(0.0, 0.0, 1.0));
            assert_eq!(
                scene.intersect_p(&ray, 1.5, None),
                occluded,
                "shadow ray at ({x}, {y})"
            );
        }
    }
}

// ---------------------------------------------------------------------------------------
// OBJ / MTL

/// The unit quad (uv = xy) with material "m" whose MTL body is `mtl_body`.
fn obj_scene(name: &str, mtl_body: &str, png: Option<(u8, u8)>) -> glint_io::LoadedScene {
    let dir = temp_dir(name);
    if let Some((l, r)) = png {
        write_rgba_png(&dir.join("tex.png"), l, r);
    }
    std::fs::write(
        dir.join("quad.mtl"),
        format!("newmtl m\nKd 0.5 0.5 0.5\n{mtl_body}\n"),
    )
    .unwrap();
    let p = dir.join("quad.obj");
    std::fs::write(
        &p,
        "mtllib quad.mtl\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\n\
         vn 0 0 1\nusemtl m\nf 1/1/1 2/2/1 3/3/1 4/4/1\n",
    )
    .unwrap();
    glint_io::obj::load_obj(&p).unwrap()
}

#[test]
fn mtl_map_d_uses_the_image_alpha_channel() {
    let l = obj_scene("map-d", "map_d tex.png", Some((0, 255)));
    // Only the alpha plane is kept for map_d.
    let TextureKind::ImageAlpha { image, scale, .. } = &l.desc.textures[0].kind else {
        panic!("{:?}", l.desc.textures);
    };
    assert!(image.rgb.is_empty());
    assert_eq!(*scale, 1.0);
    assert_halves(&build(l.desc), true, false, "map_d");
}

#[test]
fn mtl_map_d_without_alpha_reads_the_grey_channel_linearly() {
    // A grey PNG: left half 0, right half 255 → the same cut-out.
    let dir = temp_dir("map-d-grey");
    image::GrayImage::from_fn(8, 2, |x, _| image::Luma([if x < 4 { 0 } else { 255 }]))
        .save(dir.join("grey.png"))
        .unwrap();
    let l = obj_scene("map-d-grey", "map_d grey.png", None);
    assert!(
        !l.warnings.iter().any(|w| w.message.contains("map_d")),
        "{:?}",
        l.warnings
    );
    assert_halves(&build(l.desc), true, false, "map_d grey");
    // A grey 128 is 128/255 (linear data), not its sRGB decode 0.216.
    let dir = temp_dir("map-d-grey128");
    image::GrayImage::from_pixel(2, 2, image::Luma([128]))
        .save(dir.join("g128.png"))
        .unwrap();
    let l = obj_scene("map-d-grey128", "map_d g128.png", None);
    let TextureKind::ImageAlpha { image, .. } = &l.desc.textures[0].kind else {
        panic!("{:?}", l.desc.textures);
    };
    assert_eq!(image.alpha.as_deref(), Some(&[128.0 / 255.0; 4][..]));
}

#[test]
fn mtl_missing_map_d_is_a_warning_and_keeps_d() {
    let l = obj_scene("map-d-missing", "d 0.25\nmap_d nowhere.png", None);
    assert!(
        l.warnings.iter().any(|w| w.message.contains("map_d")),
        "{:?}",
        l.warnings
    );
    assert_eq!(l.desc.shapes[0].alpha, Some(TexInput::float(0.25)));
}

#[test]
fn mtl_d_zero_and_tr_one_remove_the_surface() {
    for (name, body) in [("d0", "d 0"), ("tr1", "Tr 1")] {
        let l = obj_scene(name, body, None);
        assert_eq!(l.desc.shapes[0].alpha, Some(TexInput::float(0.0)), "{name}");
        assert!(
            matches!(
                l.desc.materials[1].kind,
                MaterialKind::Diffuse { .. } | MaterialKind::CoatedDiffuse { .. }
            ),
            "{name}: dissolve is a cut-out, not glass"
        );
        assert_halves(&build(l.desc), true, true, name);
    }
    // d wins over Tr; d 1 is opaque (no alpha at all).
    let l = obj_scene("d1", "d 1\nTr 1", None);
    assert_eq!(l.desc.shapes[0].alpha, None);
    assert_halves(&build(l.desc), false, false, "d 1");
    let l = obj_scene("d03", "d 0.3", None);
    assert_eq!(l.desc.shapes[0].alpha, Some(TexInput::float(0.3)));
    // On glass (illum 7: a dielectric) d is the glass's look, not a cut-out.
    let l = obj_scene("glass", "illum 7\nd 0.3", None);
    assert!(matches!(
        l.desc.materials[1].kind,
        MaterialKind::Dielectric { .. }
    ));
    assert_eq!(l.desc.shapes[0].alpha, None);
}

#[test]
fn mtl_map_d_is_multiplied_by_d() {
    // MTL spec: the map_d value is multiplied by the d value.
    let l = obj_scene("map-d-times-d", "d 0\nmap_d tex.png", Some((0, 255)));
    let TextureKind::ImageAlpha { scale, .. } = &l.desc.textures[0].kind else {
        panic!("{:?}", l.desc.textures);
    };
    assert_eq!(*scale, 0.0);
    assert_halves(&build(l.desc), true, true, "d 0 × map_d");
}

// ---------------------------------------------------------------------------------------
// The image reader and pbrt-v4's imagemap

#[test]
fn texture_reader_keeps_alpha_linear_and_only_where_the_file_has_it() {
    use glint_io::image::{read_texture_image_with_alpha, ColorEncoding};
    let dir = temp_dir("reader");
    let want =
        |n: usize| -> Vec<f32> { (0..n).map(|i| [0.0, 128.0 / 255.0, 1.0][i % 3]).collect() };
    let alphas: [u8; 6] = [0, 128, 255, 0, 128, 255];
    // RGBA 8-bit PNG and 32-bit TGA.
    let rgba = image::RgbaImage::from_fn(3, 2, |x, y| {
        image::Rgba([255, 0, 0, alphas[(y * 3 + x) as usize]])
    });
    for ext in ["png", "tga"] {
        let p = dir.join(format!("rgba.{ext}"));
        rgba.save(&p).unwrap();
        let (img, a) = read_texture_image_with_alpha(&p, ColorEncoding::Srgb).unwrap();
        assert_eq!(a, Some(want(6)), "{ext}");
        assert_eq!(img.get(1, 0), [1.0, 0.0, 0.0], "{ext}");
    }
    // Grey + alpha 8-bit and RGBA 16-bit PNGs.
    let la = image::GrayAlphaImage::from_fn(3, 2, |x, y| {
        image::LumaA([10, alphas[(y * 3 + x) as usize]])
    });
    la.save(dir.join("la.png")).unwrap();
    let (_, a) = read_texture_image_with_alpha(&dir.join("la.png"), ColorEncoding::Srgb).unwrap();
    assert_eq!(a, Some(want(6)));
    let a16: [u16; 6] = [0, 32768, 65535, 0, 32768, 65535];
    let rgba16: image::ImageBuffer<image::Rgba<u16>, Vec<u16>> =
        image::ImageBuffer::from_fn(3, 2, |x, y| {
            image::Rgba([0, 0, 0, a16[(y * 3 + x) as usize]])
        });
    rgba16.save(dir.join("rgba16.png")).unwrap();
    let (_, a) =
        read_texture_image_with_alpha(&dir.join("rgba16.png"), ColorEncoding::Srgb).unwrap();
    let a = a.unwrap();
    assert_eq!(a[1], 32768.0 / 65535.0);
    assert_eq!((a[0], a[2]), (0.0, 1.0));
    // RGB: no alpha plane at all; an all-255 alpha is read but opaque.
    image::RgbImage::from_pixel(3, 2, image::Rgb([1, 2, 3]))
        .save(dir.join("rgb.png"))
        .unwrap();
    let (_, a) = read_texture_image_with_alpha(&dir.join("rgb.png"), ColorEncoding::Srgb).unwrap();
    assert_eq!(a, None);
    image::RgbaImage::from_pixel(3, 2, image::Rgba([1, 2, 3, 255]))
        .save(dir.join("opaque.png"))
        .unwrap();
    let (_, a) =
        read_texture_image_with_alpha(&dir.join("opaque.png"), ColorEncoding::Srgb).unwrap();
    assert!(glint_io::image::is_opaque(&a.unwrap()));
}

#[test]
fn texture_reader_reads_the_exr_alpha_channel() {
    use exr::prelude::*;
    let dir = temp_dir("exr");
    let p = dir.join("rgba.exr");
    let a = [0.0f32, 0.25, 0.5, 2.0];
    write_rgba_file(&p, 2, 2, |x, y| (0.5f32, 0.5f32, 0.5f32, a[y * 2 + x])).unwrap();
    let (img, alpha) =
        glint_io::image::read_texture_image_with_alpha(&p, glint_io::image::ColorEncoding::Srgb)
            .unwrap();
    assert_eq!((img.width, img.height), (2, 2));
    assert_eq!(alpha, Some(a.to_vec()));
}

#[test]
fn pbrt_float_imagemap_on_rgba_reads_channel_zero_not_alpha() {
    // pbrt-v4 MIPMap::Texel<Float> is channel 0: red 255 with alpha 0 is an alpha texture
    // of 1 (kept), red 0 with alpha 255 one of 0 (cut).
    let dir = temp_dir("pbrt");
    image::RgbaImage::from_fn(8, 2, |x, _| {
        if x < 4 {
            image::Rgba([255, 0, 0, 0])
        } else {
            image::Rgba([0, 0, 0, 255])
        }
    })
    .save(dir.join("tex.png"))
    .unwrap();
    let p = dir.join("s.pbrt");
    std::fs::write(
        &p,
        "WorldBegin\nTexture \"a\" \"float\" \"imagemap\" \"string filename\" \"tex.png\"\n\
         Shape \"trianglemesh\" \"texture alpha\" \"a\" \"point3 P\" [0 0 0 1 0 0 1 1 0 0 1 0]\n\
         \"point2 uv\" [0 0 1 0 1 1 0 1] \"integer indices\" [0 1 2 0 2 3]\n",
    )
    .unwrap();
    let l = glint_io::load_scene(&p).unwrap();
    let TextureKind::ImageMap { image, .. } = &l.desc.textures[0].kind else {
        panic!("{:?}", l.desc.textures);
    };
    assert!(
        image.alpha.is_none(),
        "the pbrt reader keeps no alpha plane"
    );
    assert_halves(&build(l.desc), false, true, "pbrt imagemap channel 0");
}
