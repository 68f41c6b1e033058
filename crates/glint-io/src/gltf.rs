//! glTF 2.0 scenes (`.gltf`, `.glb`, via the `gltf` crate): the node hierarchy with its
//! transforms, triangle meshes, metallic-roughness materials mapped onto glint's BSDFs,
//! cameras and KHR_lights_punctual. Without a camera or light, defaults are added and said.

use crate::defaults;
use crate::error::{SceneError, Warning};
use crate::pbrt::LoadedScene;
use glam::{Mat4, Vec2, Vec3};
use glint::desc::{
    AreaLightDesc, CameraDesc, CameraKind, FilterFunction, InstanceDesc, LightDesc, LightKind,
    MappingDesc, MaterialDesc, MaterialKind, MaterialTextures, NormalMapLookup, ObjectDesc,
    Roughness, SceneDesc, ShapeDesc, ShapeGeom, SourceLoc, TexImage, TexInput, TexType,
    TextureDesc, TextureKind, TriangleMeshDesc, WrapMode,
};
use glint::math::{Rgb, Transform};
use std::path::Path;

struct Ctx<'a> {
    buffers: &'a [gltf::buffer::Data],
    images: &'a [gltf::image::Data],
    desc: SceneDesc,
    warnings: Vec<Warning>,
    loc: SourceLoc,
    /// glTF material index → glint material index (+ emission, + alpha), filled lazily.
    materials: Vec<Option<MaterialUse>>,
    default_material: Option<u32>,
    camera: Option<CameraDesc>,
    /// Whether the BLEND-is-stochastic note was given (once per file).
    blend_noted: bool,
    /// How each mesh is drawn: set up front from the node count, settled at first use.
    mesh_sharing: Vec<MeshSharing>,
}

/// What a primitive takes from its glTF material.
#[derive(Clone)]
struct MaterialUse {
    material: u32,
    emission: Option<Rgb>,
    /// emissiveTexture × emissiveFactor (linear), the area light's emission image; the
    /// light's scale is then the emissive strength.
    emission_image: Option<std::sync::Arc<TexImage>>,
    /// The shape's pbrt-v4 "alpha" (`None`: opaque).
    alpha: Option<TexInput>,
}

#[derive(Clone, Copy, PartialEq)]
enum MeshSharing {
    /// Drawn by one node: copied into the world.
    Single,
    /// Drawn by several nodes, not yet built.
    Shared,
    /// Built once as this object; every node instances it.
    Object(u32),
    /// Shared but emissive: copied per node (instances carry no area lights).
    Copies,
}

/// glTF `normalTexture` texels as glint's normal map: the tangent-space normal
/// n = 2·rgb − 1 with x, y scaled by `normalTexture.scale` (glTF 2.0 §3.9.3:
/// scaledNormal = normalize((2·rgb − 1) · (scale, scale, 1))), stored re-encoded as
/// (n + 1)/2 without clamping. The map normalizes after its bilinear lookup and the
/// scale is linear, so baking it into the texels is exact.
fn normal_texel(p: [f32; 4], scale: f32) -> [f32; 3] {
    let (x, y) = (scale * (2.0 * p[0] - 1.0), scale * (2.0 * p[1] - 1.0));
    [0.5 + 0.5 * x, 0.5 + 0.5 * y, p[2]]
}

/// An 8-bit glTF image as `TexImage`, each pixel's (R, G, B, A) in [0, 1] (sRGB-decoded
/// when `srgb`) mapped through `f`. `None` for other pixel formats. Two-channel images
/// are grey+alpha PNGs (the `gltf` crate decodes `LumaA8` as `R8G8`). With `keep_alpha`
/// the raw alpha (A/255: coverage, never sRGB-decoded) is kept as `TexImage::alpha`
/// unless it is all ones.
fn convert_image(
    img: &gltf::image::Data,
    srgb: bool,
    keep_alpha: bool,
    f: impl Fn([f32; 4]) -> [f32; 3],
) -> Option<TexImage> {
    use gltf::image::Format;
    let ch = match img.format {
        Format::R8 => 1,
        Format::R8G8 => 2,
        Format::R8G8B8 => 3,
        Format::R8G8B8A8 => 4,
        _ => return None,
    };
    let n = img.width as usize * img.height as usize;
    if n == 0 || img.pixels.len() < n * ch {
        return None;
    }
    let table: Vec<f32> = (0..256)
        .map(|i| {
            let v = i as f32 / 255.0;
            if srgb {
                crate::image::srgb_decode(v)
            } else {
                v
            }
        })
        .collect();
    // Colour channels per pixel: grey (1, 2) or RGB (3, 4); alpha is the last of 2 or 4.
    let colour = if ch <= 2 { 1 } else { 3 };
    let has_alpha = ch == 2 || ch == 4;
    let mut rgb = Vec::with_capacity(3 * n);
    let mut alpha = Vec::with_capacity(if keep_alpha && has_alpha { n } else { 0 });
    for px in img.pixels.chunks_exact(ch).take(n) {
        let g = |c: usize| table[px[c.min(colour - 1)] as usize];
        // Alpha is never sRGB-encoded.
        let a = if has_alpha {
            px[ch - 1] as f32 / 255.0
        } else {
            1.0
        };
        if keep_alpha && has_alpha {
            alpha.push(a);
        }
        rgb.extend_from_slice(&f([g(0), g(1), g(2), a]));
    }
    let alpha = (!alpha.is_empty() && alpha.iter().any(|&a| a != 1.0)).then_some(alpha);
    Some(TexImage {
        width: img.width,
        height: img.height,
        rgb,
        alpha,
    })
}

impl Ctx<'_> {
    /// An image texture over the primitive's uvs. The mesh reader already turned glTF's
    /// v (down the image) into pbrt's (up), which pbrt's image lookup flips back; a
    /// KHR_texture_transform (offset o, scale s, applied to glTF's uv) becomes
    /// st = (o.x + s.x u, 1 − o.y − s.y + s.y v) (rotation is warned about).
    fn image_texture(
        &mut self,
        info_tex: gltf::Texture,
        tex_coord: u32,
        transform: Option<gltf::texture::TextureTransform>,
        image: TexImage,
        ty: TexType,
        what: &str,
    ) -> u32 {
        let (mapping, wrap) = self.texture_mapping(info_tex, tex_coord, transform, what);
        self.desc.textures.push(TextureDesc {
            name: what.to_string(),
            ty,
            kind: TextureKind::ImageMap {
                mapping,
                filename: what.to_string(),
                image: std::sync::Arc::new(image),
                filter: FilterFunction::Bilinear,
                max_anisotropy: 8.0,
                wrap,
                scale: 1.0,
                invert: false,
            },
            world_from_texture: Transform::IDENTITY,
            loc: self.loc.clone(),
        });
        self.desc.textures.len() as u32 - 1
    }

    /// The uv mapping and wrap mode of a texture reference (see `image_texture`), with
    /// warnings for what glint does not support.
    fn texture_mapping(
        &mut self,
        info_tex: gltf::Texture,
        tex_coord: u32,
        transform: Option<gltf::texture::TextureTransform>,
        what: &str,
    ) -> (MappingDesc, WrapMode) {
        if tex_coord != 0 {
            self.warnings.push(Warning::new(
                self.loc.clone(),
                format!("{what}: TEXCOORD_{tex_coord} is not supported; TEXCOORD_0 is used"),
            ));
        }
        let (off, sc, rot) = transform.map_or(([0.0, 0.0], [1.0, 1.0], 0.0), |t| {
            (t.offset(), t.scale(), t.rotation())
        });
        let [su, sv, du, dv] = self.uv_transform(off, sc, rot, what);
        let wrap = self.sampler_wrap(info_tex.sampler(), what);
        (MappingDesc::Uv { su, sv, du, dv }, wrap)
    }

    /// KHR_texture_transform (offset o, scale s, applied to glTF's uv) as a pbrt uv mapping
    /// [su, sv, du, dv]: st = (o.x + s.x u, 1 − o.y − s.y + s.y v) on pbrt's v (rotation is
    /// warned about).
    fn uv_transform(&mut self, off: [f32; 2], sc: [f32; 2], rotation: f32, what: &str) -> [f32; 4] {
        if rotation != 0.0 {
            self.warnings.push(Warning::new(
                self.loc.clone(),
                format!("{what}: KHR_texture_transform rotation is not supported; ignored"),
            ));
        }
        [sc[0], sc[1], off[0], 1.0 - off[1] - sc[1]]
    }

    /// The sampler's wrap mode (mirrored or mixed modes are read as repeat, with a warning).
    fn sampler_wrap(&mut self, sampler: gltf::texture::Sampler, what: &str) -> WrapMode {
        use gltf::texture::WrappingMode as W;
        match (sampler.wrap_s(), sampler.wrap_t()) {
            (W::ClampToEdge, W::ClampToEdge) => WrapMode::Clamp,
            (W::Repeat, W::Repeat) => WrapMode::Repeat,
            _ => {
                self.warnings.push(Warning::new(
                    self.loc.clone(),
                    format!("{what}: mirrored or mixed wrap modes are read as repeat"),
                ));
                WrapMode::Repeat
            }
        }
    }

    /// The shape "alpha" of a material (glTF 2.0 §3.9.4 `alphaMode`; the alpha is
    /// `baseColorFactor.a` × the base colour texture's alpha):
    /// - OPAQUE (the default): alpha is ignored, `None`.
    /// - MASK: a cut-out, opaque where alpha ≥ `alphaCutoff` (default 0.5) and absent
    ///   below; the comparison follows the filtered lookup (`TextureKind::ImageAlpha`'s
    ///   cutoff), so edges stay hard.
    /// - BLEND: pbrt-v4's stochastic alpha (a hit is kept with probability alpha, shadow
    ///   rays alike), an unbiased stand-in for compositing, noted once per file.
    ///
    /// The alpha texture shares the base colour texture's image (`base_tex`, whose
    /// `TexImage::alpha` holds the raw texel alpha), uv set, KHR_texture_transform and wrap
    /// mode.
    fn material_alpha(
        &mut self,
        m: &gltf::Material,
        name: &str,
        base_tex: Option<u32>,
    ) -> Option<TexInput> {
        use gltf::material::AlphaMode;
        let factor = m.pbr_metallic_roughness().base_color_factor()[3];
        let cutoff = match m.alpha_mode() {
            AlphaMode::Opaque => return None,
            AlphaMode::Mask => Some(m.alpha_cutoff().unwrap_or(0.5)),
            AlphaMode::Blend => {
                if !self.blend_noted {
                    self.blend_noted = true;
                    self.warnings.push(Warning::new(
                        self.loc.clone(),
                        format!("material \"{name}\": alphaMode BLEND is approximated as stochastic transparency (a hit is kept with probability alpha)"),
                    ));
                }
                None
            }
        };
        let base = base_tex.and_then(|i| match &self.desc.textures.get(i as usize)?.kind {
            TextureKind::ImageMap {
                mapping,
                image,
                wrap,
                ..
            } if image.alpha.is_some() => Some((mapping.clone(), image.clone(), *wrap)),
            _ => None,
        });
        let Some((mapping, image, wrap)) = base else {
            // No texture alpha: a constant.
            let a = match cutoff {
                Some(c) => f32::from(factor >= c),
                None => factor.clamp(0.0, 1.0),
            };
            return (a < 1.0).then(|| TexInput::float(a));
        };
        let what = format!("{name} alpha");
        self.desc.textures.push(TextureDesc {
            name: what.clone(),
            ty: TexType::Float,
            kind: TextureKind::ImageAlpha {
                mapping,
                filename: what,
                image,
                filter: FilterFunction::Bilinear,
                max_anisotropy: 8.0,
                wrap,
                scale: factor,
                cutoff,
            },
            world_from_texture: Transform::IDENTITY,
            loc: self.loc.clone(),
        });
        Some(TexInput::Texture(self.desc.textures.len() as u32 - 1))
    }

    /// `normalTexture` → glint's normal map (pbrt-v4 `NormalMap`, linear RGB, looked up at
    /// the mesh's TEXCOORD_0 with repeat wrapping).
    ///
    /// Conventions: glTF's tangent space is +X right, +Y up in the image (OpenGL), +Z out.
    /// glint (as pbrt-v4) uses the frame x = ∂p/∂u made orthogonal to n, y = n × x, z = n,
    /// with v running up the image (the mesh reader flips glTF's v), so for uvs laid out
    /// without mirroring y points up the image as glTF's bitangent does and the channels
    /// mean the same thing. With a TANGENT attribute the frame is glTF's own: x is the
    /// interpolated tangent made orthogonal to n and y = w·(n × x), so mirrored uvs and
    /// MikkTSpace-baked maps read as authored. Without one, x is ∂p/∂u of each triangle
    /// (glint does not generate MikkTSpace tangents) and y = n × x.
    /// A KHR_texture_transform scales and offsets its uvs, and its sampler's wrap applies.
    fn normal_map(
        &mut self,
        nt: gltf::material::NormalTexture,
        name: &str,
    ) -> Option<(std::sync::Arc<TexImage>, NormalMapLookup)> {
        let what = format!("material \"{name}\": normalTexture");
        if nt.tex_coord() != 0 {
            self.warnings.push(Warning::new(
                self.loc.clone(),
                format!(
                    "{what}: TEXCOORD_{} is not supported; TEXCOORD_0 is used",
                    nt.tex_coord()
                ),
            ));
        }
        // The gltf crate exposes KHR_texture_transform on normal textures only as JSON.
        let (off, sc, rot) = match nt.extension_value("KHR_texture_transform") {
            None => ([0.0, 0.0], [1.0, 1.0], 0.0),
            Some(t) => {
                let pair = |key: &str, default: [f32; 2]| {
                    t.get(key)
                        .and_then(|v| v.as_array())
                        .and_then(|a| {
                            Some([a.first()?.as_f64()? as f32, a.get(1)?.as_f64()? as f32])
                        })
                        .unwrap_or(default)
                };
                if t.get("texCoord").is_some() {
                    self.warnings.push(Warning::new(
                        self.loc.clone(),
                        format!("{what}: KHR_texture_transform texCoord is not supported; TEXCOORD_0 is used"),
                    ));
                }
                let rot = t.get("rotation").and_then(|v| v.as_f64()).unwrap_or(0.0) as f32;
                (pair("offset", [0.0, 0.0]), pair("scale", [1.0, 1.0]), rot)
            }
        };
        let [su, sv, du, dv] = self.uv_transform(off, sc, rot, &what);
        let lookup = NormalMapLookup {
            su,
            sv,
            du,
            dv,
            wrap: self.sampler_wrap(nt.texture().sampler(), &what),
        };
        let scale = nt.scale();
        if !scale.is_finite() {
            self.warnings.push(Warning::new(
                self.loc.clone(),
                format!("{what}: scale {scale} is not finite; ignored"),
            ));
            return None;
        }
        let img = self
            .images
            .get(nt.texture().source().index())
            .and_then(|d| convert_image(d, false, false, |p| normal_texel(p, scale)));
        if img.is_none() {
            self.warnings.push(Warning::new(
                self.loc.clone(),
                format!("{what}: unsupported pixel format; ignored"),
            ));
        }
        img.map(|img| (std::sync::Arc::new(img), lookup))
    }

    /// emissiveTexture × emissiveFactor as an area light's emission image (sRGB-decoded).
    /// The light reads it at the mesh's TEXCOORD_0 with pbrt-v4's clamp wrap; another uv
    /// set or a KHR_texture_transform is warned about and not applied.
    fn emission_image(
        &mut self,
        info: gltf::texture::Info,
        factor: [f32; 3],
        name: &str,
    ) -> Option<std::sync::Arc<TexImage>> {
        if info.tex_coord() != 0 || info.texture_transform().is_some() {
            self.warnings.push(Warning::new(
                self.loc.clone(),
                format!("material \"{name}\": emissiveTexture's TEXCOORD_{} / KHR_texture_transform is not applied to emission (TEXCOORD_0 is used)", info.tex_coord()),
            ));
        }
        let img = self
            .images
            .get(info.texture().source().index())
            .and_then(|d| {
                convert_image(d, true, false, |p| {
                    [p[0] * factor[0], p[1] * factor[1], p[2] * factor[2]]
                })
            });
        if img.is_none() {
            self.warnings.push(Warning::new(
                self.loc.clone(),
                format!("material \"{name}\": emissiveTexture in an unsupported pixel format is ignored (emissiveFactor alone is used)"),
            ));
        }
        img.map(std::sync::Arc::new)
    }

    fn material(&mut self, m: gltf::Material) -> MaterialUse {
        let Some(index) = m.index() else {
            let i = *self.default_material.get_or_insert_with(|| {
                self.desc.materials.push(MaterialDesc {
                    name: Some("glTF default".into()),
                    // glTF's default material: white, metallic 1, roughness 1 — read as a
                    // rough white dielectric-coated surface is closer to what viewers show.
                    kind: MaterialKind::Diffuse {
                        reflectance: Rgb::splat(0.8),
                    },
                    loc: self.loc.clone(),
                    textures: Default::default(),
                });
                self.desc.materials.len() as u32 - 1
            });
            return MaterialUse {
                material: i,
                emission: None,
                emission_image: None,
                alpha: None,
            };
        };
        if let Some(Some(done)) = self.materials.get(index) {
            return done.clone();
        }
        let name = m
            .name()
            .map(str::to_string)
            .unwrap_or_else(|| format!("material {index}"));
        let pbr = m.pbr_metallic_roughness();
        let f = pbr.base_color_factor();
        let base = Rgb::new(f[0], f[1], f[2]);
        let mut base_tex = None;
        if let Some(info) = pbr.base_color_texture() {
            let img_index = info.texture().source().index();
            // The factor multiplies the linear texel (glTF 2.0 §3.9.2); the alpha plane is
            // kept only when the alpha mode reads it.
            let keep_alpha = m.alpha_mode() != gltf::material::AlphaMode::Opaque;
            let img = self.images.get(img_index).and_then(|d| {
                convert_image(d, true, keep_alpha, |p| {
                    [p[0] * f[0], p[1] * f[1], p[2] * f[2]]
                })
            });
            match img {
                Some(img) => {
                    base_tex = Some(self.image_texture(
                        info.texture(),
                        info.tex_coord(),
                        info.texture_transform(),
                        img,
                        TexType::Spectrum,
                        &format!("{name} baseColorTexture"),
                    ))
                }
                None => self.warnings.push(Warning::new(
                    self.loc.clone(),
                    format!("material \"{name}\": baseColorTexture in an unsupported pixel format is ignored"),
                )),
            }
        }
        // metallicRoughnessTexture: G is perceptual roughness, B metallic (linear), each
        // times its factor; glint's α = roughness², so the roughness image stores α.
        let (mut alpha_tex, mut metal_tex) = (None, None);
        if let Some(info) = pbr.metallic_roughness_texture() {
            let img_index = info.texture().source().index();
            let (rf, mf) = (pbr.roughness_factor(), pbr.metallic_factor());
            let data = self.images.get(img_index);
            let rough = data.and_then(|d| {
                convert_image(d, false, false, |p| {
                    [(rf * p[1]).clamp(0.0, 1.0).powi(2); 3]
                })
            });
            let metal = data
                .and_then(|d| convert_image(d, false, false, |p| [(mf * p[2]).clamp(0.0, 1.0); 3]));
            match (rough, metal) {
                (Some(r), Some(m)) => {
                    alpha_tex = Some(self.image_texture(
                        info.texture(),
                        info.tex_coord(),
                        info.texture_transform(),
                        r,
                        TexType::Float,
                        &format!("{name} roughness"),
                    ));
                    metal_tex = Some(self.image_texture(
                        info.texture(),
                        info.tex_coord(),
                        info.texture_transform(),
                        m,
                        TexType::Float,
                        &format!("{name} metallic"),
                    ));
                }
                _ => self.warnings.push(Warning::new(
                    self.loc.clone(),
                    format!("material \"{name}\": metallicRoughnessTexture in an unsupported pixel format is ignored"),
                )),
            }
        }
        let normal_map = m.normal_texture().and_then(|nt| self.normal_map(nt, &name));
        let cutout = self.material_alpha(&m, &name, base_tex);
        if m.occlusion_texture().is_some() {
            // Ambient occlusion is baked shadowing; a path tracer computes its own.
            self.warnings.push(Warning::new(
                self.loc.clone(),
                format!("material \"{name}\": occlusionTexture ignored (a path tracer computes occlusion)"),
            ));
        }
        let emission_image = m
            .emissive_texture()
            .and_then(|info| self.emission_image(info, m.emissive_factor(), &name));
        let base = base.map(|x| x.clamp(0.0, 1.0));
        let metallic = pbr.metallic_factor().clamp(0.0, 1.0);
        // glTF roughness is perceptual: α = roughness².
        let alpha = pbr.roughness_factor().clamp(0.0, 1.0).powi(2);
        let rough = Roughness {
            u: alpha,
            v: alpha,
            remap: false,
        };
        let ior = m.ior().unwrap_or(1.5);
        let transmission = m
            .transmission()
            .map(|t| t.transmission_factor())
            .unwrap_or(0.0);
        let dielectric_base = if transmission > 0.0 {
            MaterialKind::Dielectric {
                eta: ior,
                roughness: rough,
            }
        } else {
            MaterialKind::CoatedDiffuse {
                reflectance: base,
                albedo: Rgb::BLACK,
                g: 0.0,
                thickness: 0.01,
                eta: ior,
                roughness: rough,
                max_depth: 10,
                n_samples: 1,
            }
        };
        let metal = MaterialKind::Conductor {
            eta: Rgb::WHITE,
            k: Rgb::BLACK,
            reflectance: Some(base),
            roughness: rough,
        };
        let mut push = |kind: MaterialKind, suffix: &str| {
            let mut textures = MaterialTextures::default();
            let textured_base = !matches!(
                kind,
                MaterialKind::Dielectric { .. } | MaterialKind::Mix { .. }
            );
            if let (Some(t), true) = (base_tex, textured_base) {
                textures.params.push(("reflectance".into(), t));
            }
            if let (Some(t), false) = (alpha_tex, matches!(kind, MaterialKind::Mix { .. })) {
                textures.params.push(("uroughness".into(), t));
                textures.params.push(("vroughness".into(), t));
            }
            if let (Some(t), true) = (metal_tex, matches!(kind, MaterialKind::Mix { .. })) {
                textures.params.push(("amount".into(), t));
            }
            // A mix takes no normal map of its own: its two parts carry it.
            if let (false, Some((img, lookup))) =
                (matches!(kind, MaterialKind::Mix { .. }), &normal_map)
            {
                textures.normal_map = Some(img.clone());
                textures.normal_map_lookup = *lookup;
            }
            self.desc.materials.push(MaterialDesc {
                name: Some(format!("{name}{suffix}")),
                kind,
                loc: self.loc.clone(),
                textures,
            });
            self.desc.materials.len() as u32 - 1
        };
        let id = if metal_tex.is_none() && metallic >= 1.0 {
            push(metal, "")
        } else if metal_tex.is_none() && metallic <= 0.0 {
            push(dielectric_base, "")
        } else {
            let a = push(dielectric_base, " (dielectric part)");
            let b = push(metal, " (metal part)");
            push(
                MaterialKind::Mix {
                    materials: [a, b],
                    amount: metallic,
                },
                "",
            )
        };
        let e = m.emissive_factor();
        let strength = m.emissive_strength().unwrap_or(1.0);
        let emission = Rgb::new(e[0], e[1], e[2]) * strength;
        let result = MaterialUse {
            material: id,
            emission: (emission.max_component() > 0.0).then_some(emission),
            emission_image,
            alpha: cutout,
        };
        if self.materials.len() <= index {
            self.materials.resize(index + 1, None);
        }
        self.materials[index] = Some(result.clone());
        result
    }

    fn node(&mut self, node: gltf::Node, parent: Mat4) {
        let world = parent * Mat4::from_cols_array_2d(&node.transform().matrix());
        let Some(world_t) = Transform::from_matrix(world) else {
            self.warnings.push(Warning::new(
                self.loc.clone(),
                format!("node {} has a singular transform; skipped", node.index()),
            ));
            return;
        };
        if let Some(mesh) = node.mesh() {
            let mi = mesh.index();
            // A mesh drawn by several nodes becomes one object with an instance per node
            // (unless it emits light: pbrt-v4-style instances carry no area lights).
            if self.mesh_sharing.get(mi) == Some(&MeshSharing::Shared) {
                let shapes: Vec<ShapeDesc> = mesh
                    .primitives()
                    .filter_map(|prim| self.primitive(&mesh, prim, Transform::IDENTITY))
                    .collect();
                if !shapes.is_empty() && shapes.iter().all(|s| s.area_light.is_none()) {
                    self.mesh_sharing[mi] = MeshSharing::Object(self.desc.objects.len() as u32);
                    self.desc.objects.push(ObjectDesc {
                        name: mesh
                            .name()
                            .map(str::to_string)
                            .unwrap_or_else(|| format!("mesh {mi}")),
                        shapes,
                        loc: self.loc.clone(),
                    });
                } else {
                    self.mesh_sharing[mi] = MeshSharing::Copies;
                }
            }
            match self.mesh_sharing.get(mi) {
                Some(&MeshSharing::Object(object)) => self.desc.instances.push(InstanceDesc {
                    object,
                    world_from_instance: world_t,
                    loc: self.loc.clone(),
                }),
                _ => {
                    for prim in mesh.primitives() {
                        if let Some(s) = self.primitive(&mesh, prim, world_t) {
                            self.desc.shapes.push(s);
                        }
                    }
                }
            }
        }
        if let Some(cam) = node.camera() {
            if self.camera.is_none() {
                self.camera = Some(self.camera_desc(cam, world_t));
            }
        }
        if let Some(light) = node.light() {
            self.light(light, world_t);
        }
        for child in node.children() {
            self.node(child, world);
        }
    }

    /// One triangle primitive as a shape under `world`, or `None` (with a warning) when it
    /// cannot be used.
    fn primitive(
        &mut self,
        mesh: &gltf::Mesh,
        prim: gltf::Primitive,
        world: Transform,
    ) -> Option<ShapeDesc> {
        let mname = mesh
            .name()
            .map(str::to_string)
            .unwrap_or_else(|| format!("mesh {}", mesh.index()));
        if prim.mode() != gltf::mesh::Mode::Triangles {
            self.warnings.push(Warning::new(
                self.loc.clone(),
                format!(
                    "{mname}: primitive mode {:?} is not triangles; skipped",
                    prim.mode()
                ),
            ));
            return None;
        }
        let buffers = self.buffers;
        let reader = prim.reader(|b| buffers.get(b.index()).map(|d| &d.0[..]));
        let Some(positions) = reader.read_positions() else {
            self.warnings.push(Warning::new(
                self.loc.clone(),
                format!("{mname}: primitive without positions; skipped"),
            ));
            return None;
        };
        let positions: Vec<Vec3> = positions.map(Vec3::from_array).collect();
        let nv = positions.len();
        let normals: Vec<Vec3> = reader
            .read_normals()
            .map(|n| n.map(Vec3::from_array).collect())
            .unwrap_or_default();
        let uvs: Vec<Vec2> = reader
            .read_tex_coords(0)
            .map(|t| t.into_f32().map(|[u, v]| Vec2::new(u, 1.0 - v)).collect())
            .unwrap_or_default();
        let indices: Vec<u32> = match reader.read_indices() {
            Some(i) => i.into_u32().collect(),
            None => (0..nv as u32).collect(),
        };
        if !indices.len().is_multiple_of(3)
            || indices.iter().any(|&i| i as usize >= nv)
            || positions.iter().any(|p| !p.is_finite())
        {
            self.warnings.push(Warning::new(
                self.loc.clone(),
                format!("{mname}: invalid indices or positions; primitive skipped"),
            ));
            return None;
        }
        let normals = if normals.len() == nv { normals } else { vec![] };
        let uvs = if uvs.len() == nv { uvs } else { vec![] };
        // TANGENT (glTF 2.0 §3.7.2.1: xyz tangent, w = ±1 bitangent sign) frames the normal
        // map, as MikkTSpace-baked maps expect; only with normals, as the spec requires.
        let tangents: Vec<[f32; 4]> = reader
            .read_tangents()
            .map(|t| t.collect())
            .unwrap_or_default();
        let tangents = if tangents.len() == nv
            && !normals.is_empty()
            && tangents.iter().all(|t| t.iter().all(|c| c.is_finite()))
        {
            tangents
        } else {
            vec![]
        };
        let MaterialUse {
            material,
            emission,
            emission_image,
            alpha,
        } = self.material(prim.material());
        // emissive = emissiveFactor × emissiveTexture × strength (glTF 2.0 §3.9.5,
        // KHR_materials_emissive_strength); the factor is baked into the image.
        let strength = emission_image
            .as_ref()
            .map_or(1.0, |_| prim.material().emissive_strength().unwrap_or(1.0));
        let area_light = emission.map(|l| AreaLightDesc {
            l,
            scale: strength,
            two_sided: false,
            power: None,
            image: emission_image,
            loc: self.loc.clone(),
        });
        Some(ShapeDesc {
            geom: ShapeGeom::TriangleMesh(TriangleMeshDesc {
                tangents,
                positions,
                normals,
                uvs,
                indices,
            }),
            world_from_object: world,
            reverse_orientation: false,
            material,
            area_light,
            loc: self.loc.clone(),
            alpha,
            media: Default::default(),
        })
    }

    /// glTF cameras look down −z with +y up in a right-handed frame; pbrt-v4 camera space
    /// looks down +z (left-handed), so the camera-from-world transform flips z.
    fn camera_desc(&mut self, cam: gltf::Camera, world: Transform) -> CameraDesc {
        let camera_from_world = Transform::scale(Vec3::new(1.0, 1.0, -1.0)) * world.inverse();
        match cam.projection() {
            gltf::camera::Projection::Perspective(p) => {
                let aspect = p.aspect_ratio().unwrap_or(
                    self.desc.film.x_resolution as f32 / self.desc.film.y_resolution as f32,
                );
                if aspect > 0.0 && aspect.is_finite() {
                    self.desc.film.x_resolution = (self.desc.film.y_resolution as f32 * aspect)
                        .round()
                        .max(1.0) as u32;
                }
                // pbrt's fov spans the shorter image axis; glTF's yfov is always vertical.
                let yfov = p.yfov().to_degrees();
                let fov = if aspect >= 1.0 {
                    yfov
                } else {
                    2.0 * ((0.5 * p.yfov()).tan() * aspect).atan().to_degrees()
                };
                CameraDesc {
                    camera_from_world,
                    kind: CameraKind::Perspective { fov },
                    loc: self.loc.clone(),
                    ..Default::default()
                }
            }
            gltf::camera::Projection::Orthographic(o) => {
                let (xm, ym) = (o.xmag(), o.ymag());
                CameraDesc {
                    camera_from_world,
                    kind: CameraKind::Orthographic,
                    screen_window: Some([-xm, xm, -ym, ym]),
                    loc: self.loc.clone(),
                    ..Default::default()
                }
            }
        }
    }

    /// KHR_lights_punctual: point and spot intensities are in candela, directional in lux;
    /// glint's RGB light units take those photometric values as they are.
    fn light(&mut self, light: gltf::khr_lights_punctual::Light, world: Transform) {
        use gltf::khr_lights_punctual::Kind;
        let c = light.color();
        let i = Rgb::new(c[0], c[1], c[2]) * light.intensity();
        let kind = match light.kind() {
            Kind::Point => LightKind::Point {
                i,
                scale: 1.0,
                power: None,
                from: Vec3::ZERO,
            },
            Kind::Directional => LightKind::Distant {
                l: i,
                scale: 1.0,
                from: Vec3::ZERO,
                to: -Vec3::Z,
                illuminance: None,
            },
            Kind::Spot {
                inner_cone_angle,
                outer_cone_angle,
            } => LightKind::Spot {
                i,
                scale: 1.0,
                power: None,
                from: Vec3::ZERO,
                to: -Vec3::Z,
                cone_angle: outer_cone_angle.to_degrees(),
                cone_delta: (outer_cone_angle - inner_cone_angle).max(0.0).to_degrees(),
            },
        };
        self.desc.lights.push(LightDesc {
            world_from_light: world,
            kind,
            medium: None,
            loc: self.loc.clone(),
        });
    }
}

pub fn load_gltf(path: &Path) -> Result<LoadedScene, SceneError> {
    let imported = std::panic::catch_unwind(|| gltf::import(path)).map_err(|_| {
        SceneError::file(
            path,
            "the glTF reader failed on this file (malformed input)",
        )
    })?;
    let (doc, buffers, images) =
        imported.map_err(|e| SceneError::file(path, format!("cannot read glTF: {e}")))?;
    let loc = SourceLoc::new(path.display().to_string(), 1, 1);
    let mut ctx = Ctx {
        buffers: &buffers,
        images: &images,
        desc: SceneDesc::default(),
        warnings: Vec::new(),
        loc: loc.clone(),
        materials: Vec::new(),
        default_material: None,
        camera: None,
        blend_noted: false,
        mesh_sharing: Vec::new(),
    };
    let Some(scene) = doc.default_scene().or_else(|| doc.scenes().next()) else {
        return Err(SceneError::file(path, "the glTF file has no scene"));
    };
    // Count how many nodes draw each mesh: meshes drawn more than once are instanced.
    fn count(node: gltf::Node, uses: &mut [usize], depth: usize) {
        if depth > 256 {
            return;
        }
        if let Some(m) = node.mesh() {
            if let Some(u) = uses.get_mut(m.index()) {
                *u += 1;
            }
        }
        for c in node.children() {
            count(c, uses, depth + 1);
        }
    }
    let mut uses = vec![0usize; doc.meshes().len()];
    for node in scene.nodes() {
        count(node, &mut uses, 0);
    }
    ctx.mesh_sharing = uses
        .iter()
        .map(|&n| {
            if n > 1 {
                MeshSharing::Shared
            } else {
                MeshSharing::Single
            }
        })
        .collect();
    for node in scene.nodes() {
        ctx.node(node, Mat4::IDENTITY);
    }
    if ctx.desc.shapes.is_empty() && ctx.desc.instances.is_empty() {
        return Err(SceneError::file(
            path,
            "the glTF scene contains no triangle meshes",
        ));
    }
    let mut desc = ctx.desc;
    let mut warnings = ctx.warnings;
    let has_camera = ctx.camera.is_some();
    if let Some(c) = ctx.camera {
        desc.camera = c;
    }
    defaults::complete(&mut desc, has_camera, &mut warnings, &loc);
    Ok(LoadedScene { desc, warnings })
}
