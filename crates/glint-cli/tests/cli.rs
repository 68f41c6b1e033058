//! The `glint` binary on good and bad input: clear errors with locations and a non-zero exit,
//! never a panic.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn glint(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_glint"))
        .args(args)
        .output()
        .expect("run glint")
}

fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("glint-cli-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn assert_clean_failure(o: &Output, must_contain: &[&str]) {
    let e = stderr(o);
    assert!(
        !o.status.success(),
        "expected failure, got success; stderr: {e}"
    );
    assert!(!e.contains("panicked"), "panic: {e}");
    assert_ne!(o.status.code(), Some(101), "exit code 101 is a panic: {e}");
    for m in must_contain {
        assert!(e.contains(m), "stderr should contain {m:?}: {e}");
    }
}

const GOOD: &str = r#"LookAt 0 0 -3  0 0 0  0 1 0
Camera "perspective" "float fov" [40]
Film "rgb" "integer xresolution" [8] "integer yresolution" [6]
Sampler "independent" "integer pixelsamples" [2]
Integrator "whitted"
WorldBegin
LightSource "point" "rgb I" [5 5 5] "point3 from" [0 2 -2]
Material "diffuse"
Shape "sphere"
"#;

fn write(dir: &Path, name: &str, text: &[u8]) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
fn renders_every_output_format() {
    let d = temp_dir("formats");
    let scene = write(&d, "good.pbrt", GOOD.as_bytes());
    for ext in ["png", "exr", "pfm"] {
        let out = d.join(format!("out.{ext}"));
        let o = glint(&[
            "render",
            scene.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
            "--quiet",
        ]);
        assert!(o.status.success(), "{ext}: {}", stderr(&o));
        assert!(std::fs::metadata(&out).unwrap().len() > 0);
    }
    // No temporary files are left behind by the atomic writes.
    let leftovers: Vec<_> = std::fs::read_dir(&d)
        .unwrap()
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.contains("tmp"))
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");
}

#[test]
fn syntax_error_names_file_line_and_column() {
    let d = temp_dir("syntax");
    let bad = GOOD.replace("\"float fov\" [40]", "\"float fov\" [40");
    let scene = write(&d, "bad.pbrt", bad.as_bytes());
    let o = glint(&[
        "render",
        scene.to_str().unwrap(),
        "-o",
        d.join("x.png").to_str().unwrap(),
        "--quiet",
    ]);
    assert_clean_failure(&o, &["bad.pbrt:"]);
    // The location is line:col, numbers after the file name.
    let e = stderr(&o);
    let after = e.split("bad.pbrt:").nth(1).unwrap();
    let mut parts = after.split(':');
    assert!(parts.next().unwrap().trim().parse::<u32>().is_ok(), "{e}");
    assert!(parts.next().unwrap().trim().parse::<u32>().is_ok(), "{e}");
}

#[test]
fn missing_include_is_a_located_error_naming_the_file() {
    let d = temp_dir("include");
    let text = GOOD.replace(
        "WorldBegin\n",
        "WorldBegin\nInclude \"nowhere/missing.pbrt\"\n",
    );
    let scene = write(&d, "inc.pbrt", text.as_bytes());
    let o = glint(&[
        "render",
        scene.to_str().unwrap(),
        "-o",
        d.join("x.png").to_str().unwrap(),
        "--quiet",
    ]);
    assert_clean_failure(&o, &["inc.pbrt:7:", "missing.pbrt"]);
}

#[test]
fn bad_ply_is_an_error_not_a_panic() {
    let d = temp_dir("ply");
    let mut ply = b"ply\nformat binary_little_endian 1.0\nelement vertex 1000\nproperty float x\nproperty float y\nproperty float z\nelement face 10\nproperty list uchar int vertex_indices\nend_header\n".to_vec();
    ply.extend_from_slice(&[7u8; 37]); // truncated body
    write(&d, "broken.ply", &ply);
    let text = GOOD.replace(
        "Shape \"sphere\"",
        "Shape \"plymesh\" \"string filename\" \"broken.ply\"",
    );
    let scene = write(&d, "ply.pbrt", text.as_bytes());
    let o = glint(&[
        "render",
        scene.to_str().unwrap(),
        "-o",
        d.join("x.png").to_str().unwrap(),
        "--quiet",
    ]);
    assert_clean_failure(&o, &["broken.ply"]);
}

#[test]
fn missing_scene_bad_extension_and_bad_integrator_fail_cleanly() {
    let d = temp_dir("misc");
    let o = glint(&["render", d.join("nope.pbrt").to_str().unwrap(), "--quiet"]);
    assert_clean_failure(&o, &["nope.pbrt"]);
    let scene = write(&d, "good.pbrt", GOOD.as_bytes());
    let o = glint(&[
        "render",
        scene.to_str().unwrap(),
        "-o",
        d.join("x.jpg").to_str().unwrap(),
        "--quiet",
    ]);
    assert_clean_failure(&o, &[".exr, .png or .pfm"]);
    let o = glint(&[
        "render",
        scene.to_str().unwrap(),
        "-o",
        d.join("x.png").to_str().unwrap(),
        "--integrator",
        "magic",
    ]);
    assert_clean_failure(&o, &["unknown integrator \"magic\""]);
}

#[test]
fn random_garbage_never_panics() {
    let d = temp_dir("garbage");
    let mut state = 0x2545F4914F6CDD1Du64;
    for i in 0..12 {
        let mut bytes = GOOD.as_bytes().to_vec();
        for _ in 0..6 {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            let pos = (state % bytes.len() as u64) as usize;
            bytes[pos] = (state >> 32) as u8;
        }
        let scene = write(&d, &format!("g{i}.pbrt"), &bytes);
        let o = glint(&[
            "render",
            scene.to_str().unwrap(),
            "-o",
            d.join("x.png").to_str().unwrap(),
            "--quiet",
        ]);
        let e = stderr(&o);
        assert!(
            !e.contains("panicked") && o.status.code() != Some(101),
            "input {i} panicked: {e}"
        );
    }
}

#[test]
fn info_reports_bvh_and_memory() {
    let o = glint(&[
        "info",
        concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenes/cornell-box.pbrt"),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let s = String::from_utf8_lossy(&o.stdout);
    assert!(
        s.contains("accel:") && s.contains("nodes") && s.contains("depth"),
        "{s}"
    );
    assert!(s.contains("bytes per triangle"), "{s}");
}

#[test]
fn help_lists_the_render_flags() {
    let o = glint(&["render", "--help"]);
    assert!(o.status.success());
    let s = String::from_utf8_lossy(&o.stdout);
    for flag in [
        "--spp",
        "--integrator",
        "--threads",
        "--seed",
        "--accel",
        "--stats",
        "--output",
    ] {
        assert!(s.contains(flag), "{flag} missing from help: {s}");
    }
}

fn per_ray(stderr: &str, what: &str) -> f64 {
    // "... per ray: 34.6 nodes visited, 3.0 primitives tested"
    let line = stderr
        .lines()
        .find(|l| l.contains("per ray:"))
        .unwrap_or_else(|| panic!("no stats in {stderr}"));
    let tail = line.split("per ray:").nth(1).unwrap();
    let part = tail.split(',').find(|p| p.contains(what)).unwrap();
    part.split_whitespace().next().unwrap().parse().unwrap()
}

#[test]
fn stats_show_bvh_cost_is_logarithmic_and_linear_scan_is_not() {
    let d = temp_dir("stats");
    let bunny = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../../shared/data/meshes/stanford-bunny/bun_zipper.ply"
    );
    assert!(Path::new(bunny).exists(), "missing test mesh {bunny}");
    let text = format!(
        r#"LookAt -0.02 0.11 0.35  -0.02 0.11 0  0 1 0
Camera "perspective" "float fov" [30]
Film "rgb" "integer xresolution" [16] "integer yresolution" [16]
Sampler "independent" "integer pixelsamples" [1]
Integrator "raycast"
WorldBegin
Shape "plymesh" "string filename" "{bunny}"
"#
    );
    let scene = write(&d, "bunny.pbrt", text.as_bytes());
    let run = |accel: &str| {
        let o = glint(&[
            "render",
            scene.to_str().unwrap(),
            "-o",
            d.join("b.exr").to_str().unwrap(),
            "--quiet",
            "--stats",
            "--accel",
            accel,
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
        stderr(&o)
    };
    let bvh = per_ray(&run("bvh"), "primitives tested");
    let linear = per_ray(&run("none"), "primitives tested");
    // 69,451 triangles: the linear scan tests every one of them for every ray.
    assert!(
        (linear - 69451.0).abs() < 1.0,
        "linear scan tested {linear} per ray"
    );
    assert!(bvh < 50.0, "BVH tested {bvh} triangles per ray");
}
