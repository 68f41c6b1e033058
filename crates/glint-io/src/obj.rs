//! Wavefront OBJ/MTL meshes (via `tobj`), as mesh-only scenes: groups become shapes, MTL
//! materials map onto glint's.

use crate::defaults;
use crate::error::{SceneError, Warning};
use crate::pbrt::LoadedScene;
use glam::{Vec2, Vec3};
use glint::desc::{
    AreaLightDesc, FilterFunction, MappingDesc, MaterialDesc, MaterialKind, MaterialTextures,
    Roughness, SceneDesc, ShapeDesc, ShapeGeom, SourceLoc, TexImage, TexInput, TexType,
    TextureDesc, TextureKind, TriangleMeshDesc, WrapMode,
};
use glint::math::{Rgb, Transform};
use std::path::Path;

/// Maps an MTL material to glint's closest: emissive (Ke) surfaces get an area light,
/// glass (illum 4, 6, 7, 9) becomes a dielectric with index Ni, glossy ones
/// (Ks > 0) a coated diffuse with Blinn–Phong exponent Ns turned into a GGX α, else diffuse Kd.
/// MTL `map_Kd`: an sRGB image texture over the mesh uvs (OBJ's v already runs up, as
/// pbrt's), multiplied by Kd; it drives the reflectance of diffuse and coated materials.
/// A map that cannot be read is a warning, and Kd alone is used.
fn diffuse_map(
    m: &tobj::Material,
    kind: &MaterialKind,
    obj_path: &Path,
    loc: &SourceLoc,
    desc: &mut SceneDesc,
    w: &mut Vec<Warning>,
) -> MaterialTextures {
    let mut t = MaterialTextures::default();
    let Some(file) = &m.diffuse_texture else {
        return t;
    };
    if !matches!(
        kind,
        MaterialKind::Diffuse { .. } | MaterialKind::CoatedDiffuse { .. }
    ) {
        w.push(Warning::new(
            loc.clone(),
            format!("material \"{}\": map_Kd \"{file}\" ignored (the material has no diffuse reflectance)", m.name),
        ));
        return t;
    }
    // MTL options ("-o", "-s", …) before the file name are not supported: the last word is
    // the file.
    let name = file.split_whitespace().last().unwrap_or(file);
    let path = obj_path.parent().unwrap_or(Path::new(".")).join(name);
    let img = match crate::image::read_texture_image(&path, crate::image::ColorEncoding::Srgb) {
        Ok(img) => img,
        Err(e) => {
            w.push(Warning::new(
                loc.clone(),
                format!("material \"{}\": map_Kd not loaded ({e}); using Kd", m.name),
            ));
            return t;
        }
    };
    let kd = m.diffuse.unwrap_or([1.0; 3]);
    let rgb: Vec<f32> = img
        .data
        .chunks_exact(3)
        .flat_map(|c| [c[0] * kd[0], c[1] * kd[1], c[2] * kd[2]])
        .collect();
    desc.textures.push(TextureDesc {
        name: format!("{} map_Kd", m.name),
        ty: TexType::Spectrum,
        kind: TextureKind::ImageMap {
            mapping: MappingDesc::default(),
            filename: path.display().to_string(),
            image: std::sync::Arc::new(TexImage {
                width: img.width,
                height: img.height,
                rgb,
                alpha: None,
            }),
            filter: FilterFunction::Bilinear,
            max_anisotropy: 8.0,
            wrap: WrapMode::Repeat,
            scale: 1.0,
            invert: false,
        },
        world_from_texture: Transform::IDENTITY,
        loc: loc.clone(),
    });
    t.params
        .push(("reflectance".into(), desc.textures.len() as u32 - 1));
    t
}

/// An MTL map statement's argument: its options, then the file name (the last word).
/// Returns the file and the `-bm` multiplier; other options are warned about and ignored.
fn map_args(
    arg: &str,
    statement: &str,
    material: &str,
    loc: &SourceLoc,
    w: &mut Vec<Warning>,
) -> (String, f32) {
    let words: Vec<&str> = arg.split_whitespace().collect();
    let (file, opts) = words
        .split_last()
        .map(|(f, o)| (f.to_string(), o))
        .unwrap_or_default();
    let mut bm = 1.0;
    let mut i = 0;
    while i < opts.len() {
        if opts[i] == "-bm" {
            match opts.get(i + 1).and_then(|v| v.parse::<f32>().ok()) {
                Some(v) if v.is_finite() => bm = v,
                _ => w.push(Warning::new(
                    loc.clone(),
                    format!("material \"{material}\": {statement}: -bm needs a number; 1 is used"),
                )),
            }
            i += 2;
        } else {
            w.push(Warning::new(
                loc.clone(),
                format!(
                    "material \"{material}\": {statement}: option \"{}\" is not supported; ignored",
                    opts[i]
                ),
            ));
            // Skip the option's values (numbers, or on/off words).
            i += 1;
            while let Some(v) = opts.get(i) {
                if v.starts_with('-') && v.parse::<f32>().is_err() {
                    break;
                }
                i += 1;
            }
        }
    }
    (file, bm)
}

/// MTL `bump` / `map_bump` (a height map, `-bm` its multiplier) → glint's bump map, pbrt-v4's
/// "displacement": a float image texture read linearly (heights are data, not colour)
/// times `-bm`, whose value is the offset along the normal in scene units (pbrt-v4
/// `BumpMap`, the uv-space finite difference of that height). pbrt-v4's "imagemap" would
/// sRGB-decode a PNG unless told `"encoding" "linear"`; MTL gives no encoding and its
/// heights are data, so they are read as if `"encoding" "linear"` were given.
/// MTL `norm` / `map_Kn` → glint's normal map (pbrt-v4 "normalmap", linear RGB in the
/// (∂p/∂u, n × ∂p/∂u, n) frame).
/// A normal map wins over a bump map, as in pbrt-v4. Unreadable images are warnings.
fn bump_and_normal_maps(
    m: &tobj::Material,
    obj_path: &Path,
    loc: &SourceLoc,
    desc: &mut SceneDesc,
    t: &mut MaterialTextures,
    w: &mut Vec<Warning>,
) {
    let dir = obj_path.parent().unwrap_or(Path::new("."));
    let read = |stmt: &str, arg: &str, w: &mut Vec<Warning>| {
        let (file, bm) = map_args(arg, stmt, &m.name, loc, w);
        let path = dir.join(&file);
        match crate::image::read_texture_image(&path, crate::image::ColorEncoding::Linear) {
            Ok(img) => Some((path, img, bm)),
            Err(e) => {
                w.push(Warning::new(
                    loc.clone(),
                    format!(
                        "material \"{}\": {stmt} \"{file}\" not loaded ({e}); ignored",
                        m.name
                    ),
                ));
                None
            }
        }
    };
    let norm = ["norm", "map_Kn"]
        .into_iter()
        .find_map(|k| m.unknown_param.get(k).map(|v| (k, v)));
    if let Some((stmt, arg)) = norm {
        if let Some((_, img, _)) = read(stmt, arg, w) {
            t.normal_map = Some(std::sync::Arc::new(TexImage {
                width: img.width,
                height: img.height,
                rgb: img.data,
                alpha: None,
            }));
        }
    }
    let Some(arg) = &m.normal_texture else {
        return;
    };
    if t.normal_map.is_some() {
        w.push(Warning::new(
            loc.clone(),
            format!(
                "material \"{}\": bump map ignored (its normal map wins)",
                m.name
            ),
        ));
        return;
    }
    let Some((path, img, bm)) = read("bump", arg, w) else {
        return;
    };
    desc.textures.push(TextureDesc {
        name: format!("{} bump", m.name),
        ty: TexType::Float,
        kind: TextureKind::ImageMap {
            mapping: MappingDesc::default(),
            filename: path.display().to_string(),
            image: std::sync::Arc::new(TexImage {
                width: img.width,
                height: img.height,
                rgb: img.data,
                alpha: None,
            }),
            filter: FilterFunction::Bilinear,
            max_anisotropy: 8.0,
            wrap: WrapMode::Repeat,
            scale: bm,
            invert: false,
        },
        world_from_texture: Transform::IDENTITY,
        loc: loc.clone(),
    });
    t.displacement = Some(desc.textures.len() as u32 - 1);
}

/// MTL dissolve → the shape's pbrt-v4 "alpha" (`None`: opaque). `d` (1 opaque, 0 gone;
/// `Tr` = 1 − d where `d` is absent, `d` winning when both are given) is a constant
/// alpha; `map_d` a float texture that the MTL spec says "is multiplied by the d value".
/// The map's value is its own alpha channel where the image has one (as Blender's OBJ
/// importer, which links the map_d image's Alpha output to the BSDF's alpha), otherwise
/// its first (grey) channel (as three.js `MTLLoader`, whose `alphaMap` reads the
/// texture's colour — its green channel, the same for grey maps — never its alpha; the
/// first channel is what pbrt-v4's float lookups read); either way linearly, as data. On glass
/// (illum 4, 6, 7, 9, a dielectric) `d` is the glass's see-through look, which the
/// dielectric renders already: it is not applied as a cut-out there (map_d still is).
fn material_alpha(
    m: &tobj::Material,
    kind: &MaterialKind,
    obj_path: &Path,
    loc: &SourceLoc,
    desc: &mut SceneDesc,
    w: &mut Vec<Warning>,
) -> Option<TexInput> {
    let tr = m
        .unknown_param
        .get("Tr")
        .map(|v| (v, v.trim().parse::<f32>().map(|t| 1.0 - t)));
    let d = match (m.dissolve, tr) {
        (Some(d), _) => Some(d),
        (None, Some((_, Ok(d)))) => Some(d),
        (None, Some((v, Err(_)))) => {
            w.push(Warning::new(
                loc.clone(),
                format!(
                    "material \"{}\": Tr \"{v}\" is not a number; ignored",
                    m.name
                ),
            ));
            None
        }
        (None, None) => None,
    };
    let d = match d {
        Some(d) if !d.is_finite() => {
            w.push(Warning::new(
                loc.clone(),
                format!(
                    "material \"{}\": dissolve {d} is not finite; ignored",
                    m.name
                ),
            ));
            1.0
        }
        Some(d) => d.clamp(0.0, 1.0),
        None => 1.0,
    };
    let d = if matches!(kind, MaterialKind::Dielectric { .. }) {
        1.0
    } else {
        d
    };
    let constant = (d < 1.0).then(|| TexInput::float(d));
    let Some(arg) = &m.dissolve_texture else {
        return constant;
    };
    let (file, _) = map_args(arg, "map_d", &m.name, loc, w);
    let path = obj_path.parent().unwrap_or(Path::new(".")).join(&file);
    let (img, alpha) = match crate::image::read_texture_image_with_alpha(
        &path,
        crate::image::ColorEncoding::Linear,
    ) {
        Ok(r) => r,
        Err(e) => {
            w.push(Warning::new(
                loc.clone(),
                format!(
                    "material \"{}\": map_d \"{file}\" not loaded ({e}); ignored",
                    m.name
                ),
            ));
            return constant;
        }
    };
    let plane = alpha.unwrap_or_else(|| img.data.iter().step_by(3).copied().collect());
    if crate::image::is_opaque(&plane) {
        return constant;
    }
    desc.textures.push(TextureDesc {
        name: format!("{} map_d", m.name),
        ty: TexType::Float,
        kind: TextureKind::ImageAlpha {
            mapping: MappingDesc::default(),
            filename: path.display().to_string(),
            // Only the alpha plane is kept: one float per texel.
            image: std::sync::Arc::new(TexImage {
                width: img.width,
                height: img.height,
                rgb: Vec::new(),
                alpha: Some(plane),
            }),
            filter: FilterFunction::Bilinear,
            max_anisotropy: 8.0,
            wrap: WrapMode::Repeat,
            scale: d,
            cutoff: None,
        },
        world_from_texture: Transform::IDENTITY,
        loc: loc.clone(),
    });
    Some(TexInput::Texture(desc.textures.len() as u32 - 1))
}

fn map_material(
    m: &tobj::Material,
    loc: &SourceLoc,
    w: &mut Vec<Warning>,
) -> (MaterialKind, Option<Rgb>) {
    let rgb = |a: Option<[f32; 3]>, d: f32| a.map(Rgb::from_array).unwrap_or(Rgb::splat(d));
    let kd = rgb(m.diffuse, 0.5).map(|x| x.clamp(0.0, 1.0));
    let ks = rgb(m.specular, 0.0);
    let ke = m.unknown_param.get("Ke").and_then(|s| {
        let v: Vec<f32> = s
            .split_whitespace()
            .filter_map(|x| x.parse().ok())
            .collect();
        (v.len() == 3).then(|| Rgb::new(v[0], v[1], v[2]))
    });
    // glint's glossy stand-in (coated diffuse) has no specular colour to texture.
    if let Some(t) = &m.specular_texture {
        w.push(Warning::new(
            loc.clone(),
            format!(
                "material \"{}\": map_Ks \"{t}\" ignored (the coated diffuse it becomes has no specular colour)",
                m.name
            ),
        ));
    }
    let illum = m.illumination_model.unwrap_or(2);
    // `d` < 1 is a dissolve (a cut-out alpha, `material_alpha`), not glass.
    let kind = if matches!(illum, 4 | 6 | 7 | 9) {
        MaterialKind::Dielectric {
            eta: m.optical_density.unwrap_or(1.5).max(1.0),
            roughness: Roughness {
                u: 0.0,
                v: 0.0,
                remap: false,
            },
        }
    } else if ks.max_component() > 0.0 && illum >= 2 {
        let ns = m.shininess.unwrap_or(0.0).max(0.0);
        // Walter et al. 2007: a Blinn–Phong exponent n matches a microfacet α ≈ sqrt(2/(n+2)).
        let alpha = (2.0 / (ns + 2.0)).sqrt();
        MaterialKind::CoatedDiffuse {
            reflectance: kd,
            albedo: Rgb::BLACK,
            g: 0.0,
            thickness: 0.01,
            eta: 1.5,
            roughness: Roughness {
                u: alpha,
                v: alpha,
                remap: false,
            },
            max_depth: 10,
            n_samples: 1,
        }
    } else {
        MaterialKind::Diffuse { reflectance: kd }
    };
    (kind, ke.filter(|e| e.max_component() > 0.0))
}

pub fn load_obj(path: &Path) -> Result<LoadedScene, SceneError> {
    let opts = tobj::LoadOptions {
        triangulate: true,
        single_index: true,
        ignore_points: true,
        ignore_lines: true,
    };
    let (models, materials) = tobj::load_obj(path, &opts)
        .map_err(|e| SceneError::file(path, format!("cannot read OBJ: {e}")))?;
    let file: std::sync::Arc<str> = path.display().to_string().into();
    let loc = SourceLoc::new(file.clone(), 1, 1);
    let mut warnings = Vec::new();
    let mut desc = SceneDesc::default();
    desc.materials.push(MaterialDesc {
        name: None,
        kind: MaterialKind::default(),
        loc: loc.clone(),
        textures: Default::default(),
    });
    let mut emitters = vec![None];
    let mut alphas = vec![None];
    match materials {
        Ok(ms) => {
            for m in &ms {
                let (kind, ke) = map_material(m, &loc, &mut warnings);
                let mut textures = diffuse_map(m, &kind, path, &loc, &mut desc, &mut warnings);
                bump_and_normal_maps(m, path, &loc, &mut desc, &mut textures, &mut warnings);
                alphas.push(material_alpha(
                    m,
                    &kind,
                    path,
                    &loc,
                    &mut desc,
                    &mut warnings,
                ));
                desc.materials.push(MaterialDesc {
                    name: Some(m.name.clone()),
                    kind,
                    loc: loc.clone(),
                    textures,
                });
                emitters.push(ke);
            }
        }
        Err(e) => warnings.push(Warning::new(
            loc.clone(),
            format!("materials not loaded ({e}); using diffuse 0.5"),
        )),
    }
    for model in &models {
        let m = &model.mesh;
        if m.positions.is_empty() || m.indices.is_empty() {
            continue;
        }
        let nv = m.positions.len() / 3;
        let positions: Vec<Vec3> = m
            .positions
            .chunks_exact(3)
            .map(|p| Vec3::new(p[0], p[1], p[2]))
            .collect();
        if positions.iter().any(|p| !p.is_finite()) {
            return Err(SceneError::file(
                path,
                format!("object \"{}\" has a non-finite vertex position", model.name),
            ));
        }
        let normals = if m.normals.len() == 3 * nv {
            m.normals
                .chunks_exact(3)
                .map(|n| Vec3::new(n[0], n[1], n[2]))
                .collect()
        } else {
            vec![]
        };
        let uvs = if m.texcoords.len() == 2 * nv {
            m.texcoords
                .chunks_exact(2)
                .map(|t| Vec2::new(t[0], t[1]))
                .collect()
        } else {
            vec![]
        };
        if let Some(&bad) = m.indices.iter().find(|&&i| i as usize >= nv) {
            return Err(SceneError::file(
                path,
                format!(
                    "object \"{}\": vertex index {bad} out of range ({nv} vertices)",
                    model.name
                ),
            ));
        }
        let material = m
            .material_id
            .map(|i| i as u32 + 1)
            .filter(|&i| (i as usize) < desc.materials.len())
            .unwrap_or(0);
        let area_light = emitters[material as usize].map(|l| AreaLightDesc {
            l,
            scale: 1.0,
            two_sided: false,
            power: None,
            image: None,
            loc: loc.clone(),
        });
        desc.shapes.push(ShapeDesc {
            geom: ShapeGeom::TriangleMesh(TriangleMeshDesc {
                tangents: Vec::new(),
                positions,
                normals,
                uvs,
                indices: m.indices.clone(),
            }),
            world_from_object: Transform::IDENTITY,
            reverse_orientation: false,
            material,
            area_light,
            loc: loc.clone(),
            alpha: alphas[material as usize].clone(),
            media: Default::default(),
        });
    }
    if desc.shapes.is_empty() {
        return Err(SceneError::file(path, "the OBJ file contains no triangles"));
    }
    defaults::complete(&mut desc, false, &mut warnings, &loc);
    Ok(LoadedScene { desc, warnings })
}

/// A PLY mesh on its own, with a default camera and light.
pub fn load_ply_scene(path: &Path) -> Result<LoadedScene, SceneError> {
    Ok(bare_mesh_scene(path, crate::ply::read_ply(path)?))
}

/// A raw little-endian `.mesh` benchmark file (`rawmesh.rs`: positions and indices) as a
/// bare mesh scene, so that `glint info` and `glint render` take the benchmark meshes too.
pub fn load_raw_mesh_scene(path: &Path) -> Result<LoadedScene, SceneError> {
    let raw = crate::rawmesh::read_mesh(path).map_err(|e| SceneError::file(path, e.message))?;
    let mesh = TriangleMeshDesc {
        positions: raw.positions,
        normals: Vec::new(),
        uvs: Vec::new(),
        indices: raw.indices,
        tangents: Vec::new(),
    };
    Ok(bare_mesh_scene(path, mesh))
}

/// One mesh with the default material, camera and lights (`defaults::complete`).
fn bare_mesh_scene(path: &Path, mesh: TriangleMeshDesc) -> LoadedScene {
    let loc = SourceLoc::new(path.display().to_string(), 1, 1);
    let mut desc = SceneDesc::default();
    desc.materials.push(MaterialDesc {
        name: None,
        kind: MaterialKind::default(),
        loc: loc.clone(),
        textures: Default::default(),
    });
    desc.shapes.push(ShapeDesc {
        geom: ShapeGeom::TriangleMesh(mesh),
        world_from_object: Transform::IDENTITY,
        reverse_orientation: false,
        material: 0,
        area_light: None,
        loc: loc.clone(),
        alpha: None,
        media: Default::default(),
    });
    let mut warnings = Vec::new();
    defaults::complete(&mut desc, false, &mut warnings, &loc);
    LoadedScene { desc, warnings }
}
