//! Texture filter footprints: pbrt-v4's camera-based estimate of how p changes from one
//! pixel to the next (`CameraBase::FindMinimumDifferentials` and `Approximate_dp_dxy`,
//! cameras.cpp) and the least-squares solve for (du/dx, dv/dx, du/dy, dv/dy)
//! (`SurfaceInteraction::ComputeDifferentials`, interaction.cpp; PBR 4th ed. §10.1.1).
//!
//! glint uses the approximation at every hit, camera rays included (pbrt-v4 uses true ray
//! differentials for camera rays and this approximation after the first bounce).

use crate::camera::{Camera, CameraSample};
use crate::geometry::SurfaceInteraction;
use crate::math::{Frame, Transform};
use glam::{Mat4, Vec2, Vec3, Vec4};

/// The smallest one-pixel changes in camera-ray origin and direction over the film, in
/// camera space (pbrt-v4 `minPosDifferentialX` …).
#[derive(Clone, Debug)]
pub struct CameraDifferentials {
    pub camera_from_world: Transform,
    pub min_pos_dx: Vec3,
    pub min_pos_dy: Vec3,
    pub min_dir_dx: Vec3,
    pub min_dir_dy: Vec3,
    /// max(1/8, 1/√spp): pixel-jittered samples have a footprint smaller than a pixel.
    pub spp_scale: f32,
}

impl CameraDifferentials {
    /// Probes 512 points along the film diagonal as pbrt-v4 does; the x and y neighbours are
    /// rays generated one pixel over with the same lens sample.
    pub fn new(camera: &Camera, full_res: (u32, u32), spp: u32) -> CameraDifferentials {
        let camera_from_world = camera.world_from_camera().inverse();
        let mut d = CameraDifferentials {
            camera_from_world,
            min_pos_dx: Vec3::splat(f32::INFINITY),
            min_pos_dy: Vec3::splat(f32::INFINITY),
            min_dir_dx: Vec3::splat(f32::INFINITY),
            min_dir_dy: Vec3::splat(f32::INFINITY),
            spp_scale: (1.0 / (spp.max(1) as f32).sqrt()).max(0.125),
        };
        let n = 512;
        let sample = |p: Vec2| CameraSample {
            p_film: p,
            p_lens: Vec2::splat(0.5),
            time: 0.5,
        };
        for i in 0..n {
            let f = i as f32 / (n - 1) as f32;
            let p = Vec2::new(f * full_res.0 as f32, f * full_res.1 as f32);
            let r = camera.generate_ray(&sample(p));
            let rx = camera.generate_ray(&sample(p + Vec2::X));
            let ry = camera.generate_ray(&sample(p + Vec2::Y));
            if !(r.d.is_finite() && rx.d.is_finite() && ry.d.is_finite()) {
                continue;
            }
            let dox = camera_from_world.vector(rx.o - r.o);
            let doy = camera_from_world.vector(ry.o - r.o);
            if dox.length() < d.min_pos_dx.length() {
                d.min_pos_dx = dox;
            }
            if doy.length() < d.min_pos_dy.length() {
                d.min_pos_dy = doy;
            }
            let (dc, dxc, dyc) = (
                camera_from_world.vector(r.d).normalize(),
                camera_from_world.vector(rx.d).normalize(),
                camera_from_world.vector(ry.d).normalize(),
            );
            let fr = Frame::from_z(dc);
            let df = fr.to_local(dc);
            let dxf = fr.to_local(dxc).normalize();
            let dyf = fr.to_local(dyc).normalize();
            if (dxf - df).length() < d.min_dir_dx.length() {
                d.min_dir_dx = dxf - df;
            }
            if (dyf - df).length() < d.min_dir_dy.length() {
                d.min_dir_dy = dyf - df;
            }
        }
        for v in [
            &mut d.min_pos_dx,
            &mut d.min_pos_dy,
            &mut d.min_dir_dx,
            &mut d.min_dir_dy,
        ] {
            if !v.is_finite() {
                *v = Vec3::ZERO;
            }
        }
        d
    }

    /// pbrt-v4 `Approximate_dp_dxy`: intersects the two offset rays of a camera looking
    /// straight at p with the tangent plane at p; returns (dp/dx, dp/dy) in world space.
    pub fn approximate_dp_dxy(&self, p: Vec3, n: Vec3) -> (Vec3, Vec3) {
        let p_camera = self.camera_from_world.point(p);
        let down_z = rotate_from_to(p_camera.normalize_or_zero(), Vec3::Z);
        let p_down_z = down_z.transform_vector3(p_camera);
        let n_down_z = down_z.transform_vector3(self.camera_from_world.normal(n));
        let d = n_down_z.z * p_down_z.z;
        let hit = |o: Vec3, dir: Vec3| {
            let t = -(n_down_z.dot(o) - d) / n_down_z.dot(dir);
            o + t * dir
        };
        let px = hit(self.min_pos_dx, Vec3::Z + self.min_dir_dx);
        let py = hit(self.min_pos_dy, Vec3::Z + self.min_dir_dy);
        let inv = down_z.transpose();
        let world_from_camera = self.camera_from_world.inverse();
        let dpdx = self.spp_scale * world_from_camera.vector(inv.transform_vector3(px - p_down_z));
        let dpdy = self.spp_scale * world_from_camera.vector(inv.transform_vector3(py - p_down_z));
        let ok = |v: Vec3| if v.is_finite() { v } else { Vec3::ZERO };
        (ok(dpdx), ok(dpdy))
    }

    /// Fills in `si`'s screen-space derivatives of p and (u, v).
    pub fn compute(&self, si: &mut SurfaceInteraction) {
        let (dpdx, dpdy) = self.approximate_dp_dxy(si.p, si.n);
        si.dpdx = dpdx;
        si.dpdy = dpdy;
        // Least squares for [dpdu dpdv]·(du, dv) = dp (pbrt-v4 eq. 10.1).
        let (dpdu, dpdv) = (si.dpdu, si.dpdv);
        let ata00 = dpdu.dot(dpdu);
        let ata01 = dpdu.dot(dpdv);
        let ata11 = dpdv.dot(dpdv);
        let mut inv_det = 1.0 / (ata00 * ata11 - ata01 * ata01);
        if !inv_det.is_finite() {
            inv_det = 0.0;
        }
        let (atb0x, atb1x) = (dpdu.dot(dpdx), dpdv.dot(dpdx));
        let (atb0y, atb1y) = (dpdu.dot(dpdy), dpdv.dot(dpdy));
        let c = |v: f32| {
            if v.is_finite() {
                v.clamp(-1e8, 1e8)
            } else {
                0.0
            }
        };
        si.dudx = c((ata11 * atb0x - ata01 * atb1x) * inv_det);
        si.dvdx = c((ata00 * atb1x - ata01 * atb0x) * inv_det);
        si.dudy = c((ata11 * atb0y - ata01 * atb1y) * inv_det);
        si.dvdy = c((ata00 * atb1y - ata01 * atb0y) * inv_det);
    }
}

/// pbrt-v4 `RotateFromTo`: the rotation taking unit `from` to unit `to`, as two Householder
/// reflections through a reference axis (Hughes & Möller 1999).
pub fn rotate_from_to(from: Vec3, to: Vec3) -> Mat4 {
    let refl = if from.x.abs() < 0.72 && to.x.abs() < 0.72 {
        Vec3::X
    } else if from.y.abs() < 0.72 && to.y.abs() < 0.72 {
        Vec3::Y
    } else {
        Vec3::Z
    };
    let (u, v) = (refl - from, refl - to);
    let (uu, vv, uv) = (u.dot(u), v.dot(v), u.dot(v));
    let mut r = [[0.0f32; 4]; 4];
    let (ua, va) = (u.to_array(), v.to_array());
    for (i, row) in r.iter_mut().enumerate().take(3) {
        for (j, e) in row.iter_mut().enumerate().take(3) {
            *e = if i == j { 1.0 } else { 0.0 }
                - 2.0 / uu * ua[i] * ua[j]
                - 2.0 / vv * va[i] * va[j]
                + 4.0 * uv / (uu * vv) * va[i] * ua[j];
        }
    }
    r[3][3] = 1.0;
    // r is row-major (pbrt's m[i][j]); glam stores columns.
    Mat4::from_cols(
        Vec4::new(r[0][0], r[1][0], r[2][0], 0.0),
        Vec4::new(r[0][1], r[1][1], r[2][1], 0.0),
        Vec4::new(r[0][2], r[1][2], r[2][2], 0.0),
        Vec4::new(0.0, 0.0, 0.0, 1.0),
    )
}
