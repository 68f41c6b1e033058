//! Materials with textured parameters, bump or normal maps (pbrt-v4 evaluates every
//! material parameter through a texture at each hit; glint keeps constant materials
//! prebuilt and only rebuilds the BxDF per hit for materials that have textures).

use super::Material;
use crate::desc::{MaterialKind, SourceLoc};
use crate::geometry::SurfaceInteraction;
use crate::texture::{bump, FloatTexture, MipMap, SpectrumTexture, TextureEvalContext};
use std::sync::Arc;

/// Which `MaterialKind` field a texture drives (pbrt-v4 parameter names in the comments).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Param {
    /// "reflectance"
    Reflectance,
    /// "transmittance"
    Transmittance,
    /// "albedo"
    Albedo,
    /// "eta": spectrum for conductors, float for dielectrics and coated diffuse.
    Eta,
    /// "k"
    K,
    /// "uroughness" / "vroughness" (also what "roughness" sets)
    URoughness,
    VRoughness,
    /// "g", "thickness"
    G,
    Thickness,
    /// "interface.eta", "interface.uroughness", "interface.vroughness"
    InterfaceEta,
    InterfaceURoughness,
    InterfaceVRoughness,
    /// "conductor.eta", "conductor.k", "conductor.uroughness", "conductor.vroughness"
    ConductorEta,
    ConductorK,
    ConductorURoughness,
    ConductorVRoughness,
}

impl Param {
    /// The parameter of that pbrt-v4 name, and whether it is a spectrum (vs float) for the
    /// given material kind; `None` if that material has no such texturable parameter.
    pub fn of(name: &str, kind: &MaterialKind) -> Option<(Param, bool)> {
        use MaterialKind as K;
        let conductor = matches!(kind, K::Conductor { .. });
        Some(match name {
            "reflectance" => (Param::Reflectance, true),
            "transmittance" if matches!(kind, K::DiffuseTransmission { .. }) => {
                (Param::Transmittance, true)
            }
            "albedo" => (Param::Albedo, true),
            "eta" => (Param::Eta, conductor),
            "k" if conductor => (Param::K, true),
            "uroughness" => (Param::URoughness, false),
            "vroughness" => (Param::VRoughness, false),
            "g" => (Param::G, false),
            "thickness" => (Param::Thickness, false),
            "interface.eta" => (Param::InterfaceEta, false),
            "interface.uroughness" => (Param::InterfaceURoughness, false),
            "interface.vroughness" => (Param::InterfaceVRoughness, false),
            "conductor.eta" => (Param::ConductorEta, true),
            "conductor.k" => (Param::ConductorK, true),
            "conductor.uroughness" => (Param::ConductorURoughness, false),
            "conductor.vroughness" => (Param::ConductorVRoughness, false),
            _ => return None,
        })
    }
}

#[derive(Clone, Debug)]
pub enum Slot {
    Float(Param, Arc<FloatTexture>),
    Spectrum(Param, Arc<SpectrumTexture>),
}

#[derive(Clone, Debug)]
pub struct TexturedMaterial {
    /// The constant parameters; slots override fields per hit.
    pub kind: MaterialKind,
    pub slots: Vec<Slot>,
    pub displacement: Option<Arc<FloatTexture>>,
    pub normal_map: Option<(Arc<MipMap>, crate::desc::NormalMapLookup)>,
    pub loc: SourceLoc,
}

impl TexturedMaterial {
    /// Perturbs the shading frame by the normal map or displacement (normal map wins, as in
    /// pbrt-v4).
    #[inline]
    pub fn shade(&self, si: &mut SurfaceInteraction) {
        if let Some((nm, lookup)) = &self.normal_map {
            let (dpdu, dpdv) = bump::normal_map(nm, lookup, si);
            bump::apply_shading(si, dpdu, dpdv);
        } else if let Some(d) = &self.displacement {
            let (dpdu, dpdv) = bump::bump_map(d, si);
            bump::apply_shading(si, dpdu, dpdv);
        } else {
            return;
        }
        // A perturbed normal can put `wo` below the shading hemisphere just as interpolated
        // normals can: adapt again (the scene adapted the unperturbed one at the hit).
        si.adapt_shading_normal();
    }

    /// The parameters at this hit.
    pub fn kind_at(&self, ctx: &TextureEvalContext) -> MaterialKind {
        use MaterialKind as K;
        let mut k = self.kind.clone();
        for s in &self.slots {
            match (s, &mut k) {
                (Slot::Spectrum(p, t), kind) => {
                    let v = t.evaluate(ctx);
                    match (p, kind) {
                        (Param::Reflectance, K::Diffuse { reflectance })
                        | (Param::Reflectance, K::DiffuseTransmission { reflectance, .. })
                        | (Param::Reflectance, K::CoatedDiffuse { reflectance, .. }) => {
                            *reflectance = v
                        }
                        (Param::Reflectance, K::Conductor { reflectance, .. })
                        | (Param::Reflectance, K::CoatedConductor { reflectance, .. }) => {
                            *reflectance = Some(v)
                        }
                        (Param::Transmittance, K::DiffuseTransmission { transmittance, .. }) => {
                            *transmittance = v
                        }
                        (Param::Albedo, K::CoatedDiffuse { albedo, .. })
                        | (Param::Albedo, K::CoatedConductor { albedo, .. }) => *albedo = v,
                        (Param::Eta, K::Conductor { eta, .. }) => *eta = v,
                        (Param::K, K::Conductor { k, .. }) => *k = v,
                        (Param::ConductorEta, K::CoatedConductor { conductor_eta, .. }) => {
                            *conductor_eta = v
                        }
                        (Param::ConductorK, K::CoatedConductor { conductor_k, .. }) => {
                            *conductor_k = v
                        }
                        _ => {}
                    }
                }
                (Slot::Float(p, t), kind) => {
                    let v = t.evaluate(ctx);
                    match (p, kind) {
                        (Param::Eta, K::Dielectric { eta, .. })
                        | (Param::Eta, K::ThinDielectric { eta })
                        | (Param::Eta, K::CoatedDiffuse { eta, .. }) => *eta = v,
                        (Param::URoughness, K::Conductor { roughness, .. })
                        | (Param::URoughness, K::Dielectric { roughness, .. })
                        | (Param::URoughness, K::CoatedDiffuse { roughness, .. }) => {
                            roughness.u = v
                        }
                        (Param::VRoughness, K::Conductor { roughness, .. })
                        | (Param::VRoughness, K::Dielectric { roughness, .. })
                        | (Param::VRoughness, K::CoatedDiffuse { roughness, .. }) => {
                            roughness.v = v
                        }
                        (Param::G, K::CoatedDiffuse { g, .. })
                        | (Param::G, K::CoatedConductor { g, .. }) => *g = v,
                        (Param::Thickness, K::CoatedDiffuse { thickness, .. })
                        | (Param::Thickness, K::CoatedConductor { thickness, .. }) => {
                            *thickness = v
                        }
                        (Param::InterfaceEta, K::CoatedConductor { interface_eta, .. }) => {
                            *interface_eta = v
                        }
                        (
                            Param::InterfaceURoughness,
                            K::CoatedConductor {
                                interface_roughness,
                                ..
                            },
                        ) => interface_roughness.u = v,
                        (
                            Param::InterfaceVRoughness,
                            K::CoatedConductor {
                                interface_roughness,
                                ..
                            },
                        ) => interface_roughness.v = v,
                        (
                            Param::ConductorURoughness,
                            K::CoatedConductor {
                                conductor_roughness,
                                ..
                            },
                        ) => conductor_roughness.u = v,
                        (
                            Param::ConductorVRoughness,
                            K::CoatedConductor {
                                conductor_roughness,
                                ..
                            },
                        ) => conductor_roughness.v = v,
                        _ => {}
                    }
                }
            }
        }
        k
    }

    /// The material with this hit's parameters (no allocation: materials other than mix
    /// are plain data).
    #[inline]
    pub fn at(&self, si: &SurfaceInteraction) -> Material {
        let ctx = TextureEvalContext::from_interaction(si);
        Material::from_kind(&self.kind_at(&ctx))
    }
}
