//! Broken pbrt input gives errors that name file:line:col.

use glint_io::{parse_pbrt_str, SceneError};
use std::path::Path;

fn err(src: &str) -> String {
    match parse_pbrt_str(src, "t.pbrt", Path::new("/nonexistent-dir")) {
        Ok(_) => panic!("expected an error for:\n{src}"),
        Err(e) => e.to_string(),
    }
}

fn assert_err_at(src: &str, at: &str, contains: &str) {
    let e = err(src);
    assert!(
        e.starts_with(&format!("t.pbrt:{at}: error: ")),
        "error should be at t.pbrt:{at}, got: {e}"
    );
    assert!(
        e.contains(contains),
        "error should mention {contains:?}, got: {e}"
    );
}

const WORLD: &str = "WorldBegin\n";

#[test]
fn missing_closing_bracket_points_at_the_next_directive() {
    // The value list runs into `Film` on line 2, column 1.
    assert_err_at(
        "Camera \"perspective\" \"float fov\" [ 45\nFilm \"rgb\"\n",
        "2:1",
        "expected a number",
    );
}

#[test]
fn missing_closing_bracket_at_end_of_file() {
    let e = err("Camera \"perspective\" \"float fov\" [ 45\n");
    assert!(e.starts_with("t.pbrt:2:1: error: "), "{e}");
    assert!(e.contains("expected ']' to close the '[' at 1:34"), "{e}");
}

#[test]
fn unterminated_string() {
    assert_err_at(
        "WorldBegin\n  Shape \"sphere\n",
        "2:9",
        "unterminated string",
    );
}

#[test]
fn bad_number() {
    assert_err_at(
        "Translate 1 2x 3\n",
        "1:13",
        "expected a number, found '2x'",
    );
    assert_err_at(
        "WorldBegin\nShape \"sphere\" \"float radius\" [ 1.2.3 ]\n",
        "2:33",
        "expected a number",
    );
}

#[test]
fn integer_parameter_rejects_floats() {
    assert_err_at(
        "Film \"rgb\" \"integer xresolution\" [ 12.5 ]\n",
        "1:36",
        "expected an integer",
    );
}

#[test]
fn wrong_number_of_values() {
    assert_err_at(
        &format!("{WORLD}Material \"diffuse\" \"rgb reflectance\" [ 0.5 0.5 ]\n"),
        "2:20",
        "multiple of 3",
    );
    assert_err_at(
        &format!("{WORLD}Shape \"sphere\" \"float radius\" [ 1 2 ]\n"),
        "2:16",
        "single value",
    );
}

#[test]
fn malformed_declarations() {
    assert_err_at(
        &format!("{WORLD}Shape \"sphere\" \"radius\" 2\n"),
        "2:16",
        "\"type name\"",
    );
    assert_err_at(
        &format!("{WORLD}Shape \"sphere\" \"flaot radius\" 2\n"),
        "2:16",
        "unknown parameter type \"flaot\"",
    );
    assert_err_at(
        &format!("{WORLD}Shape \"sphere\" \"float radius\" \"big\"\n"),
        "2:31",
        "expected a number",
    );
    assert_err_at(
        &format!("{WORLD}AreaLightSource \"diffuse\" \"bool twosided\" 1\n"),
        "2:43",
        "true or false",
    );
}

#[test]
fn parameter_type_mismatch_is_an_error() {
    // pbrt-v4 reports a parameter given with the wrong type as unused and stops.
    assert_err_at(
        &format!("{WORLD}Shape \"sphere\" \"integer radius\" 2\n"),
        "2:16",
        "expected \"float radius\"",
    );
}

#[test]
fn unknown_named_material() {
    assert_err_at(
        &format!("{WORLD}MakeNamedMaterial \"a\" \"string type\" \"diffuse\"\n  NamedMaterial \"b\"\nShape \"sphere\"\n"),
        "3:3",
        "no material named \"b\"",
    );
}

#[test]
fn named_material_redefined() {
    assert_err_at(
        &format!(
            "{WORLD}MakeNamedMaterial \"a\" \"string type\" \"diffuse\"\nMakeNamedMaterial \"a\" \"string type\" \"diffuse\"\n"
        ),
        "3:1",
        "already defined",
    );
}

#[test]
fn make_named_material_needs_a_type() {
    assert_err_at(
        &format!("{WORLD}MakeNamedMaterial \"a\" \"rgb reflectance\" [1 1 1]\n"),
        "2:1",
        "string type",
    );
}

#[test]
fn mix_of_unknown_material() {
    assert_err_at(
        &format!(
            "{WORLD}MakeNamedMaterial \"a\" \"string type\" \"diffuse\"\nMaterial \"mix\" \"string materials\" [\"a\" \"zz\"]\n"
        ),
        "3:16",
        "no material named \"zz\"",
    );
}

#[test]
fn triangle_mesh_checks() {
    let mesh = |extra: &str| {
        format!(
            "{WORLD}Shape \"trianglemesh\"\n  \"point3 P\" [0 0 0 1 0 0 0 1 0 1 1 0]\n  {extra}\n"
        )
    };
    assert_err_at(
        &mesh("\"integer indices\" [0 1 4]"),
        "4:3",
        "vertex index 4 is out of range",
    );
    assert_err_at(&mesh("\"integer indices\" [0 1 -1]"), "4:3", "out of range");
    assert_err_at(
        &mesh("\"integer indices\" [0 1 2 3]"),
        "4:3",
        "multiple of 3",
    );
    assert_err_at(
        &mesh("\"integer indices\" [0 1 2] \"normal N\" [0 0 1]"),
        "4:29",
        "1 normals \"N\" given for 4 vertices",
    );
    assert_err_at(
        &mesh("\"integer indices\" [0 1 2] \"point2 uv\" [0 0 1 1]"),
        "4:29",
        "2 \"uv\" given for 4 vertices",
    );
    // Four vertices and no indices.
    assert_err_at(&mesh(""), "2:1", "indices");
    assert_err_at(
        &format!("{WORLD}Shape \"trianglemesh\" \"integer indices\" [0 1 2]\n"),
        "2:1",
        "point3 P",
    );
}

#[test]
fn world_only_directives_before_world_begin() {
    assert_err_at(
        "Film \"rgb\"\n Shape \"sphere\"\n",
        "2:2",
        "not allowed before WorldBegin",
    );
    assert_err_at("Material \"diffuse\"\n", "1:1", "before WorldBegin");
    assert_err_at("AttributeBegin\n", "1:1", "before WorldBegin");
}

#[test]
fn options_after_world_begin() {
    assert_err_at(
        "WorldBegin\nCamera \"perspective\"\n",
        "2:1",
        "not allowed after WorldBegin",
    );
    assert_err_at("WorldBegin\n\n   Film \"rgb\"\n", "3:4", "after WorldBegin");
    assert_err_at("WorldBegin\nWorldBegin\n", "2:1", "after WorldBegin");
}

#[test]
fn unmatched_attribute_end() {
    assert_err_at(
        "WorldBegin\nAttributeBegin\nAttributeEnd\n AttributeEnd\n",
        "4:2",
        "without a matching AttributeBegin",
    );
    assert_err_at(
        "WorldBegin\nObjectBegin \"o\"\nAttributeEnd\n",
        "3:1",
        "does not match the ObjectBegin at t.pbrt:2:1",
    );
}

#[test]
fn missing_include_names_the_path() {
    let e = err("WorldBegin\n  Include \"geometry/missing.pbrt\"\n");
    assert!(e.starts_with("t.pbrt:2:3: error: "), "{e}");
    assert!(
        e.contains("/nonexistent-dir/geometry/missing.pbrt"),
        "should name the resolved path: {e}"
    );
}

#[test]
fn include_cycle_is_caught() {
    let dir = std::env::temp_dir().join(format!("glint-pbrt-cycle-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("self.pbrt"), "Include \"self.pbrt\"\n").unwrap();
    let e = parse_pbrt_str("Include \"self.pbrt\"\n", "t.pbrt", &dir)
        .unwrap_err()
        .to_string();
    assert!(e.contains("self.pbrt:1:1: error: "), "{e}");
    assert!(e.contains("nested more than 64"), "{e}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn missing_plymesh_is_an_error_at_the_shape() {
    assert_err_at(
        "WorldBegin\nAttributeBegin\n    Shape \"plymesh\" \"string filename\" \"nope.ply\"\n",
        "3:5",
        "/nonexistent-dir/nope.ply",
    );
}

#[test]
fn unknown_directive() {
    assert_err_at(
        "WorldBegin\nShpae \"sphere\"\n",
        "2:1",
        "unknown directive 'Shpae'",
    );
    assert_err_at("[ 1 2 ]\n", "1:1", "expected a directive");
}

#[test]
fn premature_end_of_file() {
    let e = err("LookAt 0 0 0  0 0 1");
    assert!(e.starts_with("t.pbrt:1:20: error: "), "{e}");
    assert!(e.contains("the file ended"), "{e}");
    let e = err("WorldBegin\nShape");
    assert!(e.starts_with("t.pbrt:2:6: error: "), "{e}");
}

#[test]
fn degenerate_transforms() {
    assert_err_at("Rotate 30 0 0 0\n", "1:1", "axis");
    assert_err_at("LookAt 0 0 0  0 1 0  0 1 0\n", "1:1", "LookAt");
    assert_err_at(
        "Transform [ 1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 ]\n",
        "1:43",
        "expected a number",
    );
}

#[test]
fn bad_escape_in_string() {
    assert_err_at(
        "Film \"rgb\" \"string filename\" \"a\\qb\"\n",
        "1:32",
        "escape",
    );
}

#[test]
fn scene_error_display_always_has_a_location() {
    let e = parse_pbrt_str("WorldBegin\nAttributeEnd\n", "dir/x.pbrt", Path::new(".")).unwrap_err();
    match &e {
        SceneError::Parse { loc, .. } => {
            assert_eq!((&*loc.file, loc.line, loc.col), ("dir/x.pbrt", 2, 1));
        }
        other => panic!("unexpected {other:?}"),
    }
    assert!(e.to_string().starts_with("dir/x.pbrt:2:1: "));
}

#[test]
fn load_scene_rejects_other_formats_clearly() {
    let e = glint_io::load_scene(Path::new("scene.xml"))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("scene.xml") && e.contains("not supported"),
        "{e}"
    );
    let e = glint_io::load_scene(Path::new("/nonexistent/scene.pbrt"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("/nonexistent/scene.pbrt"), "{e}");
}

#[test]
fn absurd_values_are_errors_not_panics() {
    assert_err_at(
        "Sampler \"stratified\" \"integer xsamples\" 100000 \"integer ysamples\" 100000\n",
        "1:1",
        "too large",
    );
    assert_err_at(
        "Film \"rgb\" \"integer xresolution\" -5\n",
        "1:12",
        "must be positive",
    );
    assert_err_at(
        "Film \"rgb\" \"integer xresolution\" 99999999999\n",
        "1:34",
        "32-bit range",
    );
}

#[test]
fn instance_of_an_undefined_object_names_the_instance() {
    assert_err_at(
        "WorldBegin\nObjectBegin \"a\"\nObjectEnd\n  ObjectInstance \"b\"\n",
        "4:3",
        "no object named \"b\"",
    );
}

#[test]
fn unknown_material_type_is_an_error_at_the_directive() {
    assert_err_at(
        "WorldBegin\n  Material \"difuse\"\n",
        "2:3",
        "unknown material type \"difuse\"",
    );
    assert_err_at(
        "WorldBegin\nMakeNamedMaterial \"m\" \"string type\" \"plastic\"\n",
        "2:1",
        "unknown material type \"plastic\"",
    );
}

#[test]
fn non_positive_radii_are_errors_at_the_shape() {
    assert_err_at(
        "WorldBegin\n Shape \"sphere\" \"float radius\" -1\n",
        "2:2",
        "\"radius\" must be positive, got -1",
    );
    assert_err_at(
        "WorldBegin\nShape \"cylinder\" \"float radius\" 0\n",
        "2:1",
        "\"radius\" must be positive",
    );
}

#[test]
fn media_errors_name_the_directive() {
    assert_err_at(
        "WorldBegin\nMediumInterface \"fog\" \"\"\nShape \"sphere\"\n",
        "2:1",
        "medium \"fog\" is not defined",
    );
    assert_err_at(
        "MediumInterface \"\" \"fog\"\nCamera \"perspective\"\nWorldBegin\n",
        "1:1",
        "the camera's medium \"fog\" is never defined",
    );
    assert_err_at(
        "WorldBegin\nMakeNamedMedium \"m\" \"string type\" \"smoke\"\n",
        "2:21",
        "unknown medium type \"smoke\"",
    );
    assert_err_at(
        "WorldBegin\nMakeNamedMedium \"m\" \"string type\" \"homogeneous\" \"float g\" 1\n",
        "2:49",
        "\"g\" must be in (-1, 1)",
    );
    assert_err_at(
        "Integrator \"sppm\" \"float radius\" 0\nWorldBegin\n",
        "1:19",
        "\"radius\" must be a positive number",
    );
}
