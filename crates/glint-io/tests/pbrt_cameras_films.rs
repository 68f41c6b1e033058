//! pbrt-v4 cameras and film parameters: spherical mappings, realistic as a located warning,
//! gbuffer film, the sensor imaging ratio, loopsubdiv parameters.

use glint::desc::*;
use glint_io::{parse_pbrt_str, LoadedScene};
use std::path::Path;

fn parse(src: &str) -> LoadedScene {
    match parse_pbrt_str(src, "t.pbrt", Path::new(".")) {
        Ok(s) => s,
        Err(e) => panic!("unexpected error: {e}"),
    }
}

fn has_warning(s: &LoadedScene, at: &str, contains: &str) -> bool {
    s.warnings.iter().any(|w| {
        let t = w.to_string();
        t.starts_with(&format!("t.pbrt:{at}: warning: ")) && t.contains(contains)
    })
}

#[test]
fn spherical_camera_mappings() {
    let s = parse("Camera \"spherical\"\nWorldBegin\n");
    assert_eq!(
        s.desc.camera.kind,
        CameraKind::Spherical {
            mapping: SphericalMapping::EqualArea
        }
    );
    let s = parse("Camera \"spherical\" \"string mapping\" \"equirectangular\"\nWorldBegin\n");
    assert_eq!(
        s.desc.camera.kind,
        CameraKind::Spherical {
            mapping: SphericalMapping::EquiRectangular
        }
    );
    assert!(s.warnings.is_empty(), "{:?}", s.warnings);
    let e = parse_pbrt_str(
        "Camera \"spherical\"\n  \"string mapping\" \"cube\"\nWorldBegin\n",
        "t.pbrt",
        Path::new("."),
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.starts_with("t.pbrt:2:3: error:") && e.contains("cube"),
        "{e}"
    );
}

#[test]
fn realistic_camera_is_a_located_warning_and_renders_as_perspective() {
    let s = parse(
        "Film \"rgb\"\n  Camera \"realistic\" \"string lensfile\" \"wide.dat\" \"float aperturediameter\" 2\nWorldBegin\n",
    );
    assert!(has_warning(&s, "2:3", "realistic"), "{:?}", s.warnings);
    assert_eq!(s.desc.camera.kind, CameraKind::Perspective { fov: 90.0 });
}

#[test]
fn gbuffer_film_is_rgb_with_a_warning() {
    let s = parse("Film \"gbuffer\" \"integer xresolution\" 20 \"string coordinatesystem\" \"world\"\nWorldBegin\n");
    assert!(has_warning(&s, "1:1", "extra channels"), "{:?}", s.warnings);
    assert_eq!(s.desc.film.x_resolution, 20);
}

#[test]
fn imaging_ratio_is_exposure_time_times_iso_over_100() {
    // Defaults: shutter [0, 1], ISO 100: ratio 1 (pbrt-v4's pass-through).
    let s = parse("WorldBegin\n");
    assert_eq!(s.desc.film.imaging_ratio, 1.0);
    let s = parse(
        "Film \"rgb\" \"float iso\" 400\nCamera \"perspective\" \"float shutteropen\" 0.25 \"float shutterclose\" 0.75\nWorldBegin\n",
    );
    assert!((s.desc.film.imaging_ratio - 0.5 * 4.0).abs() < 1e-6);
    // "diagonal" only matters to the realistic camera: accepted silently.
    let s = parse("Film \"rgb\" \"float diagonal\" 50\nWorldBegin\n");
    assert!(s.warnings.is_empty(), "{:?}", s.warnings);
    let s = parse("Film \"rgb\"\n \"string sensor\" \"canon_eos_100d\" \"float whitebalance\" 3000\nWorldBegin\n");
    assert!(has_warning(&s, "2:2", "canon_eos_100d"), "{:?}", s.warnings);
    assert!(!s
        .warnings
        .iter()
        .any(|w| w.message.contains("whitebalance")));
    // 3000 K light is reddish: its white balance boosts blue over red.
    let m = s.desc.film.white_balance.expect("white balance matrix");
    assert!(m[2][0] + m[2][1] + m[2][2] > m[0][0] + m[0][1] + m[0][2]);
    assert!(parse("WorldBegin\n").desc.film.white_balance.is_none());
    let e = parse_pbrt_str(
        "Camera \"perspective\" \"float shutteropen\" 1 \"float shutterclose\" 1\nWorldBegin\n",
        "t.pbrt",
        Path::new("."),
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.starts_with("t.pbrt:1:1: error:") && e.contains("shutter"),
        "{e}"
    );
}

#[test]
fn loopsubdiv_parameters() {
    let tet = "\"point3 P\" [1 1 1  1 -1 -1  -1 1 -1  -1 -1 1] \"integer indices\" [0 1 2 0 3 1 0 2 3 1 3 2]";
    // "levels" defaults to 3: 4 · 4³ triangles.
    let s = parse(&format!("WorldBegin\nShape \"loopsubdiv\" {tet}\n"));
    let ShapeGeom::TriangleMesh(m) = &s.desc.shapes[0].geom else {
        panic!()
    };
    assert_eq!(m.indices.len() / 3, 4 * 64);
    assert_eq!(m.normals.len(), m.positions.len());
    let s = parse(&format!(
        "WorldBegin\nShape \"loopsubdiv\" \"integer levels\" 0 \"string scheme\" \"loop\" {tet}\n"
    ));
    let ShapeGeom::TriangleMesh(m) = &s.desc.shapes[0].geom else {
        panic!()
    };
    assert_eq!(m.indices.len() / 3, 4);
    // Errors name the parameter.
    for (src, want) in [
        ("Shape \"loopsubdiv\" \"integer indices\" [0 1 2]", "P"),
        (
            "Shape \"loopsubdiv\" \"point3 P\" [0 0 0 1 0 0 0 1 0]",
            "indices",
        ),
        (
            "Shape \"loopsubdiv\" \"point3 P\" [0 0 0 1 0 0 0 1 0] \"integer indices\" [0 1 5]",
            "out of range",
        ),
    ] {
        let e = parse_pbrt_str(&format!("WorldBegin\n{src}\n"), "t.pbrt", Path::new("."))
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("t.pbrt:2:") && e.contains(want), "{e}");
    }
    // A control mesh the subdivision cannot handle is kept, with a located warning.
    let s = parse(
        "WorldBegin\nShape \"loopsubdiv\" \"point3 P\" [0 0 0 1 0 0 0 1 0 0 0 1] \"integer indices\" [0 1 2 0 1 3]\n",
    );
    assert!(has_warning(&s, "2:1", "control mesh"), "{:?}", s.warnings);
    let ShapeGeom::TriangleMesh(m) = &s.desc.shapes[0].geom else {
        panic!()
    };
    assert_eq!(m.indices.len(), 6);
}

#[test]
fn curve_is_a_located_warning() {
    let s = parse(
        "WorldBegin\nShape \"sphere\"\n  Shape \"curve\" \"point3 P\" [0 0 0 1 0 0 2 0 0 3 0 0] \"float width\" 0.1\n",
    );
    assert!(has_warning(&s, "3:3", "curve"), "{:?}", s.warnings);
    assert_eq!(s.desc.shapes.len(), 1);
}

#[test]
fn bilinearmesh_parameters_and_warnings() {
    let s = parse(
        "WorldBegin\nShape \"bilinearmesh\" \"point3 P\" [0 0 0 1 0 0 0 1 0 1 1 0]\n  \"string emissionfilename\" \"e.exr\"\n",
    );
    let ShapeGeom::BilinearMesh(m) = &s.desc.shapes[0].geom else {
        panic!()
    };
    assert_eq!(m.indices, vec![0, 1, 2, 3], "four vertices need no indices");
    assert!(
        has_warning(&s, "3:3", "emissionfilename"),
        "{:?}",
        s.warnings
    );
    for (src, want) in [
        ("\"point3 P\" [0 0 0 1 0 0 0 1 0 1 1 0 2 2 2]", "indices"),
        (
            "\"point3 P\" [0 0 0 1 0 0 0 1 0 1 1 0] \"integer indices\" [0 1 2]",
            "multiple of 4",
        ),
        (
            "\"point3 P\" [0 0 0 1 0 0 0 1 0 1 1 0] \"integer indices\" [0 1 2 4]",
            "out of range",
        ),
        (
            "\"point3 P\" [0 0 0 1 0 0 0 1 0 1 1 0] \"point2 uv\" [0 0 1 1]",
            "uv",
        ),
        ("\"integer indices\" [0 1 2 3]", "P"),
    ] {
        let e = parse_pbrt_str(
            &format!("WorldBegin\nShape \"bilinearmesh\" {src}\n"),
            "t.pbrt",
            Path::new("."),
        )
        .unwrap_err()
        .to_string();
        assert!(e.starts_with("t.pbrt:2:") && e.contains(want), "{e}");
    }
}
