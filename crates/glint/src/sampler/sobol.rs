//! pbrt-v4's `SobolSampler`: one global Sobol' sequence over the whole image. The first two
//! dimensions, scaled by the image resolution rounded up to a power of two, select the
//! pixel; `sobol_interval_to_index` finds the index of a pixel's n-th sample (Grünschloß et
//! al., as pbrt-v4's `SobolIntervalToIndex`). The inverse of the pixel-bit matrix is
//! computed here by Gaussian elimination instead of being tabulated. Dimensions 0 and 1 are
//! never randomized; others are per "randomization": "fastowen" (default), "owen",
//! "permutedigits", "none".
//!
//! Dimensions run 2..1024; past the table they wrap to 2 as in pbrt-v4, each wrap with a
//! fresh scramble (pbrt would repeat the values).

use super::lowdiscrepancy::{
    mix_bits, seed_i32, sext, sobol_bits, sobol_sample, RandomizeStrategy, Scrambler,
};
use super::sobolmatrices::N_SOBOL_DIMENSIONS;
use crate::math::ONE_MINUS_EPSILON;
use glam::{IVec2, Vec2};
use std::sync::OnceLock;

/// log2 of the largest supported scale (65536² virtual pixels, 2·16 index bits).
const MAX_LOG2_SCALE: u32 = 16;

#[derive(Clone, Debug)]
pub struct SobolSampler {
    pub spp: u32,
    pub seed: u64,
    pub randomize: RandomizeStrategy,
    pub full_res: (u32, u32),
    /// Resolution rounded up to a power of two (pbrt-v4's `scale`).
    scale: u32,
    log2_scale: u32,
    pixel: IVec2,
    dim: u32,
    wraps: u32,
    sobol_index: u64,
}

impl SobolSampler {
    pub fn new(spp: u32, full_res: (u32, u32), randomize: RandomizeStrategy, seed: u64) -> Self {
        let res = full_res.0.max(full_res.1).max(1);
        let scale = res.next_power_of_two().min(1 << MAX_LOG2_SCALE);
        let m = scale.trailing_zeros();
        SobolSampler {
            spp: spp.max(1),
            seed,
            randomize,
            full_res,
            scale,
            log2_scale: m,
            pixel: IVec2::ZERO,
            dim: 2,
            wraps: 0,
            sobol_index: 0,
        }
    }

    /// The index of the `frame`-th sample in pixel `p` (pbrt-v4's `SobolIntervalToIndex`).
    pub fn sobol_interval_to_index(&self, frame: u64, p: IVec2) -> u64 {
        let m = self.log2_scale;
        if m == 0 {
            return frame;
        }
        let base = frame << (2 * m);
        // What the frame's high index bits contribute to the top m bits of dims 0 and 1.
        let dx = sobol_bits(base, 0) >> (32 - m);
        let dy = sobol_bits(base, 1) >> (32 - m);
        let mask = (1u32 << m) - 1;
        let tx = (p.x as u32 & mask) ^ dx;
        let ty = (p.y as u32 & mask) ^ dy;
        let mut b = ((tx as u64) << m) | ty as u64;
        let inv = &pixel_bits_inverses()[m as usize];
        let mut low = 0u64;
        while b != 0 {
            let k = b.trailing_zeros() as usize;
            low ^= inv[k];
            b &= b - 1;
        }
        base | low
    }

    #[inline]
    pub fn start_pixel_sample(&mut self, p: IVec2, index: u32, dim: u32) {
        self.pixel = p;
        self.dim = dim.max(2);
        self.wraps = 0;
        self.sobol_index = self.sobol_interval_to_index(index as u64, p);
    }

    #[inline]
    pub fn get_1d(&mut self) -> f32 {
        if self.dim as usize >= N_SOBOL_DIMENSIONS {
            self.dim = 2;
            self.wraps += 1;
        }
        let d = self.dim;
        self.dim += 1;
        self.sample_dimension(d)
    }

    #[inline]
    pub fn get_2d(&mut self) -> Vec2 {
        if self.dim as usize + 1 >= N_SOBOL_DIMENSIONS {
            self.dim = 2;
            self.wraps += 1;
        }
        let d = self.dim;
        self.dim += 2;
        Vec2::new(self.sample_dimension(d), self.sample_dimension(d + 1))
    }

    /// Dimensions 0 and 1 scaled to the image, minus the pixel: the position inside it.
    #[inline]
    pub fn get_pixel_2d(&mut self) -> Vec2 {
        let s = self.scale as f32;
        let u = sobol_sample(self.sobol_index, 0, Scrambler::None);
        let v = sobol_sample(self.sobol_index, 1, Scrambler::None);
        let mask = (self.scale - 1) as i32;
        Vec2::new(
            (u * s - (self.pixel.x & mask) as f32).clamp(0.0, ONE_MINUS_EPSILON),
            (v * s - (self.pixel.y & mask) as f32).clamp(0.0, ONE_MINUS_EPSILON),
        )
    }

    #[inline]
    fn sample_dimension(&self, d: u32) -> f32 {
        if d < 2 || self.randomize == RandomizeStrategy::None {
            return sobol_sample(self.sobol_index, d as usize, Scrambler::None);
        }
        // pbrt-v4: MixBits((uint64_t(dimension) << 32) ^ seed).
        let mut h = mix_bits(((d as u64) << 32) ^ sext(seed_i32(self.seed)));
        if self.wraps > 0 {
            h = mix_bits(h ^ (0x534f_424c_0000_0000 | self.wraps as u64));
        }
        sobol_sample(
            self.sobol_index,
            d as usize,
            Scrambler::new(self.randomize, h as u32),
        )
    }

    #[cfg(test)]
    pub(crate) fn sobol_index(&self) -> u64 {
        self.sobol_index
    }
}

type PixelBitsInverse = [u64; 2 * MAX_LOG2_SCALE as usize];

/// For every m ≤ `MAX_LOG2_SCALE`: `inv[k]` is the combination of low index bits whose
/// dimension-0/1 pixel bits are the unit vector e_k (bit k of `(x << m) | y`).
fn pixel_bits_inverses() -> &'static [PixelBitsInverse] {
    static INV: OnceLock<Vec<PixelBitsInverse>> = OnceLock::new();
    INV.get_or_init(|| (0..=MAX_LOG2_SCALE).map(pixel_bits_inverse).collect())
}

/// Inverts the 2m × 2m GF(2) matrix taking the low 2m index bits to the top m bits of
/// Sobol' dimensions 0 and 1 (packed `(x << m) | y`). It is invertible because the first
/// 2^2m points of those dimensions form a (0, 2m, 2)-net.
fn pixel_bits_inverse(m: u32) -> PixelBitsInverse {
    let n = 2 * m as usize;
    let mut out = [0u64; 2 * MAX_LOG2_SCALE as usize];
    if m == 0 {
        return out;
    }
    // rows[k] = (image of index bit k, the combination of index bits giving it).
    let mut rows: Vec<(u64, u64)> = (0..n)
        .map(|k| {
            let x = (sobol_bits(1 << k, 0) >> (32 - m)) as u64;
            let y = (sobol_bits(1 << k, 1) >> (32 - m)) as u64;
            ((x << m) | y, 1u64 << k)
        })
        .collect();
    for bit in 0..n {
        let piv = (bit..n)
            .find(|&r| rows[r].0 >> bit & 1 == 1)
            .expect("Sobol' dimensions 0 and 1 form a (0,2)-sequence");
        rows.swap(bit, piv);
        let (pv, pc) = rows[bit];
        for (r, row) in rows.iter_mut().enumerate() {
            if r != bit && row.0 >> bit & 1 == 1 {
                row.0 ^= pv;
                row.1 ^= pc;
            }
        }
    }
    for (k, row) in rows.iter().enumerate() {
        debug_assert_eq!(row.0, 1 << k);
        out[k] = row.1;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_pixel_sample_lies_in_its_pixel() {
        for res in [(1, 1), (5, 3), (37, 20), (64, 64)] {
            let mut s = SobolSampler::new(8, res, RandomizeStrategy::FastOwen, 0);
            let scale = s.scale as f64;
            let mut seen = std::collections::HashSet::new();
            for y in 0..res.1 as i32 {
                for x in 0..res.0 as i32 {
                    for i in 0..8 {
                        s.start_pixel_sample(IVec2::new(x, y), i, 0);
                        let idx = s.sobol_index();
                        assert!(seen.insert(idx), "index {idx} used twice");
                        assert_eq!(idx >> (2 * s.log2_scale), i as u64);
                        let u = sobol_bits(idx, 0) as f64 / 4294967296.0 * scale;
                        let v = sobol_bits(idx, 1) as f64 / 4294967296.0 * scale;
                        assert_eq!((u.floor() as i32, v.floor() as i32), (x, y));
                        let p = s.get_pixel_2d();
                        assert!((p.x as f64 - u.fract()).abs() < 1e-5);
                        assert!((p.y as f64 - v.fract()).abs() < 1e-5);
                    }
                }
            }
        }
    }
}
