//! A camera that sees the whole sphere of directions (pbrt-v4 `SphericalCamera`).
//!
//! The film position u = x / xres, v = y / yres (full resolution) maps to a camera-space
//! direction, either by the equal-area octahedral square (`equalarea`, pbrt-v4's default,
//! after wrapping u, v into [0,1]²) or equirectangularly (θ = π·v, φ = 2π·u, direction
//! (sin θ cos φ, sin θ sin φ, cos θ)); then y and z are swapped so that the film's vertical
//! axis is the camera's +y (pbrt-v4 swaps `dir.y` and `dir.z`). Rays start at the camera
//! origin.

use super::CameraSample;
use crate::desc::{CameraDesc, SphericalMapping};
use crate::geometry::Ray;
use crate::math::{lerp, sampling, Transform};
use glam::{Vec2, Vec3};

#[derive(Clone, Debug)]
pub struct SphericalCamera {
    pub world_from_camera: Transform,
    pub mapping: SphericalMapping,
    pub full_res: Vec2,
    pub shutter_open: f32,
    pub shutter_close: f32,
}

impl SphericalCamera {
    pub fn new(d: &CameraDesc, mapping: SphericalMapping, full_res: (u32, u32)) -> SphericalCamera {
        SphericalCamera {
            world_from_camera: d.camera_from_world.inverse(),
            mapping,
            full_res: Vec2::new(full_res.0 as f32, full_res.1 as f32),
            shutter_open: d.shutter_open,
            shutter_close: d.shutter_close,
        }
    }

    /// The camera-space direction for a film position in raster coordinates.
    pub fn camera_direction(&self, p_film: Vec2) -> Vec3 {
        let uv = p_film / self.full_res;
        let d = match self.mapping {
            SphericalMapping::EquiRectangular => {
                let theta = std::f32::consts::PI * uv.y;
                let phi = 2.0 * std::f32::consts::PI * uv.x;
                Vec3::new(
                    theta.sin() * phi.cos(),
                    theta.sin() * phi.sin(),
                    theta.cos(),
                )
            }
            SphericalMapping::EqualArea => {
                sampling::equal_area_square_to_sphere(sampling::wrap_equal_area_square(uv))
            }
        };
        Vec3::new(d.x, d.z, d.y)
    }

    #[inline]
    pub fn generate_ray(&self, s: &CameraSample) -> Ray {
        let d = self.camera_direction(s.p_film);
        let w = &self.world_from_camera;
        Ray {
            o: w.point(Vec3::ZERO),
            d: w.vector(d).normalize(),
            time: lerp(s.time, self.shutter_open, self.shutter_close),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::camera::Camera;
    use crate::desc::CameraKind;
    use std::f32::consts::PI;

    fn ray(c: &Camera, x: f32, y: f32) -> Ray {
        c.generate_ray(&CameraSample {
            p_film: Vec2::new(x, y),
            p_lens: Vec2::splat(0.5),
            time: 0.5,
        })
    }

    fn desc(mapping: SphericalMapping) -> CameraDesc {
        CameraDesc {
            // Camera at (1, 2, 3) looking down world +x with +z up.
            camera_from_world: Transform::look_at(
                Vec3::new(1.0, 2.0, 3.0),
                Vec3::new(2.0, 2.0, 3.0),
                Vec3::Z,
            )
            .unwrap(),
            kind: CameraKind::Spherical { mapping },
            ..Default::default()
        }
    }

    #[test]
    fn equirectangular_pixels_follow_the_formula() {
        let d = desc(SphericalMapping::EquiRectangular);
        let (w, h) = (64u32, 32u32);
        let c = Camera::from_desc(&d, (w, h));
        let world_from_camera = d.camera_from_world.inverse();
        for (x, y) in [
            (0.5, 0.5),
            (10.25, 7.5),
            (32.0, 16.0),
            (63.5, 31.5),
            (47.0, 3.0),
        ] {
            let r = ray(&c, x, y);
            let (theta, phi) = (PI * y / h as f32, 2.0 * PI * x / w as f32);
            // pbrt-v4: (sin θ cos φ, sin θ sin φ, cos θ) with y and z swapped.
            let cam = Vec3::new(
                theta.sin() * phi.cos(),
                theta.cos(),
                theta.sin() * phi.sin(),
            );
            let want = world_from_camera.vector(cam).normalize();
            assert!(
                (r.d - want).length() < 1e-5,
                "({x}, {y}): {} vs {want}",
                r.d
            );
            assert!((r.o - Vec3::new(1.0, 2.0, 3.0)).length() < 1e-5);
            assert!((r.d.length() - 1.0).abs() < 1e-5);
        }
        // The top row looks along camera +y (world up here), the bottom row down.
        assert!(ray(&c, 5.0, 0.0).d.dot(Vec3::Z) > 0.999);
        assert!(ray(&c, 5.0, 32.0).d.dot(Vec3::Z) < -0.999);
    }

    #[test]
    fn equal_area_pixels_cover_the_sphere_uniformly() {
        let d = desc(SphericalMapping::EqualArea);
        let n = 64u32;
        let c = Camera::from_desc(&d, (n, n));
        // The film centre maps to the octahedron's +z pole, i.e. camera +y after the swap.
        let centre = ray(&c, 32.0, 32.0);
        assert!(centre.d.dot(Vec3::Z) > 0.9999, "{}", centre.d);
        // Equal area: every pixel subtends 4π/n² sr. Count pixel-centre directions in the
        // camera-space cap around the viewing axis +z of half-angle 60°: its solid angle is
        // 2π(1 − cos 60°) = π, so a quarter of the pixels.
        let wfc = d.camera_from_world.inverse();
        let axis = wfc.vector(Vec3::Z).normalize();
        let mut inside = 0;
        for y in 0..n {
            for x in 0..n {
                let r = ray(&c, x as f32 + 0.5, y as f32 + 0.5);
                if r.d.dot(axis) > 0.5 {
                    inside += 1;
                }
            }
        }
        let frac = inside as f64 / (n * n) as f64;
        // Pixel-centre counting of a smooth region: error of the order of the boundary
        // pixels, perimeter/n ≈ 2π·sin 60°·(n/√(4π))/n² ≈ 2.4/n.
        assert!((frac - 0.25).abs() < 2.4 / n as f64, "{frac}");
        // Points just outside the square wrap onto the continuation of the map.
        let sc = SphericalCamera::new(&d, SphericalMapping::EqualArea, (n, n));
        let a = sc.camera_direction(Vec2::new(-0.01, 20.0));
        let b = sc.camera_direction(Vec2::new(0.01, n as f32 - 20.0));
        assert!((a - b).length() < 1e-5, "{a} vs {b}");
    }
}
