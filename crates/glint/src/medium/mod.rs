//! Participating media: what lies between surfaces (pbrt-v4 `Medium`). A ray carries the
//! medium it travels in; surfaces with a [`MediumInterface`] that is a transition change it
//! as the ray crosses them, every other surface leaves it as it is (pbrt-v4
//! `SurfaceInteraction::SetIntersectionProperties`).

pub mod homogeneous;

pub use homogeneous::HomogeneousMedium;

use crate::desc::{MediumDesc, MediumKind};
use crate::material::bsdf::phase::HgPhase;
use crate::math::Rgb;
use glam::Vec3;

/// "No medium": vacuum, for a ray's medium and for either side of an interface.
pub const VACUUM: u32 = u32::MAX;

/// The closed set of media.
#[derive(Clone, Debug)]
pub enum Medium {
    Homogeneous(HomogeneousMedium),
}

/// What happened along a ray segment through a medium: a scattering event at `t` (in
/// units of the segment's direction length), or none before the segment's end. `weight`
/// multiplies the path throughput (the estimator's f / pdf).
#[derive(Clone, Copy, Debug)]
pub enum MediumEvent {
    Scatter { t: f32, weight: Rgb },
    Pass { weight: Rgb },
}

impl Medium {
    pub fn from_desc(d: &MediumDesc) -> Medium {
        match d.kind {
            MediumKind::Homogeneous {
                sigma_a,
                sigma_s,
                g,
                le,
            } => Medium::Homogeneous(HomogeneousMedium::new(sigma_a, sigma_s, g, le)),
        }
    }

    /// Transmittance over `distance` (world units).
    #[inline]
    pub fn transmittance(&self, distance: f32) -> Rgb {
        match self {
            Medium::Homogeneous(m) => m.transmittance(distance),
        }
    }

    /// Samples a scattering event along a segment of `distance` (world units; may be
    /// infinite): `u_channel` picks the channel whose extinction drives the distance, `u`
    /// the distance.
    #[inline]
    pub fn sample(&self, distance: f32, u_channel: f32, u: f32) -> MediumEvent {
        match self {
            Medium::Homogeneous(m) => m.sample(distance, u_channel, u),
        }
    }

    /// Radiance the medium emits along a segment of `distance` towards its start,
    /// attenuated on the way: ∫₀ᵈ T(t) σ_a Le dt.
    #[inline]
    pub fn emission(&self, distance: f32) -> Rgb {
        match self {
            Medium::Homogeneous(m) => m.emission(distance),
        }
    }

    #[inline]
    pub fn is_emissive(&self) -> bool {
        match self {
            Medium::Homogeneous(m) => !m.le.is_black(),
        }
    }

    #[inline]
    pub fn phase(&self) -> HgPhase {
        match self {
            Medium::Homogeneous(m) => m.phase,
        }
    }
}

/// The media on the two sides of a surface; `inside` is the side its normal points away
/// from (pbrt-v4 `MediumInterface`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct MediumInterface {
    pub inside: u32,
    pub outside: u32,
}

impl MediumInterface {
    /// The medium a ray leaving the surface (normal `n`) in direction `w` enters (pbrt-v4
    /// `Interaction::GetMedium(w)`).
    #[inline]
    pub fn towards(&self, n: Vec3, w: Vec3) -> u32 {
        if w.dot(n) > 0.0 {
            self.outside
        } else {
            self.inside
        }
    }
}
