//! Materials: what a surface is made of. At a hit, a material yields the `Bsdf` there.

pub mod bsdf;
pub mod coated;
pub mod conductor;
pub mod dielectric;
pub mod diffuse;
pub mod diffuse_transmission;
pub mod mix;
pub mod textured;
pub mod thin_dielectric;

pub use bsdf::{Bsdf, BsdfSample, Bxdf, BxdfFlags, LobeKind, TransportMode, TrowbridgeReitz};
pub use coated::{CoatedConductorMaterial, CoatedDiffuseMaterial};
pub use conductor::ConductorMaterial;
pub use dielectric::DielectricMaterial;
pub use diffuse::DiffuseMaterial;
pub use diffuse_transmission::DiffuseTransmissionMaterial;
pub use mix::MixMaterial;
pub use textured::TexturedMaterial;
pub use thin_dielectric::ThinDielectricMaterial;

use crate::desc::{MaterialDesc, MaterialKind, Roughness};
use crate::geometry::SurfaceInteraction;
use crate::math::Rgb;
use bsdf::{ConductorBxdf, DielectricBxdf, DiffuseBxdf, LayeredBxdf};

/// The closed set of materials glint evaluates.
#[derive(Clone, Debug)]
pub enum Material {
    Diffuse(DiffuseMaterial),
    Conductor(ConductorMaterial),
    Dielectric(DielectricMaterial),
    ThinDielectric(ThinDielectricMaterial),
    DiffuseTransmission(DiffuseTransmissionMaterial),
    CoatedDiffuse(CoatedDiffuseMaterial),
    CoatedConductor(CoatedConductorMaterial),
    Mix(MixMaterial),
    /// A medium boundary with no surface: rays pass straight through.
    Interface,
    /// Any of the above with textured parameters, a bump map or a normal map: the BxDF is
    /// built per hit.
    Textured(Box<TexturedMaterial>),
}

#[inline]
fn distrib(r: &Roughness) -> TrowbridgeReitz {
    TrowbridgeReitz::from_roughness(r.u, r.v, r.remap)
}

/// pbrt-v4 treats η = 0 as "no interface" (η = 1).
#[inline]
fn nonzero_eta(eta: f32) -> f32 {
    if eta == 0.0 {
        1.0
    } else {
        eta
    }
}

impl Material {
    /// Builds a material with pbrt-v4's parameter semantics. Features glint does not
    /// evaluate yet would be approximated and the returned messages say how (the scene
    /// builder turns them into located warnings); every pbrt-v4 parameter that reaches
    /// `MaterialKind` is currently honoured.
    pub fn from_desc(d: &MaterialDesc, _warnings: &mut Vec<String>) -> Material {
        Material::from_kind(&d.kind)
    }

    /// A material with the textures of `d.textures` resolved against the scene's textures;
    /// errors name the material.
    pub fn from_desc_textured(
        d: &MaterialDesc,
        textures: &mut crate::texture::SceneTextures,
        warnings: &mut Vec<String>,
    ) -> Result<Material, String> {
        let t = &d.textures;
        if t.is_empty() {
            return Ok(Material::from_kind(&d.kind));
        }
        if let MaterialKind::Mix { materials, amount } = &d.kind {
            let mut amount_tex = None;
            for (name, idx) in &t.params {
                if name == "amount" {
                    amount_tex = Some(
                        textures
                            .float
                            .get(*idx as usize)
                            .cloned()
                            .flatten()
                            .ok_or_else(|| {
                                format!("\"amount\": texture #{idx} is not a float texture")
                            })?,
                    );
                } else {
                    warnings.push(format!(
                        "mix material: parameter \"{name}\" cannot be textured; ignored"
                    ));
                }
            }
            if t.displacement.is_some() || t.normal_map.is_some() {
                warnings.push("mix material: \"displacement\"/\"normalmap\" apply to the mixed materials, not the mix; ignored".into());
            }
            return Ok(Material::Mix(MixMaterial {
                materials: *materials,
                amount: *amount,
                amount_tex,
            }));
        }
        let mut slots = Vec::new();
        for (name, idx) in &t.params {
            let Some((param, spectrum)) = textured::Param::of(name, &d.kind) else {
                warnings.push(format!(
                    "parameter \"{name}\" cannot be textured for this material; ignored"
                ));
                continue;
            };
            let i = *idx as usize;
            if spectrum {
                let tex = textures.spectrum.get(i).cloned().flatten().ok_or_else(|| {
                    format!("\"{name}\" needs a spectrum texture; texture #{i} is a float texture")
                })?;
                slots.push(textured::Slot::Spectrum(param, tex));
            } else {
                let tex = textures.float.get(i).cloned().flatten().ok_or_else(|| {
                    format!("\"{name}\" needs a float texture; texture #{i} is a spectrum texture")
                })?;
                slots.push(textured::Slot::Float(param, tex));
            }
        }
        let displacement = match t.displacement {
            Some(i) => Some(
                textures
                    .float
                    .get(i as usize)
                    .cloned()
                    .flatten()
                    .ok_or_else(|| {
                        format!("\"displacement\": texture #{i} is not a float texture")
                    })?,
            ),
            None => None,
        };
        let lookup = t.normal_map_lookup;
        let normal_map = t.normal_map.as_ref().map(|img| {
            let map = textures.mipmap(img, lookup.wrap, crate::desc::FilterFunction::Bilinear, 8.0);
            (map, lookup)
        });
        Ok(Material::Textured(Box::new(TexturedMaterial {
            kind: d.kind.clone(),
            slots,
            displacement,
            normal_map,
            loc: d.loc.clone(),
        })))
    }

    /// Builds a material from constant parameters (pbrt-v4 semantics).
    pub fn from_kind(kind: &MaterialKind) -> Material {
        match kind {
            MaterialKind::Diffuse { reflectance } => Material::Diffuse(DiffuseMaterial {
                reflectance: *reflectance,
            }),
            MaterialKind::Conductor {
                eta,
                k,
                reflectance,
                roughness,
            } => Material::Conductor(ConductorMaterial::rough(
                *eta,
                *k,
                *reflectance,
                distrib(roughness),
            )),
            MaterialKind::Dielectric { eta, roughness } => {
                Material::Dielectric(DielectricMaterial {
                    eta: nonzero_eta(*eta),
                    distrib: distrib(roughness),
                })
            }
            MaterialKind::ThinDielectric { eta } => {
                Material::ThinDielectric(ThinDielectricMaterial {
                    eta: nonzero_eta(*eta),
                })
            }
            MaterialKind::Mix { materials, amount } => Material::Mix(MixMaterial {
                materials: *materials,
                amount: *amount,
                amount_tex: None,
            }),
            MaterialKind::Interface => Material::Interface,
            MaterialKind::DiffuseTransmission {
                reflectance,
                transmittance,
                scale,
            } => Material::DiffuseTransmission(DiffuseTransmissionMaterial::new(
                *reflectance,
                *transmittance,
                *scale,
            )),
            MaterialKind::CoatedDiffuse {
                reflectance,
                albedo,
                g,
                thickness,
                eta,
                roughness,
                max_depth,
                n_samples,
            } => Material::CoatedDiffuse(CoatedDiffuseMaterial {
                bxdf: LayeredBxdf::new(
                    DielectricBxdf::new(nonzero_eta(*eta), distrib(roughness)),
                    DiffuseBxdf {
                        r: reflectance.map(|x| x.clamp(0.0, 1.0)),
                    },
                    *thickness,
                    albedo.map(|x| x.clamp(0.0, 1.0)),
                    g.clamp(-1.0, 1.0),
                    *max_depth,
                    *n_samples,
                ),
            }),
            MaterialKind::CoatedConductor {
                interface_eta,
                interface_roughness,
                conductor_eta,
                conductor_k,
                reflectance,
                conductor_roughness,
                albedo,
                g,
                thickness,
                max_depth,
                n_samples,
            } => {
                let ieta = nonzero_eta(*interface_eta);
                let (ce, ck) = match reflectance {
                    Some(r) => ConductorBxdf::eta_k_from_reflectance(*r),
                    None => (*conductor_eta, *conductor_k),
                };
                // The conductor sits under the coating: its index is relative to η_coat.
                let (ce, ck) = (ce / ieta, ck / ieta);
                Material::CoatedConductor(CoatedConductorMaterial {
                    bxdf: LayeredBxdf::new(
                        DielectricBxdf::new(ieta, distrib(interface_roughness)),
                        ConductorBxdf::new(ce, ck, distrib(conductor_roughness)),
                        *thickness,
                        albedo.map(|x| x.clamp(0.0, 1.0)),
                        g.clamp(-1.0, 1.0),
                        *max_depth,
                        *n_samples,
                    ),
                })
            }
        }
    }

    /// The BSDF at a hit; `None` for interfaces. Mix materials are resolved to one of their
    /// constituents first (see `resolve`). Bump and normal maps update `si`'s shading
    /// normal and tangent, which integrators then use for cosines.
    #[inline]
    pub fn bsdf(&self, si: &mut SurfaceInteraction) -> Option<Bsdf> {
        let mut slot = None;
        self.bsdf_in(si, &mut slot);
        slot
    }

    /// [`Material::bsdf`] written into `slot`. Each case stores its BSDF there directly:
    /// where the cases' values met in one returned `Option<Bsdf>`, it was assembled on the
    /// stack by narrow stores and at once copied out by wider loads, which the CPU cannot
    /// forward from the stores, so the path tracer stalled on every vertex (about 4 % of
    /// cornell-256's time in `perf`). Textured materials go out of line, so that the rest
    /// inlines (a recursive function cannot).
    #[inline(always)]
    pub fn bsdf_in(&self, si: &mut SurfaceInteraction, slot: &mut Option<Bsdf>) {
        let (ns, dpdu, ng) = (si.ns, si.dpdu, si.n);
        let mut put = |bxdf| *slot = Some(Bsdf::new(ns, dpdu, ng, bxdf));
        match self {
            Material::Diffuse(m) => put(m.bxdf()),
            Material::Conductor(m) => put(m.bxdf()),
            Material::Dielectric(m) => put(m.bxdf()),
            Material::ThinDielectric(m) => put(m.bxdf()),
            Material::DiffuseTransmission(m) => put(m.bxdf()),
            Material::CoatedDiffuse(m) => put(m.bxdf()),
            Material::CoatedConductor(m) => put(m.bxdf()),
            Material::Textured(t) => *slot = Self::textured_bsdf(t, si),
            Material::Mix(_) | Material::Interface => *slot = None,
        }
    }

    /// [`Material::bsdf`] of a textured material, out of line.
    #[inline(never)]
    fn textured_bsdf(t: &TexturedMaterial, si: &mut SurfaceInteraction) -> Option<Bsdf> {
        t.shade(si);
        t.at(si).bsdf(si)
    }

    /// Applies the bump or normal map, if any, to `si`'s shading frame.
    #[inline]
    pub fn shade(&self, si: &mut SurfaceInteraction) {
        if let Material::Textured(t) = self {
            t.shade(si);
        }
    }

    /// Whether evaluating this material needs the hit's screen-space differentials.
    pub fn uses_textures(&self) -> bool {
        match self {
            Material::Textured(_) => true,
            Material::Mix(m) => m.amount_tex.is_some(),
            _ => false,
        }
    }

    /// Follows mix materials to the material that applies at this hit (pbrt-v4 chooses one
    /// constituent per hit with a hash of the position and direction, so the choice is
    /// deterministic and needs no sample dimension).
    #[inline(always)]
    pub fn resolve<'a>(
        m: &'a Material,
        all: &'a [Material],
        si: &SurfaceInteraction,
    ) -> &'a Material {
        match m {
            Material::Mix(_) => Material::resolve_mix(m, all, si),
            _ => m,
        }
    }

    /// [`Material::resolve`] from a mix material, out of line so that the common case
    /// (no mix) inlines into every hit.
    #[inline(never)]
    fn resolve_mix<'a>(
        mut m: &'a Material,
        all: &'a [Material],
        si: &SurfaceInteraction,
    ) -> &'a Material {
        for depth in 0..16 {
            match m {
                Material::Mix(mix) => m = &all[mix.choose(si, depth) as usize],
                _ => return m,
            }
        }
        m
    }

    /// The albedo at a hit (textures evaluated there), for raycast shading and AOVs.
    pub fn albedo_at(&self, si: &SurfaceInteraction) -> Rgb {
        match self {
            Material::Textured(t) => t.at(si).albedo(),
            m => m.albedo(),
        }
    }

    /// A rough albedo for raycast shading and the albedo AOV.
    pub fn albedo(&self) -> Rgb {
        match self {
            Material::Textured(t) => Material::from_kind(&t.kind).albedo(),
            Material::Diffuse(m) => m.reflectance,
            Material::Conductor(m) => m.bxdf().albedo(),
            Material::ThinDielectric(m) => m.bxdf().albedo(),
            Material::DiffuseTransmission(m) => m.bxdf().albedo(),
            Material::CoatedDiffuse(m) => m.bxdf().albedo(),
            Material::CoatedConductor(m) => m.bxdf().albedo(),
            Material::Dielectric(_) | Material::Interface => Rgb::WHITE,
            Material::Mix(_) => Rgb::splat(0.5),
        }
    }
}
