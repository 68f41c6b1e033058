//! pbrt-v4's `HaltonSampler`: the Halton sequence (radical inverses in the prime bases),
//! with the first two dimensions (bases 2 and 3) scaled to the image so that each pixel
//! gets its own subsequence, the pixel → sample-index mapping solved with the Chinese
//! remainder theorem as in pbrt-v4 (§8.6.2), and pixel coordinates taken modulo 128
//! (`MaxHaltonResolution`). Randomization: "permutedigits" (default; a random permutation
//! of each digit position per base), "owen" (nested scrambling) or "none".
//!
//! Dimensions run 2..1000 (one per prime); past the table they wrap to 2 as in pbrt-v4,
//! but each wrap draws fresh permutations / scrambles (pbrt would repeat the values), so
//! long paths stay decorrelated except under "none".

use super::lowdiscrepancy::{
    inverse_radical_inverse, mix_bits, owen_scrambled_radical_inverse, radical_inverse,
    scrambled_radical_inverse, seed_i32, sext, DigitPermutation, DigitPermutationTable,
    RandomizeStrategy, PRIME_TABLE_SIZE,
};
use glam::{IVec2, Vec2};
use std::sync::{Arc, OnceLock};

/// pbrt-v4's `MaxHaltonResolution`.
pub const MAX_HALTON_RESOLUTION: i32 = 128;

#[derive(Clone, Debug)]
pub struct HaltonSampler {
    pub spp: u32,
    /// Fixed at construction: the permutation tables are built from it.
    pub(crate) seed: u64,
    pub randomize: RandomizeStrategy,
    pub full_res: (u32, u32),
    base_scales: [u64; 2],
    base_exponents: [u32; 2],
    mult_inverse: [u64; 2],
    halton_index: u64,
    dim: u32,
    wraps: u32,
    /// "permutedigits": each dimension's permutations, tabulated the first time a sample
    /// uses it (pbrt-v4 builds all 1000 up front, about 16 MB) and shared by the clones
    /// every thread works with.
    permutations: Arc<[OnceLock<DigitPermutationTable>]>,
}

fn extended_gcd(a: i64, b: i64) -> (i64, i64) {
    if b == 0 {
        return (1, 0);
    }
    let d = a / b;
    let (xp, yp) = extended_gcd(b, a % b);
    (yp, xp - d * yp)
}

fn multiplicative_inverse(a: i64, n: i64) -> u64 {
    let (x, _) = extended_gcd(a, n);
    x.rem_euclid(n) as u64
}

impl HaltonSampler {
    /// `randomize` "fastowen" is not defined for Halton (pbrt-v4 rejects it); it is treated
    /// as "owen".
    pub fn new(spp: u32, full_res: (u32, u32), randomize: RandomizeStrategy, seed: u64) -> Self {
        let randomize = match randomize {
            RandomizeStrategy::FastOwen => RandomizeStrategy::Owen,
            r => r,
        };
        let mut base_scales = [1u64; 2];
        let mut base_exponents = [0u32; 2];
        let res = [full_res.0 as i64, full_res.1 as i64];
        for i in 0..2 {
            let base = if i == 0 { 2 } else { 3 };
            let (mut scale, mut exp) = (1i64, 0u32);
            while scale < res[i].min(MAX_HALTON_RESOLUTION as i64) {
                scale *= base;
                exp += 1;
            }
            base_scales[i] = scale as u64;
            base_exponents[i] = exp;
        }
        let mult_inverse = [
            multiplicative_inverse(base_scales[1] as i64, base_scales[0] as i64),
            multiplicative_inverse(base_scales[0] as i64, base_scales[1] as i64),
        ];
        HaltonSampler {
            spp: spp.max(1),
            seed,
            randomize,
            full_res,
            base_scales,
            base_exponents,
            mult_inverse,
            halton_index: 0,
            dim: 0,
            wraps: 0,
            permutations: (0..PRIME_TABLE_SIZE).map(|_| OnceLock::new()).collect(),
        }
    }

    #[inline]
    pub fn start_pixel_sample(&mut self, p: IVec2, index: u32, dim: u32) {
        let stride = self.base_scales[0] * self.base_scales[1];
        let mut h = 0u64;
        if stride > 1 {
            let pm = [
                p.x.rem_euclid(MAX_HALTON_RESOLUTION) as u64,
                p.y.rem_euclid(MAX_HALTON_RESOLUTION) as u64,
            ];
            for (i, (&pm, base)) in pm.iter().zip([2, 3]).enumerate() {
                let offset = inverse_radical_inverse(pm, base, self.base_exponents[i]);
                h += offset * (stride / self.base_scales[i]) * self.mult_inverse[i];
            }
            h %= stride;
        }
        self.halton_index = h + index as u64 * stride;
        self.dim = dim.max(2);
        self.wraps = 0;
    }

    #[inline]
    pub fn get_1d(&mut self) -> f32 {
        if self.dim as usize >= PRIME_TABLE_SIZE {
            self.dim = 2;
            self.wraps += 1;
        }
        let d = self.dim;
        self.dim += 1;
        self.sample_dimension(d as usize)
    }

    #[inline]
    pub fn get_2d(&mut self) -> Vec2 {
        if self.dim as usize + 1 >= PRIME_TABLE_SIZE {
            self.dim = 2;
            self.wraps += 1;
        }
        let d = self.dim as usize;
        self.dim += 2;
        Vec2::new(self.sample_dimension(d), self.sample_dimension(d + 1))
    }

    /// The position inside the pixel: the digits of dimensions 0 and 1 below the pixel's.
    #[inline]
    pub fn get_pixel_2d(&mut self) -> Vec2 {
        Vec2::new(
            radical_inverse(0, self.halton_index >> self.base_exponents[0]),
            radical_inverse(1, self.halton_index / self.base_scales[1]),
        )
    }

    /// The global Halton index of the current sample (for tests).
    #[cfg(test)]
    pub(crate) fn halton_index(&self) -> u64 {
        self.halton_index
    }

    #[cfg(test)]
    pub(crate) fn base_scales(&self) -> [u64; 2] {
        self.base_scales
    }

    fn round_seed(&self) -> i32 {
        let s = seed_i32(self.seed);
        if self.wraps == 0 {
            s
        } else {
            s ^ mix_bits(0x4841_4c54_0000_0000 ^ self.wraps as u64) as i32
        }
    }

    #[inline]
    fn sample_dimension(&self, d: usize) -> f32 {
        match self.randomize {
            RandomizeStrategy::None => radical_inverse(d, self.halton_index),
            RandomizeStrategy::PermuteDigits if self.wraps == 0 => self.permutations[d]
                .get_or_init(|| DigitPermutationTable::new(d, self.round_seed() as u32))
                .radical_inverse(self.halton_index),
            RandomizeStrategy::PermuteDigits => {
                // Past the prime table: fresh permutations per wrap, rare enough to
                // evaluate on demand.
                let perm = DigitPermutation::for_base(d, self.round_seed() as u32);
                scrambled_radical_inverse(self.halton_index, &perm)
            }
            RandomizeStrategy::Owen | RandomizeStrategy::FastOwen => {
                // pbrt-v4: MixBits(1 + (dimension << 4)); the seed is mixed in as well
                // (a no-op for seed 0).
                let h = mix_bits(sext(1 + ((d as i32) << 4)) ^ sext(self.round_seed()));
                owen_scrambled_radical_inverse(d, self.halton_index, h as u32)
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pixel_samples_land_in_their_pixel() {
        // The first two Halton dimensions, scaled by the base scales, fall in the pixel the
        // sample was asked for (this is what the index mapping solves for).
        for r in [RandomizeStrategy::None, RandomizeStrategy::PermuteDigits] {
            let mut s = HaltonSampler::new(16, (40, 30), r, 3);
            let [s0, s1] = s.base_scales();
            assert_eq!((s0, s1), (64, 81));
            for y in 0..30 {
                for x in 0..40 {
                    for i in 0..4 {
                        s.start_pixel_sample(IVec2::new(x, y), i, 0);
                        let h = s.halton_index();
                        let u0 = radical_inverse(0, h) as f64 * s0 as f64;
                        let u1 = radical_inverse(1, h) as f64 * s1 as f64;
                        assert_eq!(u0.floor() as i32, x, "{x} {y} {i}");
                        assert_eq!(u1.floor() as i32, y, "{x} {y} {i}");
                        let p = s.get_pixel_2d();
                        assert!((u0.fract() - p.x as f64).abs() < 1e-4);
                        assert!((u1.fract() - p.y as f64).abs() < 1e-4);
                    }
                }
            }
        }
    }

    #[test]
    fn first_points_stratify_per_base() {
        // 2^2·3^2 = 36 consecutive Halton indices put one point (dims 0, 1) in each cell of
        // a 4 × 9 grid; the digit-permuted dimension 2 (base 5) puts one of 125 points in
        // each 1/125 interval.
        let mut seen = [0u32; 36];
        for i in 0..36u64 {
            let x = (radical_inverse(0, i) * 4.0) as usize;
            let y = (radical_inverse(1, i) * 9.0) as usize;
            seen[x + 4 * y] += 1;
        }
        assert!(seen.iter().all(|&c| c == 1), "{seen:?}");
        let perm = DigitPermutation::for_base(2, 11);
        let mut seen = [0u32; 125];
        for i in 0..125u64 {
            seen[(scrambled_radical_inverse(i, &perm) * 125.0) as usize] += 1;
        }
        assert!(seen.iter().all(|&c| c == 1));
        let mut seen = [0u32; 125];
        for i in 0..125u64 {
            seen[(owen_scrambled_radical_inverse(2, i, 0x1234_5678) * 125.0) as usize] += 1;
        }
        assert!(seen.iter().all(|&c| c == 1));
    }
}
