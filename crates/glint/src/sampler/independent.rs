//! Independent uniform samples (pbrt-v4 `IndependentSampler`).

use super::hash::{hash4, pixel_key, stream, to_unit_f32};
use glam::{IVec2, Vec2};

#[derive(Clone, Debug)]
pub struct IndependentSampler {
    pub spp: u32,
    pub seed: u64,
    /// Hash of (seed, pixel, sample index): the start of this pixel sample's stream.
    base: u64,
    dim: u32,
}

impl IndependentSampler {
    pub fn new(spp: u32, seed: u64) -> Self {
        IndependentSampler {
            spp,
            seed,
            base: 0,
            dim: 0,
        }
    }

    #[inline]
    pub fn start_pixel_sample(&mut self, p: IVec2, index: u32, dim: u32) {
        self.base = hash4(self.seed, pixel_key(p.x, p.y), index as u64, 0x494e_4445);
        self.dim = dim;
    }

    /// Dimension d of the pixel sample is splitmix64's output at step d of a stream that
    /// starts at `base` (Steele et al. 2014): one 64-bit mix per dimension, not a hash of
    /// all four keys, and still a pure function of (seed, pixel, index, dimension).
    #[inline]
    pub fn get_1d(&mut self) -> f32 {
        let d = self.dim;
        self.dim += 1;
        to_unit_f32(stream(self.base, d as u64 + 1))
    }

    /// Both dimensions from one 64-bit mix: its top 24 bits and the 24 below them. Half the
    /// mixes of two `get_1d`s, and still a pure function of (seed, pixel, index, dimension):
    /// the pair's second dimension has no stream value of its own.
    #[inline]
    pub fn get_2d(&mut self) -> Vec2 {
        let d = self.dim;
        self.dim += 2;
        let bits = stream(self.base, d as u64 + 1);
        Vec2::new(to_unit_f32(bits), to_unit_f32(bits << 24))
    }
}
