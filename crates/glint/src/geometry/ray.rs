//! Rays `o + t·d` and pbrt-v4's robust origin offset for secondary rays.

use crate::math::{next_float_down, next_float_up};
use glam::Vec3;

#[derive(Clone, Copy, Debug)]
pub struct Ray {
    pub o: Vec3,
    /// Not necessarily normalised; `t` is measured in units of `|d|`.
    pub d: Vec3,
    pub time: f32,
}

impl Ray {
    #[inline]
    pub fn new(o: Vec3, d: Vec3) -> Ray {
        Ray { o, d, time: 0.0 }
    }
    #[inline]
    pub fn at(&self, t: f32) -> Vec3 {
        self.o + self.d * t
    }
}

/// Offsets `p` (with absolute error bound `p_err`) along the geometric normal `n` to the side
/// `w` points to, far enough that a ray leaving it cannot re-hit the surface it starts on,
/// then rounds away from `p` (pbrt-v4 §6.8.6, `OffsetRayOrigin`). This replaces a fixed
/// epsilon: the offset scales with the floating-point error of the hit point itself.
#[inline]
pub fn offset_ray_origin(p: Vec3, p_err: Vec3, n: Vec3, w: Vec3) -> Vec3 {
    let d = n.abs().dot(p_err);
    let mut offset = d * n;
    if w.dot(n) < 0.0 {
        offset = -offset;
    }
    let mut po = p + offset;
    for i in 0..3 {
        if offset[i] > 0.0 {
            po[i] = next_float_up(po[i]);
        } else if offset[i] < 0.0 {
            po[i] = next_float_down(po[i]);
        }
    }
    po
}
