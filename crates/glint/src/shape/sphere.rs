//! Spheres (partial: zmin, zmax, phimax), intersected in object space (pbrt-v4 §6.2).

use super::{ShapeHit, ShapeSample};
use crate::geometry::{Aabb, Ray, SurfaceInteraction};
use crate::math::{gamma, safe_sqrt, sampling, Frame, Transform, PI};
use glam::{Vec2, Vec3};

#[derive(Clone, Debug)]
pub struct Sphere {
    pub world_from_object: Transform,
    pub radius: f32,
    pub z_min: f32,
    pub z_max: f32,
    pub theta_z_min: f32,
    pub theta_z_max: f32,
    pub phi_max: f32,
    /// Normals point inward (ReverseOrientation xor a handedness-swapping transform).
    pub flip_normal: bool,
}

impl Sphere {
    pub fn new(
        world_from_object: Transform,
        radius: f32,
        z_min: f32,
        z_max: f32,
        phi_max_deg: f32,
        reverse: bool,
    ) -> Sphere {
        // The readers reject non-positive radii; stay panic-free for any caller anyway.
        let radius = if radius > 0.0 && radius.is_finite() {
            radius
        } else if radius.is_nan() {
            1.0
        } else {
            radius.abs().clamp(f32::MIN_POSITIVE, f32::MAX)
        };
        let z0 = z_min.min(z_max).clamp(-radius, radius);
        let z1 = z_min.max(z_max).clamp(-radius, radius);
        Sphere {
            world_from_object,
            radius,
            z_min: z0,
            z_max: z1,
            theta_z_min: (z0 / radius).clamp(-1.0, 1.0).acos(),
            theta_z_max: (z1 / radius).clamp(-1.0, 1.0).acos(),
            phi_max: phi_max_deg.clamp(0.0, 360.0).to_radians(),
            flip_normal: reverse ^ world_from_object.swaps_handedness(),
        }
    }

    pub fn is_full(&self) -> bool {
        self.z_min <= -self.radius && self.z_max >= self.radius && self.phi_max >= 2.0 * PI
    }

    pub fn bounds(&self) -> Aabb {
        Aabb::new(
            Vec3::new(-self.radius, -self.radius, self.z_min),
            Vec3::new(self.radius, self.radius, self.z_max),
        )
        .transform(&self.world_from_object)
    }

    pub fn area(&self) -> f32 {
        // Exact for uniform scales; pbrt-v4 also uses the object-space area.
        let s = self.world_from_object.vector(Vec3::X).length();
        self.phi_max * self.radius * (self.z_max - self.z_min) * s * s
    }

    /// Ray–sphere test in object space. Roots whose magnitude is below the error bound of
    /// t are treated as the ray's own origin surface and skipped (what pbrt-v4 does with
    /// interval arithmetic), so a secondary ray leaving the sphere does not re-hit it, and
    /// from inside the sphere the far root is taken.
    pub fn intersect(&self, ray: &Ray, t_max: f32) -> Option<ShapeHit> {
        let inv = self.world_from_object.inverse();
        let o = inv.point(ray.o);
        let d = inv.vector(ray.d);
        let r = self.radius;
        let a = d.length_squared();
        let b = 2.0 * d.dot(o);
        let c = o.length_squared() - r * r;
        // Discriminant via the closest-point form (pbrt-v4 eq. 6.3), accurate for far rays.
        let v = o - (b / (2.0 * a)) * d;
        let (t0, t1) = super::quadric_roots(a, b, c, r, v.length())?;
        // Error bound on t, from the rounding of |o|, r and the quadratic's terms.
        let t_err = gamma(8) * (o.length() + r) / a.sqrt() + gamma(3) * t1.abs();
        if t1.is_nan() || t1 <= t_err || t0 > t_max {
            return None;
        }
        for t in [t0, t1] {
            if t <= t_err || t > t_max {
                continue;
            }
            let mut p = o + t * d;
            p *= r / p.length();
            if p.x == 0.0 && p.y == 0.0 {
                p.x = 1e-5 * r;
            }
            let phi = super::phi_of(p.x, p.y);
            if (self.z_min > -r && p.z < self.z_min)
                || (self.z_max < r && p.z > self.z_max)
                || phi > self.phi_max
            {
                continue;
            }
            return Some(ShapeHit { t, a: p });
        }
        None
    }

    pub fn interaction(&self, ray: &Ray, hit: &ShapeHit) -> SurfaceInteraction {
        let p_obj = hit.a;
        let r = self.radius;
        let phi = super::phi_of(p_obj.x, p_obj.y);
        let cos_theta = (p_obj.z / r).clamp(-1.0, 1.0);
        let theta = cos_theta.acos();
        let u = phi / self.phi_max;
        let v = (theta - self.theta_z_min) / (self.theta_z_max - self.theta_z_min);
        let dpdu_obj = Vec3::new(-self.phi_max * p_obj.y, self.phi_max * p_obj.x, 0.0);
        let (p, p_error) = self
            .world_from_object
            .point_with_error(p_obj, gamma(5) * p_obj.abs());
        let mut n = self.world_from_object.normal(p_obj).normalize();
        if self.flip_normal {
            n = -n;
        }
        let mut dpdu = self.world_from_object.vector(dpdu_obj);
        if dpdu.length_squared() == 0.0 {
            dpdu = Frame::from_z(n).x;
        }
        // pbrt-v4 Sphere: ∂p/∂v, and ∂n/∂u = ∂p/∂u / r, ∂n/∂v = ∂p/∂v / r (Weingarten).
        let z_radius = (p_obj.x * p_obj.x + p_obj.y * p_obj.y).sqrt();
        let (cos_phi, sin_phi) = if z_radius > 0.0 {
            (p_obj.x / z_radius, p_obj.y / z_radius)
        } else {
            (1.0, 0.0)
        };
        let sin_theta = (1.0 - cos_theta * cos_theta).max(0.0).sqrt();
        let dpdv_obj = (self.theta_z_max - self.theta_z_min)
            * Vec3::new(p_obj.z * cos_phi, p_obj.z * sin_phi, -r * sin_theta);
        let t = &self.world_from_object;
        SurfaceInteraction::new(ray, hit.t, (p, p_error), (n, n), Vec2::new(u, v), dpdu)
            .with_derivatives(
                t.vector(dpdv_obj),
                t.normal(dpdu_obj / r),
                t.normal(dpdv_obj / r),
            )
    }

    fn world_center_radius(&self) -> (Vec3, f32) {
        let c = self.world_from_object.point(Vec3::ZERO);
        let rw = self
            .world_from_object
            .vector(Vec3::new(self.radius, 0.0, 0.0))
            .length();
        (c, rw)
    }

    /// Uniform sampling by area (pdf per area). A partial sphere is sampled on its zone
    /// and wedge only, uniform in z and φ (Archimedes: equal heights, equal areas); pbrt-v4
    /// samples the whole sphere there with the partial area's pdf, which puts light on the
    /// missing part.
    pub fn sample_area(&self, u: Vec2) -> ShapeSample {
        let p_obj = if self.is_full() {
            self.radius * sampling::sample_uniform_sphere(u)
        } else {
            let z = self.z_min + u.x * (self.z_max - self.z_min);
            let phi = u.y * self.phi_max;
            let rho = safe_sqrt(self.radius * self.radius - z * z);
            Vec3::new(rho * phi.cos(), rho * phi.sin(), z)
        };
        let (p, p_error) = self
            .world_from_object
            .point_with_error(p_obj, gamma(5) * p_obj.abs());
        let mut n = self.world_from_object.normal(p_obj).normalize();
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

    /// Samples a point visible from `p_ref`, uniformly in the cone the sphere subtends
    /// (pbrt-v4 `Sphere::Sample(ctx, u)`); pdf per solid angle. Partial spheres and
    /// reference points inside fall back to area sampling.
    pub fn sample_from(&self, p_ref: Vec3, u: Vec2) -> Option<ShapeSample> {
        let (pc, r) = self.world_center_radius();
        let dc2 = (p_ref - pc).length_squared();
        if !self.is_full() || dc2 <= r * r * 1.0001 {
            let mut s = self.sample_area(u);
            s.pdf = super::area_to_solid_angle_pdf(s.pdf, p_ref, s.p, s.n);
            return (s.pdf > 0.0 && s.pdf.is_finite()).then_some(s);
        }
        let dc = dc2.sqrt();
        let sin_max = r / dc;
        let sin2_max = sin_max * sin_max;
        let cos_max = safe_sqrt(1.0 - sin2_max);
        let one_minus_cos_max = 1.0 - cos_max;
        let mut cos_t = (cos_max - 1.0) * u.x + 1.0;
        let mut sin2_t = 1.0 - cos_t * cos_t;
        if sin2_max < 0.00068523 {
            // Small cones: Taylor expansion keeps precision (pbrt-v4).
            sin2_t = sin2_max * u.x;
            cos_t = (1.0 - sin2_t).sqrt();
        }
        let one_minus_cos_max = if sin2_max < 0.00068523 {
            sin2_max / 2.0
        } else {
            one_minus_cos_max
        };
        let cos_alpha = sin2_t / sin_max + cos_t * safe_sqrt(1.0 - sin2_t / sin2_max);
        let sin_alpha = safe_sqrt(1.0 - cos_alpha * cos_alpha);
        let phi = u.y * 2.0 * PI;
        let frame = Frame::from_z((pc - p_ref) / dc);
        let w = Vec3::new(sin_alpha * phi.cos(), sin_alpha * phi.sin(), cos_alpha);
        let n_out = frame.from_local(-w);
        let p = pc + r * n_out;
        let n = if self.flip_normal { -n_out } else { n_out };
        Some(ShapeSample {
            p,
            p_error: gamma(5) * p.abs(),
            n,
            pdf: 1.0 / (2.0 * PI * one_minus_cos_max),
        })
    }

    /// Solid-angle pdf of `sample_from` for direction `wi` hitting the sphere at `p_hit`.
    pub fn pdf_from(&self, p_ref: Vec3, p_hit: Vec3, n_hit: Vec3) -> f32 {
        let (pc, r) = self.world_center_radius();
        let dc2 = (p_ref - pc).length_squared();
        if !self.is_full() || dc2 <= r * r * 1.0001 {
            return super::area_to_solid_angle_pdf(1.0 / self.area(), p_ref, p_hit, n_hit);
        }
        let sin2_max = r * r / dc2;
        let cos_max = safe_sqrt(1.0 - sin2_max);
        let one_minus = if sin2_max < 0.00068523 {
            sin2_max / 2.0
        } else {
            1.0 - cos_max
        };
        1.0 / (2.0 * PI * one_minus)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn unit_sphere_at(c: Vec3, r: f32) -> Sphere {
        Sphere::new(Transform::translate(c), r, -r, r, 360.0, false)
    }

    #[test]
    fn camera_inside_sphere_hits_far_side_not_near_root() {
        // Regression: from inside, the near root is behind the origin; the hit must be the
        // far wall at distance r in every direction.
        let s = unit_sphere_at(Vec3::new(1.0, 2.0, 3.0), 2.0);
        for d in [Vec3::X, -Vec3::Y, Vec3::new(0.3, 0.4, -0.5).normalize()] {
            let ray = Ray::new(Vec3::new(1.0, 2.0, 3.0), d);
            let h = s
                .intersect(&ray, f32::INFINITY)
                .expect("must hit the far wall");
            assert!((h.t - 2.0).abs() < 1e-5, "t = {}", h.t);
        }
    }

    #[test]
    fn ray_leaving_surface_does_not_rehit_it() {
        // Shadow acne regression: spawn rays outward from many surface points.
        let s = unit_sphere_at(Vec3::new(0.0, 0.0, 5.0), 1.3);
        let mut rehits = 0;
        for i in 0..2000 {
            let u = Vec2::new((i as f32 * 0.618034) % 1.0, (i as f32 * 0.41421) % 1.0);
            let smp = s.sample_area(u);
            let ray = Ray::new(Vec3::new(0.0, 0.0, 0.0), smp.p - Vec3::ZERO);
            if let Some(h) = s.intersect(&ray, f32::INFINITY) {
                let si = s.interaction(&ray, &h);
                let w = si.n; // outward
                let out = si.spawn_ray(w);
                if s.intersect(&out, f32::INFINITY).is_some() {
                    rehits += 1;
                }
            }
        }
        assert_eq!(rehits, 0);
    }

    #[test]
    fn cone_sampling_pdf_integrates_to_one_over_subtended_cone() {
        let s = unit_sphere_at(Vec3::new(0.0, 0.0, 4.0), 1.0);
        let p_ref = Vec3::ZERO;
        // Every sampled point lies on the sphere and faces the reference point.
        for i in 0..500 {
            let u = Vec2::new((i as f32 + 0.5) / 500.0, (i as f32 * 0.7548) % 1.0);
            let smp = s.sample_from(p_ref, u).unwrap();
            assert!(((smp.p - Vec3::new(0.0, 0.0, 4.0)).length() - 1.0).abs() < 1e-4);
            assert!(smp.n.dot(p_ref - smp.p) >= -1e-4);
            let expect = 1.0 / (2.0 * PI * (1.0 - (1.0f32 - 1.0 / 16.0).sqrt()));
            assert!((smp.pdf - expect).abs() / expect < 1e-4);
        }
    }
}
