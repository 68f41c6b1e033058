//! pbrt-v4's `PaddedSobolSampler`: each pixel and each 1-D or 2-D request gets its own
//! randomly permuted and randomly scrambled copy of the first `spp` points of the 2-D
//! Sobol' (0,2)-sequence, keyed by a hash of (pixel, dimension, seed). "Padding" the
//! dimensions this way keeps every 2-D projection well stratified at any depth.
//! Randomization: "fastowen" (default), "owen", "permutedigits", "none".
//!
//! Sample indices ≥ spp (more passes than planned) continue into the next block of the
//! Sobol' sequence, so 2·spp samples form a net of twice the size.

use super::lowdiscrepancy::{mix_bits, seed_i32, sext, sobol_sample, RandomizeStrategy, Scrambler};
use super::stratified::{div_rem, permutation_element};
use glam::{IVec2, Vec2};

#[derive(Clone, Debug)]
pub struct PaddedSobolSampler {
    pub spp: u32,
    pub seed: u64,
    pub randomize: RandomizeStrategy,
    pixel: IVec2,
    index: u32,
    dim: u32,
}

impl PaddedSobolSampler {
    pub fn new(spp: u32, randomize: RandomizeStrategy, seed: u64) -> Self {
        PaddedSobolSampler {
            spp: spp.max(1),
            seed,
            randomize,
            pixel: IVec2::ZERO,
            index: 0,
            dim: 0,
        }
    }

    #[inline]
    pub fn start_pixel_sample(&mut self, p: IVec2, index: u32, dim: u32) {
        self.pixel = p;
        self.index = index;
        self.dim = dim;
    }

    /// pbrt-v4's per-(pixel, dimension) hash and the permuted sample index.
    #[inline]
    fn hash_and_index(&self) -> (u64, u64) {
        let hash = mix_bits(
            (sext(self.pixel.x) << 48)
                ^ (sext(self.pixel.y) << 32)
                ^ ((self.dim as u64) << 16)
                ^ sext(seed_i32(self.seed)),
        );
        let (round, i) = div_rem(self.index, self.spp);
        let i = permutation_element(i, self.spp, hash as u32);
        (hash, round as u64 * self.spp as u64 + i as u64)
    }

    #[inline]
    pub fn get_1d(&mut self) -> f32 {
        let (hash, index) = self.hash_and_index();
        self.dim += 1;
        self.sample_dimension(0, index, (hash >> 32) as u32)
    }

    #[inline]
    pub fn get_2d(&mut self) -> Vec2 {
        let (hash, index) = self.hash_and_index();
        self.dim += 2;
        Vec2::new(
            self.sample_dimension(0, index, hash as u32),
            self.sample_dimension(1, index, (hash >> 32) as u32),
        )
    }

    #[inline]
    fn sample_dimension(&self, dimension: usize, a: u64, hash: u32) -> f32 {
        sobol_sample(a, dimension, Scrambler::new(self.randomize, hash))
    }
}
