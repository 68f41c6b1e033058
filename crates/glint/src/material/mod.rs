//! Materials: what a surface is made of. At a hit, a material yields the `Bsdf` there.

pub mod bsdf;
pub mod conductor;
pub mod dielectric;
pub mod diffuse;
pub mod mix;

pub use bsdf::{Bsdf, BsdfSample, Bxdf, LobeKind, TransportMode};
pub use conductor::ConductorMaterial;
pub use dielectric::DielectricMaterial;
pub use diffuse::DiffuseMaterial;
pub use mix::MixMaterial;

use crate::desc::{MaterialDesc, MaterialKind};
use crate::geometry::SurfaceInteraction;
use crate::math::Rgb;

/// The closed set of materials glint evaluates.
#[derive(Clone, Debug)]
pub enum Material {
    Diffuse(DiffuseMaterial),
    Conductor(ConductorMaterial),
    Dielectric(DielectricMaterial),
    Mix(MixMaterial),
    /// A medium boundary with no surface: rays pass straight through.
    Interface,
}

impl Material {
    /// Builds a material. Features glint does not evaluate yet are approximated and the
    /// returned messages say how (the scene builder turns them into located warnings).
    pub fn from_desc(d: &MaterialDesc, warnings: &mut Vec<String>) -> Material {
        match &d.kind {
            MaterialKind::Diffuse { reflectance } => Material::Diffuse(DiffuseMaterial {
                reflectance: *reflectance,
            }),
            MaterialKind::Conductor {
                eta,
                k,
                reflectance,
                roughness,
            } => {
                if roughness.u > 0.0 || roughness.v > 0.0 {
                    warnings.push(
                        "rough conductors are rendered as smooth until microfacet BSDFs land"
                            .into(),
                    );
                }
                Material::Conductor(ConductorMaterial::new(*eta, *k, *reflectance))
            }
            MaterialKind::Dielectric { eta, roughness } => {
                if roughness.u > 0.0 || roughness.v > 0.0 {
                    warnings.push(
                        "rough dielectrics are rendered as smooth until microfacet BSDFs land"
                            .into(),
                    );
                }
                Material::Dielectric(DielectricMaterial { eta: *eta })
            }
            MaterialKind::ThinDielectric { eta } => {
                warnings.push("thindielectric is rendered as a smooth dielectric".into());
                Material::Dielectric(DielectricMaterial { eta: *eta })
            }
            MaterialKind::Mix { materials, amount } => Material::Mix(MixMaterial {
                materials: *materials,
                amount: *amount,
            }),
            MaterialKind::Interface => Material::Interface,
            MaterialKind::DiffuseTransmission { reflectance, .. } => {
                warnings.push("diffusetransmission is rendered as diffuse reflection only".into());
                Material::Diffuse(DiffuseMaterial {
                    reflectance: *reflectance,
                })
            }
            MaterialKind::CoatedDiffuse { reflectance, .. } => {
                warnings.push("coateddiffuse is rendered as its diffuse base".into());
                Material::Diffuse(DiffuseMaterial {
                    reflectance: *reflectance,
                })
            }
            MaterialKind::CoatedConductor {
                conductor_eta,
                conductor_k,
                reflectance,
                ..
            } => {
                warnings.push("coatedconductor is rendered as its smooth conductor base".into());
                Material::Conductor(ConductorMaterial::new(
                    *conductor_eta,
                    *conductor_k,
                    *reflectance,
                ))
            }
        }
    }

    /// The BSDF at a hit; `None` for interfaces. Mix materials are resolved to one of their
    /// constituents first (see `resolve`).
    #[inline]
    pub fn bsdf(&self, si: &SurfaceInteraction) -> Option<Bsdf> {
        let bxdf = match self {
            Material::Diffuse(m) => m.bxdf(),
            Material::Conductor(m) => m.bxdf(),
            Material::Dielectric(m) => m.bxdf(),
            Material::Mix(_) | Material::Interface => return None,
        };
        Some(Bsdf::new(si.ns, si.dpdu, si.n, bxdf))
    }

    /// Follows mix materials to the material that applies at this hit (pbrt-v4 chooses one
    /// constituent per hit with a hash of the position and direction, so the choice is
    /// deterministic and needs no sample dimension).
    pub fn resolve<'a>(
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

    /// A rough albedo for raycast shading and the albedo AOV.
    pub fn albedo(&self) -> Rgb {
        match self {
            Material::Diffuse(m) => m.reflectance,
            Material::Conductor(m) => m.bxdf().albedo(),
            Material::Dielectric(_) | Material::Interface => Rgb::WHITE,
            Material::Mix(_) => Rgb::splat(0.5),
        }
    }
}
