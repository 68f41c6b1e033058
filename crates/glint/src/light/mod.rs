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
pub mod triangle_lanes;

pub use area::{AreaShape, DiffuseAreaLight, EmissionImage, LightPlane};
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

/// A ray of light leaving a light (pbrt-v4 `LightLeSample`), for tracing from the lights.
#[derive(Clone, Copy, Debug)]
pub struct LightLeSample {
    pub l: Rgb,
    pub ray: crate::geometry::Ray,
    /// The surface normal at the ray's origin on an area light; zero for the others.
    pub n: Vec3,
    /// Density of the origin: per unit area of the light's surface (area lights) or of the
    /// disk the scene is seen through (distant and infinite lights); 1 for point lights.
    pub pdf_pos: f32,
    /// Solid-angle density of the direction; 1 for distant lights.
    pub pdf_dir: f32,
}

impl LightLeSample {
    /// The flux a light path starting with this sample carries, given the probability
    /// `p_light` of having chosen the light: L |cos θ| / (p_light · pdf_pos · pdf_dir).
    #[inline]
    pub fn flux(&self, p_light: f32) -> Rgb {
        let cos = if self.n == Vec3::ZERO {
            1.0
        } else {
            self.n.dot(self.ray.d).abs()
        };
        self.l * (cos / (p_light * self.pdf_pos * self.pdf_dir))
    }
}

/// The sphere bounding the scene, which distant and infinite lights shoot their rays
/// through.
#[derive(Clone, Copy, Debug)]
pub struct SceneSphere {
    pub center: Vec3,
    pub radius: f32,
}

impl SceneSphere {
    /// A ray arriving from direction −`d` (travelling along `d`) through a uniformly chosen
    /// point of the disk of the scene's radius facing it, and that point's density
    /// (pbrt-v4 `DistantLight::SampleLe`).
    #[inline]
    fn ray_through_disk(&self, d: Vec3, u: Vec2) -> (crate::geometry::Ray, f32) {
        let frame = crate::math::Frame::from_z(d);
        let cd = crate::math::sampling::sample_uniform_disk_concentric(u);
        let p_disk = self.center + self.radius * frame.from_local(Vec3::new(cd.x, cd.y, 0.0));
        let ray = crate::geometry::Ray::new(p_disk - self.radius * d, d);
        (ray, 1.0 / (crate::math::PI * self.radius * self.radius))
    }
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
        usable(s)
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

    /// Samples a ray leaving the light (pbrt-v4 `Light::SampleLe`): `u1` places its
    /// origin, `u2` its direction. `None` when the sample carries no light.
    pub fn sample_le(
        &self,
        u1: Vec2,
        u2: Vec2,
        shapes: &Shapes,
        scene: &SceneSphere,
    ) -> Option<LightLeSample> {
        let s = match self {
            Light::Point(l) => l.sample_le(u1),
            Light::Spot(l) => l.sample_le(u1),
            Light::Distant(l) => l.sample_le(u1, scene),
            Light::DiffuseArea(l) => l.sample_le(u1, u2, shapes),
            Light::UniformInfinite(l) => l.sample_le(u1, u2, scene),
            Light::ImageInfinite(l) => l.sample_le(u1, u2, scene),
        }?;
        let ok = s.pdf_pos > 0.0 && s.pdf_dir > 0.0 && !s.l.is_black() && s.l.is_finite();
        ok.then_some(s)
    }

    /// pbrt-v4 `PDF_Le`: the densities with which `sample_le` produces a ray leaving the
    /// light's point with normal `n` (area lights) in unit direction `w`: (origin per area,
    /// direction per solid angle). Point and spot lights report a zero origin density and
    /// distant lights zero for both, as pbrt-v4 does (they are delta distributions).
    pub fn pdf_le(&self, n: Vec3, w: Vec3, shapes: &Shapes, scene: &SceneSphere) -> (f32, f32) {
        use crate::math::sampling;
        let disk = 1.0 / (crate::math::PI * scene.radius * scene.radius);
        match self {
            Light::Point(_) => (0.0, sampling::uniform_sphere_pdf()),
            Light::Spot(l) => {
                let inside = w.dot(l.axis) >= l.cos_falloff_end;
                (
                    0.0,
                    if inside {
                        sampling::uniform_cone_pdf(l.cos_falloff_end)
                    } else {
                        0.0
                    },
                )
            }
            Light::Distant(_) => (0.0, 0.0),
            Light::DiffuseArea(l) => {
                let c = n.dot(w);
                let dir = if l.two_sided {
                    sampling::cosine_hemisphere_pdf(c.abs()) / 2.0
                } else {
                    sampling::cosine_hemisphere_pdf(c.max(0.0))
                };
                (1.0 / l.area(shapes), dir)
            }
            Light::UniformInfinite(l) => (disk, l.pdf_li(-w)),
            Light::ImageInfinite(l) => (disk, l.pdf_li(-w, false)),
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

/// A light sample's result as `sample_li` passes it on: `None` when it adds nothing.
#[inline]
fn usable(s: LightLiSample) -> Option<LightLiSample> {
    is_usable(s.pdf, s.l).then_some(s)
}

/// Whether a light sample of density `pdf` and radiance `l` adds anything ([`usable`]).
#[inline(always)]
pub(crate) fn is_usable(pdf: f32, l: Rgb) -> bool {
    pdf > 0.0 && !l.is_black() && l.is_finite()
}

/// A light sample that one path of a batch asks for: light `light` seen from `ctx`, with
/// sample `u`.
#[derive(Clone, Copy, Debug)]
pub struct LiRequest {
    pub light: u32,
    pub ctx: LightSampleContext,
    pub u: Vec2,
}

/// [`Light::sample_li_mis`] for every request, into `out` (the same results, bit for bit):
/// where the CPU has AVX, the spherical sampling of triangle lights runs for eight requests
/// at a time ([`triangle_lanes`]): in AVX-512 registers where it has AVX-512F and IFMA
/// ([`crate::math::lanes::avx512_preferred`]), else in two AVX registers per value.
pub fn sample_li_mis_batch(
    lights: &[Light],
    shapes: &Shapes,
    reqs: &[LiRequest],
    out: &mut Vec<Option<LightLiSample>>,
) {
    out.clear();
    out.resize(reqs.len(), None);
    #[cfg(target_arch = "x86_64")]
    if triangle_lanes::available8() {
        // SAFETY: AVX-512F is available (`available8` implies it).
        let sample8 = |q: &_| unsafe { triangle_lanes::sample8(q) };
        return sample_in_groups(lights, shapes, reqs, out, true, sample8);
    }
    #[cfg(target_arch = "x86_64")]
    if triangle_lanes::available() {
        // SAFETY: AVX is available.
        let sample8 = |q: &_| unsafe { triangle_lanes::sample4x2(q) };
        return sample_in_groups(lights, shapes, reqs, out, true, sample8);
    }
    // Reached only without AVX on x86-64 (so `simd` is false there) and on other targets.
    let simd = triangle_lanes::available();
    #[cfg(target_arch = "x86_64")]
    // SAFETY: `simd` holds only where AVX is available, and only then is it called.
    let sample4 = |q: &_| unsafe { triangle_lanes::sample4(q) };
    #[cfg(not(target_arch = "x86_64"))]
    let sample4 = triangle_lanes::sample4_scalar;
    sample_in_groups(lights, shapes, reqs, out, simd, sample4)
}

/// [`sample_li_mis_batch`]'s loop: the triangle-light requests (where `simd`) gathered in
/// groups of N for `sample_n`, the rest one at a time.
#[inline(always)]
fn sample_in_groups<const N: usize>(
    lights: &[Light],
    shapes: &Shapes,
    reqs: &[LiRequest],
    out: &mut [Option<LightLiSample>],
    simd: bool,
    sample_n: impl Fn(&[triangle_lanes::TriangleQuery; N]) -> [triangle_lanes::SphericalLane; N],
) {
    use triangle_lanes::TriangleQuery;
    // Requests waiting for a full group: their indices and queries.
    let mut slots = [0usize; N];
    let mut group = [TriangleQuery::default(); N];
    let mut n = 0;
    let flush = |slots: &[usize; N], group: &mut [TriangleQuery; N], n: usize, out: &mut [_]| {
        // A partial group's idle lanes repeat its last query.
        for k in n..N {
            group[k] = group[n - 1];
        }
        let lanes = sample_n(group);
        for k in 0..n {
            let r = &reqs[slots[k]];
            let Light::DiffuseArea(l) = &lights[r.light as usize] else {
                unreachable!("only triangle lights are grouped")
            };
            // Usable already, it needs no second test.
            l.finish_triangle_sample(&r.ctx, &group[k], lanes[k], shapes, &mut out[slots[k]]);
        }
    };
    for (i, r) in reqs.iter().enumerate() {
        let light = &lights[r.light as usize];
        let how = match light {
            Light::DiffuseArea(l) if simd => l.batched(&r.ctx, r.u, shapes, &mut group[n]),
            _ => area::Batched::Alone,
        };
        match how {
            area::Batched::Alone => out[i] = light.sample_li_mis(&r.ctx, r.u, shapes),
            area::Batched::Behind => out[i] = None,
            area::Batched::Lane => {
                slots[n] = i;
                n += 1;
                if n == N {
                    flush(&slots, &mut group, n, out);
                    n = 0;
                }
            }
        }
    }
    if n > 0 {
        flush(&slots, &mut group, n, out);
    }
}
