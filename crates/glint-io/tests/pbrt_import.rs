//! pbrt-v4 `Import`: imported files are parsed in parallel from a copy of the graphics state
//! and merged in file order, so the scene equals a sequential reading of the same content.

mod common;

use glam::Vec3;
use glint::desc::*;
use glint_io::pbrt::load_scene;
use glint_io::LoadedScene;
use std::path::{Path, PathBuf};

/// A fresh directory for one test's files.
fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("glint-pbrt-import-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn write(d: &Path, files: &[(&str, &str)]) {
    for (name, text) in files {
        std::fs::write(d.join(name), text).unwrap();
    }
}

fn load(path: &Path) -> LoadedScene {
    match load_scene(path) {
        Ok(s) => s,
        Err(e) => panic!("unexpected error: {e}"),
    }
}

fn load_err(path: &Path) -> String {
    match load_scene(path) {
        Ok(_) => panic!("{} parsed, but an error was expected", path.display()),
        Err(e) => e.to_string(),
    }
}

/// Every shape, material, texture, light, object, instance and warning, with locations.
fn fingerprint(s: &LoadedScene) -> String {
    format!("{:?}\n{:?}", s.desc, s.warnings)
}

/// The same files with every `Import "f"` line written as `AttributeBegin Include "f"
/// AttributeEnd` on that line (so the locations of everything else are unchanged): the
/// sequential reading that `Import` must equal.
fn as_includes(files: &[(&str, &str)]) -> Vec<(String, String)> {
    files
        .iter()
        .map(|(name, text)| {
            let t: Vec<String> = text
                .lines()
                .map(|l| match l.trim_start().strip_prefix("Import ") {
                    Some(rest) => format!("AttributeBegin Include {rest} AttributeEnd"),
                    None => l.to_string(),
                })
                .collect();
            (name.to_string(), t.join("\n") + "\n")
        })
        .collect()
}

/// A main file with several imports, each defining shapes, named materials, textures, area
/// lights, objects and instance uses, using each other's names in every direction sequential
/// semantics allows (nested imports too).
const SCENE: &[(&str, &str)] = &[
    (
        "main.pbrt",
        r#"LookAt 0 0 -5  0 0 0  0 1 0
Camera "perspective" "float fov" 40
Film "rgb" "integer xresolution" 16 "integer yresolution" 16
WorldBegin
Texture "checks" "spectrum" "checkerboard" "rgb tex1" [0.9 0.9 0.9] "rgb tex2" [0.1 0.1 0.1]
MakeNamedMaterial "red" "string type" "diffuse" "rgb reflectance" [0.8 0.1 0.1]
Material "diffuse" "texture reflectance" "checks"
Translate 1 0 0
Import "a.pbrt"
Shape "sphere" "float radius" 0.5
Import "b.pbrt"
NamedMaterial "fromA"
Shape "trianglemesh" "point3 P" [0 0 0 1 0 0 0 1 0] "integer indices" [0 1 2] "texture alpha" "alphaA"
Material "diffuse" "texture reflectance" "texB"
Shape "disk"
ObjectInstance "objB"
Import "c.pbrt"
Import "empty.pbrt"
NamedMaterial "fromD"
Shape "cylinder"
ObjectInstance "objA"
LightSource "point" "rgb I" [1 2 3]
"#,
    ),
    (
        "a.pbrt",
        r#"# a: inherits the CTM (Translate 1 0 0) and the textured material
Shape "sphere"
Texture "alphaA" "float" "constant" "float value" 0.5
MakeNamedMaterial "fromA" "string type" "conductor" "float roughness" 0.1
Translate 0 1 0
AreaLightSource "diffuse" "rgb L" [4 4 4]
Shape "sphere" "float radius" 0.25
Material "dielectric" "float eta" 1.33
ReverseOrientation
Shape "disk" "float radius" 2 "float unused" 1
ObjectBegin "objA"
NamedMaterial "red"
Shape "sphere" "float radius" 0.1
ObjectEnd
ObjectInstance "objB"
NamedMaterial "fromD"
Shape "sphere" "float radius" 0.3
"#,
    ),
    (
        "b.pbrt",
        r#"# b: uses names from main (checks, red) and from its earlier sibling a (alphaA, fromA)
Texture "texB" "spectrum" "mix" "texture tex1" "checks" "rgb tex2" [0 0 1] "texture amount" "alphaA"
Texture "alphaB" "float" "scale" "texture tex" "alphaA" "float scale" 0.5
ObjectBegin "objB"
NamedMaterial "fromA"
Shape "sphere" "texture alpha" "alphaB"
Material "mix" "string materials" ["red" "fromA"]
Shape "disk"
ObjectEnd
Rotate 90 0 0 1
NamedMaterial "red"
Shape "sphere" "float radius" 0.75
LightSource "distant" "point3 to" [0 -1 0]
"#,
    ),
    (
        "c.pbrt",
        r#"# c: imports d, then uses d's material and texture
Scale 2 2 2
Import "d.pbrt"
Material "diffuse" "texture reflectance" "texD"
Shape "sphere" "float radius" 0.2
AttributeBegin
AreaLightSource "diffuse" "rgb L" [1 1 1] "bool twosided" true
Shape "bilinearmesh" "point3 P" [0 0 0 1 0 0 0 1 0 1 1 0] "integer indices" [0 1 2 3]
AttributeEnd
"#,
    ),
    (
        "d.pbrt",
        r#"# d: nested import, uses c's inherited CTM and a's texture
Texture "texD" "spectrum" "scale" "texture tex" "checks" "texture scale" "alphaA"
MakeNamedMaterial "fromD" "string type" "coateddiffuse" "texture reflectance" "texD"
Shape "sphere" "float radius" 0.1
WorldEnd
"#,
    ),
    ("empty.pbrt", "# nothing\n"),
];

#[test]
fn imports_equal_the_sequential_reading() {
    let d = dir("equal");
    let (imp, inc) = (d.join("imp"), d.join("inc"));
    std::fs::create_dir_all(&imp).unwrap();
    std::fs::create_dir_all(&inc).unwrap();
    write(&imp, SCENE);
    let included = as_includes(SCENE);
    let included: Vec<(&str, &str)> = included
        .iter()
        .map(|(n, t)| (n.as_str(), t.as_str()))
        .collect();
    write(&inc, &included);
    let a = load(&imp.join("main.pbrt"));
    let b = load(&inc.join("main.pbrt"));
    let (fa, fb) = (fingerprint(&a), fingerprint(&b));
    let (ia, ib) = (imp.display().to_string(), inc.display().to_string());
    assert_eq!(fa.replace(&ia, "DIR"), fb.replace(&ib, "DIR"));

    // The fingerprint is not vacuous: the scene has what the files say.
    let s = &a.desc;
    assert_eq!(s.shapes.len(), 12, "shapes in the world");
    assert_eq!(s.objects.len(), 2);
    assert_eq!(s.instances.len(), 3);
    assert_eq!(s.lights.len(), 2);
    assert_eq!(s.textures.len(), 5);
    let names: Vec<&str> = s.textures.iter().map(|t| t.name.as_str()).collect();
    assert_eq!(names, ["checks", "alphaA", "texB", "alphaB", "texD"]);
    // b's mix texture refers to main's "checks" (0) and a's "alphaA" (1).
    match &s.textures[2].kind {
        TextureKind::Mix { tex1, amount, .. } => {
            assert_eq!(*tex1, TexInput::Texture(0));
            assert_eq!(*amount, TexInput::Texture(1));
        }
        k => panic!("texB is {k:?}"),
    }
    // The main file's triangle after Import "b" uses a's named material and a's texture.
    let tri = s
        .shapes
        .iter()
        .find(|x| matches!(x.geom, ShapeGeom::TriangleMesh(_)))
        .unwrap();
    assert_eq!(
        s.materials[tri.material as usize].name.as_deref(),
        Some("fromA")
    );
    assert_eq!(tri.alpha, Some(TexInput::Texture(1)));
    // a's last sphere and the main file's cylinder use d's "fromD", defined later.
    let cyl = s
        .shapes
        .iter()
        .find(|x| matches!(x.geom, ShapeGeom::Cylinder { .. }))
        .unwrap();
    assert_eq!(
        s.materials[cyl.material as usize].name.as_deref(),
        Some("fromD")
    );
    // Object instances name objects from either import, whichever comes first.
    let objs: Vec<&str> = s
        .instances
        .iter()
        .map(|i| s.objects[i.object as usize].name.as_str())
        .collect();
    assert_eq!(objs, ["objB", "objB", "objA"]);
}

#[test]
fn graphics_state_does_not_leak_out_of_an_import() {
    let d = dir("isolation");
    write(
        &d,
        &[
            (
                "main.pbrt",
                "WorldBegin\nMaterial \"diffuse\" \"rgb reflectance\" [0.1 0.2 0.3]\nTranslate 0 0 1\n\
                 Import \"in.pbrt\"\nShape \"sphere\"\nCoordSysTransform \"inside\"\nShape \"disk\"\n",
            ),
            (
                "in.pbrt",
                "Shape \"sphere\" \"float radius\" 0.5\nTranslate 5 0 0\nScale 2 2 2\n\
                 Material \"conductor\"\nReverseOrientation\nAreaLightSource \"diffuse\"\n\
                 Attribute \"shape\" \"float radius\" 3\nCoordinateSystem \"inside\"\n\
                 CoordSysTransform \"world\"\nShape \"sphere\"\n",
            ),
        ],
    );
    let s = load(&d.join("main.pbrt"));
    let shapes = &s.desc.shapes;
    assert_eq!(shapes.len(), 4);
    let at = |i: usize| shapes[i].world_from_object.point(Vec3::ZERO);
    let mat = |i: usize| &s.desc.materials[shapes[i].material as usize].kind;
    let radius = |i: usize| match shapes[i].geom {
        ShapeGeom::Sphere { radius, .. } => radius,
        _ => panic!("shape {i} is not a sphere"),
    };
    let diffuse = MaterialKind::Diffuse {
        reflectance: glint::math::Rgb::new(0.1, 0.2, 0.3),
    };
    // The imported file starts from the importing file's state...
    assert_eq!(at(0), Vec3::new(0.0, 0.0, 1.0));
    assert_eq!(*mat(0), diffuse);
    assert_eq!(radius(0), 0.5);
    assert!(!shapes[0].reverse_orientation && shapes[0].area_light.is_none());
    // ...changes it (the named coordinate system "world" is not inherited: pbrt-v4 starts
    // the imported file with none, so the CTM stays)...
    assert_eq!(at(1), Vec3::new(5.0, 0.0, 1.0));
    assert!(matches!(mat(1), MaterialKind::Conductor { .. }));
    assert_eq!(radius(1), 3.0);
    assert!(shapes[1].reverse_orientation && shapes[1].area_light.is_some());
    // ...and none of it reaches the importing file.
    assert_eq!(at(2), Vec3::new(0.0, 0.0, 1.0));
    assert_eq!(*mat(2), diffuse);
    assert_eq!(radius(2), 1.0);
    assert!(!shapes[2].reverse_orientation && shapes[2].area_light.is_none());
    // Nor does the coordinate system defined inside it.
    assert_eq!(at(3), Vec3::new(0.0, 0.0, 1.0));
    let warned = |file: &str, line: u32| {
        s.warnings.iter().any(|w| {
            w.loc.file.ends_with(file)
                && w.loc.line == line
                && w.message.contains("no coordinate system")
        })
    };
    assert!(warned("in.pbrt", 9), "{:?}", s.warnings);
    assert!(warned("main.pbrt", 6), "{:?}", s.warnings);
}

#[test]
fn an_import_adds_shapes_to_the_object_being_defined() {
    let d = dir("object");
    let main = "WorldBegin\nObjectBegin \"o\"\nShape \"sphere\"\nImport \"part.pbrt\"\nShape \"disk\"\nObjectEnd\nObjectInstance \"o\"\n";
    let part = "Shape \"cylinder\"\nNamedMaterial \"later\"\nShape \"sphere\" \"float radius\" 2\n";
    write(
        &d,
        &[
            ("main.pbrt", main),
            ("part.pbrt", part),
            (
                "tail.pbrt",
                "MakeNamedMaterial \"later\" \"string type\" \"conductor\"\n",
            ),
        ],
    );
    // The named material comes after everything (resolved at the end).
    std::fs::write(d.join("main.pbrt"), format!("{main}Import \"tail.pbrt\"\n")).unwrap();
    let s = load(&d.join("main.pbrt"));
    assert_eq!(s.desc.objects.len(), 1);
    let shapes = &s.desc.objects[0].shapes;
    let kinds: Vec<&str> = shapes
        .iter()
        .map(|x| match x.geom {
            ShapeGeom::Sphere { .. } => "sphere",
            ShapeGeom::Disk { .. } => "disk",
            ShapeGeom::Cylinder { .. } => "cylinder",
            _ => "other",
        })
        .collect();
    assert_eq!(kinds, ["sphere", "cylinder", "sphere", "disk"]);
    let m = &s.desc.materials[shapes[2].material as usize];
    assert_eq!(m.name.as_deref(), Some("later"));
    assert_eq!(s.desc.instances.len(), 1);

    // An imported file cannot end an object it did not begin, nor begin another one.
    write(
        &d,
        &[
            ("end.pbrt", "ObjectEnd\n"),
            (
                "main2.pbrt",
                "WorldBegin\nObjectBegin \"o\"\nImport \"end.pbrt\"\nObjectEnd\n",
            ),
        ],
    );
    let e = load_err(&d.join("main2.pbrt"));
    assert!(e.contains("end.pbrt:1:1: error: ObjectEnd"), "{e}");
}

#[test]
fn errors_inside_imports_name_the_imported_file() {
    let d = dir("errors");
    write(
        &d,
        &[
            (
                "main.pbrt",
                "WorldBegin\nShape \"sphere\"\nImport \"bad.pbrt\"\nShape \"sphere\"\n",
            ),
            (
                "bad.pbrt",
                "Shape \"sphere\"\n\n  Shape \"sphere\" \"float radius\" [ 1 \n",
            ),
            ("nest.pbrt", "WorldBegin\nImport \"mid.pbrt\"\n"),
            ("mid.pbrt", "# mid\nImport \"bad.pbrt\"\n"),
            (
                "missing.pbrt",
                "WorldBegin\nShape \"sphere\"\n  Import \"nothere.pbrt\"\n",
            ),
            ("missing2.pbrt", "WorldBegin\nImport \"mid2.pbrt\"\n"),
            ("mid2.pbrt", "Import \"nothere.pbrt\"\n"),
            ("options.pbrt", "Import \"bad.pbrt\"\nWorldBegin\n"),
            (
                "unmatched.pbrt",
                "WorldBegin\nAttributeBegin\nImport \"end.pbrt\"\nAttributeEnd\n",
            ),
            ("end.pbrt", "Shape \"sphere\"\nAttributeEnd\n"),
            ("self.pbrt", "WorldBegin\nImport \"selfimp.pbrt\"\n"),
            ("selfimp.pbrt", "Import \"selfimp.pbrt\"\n"),
        ],
    );
    let bad = d.join("bad.pbrt").display().to_string();
    let e = load_err(&d.join("main.pbrt"));
    assert!(e.starts_with(&format!("{bad}:4:1: error: ")), "{e}");
    assert!(e.contains("expected ']'"), "{e}");
    let e = load_err(&d.join("nest.pbrt"));
    assert!(e.starts_with(&format!("{bad}:4:1: error: ")), "{e}");
    let e = load_err(&d.join("missing.pbrt"));
    assert!(
        e.starts_with(&format!(
            "{}:3:3: error: Import: cannot read",
            d.join("missing.pbrt").display()
        )),
        "{e}"
    );
    assert!(e.contains("nothere.pbrt"), "{e}");
    let e = load_err(&d.join("missing2.pbrt"));
    assert!(
        e.starts_with(&format!(
            "{}:1:1: error: Import: cannot read",
            d.join("mid2.pbrt").display()
        )),
        "{e}"
    );
    let e = load_err(&d.join("options.pbrt"));
    assert!(
        e.contains("options.pbrt:1:1: error: Import is not allowed before WorldBegin"),
        "{e}"
    );
    // The imported file does not inherit the importing file's AttributeBegin.
    let e = load_err(&d.join("unmatched.pbrt"));
    assert!(
        e.contains("end.pbrt:2:1: error: AttributeEnd without a matching AttributeBegin"),
        "{e}"
    );
    let e = load_err(&d.join("self.pbrt"));
    assert!(
        e.contains("selfimp.pbrt:1:1: error: Import \"selfimp.pbrt\": files are nested more than"),
        "{e}"
    );
}

#[test]
fn the_first_error_in_file_order_is_reported() {
    let d = dir("order");
    write(
        &d,
        &[
            // The importing file's own error comes after the import's.
            ("late.pbrt", "WorldBegin\nImport \"bad.pbrt\"\nShape \"sphere\"\nBogus\n"),
            ("bad.pbrt", "Shape \"sphere\"\nShape \"nosuchshape\" \"float radius\" -1\nAlsoBogus\n"),
            // A name defined twice: the second definition in file order is the error, even
            // though the importing file's parser saw its own first.
            ("twice.pbrt", "WorldBegin\nImport \"def.pbrt\"\nMakeNamedMaterial \"m\" \"string type\" \"diffuse\"\n"),
            ("def.pbrt", "Shape \"sphere\"\nMakeNamedMaterial \"m\" \"string type\" \"conductor\"\n"),
            ("twicetex.pbrt", "WorldBegin\nImport \"deftex.pbrt\"\nTexture \"t\" \"float\" \"constant\"\n"),
            ("deftex.pbrt", "Texture \"t\" \"float\" \"constant\"\n"),
            ("twiceobj.pbrt", "WorldBegin\nImport \"defobj.pbrt\"\nObjectBegin \"o\"\nObjectEnd\n"),
            ("defobj.pbrt", "ObjectBegin \"o\"\nObjectEnd\n"),
            // A texture must be defined before its use in file order.
            ("early.pbrt", "WorldBegin\nImport \"none.pbrt\"\nMaterial \"diffuse\" \"texture reflectance\" \"t\"\nImport \"deftex2.pbrt\"\n"),
            ("none.pbrt", "Shape \"sphere\"\n"),
            ("deftex2.pbrt", "Texture \"t\" \"spectrum\" \"constant\"\n"),
            ("kind.pbrt", "WorldBegin\nImport \"deftex.pbrt\"\nMaterial \"diffuse\" \"texture reflectance\" \"t\"\n"),
        ],
    );
    let p = |n: &str| d.join(n).display().to_string();
    let e = load_err(&d.join("late.pbrt"));
    assert!(
        e.starts_with(&format!(
            "{}:3:1: error: unknown directive 'AlsoBogus'",
            p("bad.pbrt")
        )),
        "{e}"
    );
    let e = load_err(&d.join("twice.pbrt"));
    assert!(
        e.starts_with(&format!(
            "{}:3:1: error: MakeNamedMaterial: named material \"m\" is already defined",
            p("twice.pbrt")
        )),
        "{e}"
    );
    let e = load_err(&d.join("twicetex.pbrt"));
    assert!(
        e.starts_with(&format!("{}:3:1: error: Texture \"t\"", p("twicetex.pbrt"))),
        "{e}"
    );
    assert!(e.contains("redefining float texture \"t\""), "{e}");
    let e = load_err(&d.join("twiceobj.pbrt"));
    assert!(
        e.starts_with(&format!(
            "{}:3:1: error: ObjectBegin: object \"o\" is already defined",
            p("twiceobj.pbrt")
        )),
        "{e}"
    );
    let e = load_err(&d.join("early.pbrt"));
    assert!(e.starts_with(&format!("{}:3:", p("early.pbrt"))), "{e}");
    assert!(e.contains("spectrum texture \"t\" is not defined"), "{e}");
    let e = load_err(&d.join("kind.pbrt"));
    assert!(
        e.contains("\"t\" is a float texture, but a spectrum texture is needed here"),
        "{e}"
    );
}

#[test]
fn the_default_material_is_made_once_where_first_used() {
    let d = dir("default");
    let files: &[(&str, &str)] = &[
        (
            "main.pbrt",
            "WorldBegin\nImport \"x.pbrt\"\nShape \"sphere\"\nImport \"y.pbrt\"\nShape \"disk\"\n",
        ),
        ("x.pbrt", "Material \"conductor\"\nShape \"sphere\"\n"),
        (
            "y.pbrt",
            "Shape \"cylinder\"\nMaterial \"dielectric\"\nShape \"sphere\"\n",
        ),
    ];
    write(&d, files);
    let s = load(&d.join("main.pbrt"));
    let mats = &s.desc.materials;
    assert_eq!(
        mats.len(),
        3,
        "conductor, the default diffuse, dielectric: {mats:?}"
    );
    assert!(matches!(mats[0].kind, MaterialKind::Conductor { .. }));
    assert_eq!(mats[1].kind, MaterialKind::default());
    assert!(matches!(mats[2].kind, MaterialKind::Dielectric { .. }));
    let m: Vec<u32> = s.desc.shapes.iter().map(|x| x.material).collect();
    assert_eq!(m, [0, 1, 1, 2, 1]);
}

#[test]
fn parsing_many_imports_is_deterministic() {
    let d = dir("determinism");
    let mut main = String::from("WorldBegin\n");
    let mut files = Vec::new();
    for i in 0..8 {
        main += &format!(
            "Translate {i} 0 0\nImport \"part{i}.pbrt\"\nShape \"sphere\" \"float radius\" {}\n",
            i + 1
        );
        let mut part = format!("MakeNamedMaterial \"m{i}\" \"string type\" \"diffuse\"\nTexture \"t{i}\" \"float\" \"constant\" \"float value\" 0.{i}\n");
        if i > 0 {
            // Uses the previous part's names.
            part += &format!(
                "NamedMaterial \"m{}\"\nMaterial \"diffuse\" \"texture reflectance\" \"s{}\"\n",
                i - 1,
                i - 1
            );
        }
        part += &format!("Texture \"s{i}\" \"spectrum\" \"scale\" \"texture scale\" \"t{i}\"\n");
        part += "Shape \"trianglemesh\" \"point3 P\" [";
        for k in 0..300 {
            part += &format!(" {k} {} 0", k % 7);
        }
        part += " ] \"integer indices\" [";
        for k in 0..298 {
            part += &format!(" {k} {} {}", k + 1, k + 2);
        }
        part += " ]\n";
        if i % 3 == 0 {
            part += &format!("Import \"sub{i}.pbrt\"\n");
            files.push((
                format!("sub{i}.pbrt"),
                format!("AreaLightSource \"diffuse\"\nShape \"disk\" \"float radius\" {i}\n"),
            ));
        }
        files.push((format!("part{i}.pbrt"), part));
    }
    files.push(("main.pbrt".into(), main));
    for (n, t) in &files {
        std::fs::write(d.join(n), t).unwrap();
    }
    let first = fingerprint(&load(&d.join("main.pbrt")));
    for _ in 0..19 {
        assert!(
            fingerprint(&load(&d.join("main.pbrt"))) == first,
            "a parse differed"
        );
    }
    let s = load(&d.join("main.pbrt"));
    assert_eq!(s.desc.shapes.len(), 8 + 8 + 3);
    assert_eq!(s.desc.textures.len(), 16);
}

// One quad (v0 v1 v2 v3) and one triangle (v1 v4 v2).
use common::QUAD_AND_TRIANGLE_PLY as MIXED_PLY;

fn ply(faces: &[&str]) -> String {
    let head = MIXED_PLY.split("element face").next().unwrap();
    let tail = MIXED_PLY.split("end_header\n").nth(1).unwrap();
    let verts: Vec<&str> = tail.lines().take(5).collect();
    format!(
        "{head}element face {}\nproperty list uchar int vertex_indices\nend_header\n{}\n{}\n",
        faces.len(),
        verts.join("\n"),
        faces.join("\n")
    )
}

/// What a shape is, with its indices: "tri[..]", "patch[..]" or the quadric's name.
fn kind(s: &ShapeDesc) -> String {
    match &s.geom {
        ShapeGeom::TriangleMesh(m) => format!("tri{:?}", m.indices),
        ShapeGeom::BilinearMesh(m) => format!("patch{:?}", m.indices),
        ShapeGeom::Sphere { .. } => "sphere".into(),
        ShapeGeom::Disk { .. } => "disk".into(),
        _ => "other".into(),
    }
}

#[test]
fn plymesh_shapes_keep_their_place_when_read_in_parallel() {
    let d = dir("ply");
    write(
        &d,
        &[
            ("mixed.ply", MIXED_PLY),
            ("quads.ply", &ply(&["4 0 1 2 3"])),
            ("tris.ply", &ply(&["3 1 4 2"])),
            (
                "main.pbrt",
                "WorldBegin\nShape \"sphere\"\nNamedMaterial \"late\"\n\
                 Shape \"plymesh\" \"string filename\" \"mixed.ply\"\n\
                 Shape \"plymesh\" \"string filename\" \"quads.ply\"\n\
                 Material \"conductor\"\nShape \"plymesh\" \"string filename\" \"tris.ply\"\n\
                 Shape \"plymesh\" \"string filename\" \"mixed.ply\" \"float displacement\" 0\n\
                 ObjectBegin \"o\"\nNamedMaterial \"late\"\nShape \"plymesh\" \"string filename\" \"mixed.ply\"\n\
                 Import \"part.pbrt\"\nObjectEnd\nImport \"part.pbrt\"\nShape \"disk\"\n\
                 MakeNamedMaterial \"late\" \"string type\" \"dielectric\"\n",
            ),
            ("part.pbrt", "Shape \"plymesh\" \"string filename\" \"quads.ply\"\nShape \"sphere\"\n"),
        ],
    );
    let s = load(&d.join("main.pbrt"));
    let world: Vec<String> = s.desc.shapes.iter().map(kind).collect();
    // pbrt-v4: a quad (v0 v1 v2 v3) is the patch (v0 v1 v3 v2); "displacement" splits quads
    // into (v0 v1 v2) (v0 v2 v3) after the file's triangles.
    assert_eq!(
        world,
        [
            "sphere",
            "tri[1, 4, 2]",
            "patch[0, 1, 3, 2]",
            "patch[0, 1, 3, 2]",
            "tri[1, 4, 2]",
            "tri[1, 4, 2, 0, 1, 2, 0, 2, 3]",
            "patch[0, 1, 3, 2]",
            "sphere",
            "disk"
        ]
    );
    let name = |x: &ShapeDesc| s.desc.materials[x.material as usize].name.clone();
    let late: Vec<bool> = s
        .desc
        .shapes
        .iter()
        .map(|x| name(x).as_deref() == Some("late"))
        .collect();
    assert_eq!(
        late,
        [false, true, true, true, false, false, false, false, false]
    );
    let object: Vec<String> = s.desc.objects[0].shapes.iter().map(kind).collect();
    assert_eq!(
        object,
        [
            "tri[1, 4, 2]",
            "patch[0, 1, 3, 2]",
            "patch[0, 1, 3, 2]",
            "sphere"
        ]
    );
    assert!(s.desc.objects[0]
        .shapes
        .iter()
        .all(|x| name(x).as_deref() == Some("late")));
    // Each PLY shape has its directive's location.
    let line = |i: usize| s.desc.shapes[i].loc.line;
    assert_eq!((1..7).map(line).collect::<Vec<_>>(), [4, 4, 5, 7, 8, 1]);
}

#[test]
fn a_plymesh_that_cannot_be_read_is_an_error_in_file_order() {
    let d = dir("plyerr");
    write(
        &d,
        &[
            ("bad.pbrt", "Shape \"sphere\"\nBogus\n"),
            ("first.pbrt", "WorldBegin\nShape \"plymesh\" \"string filename\" \"none.ply\"\nImport \"bad.pbrt\"\nAlsoBogus\n"),
            ("second.pbrt", "WorldBegin\nImport \"bad.pbrt\"\nShape \"plymesh\" \"string filename\" \"none.ply\"\n"),
            ("third.pbrt", "WorldBegin\nShape \"plymesh\" \"string filename\" \"none.ply\"\nAlsoBogus\n"),
        ],
    );
    let p = |n: &str| d.join(n).display().to_string();
    for main in ["first.pbrt", "third.pbrt"] {
        let e = load_err(&d.join(main));
        assert!(
            e.starts_with(&format!(
                "{}:2:1: error: Shape \"plymesh\": cannot read",
                p(main)
            )),
            "{e}"
        );
        assert!(e.contains("none.ply"), "{e}");
    }
    let e = load_err(&d.join("second.pbrt"));
    assert!(
        e.starts_with(&format!(
            "{}:2:1: error: unknown directive 'Bogus'",
            p("bad.pbrt")
        )),
        "{e}"
    );
}
