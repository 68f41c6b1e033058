//! Jittered stratified samples (pbrt-v4 `StratifiedSampler`): each dimension's strata are
//! visited in a per-(pixel, dimension) pseudo-random permutation of the sample index.
//!
//! The random bits come from two streams hashed once per pixel sample: one of the pixel
//! (the permutations, shared by the pixel's samples) and one of the pixel sample (the
//! jitter); dimension d takes splitmix64's output at its own step of each (Steele et al.
//! 2014), one 64-bit mix per value as in the independent sampler.

use super::hash::{hash4, mix64, pixel_key, stream, to_unit_f32};
use crate::math::ONE_MINUS_EPSILON;
use glam::{IVec2, Vec2};

#[derive(Clone, Debug)]
pub struct StratifiedSampler {
    pub x_samples: u32,
    pub y_samples: u32,
    pub jitter: bool,
    pub seed: u64,
    /// Hash of (seed, pixel): the start of the pixel's permutation stream.
    pixel_base: u64,
    /// Hash of (seed, pixel, sample index): the start of this sample's jitter stream.
    sample_base: u64,
    index: u32,
    dim: u32,
}

/// A random permutation of [0, n) evaluated at `i` without storing it (Kensler 2013,
/// "Correlated Multi-Jittered Sampling", §3, as pbrt-v4's `PermutationElement`).
pub fn permutation_element(mut i: u32, l: u32, p: u32) -> u32 {
    let mut w = l.wrapping_sub(1);
    w |= w >> 1;
    w |= w >> 2;
    w |= w >> 4;
    w |= w >> 8;
    w |= w >> 16;
    loop {
        i ^= p;
        i = i.wrapping_mul(0xe170893d);
        i ^= p >> 16;
        i ^= (i & w) >> 4;
        i ^= p >> 8;
        i = i.wrapping_mul(0x0929eb3f);
        i ^= p >> 23;
        i ^= (i & w) >> 1;
        i = i.wrapping_mul(1 | p >> 27);
        i = i.wrapping_mul(0x6935fa69);
        i ^= (i & w) >> 11;
        i = i.wrapping_mul(0x74dcb303);
        i ^= (i & w) >> 2;
        i = i.wrapping_mul(0x9e501cc3);
        i ^= (i & w) >> 2;
        i = i.wrapping_mul(0xc860a3df);
        i &= w;
        i ^= i >> 5;
        if i < l {
            break;
        }
    }
    div_rem(i.wrapping_add(p), l).1
}

/// `(a / l, a % l)`, by a shift and a mask when `l` is a power of two: sample counts
/// usually are, and a 32-bit division costs about 26 cycles where the mask costs one (the
/// compiler cannot know `l`).
#[inline(always)]
pub(crate) fn div_rem(a: u32, l: u32) -> (u32, u32) {
    if l.is_power_of_two() {
        (a >> l.trailing_zeros(), a & (l - 1))
    } else {
        (a / l, a % l)
    }
}

impl StratifiedSampler {
    pub fn new(x_samples: u32, y_samples: u32, jitter: bool, seed: u64) -> Self {
        StratifiedSampler {
            x_samples,
            y_samples,
            jitter,
            seed,
            pixel_base: 0,
            sample_base: 0,
            index: 0,
            dim: 0,
        }
    }

    fn spp(&self) -> u32 {
        self.x_samples * self.y_samples
    }

    #[inline]
    pub fn start_pixel_sample(&mut self, p: IVec2, index: u32, dim: u32) {
        self.pixel_base = hash4(self.seed, pixel_key(p.x, p.y), 0x5354_5241, 0);
        self.sample_base = hash4(self.pixel_base, index as u64, 0x4a49_5454, 1);
        self.index = index;
        self.dim = dim;
    }

    #[inline]
    fn stratum_and_jitter(&mut self, n: usize) -> (u32, [f32; 2]) {
        let d = self.dim as u64;
        let h = stream(self.pixel_base, d + 1);
        let spp = self.spp();
        // Sample indices past one full set of strata wrap around onto a fresh permutation.
        let (round, i) = div_rem(self.index, spp);
        let perm_seed = mix64(h ^ round as u64) as u32;
        let stratum = permutation_element(i, spp, perm_seed);
        let mut j = [0.5f32; 2];
        if self.jitter {
            for (k, jk) in j.iter_mut().enumerate().take(n) {
                // Steps 2d + k: dimensions advance by n ≤ 2, so no two values share one.
                *jk = to_unit_f32(stream(self.sample_base, 2 * d + k as u64 + 1));
            }
        }
        self.dim += n as u32;
        (stratum, j)
    }

    #[inline]
    pub fn get_1d(&mut self) -> f32 {
        let spp = self.spp();
        let (stratum, j) = self.stratum_and_jitter(1);
        ((stratum as f32 + j[0]) / spp as f32).min(ONE_MINUS_EPSILON)
    }

    #[inline]
    pub fn get_2d(&mut self) -> Vec2 {
        let (stratum, j) = self.stratum_and_jitter(2);
        let (y, x) = div_rem(stratum, self.x_samples);
        Vec2::new(
            ((x as f32 + j[0]) / self.x_samples as f32).min(ONE_MINUS_EPSILON),
            ((y as f32 + j[1]) / self.y_samples as f32).min(ONE_MINUS_EPSILON),
        )
    }
}
