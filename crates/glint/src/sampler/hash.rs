//! Hashing used to derive independent random streams from (seed, pixel, index, dimension).

/// A 64-bit finaliser with good avalanche (splitmix64's, Steele et al. 2014).
#[inline]
pub fn mix64(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58476d1ce4e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d049bb133111eb);
    z ^ (z >> 31)
}

/// splitmix64's stream increment (the golden ratio in 64 bits).
const SPLITMIX_STEP: u64 = 0x9e37_79b9_7f4a_7c15;

/// splitmix64's output at step `n` (n ≥ 1) of the stream starting at `base` (Steele et al.
/// 2014): one 64-bit mix per value, a pure function of (base, n).
#[inline]
pub fn stream(base: u64, n: u64) -> u64 {
    mix64(base.wrapping_add(n.wrapping_mul(SPLITMIX_STEP)))
}

/// Hash of a few integers, order-sensitive.
#[inline]
pub fn hash4(a: u64, b: u64, c: u64, d: u64) -> u64 {
    let mut h = mix64(a.wrapping_add(0x9e3779b97f4a7c15));
    h = mix64(h ^ b.wrapping_mul(0x9e3779b97f4a7c15));
    h = mix64(h ^ c.wrapping_mul(0xc2b2ae3d27d4eb4f));
    mix64(h ^ d.wrapping_mul(0x165667b19e3779f9))
}

/// Maps 64 random bits to a float in [0, 1) (24 bits of mantissa).
#[inline]
pub fn to_unit_f32(bits: u64) -> f32 {
    (bits >> 40) as f32 * (1.0 / (1u64 << 24) as f32)
}

#[inline]
pub fn pixel_key(x: i32, y: i32) -> u64 {
    ((x as u32 as u64) << 32) | (y as u32 as u64)
}
