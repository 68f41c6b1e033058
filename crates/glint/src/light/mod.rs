//! Lights: point, spot, distant, diffuse area lights on shapes, and uniform infinite light;
//! plus the light samplers that choose one light for next-event estimation.

pub mod area;
pub mod distant;
pub mod infinite;
pub mod point;
pub mod sampler;
pub mod spot;

pub use area::{AreaShape, DiffuseAreaLight};
pub use distant::DistantLight;
pub use infinite::UniformInfiniteLight;
pub use point::PointLight;
pub use sampler::LightSampler;
pub use spot::SpotLight;

use crate::geometry::SurfaceInteraction;
use crate::math::Rgb;
use crate::scene::Shapes;
use glam::{Vec2, Vec3};

/// The receiving point of a light sample.
#[derive(Clone, Copy, Debug)]
pub struct LightSampleContext {
    pub p: Vec3,
    pub p_error: Vec3,
    /// Geometric normal at the receiver (zero if none).
    pub n: Vec3,
}

impl LightSampleContext {
    pub fn from_interaction(si: &SurfaceInteraction) -> Self {
        LightSampleContext {
            p: si.p,
            p_error: si.p_error,
            n: si.n,
        }
    }
}

/// Incident radiance from a sampled point on a light.
#[derive(Clone, Copy, Debug)]
pub struct LightLiSample {
    pub l: Rgb,
    /// Unit direction from the receiver towards the light.
    pub wi: Vec3,
    /// Solid-angle pdf, or 1 for delta lights.
    pub pdf: f32,
    pub p_light: Vec3,
    pub p_light_error: Vec3,
    pub n_light: Vec3,
    /// The light is at infinity (shadow rays run unbounded in direction `wi`).
    pub at_infinity: bool,
}

#[derive(Clone, Debug)]
pub enum Light {
    Point(PointLight),
    Spot(SpotLight),
    Distant(DistantLight),
    DiffuseArea(DiffuseAreaLight),
    UniformInfinite(UniformInfiniteLight),
}

impl Light {
    /// Delta lights (point, spot, distant) cannot be hit by rays; MIS weights them 1.
    #[inline]
    pub fn is_delta(&self) -> bool {
        matches!(self, Light::Point(_) | Light::Spot(_) | Light::Distant(_))
    }

    #[inline]
    pub fn sample_li(
        &self,
        ctx: &LightSampleContext,
        u: Vec2,
        shapes: &Shapes,
    ) -> Option<LightLiSample> {
        let s = match self {
            Light::Point(l) => l.sample_li(ctx),
            Light::Spot(l) => l.sample_li(ctx),
            Light::Distant(l) => l.sample_li(ctx),
            Light::DiffuseArea(l) => l.sample_li(ctx, u, shapes),
            Light::UniformInfinite(l) => l.sample_li(u),
        }?;
        (s.pdf > 0.0 && !s.l.is_black() && s.l.is_finite()).then_some(s)
    }

    /// Solid-angle pdf that `sample_li` from `ctx` produces the point `p_hit` (normal
    /// `n_hit`) on this light, or direction `wi` for infinite lights.
    #[inline]
    pub fn pdf_li(
        &self,
        ctx: &LightSampleContext,
        wi: Vec3,
        p_hit: Vec3,
        n_hit: Vec3,
        shapes: &Shapes,
    ) -> f32 {
        match self {
            Light::DiffuseArea(l) => l.pdf_li(ctx, p_hit, n_hit, shapes),
            Light::UniformInfinite(l) => l.pdf_li(wi),
            _ => 0.0,
        }
    }

    /// Radiance leaving an area light's surface at `p` with normal `n` towards `w`.
    #[inline]
    pub fn l(&self, n: Vec3, w: Vec3) -> Rgb {
        match self {
            Light::DiffuseArea(l) => l.l(n, w),
            _ => Rgb::BLACK,
        }
    }

    /// Radiance an escaping ray with direction `d` receives from an infinite light.
    #[inline]
    pub fn le(&self, d: Vec3) -> Rgb {
        match self {
            Light::UniformInfinite(l) => l.le(d),
            _ => Rgb::BLACK,
        }
    }

    /// Emitted power, for the power light sampler.
    pub fn phi(&self, shapes: &Shapes, scene_radius: f32) -> Rgb {
        match self {
            Light::Point(l) => l.phi(),
            Light::Spot(l) => l.phi(),
            Light::Distant(l) => l.phi(scene_radius),
            Light::DiffuseArea(l) => l.phi(shapes),
            Light::UniformInfinite(l) => l.phi(scene_radius),
        }
    }
}
