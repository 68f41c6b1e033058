//! Orthographic projection (pbrt-v4 `OrthographicCamera`).

use super::{CameraSample, Projective};
use crate::desc::CameraDesc;
use crate::geometry::Ray;
use crate::math::{lerp, sampling, Transform};
use glam::Vec3;

#[derive(Clone, Debug)]
pub struct OrthographicCamera {
    pub proj: Projective,
}

impl OrthographicCamera {
    pub fn new(d: &CameraDesc, full_res: (u32, u32)) -> OrthographicCamera {
        // pbrt-v4 Orthographic(0, 1): scale z into [0, 1].
        let screen_from_camera = Transform::scale(Vec3::new(1.0, 1.0, 1.0));
        OrthographicCamera {
            proj: Projective::new(d, screen_from_camera, full_res),
        }
    }

    #[inline]
    pub fn generate_ray(&self, s: &CameraSample) -> Ray {
        let p_camera = self
            .proj
            .camera_from_raster
            .point(Vec3::new(s.p_film.x, s.p_film.y, 0.0));
        let mut o = p_camera;
        let mut d = Vec3::Z;
        if self.proj.lens_radius > 0.0 {
            let pl = self.proj.lens_radius * sampling::sample_uniform_disk_concentric(s.p_lens);
            let ft = self.proj.focal_distance / d.z;
            let p_focus = o + d * ft;
            o = Vec3::new(p_camera.x + pl.x, p_camera.y + pl.y, 0.0);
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
