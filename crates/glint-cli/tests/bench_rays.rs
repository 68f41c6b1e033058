//! `glint bench rays` on a hand-written `.mesh`/`.rays` pair: two triangles (the unit square
//! at z = 2, split along its diagonal) and rays whose hits are known exactly, for every
//! accelerator; and malformed files give errors, never panics.

use std::path::{Path, PathBuf};
use std::process::Command;

/// Little-endian words, written out by hand (not with the reader's own encoder).
enum W {
    U(u32),
    F(f32),
}

fn write(path: &Path, words: &[W]) {
    let mut b = Vec::new();
    for w in words {
        match w {
            W::U(u) => b.extend(u.to_le_bytes()),
            W::F(f) => b.extend(f.to_le_bytes()),
        }
    }
    std::fs::write(path, b).unwrap();
}

fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("glint-bench-rays-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn mesh_words() -> Vec<W> {
    use W::*;
    vec![
        U(4), // vertices
        U(2), // triangles
        F(0.0),
        F(0.0),
        F(2.0),
        F(1.0),
        F(0.0),
        F(2.0),
        F(1.0),
        F(1.0),
        F(2.0),
        F(0.0),
        F(1.0),
        F(2.0),
        U(0),
        U(1),
        U(2),
        U(0),
        U(2),
        U(3),
    ]
}

fn rays_words() -> Vec<W> {
    use W::*;
    vec![
        U(6),
        // origins
        F(0.25),
        F(0.75),
        F(0.0), // up into triangle 1 at t = 2
        F(0.75),
        F(0.25),
        F(0.0), // up into triangle 0, |d| = 2: t = 1
        F(0.5),
        F(0.5),
        F(5.0), // down through the shared diagonal edge: t = 3
        F(2.0),
        F(2.0),
        F(0.0), // beside the square: miss
        F(0.5),
        F(0.5),
        F(0.0), // away from the square: miss
        F(0.2),
        F(0.1),
        F(1.0), // |d| = 0.5: t = 2
        // directions
        F(0.0),
        F(0.0),
        F(1.0),
        F(0.0),
        F(0.0),
        F(2.0),
        F(0.0),
        F(0.0),
        F(-1.0),
        F(0.0),
        F(0.0),
        F(1.0),
        F(0.0),
        F(0.0),
        F(-1.0),
        F(0.0),
        F(0.0),
        F(0.5),
    ]
}

fn glint(args: &[&str]) -> (bool, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_glint"))
        .args(args)
        .output()
        .unwrap();
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stdout).to_string() + &String::from_utf8_lossy(&out.stderr),
    )
}

#[test]
fn exact_hits_for_every_accelerator() {
    let d = dir("ok");
    let (m, r) = (d.join("quad.mesh"), d.join("quad.rays"));
    write(&m, &mesh_words());
    write(&r, &rays_words());
    for accel in ["bvh", "bvh-copies", "bvh-shared", "bvh2", "linear"] {
        for kernel in ["auto", "scalar"] {
            let (ok, out) = glint(&[
                "bench",
                "rays",
                "--mesh",
                m.to_str().unwrap(),
                "--rays",
                r.to_str().unwrap(),
                "--accel",
                accel,
                "--kernel",
                kernel,
                "--repeat",
                "3",
                "--threads",
                "1",
            ]);
            assert!(ok, "{accel}: {out}");
            // 4 hits at t = 2, 1, 3, 2 (exact in f32): the sum is exactly 8.
            assert!(
                out.contains(" n=6 hits=4 t_sum=8.000000e0 "),
                "{accel}/{kernel}: {out}"
            );
            // The fastest of the passes is at least their median.
            let field = |key: &str| -> f64 {
                let at = out.find(key).unwrap_or_else(|| panic!("no {key} in {out}"));
                out[at + key.len()..]
                    .split_whitespace()
                    .next()
                    .and_then(|v| v.parse().ok())
                    .unwrap_or_else(|| panic!("bad {key} in {out}"))
            };
            assert!(
                field(" max_mrays_s=") >= field(" mrays_per_s="),
                "{accel}/{kernel}: {out}"
            );
        }
    }
}

#[test]
fn malformed_files_are_errors() {
    let d = dir("bad");
    let (m, r) = (d.join("quad.mesh"), d.join("quad.rays"));
    write(&m, &mesh_words());
    write(&r, &rays_words());
    let full = std::fs::read(&r).unwrap();
    let cut = d.join("cut.rays");
    std::fs::write(&cut, &full[..full.len() - 5]).unwrap();
    let (ok, out) = glint(&[
        "bench",
        "rays",
        "--mesh",
        m.to_str().unwrap(),
        "--rays",
        cut.to_str().unwrap(),
    ]);
    assert!(!ok);
    assert!(
        out.contains(
            "cut.rays: truncated: 6 rays (24 bytes each) need 148 bytes, the file has 143"
        ),
        "{out}"
    );
    assert!(!out.contains("panicked"), "{out}");

    let mesh = std::fs::read(&m).unwrap();
    let cut = d.join("cut.mesh");
    std::fs::write(&cut, &mesh[..30]).unwrap();
    let (ok, out) = glint(&[
        "bench",
        "rays",
        "--mesh",
        cut.to_str().unwrap(),
        "--rays",
        r.to_str().unwrap(),
    ]);
    assert!(!ok);
    assert!(out.contains("cut.mesh: truncated"), "{out}");

    // Index out of range (vertex 7 of 4).
    let mut w = mesh_words();
    w[2 + 12 + 4] = W::U(7);
    let bad = d.join("bad.mesh");
    write(&bad, &w);
    let (ok, out) = glint(&[
        "bench",
        "rays",
        "--mesh",
        bad.to_str().unwrap(),
        "--rays",
        r.to_str().unwrap(),
    ]);
    assert!(!ok);
    assert!(
        out.contains("triangle 1 has vertex index 7, out of range"),
        "{out}"
    );
    assert!(!out.contains("panicked"), "{out}");
}

#[test]
fn generated_rays_for_a_ply_mesh() {
    // The bunny with generated coherent and incoherent rays: every incoherent ray starts on the
    // bounding sphere and aims into the box, so some must hit; the camera frames the mesh.
    let bunny = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../../shared/data/meshes/stanford-bunny"
    );
    let ply = std::fs::read_dir(bunny)
        .unwrap()
        .map(|e| e.unwrap().path())
        .find(|p| p.extension().is_some_and(|e| e == "ply"))
        .expect("a .ply in the bunny folder");
    let (ok, out) = glint(&[
        "bench",
        "rays",
        "--mesh",
        ply.to_str().unwrap(),
        "--count",
        "4096",
        "--repeat",
        "1",
    ]);
    assert!(ok, "{out}");
    for kind in ["rays=coherent", "rays=incoherent"] {
        let line = out.lines().find(|l| l.contains(kind)).expect(kind);
        let hits: u64 = line
            .split(" hits=")
            .nth(1)
            .unwrap()
            .split(' ')
            .next()
            .unwrap()
            .parse()
            .unwrap();
        assert!(hits > 100 && hits < 4096, "{line}");
    }
}
