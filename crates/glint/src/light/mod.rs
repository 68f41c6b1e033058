//! Lights: point, spot, distant, diffuse area lights on shapes, uniform and image infinite
//! lights;
//! plus the light samplers that choose one light for next-event estimation.

pub mod area;
pub mod bounds;
pub mod bvh;
pub mod distant;
pub mod image_infinite;
pub mod infinite;
pub mod point;
pub mod sampler;
pub mod spot;
#[cfg(test)]
mod tests;

pub use area::{AreaShape, DiffuseAreaLight, EmissionImage};
pub use distant::DistantLight;
pub use image_infinite::{EnvMapping, ImageInfiniteLight};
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
    /// Boxed: the distributions and transforms would make every `Light` large.
    ImageInfinite(Box<ImageInfiniteLight>),
}

impl Light {
    /// Delta lights (point, spot, distant) cannot be hit by rays; MIS weights them 1.
    #[inline]
    pub fn is_delta(&self) -> bool {
        matches!(self, Light::Point(_) | Light::Spot(_) | Light::Distant(_))
    }

    /// Samples incident radiance at `ctx` (pbrt-v4 `SampleLi` with
    /// `LightSamplingMode::WithoutMIS`: the pdf covers every direction the light emits in).
    #[inline]
    pub fn sample_li(
        &self,
        ctx: &LightSampleContext,
        u: Vec2,
        shapes: &Shapes,
    ) -> Option<LightLiSample> {
        self.sample_li_mode(ctx, u, shapes, false)
    }

    /// `sample_li` for callers that weight light samples against BSDF samples with MIS
    /// (pbrt-v4 `LightSamplingMode::WithMIS`, "allowIncompletePDF"): image environment
    /// maps then sample their compensated distribution, which leaves the dim part of the
    /// map (below its average) to BSDF sampling. Pair it with [`Light::pdf_li_mis`].
    #[inline]
    pub fn sample_li_mis(
        &self,
        ctx: &LightSampleContext,
        u: Vec2,
        shapes: &Shapes,
    ) -> Option<LightLiSample> {
        self.sample_li_mode(ctx, u, shapes, true)
    }

    #[inline]
    fn sample_li_mode(
        &self,
        ctx: &LightSampleContext,
        u: Vec2,
        shapes: &Shapes,
        mis: bool,
    ) -> Option<LightLiSample> {
        let s = match self {
            Light::Point(l) => l.sample_li(ctx),
            Light::Spot(l) => l.sample_li(ctx),
            Light::Distant(l) => l.sample_li(ctx),
            Light::DiffuseArea(l) => l.sample_li(ctx, u, shapes),
            Light::UniformInfinite(l) => l.sample_li(u),
            Light::ImageInfinite(l) => l.sample_li(u, mis),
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
        self.pdf_li_mode(ctx, wi, p_hit, n_hit, shapes, false)
    }

    /// The pdf of [`Light::sample_li_mis`].
    #[inline]
    pub fn pdf_li_mis(
        &self,
        ctx: &LightSampleContext,
        wi: Vec3,
        p_hit: Vec3,
        n_hit: Vec3,
        shapes: &Shapes,
    ) -> f32 {
        self.pdf_li_mode(ctx, wi, p_hit, n_hit, shapes, true)
    }

    #[inline]
    fn pdf_li_mode(
        &self,
        ctx: &LightSampleContext,
        wi: Vec3,
        p_hit: Vec3,
        n_hit: Vec3,
        shapes: &Shapes,
        mis: bool,
    ) -> f32 {
        match self {
            Light::DiffuseArea(l) => l.pdf_li(ctx, wi, p_hit, n_hit, shapes),
            Light::UniformInfinite(l) => l.pdf_li(wi),
            Light::ImageInfinite(l) => l.pdf_li(wi, mis),
            _ => 0.0,
        }
    }

    /// Radiance leaving an area light's surface with normal `n` and surface coordinates
    /// `uv` towards `w`.
    #[inline]
    pub fn l(&self, n: Vec3, uv: Vec2, w: Vec3) -> Rgb {
        match self {
            Light::DiffuseArea(l) => l.l(n, uv, w),
            _ => Rgb::BLACK,
        }
    }

    /// Radiance an escaping ray with direction `d` receives from an infinite light.
    #[inline]
    pub fn le(&self, d: Vec3) -> Rgb {
        match self {
            Light::UniformInfinite(l) => l.le(d),
            Light::ImageInfinite(l) => l.le(d),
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
            Light::ImageInfinite(l) => l.phi(scene_radius),
        }
    }
}
