//! PLY reading: the Stanford meshes, the Bitterli scenes' binary meshes, broken files.

use glint_io::ply::read_ply;
use std::path::{Path, PathBuf};

const DATA: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../../shared/data");

fn data(rel: &str) -> PathBuf {
    let p = Path::new(DATA).join(rel);
    assert!(p.exists(), "test data {} is missing", p.display());
    p
}

fn tmp(name: &str, bytes: &[u8]) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("glint-ply-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(name);
    std::fs::write(&p, bytes).unwrap();
    p
}

#[test]
fn stanford_bunny() {
    let m = read_ply(&data("meshes/stanford-bunny/bun_zipper.ply")).unwrap();
    assert_eq!(m.positions.len(), 35_947);
    assert_eq!(m.indices.len(), 69_451 * 3);
    assert!(m.normals.is_empty() && m.uvs.is_empty());
    assert!(m.indices.iter().all(|&i| (i as usize) < m.positions.len()));
}

#[test]
fn stanford_dragon_with_normals() {
    let m = read_ply(&data("meshes/stanford-dragon/dragon_vrip_res3.ply")).unwrap();
    assert_eq!(m.positions.len(), 22_998);
    assert_eq!(m.indices.len(), 47_794 * 3);
    assert_eq!(m.normals.len(), 22_998);
}

#[test]
fn binary_little_endian_with_uvs() {
    let m = read_ply(&data("pbrt-v4/bitterli-veach-bidir/models/Mesh000.ply")).unwrap();
    assert_eq!(m.positions.len(), 24);
    assert_eq!(m.uvs.len(), 24);
    assert_eq!(m.indices.len(), 12 * 3);
}

fn ascii_header(nv: usize, nf: usize, extra: &str) -> String {
    format!(
        "ply\nformat ascii 1.0\nelement vertex {nv}\nproperty float x\nproperty float y\nproperty float z\n{extra}element face {nf}\nproperty list uchar int vertex_indices\nend_header\n"
    )
}

#[test]
fn quads_and_polygons_are_split_like_pbrt() {
    let src = ascii_header(5, 2, "property float s\nproperty float t\n")
        + "0 0 0 0 0\n1 0 0 1 0\n1 1 0 1 1\n0 1 0 0 1\n0.5 2 0 0.5 2\n4 0 1 2 3\n5 0 1 2 4 3\n";
    let m = read_ply(&tmp("quad.ply", src.as_bytes())).unwrap();
    // pbrt-v4 `ConvertToOnlyTriangles`: the file's triangles (here the fanned pentagon)
    // first, then each quad's two triangles.
    assert_eq!(m.indices, vec![0, 1, 2, 0, 2, 4, 0, 4, 3, 0, 1, 2, 0, 2, 3]);
    assert_eq!(m.uvs.len(), 5);
}

#[test]
fn binary_big_endian() {
    let mut b = b"ply\nformat binary_big_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar uint vertex_index\nend_header\n".to_vec();
    for v in [0.0f32, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0] {
        b.extend_from_slice(&v.to_be_bytes());
    }
    b.push(3);
    for i in [0u32, 1, 2] {
        b.extend_from_slice(&i.to_be_bytes());
    }
    let m = read_ply(&tmp("be.ply", &b)).unwrap();
    assert_eq!(m.positions[1], glam::Vec3::X);
    assert_eq!(m.indices, vec![0, 1, 2]);
}

#[test]
fn broken_files_are_errors_naming_the_file() {
    let cases: Vec<(&str, Vec<u8>)> = vec![
        ("garbage.ply", b"this is not a ply file at all\n\x00\xff".to_vec()),
        ("empty.ply", Vec::new()),
        (
            "truncated.ply",
            (ascii_header(3, 1, "") + "0 0 0\n1 0 0\n").into_bytes(),
        ),
        (
            "range.ply",
            (ascii_header(3, 1, "") + "0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n").into_bytes(),
        ),
        (
            "nan.ply",
            (ascii_header(3, 1, "") + "0 0 0\nnan 0 0\n0 1 0\n3 0 1 2\n").into_bytes(),
        ),
        (
            "noxyz.ply",
            b"ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nend_header\n0\n".to_vec(),
        ),
        (
            "hugecount.ply",
            b"ply\nformat binary_little_endian 1.0\nelement vertex 4000000000\nproperty float x\nproperty float y\nproperty float z\nend_header\n\x00\x00".to_vec(),
        ),
    ];
    for (name, bytes) in cases {
        let p = tmp(name, &bytes);
        let r = std::panic::catch_unwind(|| read_ply(&p));
        let Ok(r) = r else {
            panic!("{name}: read_ply panicked")
        };
        match r {
            Ok(m) => panic!(
                "{name}: expected an error, got {} vertices",
                m.positions.len()
            ),
            Err(e) => {
                let s = e.to_string();
                assert!(s.contains(name), "{name}: error should name the file: {s}");
            }
        }
    }
    let bunny = std::fs::read(data("meshes/stanford-bunny/bun_zipper.ply")).unwrap();
    for cut in [100, 400, bunny.len() / 2, bunny.len() - 10] {
        let p = tmp("cut.ply", &bunny[..cut]);
        assert!(read_ply(&p).is_err(), "bunny cut at {cut} should fail");
    }
    assert!(read_ply(Path::new("/nonexistent/x.ply"))
        .unwrap_err()
        .to_string()
        .contains("/nonexistent/x.ply"));
}
