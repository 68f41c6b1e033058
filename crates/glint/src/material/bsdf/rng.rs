//! A small PCG32 generator (O'Neill 2014; pbrt-v4 `RNG`) for the stochastic evaluation of
//! layered BSDFs, seeded from hashes of the directions so that f and pdf are pure
//! functions of their arguments.

use crate::math::ONE_MINUS_EPSILON;
use crate::sampler::hash::hash4;
use glam::{Vec2, Vec3};

const MULT: u64 = 0x5851_f42d_4c95_7f2d;

#[derive(Clone, Copy, Debug)]
pub struct Pcg32 {
    state: u64,
    inc: u64,
}

impl Pcg32 {
    /// pbrt-v4 `RNG(seqIndex, offset)`: stream `seq_index`, start offset `offset`.
    #[inline]
    pub fn new(seq_index: u64, offset: u64) -> Pcg32 {
        let mut r = Pcg32 {
            state: 0,
            inc: (seq_index << 1) | 1,
        };
        r.next_u32();
        r.state = r.state.wrapping_add(offset);
        r.next_u32();
        r
    }

    #[inline]
    pub fn next_u32(&mut self) -> u32 {
        let old = self.state;
        self.state = old.wrapping_mul(MULT).wrapping_add(self.inc);
        let xorshifted = (((old >> 18) ^ old) >> 27) as u32;
        let rot = (old >> 59) as u32;
        xorshifted.rotate_right(rot)
    }

    /// Uniform in [0, 1).
    #[inline]
    pub fn uniform(&mut self) -> f32 {
        (self.next_u32() as f32 * (1.0 / 4_294_967_296.0)).min(ONE_MINUS_EPSILON)
    }
}

/// pbrt-v4 `Hash(seed, w)`: a hash of a direction's bits (glint's splitmix-based `hash4`).
#[inline]
pub fn hash_dir(seed: u64, w: Vec3) -> u64 {
    hash4(
        seed,
        w.x.to_bits() as u64,
        w.y.to_bits() as u64,
        w.z.to_bits() as u64,
    )
}

/// pbrt-v4 `Hash(uc, u)`.
#[inline]
pub fn hash_samples(uc: f32, u: Vec2) -> u64 {
    hash4(
        0x5eed,
        uc.to_bits() as u64,
        u.x.to_bits() as u64,
        u.y.to_bits() as u64,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pcg32_matches_the_reference_stream() {
        // pcg32-global-demo's first outputs for seed 42, stream 54 (O'Neill's reference
        // implementation, whose seeding pbrt-v4 `SetSequence` reproduces).
        let mut r = Pcg32::new(54, 42);
        let want = [
            0xa15c02b7u32,
            0x7b47f409,
            0xba1d3330,
            0x83d2f293,
            0xbfa4784b,
            0xcbed606e,
        ];
        for w in want {
            assert_eq!(r.next_u32(), w);
        }
    }

    #[test]
    fn uniform_is_in_unit_interval_with_mean_half() {
        let mut r = Pcg32::new(1, 2);
        let n = 100_000;
        let mut s = 0.0f64;
        for _ in 0..n {
            let u = r.uniform();
            assert!((0.0..1.0).contains(&u));
            s += u as f64;
        }
        // Mean of n uniforms: sd = sqrt(1/12/n) ≈ 9.1e-4; 5 sd.
        assert!((s / n as f64 - 0.5).abs() < 5.0 * (1.0f64 / 12.0 / n as f64).sqrt());
    }
}
