//! pbrt-v4 semantics: transforms, defaults, materials, lights, shapes, warnings.

use glam::{Mat4, Vec3};
use glint::desc::*;
use glint::math::Rgb;
use glint_io::{parse_pbrt_str, LoadedScene};
use std::path::Path;

fn parse(src: &str) -> LoadedScene {
    match parse_pbrt_str(src, "t.pbrt", Path::new(".")) {
        Ok(s) => s,
        Err(e) => panic!("unexpected error: {e}"),
    }
}

fn close(a: Vec3, b: Vec3) -> bool {
    (a - b).length() < 1e-4
}

fn has_warning(s: &LoadedScene, at: &str, contains: &str) -> bool {
    s.warnings.iter().any(|w| {
        let t = w.to_string();
        t.starts_with(&format!("t.pbrt:{at}: warning: ")) && t.contains(contains)
    })
}

#[test]
fn translate_then_scale_post_multiplies() {
    // ctm = T · S: a point is scaled first, then translated.
    let s = parse("WorldBegin\nTranslate 1 2 3\nScale 2 2 2\nShape \"sphere\"\n");
    let t = s.desc.shapes[0].world_from_object;
    assert!(close(
        t.point(Vec3::new(1.0, 1.0, 1.0)),
        Vec3::new(3.0, 4.0, 5.0)
    ));
    let s = parse("WorldBegin\nScale 2 2 2\nTranslate 1 2 3\nShape \"sphere\"\n");
    let t = s.desc.shapes[0].world_from_object;
    assert!(close(
        t.point(Vec3::new(1.0, 1.0, 1.0)),
        Vec3::new(4.0, 6.0, 8.0)
    ));
    assert!(close(
        t.inverse().point(Vec3::new(4.0, 6.0, 8.0)),
        Vec3::ONE
    ));
}

#[test]
fn transform_is_column_major() {
    // The last four numbers are the translation column.
    let s =
        parse("WorldBegin\nTransform [ 1 0 0 0  0 1 0 0  0 0 1 0  5 6 7 1 ]\nShape \"sphere\"\n");
    let t = s.desc.shapes[0].world_from_object;
    assert!(close(t.point(Vec3::ZERO), Vec3::new(5.0, 6.0, 7.0)));
    // ConcatTransform post-multiplies.
    let s = parse(
        "WorldBegin\nTranslate 1 0 0\nConcatTransform [ 2 0 0 0  0 2 0 0  0 0 2 0  0 0 0 1 ]\nShape \"sphere\"\n",
    );
    let t = s.desc.shapes[0].world_from_object;
    assert!(close(t.point(Vec3::X), Vec3::new(3.0, 0.0, 0.0)));
    let m = Mat4::from_cols_array(&[
        1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 5.0, 6.0, 7.0, 1.0,
    ]);
    assert_eq!(
        parse("Transform [ 1 0 0 0 0 1 0 0 0 0 1 0 5 6 7 1 ]\nCamera \"perspective\"\n")
            .desc
            .camera
            .camera_from_world
            .m,
        m
    );
}

#[test]
fn look_at_camera_maps_target_onto_plus_z() {
    let s =
        parse("LookAt 0 1 -5  0 1 3  0 1 0\nCamera \"perspective\" \"float fov\" 40\nWorldBegin\n");
    let c = s.desc.camera.camera_from_world;
    let p = c.point(Vec3::new(0.0, 1.0, 3.0));
    assert!(
        p.x.abs() < 1e-5 && p.y.abs() < 1e-5 && (p.z - 8.0).abs() < 1e-4,
        "{p}"
    );
    assert!(close(c.point(Vec3::new(0.0, 1.0, -5.0)), Vec3::ZERO));
    assert_eq!(s.desc.camera.kind, CameraKind::Perspective { fov: 40.0 });
    // Scale -1 1 1 before LookAt (a common pbrt idiom) flips x in camera space.
    let s = parse("Scale -1 1 1\nLookAt 0 0 0  0 0 1  0 1 0\nCamera \"perspective\"\nWorldBegin\n");
    assert!(close(
        s.desc.camera.camera_from_world.point(Vec3::X),
        -Vec3::X
    ));
}

#[test]
fn world_begin_resets_the_ctm_and_camera_coordinate_system_exists() {
    let s = parse(
        "Translate 0 0 5\nCamera \"perspective\"\nWorldBegin\nShape \"sphere\"\nCoordSysTransform \"camera\"\nShape \"sphere\"\n",
    );
    assert!(s.desc.shapes[0].world_from_object.is_identity());
    // "camera" = inverse of the CTM at Camera: the second sphere sits at the camera.
    let p = s.desc.shapes[1].world_from_object.point(Vec3::ZERO);
    assert!(close(p, Vec3::new(0.0, 0.0, -5.0)), "{p}");
}

#[test]
fn attribute_blocks_save_and_restore_state() {
    let s = parse(
        "WorldBegin\nAttributeBegin\nTranslate 1 0 0\nMaterial \"conductor\"\nReverseOrientation\n\
         AreaLightSource \"diffuse\" \"rgb L\" [2 2 2]\nShape \"sphere\"\nAttributeEnd\nShape \"sphere\"\n",
    );
    let (a, b) = (&s.desc.shapes[0], &s.desc.shapes[1]);
    assert!(close(a.world_from_object.point(Vec3::ZERO), Vec3::X));
    assert!(a.reverse_orientation && !b.reverse_orientation);
    assert_eq!(a.area_light.as_ref().unwrap().l, Rgb::splat(2.0));
    assert!(b.area_light.is_none());
    assert!(b.world_from_object.is_identity());
    assert!(matches!(
        s.desc.materials[a.material as usize].kind,
        MaterialKind::Conductor { .. }
    ));
    assert_eq!(
        s.desc.materials[b.material as usize].kind,
        MaterialKind::Diffuse {
            reflectance: Rgb::splat(0.5)
        }
    );
}

#[test]
fn transform_begin_is_deprecated_but_works() {
    let s = parse("WorldBegin\nTransformBegin\nTranslate 1 0 0\nTransformEnd\nShape \"sphere\"\n");
    assert!(s.desc.shapes[0].world_from_object.is_identity());
    assert!(has_warning(&s, "2:1", "deprecated"));
}

#[test]
fn defaults_match_pbrt_v4() {
    let s = parse("WorldBegin\nShape \"sphere\"\nShape \"disk\"\nShape \"cylinder\"\n");
    let d = &s.desc;
    assert_eq!((d.film.x_resolution, d.film.y_resolution), (1280, 720));
    assert_eq!(d.film.filename, "pbrt.exr");
    assert_eq!(d.sampler.kind, SamplerKind::ZSobol);
    assert_eq!(d.sampler.spp, 16);
    assert_eq!(d.filter.kind, FilterKind::Gaussian { sigma: 0.5 });
    assert_eq!(d.integrator.name, "volpath");
    assert_eq!(d.integrator.max_depth, 5);
    assert_eq!(d.camera.kind, CameraKind::Perspective { fov: 90.0 });
    match d.shapes[0].geom {
        ShapeGeom::Sphere {
            radius,
            z_min,
            z_max,
            phi_max,
        } => {
            assert_eq!((radius, z_min, z_max, phi_max), (1.0, -1.0, 1.0, 360.0))
        }
        ref g => panic!("{g:?}"),
    }
    match d.shapes[1].geom {
        ShapeGeom::Disk {
            height,
            radius,
            inner_radius,
            phi_max,
        } => {
            assert_eq!(
                (height, radius, inner_radius, phi_max),
                (0.0, 1.0, 0.0, 360.0)
            )
        }
        ref g => panic!("{g:?}"),
    }
    assert!(matches!(
        d.shapes[2].geom,
        ShapeGeom::Cylinder {
            radius: 1.0,
            z_min: -1.0,
            z_max: 1.0,
            ..
        }
    ));
    // One default material (diffuse 0.5) shared by all three shapes.
    assert_eq!(d.materials.len(), 1);
    assert!(d.shapes.iter().all(|s| s.material == 0));
    assert_eq!(
        d.materials[0].kind,
        MaterialKind::Diffuse {
            reflectance: Rgb::splat(0.5)
        }
    );
    assert!(s.warnings.is_empty(), "{:?}", s.warnings);
}

#[test]
fn sphere_zmin_zmax_default_to_radius() {
    let s = parse("WorldBegin\nShape \"sphere\" \"float radius\" 2.5\n");
    assert!(matches!(
        s.desc.shapes[0].geom,
        ShapeGeom::Sphere {
            radius: 2.5,
            z_min: -2.5,
            z_max: 2.5,
            ..
        }
    ));
}

#[test]
fn options_are_read() {
    let s = parse(
        "Film \"rgb\" \"integer xresolution\" 64 \"integer yresolution\" [ 32 ] \"string filename\" \"out.exr\"\n\
         \"float cropwindow\" [ 0.5 0.25 0 1 ] \"bool savefp16\" false \"float maxcomponentvalue\" 10\n\
         Sampler \"stratified\" \"integer xsamples\" 2 \"integer ysamples\" 3 \"bool jitter\" \"false\"\n\
         PixelFilter \"mitchell\" \"float B\" 0.5\n\
         Integrator \"path\" \"integer maxdepth\" 7 \"bool regularize\" true \"string lightsampler\" \"power\" \"integer lightsamples\" 2\n\
         Option \"seed\" 7\n\
         Camera \"orthographic\" \"float screenwindow\" [-1 1 -2 2] \"float lensradius\" 0.1\n\
         WorldBegin\n",
    );
    let d = &s.desc;
    assert_eq!((d.film.x_resolution, d.film.y_resolution), (64, 32));
    assert_eq!(d.film.filename, "out.exr");
    assert_eq!(d.film.crop_window, [0.25, 0.5, 0.0, 1.0]);
    assert_eq!(d.film.max_component_value, 10.0);
    assert_eq!(
        d.sampler.kind,
        SamplerKind::Stratified {
            x_samples: 2,
            y_samples: 3,
            jitter: false
        }
    );
    assert_eq!(d.sampler.spp, 6);
    assert_eq!(d.sampler.seed, 7);
    assert_eq!(
        d.filter.kind,
        FilterKind::Mitchell {
            b: 0.5,
            c: 1.0 / 3.0
        }
    );
    assert_eq!(d.filter.radius, glam::Vec2::splat(2.0));
    assert_eq!(d.integrator.name, "path");
    assert_eq!(d.integrator.max_depth, 7);
    assert!(d.integrator.regularize);
    assert_eq!(d.integrator.light_sampler, "power");
    assert_eq!(d.integrator.light_samples, 2);
    assert_eq!(d.camera.kind, CameraKind::Orthographic);
    assert_eq!(d.camera.screen_window, Some([-1.0, 1.0, -2.0, 2.0]));
    assert_eq!(d.camera.lens_radius, 0.1);
    assert!(s.warnings.is_empty(), "{:?}", s.warnings);
}

#[test]
fn filter_radius_defaults_per_filter() {
    for (name, r) in [
        ("box", 0.5),
        ("triangle", 2.0),
        ("gaussian", 1.5),
        ("sinc", 4.0),
    ] {
        let s = parse(&format!("PixelFilter \"{name}\"\nWorldBegin\n"));
        assert_eq!(s.desc.filter.radius, glam::Vec2::splat(r), "{name}");
    }
    let s = parse("PixelFilter \"box\" \"float xradius\" 1\nWorldBegin\n");
    assert_eq!(s.desc.filter.radius, glam::Vec2::new(1.0, 0.5));
}

#[test]
fn named_materials_and_material_kinds() {
    let s = parse(
        "WorldBegin\n\
         MakeNamedMaterial \"red\" \"string type\" \"diffuse\" \"rgb reflectance\" [0.8 0.1 0.1]\n\
         MakeNamedMaterial \"gold\" \"string type\" \"conductor\" \"spectrum eta\" \"metal-Au-eta\"\n\
             \"spectrum k\" \"metal-Au-k\" \"float roughness\" 0.1 \"bool remaproughness\" false\n\
         MakeNamedMaterial \"glass\" \"string type\" \"dielectric\" \"spectrum eta\" \"glass-BK7\"\n\
         MakeNamedMaterial \"m\" \"string type\" \"mix\" \"string materials\" [\"red\" \"glass\"] \"float amount\" 0.3\n\
         NamedMaterial \"gold\"\nShape \"sphere\"\n\
         NamedMaterial \"red\"\nShape \"sphere\"\n\
         NamedMaterial \"m\"\nShape \"sphere\"\n\
         Material \"conductor\"\nShape \"sphere\"\n\
         Material \"coateddiffuse\" \"float roughness\" 0.2\nShape \"sphere\"\n",
    );
    let d = &s.desc;
    let mat = |i: usize| &d.materials[d.shapes[i].material as usize];
    assert_eq!(mat(0).name.as_deref(), Some("gold"));
    match &mat(0).kind {
        MaterialKind::Conductor { eta, roughness, .. } => {
            // Au η reduced from pbrt-v4's measured table (spectra.rs).
            assert!((eta.b - 1.56086).abs() < 1e-4, "{eta:?}");
            assert_eq!(
                *roughness,
                Roughness {
                    u: 0.1,
                    v: 0.1,
                    remap: false
                }
            );
        }
        k => panic!("{k:?}"),
    }
    assert_eq!(
        mat(1).kind,
        MaterialKind::Diffuse {
            reflectance: Rgb::new(0.8, 0.1, 0.1)
        }
    );
    match &mat(2).kind {
        MaterialKind::Mix { materials, amount } => {
            assert_eq!(*amount, 0.3);
            assert_eq!(
                d.materials[materials[0] as usize].name.as_deref(),
                Some("red")
            );
            assert_eq!(
                d.materials[materials[1] as usize].name.as_deref(),
                Some("glass")
            );
            assert!(matches!(
                d.materials[materials[1] as usize].kind,
                MaterialKind::Dielectric { eta, .. } if (eta - 1.5168).abs() < 1e-4
            ));
        }
        k => panic!("{k:?}"),
    }
    match &mat(3).kind {
        MaterialKind::Conductor {
            eta,
            k,
            reflectance,
            roughness,
        } => {
            // pbrt-v4's default conductor is copper.
            assert!(
                (eta.r - 0.105134).abs() < 1e-4 && (k.r - 3.27349).abs() < 1e-4,
                "{eta:?} {k:?}"
            );
            assert!(reflectance.is_none());
            assert_eq!(
                *roughness,
                Roughness {
                    u: 0.0,
                    v: 0.0,
                    remap: true
                }
            );
        }
        k => panic!("{k:?}"),
    }
    assert!(
        matches!(mat(4).kind, MaterialKind::CoatedDiffuse { thickness, eta, max_depth: 10, .. } if thickness == 0.01 && eta == 1.5)
    );
    // The named glass is approximated (dispersion): a warning at its parameter.
    assert!(has_warning(&s, "5:54", "dispersion"), "{:?}", s.warnings);
}

#[test]
fn named_material_may_be_defined_after_use() {
    // pbrt-v4 resolves named materials after parsing.
    let s = parse(
        "WorldBegin\nNamedMaterial \"late\"\nShape \"sphere\"\nMakeNamedMaterial \"late\" \"string type\" \"dielectric\"\n",
    );
    assert_eq!(
        s.desc.materials[s.desc.shapes[0].material as usize]
            .name
            .as_deref(),
        Some("late")
    );
}

#[test]
fn unsupported_material_becomes_diffuse_with_a_warning() {
    let s = parse("WorldBegin\n  Material \"hair\" \"float eumelanin\" 1\nShape \"sphere\"\n");
    assert_eq!(
        s.desc.materials[s.desc.shapes[0].material as usize].kind,
        MaterialKind::Diffuse {
            reflectance: Rgb::splat(0.5)
        }
    );
    assert!(
        has_warning(&s, "2:3", "\"hair\" is not supported"),
        "{:?}",
        s.warnings
    );
}

#[test]
fn unused_parameters_are_warnings_with_locations() {
    let s = parse("WorldBegin\nShape \"sphere\" \"float radius\" 2\n   \"float radiuss\" 3\n");
    assert!(
        has_warning(&s, "3:4", "unused parameter \"float radiuss\""),
        "{:?}",
        s.warnings
    );
    assert_eq!(s.warnings.len(), 1);
}

#[test]
fn texture_parameters_refer_to_textures() {
    let s = parse(
        "WorldBegin\nTexture \"t\" \"spectrum\" \"checkerboard\"\nMaterial \"diffuse\" \"texture reflectance\" \"t\"\nShape \"sphere\"\n",
    );
    // The constant stays the default; the texture overrides it per hit.
    assert_eq!(
        s.desc.materials[0].kind,
        MaterialKind::Diffuse {
            reflectance: Rgb::splat(0.5)
        }
    );
    assert_eq!(
        s.desc.materials[0].textures.params,
        vec![("reflectance".to_string(), 0)]
    );
    assert_eq!(s.desc.textures.len(), 1);
    assert_eq!(s.desc.textures[0].ty, TexType::Spectrum);
    assert!(s.warnings.is_empty(), "{:?}", s.warnings);
}

#[test]
fn lights() {
    let s = parse(
        "WorldBegin\nTranslate 0 1 0\n\
         LightSource \"point\" \"rgb I\" [1 2 3] \"point3 from\" [0 0 1] \"float power\" 100\n\
         LightSource \"spot\" \"float coneangle\" 45\n\
         LightSource \"distant\" \"blackbody L\" 6500 \"float scale\" 2\n\
         LightSource \"infinite\" \"rgb L\" [0.5 0.5 0.5]\n\
         LightSource \"goniometric\"\n",
    );
    let l = &s.desc.lights;
    assert_eq!(l.len(), 4);
    assert!(close(l[0].world_from_light.point(Vec3::ZERO), Vec3::Y));
    assert_eq!(
        l[0].kind,
        LightKind::Point {
            i: Rgb::new(1.0, 2.0, 3.0),
            scale: 1.0,
            power: Some(100.0),
            from: Vec3::Z
        }
    );
    match &l[1].kind {
        LightKind::Spot {
            i,
            cone_angle,
            cone_delta,
            to,
            ..
        } => {
            assert_eq!(
                (*i, *cone_angle, *cone_delta, *to),
                (Rgb::splat(1.0), 45.0, 5.0, Vec3::Z)
            )
        }
        k => panic!("{k:?}"),
    }
    match &l[2].kind {
        LightKind::Distant { l, scale, .. } => {
            assert_eq!(*scale, 2.0);
            // 6500 K is close to white, normalised to luminance 1.
            let lum = 0.2126 * l.r + 0.7152 * l.g + 0.0722 * l.b;
            assert!(
                (lum - 1.0).abs() < 1e-3 && (l.r - 1.0).abs() < 0.15,
                "{l:?}"
            );
        }
        k => panic!("{k:?}"),
    }
    assert!(matches!(
        &l[3].kind,
        LightKind::Infinite { filename: None, .. }
    ));
    assert!(has_warning(&s, "7:1", "\"goniometric\" is not supported"));
}

#[test]
fn meshes() {
    let s = parse(
        "WorldBegin\nShape \"trianglemesh\" \"point3 P\" [0 0 0 1 0 0 0 1 0]\n\
         Shape \"trianglemesh\" \"point P\" [0 0 0 1 0 0 1 1 0 0 1 0] \"integer indices\" [0 1 2 0 2 3]\n\
           \"normal N\" [0 0 1 0 0 1 0 0 1 0 0 1] \"point2 uv\" [0 0 1 0 1 1 0 1]\n",
    );
    let ShapeGeom::TriangleMesh(a) = &s.desc.shapes[0].geom else {
        panic!()
    };
    assert_eq!(a.indices, vec![0, 1, 2]);
    let ShapeGeom::TriangleMesh(b) = &s.desc.shapes[1].geom else {
        panic!()
    };
    assert_eq!(b.positions.len(), 4);
    assert_eq!(b.indices, vec![0, 1, 2, 0, 2, 3]);
    assert_eq!(b.normals.len(), 4);
    assert_eq!(b.uvs[2], glam::Vec2::new(1.0, 1.0));
    assert!(s.warnings.is_empty(), "{:?}", s.warnings);
}

#[test]
fn unsupported_shapes_are_skipped_with_a_warning() {
    let s = parse(
        "WorldBegin\n Shape \"curve\" \"point3 P\" [0 0 0 1 1 1 2 2 2 3 3 3]\nShape \"sphere\"\n",
    );
    assert_eq!(s.desc.shapes.len(), 1);
    assert!(has_warning(&s, "2:2", "\"curve\" is not supported"));
}

#[test]
fn include_is_textual_and_relative_to_the_base_dir() {
    let dir = std::env::temp_dir().join(format!("glint-pbrt-inc-{}", std::process::id()));
    std::fs::create_dir_all(dir.join("sub")).unwrap();
    // Nested includes resolve against the main directory too (pbrt-v4's search directory).
    std::fs::write(
        dir.join("sub/a.pbrt"),
        "Translate 1 0 0\nInclude \"sub/b.pbrt\"\n",
    )
    .unwrap();
    std::fs::write(
        dir.join("sub/b.pbrt"),
        "Shape \"sphere\" \"float radius\"\n",
    )
    .unwrap();
    let s = parse_pbrt_str(
        "WorldBegin\nAttributeBegin\nInclude \"sub/a.pbrt\" 3\nAttributeEnd\nShape \"disk\"\n",
        "main.pbrt",
        &dir,
    )
    .unwrap();
    // The parameter list runs on across the end of the included file, as in pbrt-v4.
    assert!(matches!(
        s.desc.shapes[0].geom,
        ShapeGeom::Sphere { radius: 3.0, .. }
    ));
    assert!(close(
        s.desc.shapes[0].world_from_object.point(Vec3::ZERO),
        Vec3::X
    ));
    assert_eq!(
        &*s.desc.shapes[0].loc.file,
        dir.join("sub/b.pbrt").display().to_string()
    );
    assert!(s.desc.shapes[1].world_from_object.is_identity());
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn object_instances_share_one_definition() {
    // pbrt-v4: the shapes keep the CTM of their definition; the instance adds the CTM at
    // ObjectInstance (renderFromInstance). Nothing is copied into the world's shape list.
    let s = parse(
        "WorldBegin\nObjectBegin \"o\"\nTranslate 1 0 0\nShape \"sphere\"\nObjectEnd\n\
         Translate 0 5 0\nObjectInstance \"o\"\nTranslate 0 5 0\nObjectInstance \"o\"\n",
    );
    assert!(s.desc.shapes.is_empty());
    assert_eq!(s.desc.objects.len(), 1);
    assert_eq!(s.desc.objects[0].name, "o");
    assert_eq!(s.desc.objects[0].shapes.len(), 1);
    let obj = &s.desc.objects[0].shapes[0].world_from_object;
    assert_eq!(s.desc.instances.len(), 2);
    for (inst, y) in s.desc.instances.iter().zip([5.0, 10.0]) {
        assert_eq!(inst.object, 0);
        let p = inst.world_from_instance.point(obj.point(Vec3::ZERO));
        assert!(close(p, Vec3::new(1.0, y, 0.0)), "{p}");
    }
}

#[test]
fn object_instance_may_precede_its_definition() {
    // pbrt-v4 resolves instance uses after parsing, so forward references are legal.
    let s = parse(
        "WorldBegin\nObjectInstance \"later\"\nObjectBegin \"later\"\nShape \"sphere\"\nObjectEnd\n",
    );
    assert_eq!(s.desc.instances.len(), 1);
    assert_eq!(s.desc.objects.len(), 1);
}

#[test]
fn object_shapes_resolve_named_materials_defined_later() {
    let s = parse(
        "WorldBegin\nObjectBegin \"o\"\nNamedMaterial \"m\"\nShape \"sphere\"\nObjectEnd\n\
         MakeNamedMaterial \"m\" \"string type\" \"conductor\"\nObjectInstance \"o\"\n",
    );
    let m = s.desc.objects[0].shapes[0].material as usize;
    assert!(matches!(
        s.desc.materials[m].kind,
        MaterialKind::Conductor { .. }
    ));
}

#[test]
fn attribute_sets_shape_defaults() {
    let s = parse("WorldBegin\nAttribute \"shape\" \"float radius\" 0.25\nShape \"sphere\"\nShape \"sphere\" \"float radius\" 2\nShape \"disk\"\n");
    assert!(matches!(
        s.desc.shapes[0].geom,
        ShapeGeom::Sphere { radius: 0.25, .. }
    ));
    assert!(matches!(
        s.desc.shapes[1].geom,
        ShapeGeom::Sphere { radius: 2.0, .. }
    ));
    assert!(matches!(
        s.desc.shapes[2].geom,
        ShapeGeom::Disk { radius: 0.25, .. }
    ));
    assert!(s.warnings.is_empty(), "{:?}", s.warnings);
}

#[test]
fn unsupported_directives_are_consumed_and_warned() {
    let s = parse(
        "ColorSpace \"aces2065-1\"\nOption \"disablepixeljitter\" true\nMakeNamedMedium \"fog\" \"string type\" \"homogeneous\" \"rgb sigma_a\" [1 1 1]\n\
         TransformTimes 0 1\nWorldBegin\nMediumInterface \"fog\" \"\"\nActiveTransform EndTime\nTranslate 5 0 0\nActiveTransform All\n\
         Texture \"c\" \"float\" \"checkerboard\" \"float uscale\" 4\nShape \"sphere\" \"texture alpha\" \"c\"\nWorldEnd\n",
    );
    assert_eq!(s.desc.shapes.len(), 1);
    // The texture and the alpha that uses it are supported now.
    assert_eq!(s.desc.shapes[0].alpha, Some(TexInput::Texture(0)));
    // EndTime-only transforms do not change the (start-time) CTM.
    assert!(s.desc.shapes[0].world_from_object.is_identity());
    // Media are supported now: the sphere has the fog inside.
    assert_eq!(s.desc.media.len(), 1);
    assert_eq!(s.desc.shapes[0].media.inside, Some(0));
    assert_eq!(s.desc.shapes[0].media.outside, None);
    for at in ["1:1", "2:1", "4:1", "7:1", "12:1"] {
        assert!(
            s.warnings
                .iter()
                .any(|w| w.to_string().starts_with(&format!("t.pbrt:{at}: warning:"))),
            "no warning at {at}: {:#?}",
            s.warnings
        );
    }
}

#[test]
fn comments_escapes_and_bare_values() {
    let s = parse(
        "# comment\nFilm \"rgb\" # trailing\n  \"string filename\" \"a\\\"b\\\\c.exr\" \"integer xresolution\" 10\nWorldBegin#no space\n",
    );
    assert_eq!(s.desc.film.filename, "a\"b\\c.exr");
    assert_eq!(s.desc.film.x_resolution, 10);
}

#[test]
fn locations_are_recorded() {
    let s = parse("WorldBegin\n\n   Shape \"sphere\"\nLightSource \"point\"\n");
    assert_eq!(
        (s.desc.shapes[0].loc.line, s.desc.shapes[0].loc.col),
        (3, 4)
    );
    assert_eq!(
        (s.desc.lights[0].loc.line, s.desc.lights[0].loc.col),
        (4, 1)
    );
    assert_eq!(&*s.desc.lights[0].loc.file, "t.pbrt");
}

#[test]
fn spectrum_files_are_read_relative_to_the_scene_directory() {
    let dir = std::env::temp_dir().join(format!("glint-pbrt-spd-{}", std::process::id()));
    std::fs::create_dir_all(dir.join("spd")).unwrap();
    // A constant reflectance of 0.25 over the visible range, with comments (pbrt-v4 format).
    std::fs::write(
        dir.join("spd/quarter.spd"),
        "# wavelength value\n360 0.25\n500 0.25 # mid\n830 0.25\n",
    )
    .unwrap();
    std::fs::write(dir.join("spd/odd.spd"), "400 1 500\n").unwrap();
    std::fs::write(dir.join("spd/bad.spd"), "400 1\n500 x\n").unwrap();
    let src = |f: &str| {
        format!("WorldBegin\nMaterial \"diffuse\" \"spectrum reflectance\" \"spd/{f}\"\nShape \"sphere\"\n")
    };
    let s = parse_pbrt_str(&src("quarter.spd"), "t.pbrt", &dir).unwrap();
    let m = &s.desc.materials[s.desc.shapes[0].material as usize];
    match &m.kind {
        MaterialKind::Diffuse { reflectance } => {
            for c in [reflectance.r, reflectance.g, reflectance.b] {
                assert!((c - 0.25).abs() < 1e-3, "{reflectance:?}");
            }
        }
        k => panic!("{k:?}"),
    }
    for (f, want) in [
        ("odd.spd", "found 3 numbers"),
        ("bad.spd", "line 2: expected a number"),
        ("missing.spd", "missing.spd"),
    ] {
        let e = match parse_pbrt_str(&src(f), "t.pbrt", &dir) {
            Ok(_) => panic!("{f} should be an error"),
            Err(e) => e.to_string(),
        };
        assert!(e.starts_with("t.pbrt:2:"), "{e}");
        assert!(e.contains(want), "{f}: {e}");
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn media_follow_pbrt_v4() {
    let s = parse(
        "MediumInterface \"\" \"air\"\nCamera \"perspective\"\n\
         Integrator \"sppm\" \"float radius\" 0.05 \"integer photonsperiteration\" 1000 \"integer seed\" 7\n\
         WorldBegin\n\
         MakeNamedMedium \"air\" \"string type\" \"homogeneous\" \"rgb sigma_a\" [0.1 0.2 0.3]\n\
           \"rgb sigma_s\" [1 2 3] \"float scale\" 2 \"float g\" 0.5 \"rgb Le\" [1 1 1] \"float Lescale\" 3\n\
         MakeNamedMedium \"dflt\" \"string type\" \"homogeneous\"\n\
         MakeNamedMedium \"vdb\" \"string type\" \"nanovdb\" \"string filename\" \"x.nvdb\"\n\
         MediumInterface \"dflt\"\nShape \"sphere\"\n\
         AttributeBegin MediumInterface \"air\" \"vdb\" Shape \"disk\" AttributeEnd\n\
         Shape \"cylinder\"\n",
    );
    let d = &s.desc;
    assert_eq!(d.media.len(), 2);
    let MediumKind::Homogeneous {
        sigma_a,
        sigma_s,
        g,
        le,
    } = d.media[0].kind;
    assert_eq!(
        (sigma_a, sigma_s, g),
        (Rgb::new(0.2, 0.4, 0.6), Rgb::new(2.0, 4.0, 6.0), 0.5)
    );
    assert_eq!(le, Rgb::splat(3.0));
    // pbrt-v4's defaults: σ_a = σ_s = 1, no emission.
    let MediumKind::Homogeneous {
        sigma_a,
        sigma_s,
        le,
        ..
    } = d.media[1].kind;
    assert_eq!(
        (sigma_a, sigma_s, le),
        (Rgb::splat(1.0), Rgb::splat(1.0), Rgb::BLACK)
    );
    // The camera's medium is named before it is defined; one name is both sides; a
    // NanoVDB medium is vacuum, with a warning where it is defined.
    assert_eq!(d.camera.medium, Some(0));
    assert_eq!(
        d.shapes[0].media,
        MediumInterfaceDesc {
            inside: Some(1),
            outside: Some(1)
        }
    );
    assert!(!d.shapes[0].media.is_transition());
    assert_eq!(
        d.shapes[1].media,
        MediumInterfaceDesc {
            inside: Some(0),
            outside: None
        }
    );
    assert_eq!(
        d.shapes[2].media.inside,
        Some(1),
        "AttributeEnd restores the interface"
    );
    assert!(has_warning(&s, "8:1", "rendered as vacuum"));
    // SPPM's parameters.
    assert_eq!(d.integrator.radius, 0.05);
    assert_eq!(d.integrator.photons_per_iteration, 1000);
    assert_eq!(d.integrator.seed, 7);
}

#[test]
fn medium_presets_replace_sigma_as_in_pbrt_v4() {
    let s = parse(
        "WorldBegin\n\
         MakeNamedMedium \"skin\" \"string type\" \"homogeneous\" \"string preset\" \"Skin1\"\n\
           \"float scale\" 10 \"rgb sigma_a\" [9 9 9]\n\
         MakeNamedMedium \"odd\" \"string type\" \"homogeneous\" \"string preset\" \"Jelly\"\n\
           \"rgb sigma_s\" [0.5 0.5 0.5]\n",
    );
    // Jensen et al. 2001's skin 1 (mm⁻¹) times the scale; a given sigma_a yields to it.
    let MediumKind::Homogeneous {
        sigma_a, sigma_s, ..
    } = s.desc.media[0].kind;
    let close = |a: Rgb, b: Rgb| (a.r - b.r).abs() + (a.g - b.g).abs() + (a.b - b.b).abs() < 1e-5;
    assert!(close(sigma_a, Rgb::new(0.32, 1.7, 4.8)), "{sigma_a:?}");
    assert!(close(sigma_s, Rgb::new(7.4, 8.8, 10.1)), "{sigma_s:?}");
    // An unknown preset: warned, and the parameters (or defaults) apply.
    let MediumKind::Homogeneous {
        sigma_a, sigma_s, ..
    } = s.desc.media[1].kind;
    assert_eq!((sigma_a, sigma_s), (Rgb::splat(1.0), Rgb::splat(0.5)));
    assert!(
        has_warning(&s, "4:51", "unknown \"preset\" \"Jelly\""),
        "{:?}",
        s.warnings
    );
}
