//! Cameras: perspective (with thin lens), orthographic and spherical, with pbrt-v4
//! conventions.

pub mod orthographic;
pub mod perspective;
pub mod perspective_x8;
pub mod spherical;

pub use orthographic::OrthographicCamera;
pub use perspective::PerspectiveCamera;
pub use spherical::SphericalCamera;

use crate::desc::{CameraDesc, CameraKind};
use crate::geometry::Ray;
use crate::math::Transform;
use glam::Vec2;

#[derive(Clone, Copy, Debug, Default)]
pub struct CameraSample {
    /// Film position in raster coordinates (x right, y down, pixel (x, y) covers [x, x+1)).
    pub p_film: Vec2,
    pub p_lens: Vec2,
    pub time: f32,
}

#[derive(Clone, Debug)]
pub enum Camera {
    Perspective(PerspectiveCamera),
    Orthographic(OrthographicCamera),
    Spherical(SphericalCamera),
}

/// The shared raster ↔ camera mapping (pbrt-v4 `ProjectiveCamera`).
#[derive(Clone, Debug)]
pub struct Projective {
    pub world_from_camera: Transform,
    pub camera_from_raster: Transform,
    pub lens_radius: f32,
    pub focal_distance: f32,
    pub shutter_open: f32,
    pub shutter_close: f32,
}

impl Projective {
    /// pbrt-v4: the screen window defaults to [−a, a]×[−1, 1] for a = aspect ≥ 1 and
    /// [−1, 1]×[−1/a, 1/a] otherwise, so `fov` spans the shorter image axis.
    pub fn new(d: &CameraDesc, screen_from_camera: Transform, full_res: (u32, u32)) -> Projective {
        let aspect = d
            .frame_aspect_ratio
            .unwrap_or(full_res.0 as f32 / full_res.1 as f32);
        let sw = d.screen_window.unwrap_or(if aspect > 1.0 {
            [-aspect, aspect, -1.0, 1.0]
        } else {
            [-1.0, 1.0, -1.0 / aspect, 1.0 / aspect]
        });
        let (rx, ry) = (full_res.0 as f32, full_res.1 as f32);
        let ndc_from_screen = Transform::scale(glam::Vec3::new(
            1.0 / (sw[1] - sw[0]),
            1.0 / (sw[3] - sw[2]),
            1.0,
        )) * Transform::translate(glam::Vec3::new(-sw[0], -sw[3], 0.0));
        let raster_from_ndc = Transform::scale(glam::Vec3::new(rx, -ry, 1.0));
        let raster_from_screen = raster_from_ndc * ndc_from_screen;
        let camera_from_raster = screen_from_camera.inverse() * raster_from_screen.inverse();
        Projective {
            world_from_camera: d.camera_from_world.inverse(),
            camera_from_raster,
            lens_radius: d.lens_radius,
            focal_distance: d.focal_distance,
            shutter_open: d.shutter_open,
            shutter_close: d.shutter_close,
        }
    }
}

impl Camera {
    /// Builds the camera; `full_res` is the film's full resolution (before any crop).
    pub fn from_desc(d: &CameraDesc, full_res: (u32, u32)) -> Camera {
        match d.kind {
            CameraKind::Perspective { fov } => {
                Camera::Perspective(PerspectiveCamera::new(d, fov, full_res))
            }
            CameraKind::Orthographic => Camera::Orthographic(OrthographicCamera::new(d, full_res)),
            CameraKind::Spherical { mapping } => {
                Camera::Spherical(SphericalCamera::new(d, mapping, full_res))
            }
        }
    }

    /// A world-space ray with unit direction for a film sample.
    #[inline(always)]
    pub fn generate_ray(&self, s: &CameraSample) -> Ray {
        match self {
            Camera::Perspective(c) => c.generate_ray(s),
            Camera::Orthographic(c) => c.generate_ray(s),
            Camera::Spherical(c) => c.generate_ray(s),
        }
    }

    /// World from camera space, for every camera kind.
    pub fn world_from_camera(&self) -> &Transform {
        match self {
            Camera::Perspective(c) => &c.proj.world_from_camera,
            Camera::Orthographic(c) => &c.proj.world_from_camera,
            Camera::Spherical(c) => &c.world_from_camera,
        }
    }

    /// The raster ↔ camera mapping of projective cameras (`None` for spherical).
    pub fn projective(&self) -> Option<&Projective> {
        match self {
            Camera::Perspective(c) => Some(&c.proj),
            Camera::Orthographic(c) => Some(&c.proj),
            Camera::Spherical(_) => None,
        }
    }
}
