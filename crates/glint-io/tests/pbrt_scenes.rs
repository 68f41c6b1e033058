//! Every pbrt-v4 scene under ../shared/data parses without error.

use glint::desc::ShapeGeom;
use glint_io::load_scene;
use std::path::{Path, PathBuf};

const DATA: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../../shared/data");

fn data(rel: &str) -> PathBuf {
    let p = Path::new(DATA).join(rel);
    assert!(
        p.exists(),
        "test data {} is missing (expected the shared data set at {DATA})",
        p.display()
    );
    p
}

fn find_pbrt(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(rd) = std::fs::read_dir(dir) else {
        return;
    };
    for e in rd.flatten() {
        let p = e.path();
        if p.is_dir() {
            find_pbrt(&p, out);
        } else if p.extension().is_some_and(|e| e == "pbrt") {
            out.push(p);
        }
    }
}

fn load(p: &Path) -> glint_io::LoadedScene {
    match load_scene(p) {
        Ok(s) => s,
        Err(e) => panic!("{} failed to parse: {e}", p.display()),
    }
}

#[test]
fn listed_scenes_parse() {
    for rel in [
        "cornell-box/bitterli-cornell-box/pbrt-v4/scene-v4.pbrt",
        "refs/cornell/scene.pbrt",
        "refs/spheres/scene.pbrt",
        "refs/whitted/scene.pbrt",
        "refs/whitted/check_diffuse.pbrt",
        "refs/whitted/check_direct.pbrt",
        "refs/whitted/check_inner.pbrt",
        "refs/whitted/check_specular.pbrt",
        "bench/cornell-256/scene.pbrt",
        "pbrt-v4/bitterli-veach-bidir/scene-v4.pbrt",
        "pbrt-v4/bitterli-veach-mis/scene-v4.pbrt",
        "pbrt-v4/bitterli-volumetric-caustic/scene-v4.pbrt",
        "pbrt-v4/bitterli-water-caustic/scene-v4.pbrt",
        "pbrt-v4/pbrt-v4-scenes-killeroos/killeroo-simple.pbrt",
    ] {
        let s = load(&data(rel));
        assert!(!s.desc.shapes.is_empty(), "{rel}: no shapes");
        for w in &s.warnings {
            eprintln!("{w}");
        }
    }
}

#[test]
fn every_pbrt_file_under_shared_data_parses_except_fragments() {
    let mut files = Vec::new();
    find_pbrt(&data(""), &mut files);
    assert!(
        files.len() >= 14,
        "expected at least 14 .pbrt files, found {}",
        files.len()
    );
    for f in files {
        // Include fragments (geometry only) are parsed through their main file.
        if f.parent().is_some_and(|d| d.ends_with("geometry")) {
            continue;
        }
        load(&f);
    }
}

#[test]
fn cornell_box_content() {
    let s = load(&data(
        "cornell-box/bitterli-cornell-box/pbrt-v4/scene-v4.pbrt",
    ));
    let d = &s.desc;
    assert!(
        d.shapes.iter().any(|s| s.area_light.is_some()),
        "the light is an area light"
    );
    assert!(d
        .shapes
        .iter()
        .all(|s| (s.material as usize) < d.materials.len()));
    assert!(d.materials.iter().any(|m| m.name.is_some()));
    assert!(
        s.warnings.is_empty(),
        "the Cornell box should read cleanly: {:#?}",
        s.warnings
    );
}

#[test]
fn veach_bidir_reads_its_ply_meshes() {
    let s = load(&data("pbrt-v4/bitterli-veach-bidir/scene-v4.pbrt"));
    let meshes = s
        .desc
        .shapes
        .iter()
        .filter(|s| matches!(&s.geom, ShapeGeom::TriangleMesh(m) if !m.uvs.is_empty()))
        .count();
    assert_eq!(s.desc.shapes.len(), 14);
    assert!(meshes >= 12);
    assert_eq!(s.desc.integrator.name, "bdpt");
    assert_eq!(s.desc.integrator.max_depth, 7);
}

#[test]
fn killeroo_loopsubdiv_becomes_subdivided_meshes() {
    let s = load(&data(
        "pbrt-v4/pbrt-v4-scenes-killeroos/killeroo-simple.pbrt",
    ));
    // The sphere light, two ground quads and the two included killeroos, each a
    // "loopsubdiv" control mesh with "levels" 1: four triangles per control triangle.
    assert_eq!(s.desc.shapes.len(), 5);
    assert!(
        !s.warnings.iter().any(|w| w.message.contains("loopsubdiv")),
        "{:#?}",
        s.warnings
    );
    let text = std::fs::read_to_string(data(
        "pbrt-v4/pbrt-v4-scenes-killeroos/geometry/killeroo.pbrt",
    ))
    .unwrap();
    let (_, after) = text.split_once("\"integer indices\"").unwrap();
    let control_indices = after
        .split(']')
        .next()
        .unwrap()
        .split_whitespace()
        .filter(|t| t.parse::<i64>().is_ok())
        .count();
    for shape in &s.desc.shapes[3..] {
        let ShapeGeom::TriangleMesh(m) = &shape.geom else {
            panic!("killeroo is not a triangle mesh: {:?}", shape.loc);
        };
        assert!(shape.loc.file.ends_with("geometry/killeroo.pbrt"));
        assert_eq!(m.indices.len(), 4 * control_indices);
        assert_eq!(m.normals.len(), m.positions.len());
        assert!(m.positions.iter().all(|p| p.is_finite()));
        assert!(m.normals.iter().all(|n| n.is_finite() && n.length() > 0.0));
    }
}
