//! Perspective projection with an optional thin lens (pbrt-v4 `PerspectiveCamera`).

use super::{CameraSample, Projective};
use crate::desc::CameraDesc;
use crate::geometry::Ray;
use crate::math::{lerp, sampling, Transform};
use glam::Vec3;

#[derive(Clone, Debug)]
pub struct PerspectiveCamera {
    pub proj: Projective,
}

impl PerspectiveCamera {
    pub fn new(d: &CameraDesc, fov: f32, full_res: (u32, u32)) -> PerspectiveCamera {
        let screen_from_camera = Transform::perspective(fov, 1e-2, 1000.0);
        PerspectiveCamera {
            proj: Projective::new(d, screen_from_camera, full_res),
        }
    }

    #[inline]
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
