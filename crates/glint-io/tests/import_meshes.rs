//! glTF 2.0, OBJ and PLY inputs: geometry, materials and the defaults a bare file gets.

use glint::desc::{CameraKind, LightKind, MappingDesc, MaterialKind, ShapeGeom, TextureKind};
use glint_io::load_scene;
use std::path::PathBuf;

fn data(rel: &str) -> PathBuf {
    let p = PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../../shared/data")).join(rel);
    assert!(p.exists(), "missing test data {}", p.display());
    p
}

fn triangles(d: &glint::desc::SceneDesc) -> usize {
    d.shapes
        .iter()
        .map(|s| match &s.geom {
            ShapeGeom::TriangleMesh(m) => m.indices.len() / 3,
            _ => 0,
        })
        .sum()
}

#[test]
fn gltf_box_has_its_red_material_and_a_default_camera_and_light() {
    let l = load_scene(&data("gltf/Box/glTF-Embedded/Box.gltf")).unwrap();
    assert_eq!(triangles(&l.desc), 12);
    // baseColorFactor (0.8, 0, 0) and the glTF defaults metallic 1, roughness 1: a rough
    // metal (α = roughness² = 1) whose reflectance is the base colour.
    let m = &l.desc.materials[l.desc.shapes[0].material as usize];
    match &m.kind {
        MaterialKind::Conductor {
            reflectance: Some(r),
            roughness,
            ..
        } => {
            assert!(
                (r.r - 0.8).abs() < 1e-6 && r.g == 0.0 && r.b == 0.0,
                "{r:?}"
            );
            assert_eq!((roughness.u, roughness.remap), (1.0, false));
        }
        other => panic!("unexpected material {other:?}"),
    }
    assert!(matches!(l.desc.camera.kind, CameraKind::Perspective { .. }));
    assert!(l.warnings.iter().any(|w| w.message.contains("no camera")));
    assert!(l.warnings.iter().any(|w| w.message.contains("no light")));
    assert!(matches!(l.desc.lights[0].kind, LightKind::Infinite { .. }));
    // The node's Y-up→Z-up matrix is applied: the unit cube's world bounds stay a unit cube.
    let b = glint_io::defaults::scene_bounds(&l.desc);
    let d = b.diagonal();
    assert!(
        (d.x - 1.0).abs() < 1e-5 && (d.y - 1.0).abs() < 1e-5 && (d.z - 1.0).abs() < 1e-5,
        "{d:?}"
    );
}

#[test]
fn gltf_textured_box_has_uvs_and_texture_colour() {
    let l = load_scene(&data("gltf/BoxTextured/glTF-Embedded/BoxTextured.gltf")).unwrap();
    assert_eq!(triangles(&l.desc), 12);
    match &l.desc.shapes[0].geom {
        ShapeGeom::TriangleMesh(m) => {
            assert_eq!(m.uvs.len(), m.positions.len());
            assert_eq!(m.normals.len(), m.positions.len());
        }
        _ => unreachable!(),
    }
    let m = &l.desc.materials[l.desc.shapes[0].material as usize];
    assert!(
        matches!(m.kind, MaterialKind::Conductor { .. }),
        "unexpected material {:?}",
        m.kind
    );
    // The base colour is a real image texture over the uvs now.
    let (_, t) = m
        .textures
        .params
        .iter()
        .find(|(n, _)| n == "reflectance")
        .expect("a reflectance texture");
    let TextureKind::ImageMap { image, mapping, .. } = &l.desc.textures[*t as usize].kind else {
        panic!("not an image texture");
    };
    // No KHR_texture_transform: the identity uv mapping (the mesh uvs are already in
    // pbrt's v-up convention).
    assert_eq!(*mapping, MappingDesc::default());
    let n = (image.width * image.height) as usize;
    assert_eq!(image.rgb.len(), 3 * n);
    let mean: f32 = image.rgb.iter().sum::<f32>() / (3 * n) as f32;
    // Not the white factor alone: the texture's colour came through.
    assert!(mean < 0.99 && mean > 0.0, "{mean}");
    glint::scene::Scene::build(&l.desc, &Default::default()).unwrap();
}

#[test]
fn obj_teapot_and_ply_bunny_load_as_mesh_scenes() {
    let t = load_scene(&data("meshes/utah-teapot/teapot.obj")).unwrap();
    assert_eq!(triangles(&t.desc), 6320);
    assert_eq!(t.desc.integrator.name, "path");
    let b = load_scene(&data("meshes/stanford-bunny/bun_zipper.ply")).unwrap();
    assert_eq!(triangles(&b.desc), 69451);
    assert!(!b.desc.lights.is_empty());
}

#[test]
fn malformed_gltf_and_obj_are_errors_naming_the_file() {
    let dir = std::env::temp_dir().join(format!("glint-import-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let cases: [(&str, &[u8]); 4] = [
        ("bad.gltf", b"{ \"asset\": {\"version\": \"2.0\"}, \"meshes\": [ {\"primitives\": [ {\"attributes\": {\"POSITION\": 7}} ]} ] }"),
        ("garbage.gltf", b"\x00\x01not json at all"),
        ("garbage.glb", b"glTF\x02\x00\x00\x00\xff\xff"),
        ("bad.obj", b"v 1 2\nf 1 2 3\n"),
    ];
    for (name, bytes) in cases {
        let p = dir.join(name);
        std::fs::write(&p, bytes).unwrap();
        let e = load_scene(&p)
            .err()
            .unwrap_or_else(|| panic!("{name} should not load"));
        assert!(e.to_string().contains(name), "{name}: {e}");
    }
}
