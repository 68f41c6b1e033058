//! Diffuse area lights on shapes (pbrt-v4 `DiffuseAreaLight`): constant radiance L leaving
//! the side the surface normal points to (both sides if `twosided`).

use super::{LightLiSample, LightSampleContext};
use crate::math::{Rgb, PI};
use crate::scene::Shapes;
use crate::shape::{area_to_solid_angle_pdf, ShapeSample};
use glam::{Vec2, Vec3};

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AreaShape {
    Triangle { mesh: u32, tri: u32 },
    Sphere(u32),
    Disk(u32),
    Cylinder(u32),
}

#[derive(Clone, Debug)]
pub struct DiffuseAreaLight {
    pub shape: AreaShape,
    pub l: Rgb,
    pub two_sided: bool,
}

impl DiffuseAreaLight {
    /// pbrt-v4: "power" sets the flux, Φ = L · area · π (· 2 if two-sided). `area` is the
    /// whole shape's area (pbrt-v4 applies power per shape, so a mesh's triangles share it).
    pub fn new(
        shape: AreaShape,
        l: Rgb,
        scale: f32,
        two_sided: bool,
        power: Option<f32>,
        shape_area: f32,
    ) -> Self {
        let mut s = scale;
        if let Some(phi) = power.filter(|&p| p > 0.0) {
            let k_e = (if two_sided { 2.0 } else { 1.0 }) * shape_area * PI;
            if k_e > 0.0 {
                s *= phi / k_e;
            }
        }
        DiffuseAreaLight {
            shape,
            l: l * s,
            two_sided,
        }
    }

    #[inline]
    pub fn l(&self, n: Vec3, w: Vec3) -> Rgb {
        if !self.two_sided && n.dot(w) < 0.0 {
            return Rgb::BLACK;
        }
        self.l
    }

    pub fn area(&self, shapes: &Shapes) -> f32 {
        match self.shape {
            AreaShape::Triangle { mesh, tri } => shapes.meshes[mesh as usize].triangle_area(tri),
            AreaShape::Sphere(i) => shapes.spheres[i as usize].area(),
            AreaShape::Disk(i) => shapes.disks[i as usize].area(),
            AreaShape::Cylinder(i) => shapes.cylinders[i as usize].area(),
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
            AreaShape::Triangle { mesh, tri } => shapes.meshes[mesh as usize].sample_area(tri, u),
            AreaShape::Disk(i) => shapes.disks[i as usize].sample_area(u),
            AreaShape::Cylinder(i) => shapes.cylinders[i as usize].sample_area(u),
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
        let ss = self.sample_shape(ctx, u, shapes)?;
        let d = ss.p - ctx.p;
        let dist = d.length();
        if dist == 0.0 {
            return None;
        }
        let wi = d / dist;
        let l = self.l(ss.n, -wi);
        if l.is_black() {
            return None;
        }
        Some(LightLiSample {
            l,
            wi,
            pdf: ss.pdf,
            p_light: ss.p,
            p_light_error: ss.p_error,
            n_light: ss.n,
            at_infinity: false,
        })
    }

    pub fn pdf_li(
        &self,
        ctx: &LightSampleContext,
        p_hit: Vec3,
        n_hit: Vec3,
        shapes: &Shapes,
    ) -> f32 {
        match self.shape {
            AreaShape::Sphere(i) => shapes.spheres[i as usize].pdf_from(ctx.p, p_hit, n_hit),
            _ => area_to_solid_angle_pdf(1.0 / self.area(shapes), ctx.p, p_hit, n_hit),
        }
    }

    pub fn phi(&self, shapes: &Shapes) -> Rgb {
        self.l * (PI * (if self.two_sided { 2.0 } else { 1.0 }) * self.area(shapes))
    }
}
