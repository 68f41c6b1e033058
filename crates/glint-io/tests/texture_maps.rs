//! glTF `normalTexture` and OBJ/MTL bump and normal maps: files written here with texels
//! that encode a known normal or height; the loaded scene's shading normal at a ray hit is
//! checked against the normal decoded by hand from those bytes.

mod common;

use glint::desc::*;
use glint::geometry::Ray;
use glint::glam::Vec3;
use glint::material::Material;
use glint::scene::Scene;
use std::path::{Path, PathBuf};

fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("glint-texmaps-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A byte in [0, 1] → the tangent-space component pbrt-v4's `NormalMap` reads: 2·c − 1.
fn decode(b: u8) -> f32 {
    2.0 * (b as f32 / 255.0) - 1.0
}

/// The byte nearest to (x + 1)/2.
fn encode(x: f32) -> u8 {
    ((0.5 + 0.5 * x) * 255.0).round() as u8
}

/// A 2×2 PNG, every texel `rgb`.
fn write_png(path: &Path, rgb: [u8; 3]) {
    image::RgbImage::from_pixel(2, 2, image::Rgb(rgb))
        .save(path)
        .unwrap();
}

/// A unit quad in z = 0 facing +z whose glTF uvs put the image's top row at y = 1 (glTF's v
/// runs down the image): +u is +x and "up the image" is +y, so glTF's tangent space is
/// (x, y, z) itself. `material` is the JSON of its one material; `tangent` adds a TANGENT
/// attribute with that value at every vertex.
fn write_quad_gltf(
    dir: &Path,
    material: &str,
    extra_top: &str,
    tangent: Option<[f32; 4]>,
) -> PathBuf {
    let mut bin = common::quad_gltf_buffer();
    for _ in 0..4 {
        for c in tangent.unwrap_or([1.0, 0.0, 0.0, 1.0]) {
            bin.extend_from_slice(&c.to_le_bytes());
        }
    }
    let tangent = if tangent.is_some() {
        r#", "TANGENT": 4"#
    } else {
        ""
    };
    std::fs::write(dir.join("quad.bin"), &bin).unwrap();
    let json = format!(
        r#"{{
  "asset": {{"version": "2.0"}}, {extra_top}
  "scene": 0,
  "scenes": [{{"nodes": [0]}}],
  "nodes": [{{"mesh": 0}}],
  "meshes": [{{"primitives": [{{"attributes": {{"POSITION": 0, "NORMAL": 1, "TEXCOORD_0": 2{tangent}}},
                                "indices": 3, "material": 0}}]}}],
  "materials": [{material}],
  "textures": [{{"source": 0, "sampler": 0}}],
  "samplers": [{{}}],
  "images": [{{"uri": "normal.png"}}],
  "buffers": [{{"uri": "quad.bin", "byteLength": 204}}],
  "bufferViews": [
    {{"buffer": 0, "byteOffset": 0, "byteLength": 48}},
    {{"buffer": 0, "byteOffset": 48, "byteLength": 48}},
    {{"buffer": 0, "byteOffset": 96, "byteLength": 32}},
    {{"buffer": 0, "byteOffset": 128, "byteLength": 12}},
    {{"buffer": 0, "byteOffset": 140, "byteLength": 64}}
  ],
  "accessors": [
    {{"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3",
      "min": [0, 0, 0], "max": [1, 1, 0]}},
    {{"bufferView": 1, "componentType": 5126, "count": 4, "type": "VEC3"}},
    {{"bufferView": 2, "componentType": 5126, "count": 4, "type": "VEC2"}},
    {{"bufferView": 3, "componentType": 5123, "count": 6, "type": "SCALAR"}},
    {{"bufferView": 4, "componentType": 5126, "count": 4, "type": "VEC4"}}
  ]
}}"#
    );
    let p = dir.join("quad.gltf");
    std::fs::write(&p, json).unwrap();
    p
}

/// The shading normal after the hit's material perturbs it, for a ray straight down onto
/// (x, y) of the quad.
fn shading_normal_at(scene: &Scene, x: f32, y: f32) -> Vec3 {
    let ray = Ray::new(Vec3::new(x, y, 2.0), Vec3::new(0.0, 0.0, -1.0));
    let mut si = scene
        .intersect(&ray, f32::INFINITY, None)
        .expect("the ray hits the quad");
    assert!((si.t - 2.0).abs() < 1e-5);
    match &scene.materials[si.material as usize] {
        Material::Textured(t) => t.shade(&mut si),
        m => panic!("the quad's material is not textured: {m:?}"),
    }
    si.ns
}

fn assert_close(got: Vec3, want: Vec3, what: &str) {
    // f32 arithmetic on unit vectors: a few ulps of error per step.
    assert!(
        (got - want).abs().max_element() < 1e-5,
        "{what}: shading normal {got:?}, want {want:?}"
    );
}

/// Loads the quad with a normal texture of constant `rgb` and normalTexture.scale `scale`
/// and returns the shading normal at two points.
fn gltf_normal(name: &str, rgb: [u8; 3], scale: f32, metallic: f32) -> [Vec3; 2] {
    let dir = temp_dir(name);
    write_png(&dir.join("normal.png"), rgb);
    let mat = format!(
        r#"{{"name": "bumpy", "pbrMetallicRoughness": {{"metallicFactor": {metallic}}},
             "normalTexture": {{"index": 0, "scale": {scale}}}}}"#
    );
    let p = write_quad_gltf(&dir, &mat, "", None);
    let l = glint_io::gltf::load_gltf(&p).unwrap();
    assert!(
        !l.warnings
            .iter()
            .any(|w| w.message.contains("normalTexture")),
        "{:?}",
        l.warnings
    );
    let (scene, _) = Scene::build(&l.desc, &Default::default()).unwrap();
    let n = [
        shading_normal_at(&scene, 0.3, 0.4),
        shading_normal_at(&scene, 0.8, 0.7),
    ];
    std::fs::remove_dir_all(&dir).ok();
    n
}

#[test]
fn gltf_normal_texture_tilts_the_shading_normal_about_the_tangent_frame() {
    // Red tilts toward +u (= +x): the normal turns by a about the bitangent axis.
    let a = 0.5f32;
    let rgb = [encode(a.sin()), 128, encode(a.cos())];
    let want = Vec3::new(decode(rgb[0]), decode(rgb[1]), decode(rgb[2])).normalize();
    // Sanity of the hand decoding: within quantisation of (sin a, 0, cos a).
    assert!((want - Vec3::new(a.sin(), 0.0, a.cos())).length() < 0.01);
    for n in gltf_normal("red", rgb, 1.0, 0.0) {
        assert_close(n, want, "red tilt");
    }
}

#[test]
fn gltf_normal_texture_green_is_up_the_image() {
    // glTF's +Y is up the image, here +y in the world (OpenGL convention); a DirectX
    // (green-down) reading would give −y.
    let b = 0.6f32;
    let rgb = [128, encode(b.sin()), encode(b.cos())];
    let want = Vec3::new(decode(rgb[0]), decode(rgb[1]), decode(rgb[2])).normalize();
    assert!(want.y > 0.5);
    for n in gltf_normal("green", rgb, 1.0, 0.0) {
        assert_close(n, want, "green tilt");
    }
}

#[test]
fn gltf_normal_texture_scale_multiplies_x_and_y() {
    // glTF 2.0 §3.9.3: normalize((2·rgb − 1) · (s, s, 1)).
    let (a, s) = (0.3f32, 0.5f32);
    let rgb = [encode(a.sin()), encode(-0.2), encode(a.cos())];
    let want = Vec3::new(s * decode(rgb[0]), s * decode(rgb[1]), decode(rgb[2])).normalize();
    for n in gltf_normal("scale", rgb, s, 0.0) {
        assert_close(n, want, "scaled tilt");
    }
    // Scale 0 flattens the map to the geometric normal.
    for n in gltf_normal("scale0", rgb, 0.0, 0.0) {
        assert_close(n, Vec3::Z, "scale 0");
    }
}

#[test]
fn gltf_normal_texture_reaches_both_parts_of_a_metal_mix() {
    let a = 0.4f32;
    let rgb = [encode(a.sin()), 128, encode(a.cos())];
    let dir = temp_dir("mix");
    write_png(&dir.join("normal.png"), rgb);
    let mat = r#"{"name": "half", "pbrMetallicRoughness": {"metallicFactor": 0.5},
                  "normalTexture": {"index": 0}}"#;
    let p = write_quad_gltf(&dir, mat, "", Some([1.0, 0.0, 0.0, 1.0]));
    let l = glint_io::gltf::load_gltf(&p).unwrap();
    assert!(
        !l.warnings.iter().any(|w| w.message.contains("TANGENT")),
        "{:?}",
        l.warnings
    );
    let mats = &l.desc.materials;
    let mix = &mats[l.desc.shapes[0].material as usize];
    let MaterialKind::Mix { materials, .. } = mix.kind else {
        panic!("metallic 0.5 is not a mix: {:?}", mix.kind);
    };
    assert!(mix.textures.normal_map.is_none());
    let want = Vec3::new(decode(rgb[0]), decode(rgb[1]), decode(rgb[2]));
    for part in materials {
        let img = mats[part as usize].textures.normal_map.as_ref().unwrap();
        assert_eq!((img.width, img.height), (2, 2));
        for px in img.rgb.chunks_exact(3) {
            let got = Vec3::new(2.0 * px[0] - 1.0, 2.0 * px[1] - 1.0, 2.0 * px[2] - 1.0);
            assert!(
                (got - want).abs().max_element() < 1e-6,
                "{got:?} vs {want:?}"
            );
        }
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn gltf_normal_texture_takes_its_texture_transform_and_wrap() {
    // Left texel column tilts towards +x, right towards −x. KHR_texture_transform's offset
    // 0.5 in u swaps them; at u = 1/4 and 3/4 (texel centres) the lookup is one texel.
    let dir = temp_dir("xform");
    let (left, right) = ([200u8, 128, 255], [56u8, 128, 255]);
    image::RgbImage::from_fn(2, 2, |x, _| image::Rgb(if x == 0 { left } else { right }))
        .save(dir.join("normal.png"))
        .unwrap();
    let n_of = |c: [u8; 3]| Vec3::new(decode(c[0]), decode(c[1]), decode(c[2])).normalize();
    let mat = |ext: &str| format!(r#"{{"name": "moved", "normalTexture": {{"index": 0 {ext}}}}}"#);
    let top = r#""extensionsUsed": ["KHR_texture_transform"],"#;
    for (ext, at_quarter, at_three_quarters) in [
        ("", left, right),
        (
            r#", "extensions": {"KHR_texture_transform": {"offset": [0.5, 0]}}"#,
            right,
            left,
        ),
    ] {
        let p = write_quad_gltf(&dir, &mat(ext), top, None);
        let l = glint_io::gltf::load_gltf(&p).unwrap();
        assert!(
            !l.warnings
                .iter()
                .any(|w| w.message.contains("normalTexture")),
            "{:?}",
            l.warnings
        );
        let (scene, _) = Scene::build(&l.desc, &Default::default()).unwrap();
        assert_close(shading_normal_at(&scene, 0.25, 0.5), n_of(at_quarter), ext);
        assert_close(
            shading_normal_at(&scene, 0.75, 0.5),
            n_of(at_three_quarters),
            ext,
        );
    }
    // Scale 2 maps u = 0.625 to s = 1.25: repeat wraps it to the left column's centre; a
    // clamping sampler holds the right column.
    for (sampler, want) in [("{}", left), (r#"{"wrapS": 33071, "wrapT": 33071}"#, right)] {
        let ext = r#", "extensions": {"KHR_texture_transform": {"scale": [2, 1]}}"#;
        let p = write_quad_gltf(&dir, &mat(ext), top, None);
        let json = std::fs::read_to_string(&p).unwrap().replace(
            r#""samplers": [{}]"#,
            &format!(r#""samplers": [{sampler}]"#),
        );
        std::fs::write(&p, json).unwrap();
        let l = glint_io::gltf::load_gltf(&p).unwrap();
        let (scene, _) = Scene::build(&l.desc, &Default::default()).unwrap();
        assert_close(shading_normal_at(&scene, 0.625, 0.5), n_of(want), sampler);
    }
    std::fs::remove_dir_all(&dir).ok();
}

/// A unit quad in z = 0 facing +z with OBJ uvs (v runs up, +u = +x, +v = +y) and one MTL
/// material "m" whose body is `mtl_body`.
fn write_quad_obj(dir: &Path, mtl_body: &str) -> PathBuf {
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
    p
}

/// Heights rising by 0.2 per texel along u (bytes 0, 51, …, 255: exact in linear 8-bit),
/// 6 texels wide and 2 high.
/// A linear ramp of heights, 32/255 per texel, 8 texels wide: a power of two, so the MIP
/// map uses it as it is (other widths are resampled with pbrt-v4's windowed sinc, which
/// does not keep a ramp exactly linear).
const RAMP: [u8; 8] = [0, 32, 64, 96, 128, 160, 192, 224];

fn write_ramp_png(path: &Path) {
    let px: Vec<u8> = RAMP.iter().chain(RAMP.iter()).copied().collect();
    image::GrayImage::from_raw(8, 2, px)
        .unwrap()
        .save(path)
        .unwrap();
}

fn the_material(l: &glint_io::LoadedScene) -> &MaterialDesc {
    &l.desc.materials[l.desc.shapes[0].material as usize]
}

#[test]
fn obj_map_bump_fills_the_displacement_with_the_image_and_bm() {
    let dir = temp_dir("bump");
    write_ramp_png(&dir.join("height.png"));
    let p = write_quad_obj(&dir, "map_bump -bm 0.25 height.png");
    let l = glint_io::obj::load_obj(&p).unwrap();
    // Only the default camera and light are said.
    assert!(
        l.warnings.iter().all(|w| w.message.starts_with("no ")),
        "{:?}",
        l.warnings
    );
    let m = the_material(&l);
    assert_eq!(m.name.as_deref(), Some("m"));
    let d = m.textures.displacement.expect("a displacement texture");
    let t = &l.desc.textures[d as usize];
    assert_eq!(t.ty, TexType::Float);
    let TextureKind::ImageMap { image, scale, .. } = &t.kind else {
        panic!("not an image map: {:?}", t.kind);
    };
    assert_eq!(*scale, 0.25);
    assert_eq!((image.width, image.height), (8, 2));
    // Heights are data: read linearly, byte/255.
    for (i, px) in image.rgb.chunks_exact(3).enumerate() {
        let want = RAMP[i % 8] as f32 / 255.0;
        assert!(px.iter().all(|&c| (c - want).abs() < 1e-6), "{i}: {px:?}");
    }
    // `bump` is the same statement.
    let p = write_quad_obj(&dir, "bump height.png");
    let l = glint_io::obj::load_obj(&p).unwrap();
    let d = the_material(&l).textures.displacement.unwrap();
    assert!(matches!(
        l.desc.textures[d as usize].kind,
        TextureKind::ImageMap { scale, .. } if scale == 1.0
    ));
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn obj_bump_map_tilts_the_shading_normal_by_the_height_slope() {
    // pbrt-v4 BumpMap on a flat quad (∂p/∂u = x, ∂p/∂v = y, n = z): ∂p'/∂u = x + h_u z with
    // h_u = bm · (32/255 per texel) · 8 texels per unit u between texel centres (bilinear
    // is linear there), h_v = 0; n' = ∂p'/∂u × ∂p/∂v ∝ (−h_u, 0, 1).
    let dir = temp_dir("bumpnormal");
    write_ramp_png(&dir.join("height.png"));
    let p = write_quad_obj(&dir, "map_bump -bm 0.25 height.png");
    let l = glint_io::obj::load_obj(&p).unwrap();
    let (scene, _) = Scene::build(&l.desc, &Default::default()).unwrap();
    let h_u = 0.25 * (32.0 / 255.0) * 8.0;
    let want = Vec3::new(-h_u, 0.0, 1.0).normalize();
    for (x, y) in [(0.3, 0.2), (0.62, 0.8)] {
        let n = shading_normal_at(&scene, x, y);
        // Forward difference over du = 0.0005 in f32: ~1e-5 relative error in the slope.
        assert!(
            (n - want).abs().max_element() < 1e-3,
            "({x}, {y}): {n:?} vs {want:?}"
        );
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn obj_norm_is_a_normal_map_with_green_up_the_image() {
    let (a, b) = (0.3f32, -0.4f32);
    let rgb = [encode(a.sin()), encode(b.sin()), encode(a.cos() * b.cos())];
    let want = Vec3::new(decode(rgb[0]), decode(rgb[1]), decode(rgb[2])).normalize();
    for stmt in ["norm", "map_Kn"] {
        let dir = temp_dir(stmt);
        write_png(&dir.join("n.png"), rgb);
        write_ramp_png(&dir.join("height.png"));
        // With both, the normal map wins (pbrt-v4) and the bump map is said to be ignored.
        let p = write_quad_obj(&dir, &format!("{stmt} n.png\nbump height.png"));
        let l = glint_io::obj::load_obj(&p).unwrap();
        assert!(
            l.warnings
                .iter()
                .any(|w| w.message.contains("bump map ignored")),
            "{:?}",
            l.warnings
        );
        assert!(the_material(&l).textures.displacement.is_none());
        let (scene, _) = Scene::build(&l.desc, &Default::default()).unwrap();
        for (x, y) in [(0.3, 0.4), (0.7, 0.9)] {
            assert_close(shading_normal_at(&scene, x, y), want, stmt);
        }
        std::fs::remove_dir_all(&dir).ok();
    }
}

#[test]
fn obj_map_options_and_missing_images_are_warnings() {
    let dir = temp_dir("opts");
    write_ramp_png(&dir.join("height.png"));
    let p = write_quad_obj(&dir, "bump -imfchan l -o 0.5 0.5 -bm -2 height.png");
    let l = glint_io::obj::load_obj(&p).unwrap();
    for o in ["-imfchan", "-o"] {
        assert!(
            l.warnings.iter().any(|w| w.message.contains(o)),
            "{o}: {:?}",
            l.warnings
        );
    }
    let d = the_material(&l).textures.displacement.unwrap();
    assert!(matches!(
        l.desc.textures[d as usize].kind,
        TextureKind::ImageMap { scale, .. } if scale == -2.0
    ));
    let p = write_quad_obj(&dir, "map_bump -bm x missing.png");
    let l = glint_io::obj::load_obj(&p).unwrap();
    let file = p.display().to_string();
    for what in ["-bm needs a number", "missing.png"] {
        assert!(
            l.warnings
                .iter()
                .any(|w| w.message.contains(what) && w.loc.file.as_ref() == file),
            "{what}: {:?}",
            l.warnings
        );
    }
    assert!(the_material(&l).textures.displacement.is_none());
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn gltf_emissive_texture_is_the_area_lights_image() {
    // emissive = emissiveFactor × emissiveTexture (sRGB) × emissiveStrength, per texel:
    // top row (glTF v = 0, at y = 1) and bottom row of a 2×2 image differ.
    let dir = temp_dir("emissive");
    let (top, bottom) = ([200u8, 40, 90], [10u8, 160, 250]);
    image::RgbImage::from_fn(2, 2, |_, y| image::Rgb(if y == 0 { top } else { bottom }))
        .save(dir.join("normal.png"))
        .unwrap();
    let material = r#"{"name": "glow", "emissiveFactor": [1.0, 0.5, 0.25],
        "emissiveTexture": {"index": 0},
        "extensions": {"KHR_materials_emissive_strength": {"emissiveStrength": 4.0}}}"#;
    let extra = r#""extensionsUsed": ["KHR_materials_emissive_strength"],"#;
    let p = write_quad_gltf(&dir, material, extra, None);
    let l = glint_io::gltf::load_gltf(&p).unwrap();
    assert!(
        !l.warnings.iter().any(|w| w.message.contains("emissive")),
        "{:?}",
        l.warnings
    );
    let (scene, _) = Scene::build(&l.desc, &Default::default()).unwrap();
    let factor = [1.0, 0.5, 0.25];
    let srgb = |b: u8| glint_io::image::srgb_decode(b as f32 / 255.0);
    // Points where bilinear clamping returns one texel: near the top and bottom corners.
    for (x, y, texel) in [(0.1, 0.9, top), (0.9, 0.1, bottom), (0.1, 0.1, bottom)] {
        let ray = Ray::new(Vec3::new(x, y, 2.0), Vec3::new(0.0, 0.0, -1.0));
        let si = scene.intersect(&ray, f32::INFINITY, None).expect("hit");
        assert_ne!(si.area_light, u32::MAX, "the quad emits");
        let le = scene.lights[si.area_light as usize].l(si.n, si.uv, si.wo);
        for c in 0..3 {
            let want = 4.0 * factor[c] * srgb(texel[c]);
            assert!(
                (le[c] - want).abs() < 1e-5 * want.max(1.0),
                "({x}, {y}) channel {c}: {} vs {want}",
                le[c]
            );
        }
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn gltf_tangents_frame_the_normal_map_with_their_bitangent_sign() {
    // glTF 2.0 §3.7.2.1: bitangent = w · (normal × tangent.xyz). A texel tilted by a
    // towards +X (red) or +Y (green) of tangent space turns the normal towards the given
    // tangent or that bitangent.
    let a = 0.5f32;
    let dir = temp_dir("tangents");
    let mat = r#"{"name": "t", "normalTexture": {"index": 0}}"#;
    let red = [encode(a.sin()), 128, encode(a.cos())];
    let green = [128, encode(a.sin()), encode(a.cos())];
    let tilt = |c: [u8; 3]| Vec3::new(decode(c[0]), decode(c[1]), decode(c[2]));
    for (texel, tangent, frame) in [
        // (texel, TANGENT, (x, y) axes of tangent space in the world)
        (red, [1.0, 0.0, 0.0, 1.0], (Vec3::X, Vec3::Y)),
        (red, [0.0, 1.0, 0.0, 1.0], (Vec3::Y, -Vec3::X)),
        (green, [1.0, 0.0, 0.0, 1.0], (Vec3::X, Vec3::Y)),
        (green, [1.0, 0.0, 0.0, -1.0], (Vec3::X, -Vec3::Y)),
        (green, [0.0, -1.0, 0.0, -1.0], (-Vec3::Y, -Vec3::X)),
    ] {
        write_png(&dir.join("normal.png"), texel);
        let p = write_quad_gltf(&dir, mat, "", Some(tangent));
        let l = glint_io::gltf::load_gltf(&p).unwrap();
        let (scene, _) = Scene::build(&l.desc, &Default::default()).unwrap();
        let t = tilt(texel);
        let want = (frame.0 * t.x + frame.1 * t.y + Vec3::Z * t.z).normalize();
        assert_close(
            shading_normal_at(&scene, 0.3, 0.6),
            want,
            &format!("TANGENT {tangent:?}, texel {texel:?}"),
        );
    }
    std::fs::remove_dir_all(&dir).ok();
}
