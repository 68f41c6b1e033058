//! Affine and projective transforms with their inverses (pbrt-v4 `Transform` semantics:
//! points, vectors and normals transform differently; normals by the inverse transpose).

use super::gamma;
use glam::{Mat4, Vec3, Vec4};

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Transform {
    pub m: Mat4,
    pub m_inv: Mat4,
}

impl Default for Transform {
    fn default() -> Self {
        Transform::IDENTITY
    }
}

impl Transform {
    pub const IDENTITY: Transform = Transform {
        m: Mat4::IDENTITY,
        m_inv: Mat4::IDENTITY,
    };

    /// A transform from a matrix; `None` if it is singular (pbrt-v4 reports such
    /// matrices as errors when the inverse is needed).
    pub fn from_matrix(m: Mat4) -> Option<Transform> {
        let det = m.determinant();
        if !det.is_finite() || det == 0.0 {
            return None;
        }
        let m_inv = m.inverse();
        if !m_inv.is_finite() {
            return None;
        }
        Some(Transform { m, m_inv })
    }

    pub fn new(m: Mat4, m_inv: Mat4) -> Transform {
        Transform { m, m_inv }
    }

    pub fn translate(d: Vec3) -> Transform {
        Transform {
            m: Mat4::from_translation(d),
            m_inv: Mat4::from_translation(-d),
        }
    }

    pub fn scale(s: Vec3) -> Transform {
        Transform {
            m: Mat4::from_scale(s),
            m_inv: Mat4::from_scale(Vec3::ONE / s),
        }
    }

    /// Rotation by `theta_deg` degrees about `axis` (pbrt-v4 `Rotate`).
    pub fn rotate(theta_deg: f32, axis: Vec3) -> Transform {
        let a = axis.normalize();
        let (s, c) = theta_deg.to_radians().sin_cos();
        // pbrt-v4 transform.h Rotate(sinTheta, cosTheta, axis), written row-major.
        let r = [
            [
                a.x * a.x + (1.0 - a.x * a.x) * c,
                a.x * a.y * (1.0 - c) - a.z * s,
                a.x * a.z * (1.0 - c) + a.y * s,
                0.0,
            ],
            [
                a.x * a.y * (1.0 - c) + a.z * s,
                a.y * a.y + (1.0 - a.y * a.y) * c,
                a.y * a.z * (1.0 - c) - a.x * s,
                0.0,
            ],
            [
                a.x * a.z * (1.0 - c) - a.y * s,
                a.y * a.z * (1.0 - c) + a.x * s,
                a.z * a.z + (1.0 - a.z * a.z) * c,
                0.0,
            ],
            [0.0, 0.0, 0.0, 1.0],
        ];
        let m = Mat4::from_cols_array_2d(&r).transpose();
        Transform {
            m,
            m_inv: m.transpose(),
        }
    }

    /// pbrt-v4 `LookAt`: the camera-from-world transform of a camera at `pos` looking at
    /// `look` with `up` roughly up. Camera space is left-handed: +x right, +y up, +z forward.
    /// `None` when `up` and the viewing direction are parallel.
    pub fn look_at(pos: Vec3, look: Vec3, up: Vec3) -> Option<Transform> {
        let dir = (look - pos).normalize();
        let upn = up.normalize();
        if !dir.is_finite() || !upn.is_finite() || upn.cross(dir).length() == 0.0 {
            return None;
        }
        let right = upn.cross(dir).normalize();
        let new_up = dir.cross(right);
        let world_from_camera = Mat4::from_cols(
            Vec4::new(right.x, right.y, right.z, 0.0),
            Vec4::new(new_up.x, new_up.y, new_up.z, 0.0),
            Vec4::new(dir.x, dir.y, dir.z, 0.0),
            Vec4::new(pos.x, pos.y, pos.z, 1.0),
        );
        let camera_from_world = world_from_camera.inverse();
        Some(Transform {
            m: camera_from_world,
            m_inv: world_from_camera,
        })
    }

    /// pbrt-v4 `Perspective(fov, n, f)`: camera space to screen space.
    pub fn perspective(fov_deg: f32, n: f32, f: f32) -> Transform {
        let persp = Mat4::from_cols_array_2d(&[
            [1.0, 0.0, 0.0, 0.0],
            [0.0, 1.0, 0.0, 0.0],
            [0.0, 0.0, f / (f - n), 1.0],
            [0.0, 0.0, -f * n / (f - n), 0.0],
        ]);
        let inv_tan = 1.0 / (fov_deg.to_radians() / 2.0).tan();
        Transform::scale(Vec3::new(inv_tan, inv_tan, 1.0)) * Transform::from_matrix(persp).unwrap()
    }

    #[inline]
    pub fn inverse(&self) -> Transform {
        Transform {
            m: self.m_inv,
            m_inv: self.m,
        }
    }

    pub fn is_identity(&self) -> bool {
        self.m == Mat4::IDENTITY
    }

    /// Whether the transform flips handedness (negative determinant of the 3×3 part).
    pub fn swaps_handedness(&self) -> bool {
        glam::Mat3::from_mat4(self.m).determinant() < 0.0
    }

    #[inline]
    pub fn point(&self, p: Vec3) -> Vec3 {
        let r = self.m * p.extend(1.0);
        if r.w == 1.0 {
            r.truncate()
        } else {
            r.truncate() / r.w
        }
    }

    #[inline]
    pub fn vector(&self, v: Vec3) -> Vec3 {
        self.m.transform_vector3(v)
    }

    /// Normals transform by the inverse transpose.
    #[inline]
    pub fn normal(&self, n: Vec3) -> Vec3 {
        self.m_inv.transpose().transform_vector3(n)
    }

    /// Transforms a point with a per-component absolute error bound, returning the new point
    /// and its error bound (pbrt-v4 §6.8.6, `Transform::operator()(Point3fi)`).
    pub fn point_with_error(&self, p: Vec3, err: Vec3) -> (Vec3, Vec3) {
        let m = self.m;
        let rows = [m.row(0), m.row(1), m.row(2)];
        let pt = self.point(p);
        let mut e = [0.0f32; 3];
        for (i, row) in rows.iter().enumerate() {
            let rounding =
                (row.x * p.x).abs() + (row.y * p.y).abs() + (row.z * p.z).abs() + row.w.abs();
            let carried = row.x.abs() * err.x + row.y.abs() * err.y + row.z.abs() * err.z;
            e[i] = gamma(3) * rounding + (gamma(3) + 1.0) * carried;
        }
        (pt, Vec3::from_array(e))
    }
}

impl std::ops::Mul for Transform {
    type Output = Transform;
    fn mul(self, o: Transform) -> Transform {
        Transform {
            m: self.m * o.m,
            m_inv: o.m_inv * self.m_inv,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: Vec3, b: Vec3) -> bool {
        (a - b).length() < 1e-5
    }

    #[test]
    fn rotate_is_right_handed_about_axis_like_pbrt() {
        // pbrt-v4: Rotate(90, z) maps +x to +y.
        let r = Transform::rotate(90.0, Vec3::Z);
        assert!(close(r.vector(Vec3::X), Vec3::Y));
        assert!(close(r.inverse().vector(Vec3::Y), Vec3::X));
    }

    #[test]
    fn look_at_maps_target_onto_plus_z_and_up_onto_plus_y() {
        let t = Transform::look_at(
            Vec3::new(0.0, 1.6, -8.0),
            Vec3::new(0.0, 0.65, 0.0),
            Vec3::Y,
        )
        .unwrap();
        let c = t.point(Vec3::new(0.0, 0.65, 0.0));
        assert!(c.x.abs() < 1e-5 && c.y.abs() < 1e-5 && c.z > 0.0);
        // World +x is on the camera's right for a camera looking down +z (left-handed).
        assert!(t.vector(Vec3::X).x > 0.99);
        assert!(t.look_at_is_none_for_parallel_up());
    }

    impl Transform {
        fn look_at_is_none_for_parallel_up(&self) -> bool {
            Transform::look_at(Vec3::ZERO, Vec3::Y, Vec3::Y).is_none()
        }
    }

    #[test]
    fn normals_stay_perpendicular_under_nonuniform_scale() {
        let s = Transform::scale(Vec3::new(2.0, 1.0, 0.5));
        let tangent = Vec3::new(1.0, 1.0, 0.0);
        let n = Vec3::new(1.0, -1.0, 0.0);
        assert!(s.normal(n).dot(s.vector(tangent)).abs() < 1e-6);
    }

    #[test]
    fn singular_matrix_is_rejected() {
        assert!(Transform::from_matrix(Mat4::ZERO).is_none());
    }
}
