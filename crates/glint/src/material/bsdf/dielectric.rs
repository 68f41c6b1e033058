//! Dielectric interfaces (pbrt-v4 `DielectricBxDF`): Fresnel-weighted reflection and
//! refraction, smooth (Dirac deltas) or rough (Trowbridge–Reitz microfacets with the
//! generalised half vector ωm ∝ η'ωi + ωo), with total internal reflection, the 1/η'²
//! radiance scaling on transmission in `Radiance` mode, and pass-through when η = 1.

use super::microfacet::{face_forward, reflect, TrowbridgeReitz};
use super::{fresnel, same_hemisphere, BsdfSample, BxdfFlags, TransportMode};
use crate::math::Rgb;
use glam::{Vec2, Vec3};

#[derive(Clone, Copy, Debug)]
pub struct DielectricBxdf {
    pub eta: f32,
    pub distrib: TrowbridgeReitz,
}

impl DielectricBxdf {
    pub fn new(eta: f32, distrib: TrowbridgeReitz) -> DielectricBxdf {
        DielectricBxdf { eta, distrib }
    }

    pub fn smooth(eta: f32) -> DielectricBxdf {
        DielectricBxdf {
            eta,
            distrib: TrowbridgeReitz::SMOOTH,
        }
    }

    #[inline]
    pub fn is_smooth(&self) -> bool {
        self.eta == 1.0 || self.distrib.effectively_smooth()
    }

    #[inline]
    pub fn flags(&self) -> BxdfFlags {
        let fl = if self.eta == 1.0 {
            BxdfFlags::TRANSMISSION
        } else {
            BxdfFlags::REFLECTION | BxdfFlags::TRANSMISSION
        };
        fl | if self.distrib.effectively_smooth() {
            BxdfFlags::SPECULAR
        } else {
            BxdfFlags::GLOSSY
        }
    }

    /// The generalised half vector for (wo, wi) in the upper hemisphere, with the relative
    /// index η' crossed, or `None` for degenerate or back-facing configurations.
    #[inline]
    fn half_vector(&self, wo: Vec3, wi: Vec3) -> Option<(Vec3, f32, bool)> {
        let (cos_o, cos_i) = (wo.z, wi.z);
        let reflect = cos_i * cos_o > 0.0;
        let etap = if reflect {
            1.0
        } else if cos_o > 0.0 {
            self.eta
        } else {
            1.0 / self.eta
        };
        let wm = wi * etap + wo;
        if cos_i == 0.0 || cos_o == 0.0 || wm.length_squared() == 0.0 {
            return None;
        }
        let wm = face_forward(wm.normalize(), Vec3::Z);
        // Discard back-facing microfacets.
        if wm.dot(wi) * cos_i < 0.0 || wm.dot(wo) * cos_o < 0.0 {
            return None;
        }
        Some((wm, etap, reflect))
    }

    #[inline]
    pub fn f(&self, wo: Vec3, wi: Vec3, mode: TransportMode) -> Rgb {
        if self.is_smooth() {
            return Rgb::BLACK;
        }
        let Some((wm, etap, refl)) = self.half_vector(wo, wi) else {
            return Rgb::BLACK;
        };
        let fr = fresnel::fr_dielectric(wo.dot(wm), self.eta);
        if refl {
            Rgb::splat(self.distrib.d(wm) * self.distrib.g(wo, wi) * fr / (4.0 * wi.z * wo.z).abs())
        } else {
            let s = wi.dot(wm) + wo.dot(wm) / etap;
            let denom = s * s * wi.z * wo.z;
            let mut ft = self.distrib.d(wm)
                * (1.0 - fr)
                * self.distrib.g(wo, wi)
                * (wi.dot(wm) * wo.dot(wm) / denom).abs();
            if mode == TransportMode::Radiance {
                ft /= etap * etap;
            }
            Rgb::splat(ft)
        }
    }

    #[inline]
    pub fn sample_f(
        &self,
        wo: Vec3,
        uc: f32,
        u: Vec2,
        mode: TransportMode,
        sf: BxdfFlags,
    ) -> Option<BsdfSample> {
        if self.is_smooth() {
            if self.eta == 1.0 {
                // Index-matched: the surface is invisible; pass straight through.
                if !sf.contains(BxdfFlags::TRANSMISSION) {
                    return None;
                }
                return Some(BsdfSample::new(
                    Rgb::splat(1.0 / wo.z.abs()),
                    -wo,
                    1.0,
                    BxdfFlags::SPECULAR_TRANSMISSION,
                    1.0,
                ));
            }
            let r = fresnel::fr_dielectric(wo.z, self.eta);
            let t = 1.0 - r;
            let (pr, pt) = super::lobe_probabilities(r, t, sf)?;
            if uc < pr / (pr + pt) {
                let wi = Vec3::new(-wo.x, -wo.y, wo.z);
                return Some(BsdfSample::new(
                    Rgb::splat(r / wi.z.abs()),
                    wi,
                    pr / (pr + pt),
                    BxdfFlags::SPECULAR_REFLECTION,
                    1.0,
                ));
            }
            let (wi, etap) = fresnel::refract(wo, Vec3::Z, self.eta)?;
            let mut ft = t / wi.z.abs();
            if mode == TransportMode::Radiance {
                ft /= etap * etap;
            }
            return Some(BsdfSample::new(
                Rgb::splat(ft),
                wi,
                pt / (pr + pt),
                BxdfFlags::SPECULAR_TRANSMISSION,
                etap,
            ));
        }
        // Rough: sample a visible microfacet normal, then reflect or refract by Fresnel.
        let wm = self.distrib.sample_wm(wo, u);
        let r = fresnel::fr_dielectric(wo.dot(wm), self.eta);
        let t = 1.0 - r;
        let (pr, pt) = super::lobe_probabilities(r, t, sf)?;
        if uc < pr / (pr + pt) {
            let wi = reflect(wo, wm);
            if !same_hemisphere(wo, wi) {
                return None;
            }
            let pdf = self.distrib.pdf(wo, wm) / (4.0 * wo.dot(wm).abs()) * pr / (pr + pt);
            let f = self.distrib.d(wm) * self.distrib.g(wo, wi) * r / (4.0 * wi.z * wo.z);
            Some(BsdfSample::new(
                Rgb::splat(f),
                wi,
                pdf,
                BxdfFlags::GLOSSY_REFLECTION,
                1.0,
            ))
        } else {
            let (wi, etap) = fresnel::refract(wo, wm, self.eta)?;
            if same_hemisphere(wo, wi) || wi.z == 0.0 {
                return None;
            }
            let s = wi.dot(wm) + wo.dot(wm) / etap;
            let denom = s * s;
            let dwm_dwi = wi.dot(wm).abs() / denom;
            let pdf = self.distrib.pdf(wo, wm) * dwm_dwi * pt / (pr + pt);
            let mut ft = t
                * self.distrib.d(wm)
                * self.distrib.g(wo, wi)
                * (wi.dot(wm) * wo.dot(wm) / (wi.z * wo.z * denom)).abs();
            if mode == TransportMode::Radiance {
                ft /= etap * etap;
            }
            Some(BsdfSample::new(
                Rgb::splat(ft),
                wi,
                pdf,
                BxdfFlags::GLOSSY_TRANSMISSION,
                etap,
            ))
        }
    }

    #[inline]
    pub fn pdf(&self, wo: Vec3, wi: Vec3, sf: BxdfFlags) -> f32 {
        if self.is_smooth() {
            return 0.0;
        }
        let Some((wm, etap, refl)) = self.half_vector(wo, wi) else {
            return 0.0;
        };
        let r = fresnel::fr_dielectric(wo.dot(wm), self.eta);
        let t = 1.0 - r;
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
        if pr == 0.0 && pt == 0.0 {
            return 0.0;
        }
        if refl {
            self.distrib.pdf(wo, wm) / (4.0 * wo.dot(wm).abs()) * pr / (pr + pt)
        } else {
            let s = wi.dot(wm) + wo.dot(wm) / etap;
            let dwm_dwi = wi.dot(wm).abs() / (s * s);
            self.distrib.pdf(wo, wm) * dwm_dwi * pt / (pr + pt)
        }
    }
}
