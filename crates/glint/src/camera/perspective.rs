//! Perspective projection with an optional thin lens (pbrt-v4 `PerspectiveCamera`).

use super::{CameraSample, Projective};
use crate::desc::CameraDesc;
use crate::geometry::Ray;
use crate::math::{lerp, sampling, Transform};
use glam::{Vec2, Vec3};

#[derive(Clone, Debug)]
pub struct PerspectiveCamera {
    pub proj: Projective,
    /// Area of the image rectangle on the plane z = 1 in camera space (pbrt-v4 `A`).
    image_area: f32,
}

/// A point on the lens sampled towards a scene point (pbrt-v4 `CameraWiSample`).
#[derive(Clone, Copy, Debug)]
pub struct CameraWiSample {
    /// Importance We arriving at the reference point.
    pub we: f32,
    /// Unit direction from the reference point to the lens point.
    pub wi: Vec3,
    /// Density of the lens point, per solid angle at the reference point.
    pub pdf: f32,
    pub p_raster: Vec2,
    pub p_lens: Vec3,
    /// The camera's viewing direction (the lens's normal).
    pub n_lens: Vec3,
}

impl PerspectiveCamera {
    pub fn new(d: &CameraDesc, fov: f32, full_res: (u32, u32)) -> PerspectiveCamera {
        let screen_from_camera = Transform::perspective(fov, 1e-2, 1000.0);
        let proj = Projective::new(d, screen_from_camera, full_res);
        let mut p_min = proj.camera_from_raster.point(Vec3::ZERO);
        let mut p_max =
            proj.camera_from_raster
                .point(Vec3::new(full_res.0 as f32, full_res.1 as f32, 0.0));
        p_min /= p_min.z;
        p_max /= p_max.z;
        let image_area = ((p_max.x - p_min.x) * (p_max.y - p_min.y)).abs();
        PerspectiveCamera { image_area, proj }
    }

    /// The camera's viewing direction in world space.
    #[inline]
    pub fn forward(&self) -> Vec3 {
        self.proj.world_from_camera.vector(Vec3::Z).normalize()
    }

    fn lens_area(&self) -> f32 {
        if self.proj.lens_radius > 0.0 {
            crate::math::PI * self.proj.lens_radius * self.proj.lens_radius
        } else {
            1.0
        }
    }

    /// Where a ray leaving the lens point `o` in unit direction `d` lands on the film, in
    /// raster coordinates, and cos θ to the viewing direction; `None` behind the camera.
    #[inline]
    pub fn raster_of(&self, o: Vec3, d: Vec3) -> Option<(Vec2, f32)> {
        let cos = d.dot(self.forward());
        if cos <= 0.0 {
            return None;
        }
        let dist = if self.proj.lens_radius > 0.0 {
            self.proj.focal_distance
        } else {
            1.0
        };
        let p_focus = o + d * (dist / cos);
        // (Transforms keep their inverses: these are swaps, not inversions.)
        let p = self
            .proj
            .camera_from_raster
            .inverse()
            .point(self.proj.world_from_camera.inverse().point(p_focus));
        Some((Vec2::new(p.x, p.y), cos))
    }

    /// pbrt-v4 `PerspectiveCamera::We` for a ray at angle θ (cos θ given) to the viewing
    /// direction: 1 / (A · lens area · cos⁴ θ).
    #[inline]
    pub fn importance(&self, cos: f32) -> f32 {
        1.0 / (self.image_area * self.lens_area() * cos.powi(4))
    }

    /// pbrt-v4 `PDF_We`: (density of the lens point per area, of the direction per solid
    /// angle) for camera rays at angle θ, on the film.
    #[inline]
    pub fn pdf_we(&self, cos: f32) -> (f32, f32) {
        (
            1.0 / self.lens_area(),
            1.0 / (self.image_area * cos * cos * cos),
        )
    }

    /// pbrt-v4 `SampleWi`: a lens point seen from `p_ref`; its importance is zero when the
    /// direction misses the film (checked by the caller against the film's bounds).
    pub fn sample_wi(&self, p_ref: Vec3, u: Vec2) -> Option<CameraWiSample> {
        let pl = self.proj.lens_radius * sampling::sample_uniform_disk_concentric(u);
        let p_lens = self
            .proj
            .world_from_camera
            .point(Vec3::new(pl.x, pl.y, 0.0));
        let mut wi = p_lens - p_ref;
        let dist = wi.length();
        if dist == 0.0 {
            return None;
        }
        wi /= dist;
        let n_lens = self.forward();
        let cos_lens = n_lens.dot(wi).abs();
        if cos_lens == 0.0 {
            return None;
        }
        let pdf = dist * dist / (cos_lens * self.lens_area());
        let (p_raster, cos) = self.raster_of(p_lens, -wi)?;
        Some(CameraWiSample {
            we: self.importance(cos),
            wi,
            pdf,
            p_raster,
            p_lens,
            n_lens,
        })
    }

    #[inline(always)]
    pub fn generate_ray(&self, s: &CameraSample) -> Ray {
        let p_film = Vec3::new(s.p_film.x, s.p_film.y, 0.0);
        let p_camera = self.proj.camera_from_raster.point(p_film);
        let mut o = Vec3::ZERO;
        let mut d = p_camera.normalize();
        if self.proj.lens_radius > 0.0 {
            // Thin lens: every ray through the lens converges on the plane of focus.
            let pl = self.proj.lens_radius * sampling::sample_uniform_disk_concentric(s.p_lens);
            let ft = self.proj.focal_distance / d.z;
            let p_focus = d * ft;
            o = Vec3::new(pl.x, pl.y, 0.0);
            d = (p_focus - o).normalize();
        }
        let w = &self.proj.world_from_camera;
        Ray {
            o: w.point(o),
            d: w.vector(d).normalize(),
            time: lerp(s.time, self.proj.shutter_open, self.proj.shutter_close),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::camera::Camera;
    use crate::desc::CameraKind;
    use glam::Vec2;

    fn camera(fov: f32, res: (u32, u32)) -> Camera {
        let d = CameraDesc {
            camera_from_world: Transform::look_at(
                Vec3::new(0.0, 1.6, -8.0),
                Vec3::new(0.0, 0.65, 0.0),
                Vec3::Y,
            )
            .unwrap(),
            kind: CameraKind::Perspective { fov },
            ..Default::default()
        };
        Camera::from_desc(&d, res)
    }

    fn ray_at(c: &Camera, x: f32, y: f32) -> Ray {
        c.generate_ray(&CameraSample {
            p_film: Vec2::new(x, y),
            p_lens: Vec2::splat(0.5),
            time: 0.5,
        })
    }

    #[test]
    fn centre_ray_looks_at_target_and_fov_spans_shorter_axis() {
        let c = camera(40.0, (160, 120));
        let r = ray_at(&c, 80.0, 60.0);
        let want = (Vec3::new(0.0, 0.65, 0.0) - Vec3::new(0.0, 1.6, -8.0)).normalize();
        assert!((r.d - want).length() < 1e-5);
        assert!((r.d.length() - 1.0).abs() < 1e-6, "unnormalised direction");
        // Top and bottom edge rays (the shorter axis) are 40° apart.
        let top = ray_at(&c, 80.0, 0.0);
        let bottom = ray_at(&c, 80.0, 120.0);
        let angle = top.d.dot(bottom.d).acos().to_degrees();
        assert!((angle - 40.0).abs() < 1e-3, "{angle}");
        // Raster x grows to the camera's right, which is world +x for this camera (left-handed).
        assert!(ray_at(&c, 159.0, 60.0).d.x > 0.0);
        assert!(ray_at(&c, 80.0, 1.0).d.y > r.d.y, "raster y points down");
    }

    #[test]
    fn portrait_images_put_fov_on_x() {
        let c = camera(30.0, (100, 200));
        let l = ray_at(&c, 0.0, 100.0);
        let r = ray_at(&c, 100.0, 100.0);
        assert!((l.d.dot(r.d).acos().to_degrees() - 30.0).abs() < 1e-3);
    }

    #[test]
    fn thin_lens_rays_converge_on_focal_plane() {
        let d = CameraDesc {
            lens_radius: 0.2,
            focal_distance: 5.0,
            ..Default::default()
        };
        let c = Camera::from_desc(&d, (64, 64));
        let mut pts = vec![];
        for lens in [
            Vec2::new(0.1, 0.2),
            Vec2::new(0.9, 0.5),
            Vec2::new(0.4, 0.8),
        ] {
            let r = c.generate_ray(&CameraSample {
                p_film: Vec2::new(10.0, 20.0),
                p_lens: lens,
                time: 0.0,
            });
            let t = (5.0 - r.o.z) / r.d.z;
            pts.push(r.at(t));
        }
        assert!((pts[0] - pts[1]).length() < 1e-4 && (pts[0] - pts[2]).length() < 1e-4);
    }
}
