//! Diffuse area lights on shapes (pbrt-v4 `DiffuseAreaLight`): constant radiance L leaving
//! the side the surface normal points to (both sides if `twosided`).
//!
//! Sampling from a receiver follows pbrt-v4's `Shape::Sample(ctx, u)`: triangles are sampled
//! uniformly in the solid angle they subtend (`SampleSphericalTriangle`), warped by a
//! bilinear approximation of the receiver's cos θ (`SampleBilinear`), when that solid angle
//! is in [3e-4, 6.22] sr, and by area otherwise; full spheres seen from outside sample their
//! cone of directions; everything else samples by area. `pdf_li` is the density of exactly
//! that strategy.
//!
//! With an emission image ("filename"), the radiance is the image at the surface's (u, v);
//! a light sample finds the (u, v) of its point by tracing the shape from the receiver, so
//! it sees the same texel a ray hitting that point does.

use super::triangle_lanes::{self, SphericalLane, TriangleQuery};
use super::{LightLeSample, LightLiSample, LightSampleContext};
use crate::geometry::Ray;
use crate::math::{sampling, Rgb, ONE_MINUS_EPSILON, PI};
use crate::scene::Shapes;
use crate::shape::{area_to_solid_angle_pdf, ShapeSample};
use crate::texture::mipmap::{Level, WrapMode};
use glam::{Vec2, Vec3};
use std::sync::Arc;

/// pbrt-v4 `Triangle::MinSphericalSampleArea` / `MaxSphericalSampleArea`: outside this
/// range of solid angles (sr) spherical triangle sampling is either imprecise (tiny) or
/// unstable (nearly a hemisphere), and triangles are sampled by area instead.
pub const MIN_SPHERICAL_SAMPLE_AREA: f32 = 3e-4;
pub const MAX_SPHERICAL_SAMPLE_AREA: f32 = 6.22;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AreaShape {
    Triangle { mesh: u32, tri: u32 },
    Sphere(u32),
    Disk(u32),
    Cylinder(u32),
    Bilinear { mesh: u32, patch: u32 },
}

/// An area light's emission image (pbrt-v4 `DiffuseAreaLight::image`): linear RGB texels,
/// top row first, with their average.
#[derive(Clone, Debug)]
pub struct EmissionImage {
    texels: Level,
    average: Rgb,
}

impl EmissionImage {
    /// `rgb[3 * (y * width + x) + c]`; `None` for an empty or inconsistent image.
    pub fn new(width: u32, height: u32, rgb: &[f32]) -> Option<EmissionImage> {
        let n = width as usize * height as usize;
        if n == 0 || rgb.len() != 3 * n {
            return None;
        }
        let texels: Vec<Rgb> = rgb
            .chunks_exact(3)
            .map(|c| Rgb::new(c[0], c[1], c[2]))
            .collect();
        let mut sum = [0.0f64; 3];
        for t in &texels {
            for (c, s) in sum.iter_mut().enumerate() {
                *s += t[c] as f64;
            }
        }
        let average = Rgb::new(
            (sum[0] / n as f64) as f32,
            (sum[1] / n as f64) as f32,
            (sum[2] / n as f64) as f32,
        );
        Some(EmissionImage {
            texels: Level {
                width: width as i32,
                height: height as i32,
                texels,
            },
            average,
        })
    }

    /// pbrt-v4 `DiffuseAreaLight::L`: the image at (u, 1 − v), bilinear with clamp wrap,
    /// negative values clamped to zero.
    #[inline]
    pub fn lookup(&self, uv: Vec2) -> Rgb {
        self.texels
            .bilerp(Vec2::new(uv.x, 1.0 - uv.y), WrapMode::Clamp)
            .map(|c| c.max(0.0))
    }
}

#[derive(Clone, Debug)]
pub struct DiffuseAreaLight {
    pub shape: AreaShape,
    /// The radiance, or with an image the factor it is multiplied by.
    pub l: Rgb,
    pub two_sided: bool,
    pub image: Option<Arc<EmissionImage>>,
    /// For a triangle whose facing normal is the same all over it, its plane: light
    /// samples take the normal from it, and, when the light is one-sided, receivers
    /// clearly behind it get `None` before any sampling.
    pub plane: Option<LightPlane>,
}

/// The plane of a triangle emitter with its facing normal, when that normal is the same at
/// every point ([`crate::shape::Mesh::constant_facing_normal`]): a light sample's normal is
/// then this one, bit for bit, without computing it.
///
/// For a one-sided light it also gives an early return. Every point sampled on the
/// emitter lies on the plane up to rounding, and its radiance towards a receiver is zero
/// when the normal faces away from it (pbrt-v4 `DiffuseAreaLight::L`), so a receiver
/// behind the plane gets `None` from every light sample, whatever `u`. Such receivers are
/// common: the ceiling around a ceiling light sees only its back (about a sixth of
/// cornell-256's light samples).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LightPlane {
    n: Vec3,
    centre: Vec3,
    /// |centre|₁ plus the largest |vertex − centre|₁: with |p|₁, the scale of the
    /// coordinates that the rounding of a sample point and of `L`'s sign test is relative to.
    scale: f32,
}

/// How far behind the plane, relative to the coordinates' scale, a receiver must be for
/// [`LightPlane::is_behind`]. The sign `L` tests is computed with a relative error of a
/// few ulps (≈ 1e-6 with the sample point's own rounding); 1e-4 leaves a hundredfold margin,
/// and loses only receivers within 1e-4 of the plane.
const BEHIND_MARGIN: f32 = 1e-4;

impl LightPlane {
    /// Triangle `tri` of `m`, when its facing normal is the same all over it.
    pub fn of_triangle(m: &crate::shape::Mesh, tri: u32) -> Option<LightPlane> {
        let n = m.constant_facing_normal(tri)?;
        let v = m.vertices(tri);
        let centre = (v[0] + v[1] + v[2]) / 3.0;
        let radius = v
            .iter()
            .map(|&q| (q - centre).abs().element_sum())
            .fold(0.0, f32::max);
        let scale = centre.abs().element_sum() + radius;
        scale.is_finite().then_some(LightPlane { n, centre, scale })
    }

    /// Whether `p` is behind the plane by more than the rounding of the test `L` makes.
    #[inline]
    pub fn is_behind(&self, p: Vec3) -> bool {
        self.n.dot(p - self.centre) < -BEHIND_MARGIN * (p.abs().element_sum() + self.scale)
    }
}

impl DiffuseAreaLight {
    /// pbrt-v4: "power" sets the flux, Φ = L · area · π (· 2 if two-sided), where an image
    /// counts with its average luminance. `area` is the whole shape's area (pbrt-v4 applies
    /// power per shape, so a mesh's triangles share it). With an image, `l` is ignored.
    pub fn new(
        shape: AreaShape,
        l: Rgb,
        scale: f32,
        two_sided: bool,
        power: Option<f32>,
        shape_area: f32,
        image: Option<Arc<EmissionImage>>,
    ) -> Self {
        let mut s = scale;
        if let Some(phi) = power.filter(|&p| p > 0.0) {
            let k_image = image.as_ref().map_or(1.0, |im| im.average.luminance());
            let k_e = k_image * (if two_sided { 2.0 } else { 1.0 }) * shape_area * PI;
            if k_e > 0.0 {
                s *= phi / k_e;
            }
        }
        let l = if image.is_some() { Rgb::splat(1.0) } else { l };
        DiffuseAreaLight {
            shape,
            l: l * s,
            two_sided,
            image,
            plane: None,
        }
    }

    /// With the plane of a triangle emitter ([`LightPlane::of_triangle`]).
    pub fn with_plane(mut self, plane: Option<LightPlane>) -> Self {
        self.plane = plane;
        self
    }

    /// Radiance leaving the surface point with normal `n` and surface coordinates `uv`
    /// towards `w`.
    #[inline(always)]
    pub fn l(&self, n: Vec3, uv: Vec2, w: Vec3) -> Rgb {
        if self.seen_from_behind(n, w) {
            return Rgb::BLACK;
        }
        match &self.image {
            None => self.l,
            Some(_) => self.l_imaged(uv),
        }
    }

    /// Whether a one-sided surface with normal `n` is seen from behind along `w` (it emits
    /// nothing that way).
    #[inline(always)]
    fn seen_from_behind(&self, n: Vec3, w: Vec3) -> bool {
        !self.two_sided && n.dot(w) < 0.0
    }

    /// [`DiffuseAreaLight::l`] of a light with an emission image, out of line so that the
    /// constant case inlines into every light sample.
    #[inline(never)]
    fn l_imaged(&self, uv: Vec2) -> Rgb {
        match &self.image {
            Some(im) => self.l * im.lookup(uv),
            None => self.l,
        }
    }

    /// The average radiance over the surface (the image's average with one).
    pub fn average_l(&self) -> Rgb {
        match &self.image {
            None => self.l,
            Some(im) => self.l * im.average,
        }
    }

    /// The surface coordinates of point `p` on the shape, as a ray from `from` through it
    /// sees them; `None` when that ray misses (numerically grazing).
    fn uv_seen_from(&self, from: Vec3, p: Vec3, shapes: &Shapes) -> Option<Vec2> {
        let d = p - from;
        let len = d.length();
        if len == 0.0 {
            return None;
        }
        let ray = Ray::new(from, d / len);
        let t_max = len * 1.001 + 1e-6;
        let uv = match self.shape {
            AreaShape::Triangle { mesh, tri } => {
                let m = &shapes.meshes[mesh as usize];
                let h = m.intersect(tri, &ray, t_max)?;
                m.interaction(tri, &ray, &h).uv
            }
            AreaShape::Sphere(i) => {
                let s = &shapes.spheres[i as usize];
                s.interaction(&ray, &s.intersect(&ray, t_max)?).uv
            }
            AreaShape::Disk(i) => {
                let s = &shapes.disks[i as usize];
                s.interaction(&ray, &s.intersect(&ray, t_max)?).uv
            }
            AreaShape::Cylinder(i) => {
                let s = &shapes.cylinders[i as usize];
                s.interaction(&ray, &s.intersect(&ray, t_max)?).uv
            }
            AreaShape::Bilinear { mesh, patch } => {
                let m = &shapes.bilinear_meshes[mesh as usize];
                m.interaction(patch, &ray, &m.intersect(patch, &ray, t_max)?)
                    .uv
            }
        };
        Some(uv)
    }

    pub fn area(&self, shapes: &Shapes) -> f32 {
        match self.shape {
            AreaShape::Triangle { mesh, tri } => shapes.meshes[mesh as usize].triangle_area(tri),
            AreaShape::Sphere(i) => shapes.spheres[i as usize].area(),
            AreaShape::Disk(i) => shapes.disks[i as usize].area(),
            AreaShape::Cylinder(i) => shapes.cylinders[i as usize].area(),
            AreaShape::Bilinear { mesh, patch } => {
                shapes.bilinear_meshes[mesh as usize].area(patch)
            }
        }
    }

    fn sample_shape(
        &self,
        ctx: &LightSampleContext,
        u: Vec2,
        shapes: &Shapes,
    ) -> Option<ShapeSample> {
        let mut s = match self.shape {
            AreaShape::Sphere(i) => return shapes.spheres[i as usize].sample_from(ctx.p, u),
            AreaShape::Triangle { .. } => unreachable!("sample_li finishes triangle lights itself"),
            AreaShape::Disk(i) => shapes.disks[i as usize].sample_area(u),
            AreaShape::Cylinder(i) => shapes.cylinders[i as usize].sample_area(u),
            // By area (pbrt-v4 samples rectangles by solid angle when it can; area sampling
            // has the same expectation, with more variance up close).
            AreaShape::Bilinear { mesh, patch } => {
                shapes.bilinear_meshes[mesh as usize].sample_area(patch, u)
            }
        };
        s.pdf = area_to_solid_angle_pdf(s.pdf, ctx.p, s.p, s.n);
        (s.pdf.is_finite() && s.pdf > 0.0).then_some(s)
    }

    pub fn sample_li(
        &self,
        ctx: &LightSampleContext,
        u: Vec2,
        shapes: &Shapes,
    ) -> Option<LightLiSample> {
        if let (Some(plane), false) = (&self.plane, self.two_sided) {
            if plane.is_behind(ctx.p) {
                return None;
            }
        }
        // A triangle's sample as the batched one is finished (`finish_triangle_sample`),
        // which takes the direction and distance to the point from the spherical sampler.
        if let AreaShape::Triangle { mesh, tri } = self.shape {
            let q = TriangleQuery {
                v: shapes.meshes[mesh as usize].vertices(tri),
                p: ctx.p,
                n: ctx.n,
                u,
            };
            let mut slot = None;
            self.finish_triangle_sample(ctx, &q, triangle_lanes::sample1(&q), shapes, &mut slot);
            return slot;
        }
        let ss = self.sample_shape(ctx, u, shapes)?;
        self.li_from(ctx, ss, shapes)
    }

    /// The radiance sample for shape sample `ss`, the rest of [`DiffuseAreaLight::sample_li`].
    #[inline(always)]
    fn li_from(
        &self,
        ctx: &LightSampleContext,
        ss: ShapeSample,
        shapes: &Shapes,
    ) -> Option<LightLiSample> {
        let mut slot = None;
        self.li_from_into(ctx, ss, shapes, &mut slot);
        slot
    }

    /// [`DiffuseAreaLight::li_from`] written into `slot`. Each case stores there directly:
    /// where the cases' values met (black from behind, the constant radiance, the image's,
    /// no sample), they met in a stack slot written by narrow stores, which the wider loads
    /// of its copy could not forward from (1.5 % of cornell-256's time in `perf`). So the
    /// side is tested first, the radiance then read straight from the light, and an
    /// emission image's case is apart.
    #[inline(always)]
    fn li_from_into(
        &self,
        ctx: &LightSampleContext,
        ss: ShapeSample,
        shapes: &Shapes,
        slot: &mut Option<LightLiSample>,
    ) {
        let d = ss.p - ctx.p;
        let dist = d.length();
        self.li_along_into(ctx, ss, d / dist, dist, shapes, slot)
    }

    /// [`DiffuseAreaLight::li_from_into`] given the direction `wi` and distance `dist` from
    /// the receiver to the sample (`d / |d|` and `|d|`, which the spherical sampler's lanes
    /// compute).
    #[inline(always)]
    fn li_along_into(
        &self,
        ctx: &LightSampleContext,
        ss: ShapeSample,
        wi: Vec3,
        dist: f32,
        shapes: &Shapes,
        slot: &mut Option<LightLiSample>,
    ) {
        *slot = None;
        if dist == 0.0 {
            return;
        }
        if self.seen_from_behind(ss.n, -wi) {
            return;
        }
        match self.image {
            None => {
                if super::is_usable(ss.pdf, self.l) {
                    *slot = Some(Self::li_sample(self.l, wi, ss));
                }
            }
            Some(_) => *slot = self.li_imaged(ctx, ss, wi, shapes),
        }
    }

    /// [`DiffuseAreaLight::li_from`] of a light with an emission image, out of line.
    #[inline(never)]
    fn li_imaged(
        &self,
        ctx: &LightSampleContext,
        ss: ShapeSample,
        wi: Vec3,
        shapes: &Shapes,
    ) -> Option<LightLiSample> {
        let uv = self.uv_seen_from(ctx.p, ss.p, shapes)?;
        let l = self.l_imaged(uv);
        super::is_usable(ss.pdf, l).then(|| Self::li_sample(l, wi, ss))
    }

    /// The radiance sample of radiance `l` from direction `wi` at the shape sample `ss`.
    /// The callers leave out those that add nothing ([`super::is_usable`]), so that the
    /// batched samples need no second test.
    #[inline(always)]
    fn li_sample(l: Rgb, wi: Vec3, ss: ShapeSample) -> LightLiSample {
        LightLiSample {
            l,
            wi,
            pdf: ss.pdf,
            p_light: ss.p,
            p_light_error: ss.p_error,
            n_light: ss.n,
            at_infinity: false,
        }
    }

    /// How a batch of light samples ([`super::sample_li_mis_batch`]) takes this light's
    /// sample from `ctx` with `u`; for [`Batched::Lane`], the query is written into `q`
    /// (built elsewhere and copied there, it was reloaded by wider loads than its stores).
    #[inline(always)]
    pub(crate) fn batched(
        &self,
        ctx: &LightSampleContext,
        u: Vec2,
        shapes: &Shapes,
        q: &mut TriangleQuery,
    ) -> Batched {
        let AreaShape::Triangle { mesh, tri } = self.shape else {
            return Batched::Alone;
        };
        if self.image.is_some() {
            return Batched::Alone;
        }
        if let (Some(plane), false) = (&self.plane, self.two_sided) {
            if plane.is_behind(ctx.p) {
                return Batched::Behind;
            }
        }
        shapes.meshes[mesh as usize].vertices_into(tri, &mut q.v);
        q.p = ctx.p;
        q.n = ctx.n;
        q.u = u;
        Batched::Lane
    }

    /// [`DiffuseAreaLight::sample_li`] from the spherical sampler's result `lane` for the
    /// query `q` that [`DiffuseAreaLight::batched`] made, written into `slot` (see
    /// [`DiffuseAreaLight::li_from_into`]); `None` where it adds nothing.
    #[inline(always)]
    pub(crate) fn finish_triangle_sample(
        &self,
        ctx: &LightSampleContext,
        q: &TriangleQuery,
        lane: SphericalLane,
        shapes: &Shapes,
        slot: &mut Option<LightLiSample>,
    ) {
        match lane {
            SphericalLane::Sampled(s) if s.pdf.is_finite() && s.pdf > 0.0 => {
                let ss = self.spherical_shape_sample(q, &s, shapes);
                self.li_along_into(ctx, ss, s.wi, s.dist, shapes, slot)
            }
            SphericalLane::Sampled(_) => *slot = None,
            // Apart and out of line, so that its shape sample does not meet the spherical
            // one (see `li_from_into`).
            SphericalLane::ByArea | SphericalLane::Failed => {
                *slot = self.li_unsampled(ctx, q, lane, shapes)
            }
        }
    }

    /// [`DiffuseAreaLight::finish_triangle_sample`] where the spherical sampler declined or
    /// failed.
    #[inline(never)]
    fn li_unsampled(
        &self,
        ctx: &LightSampleContext,
        q: &TriangleQuery,
        lane: SphericalLane,
        shapes: &Shapes,
    ) -> Option<LightLiSample> {
        let ss = self.triangle_shape_sample(ctx, q, lane, shapes)?;
        self.li_from(ctx, ss, shapes)
    }

    /// The shape sample of the spherical sample `s` on the triangle light `q.v`.
    #[inline(always)]
    fn spherical_shape_sample(
        &self,
        q: &TriangleQuery,
        s: &triangle_lanes::Sampled,
        shapes: &Shapes,
    ) -> ShapeSample {
        let AreaShape::Triangle { mesh, tri } = self.shape else {
            unreachable!("spherical_shape_sample on a light that is not a triangle")
        };
        ShapeSample {
            p: s.p,
            p_error: s.p_error,
            n: self.plane.map_or_else(
                || shapes.meshes[mesh as usize].normal_at_with(tri, s.b, q.v),
                |p| p.n,
            ),
            pdf: s.pdf,
        }
    }

    /// The shape sample of a triangle light where the spherical sampler declined (an area
    /// sample) or failed (none); its samples are finished by `finish_triangle_sample`.
    #[inline(always)]
    fn triangle_shape_sample(
        &self,
        ctx: &LightSampleContext,
        q: &TriangleQuery,
        lane: SphericalLane,
        shapes: &Shapes,
    ) -> Option<ShapeSample> {
        let AreaShape::Triangle { mesh, tri } = self.shape else {
            unreachable!("triangle_shape_sample on a light that is not a triangle")
        };
        match lane {
            SphericalLane::Failed => None,
            SphericalLane::Sampled(_) => {
                unreachable!("finish_triangle_sample takes the spherical samples")
            }
            SphericalLane::ByArea => {
                let mut s = shapes.meshes[mesh as usize].sample_area(tri, q.u);
                s.pdf = area_to_solid_angle_pdf(s.pdf, ctx.p, s.p, s.n);
                (s.pdf.is_finite() && s.pdf > 0.0).then_some(s)
            }
        }
    }

    /// Solid-angle density that `sample_li` from `ctx` yields direction `wi`, whose ray
    /// first meets the light at `p_hit` with normal `n_hit`.
    pub fn pdf_li(
        &self,
        ctx: &LightSampleContext,
        wi: Vec3,
        p_hit: Vec3,
        n_hit: Vec3,
        shapes: &Shapes,
    ) -> f32 {
        match self.shape {
            AreaShape::Sphere(i) => shapes.spheres[i as usize].pdf_from(ctx.p, p_hit, n_hit),
            AreaShape::Triangle { mesh, tri } => {
                let m = &shapes.meshes[mesh as usize];
                match pdf_triangle_spherical(m, tri, ctx, wi) {
                    Some(pdf) => pdf,
                    None => {
                        area_to_solid_angle_pdf(1.0 / m.triangle_area(tri), ctx.p, p_hit, n_hit)
                    }
                }
            }
            AreaShape::Bilinear { mesh, patch } => {
                let m = &shapes.bilinear_meshes[mesh as usize];
                // The density varies over a non-rectangular patch: recover (u, v) of the hit.
                let pdf_area = match m.uv_of(patch, ctx.p, p_hit) {
                    Some(uv) => m.pdf_area(patch, uv),
                    None => 1.0 / m.area(patch),
                };
                area_to_solid_angle_pdf(pdf_area, ctx.p, p_hit, n_hit)
            }
            _ => area_to_solid_angle_pdf(1.0 / self.area(shapes), ctx.p, p_hit, n_hit),
        }
    }

    /// pbrt-v4 `DiffuseAreaLight::SampleLe`: a point by area on the shape (`u1`) and a
    /// cosine-distributed direction about its normal (`u2`), on a side chosen by `u2.x`
    /// when the light is two-sided.
    pub fn sample_le(&self, u1: Vec2, u2: Vec2, shapes: &Shapes) -> Option<LightLeSample> {
        let ss = match self.shape {
            AreaShape::Triangle { mesh, tri } => shapes.meshes[mesh as usize].sample_area(tri, u1),
            AreaShape::Sphere(i) => shapes.spheres[i as usize].sample_area(u1),
            AreaShape::Disk(i) => shapes.disks[i as usize].sample_area(u1),
            AreaShape::Cylinder(i) => shapes.cylinders[i as usize].sample_area(u1),
            AreaShape::Bilinear { mesh, patch } => {
                shapes.bilinear_meshes[mesh as usize].sample_area(patch, u1)
            }
        };
        let mut u = u2;
        let mut flip = false;
        let mut side_pdf = 1.0;
        if self.two_sided {
            flip = u.x >= 0.5;
            u.x = if flip { (u.x - 0.5) * 2.0 } else { u.x * 2.0 }.min(ONE_MINUS_EPSILON);
            side_pdf = 0.5;
        }
        let mut wl = sampling::sample_cosine_hemisphere(u);
        let pdf_dir = sampling::cosine_hemisphere_pdf(wl.z) * side_pdf;
        if flip {
            wl.z = -wl.z;
        }
        if !(pdf_dir > 0.0 && ss.pdf > 0.0) {
            return None;
        }
        let w = crate::math::Frame::from_z(ss.n).from_local(wl);
        let uv = match self.image {
            None => Vec2::ZERO,
            // The uv of the sampled point as a ray from just off the surface sees it.
            Some(_) => {
                let off = ss
                    .p_error
                    .max_element()
                    .max(1e-4 * (1.0 + ss.p.abs().max_element()));
                self.uv_seen_from(ss.p + ss.n * (8.0 * off), ss.p, shapes)?
            }
        };
        let l = self.l(ss.n, uv, w);
        let o = crate::geometry::offset_ray_origin(ss.p, ss.p_error, ss.n, w);
        Some(LightLeSample {
            l,
            ray: Ray::new(o, w),
            n: ss.n,
            pdf_pos: ss.pdf,
            pdf_dir,
        })
    }

    pub fn phi(&self, shapes: &Shapes) -> Rgb {
        self.average_l() * (PI * (if self.two_sided { 2.0 } else { 1.0 }) * self.area(shapes))
    }
}

/// How [`super::sample_li_mis_batch`] takes one light sample.
pub(crate) enum Batched {
    /// Not a triangle light's spherical-or-area sample (other shapes, emission images): by
    /// itself, through [`super::Light::sample_li_mis`].
    Alone,
    /// The receiver is behind a one-sided light: no sample.
    Behind,
    /// In a lane of [`triangle_lanes`], with the query written out.
    Lane,
}

/// The triangle `v` as seen from `p` when pbrt-v4 samples it by solid angle from there.
#[inline]
fn spherical_view(v: [Vec3; 3], p: Vec3) -> Option<sampling::SphericalTriangle> {
    sampling::SphericalTriangle::new(v, p).filter(|s| {
        (MIN_SPHERICAL_SAMPLE_AREA..=MAX_SPHERICAL_SAMPLE_AREA).contains(&s.solid_angle())
    })
}

/// pbrt-v4's corner weights of the bilinear cos θ warp: |n·ω| towards vertices
/// (v1, v1, v0, v2) at the corners (0,0), (1,0), (0,1), (1,1) of the sample square, which
/// is how `SampleSphericalTriangle` lays the square over the triangle.
#[inline]
fn cos_warp_weights(st: &sampling::SphericalTriangle, ctx: &LightSampleContext) -> [f32; 4] {
    let n = ctx.n.as_dvec3();
    cos_warp(st.dirs.map(|d| n.dot(d)))
}

/// [`cos_warp_weights`] from n·ω towards the three vertices.
#[inline]
pub(crate) fn cos_warp(n_dot: [f64; 3]) -> [f32; 4] {
    let c = |i: usize| (n_dot[i].abs() as f32).max(0.01);
    let (c0, c1, c2) = (c(0), c(1), c(2));
    [c1, c1, c0, c2]
}

/// The solid-angle pdf of spherical sampling for direction `wi`, or `None` when the
/// triangle is sampled by area from `ctx`.
fn pdf_triangle_spherical(
    m: &crate::shape::Mesh,
    tri: u32,
    ctx: &LightSampleContext,
    wi: Vec3,
) -> Option<f32> {
    let st = spherical_view(m.vertices(tri), ctx.p)?;
    let mut pdf = 1.0 / st.solid_angle();
    if ctx.n != Vec3::ZERO {
        pdf *= sampling::bilinear_pdf(st.invert(wi), cos_warp_weights(&st, ctx));
    }
    Some(pdf)
}
