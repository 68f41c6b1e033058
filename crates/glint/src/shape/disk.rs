//! Disks and annuli in the plane z = height of object space (pbrt-v4 §6.5).

use super::{ShapeHit, ShapeSample};
use crate::geometry::{Aabb, Ray, SurfaceInteraction};
use crate::math::{sampling, Transform, PI};
use glam::{Vec2, Vec3};

#[derive(Clone, Debug)]
pub struct Disk {
    pub world_from_object: Transform,
    pub height: f32,
    pub radius: f32,
    pub inner_radius: f32,
    pub phi_max: f32,
    pub flip_normal: bool,
}

impl Disk {
    pub fn new(
        world_from_object: Transform,
        height: f32,
        radius: f32,
        inner_radius: f32,
        phi_max_deg: f32,
        reverse: bool,
    ) -> Disk {
        Disk {
            world_from_object,
            height,
            radius,
            inner_radius,
            phi_max: phi_max_deg.clamp(0.0, 360.0).to_radians(),
            flip_normal: reverse ^ world_from_object.swaps_handedness(),
        }
    }

    pub fn bounds(&self) -> Aabb {
        Aabb::new(
            Vec3::new(-self.radius, -self.radius, self.height),
            Vec3::new(self.radius, self.radius, self.height),
        )
        .transform(&self.world_from_object)
    }

    pub fn area(&self) -> f32 {
        let sx = self.world_from_object.vector(Vec3::X).length();
        let sy = self.world_from_object.vector(Vec3::Y).length();
        self.phi_max
            * 0.5
            * (self.radius * self.radius - self.inner_radius * self.inner_radius)
            * sx
            * sy
    }

    pub fn intersect(&self, ray: &Ray, t_max: f32) -> Option<ShapeHit> {
        let inv = self.world_from_object.inverse();
        let o = inv.point(ray.o);
        let d = inv.vector(ray.d);
        if d.z == 0.0 {
            return None;
        }
        let t = (self.height - o.z) / d.z;
        if t <= 0.0 || t >= t_max {
            return None;
        }
        let p = o + t * d;
        let dist2 = p.x * p.x + p.y * p.y;
        if dist2 > self.radius * self.radius || dist2 < self.inner_radius * self.inner_radius {
            return None;
        }
        let phi = super::phi_of(p.x, p.y);
        if phi > self.phi_max {
            return None;
        }
        Some(ShapeHit {
            t,
            a: Vec3::new(p.x, p.y, self.height),
        })
    }

    pub fn interaction(&self, ray: &Ray, hit: &ShapeHit) -> SurfaceInteraction {
        let p_obj = hit.a;
        let dist = (p_obj.x * p_obj.x + p_obj.y * p_obj.y).sqrt();
        let phi = super::phi_of(p_obj.x, p_obj.y);
        let u = phi / self.phi_max;
        let v = (self.radius - dist) / (self.radius - self.inner_radius);
        // The hit is exactly on z = height in object space: no error in z (pbrt-v4).
        let (p, p_error) = self.world_from_object.point_with_error(p_obj, Vec3::ZERO);
        let mut n = self.world_from_object.normal(Vec3::Z).normalize();
        if self.flip_normal {
            n = -n;
        }
        let dpdu = self.world_from_object.vector(Vec3::new(
            -self.phi_max * p_obj.y,
            self.phi_max * p_obj.x,
            0.0,
        ));
        let dpdu = if dpdu.length_squared() > 0.0 {
            dpdu
        } else {
            self.world_from_object.vector(Vec3::X)
        };
        // pbrt-v4 Disk: ∂p/∂v = (x, y, 0)(r_i − r)/ρ; the normal is constant.
        let dpdv = if dist > 0.0 {
            self.world_from_object.vector(
                Vec3::new(p_obj.x, p_obj.y, 0.0) * ((self.inner_radius - self.radius) / dist),
            )
        } else {
            n.cross(dpdu)
        };
        SurfaceInteraction::new(ray, hit.t, (p, p_error), (n, n), Vec2::new(u, v), dpdu)
            .with_derivatives(dpdv, Vec3::ZERO, Vec3::ZERO)
    }

    /// Uniform by area over the full (or annular, partial) disk.
    pub fn sample_area(&self, u: Vec2) -> ShapeSample {
        // Sample the annulus sector exactly: r² uniform in [ri², r²], φ uniform in [0, φmax].
        let r2 = self.inner_radius * self.inner_radius
            + u.x * (self.radius * self.radius - self.inner_radius * self.inner_radius);
        let r = r2.sqrt();
        let phi = u.y * self.phi_max;
        let p_obj = if self.inner_radius == 0.0 && self.phi_max >= 2.0 * PI {
            let pd = sampling::sample_uniform_disk_concentric(u);
            Vec3::new(pd.x * self.radius, pd.y * self.radius, self.height)
        } else {
            Vec3::new(r * phi.cos(), r * phi.sin(), self.height)
        };
        let (p, p_error) = self.world_from_object.point_with_error(p_obj, Vec3::ZERO);
        let mut n = self.world_from_object.normal(Vec3::Z).normalize();
        if self.flip_normal {
            n = -n;
        }
        ShapeSample {
            p,
            p_error,
            n,
            pdf: 1.0 / self.area(),
        }
    }
}
