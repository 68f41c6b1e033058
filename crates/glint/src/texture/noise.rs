//! Perlin's improved noise and its sums (pbrt-v4 util/noise.cpp; Perlin 2002, "Improving
//! Noise"): `noise` in [−1, 1], `fbm` (fractional Brownian motion) and `turbulence`, both
//! band-limited by the screen-space footprint (pbrt-v4 eq. 10.31 for the octave count).

use glam::Vec3;

const PERM_SIZE: usize = 256;

/// Ken Perlin's permutation table, repeated once so lookups need no wrap.
static PERM: [u8; 2 * PERM_SIZE] = {
    const P: [u8; PERM_SIZE] = [
        151, 160, 137, 91, 90, 15, 131, 13, 201, 95, 96, 53, 194, 233, 7, 225, 140, 36, 103, 30,
        69, 142, 8, 99, 37, 240, 21, 10, 23, 190, 6, 148, 247, 120, 234, 75, 0, 26, 197, 62, 94,
        252, 219, 203, 117, 35, 11, 32, 57, 177, 33, 88, 237, 149, 56, 87, 174, 20, 125, 136, 171,
        168, 68, 175, 74, 165, 71, 134, 139, 48, 27, 166, 77, 146, 158, 231, 83, 111, 229, 122, 60,
        211, 133, 230, 220, 105, 92, 41, 55, 46, 245, 40, 244, 102, 143, 54, 65, 25, 63, 161, 1,
        216, 80, 73, 209, 76, 132, 187, 208, 89, 18, 169, 200, 196, 135, 130, 116, 188, 159, 86,
        164, 100, 109, 198, 173, 186, 3, 64, 52, 217, 226, 250, 124, 123, 5, 202, 38, 147, 118,
        126, 255, 82, 85, 212, 207, 206, 59, 227, 47, 16, 58, 17, 182, 189, 28, 42, 223, 183, 170,
        213, 119, 248, 152, 2, 44, 154, 163, 70, 221, 153, 101, 155, 167, 43, 172, 9, 129, 22, 39,
        253, 19, 98, 108, 110, 79, 113, 224, 232, 178, 185, 112, 104, 218, 246, 97, 228, 251, 34,
        242, 193, 238, 210, 144, 12, 191, 179, 162, 241, 81, 51, 145, 235, 249, 14, 239, 107, 49,
        192, 214, 31, 181, 199, 106, 157, 184, 84, 204, 176, 115, 121, 50, 45, 127, 4, 150, 254,
        138, 236, 205, 93, 222, 114, 67, 29, 24, 72, 243, 141, 128, 195, 78, 66, 215, 61, 156, 180,
    ];
    let mut out = [0u8; 2 * PERM_SIZE];
    let mut i = 0;
    while i < 2 * PERM_SIZE {
        out[i] = P[i % PERM_SIZE];
        i += 1;
    }
    out
};

#[inline]
fn perm(i: usize) -> usize {
    PERM[i] as usize
}

#[inline]
fn grad(x: usize, y: usize, z: usize, dx: f32, dy: f32, dz: f32) -> f32 {
    let h = perm(perm(perm(x) + y) + z) & 15;
    let u = if h < 8 || h == 12 || h == 13 { dx } else { dy };
    let v = if h < 4 || h == 12 || h == 13 { dy } else { dz };
    (if h & 1 != 0 { -u } else { u }) + (if h & 2 != 0 { -v } else { v })
}

/// Perlin's quintic fade 6t⁵ − 15t⁴ + 10t³.
#[inline]
fn weight(t: f32) -> f32 {
    t * t * t * (t * (t * 6.0 - 15.0) + 10.0)
}

#[inline]
fn lerp(t: f32, a: f32, b: f32) -> f32 {
    (1.0 - t) * a + t * b
}

/// Improved Perlin noise at (x, y, z); zero at every integer lattice point.
pub fn noise(x: f32, y: f32, z: f32) -> f32 {
    // Keep the cell index representable (pbrt-v4 takes the coordinates mod 2^30).
    let m = (1u32 << 30) as f32;
    let (x, y, z) = (x % m, y % m, z % m);
    if !(x.is_finite() && y.is_finite() && z.is_finite()) {
        return 0.0;
    }
    let (fx, fy, fz) = (x.floor(), y.floor(), z.floor());
    let (dx, dy, dz) = (x - fx, y - fy, z - fz);
    let ix = (fx as i32 as usize) & (PERM_SIZE - 1);
    let iy = (fy as i32 as usize) & (PERM_SIZE - 1);
    let iz = (fz as i32 as usize) & (PERM_SIZE - 1);
    let w000 = grad(ix, iy, iz, dx, dy, dz);
    let w100 = grad(ix + 1, iy, iz, dx - 1.0, dy, dz);
    let w010 = grad(ix, iy + 1, iz, dx, dy - 1.0, dz);
    let w110 = grad(ix + 1, iy + 1, iz, dx - 1.0, dy - 1.0, dz);
    let w001 = grad(ix, iy, iz + 1, dx, dy, dz - 1.0);
    let w101 = grad(ix + 1, iy, iz + 1, dx - 1.0, dy, dz - 1.0);
    let w011 = grad(ix, iy + 1, iz + 1, dx, dy - 1.0, dz - 1.0);
    let w111 = grad(ix + 1, iy + 1, iz + 1, dx - 1.0, dy - 1.0, dz - 1.0);
    let (wx, wy, wz) = (weight(dx), weight(dy), weight(dz));
    let x00 = lerp(wx, w000, w100);
    let x10 = lerp(wx, w010, w110);
    let x01 = lerp(wx, w001, w101);
    let x11 = lerp(wx, w011, w111);
    let y0 = lerp(wy, x00, x10);
    let y1 = lerp(wy, x01, x11);
    lerp(wz, y0, y1)
}

#[inline]
pub fn noise3(p: Vec3) -> f32 {
    noise(p.x, p.y, p.z)
}

/// pbrt-v4 `SmoothStep(x, a, b)`.
#[inline]
pub fn smooth_step(x: f32, a: f32, b: f32) -> f32 {
    if a == b {
        return if x < a { 0.0 } else { 1.0 };
    }
    let t = ((x - a) / (b - a)).clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

/// Number of octaves the footprint allows: n = clamp(−1 − log₂(len²)/2, 0, max).
#[inline]
fn octaves(dpdx: Vec3, dpdy: Vec3, max_octaves: i32) -> f32 {
    let len2 = dpdx.length_squared().max(dpdy.length_squared());
    let n = -1.0 - len2.log2() / 2.0;
    if n.is_nan() {
        return 0.0;
    }
    n.clamp(0.0, max_octaves.max(0) as f32)
}

/// Fractional Brownian motion: Σ ωⁱ noise(1.99ⁱ p), the last octave faded in.
pub fn fbm(p: Vec3, dpdx: Vec3, dpdy: Vec3, omega: f32, max_octaves: i32) -> f32 {
    let n = octaves(dpdx, dpdy, max_octaves);
    let n_int = n.floor() as i32;
    let (mut sum, mut lambda, mut o) = (0.0f32, 1.0f32, 1.0f32);
    for _ in 0..n_int {
        sum += o * noise3(lambda * p);
        lambda *= 1.99;
        o *= omega;
    }
    let partial = n - n_int as f32;
    sum + o * smooth_step(partial, 0.3, 0.7) * noise3(lambda * p)
}

/// Turbulence: Σ ωⁱ |noise(1.99ⁱ p)|, octaves beyond the footprint replaced by their mean
/// (0.2 each).
pub fn turbulence(p: Vec3, dpdx: Vec3, dpdy: Vec3, omega: f32, max_octaves: i32) -> f32 {
    let n = octaves(dpdx, dpdy, max_octaves);
    let n_int = n.floor() as i32;
    let (mut sum, mut lambda, mut o) = (0.0f32, 1.0f32, 1.0f32);
    for _ in 0..n_int {
        sum += o * noise3(lambda * p).abs();
        lambda *= 1.99;
        o *= omega;
    }
    let partial = n - n_int as f32;
    sum += o * lerp(
        smooth_step(partial, 0.3, 0.7),
        0.2,
        noise3(lambda * p).abs(),
    );
    for _ in n_int..max_octaves {
        sum += o * 0.2;
        o *= omega;
    }
    sum
}
