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

/// The benchmarks' raw `.mesh` files load as bare mesh scenes (so `glint info` reports their
/// memory), with the positions and indices as written; a truncated one or an index out of
/// range is an error naming the file and what was expected.
#[test]
fn raw_benchmark_meshes_load_as_mesh_scenes_and_bad_ones_are_errors() {
    use glint::glam::Vec3;
    use glint_io::rawmesh::{encode_mesh, RawMesh};
    let dir = std::env::temp_dir().join(format!("glint-rawmesh-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let quad = RawMesh {
        positions: vec![Vec3::ZERO, Vec3::X, Vec3::new(1.0, 1.0, 0.0), Vec3::Y],
        indices: vec![0, 1, 2, 0, 2, 3],
    };
    let bytes = encode_mesh(&quad);
    let good = dir.join("quad.mesh");
    std::fs::write(&good, &bytes).unwrap();
    let l = load_scene(&good).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(triangles(&l.desc), 2);
    match &l.desc.shapes[0].geom {
        ShapeGeom::TriangleMesh(m) => {
            assert_eq!(m.positions, quad.positions);
            assert_eq!(m.indices, quad.indices);
        }
        other => panic!("not a mesh: {other:?}"),
    }
    assert!(!l.desc.lights.is_empty(), "a bare mesh gets default lights");
    let mut out_of_range = bytes.clone();
    let n = out_of_range.len();
    out_of_range[n - 4..].copy_from_slice(&9u32.to_le_bytes());
    for (name, b, expected) in [
        (
            "short.mesh",
            &bytes[..bytes.len() - 3],
            "triangles (12 bytes each)",
        ),
        ("index.mesh", &out_of_range[..], "out of range"),
    ] {
        let p = dir.join(name);
        std::fs::write(&p, b).unwrap();
        let e = load_scene(&p)
            .err()
            .unwrap_or_else(|| panic!("{name} should not load"))
            .to_string();
        assert!(e.contains(name) && e.contains(expected), "{name}: {e}");
    }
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

/// A glTF mesh drawn by three nodes becomes one object with three instances (glTF's own way
/// of sharing geometry), and the default camera frames all three.
#[test]
fn gltf_mesh_shared_by_nodes_is_instanced() {
    // One triangle: 3 positions (f32 × 9) and indices (u16 × 3, padded to 4 bytes).
    let mut buf = Vec::new();
    for v in [0.0f32, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0] {
        buf.extend_from_slice(&v.to_le_bytes());
    }
    for i in [0u16, 1, 2, 0] {
        buf.extend_from_slice(&i.to_le_bytes());
    }
    let json = format!(
        r#"{{"asset":{{"version":"2.0"}},"scene":0,"scenes":[{{"nodes":[0,1,2]}}],
"nodes":[{{"mesh":0}},{{"mesh":0,"translation":[10,0,0]}},{{"mesh":0,"translation":[0,-20,0]}}],
"meshes":[{{"primitives":[{{"attributes":{{"POSITION":0}},"indices":1}}]}}],
"accessors":[{{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3","min":[0,0,0],"max":[1,1,0]}},
 {{"bufferView":1,"componentType":5123,"count":3,"type":"SCALAR"}}],
"bufferViews":[{{"buffer":0,"byteOffset":0,"byteLength":36}},{{"buffer":0,"byteOffset":36,"byteLength":6}}],
"buffers":[{{"byteLength":{},"uri":"shared.bin"}}]}}"#,
        buf.len()
    );
    let dir = std::env::temp_dir().join(format!("glint-gltf-inst-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("shared.gltf");
    std::fs::write(dir.join("shared.bin"), &buf).unwrap();
    std::fs::write(&path, json).unwrap();
    let s = load_scene(&path).unwrap_or_else(|e| panic!("{e}"));
    assert!(s.desc.shapes.is_empty());
    assert_eq!(s.desc.objects.len(), 1);
    assert_eq!(s.desc.instances.len(), 3);
    let b = glint_io::defaults::scene_bounds(&s.desc);
    assert!(b.min.y <= -20.0 + 1e-4 && b.max.x >= 11.0 - 1e-4, "{b:?}");
    let (scene, _) = glint::scene::Scene::build(&s.desc, &Default::default()).unwrap();
    // A ray down onto each copy's interior hits it.
    for (x, y) in [(0.25f32, 0.25f32), (10.25, 0.25), (0.25, -19.75)] {
        let ray = glint::geometry::Ray::new(
            glint::glam::Vec3::new(x, y, 5.0),
            glint::glam::Vec3::new(0.0, 0.0, -1.0),
        );
        let hit = scene.intersect(&ray, f32::INFINITY, None);
        assert!(hit.is_some_and(|h| (h.t - 5.0).abs() < 1e-4), "({x}, {y})");
    }
    std::fs::remove_dir_all(&dir).ok();
}
