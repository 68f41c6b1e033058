//! BxDFs in a local shading frame (z = shading normal), and the `Bsdf` that wraps one with
//! its frame. pbrt-v4 conventions: `f` includes no cosine; `wo` and `wi` point away from
//! the surface; specular lobes are Dirac deltas sampled with `pdf` = lobe probability.

pub mod conductor;
pub mod dielectric;
pub mod diffuse;
pub mod fresnel;

pub use conductor::ConductorBxdf;
pub use dielectric::DielectricBxdf;
pub use diffuse::DiffuseBxdf;

use crate::math::{Frame, Rgb};
use glam::{Vec2, Vec3};

/// Whether radiance (camera paths) or importance (light paths) is transported; refraction
/// scales radiance by 1/η² but not importance (Veach 1997, §5.2).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TransportMode {
    Radiance,
    Importance,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LobeKind {
    DiffuseReflection,
    DiffuseTransmission,
    GlossyReflection,
    GlossyTransmission,
    SpecularReflection,
    SpecularTransmission,
}

impl LobeKind {
    #[inline]
    pub fn is_specular(self) -> bool {
        matches!(
            self,
            LobeKind::SpecularReflection | LobeKind::SpecularTransmission
        )
    }
    #[inline]
    pub fn is_transmission(self) -> bool {
        matches!(
            self,
            LobeKind::DiffuseTransmission
                | LobeKind::GlossyTransmission
                | LobeKind::SpecularTransmission
        )
    }
}

#[derive(Clone, Copy, Debug)]
pub struct BsdfSample {
    pub f: Rgb,
    pub wi: Vec3,
    pub pdf: f32,
    pub kind: LobeKind,
    /// Relative index of refraction across the surface for transmission, 1 otherwise.
    pub eta: f32,
}

/// The closed set of BxDFs.
#[derive(Clone, Copy, Debug)]
pub enum Bxdf {
    Diffuse(DiffuseBxdf),
    Conductor(ConductorBxdf),
    Dielectric(DielectricBxdf),
}

impl Bxdf {
    #[inline]
    pub fn f(&self, wo: Vec3, wi: Vec3, mode: TransportMode) -> Rgb {
        match self {
            Bxdf::Diffuse(b) => b.f(wo, wi),
            Bxdf::Conductor(b) => b.f(wo, wi),
            Bxdf::Dielectric(b) => b.f(wo, wi, mode),
        }
    }
    #[inline]
    pub fn sample_f(&self, wo: Vec3, uc: f32, u: Vec2, mode: TransportMode) -> Option<BsdfSample> {
        match self {
            Bxdf::Diffuse(b) => b.sample_f(wo, u),
            Bxdf::Conductor(b) => b.sample_f(wo),
            Bxdf::Dielectric(b) => b.sample_f(wo, uc, mode),
        }
    }
    #[inline]
    pub fn pdf(&self, wo: Vec3, wi: Vec3) -> f32 {
        match self {
            Bxdf::Diffuse(b) => b.pdf(wo, wi),
            Bxdf::Conductor(_) | Bxdf::Dielectric(_) => 0.0,
        }
    }
    /// True if every lobe is a delta distribution (no light sampling possible).
    #[inline]
    pub fn is_specular(&self) -> bool {
        !matches!(self, Bxdf::Diffuse(_))
    }
    /// The hemispherical albedo estimate used for AOVs and simple shading.
    pub fn albedo(&self) -> Rgb {
        match self {
            Bxdf::Diffuse(b) => b.r,
            Bxdf::Conductor(b) => fresnel::fr_complex_rgb(1.0, b.eta, b.k),
            Bxdf::Dielectric(_) => Rgb::WHITE,
        }
    }
}

/// A BxDF placed on a surface: the shading frame and the geometric normal (used to tell
/// reflection from transmission in world space).
#[derive(Clone, Copy, Debug)]
pub struct Bsdf {
    pub frame: Frame,
    pub ng: Vec3,
    pub bxdf: Bxdf,
}

impl Bsdf {
    pub fn new(ns: Vec3, dpdu: Vec3, ng: Vec3, bxdf: Bxdf) -> Bsdf {
        let t = dpdu - ns * ns.dot(dpdu);
        let frame = if t.length_squared() > 1e-12 {
            let x = t.normalize();
            Frame {
                x,
                y: ns.cross(x),
                z: ns,
            }
        } else {
            Frame::from_z(ns)
        };
        Bsdf { frame, ng, bxdf }
    }

    #[inline]
    pub fn f(&self, wo: Vec3, wi: Vec3, mode: TransportMode) -> Rgb {
        let (lo, li) = (self.frame.to_local(wo), self.frame.to_local(wi));
        if lo.z == 0.0 {
            return Rgb::BLACK;
        }
        self.bxdf.f(lo, li, mode)
    }

    #[inline]
    pub fn sample_f(&self, wo: Vec3, uc: f32, u: Vec2, mode: TransportMode) -> Option<BsdfSample> {
        let lo = self.frame.to_local(wo);
        if lo.z == 0.0 {
            return None;
        }
        let mut s = self.bxdf.sample_f(lo, uc, u, mode)?;
        if s.pdf == 0.0 || s.f.is_black() || s.wi.z == 0.0 || !s.f.is_finite() {
            return None;
        }
        s.wi = self.frame.from_local(s.wi);
        Some(s)
    }

    #[inline]
    pub fn pdf(&self, wo: Vec3, wi: Vec3) -> f32 {
        let lo = self.frame.to_local(wo);
        if lo.z == 0.0 {
            return 0.0;
        }
        self.bxdf.pdf(lo, self.frame.to_local(wi))
    }

    /// Every specular lobe at once with its weight f·|cos θ|/pdf-free factor (Fresnel and
    /// the 1/η² radiance scaling), for Whitted-style recursion that follows both branches.
    pub fn specular_lobes(&self, wo: Vec3, mode: TransportMode) -> ([(Vec3, Rgb); 2], usize) {
        let lo = self.frame.to_local(wo);
        let mut out = [(Vec3::ZERO, Rgb::BLACK); 2];
        let mut n = 0;
        match &self.bxdf {
            Bxdf::Diffuse(_) => {}
            Bxdf::Conductor(b) => {
                let wi = Vec3::new(-lo.x, -lo.y, lo.z);
                out[0] = (
                    self.frame.from_local(wi),
                    fresnel::fr_complex_rgb(lo.z.abs(), b.eta, b.k),
                );
                n = 1;
            }
            Bxdf::Dielectric(b) => {
                let r = fresnel::fr_dielectric(lo.z, b.eta);
                let wi = Vec3::new(-lo.x, -lo.y, lo.z);
                out[0] = (self.frame.from_local(wi), Rgb::splat(r));
                n = 1;
                if let Some((wt, etap)) = fresnel::refract(lo, Vec3::Z, b.eta) {
                    let mut t = 1.0 - r;
                    if mode == TransportMode::Radiance {
                        t /= etap * etap;
                    }
                    if t > 0.0 {
                        out[1] = (self.frame.from_local(wt), Rgb::splat(t));
                        n = 2;
                    }
                }
            }
        }
        (out, n)
    }
}

#[inline]
pub fn same_hemisphere(a: Vec3, b: Vec3) -> bool {
    a.z * b.z > 0.0
}
