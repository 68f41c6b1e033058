//! glTF `normalTexture` and OBJ/MTL bump and normal maps: files written here with texels
//! that encode a known normal or height; the loaded scene's shading normal at a ray hit is
//! checked against the normal decoded by hand from those bytes.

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
/// (x, y, z) itself. `material` is the JSON of its one material.
fn write_quad_gltf(dir: &Path, material: &str, extra_top: &str) -> PathBuf {
    let pos: [[f32; 3]; 4] = [[0., 0., 0.], [1., 0., 0.], [1., 1., 0.], [0., 1., 0.]];
    let uv: [[f32; 2]; 4] = [[0., 1.], [1., 1.], [1., 0.], [0., 0.]];
    let idx: [u16; 6] = [0, 1, 2, 0, 2, 3];
    let mut bin = Vec::new();
    for p in pos {
        for c in p {
            bin.extend_from_slice(&c.to_le_bytes());
        }
    }
    for _ in 0..4 {
        for c in [0f32, 0., 1.] {
            bin.extend_from_slice(&c.to_le_bytes());
        }
    }
    for t in uv {
        for c in t {
            bin.extend_from_slice(&c.to_le_bytes());
        }
    }
    for i in idx {
        bin.extend_from_slice(&i.to_le_bytes());
    }
    assert_eq!(bin.len(), 140);
    std::fs::write(dir.join("quad.bin"), &bin).unwrap();
    let json = format!(
        r#"{{
  "asset": {{"version": "2.0"}}, {extra_top}
  "scene": 0,
  "scenes": [{{"nodes": [0]}}],
  "nodes": [{{"mesh": 0}}],
  "meshes": [{{"primitives": [{{"attributes": {{"POSITION": 0, "NORMAL": 1, "TEXCOORD_0": 2}},
                                "indices": 3, "material": 0}}]}}],
  "materials": [{material}],
  "textures": [{{"source": 0, "sampler": 0}}],
  "samplers": [{{}}],
  "images": [{{"uri": "normal.png"}}],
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
    let p = write_quad_gltf(&dir, &mat, "");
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
    let p = write_quad_gltf(&dir, mat, "");
    let l = glint_io::gltf::load_gltf(&p).unwrap();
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
fn gltf_normal_texture_with_texture_transform_warns() {
    let dir = temp_dir("xform");
    write_png(&dir.join("normal.png"), [128, 128, 255]);
    let mat = r#"{"name": "moved", "normalTexture": {"index": 0,
        "extensions": {"KHR_texture_transform": {"offset": [0.5, 0]}}}}"#;
    let p = write_quad_gltf(&dir, mat, r#""extensionsUsed": ["KHR_texture_transform"],"#);
    let l = glint_io::gltf::load_gltf(&p).unwrap();
    assert!(
        l.warnings.iter().any(|w| w.message.contains("moved")
            && w.message.contains("normalTexture")
            && w.message.contains("KHR_texture_transform")),
        "{:?}",
        l.warnings
    );
    std::fs::remove_dir_all(&dir).ok();
}
