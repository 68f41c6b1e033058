//! Independent uniform samples (pbrt-v4 `IndependentSampler`).

use super::hash::{hash4, pixel_key, to_unit_f32};
use glam::{IVec2, Vec2};

#[derive(Clone, Debug)]
pub struct IndependentSampler {
    pub spp: u32,
    pub seed: u64,
    pixel: u64,
    index: u32,
    dim: u32,
}

impl IndependentSampler {
    pub fn new(spp: u32, seed: u64) -> Self {
        IndependentSampler {
            spp,
            seed,
            pixel: 0,
            index: 0,
            dim: 0,
        }
    }

    #[inline]
    pub fn start_pixel_sample(&mut self, p: IVec2, index: u32, dim: u32) {
        self.pixel = pixel_key(p.x, p.y);
        self.index = index;
        self.dim = dim;
    }

    #[inline]
    pub fn get_1d(&mut self) -> f32 {
        let d = self.dim;
        self.dim += 1;
        to_unit_f32(hash4(self.seed, self.pixel, self.index as u64, d as u64))
    }

    #[inline]
    pub fn get_2d(&mut self) -> Vec2 {
        let x = self.get_1d();
        let y = self.get_1d();
        Vec2::new(x, y)
    }
}
