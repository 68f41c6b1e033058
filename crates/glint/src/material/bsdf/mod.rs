//! BxDFs in a local shading frame (z = shading normal), and the `Bsdf` that wraps one with
//! its frame. pbrt-v4 conventions: `f` includes no cosine; `wo` and `wi` point away from
//! the surface; specular lobes are Dirac deltas sampled with `pdf` = lobe probability.

pub mod conductor;
pub mod dielectric;
pub mod diffuse;
pub mod diffuse_transmission;
pub mod diffuse_x8;
pub mod fresnel;
pub mod layered;
pub mod microfacet;
pub mod phase;
pub mod rng;
pub mod thin_dielectric;

#[cfg(test)]
mod chi2;
#[cfg(test)]
mod tests;

pub use conductor::ConductorBxdf;
pub use dielectric::DielectricBxdf;
pub use diffuse::DiffuseBxdf;
pub use diffuse_transmission::DiffuseTransmissionBxdf;
pub use layered::{CoatedConductorBxdf, CoatedDiffuseBxdf, LayeredBxdf};
pub use microfacet::TrowbridgeReitz;
pub use phase::HgPhase;
pub use thin_dielectric::ThinDielectricBxdf;

use crate::math::{Frame, Rgb};
use glam::{Vec2, Vec3};
use std::ops::BitOr;

/// Whether radiance (camera paths) or importance (light paths) is transported; refraction
/// scales radiance by 1/η² but not importance (Veach 1997, §5.2).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TransportMode {
    Radiance,
    Importance,
}

impl TransportMode {
    /// The adjoint mode (pbrt-v4 `!mode`).
    #[inline]
    pub fn flip(self) -> TransportMode {
        match self {
            TransportMode::Radiance => TransportMode::Importance,
            TransportMode::Importance => TransportMode::Radiance,
        }
    }
}

/// pbrt-v4 `BxDFFlags` (and, with only the REFLECTION/TRANSMISSION bits, the
/// `BxDFReflTransFlags` that restrict sampling).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct BxdfFlags(pub u8);

impl BxdfFlags {
    pub const UNSET: BxdfFlags = BxdfFlags(0);
    pub const REFLECTION: BxdfFlags = BxdfFlags(1);
    pub const TRANSMISSION: BxdfFlags = BxdfFlags(2);
    pub const DIFFUSE: BxdfFlags = BxdfFlags(4);
    pub const GLOSSY: BxdfFlags = BxdfFlags(8);
    pub const SPECULAR: BxdfFlags = BxdfFlags(16);
    /// Sampling restriction: every lobe.
    pub const ALL: BxdfFlags = BxdfFlags(3);
    pub const DIFFUSE_REFLECTION: BxdfFlags = BxdfFlags(1 | 4);
    pub const DIFFUSE_TRANSMISSION: BxdfFlags = BxdfFlags(2 | 4);
    pub const GLOSSY_REFLECTION: BxdfFlags = BxdfFlags(1 | 8);
    pub const GLOSSY_TRANSMISSION: BxdfFlags = BxdfFlags(2 | 8);
    pub const SPECULAR_REFLECTION: BxdfFlags = BxdfFlags(1 | 16);
    pub const SPECULAR_TRANSMISSION: BxdfFlags = BxdfFlags(2 | 16);

    /// True if any bit of `o` is set.
    #[inline]
    pub fn contains(self, o: BxdfFlags) -> bool {
        self.0 & o.0 != 0
    }
    #[inline]
    pub fn is_reflective(self) -> bool {
        self.contains(Self::REFLECTION)
    }
    #[inline]
    pub fn is_transmissive(self) -> bool {
        self.contains(Self::TRANSMISSION)
    }
    #[inline]
    pub fn is_diffuse(self) -> bool {
        self.contains(Self::DIFFUSE)
    }
    #[inline]
    pub fn is_glossy(self) -> bool {
        self.contains(Self::GLOSSY)
    }
    #[inline]
    pub fn is_specular(self) -> bool {
        self.contains(Self::SPECULAR)
    }
    /// Some lobe is diffuse or glossy (light sampling can help).
    #[inline]
    pub fn is_non_specular(self) -> bool {
        self.contains(BxdfFlags(4 | 8))
    }
}

impl BitOr for BxdfFlags {
    type Output = BxdfFlags;
    #[inline]
    fn bitor(self, o: BxdfFlags) -> BxdfFlags {
        BxdfFlags(self.0 | o.0)
    }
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
    /// The lobe of a sample with these flags.
    #[inline]
    pub fn from_flags(f: BxdfFlags) -> LobeKind {
        let t = f.is_transmissive();
        if f.is_specular() {
            if t {
                LobeKind::SpecularTransmission
            } else {
                LobeKind::SpecularReflection
            }
        } else if f.is_glossy() {
            if t {
                LobeKind::GlossyTransmission
            } else {
                LobeKind::GlossyReflection
            }
        } else if t {
            LobeKind::DiffuseTransmission
        } else {
            LobeKind::DiffuseReflection
        }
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
    /// The sampled lobe's flags (the same information as `kind`).
    pub flags: BxdfFlags,
    /// pbrt-v4 `pdfIsProportional`: `f` and `pdf` are a random-walk throughput and path
    /// density (layered BSDFs), so f·cos/pdf is a correct weight but `pdf` is not the
    /// density of `wi`; MIS must use `Bsdf::pdf(wo, wi)` instead.
    pub pdf_is_proportional: bool,
}

impl BsdfSample {
    #[inline]
    pub fn new(f: Rgb, wi: Vec3, pdf: f32, flags: BxdfFlags, eta: f32) -> BsdfSample {
        BsdfSample {
            f,
            wi,
            pdf,
            kind: LobeKind::from_flags(flags),
            eta,
            flags,
            pdf_is_proportional: false,
        }
    }
    #[inline]
    pub fn is_specular(&self) -> bool {
        self.flags.is_specular()
    }
}

/// The closed set of BxDFs.
#[derive(Clone, Copy, Debug)]
pub enum Bxdf {
    Diffuse(DiffuseBxdf),
    DiffuseTransmission(DiffuseTransmissionBxdf),
    Conductor(ConductorBxdf),
    Dielectric(DielectricBxdf),
    ThinDielectric(ThinDielectricBxdf),
    CoatedDiffuse(CoatedDiffuseBxdf),
    CoatedConductor(CoatedConductorBxdf),
}

impl Bxdf {
    #[inline]
    pub fn f(&self, wo: Vec3, wi: Vec3, mode: TransportMode) -> Rgb {
        match self {
            Bxdf::Diffuse(b) => b.f(wo, wi),
            Bxdf::DiffuseTransmission(b) => b.f(wo, wi),
            Bxdf::Conductor(b) => b.f(wo, wi),
            Bxdf::Dielectric(b) => b.f(wo, wi, mode),
            Bxdf::ThinDielectric(_) => Rgb::BLACK,
            Bxdf::CoatedDiffuse(b) => b.f(wo, wi, mode),
            Bxdf::CoatedConductor(b) => b.f(wo, wi, mode),
        }
    }
    #[inline]
    pub fn sample_f(&self, wo: Vec3, uc: f32, u: Vec2, mode: TransportMode) -> Option<BsdfSample> {
        let all = BxdfFlags::ALL;
        match self {
            Bxdf::Diffuse(b) => b.sample_f(wo, u, all),
            Bxdf::DiffuseTransmission(b) => b.sample_f(wo, uc, u, all),
            Bxdf::Conductor(b) => b.sample_f(wo, u, all),
            Bxdf::Dielectric(b) => b.sample_f(wo, uc, u, mode, all),
            Bxdf::ThinDielectric(b) => b.sample_f(wo, uc, all),
            Bxdf::CoatedDiffuse(b) => b.sample_f(wo, uc, u, mode),
            Bxdf::CoatedConductor(b) => b.sample_f(wo, uc, u, mode),
        }
    }
    /// The density of `sample_f` (for `Radiance` transport; see `pdf_mode`).
    #[inline]
    pub fn pdf(&self, wo: Vec3, wi: Vec3) -> f32 {
        self.pdf_mode(wo, wi, TransportMode::Radiance)
    }
    #[inline]
    pub fn pdf_mode(&self, wo: Vec3, wi: Vec3, mode: TransportMode) -> f32 {
        let all = BxdfFlags::ALL;
        match self {
            Bxdf::Diffuse(b) => b.pdf(wo, wi, all),
            Bxdf::DiffuseTransmission(b) => b.pdf(wo, wi, all),
            Bxdf::Conductor(b) => b.pdf(wo, wi, all),
            Bxdf::Dielectric(b) => b.pdf(wo, wi, all),
            Bxdf::ThinDielectric(_) => 0.0,
            Bxdf::CoatedDiffuse(b) => b.pdf(wo, wi, mode),
            Bxdf::CoatedConductor(b) => b.pdf(wo, wi, mode),
        }
    }
    #[inline]
    pub fn flags(&self) -> BxdfFlags {
        match self {
            Bxdf::Diffuse(b) => b.flags(),
            Bxdf::DiffuseTransmission(b) => b.flags(),
            Bxdf::Conductor(b) => b.flags(),
            Bxdf::Dielectric(b) => b.flags(),
            Bxdf::ThinDielectric(b) => b.flags(),
            Bxdf::CoatedDiffuse(b) => b.flags(),
            Bxdf::CoatedConductor(b) => b.flags(),
        }
    }
    /// True if every lobe is a delta distribution (no light sampling possible).
    #[inline]
    pub fn is_specular(&self) -> bool {
        !self.flags().is_non_specular()
    }
    /// pbrt-v4 "regularize": roughens near-specular microfacet lobes (α < 0.3 doubled,
    /// clamped to [0.1, 0.3]). Smooth lobes become rough, so call it before `flags`.
    pub fn regularize(&mut self) {
        match self {
            Bxdf::Conductor(b) => b.distrib.regularize(),
            Bxdf::Dielectric(b) => b.distrib.regularize(),
            Bxdf::CoatedDiffuse(b) => b.regularize(),
            Bxdf::CoatedConductor(b) => b.regularize(),
            Bxdf::Diffuse(_) | Bxdf::DiffuseTransmission(_) | Bxdf::ThinDielectric(_) => {}
        }
    }
    /// The hemispherical albedo estimate used for AOVs and simple shading.
    pub fn albedo(&self) -> Rgb {
        match self {
            Bxdf::Diffuse(b) => b.r,
            Bxdf::DiffuseTransmission(b) => b.r + b.t,
            Bxdf::Conductor(b) => fresnel::fr_complex_rgb(1.0, b.eta, b.k),
            Bxdf::Dielectric(_) | Bxdf::ThinDielectric(_) => Rgb::WHITE,
            Bxdf::CoatedDiffuse(b) => b.bottom.r,
            Bxdf::CoatedConductor(b) => fresnel::fr_complex_rgb(1.0, b.bottom.eta, b.bottom.k),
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
    #[inline(always)]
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

    /// Whether the shading frame and the geometric normal agree that (wo, wi) is a
    /// reflection (same side) or a transmission (opposite sides). Where interpolated shading
    /// normals disagree with the true surface, the pair is rejected, so light below a surface
    /// cannot leak through it onto its top (pbrt-v3's rule; Veach 1997 §5.3).
    #[inline]
    fn sides_agree(&self, wo: Vec3, wi: Vec3, lo_z: f32, li_z: f32) -> bool {
        (wo.dot(self.ng) * wi.dot(self.ng) > 0.0) == (lo_z * li_z > 0.0)
    }

    #[inline]
    pub fn f(&self, wo: Vec3, wi: Vec3, mode: TransportMode) -> Rgb {
        let (lo, li) = (self.frame.to_local(wo), self.frame.to_local(wi));
        if lo.z == 0.0 || !self.sides_agree(wo, wi, lo.z, li.z) {
            return Rgb::BLACK;
        }
        self.bxdf.f(lo, li, mode)
    }

    /// [`Bsdf::f`] and [`Bsdf::pdf_mode`] of one direction pair, which a light sample with
    /// MIS needs both of: the pair taken into the shading frame and checked once, not twice.
    #[inline]
    pub fn f_pdf(&self, wo: Vec3, wi: Vec3, mode: TransportMode) -> (Rgb, f32) {
        let (lo, li) = (self.frame.to_local(wo), self.frame.to_local(wi));
        if lo.z == 0.0 || !self.sides_agree(wo, wi, lo.z, li.z) {
            return (Rgb::BLACK, 0.0);
        }
        (self.bxdf.f(lo, li, mode), self.bxdf.pdf_mode(lo, li, mode))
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
        let li_z = s.wi.z;
        s.wi = self.frame.from_local(s.wi);
        if !self.sides_agree(wo, s.wi, lo.z, li_z) {
            return None;
        }
        Some(s)
    }

    #[inline]
    pub fn pdf(&self, wo: Vec3, wi: Vec3) -> f32 {
        self.pdf_mode(wo, wi, TransportMode::Radiance)
    }

    #[inline]
    pub fn pdf_mode(&self, wo: Vec3, wi: Vec3, mode: TransportMode) -> f32 {
        let (lo, li) = (self.frame.to_local(wo), self.frame.to_local(wi));
        if lo.z == 0.0 || !self.sides_agree(wo, wi, lo.z, li.z) {
            return 0.0;
        }
        self.bxdf.pdf_mode(lo, li, mode)
    }

    #[inline]
    pub fn flags(&self) -> BxdfFlags {
        self.bxdf.flags()
    }

    #[inline]
    pub fn regularize(&mut self) {
        self.bxdf.regularize();
    }

    /// Every delta lobe at once with its weight f·|cos θ|/pdf-free factor (Fresnel and
    /// the 1/η² radiance scaling), for Whitted-style recursion that follows both branches.
    /// Rough lobes contribute nothing here (Whitted evaluates them with light samples
    /// through `f`). A smooth coating yields its mirror reflection; when the coated
    /// material is all-delta (smooth coat on a smooth conductor, no scattering medium),
    /// the mirror lobe also carries the light that crossed the coat, in closed form.
    pub fn specular_lobes(&self, wo: Vec3, mode: TransportMode) -> ([(Vec3, Rgb); 2], usize) {
        let lo = self.frame.to_local(wo);
        let mut out = [(Vec3::ZERO, Rgb::BLACK); 2];
        let mut n = 0;
        let mirror = self.frame.from_local(Vec3::new(-lo.x, -lo.y, lo.z));
        match &self.bxdf {
            Bxdf::Diffuse(_) | Bxdf::DiffuseTransmission(_) => {}
            Bxdf::Conductor(b) => {
                if b.distrib.effectively_smooth() {
                    out[0] = (mirror, fresnel::fr_complex_rgb(lo.z.abs(), b.eta, b.k));
                    n = 1;
                }
            }
            Bxdf::Dielectric(b) => {
                if b.is_smooth() {
                    let r = fresnel::fr_dielectric(lo.z, b.eta);
                    out[0] = (mirror, Rgb::splat(r));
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
            Bxdf::ThinDielectric(b) => {
                let (r, t) = b.r_t(lo.z.abs());
                out[0] = (mirror, Rgb::splat(r));
                out[1] = (-wo, Rgb::splat(t));
                n = 2;
            }
            Bxdf::CoatedDiffuse(b) => {
                if b.top.is_smooth() {
                    out[0] = (
                        mirror,
                        Rgb::splat(fresnel::fr_dielectric(lo.z.abs(), b.top.eta)),
                    );
                    n = 1;
                }
            }
            Bxdf::CoatedConductor(b) => {
                if b.top.is_smooth() {
                    let r = fresnel::fr_dielectric(lo.z.abs(), b.top.eta);
                    let mut w = Rgb::splat(r);
                    if self.bxdf.is_specular() {
                        // R + T²·Tr²·Fc / (1 − R·Tr²·Fc): every path through a smooth coat
                        // onto a smooth conductor leaves in the mirror direction.
                        let lo_up = Vec3::new(lo.x, lo.y, lo.z.abs());
                        if let Some((wt, _)) = fresnel::refract(lo_up, Vec3::Z, b.top.eta) {
                            let cos_t = wt.z.abs();
                            let tr = (-b.thickness / cos_t).exp();
                            let fc = fresnel::fr_complex_rgb(cos_t, b.bottom.eta, b.bottom.k);
                            let t = 1.0 - r;
                            w += fc.map(|c| t * t * tr * tr * c / (1.0 - r * tr * tr * c));
                        }
                    }
                    out[0] = (mirror, w);
                    n = 1;
                }
            }
        }
        (out, n)
    }
}

/// The probabilities of choosing reflection (weight `r`) and transmission (weight `t`) when
/// `sf` allows only some lobes; `None` when neither is allowed or both weigh 0.
#[inline]
pub(crate) fn lobe_probabilities(r: f32, t: f32, sf: BxdfFlags) -> Option<(f32, f32)> {
    let pr = if sf.contains(BxdfFlags::REFLECTION) {
        r
    } else {
        0.0
    };
    let pt = if sf.contains(BxdfFlags::TRANSMISSION) {
        t
    } else {
        0.0
    };
    (pr > 0.0 || pt > 0.0).then_some((pr, pt))
}

#[inline]
pub fn same_hemisphere(a: Vec3, b: Vec3) -> bool {
    a.z * b.z > 0.0
}
