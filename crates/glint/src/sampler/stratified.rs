//! Jittered stratified samples (pbrt-v4 `StratifiedSampler`): each dimension's strata are
//! visited in a per-(pixel, dimension) pseudo-random permutation of the sample index.

use super::hash::{hash4, mix64, pixel_key, to_unit_f32};
use crate::math::ONE_MINUS_EPSILON;
use glam::{IVec2, Vec2};

#[derive(Clone, Debug)]
pub struct StratifiedSampler {
    pub x_samples: u32,
    pub y_samples: u32,
    pub jitter: bool,
    pub seed: u64,
    pixel: u64,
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
    (i.wrapping_add(p)) % l
}

impl StratifiedSampler {
    pub fn new(x_samples: u32, y_samples: u32, jitter: bool, seed: u64) -> Self {
        StratifiedSampler {
            x_samples,
            y_samples,
            jitter,
            seed,
            pixel: 0,
            index: 0,
            dim: 0,
        }
    }

    fn spp(&self) -> u32 {
        self.x_samples * self.y_samples
    }

    #[inline]
    pub fn start_pixel_sample(&mut self, p: IVec2, index: u32, dim: u32) {
        self.pixel = pixel_key(p.x, p.y);
        self.index = index;
        self.dim = dim;
    }

    fn stratum_and_jitter(&mut self, n: usize) -> (u32, [f32; 2]) {
        let d = self.dim as u64;
        let h = hash4(self.pixel, d, self.seed, 0x5354_5241);
        let spp = self.spp();
        // Sample indices past one full set of strata wrap around onto a fresh permutation.
        let round = self.index / spp;
        let perm_seed = mix64(h ^ round as u64) as u32;
        let stratum = permutation_element(self.index % spp, spp, perm_seed);
        let mut j = [0.5f32; 2];
        if self.jitter {
            for (k, jk) in j.iter_mut().enumerate().take(n) {
                *jk = to_unit_f32(hash4(
                    self.pixel,
                    self.index as u64,
                    d,
                    self.seed ^ (0x4a49_5454 + k as u64),
                ));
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
        let x = stratum % self.x_samples;
        let y = stratum / self.x_samples;
        Vec2::new(
            ((x as f32 + j[0]) / self.x_samples as f32).min(ONE_MINUS_EPSILON),
            ((y as f32 + j[1]) / self.y_samples as f32).min(ONE_MINUS_EPSILON),
        )
    }
}
