//! PLY quads become bilinear patches (pbrt-v4 vertex order), `.ply.gz` files are read, and
//! `displacement` turns quads back into triangles with a warning.

mod common;

use glint::desc::ShapeGeom;
use glint_io::ply::{read_ply, read_ply_mesh};
use std::io::Write;
use std::path::PathBuf;

use common::QUAD_AND_TRIANGLE_PLY as PLY;

fn temp(name: &str, bytes: &[u8]) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("glint-ply-quads-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(name);
    std::fs::write(&p, bytes).unwrap();
    p
}

fn gzip(bytes: &[u8]) -> Vec<u8> {
    let mut e = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::default());
    e.write_all(bytes).unwrap();
    e.finish().unwrap()
}

#[test]
fn quads_are_kept_as_patches_in_pbrt_order() {
    for (name, bytes) in [
        ("q.ply", PLY.as_bytes().to_vec()),
        ("q.ply.gz", gzip(PLY.as_bytes())),
    ] {
        let m = read_ply_mesh(&temp(name, &bytes)).unwrap();
        assert_eq!(m.positions.len(), 5, "{name}");
        // Quad v0 v1 v2 v3 → p00 = v0, p10 = v1, p01 = v3, p11 = v2.
        assert_eq!(m.quad_indices, vec![0, 1, 3, 2], "{name}");
        assert_eq!(m.tri_indices, vec![1, 4, 2], "{name}");
        // Split into triangles: (v0 v1 v2), (v0 v2 v3), as pbrt-v4.
        let t = read_ply(&temp(name, &bytes)).unwrap();
        assert_eq!(t.indices, vec![1, 4, 2, 0, 1, 2, 0, 2, 3], "{name}");
    }
    // A broken gzip stream is an error naming the file.
    let mut bad = gzip(PLY.as_bytes());
    bad.truncate(bad.len() / 2);
    let e = read_ply_mesh(&temp("bad.ply.gz", &bad))
        .unwrap_err()
        .to_string();
    assert!(e.contains("bad.ply.gz"), "{e}");
}

#[test]
fn plymesh_shape_makes_triangles_and_patches() {
    let p = temp("scene.ply", PLY.as_bytes());
    let dir = p.parent().unwrap();
    let s = glint_io::parse_pbrt_str(
        "WorldBegin\nShape \"plymesh\" \"string filename\" \"scene.ply\"\n",
        "t.pbrt",
        dir,
    )
    .unwrap();
    assert_eq!(s.desc.shapes.len(), 2);
    assert!(matches!(&s.desc.shapes[0].geom, ShapeGeom::TriangleMesh(m) if m.indices == [1, 4, 2]));
    assert!(
        matches!(&s.desc.shapes[1].geom, ShapeGeom::BilinearMesh(m) if m.indices == [0, 1, 3, 2])
    );
    // With displacement (unsupported, warned) pbrt-v4 needs triangles only.
    let s = glint_io::parse_pbrt_str(
        "WorldBegin\nShape \"plymesh\" \"string filename\" \"scene.ply\" \"texture displacement\" \"d\"\n",
        "t.pbrt",
        dir,
    )
    .unwrap();
    assert_eq!(s.desc.shapes.len(), 1);
    assert!(matches!(&s.desc.shapes[0].geom, ShapeGeom::TriangleMesh(m) if m.indices.len() == 9));
    assert!(s
        .warnings
        .iter()
        .any(|w| w.message.contains("displacement")));
    // The two shapes render: the patch and the triangle together cover [0,2]×[0,1].
    let scene = glint::scene::Scene::build(
        &glint_io::parse_pbrt_str(
            "WorldBegin\nShape \"plymesh\" \"string filename\" \"scene.ply\"\n",
            "t.pbrt",
            dir,
        )
        .unwrap()
        .desc,
        &Default::default(),
    )
    .unwrap()
    .0;
    for (x, y, hit) in [
        (0.5, 0.5, true),
        (1.2, 0.3, true),
        (1.8, 0.9, false),
        (-0.1, 0.5, false),
    ] {
        let r = glint::geometry::Ray::new(glam::Vec3::new(x, y, 1.0), -glam::Vec3::Z);
        assert_eq!(
            scene.intersect(&r, f32::INFINITY, None).is_some(),
            hit,
            "({x}, {y})"
        );
    }
}
