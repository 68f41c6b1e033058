//! Cylinders around the z axis (pbrt-v4 §6.3).

use super::ShapeHit;
use crate::geometry::{Aabb, Ray, SurfaceInteraction};
use crate::math::{gamma, Transform};
use glam::{Vec2, Vec3};

#[derive(Clone, Debug)]
pub struct Cylinder {
    pub world_from_object: Transform,
    pub radius: f32,
    pub z_min: f32,
    pub z_max: f32,
    pub phi_max: f32,
    pub flip_normal: bool,
}

impl Cylinder {
    pub fn new(
        world_from_object: Transform,
        radius: f32,
        z_min: f32,
        z_max: f32,
        phi_max_deg: f32,
        reverse: bool,
    ) -> Cylinder {
        Cylinder {
            world_from_object,
            radius,
            z_min: z_min.min(z_max),
            z_max: z_min.max(z_max),
            phi_max: phi_max_deg.clamp(0.0, 360.0).to_radians(),
            flip_normal: reverse ^ world_from_object.swaps_handedness(),
        }
    }

    pub fn bounds(&self) -> Aabb {
        Aabb::new(
            Vec3::new(-self.radius, -self.radius, self.z_min),
            Vec3::new(self.radius, self.radius, self.z_max),
        )
        .transform(&self.world_from_object)
    }

    pub fn area(&self) -> f32 {
        let s = self.world_from_object.vector(Vec3::X).length();
        (self.z_max - self.z_min) * self.radius * self.phi_max * s * s
    }

    pub fn intersect(&self, ray: &Ray, t_max: f32) -> Option<ShapeHit> {
        let inv = self.world_from_object.inverse();
        let o = inv.point(ray.o);
        let d = inv.vector(ray.d);
        let a = d.x * d.x + d.y * d.y;
        if a == 0.0 {
            return None;
        }
        let b = 2.0 * (d.x * o.x + d.y * o.y);
        let c = o.x * o.x + o.y * o.y - self.radius * self.radius;
        // Closest-point form of the discriminant, in the xy plane (pbrt-v4).
        let f = b / (2.0 * a);
        let vx = o.x - f * d.x;
        let vy = o.y - f * d.y;
        let len = (vx * vx + vy * vy).sqrt();
        let (t0, t1) = super::quadric_roots(a, b, c, self.radius, len)?;
        let t_err = gamma(8) * (o.length() + self.radius) / d.length() + gamma(3) * t1.abs();
        for t in [t0, t1] {
            if t <= t_err || t > t_max {
                continue;
            }
            let mut p = o + t * d;
            let hr = (p.x * p.x + p.y * p.y).sqrt();
            p.x *= self.radius / hr;
            p.y *= self.radius / hr;
            let phi = super::phi_of(p.x, p.y);
            if p.z < self.z_min || p.z > self.z_max || phi > self.phi_max {
                continue;
            }
            return Some(ShapeHit { t, a: p });
        }
        None
    }

    pub fn interaction(&self, ray: &Ray, hit: &ShapeHit) -> SurfaceInteraction {
        let p_obj = hit.a;
        let phi = super::phi_of(p_obj.x, p_obj.y);
        let u = phi / self.phi_max;
        let v = (p_obj.z - self.z_min) / (self.z_max - self.z_min);
        let err = gamma(3) * Vec3::new(p_obj.x.abs(), p_obj.y.abs(), 0.0);
        let (p, p_error) = self.world_from_object.point_with_error(p_obj, err);
        let mut n = self
            .world_from_object
            .normal(Vec3::new(p_obj.x, p_obj.y, 0.0))
            .normalize();
        if self.flip_normal {
            n = -n;
        }
        let dpdu = self.world_from_object.vector(Vec3::new(
            -self.phi_max * p_obj.y,
            self.phi_max * p_obj.x,
            0.0,
        ));
        // pbrt-v4 Cylinder: ∂p/∂v = (0, 0, z_max − z_min), ∂n/∂u = ∂p/∂u / r, ∂n/∂v = 0.
        let t = &self.world_from_object;
        let dpdv = t.vector(Vec3::new(0.0, 0.0, self.z_max - self.z_min));
        let dndu = t.normal(Vec3::new(
            -self.phi_max * p_obj.y / self.radius,
            self.phi_max * p_obj.x / self.radius,
            0.0,
        ));
        SurfaceInteraction::new(ray, hit.t, (p, p_error), (n, n), Vec2::new(u, v), dpdu)
            .with_derivatives(dpdv, dndu, Vec3::ZERO)
    }

    pub fn sample_area(&self, u: Vec2) -> super::ShapeSample {
        let z = self.z_min + u.x * (self.z_max - self.z_min);
        let phi = u.y * self.phi_max;
        let p_obj = Vec3::new(self.radius * phi.cos(), self.radius * phi.sin(), z);
        let err = gamma(3) * Vec3::new(p_obj.x.abs(), p_obj.y.abs(), 0.0);
        let (p, p_error) = self.world_from_object.point_with_error(p_obj, err);
        let mut n = self
            .world_from_object
            .normal(Vec3::new(p_obj.x, p_obj.y, 0.0))
            .normalize();
        if self.flip_normal {
            n = -n;
        }
        super::ShapeSample {
            p,
            p_error,
            n,
            pdf: 1.0 / self.area(),
        }
    }
}
