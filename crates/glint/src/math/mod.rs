//! Vectors (glam re-exported), colours, frames, transforms and sampling warps.

pub mod chi2;
pub mod distrib;
pub mod erf;
pub(crate) mod f64_lanes;
pub mod frame;
pub mod lanes;
pub mod rgb;
pub mod rng;
pub mod sampling;
pub mod transform;
pub mod trig;

pub use frame::Frame;
pub use glam::{Mat4, Vec2, Vec3, Vec3A, Vec4};
pub use rgb::Rgb;
pub use rng::XorShift64Star;
pub use transform::Transform;

pub const PI: f32 = std::f32::consts::PI;
pub const INV_PI: f32 = std::f32::consts::FRAC_1_PI;
pub const INV_2PI: f32 = 0.5 * std::f32::consts::FRAC_1_PI;
pub const INV_4PI: f32 = 0.25 * std::f32::consts::FRAC_1_PI;

/// The largest f32 below 1: what a sample in [0, 1) is clamped to.
pub const ONE_MINUS_EPSILON: f32 = 1.0 - f32::EPSILON / 2.0;

/// γ(n) = nε/(1 − nε), the bound on relative rounding error after n operations
/// (pbrt-v4, §6.8.1; ε is half an ulp of 1).
#[inline]
pub fn gamma(n: i32) -> f32 {
    let e = f32::EPSILON * 0.5;
    (n as f32 * e) / (1.0 - n as f32 * e)
}

#[inline]
pub fn lerp(t: f32, a: f32, b: f32) -> f32 {
    (1.0 - t) * a + t * b
}

#[inline]
pub fn safe_sqrt(x: f32) -> f32 {
    x.max(0.0).sqrt()
}

/// The next representable f32 above `v` (pbrt-v4 `NextFloatUp`).
#[inline]
pub fn next_float_up(v: f32) -> f32 {
    if v.is_infinite() && v > 0.0 {
        return v;
    }
    let v = if v == -0.0 { 0.0 } else { v };
    let bits = v.to_bits();
    let bits = if v >= 0.0 { bits + 1 } else { bits - 1 };
    f32::from_bits(bits)
}

/// The next representable f32 below `v` (pbrt-v4 `NextFloatDown`).
#[inline]
pub fn next_float_down(v: f32) -> f32 {
    if v.is_infinite() && v < 0.0 {
        return v;
    }
    let v = if v == 0.0 { -0.0 } else { v };
    let bits = v.to_bits();
    let bits = if v > 0.0 { bits - 1 } else { bits + 1 };
    f32::from_bits(bits)
}

/// Any vector perpendicular-ish helper: the largest component index.
#[inline]
pub fn max_dimension(v: Vec3) -> usize {
    if v.x > v.y {
        if v.x > v.z {
            0
        } else {
            2
        }
    } else if v.y > v.z {
        1
    } else {
        2
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn next_float_moves_one_ulp() {
        for v in [0.0f32, -0.0, 1.0, -1.0, 1e-30, -3.5e7] {
            let up = next_float_up(v);
            let down = next_float_down(v);
            assert!(up > v && down < v, "{v}: {down} {up}");
            assert_eq!(next_float_down(up), if v == -0.0 { 0.0 } else { v });
        }
    }
}
