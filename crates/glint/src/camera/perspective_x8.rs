//! Eight pinhole camera rays at once: [`PerspectiveCamera::generate_ray`] without a lens,
//! for eight film samples in the f32 lanes of AVX registers.
//!
//! Each lane performs exactly the IEEE operations of the scalar code in the same order
//! (glam's `Mat4` products and `Vec3::normalize` are plain f32 arithmetic, component by
//! component, and Rust contracts nothing into fused multiply–adds), so every ray is
//! bit-identical to the scalar one (tested). What eight lanes share is a ray's chain of
//! dependent long latencies: the raster-to-camera division by w, and two normalisations,
//! each a square root followed by a division. The wavefront path loop starts its paths'
//! camera rays this way where the camera is a pinhole ([`takes`]).

use super::{Camera, CameraSample, PerspectiveCamera};
use crate::geometry::Ray;
use crate::math::lerp;
use glam::Vec3;

/// Lanes per call.
pub const LANES: usize = 8;

/// The camera that [`rays8`] can take: a perspective camera without a lens (the scalar
/// code's thin-lens branch is taken where `lens_radius > 0`), on a CPU with AVX.
pub fn takes(camera: &Camera) -> Option<&PerspectiveCamera> {
    match camera {
        Camera::Perspective(c) if !thin_lens(c) && crate::math::lanes::avx_available() => Some(c),
        _ => None,
    }
}

/// Whether `generate_ray` takes its thin-lens branch for `c`.
fn thin_lens(c: &PerspectiveCamera) -> bool {
    c.proj.lens_radius > 0.0
}

/// [`PerspectiveCamera::generate_ray`] for the eight samples `s`, handing lane k's ray to
/// `put(k, ray)` for the first `n` lanes.
///
/// # Safety
/// The CPU must support AVX, and `c` must be a camera that [`takes`] accepts.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
#[inline]
pub unsafe fn rays8(
    c: &PerspectiveCamera,
    s: &[CameraSample; LANES],
    n: usize,
    mut put: impl FnMut(usize, Ray),
) {
    use crate::math::lanes::f32x8::*;
    use crate::math::lanes::gather8;
    debug_assert!(!thin_lens(c));
    let (zero, one) = (splat(0.0), splat(1.0));
    let m = &c.proj.camera_from_raster.m;
    let (px, py) = (gather8!(|k| s[k].p_film.x), gather8!(|k| s[k].p_film.y));
    // Transform::point of (x, y, 0): glam's Mat4 · Vec4, column by column in its order,
    // then the division by w unless w is 1.
    let row = |c: usize| {
        let r = mul(splat(m.x_axis[c]), px);
        let r = add(r, mul(splat(m.y_axis[c]), py));
        let r = add(r, mul(splat(m.z_axis[c]), zero));
        add(r, mul(splat(m.w_axis[c]), one))
    };
    let (x, y, z, w) = (row(0), row(1), row(2), row(3));
    let w_is_one = eq(w, one);
    let p = [x, y, z].map(|v| select(w_is_one, v, div(v, w)));
    // Vec3::normalize: a · (1 / sqrt(a·a)).
    let normalize = |a: V3| scale(div(one, sqrt(dot(a, a))), a);
    let d = normalize(p);
    // Transform::vector (glam's transform_vector3: x, then y, then z added on).
    let wm = &c.proj.world_from_camera.m;
    let world = |c: usize| {
        let r = mul(splat(wm.x_axis[c]), d[0]);
        let r = add(mul(splat(wm.y_axis[c]), d[1]), r);
        add(mul(splat(wm.z_axis[c]), d[2]), r)
    };
    let d = normalize([world(0), world(1), world(2)]).map(|v| store(v));
    let o = c.proj.world_from_camera.point(Vec3::ZERO);
    for (k, s) in s.iter().enumerate().take(n) {
        put(
            k,
            Ray {
                o,
                d: Vec3::new(d[0][k], d[1][k], d[2][k]),
                time: lerp(s.time, c.proj.shutter_open, c.proj.shutter_close),
            },
        );
    }
}

#[cfg(all(test, target_arch = "x86_64"))]
mod tests {
    use super::*;
    use crate::desc::{CameraDesc, CameraKind};
    use crate::math::{Transform, XorShift64Star};
    use glam::Vec2;

    /// Every lane's ray is the scalar `generate_ray`'s, bit for bit, for random cameras
    /// (positions, targets, up vectors, fields of view, resolutions, screen windows,
    /// shutters) and film samples inside and outside the film, including its corners.
    #[test]
    fn eight_lane_camera_rays_are_the_scalar_ones_bit_for_bit() {
        if !crate::math::lanes::avx_available() {
            eprintln!("no AVX: the lanes are not used on this CPU");
            return;
        }
        let mut rng = XorShift64Star(5);
        let mut checked = 0;
        for case in 0..2_000 {
            let eye = 10.0 * rng.next_unit_vector() * rng.next_f32();
            let look = eye + rng.next_unit_vector();
            let Some(camera_from_world) = Transform::look_at(eye, look, rng.next_unit_vector())
            else {
                continue;
            };
            let res = (
                1 + (rng.next_f32() * 2000.0) as u32,
                1 + (rng.next_f32() * 2000.0) as u32,
            );
            let d = CameraDesc {
                camera_from_world,
                kind: CameraKind::Perspective {
                    fov: 1.0 + 170.0 * rng.next_f32(),
                },
                screen_window: (case % 5 == 0).then(|| {
                    let a = 0.1 + rng.next_f32();
                    [-a, 2.0 * a, -0.5, 1.5 * rng.next_f32() + 0.1]
                }),
                shutter_open: rng.next_f32(),
                shutter_close: 1.0 + rng.next_f32(),
                ..Default::default()
            };
            let camera = Camera::from_desc(&d, res);
            let c = takes(&camera).expect("a pinhole perspective camera");
            let (w, h) = (res.0 as f32, res.1 as f32);
            let samples: [CameraSample; LANES] = std::array::from_fn(|k| CameraSample {
                p_film: match k {
                    0 => Vec2::ZERO,
                    1 => Vec2::new(w, h),
                    2 => Vec2::new(-3.0 * w, 4.0 * h) * rng.next_f32(),
                    _ => Vec2::new(w * rng.next_f32(), h * rng.next_f32()),
                },
                p_lens: Vec2::new(rng.next_f32(), rng.next_f32()),
                time: rng.next_f32(),
            });
            let n = 1 + case % LANES;
            let mut got = vec![None; LANES];
            // SAFETY: AVX is available (checked above), and `takes` accepted the camera.
            unsafe { rays8(c, &samples, n, |k, r| got[k] = Some(r)) };
            for (k, s) in samples.iter().enumerate() {
                let want = (k < n).then(|| camera.generate_ray(s));
                assert_eq!(
                    format!("{:?}", got[k]),
                    format!("{want:?}"),
                    "case {case} lane {k}"
                );
                checked += (k < n) as usize;
            }
        }
        assert!(checked > 8_000, "{checked} rays compared");
    }

    /// A camera with a lens is left to the scalar code, and so are the other kinds.
    #[test]
    fn thin_lens_and_other_cameras_are_not_taken() {
        let lens = CameraDesc {
            kind: CameraKind::Perspective { fov: 40.0 },
            lens_radius: 0.1,
            focal_distance: 5.0,
            ..Default::default()
        };
        assert!(takes(&Camera::from_desc(&lens, (64, 64))).is_none());
        let ortho = CameraDesc {
            kind: CameraKind::Orthographic,
            ..Default::default()
        };
        assert!(takes(&Camera::from_desc(&ortho, (64, 64))).is_none());
    }
}
