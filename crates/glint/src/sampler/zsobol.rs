//! pbrt-v4's `ZSobolSampler` (Ahmed and Wonka 2020, "Screen-space blue-noise diffusion of
//! Monte Carlo sampling error via hierarchical ordering of pixels"): pixels are visited in
//! Morton (Z) order, `(morton(pixel) << log2 spp) | sample` indexes one global Sobol'
//! sequence, and every base-4 digit of that index is permuted by one of the 24
//! permutations of {0,1,2,3}, chosen by a hash of the digits above it and the dimension
//! (`get_sample_index`). Each pixel thus gets an aligned block of spp consecutive Sobol'
//! points (a (0, log2 spp, 2)-net) and neighbouring pixels get decorrelated blocks whose
//! errors are blue-noise distributed. Only Sobol' dimensions 0 and 1 are used; each request
//! is scrambled by a hash of (dimension, seed). Randomization: "fastowen" (default),
//! "owen", "permutedigits", "none".
//!
//! The sample count is rounded up to a power of two with a warning, as pbrt-v4 does. This
//! follows pbrt-v4's current `ZSobolSampler` bit for bit (power-of-two-but-not-four counts
//! included), using pbrt's `MixBits`. Sample indices ≥ spp continue with the next block
//! of the global sequence (the image-wide set of samples is then a larger net).

use super::lowdiscrepancy::{encode_morton2, mix_bits, seed_i32, sext, sobol_sample};
use super::lowdiscrepancy::{RandomizeStrategy, Scrambler};
use glam::{IVec2, Vec2};

const PERMUTATIONS: [[u8; 4]; 24] = [
    [0, 1, 2, 3],
    [0, 1, 3, 2],
    [0, 2, 1, 3],
    [0, 2, 3, 1],
    [0, 3, 2, 1],
    [0, 3, 1, 2],
    [1, 0, 2, 3],
    [1, 0, 3, 2],
    [1, 2, 0, 3],
    [1, 2, 3, 0],
    [1, 3, 2, 0],
    [1, 3, 0, 2],
    [2, 1, 0, 3],
    [2, 1, 3, 0],
    [2, 0, 1, 3],
    [2, 0, 3, 1],
    [2, 3, 0, 1],
    [2, 3, 1, 0],
    [3, 1, 2, 0],
    [3, 1, 0, 2],
    [3, 2, 1, 0],
    [3, 2, 0, 1],
    [3, 0, 2, 1],
    [3, 0, 1, 2],
];

#[derive(Clone, Debug)]
pub struct ZSobolSampler {
    pub seed: u64,
    pub randomize: RandomizeStrategy,
    pub full_res: (u32, u32),
    log2_spp: u32,
    n_base4_digits: u32,
    /// log2 spp + 2·log2 res: the bits of one pass's sample indices.
    index_bits: u32,
    morton_index: u64,
    round: u64,
    dim: u32,
    /// The pixel the cache below belongs to (its Morton code; `u64::MAX` for none).
    cached_pixel: u64,
    /// Bit d set when `high[d]` holds dimension d's sample-index digits above the sample
    /// digits for `cached_pixel`: they depend on the pixel and the dimension only, so the
    /// spp samples of a pixel (rendered one after another) compute them once per
    /// dimension. They were most of the hashing (`get_sample_index` was 24 % of a
    /// zsobol render's instructions).
    cached: u64,
    high: Box<[u64; CACHED_DIMS]>,
}

/// Dimensions whose pixel digits are cached (a path of depth 8 uses about 50).
const CACHED_DIMS: usize = 64;

impl ZSobolSampler {
    /// `spp` is rounded up to a power of two (see `Sampler::new` for the warning).
    pub fn new(spp: u32, full_res: (u32, u32), randomize: RandomizeStrategy, seed: u64) -> Self {
        let spp = spp.max(1).checked_next_power_of_two().unwrap_or(1 << 31);
        let log2_spp = spp.trailing_zeros();
        let res = full_res.0.max(full_res.1).max(1).next_power_of_two();
        let log2_res = res.trailing_zeros();
        let log4_spp = log2_spp.div_ceil(2);
        ZSobolSampler {
            seed,
            randomize,
            full_res,
            log2_spp,
            n_base4_digits: log2_res + log4_spp,
            index_bits: log2_spp + 2 * log2_res,
            morton_index: 0,
            round: 0,
            dim: 0,
            cached_pixel: u64::MAX,
            cached: 0,
            high: Box::new([0; CACHED_DIMS]),
        }
    }

    pub fn samples_per_pixel(&self) -> u32 {
        1 << self.log2_spp
    }

    #[inline]
    pub fn start_pixel_sample(&mut self, p: IVec2, index: u32, dim: u32) {
        self.dim = dim;
        let mut i = (index & ((1u32 << self.log2_spp) - 1)) as u64;
        self.round = (index >> self.log2_spp) as u64;
        if self.log2_spp & 1 == 1 {
            i <<= 1;
        }
        let pixel = encode_morton2(p.x as u32, p.y as u32);
        if pixel != self.cached_pixel {
            self.cached_pixel = pixel;
            self.cached = 0;
        }
        self.morton_index = (pixel << self.sample_bits()) | i;
    }

    /// Bits of the Morton index below the pixel's: log2 spp rounded up to even, so that
    /// the base-4 digits below `self.sample_bits() / 2` are the sample's and those above
    /// the pixel's.
    #[inline]
    fn sample_bits(&self) -> u32 {
        (self.log2_spp + 1) & !1
    }

    /// pbrt-v4's `0x55555555 * dimension` (a C++ `int` product, sign-extended).
    #[inline]
    fn dim_key(&self) -> u64 {
        sext(0x5555_5555i32.wrapping_mul(self.dim as i32))
    }

    #[inline]
    fn hash_perm(&self, index: u64) -> usize {
        ((mix_bits(index ^ self.dim_key()) >> 24) as u32 % 24) as usize
    }

    /// Digits `digits` of pbrt-v4's permuted sample index: each digit of the Morton index
    /// through the permutation its higher digits and the dimension hash to.
    #[inline]
    fn permuted_digits(&self, digits: std::ops::Range<u32>) -> u64 {
        let mut sample_index = 0u64;
        for i in digits {
            let shift = 2 * i;
            let digit = (self.morton_index >> shift) & 3;
            let p = self.hash_perm(self.morton_index >> (shift + 2));
            sample_index |= (PERMUTATIONS[p][digit as usize] as u64) << shift;
        }
        sample_index
    }

    /// pbrt-v4's `GetSampleIndex`, with the pixel's digits cached per dimension.
    pub fn get_sample_index(&mut self) -> u64 {
        let pow2_samples = self.log2_spp & 1 == 1;
        let last_digit = if pow2_samples { 1 } else { 0 };
        let pixel_digits = (self.sample_bits() / 2).max(last_digit)..self.n_base4_digits;
        let d = self.dim as usize;
        let high = if d < CACHED_DIMS && self.cached & (1 << d) != 0 {
            self.high[d]
        } else {
            let h = self.permuted_digits(pixel_digits.clone());
            if d < CACHED_DIMS {
                self.high[d] = h;
                self.cached |= 1 << d;
            }
            h
        };
        self.finish_index(high | self.permuted_digits(last_digit..pixel_digits.start))
    }

    /// The rest of `GetSampleIndex` after the base-4 digits: the last base-2 digit of
    /// power-of-two-but-not-four counts, and the round (sample indices ≥ spp).
    #[inline]
    fn finish_index(&self, mut sample_index: u64) -> u64 {
        if self.log2_spp & 1 == 1 {
            sample_index |= self.morton_index & 3;
            sample_index >>= 1;
            sample_index ^= mix_bits((self.morton_index >> 2) ^ self.dim_key()) & 1;
        }
        sample_index + (self.round << self.index_bits)
    }

    #[inline]
    fn sample_hash(&self) -> u64 {
        // pbrt-v4: MixBits(dimension ^ seed) with int operands.
        mix_bits(sext(self.dim as i32 ^ seed_i32(self.seed)))
    }

    #[inline]
    pub fn get_1d(&mut self) -> f32 {
        let index = self.get_sample_index();
        let h = self.sample_hash() as u32;
        self.dim += 1;
        sobol_sample(index, 0, Scrambler::new(self.randomize, h))
    }

    #[inline]
    pub fn get_2d(&mut self) -> Vec2 {
        let index = self.get_sample_index();
        let bits = self.sample_hash();
        self.dim += 2;
        Vec2::new(
            sobol_sample(index, 0, Scrambler::new(self.randomize, bits as u32)),
            sobol_sample(
                index,
                1,
                Scrambler::new(self.randomize, (bits >> 32) as u32),
            ),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_pixel_gets_one_aligned_block_of_the_sequence() {
        // For every dimension, the sample indices of one pixel are a permutation of an
        // aligned block of spp consecutive integers, and different pixels get different
        // blocks.
        for spp in [1u32, 2, 4, 8, 16, 32] {
            let mut s = ZSobolSampler::new(spp, (12, 9), RandomizeStrategy::FastOwen, 5);
            for dim in [0u32, 1, 7] {
                let mut blocks = std::collections::HashSet::new();
                for y in 0..9 {
                    for x in 0..12 {
                        let mut idx: Vec<u64> = (0..spp)
                            .map(|i| {
                                s.start_pixel_sample(IVec2::new(x, y), i, dim);
                                s.get_sample_index()
                            })
                            .collect();
                        idx.sort();
                        let b = idx[0] / spp as u64;
                        assert_eq!(idx[0] % spp as u64, 0, "spp {spp}");
                        for (k, &v) in idx.iter().enumerate() {
                            assert_eq!(v, b * spp as u64 + k as u64);
                        }
                        assert!(blocks.insert(b), "block reused (spp {spp})");
                    }
                }
            }
        }
    }

    /// pbrt-v4's `GetSampleIndex` as written, every digit hashed (the cache test's
    /// reference; the steps after the digits are shared, the cache does not touch them).
    fn uncached_sample_index(s: &ZSobolSampler) -> u64 {
        let mut sample_index = 0u64;
        let last_digit = s.log2_spp & 1;
        for i in (last_digit..s.n_base4_digits).rev() {
            let shift = 2 * i;
            let digit = (s.morton_index >> shift) & 3;
            let p = s.hash_perm(s.morton_index >> (shift + 2));
            sample_index |= (PERMUTATIONS[p][digit as usize] as u64) << shift;
        }
        s.finish_index(sample_index)
    }

    /// The per-pixel cache changes no index: pixels visited in render order and out of
    /// it, revisited, sample indices past spp, dimensions past the cache, every kind of
    /// power-of-two count.
    #[test]
    fn cached_sample_index_is_pbrts() {
        for spp in [1u32, 2, 4, 8, 16, 32, 64] {
            let mut s = ZSobolSampler::new(spp, (37, 21), RandomizeStrategy::FastOwen, 9);
            let mut h = 1u64;
            for step in 0..4000u64 {
                h = mix_bits(h.wrapping_add(step));
                // Mostly consecutive samples of one pixel, sometimes a jump elsewhere.
                let (x, y) = if step % 7 == 0 {
                    ((h % 37) as i32, ((h >> 8) % 21) as i32)
                } else {
                    ((step / 50 % 37) as i32, (step / 50 / 37 % 21) as i32)
                };
                let index = ((h >> 16) % (2 * spp as u64)) as u32;
                s.start_pixel_sample(IVec2::new(x, y), index, ((h >> 32) % 80) as u32);
                for _ in 0..3 {
                    let want = uncached_sample_index(&s);
                    assert_eq!(s.get_sample_index(), want, "spp {spp} step {step}");
                    s.dim += 1 + (h >> 40) as u32 % 3;
                }
            }
        }
    }

    #[test]
    fn spp_rounds_up_to_a_power_of_two() {
        let s = ZSobolSampler::new(20, (8, 8), RandomizeStrategy::FastOwen, 0);
        assert_eq!(s.samples_per_pixel(), 32);
        let s = ZSobolSampler::new(16, (8, 8), RandomizeStrategy::FastOwen, 0);
        assert_eq!(s.samples_per_pixel(), 16);
    }
}
