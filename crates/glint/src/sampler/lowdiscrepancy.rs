//! Low-discrepancy building blocks shared by the Halton and Sobol-family samplers, after
//! pbrt-v4's `util/lowdiscrepancy.h`, `util/hash.h` and `util/primes.cpp`: pbrt's bit mixer
//! and MurmurHash64A, the randomizers for base-2 sequences (`NoRandomizer`,
//! `BinaryPermuteScrambler`, `FastOwenScrambler`, `OwenScrambler`), Sobol' sample
//! evaluation, radical inverses (plain, digit-permuted and Owen-scrambled) and the prime
//! table.
//!
//! The integer arithmetic follows pbrt-v4 bit for bit (including C++'s int → uint64
//! sign extension where pbrt mixes an `int` into a 64-bit hash), so the samplers built on
//! these produce the same values pbrt-v4 does wherever pbrt's own hashing is used.

use super::sobolmatrices::{sobol_matrices, N_SOBOL_DIMENSIONS, SOBOL_MATRIX_COLUMNS};
use super::stratified::permutation_element;
use crate::math::ONE_MINUS_EPSILON;
use std::sync::OnceLock;

/// pbrt-v4's `RandomizeStrategy`, resolved (no "default" left).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RandomizeStrategy {
    None,
    PermuteDigits,
    FastOwen,
    Owen,
}

impl RandomizeStrategy {
    /// The pbrt-v4 parameter value naming this strategy.
    pub fn name(self) -> &'static str {
        match self {
            RandomizeStrategy::None => "none",
            RandomizeStrategy::PermuteDigits => "permutedigits",
            RandomizeStrategy::FastOwen => "fastowen",
            RandomizeStrategy::Owen => "owen",
        }
    }
}

/// pbrt-v4's `MixBits` (Stafford's "Mix01" 64-bit finaliser).
#[inline]
pub fn mix_bits(mut v: u64) -> u64 {
    v ^= v >> 31;
    v = v.wrapping_mul(0x7fb5d329728ea185);
    v ^= v >> 27;
    v = v.wrapping_mul(0x81dadef4bc2dd44d);
    v ^= v >> 33;
    v
}

/// MurmurHash64A (Appleby), as pbrt-v4's `MurmurHash64A`.
pub fn murmur_hash64a(key: &[u8], seed: u64) -> u64 {
    const M: u64 = 0xc6a4a7935bd1e995;
    const R: u32 = 47;
    let mut h = seed ^ (key.len() as u64).wrapping_mul(M);
    let mut chunks = key.chunks_exact(8);
    for c in &mut chunks {
        let mut k = u64::from_le_bytes(c.try_into().unwrap());
        k = k.wrapping_mul(M);
        k ^= k >> R;
        k = k.wrapping_mul(M);
        h ^= k;
        h = h.wrapping_mul(M);
    }
    let rest = chunks.remainder();
    if !rest.is_empty() {
        for (i, &b) in rest.iter().enumerate() {
            h ^= (b as u64) << (8 * i);
        }
        h = h.wrapping_mul(M);
    }
    h ^= h >> R;
    h = h.wrapping_mul(M);
    h ^= h >> R;
    h
}

/// pbrt-v4's `Hash(a, b)` of two 32-bit values (their bytes, little-endian, hashed with
/// MurmurHash64A and seed 0).
#[inline]
pub fn hash_u32_pair(a: u32, b: u32) -> u64 {
    let mut buf = [0u8; 8];
    buf[..4].copy_from_slice(&a.to_le_bytes());
    buf[4..].copy_from_slice(&b.to_le_bytes());
    murmur_hash64a(&buf, 0)
}

/// A seed as pbrt-v4's `int seed`: seeds read from scene files are 32-bit ints stored
/// sign-extended; larger 64-bit seeds (from `--seed`) are folded so no bit is ignored.
#[inline]
pub fn seed_i32(seed: u64) -> i32 {
    let s = seed as i64;
    if s >= i32::MIN as i64 && s <= i32::MAX as i64 {
        s as i32
    } else {
        (seed ^ (seed >> 32)) as i32
    }
}

/// C++ `int` → `uint64_t` conversion (sign extension).
#[inline]
pub fn sext(v: i32) -> u64 {
    v as i64 as u64
}

/// The randomizations of a 32-bit base-2 digit vector (pbrt-v4's scrambler functors).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Scrambler {
    /// `NoRandomizer`.
    None,
    /// `BinaryPermuteScrambler`: a random digital shift (XOR), which permutes the two
    /// values of every binary digit the same way at every level.
    BinaryPermute(u32),
    /// `FastOwenScrambler`: Laine–Karras-style hash on the bit-reversed value (pbrt-v4's
    /// constants); a fast approximation of nested uniform scrambling.
    FastOwen(u32),
    /// `OwenScrambler`: full nested uniform (Owen) scrambling, one hash per digit.
    Owen(u32),
}

impl Scrambler {
    #[inline]
    pub fn new(strategy: RandomizeStrategy, seed: u32) -> Scrambler {
        match strategy {
            RandomizeStrategy::None => Scrambler::None,
            RandomizeStrategy::PermuteDigits => Scrambler::BinaryPermute(seed),
            RandomizeStrategy::FastOwen => Scrambler::FastOwen(seed),
            RandomizeStrategy::Owen => Scrambler::Owen(seed),
        }
    }

    #[inline]
    pub fn apply(self, v: u32) -> u32 {
        match self {
            Scrambler::None => v,
            Scrambler::BinaryPermute(p) => v ^ p,
            Scrambler::FastOwen(seed) => fast_owen_scramble(v, seed),
            Scrambler::Owen(seed) => owen_scramble(v, seed),
        }
    }
}

/// pbrt-v4's `FastOwenScrambler`.
#[inline]
pub fn fast_owen_scramble(v: u32, seed: u32) -> u32 {
    fast_owen_reversed(v.reverse_bits(), seed).reverse_bits()
}

/// The scrambler's work on the bit-reversed value.
#[inline(always)]
fn fast_owen_reversed(mut v: u32, seed: u32) -> u32 {
    v = v.wrapping_add(seed);
    v ^= v.wrapping_mul(0x6c50b47c);
    v ^= v.wrapping_mul(0xb82f1e52);
    v ^= v.wrapping_mul(0xc7afe638);
    v ^= v.wrapping_mul(0x8d22f6e6);
    v
}

/// pbrt-v4's `OwenScrambler`: digit b (from the most significant) is flipped by a hash of
/// the b digits above it, so the permutation of each digit depends on its whole prefix.
#[inline]
pub fn owen_scramble(mut v: u32, seed: u32) -> u32 {
    if seed & 1 != 0 {
        v ^= 1 << 31;
    }
    for b in 1..32 {
        let mask = u32::MAX << (32 - b);
        if (mix_bits(((v & mask) ^ seed) as u64) as u32) & (1u32 << b) != 0 {
            v ^= 1 << (31 - b);
        }
    }
    v
}

/// The raw 32-bit Sobol' digits of sample `a` in `dimension` (no randomization).
/// `dimension` must be below `N_SOBOL_DIMENSIONS`; indices up to 2^64 are defined.
#[inline]
pub fn sobol_bits(a: u64, dimension: usize) -> u32 {
    sobol_bits_reversed(a, dimension).reverse_bits()
}

/// [`sobol_bits`] with its bits in reverse order, the order in which pbrt-v4's fast Owen
/// scrambler works, so that scrambler skips one of its two reversals (x86_64 has no
/// bit-reversal instruction; each is a dozen). Reversal commutes with XOR, so the tables
/// simply hold reversed digits.
///
/// Instead of XOR-ing one generator-matrix column per set bit of `a` (a loop whose varying
/// trip count also costs a mispredicted exit), dimension 0 is the index itself (its
/// digits are the bit-reversed index, van der Corput) and the others are looked up one
/// index byte at a time in a table built the first time the dimension is used (8 KiB
/// each; a path of depth 8 uses about 50).
#[inline]
fn sobol_bits_reversed(a: u64, dimension: usize) -> u32 {
    if dimension == 0 {
        // Columns 0..32 are 2^31, 2^30, …, 1 and the rest zero (sobolmatrices::build).
        return a as u32;
    }
    let t = sobol_byte_table(dimension);
    let mut v = 0u32;
    let mut k = 0;
    let mut a = a;
    while a != 0 {
        v ^= t[k][(a & 0xff) as usize];
        a >>= 8;
        k += 1;
    }
    v
}

/// [`sobol_bits`] from the generator matrix's columns, one per set bit of `a`.
#[inline]
fn sobol_bits_by_columns(mut a: u64, dimension: usize) -> u32 {
    let c: &[u32; SOBOL_MATRIX_COLUMNS] = &sobol_matrices()[dimension];
    let mut v = 0u32;
    while a != 0 {
        let i = a.trailing_zeros() as usize;
        v ^= c[i];
        a &= a - 1;
    }
    v
}

type SobolByteTable = [[u32; 256]; 8];

/// Dimension `d`'s digits by index byte, bit-reversed: `t[k][b]` is what byte value b in
/// byte k of the index contributes.
#[inline]
fn sobol_byte_table(d: usize) -> &'static SobolByteTable {
    static TABLES: [OnceLock<Box<SobolByteTable>>; N_SOBOL_DIMENSIONS] =
        [const { OnceLock::new() }; N_SOBOL_DIMENSIONS];
    TABLES[d].get_or_init(|| {
        let mut t = Box::new([[0u32; 256]; 8]);
        for (k, row) in t.iter_mut().enumerate() {
            for (b, e) in row.iter_mut().enumerate() {
                *e = sobol_bits_by_columns((b as u64) << (8 * k), d).reverse_bits();
            }
        }
        t
    })
}

/// pbrt-v4's `SobolSample`: the randomized Sobol' sample as a float in [0, 1).
#[inline]
pub fn sobol_sample(a: u64, dimension: usize, s: Scrambler) -> f32 {
    let reversed = sobol_bits_reversed(a, dimension);
    bits_to_unit(match s {
        Scrambler::FastOwen(seed) => fast_owen_reversed(reversed, seed).reverse_bits(),
        _ => s.apply(reversed.reverse_bits()),
    })
}

/// `v · 2^-32` as an f32 in [0, 1), rounded toward zero. pbrt-v4 rounds to nearest and
/// clamps; rounding up can carry a value across a 2^-k boundary (e.g. 0x00ab_cfff_ffff_f
/// → 0x00ab_d), which breaks the exact stratification of nets. Truncating to the 24
/// significant bits an f32 holds keeps every value in its elementary interval and differs
/// from pbrt-v4's by at most one ulp.
#[inline]
pub fn bits_to_unit(v: u32) -> f32 {
    let lz = v.leading_zeros();
    let v = if lz < 8 {
        v & !((1u32 << (8 - lz)) - 1)
    } else {
        v
    };
    v as f32 * (1.0 / 4294967296.0)
}

/// pbrt-v4's `EncodeMorton2`: interleaves x (even bits) and y (odd bits).
#[inline]
pub fn encode_morton2(x: u32, y: u32) -> u64 {
    (left_shift2(y as u64) << 1) | left_shift2(x as u64)
}

#[inline]
fn left_shift2(mut x: u64) -> u64 {
    x &= 0xffff_ffff;
    x = (x ^ (x << 16)) & 0x0000_ffff_0000_ffff;
    x = (x ^ (x << 8)) & 0x00ff_00ff_00ff_00ff;
    x = (x ^ (x << 4)) & 0x0f0f_0f0f_0f0f_0f0f;
    x = (x ^ (x << 2)) & 0x3333_3333_3333_3333;
    x = (x ^ (x << 1)) & 0x5555_5555_5555_5555;
    x
}

// ---------------------------------------------------------------------------------------
// Radical inverses (Halton)

/// pbrt-v4's `PrimeTableSize`.
pub const PRIME_TABLE_SIZE: usize = 1000;

/// The first 1000 primes (pbrt-v4's `Primes`).
pub static PRIMES: [u32; PRIME_TABLE_SIZE] = first_primes();

const fn first_primes() -> [u32; PRIME_TABLE_SIZE] {
    let mut p = [0u32; PRIME_TABLE_SIZE];
    let mut n = 0;
    let mut c = 2u32;
    while n < PRIME_TABLE_SIZE {
        let mut prime = true;
        let mut i = 0;
        while i < n {
            let q = p[i];
            if q * q > c {
                break;
            }
            if c.is_multiple_of(q) {
                prime = false;
                break;
            }
            i += 1;
        }
        if prime {
            p[n] = c;
            n += 1;
        }
        c += 1;
    }
    p
}

/// pbrt-v4's `RadicalInverse`: the base-`PRIMES[base_index]` digits of `a` mirrored about
/// the radix point.
#[inline]
pub fn radical_inverse(base_index: usize, mut a: u64) -> f32 {
    let base = PRIMES[base_index] as u64;
    let inv_base = 1.0f32 / base as f32;
    let mut inv_base_n = 1.0f32;
    let mut reversed = 0u64;
    while a != 0 {
        let next = a / base;
        let digit = a - next * base;
        reversed = reversed.wrapping_mul(base).wrapping_add(digit);
        inv_base_n *= inv_base;
        a = next;
    }
    (reversed as f32 * inv_base_n).min(ONE_MINUS_EPSILON)
}

/// pbrt-v4's `InverseRadicalInverse`: the integer whose `n_digits` low base-`base` digits
/// are those of `inverse` in reverse order.
#[inline]
pub fn inverse_radical_inverse(mut inverse: u64, base: u64, n_digits: u32) -> u64 {
    let mut index = 0u64;
    for _ in 0..n_digits {
        let digit = inverse % base;
        inverse /= base;
        index = index * base + digit;
    }
    index
}

/// The number of base-`base` digits an f32 radical inverse resolves (pbrt-v4's
/// `DigitPermutation::nDigits`).
#[inline]
pub fn float_digits(base: u32) -> u32 {
    let inv_base = 1.0f32 / base as f32;
    let mut inv_base_m = 1.0f32;
    let mut n = 0;
    while 1.0 - inv_base_m < 1.0 {
        n += 1;
        inv_base_m *= inv_base;
    }
    n
}

/// pbrt-v4's `DigitPermutation`, evaluated on demand instead of tabulated: one random
/// permutation of the digit values per digit position. `Permute(i, v)` is
/// `PermutationElement(v, base, MixBits(((base << 8) + i) ^ seed))` exactly as pbrt builds
/// its table, so no memory is needed and clones stay cheap.
#[derive(Clone, Copy, Debug)]
pub struct DigitPermutation {
    pub base: u32,
    pub n_digits: u32,
    pub seed: u32,
}

impl DigitPermutation {
    /// The permutation pbrt-v4's `ComputeRadicalInversePermutations(seed)` builds for
    /// `PRIMES[base_index]`.
    #[inline]
    pub fn for_base(base_index: usize, seed: u32) -> DigitPermutation {
        let base = PRIMES[base_index];
        DigitPermutation {
            base,
            n_digits: float_digits(base),
            seed: hash_u32_pair(base, seed) as u32,
        }
    }

    #[inline]
    pub fn permute(&self, digit_index: u32, digit_value: u32) -> u32 {
        let digit_seed =
            mix_bits((((self.base << 8).wrapping_add(digit_index)) ^ self.seed) as u64) as u32;
        permutation_element(digit_value, self.base, digit_seed)
    }
}

/// A [`DigitPermutation`] tabulated, as pbrt-v4 stores it (`perm[digit_index · base +
/// digit]`), with what the all-zero digits above an index's highest one add: evaluating
/// the permutation on demand costs a hash and a cycle-walking permutation per digit (25
/// digits in base 2), which made it 40 % of a Halton-sampled render.
/// [`DigitPermutationTable::radical_inverse`] is bit-identical to
/// [`scrambled_radical_inverse`].
#[derive(Clone)]
pub struct DigitPermutationTable {
    base: u32,
    n_digits: u32,
    perm: Box<[u16]>,
    /// zeros[i] = Σ_{j=i}^{n−1} perm_j(0) · base^(n−1−j): digits i.. of an index whose
    /// digits from i on are all 0 (zeros[n] = 0).
    zeros: Box<[u64]>,
    /// pow[k] = base^k for k ≤ n_digits (at most 2^25 · 7919 < 2^38).
    pow: Box<[u64]>,
    /// (1/base)^n_digits formed as `scrambled_radical_inverse` forms it, one f32 product
    /// per digit.
    inv_base_n: f32,
    /// ⌊(2⁶⁴ − 1) / base⌋ + 1, for dividing 32-bit indices by the base.
    reciprocal: u64,
    /// For bases up to [`PAIR_BASE_MAX`], digits two at a time:
    /// `pairs[k · base² + d₀ + base · d₁]` = perm_{2k}(d₀) · base + perm_{2k+1}(d₁), the
    /// permuted pair of digits 2k (d₀) and 2k + 1 (d₁) as one base² digit. Empty otherwise.
    pairs: Box<[u16]>,
    /// ⌊(2⁶⁴ − 1) / base²⌋ + 1 (with `pairs`).
    reciprocal2: u64,
}

/// Largest base whose digit pairs [`DigitPermutationTable`] tabulates: base² entries per pair
/// (961 for 31, 2 KiB), a table per dimension for the first eleven dimensions.
const PAIR_BASE_MAX: u32 = 31;

impl std::fmt::Debug for DigitPermutationTable {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "DigitPermutationTable(base {}, {} digits)",
            self.base, self.n_digits
        )
    }
}

impl DigitPermutationTable {
    /// The table of `DigitPermutation::for_base(base_index, seed)`.
    pub fn new(base_index: usize, seed: u32) -> DigitPermutationTable {
        let p = DigitPermutation::for_base(base_index, seed);
        let (base, n) = (p.base, p.n_digits);
        let perm: Box<[u16]> = (0..n)
            .flat_map(|i| (0..base).map(move |v| p.permute(i, v) as u16))
            .collect();
        let mut zeros = vec![0u64; n as usize + 1];
        let mut pow = vec![1u64; n as usize + 1];
        for k in 1..=n as usize {
            pow[k] = pow[k - 1] * base as u64;
        }
        for i in (0..n as usize).rev() {
            zeros[i] = zeros[i + 1] + perm[i * base as usize] as u64 * pow[n as usize - 1 - i];
        }
        let b = base as usize;
        let pairs: Box<[u16]> = if base <= PAIR_BASE_MAX {
            (0..n as usize / 2)
                .flat_map(|k| (0..b * b).map(move |d| (k, d % b, d / b)))
                .map(|(k, d0, d1)| perm[2 * k * b + d0] * base as u16 + perm[(2 * k + 1) * b + d1])
                .collect()
        } else {
            Box::new([])
        };
        let inv_base = 1.0f32 / base as f32;
        let mut inv_base_n = 1.0f32;
        for _ in 0..n {
            inv_base_n *= inv_base;
        }
        DigitPermutationTable {
            base,
            n_digits: n,
            perm,
            zeros: zeros.into(),
            pow: pow.into(),
            inv_base_n,
            reciprocal: u64::MAX / base as u64 + 1,
            pairs,
            reciprocal2: u64::MAX / (base as u64 * base as u64) + 1,
        }
    }

    /// pbrt-v4's `ScrambledRadicalInverse` with this permutation. Once the remaining
    /// digits of `a` are all zero their permuted values come from `zeros` in one step;
    /// indices below 2³² (every pixel sample of a real render) divide by a multiplication
    /// with the base's 64-bit reciprocal (Lemire, Kaser and Kurz 2019, "Faster remainder
    /// by direct computation": ⌊a / b⌋ = ⌊c·a / 2⁶⁴⌋ with c = ⌊(2⁶⁴ − 1) / b⌋ + 1, exact for
    /// every 32-bit a) instead of a division of about 26 cycles per digit. Small bases
    /// take their digits in pairs (`pairs`), which halves that chain of multiplications.
    #[inline]
    pub fn radical_inverse(&self, a: u64) -> f32 {
        let reversed = if a > u32::MAX as u64 {
            let b = self.base as u64;
            self.reverse_digits(0, 0, a, |a| a / b)
        } else if self.pairs.is_empty() {
            self.reverse_digits(0, 0, a, |a| div_by_reciprocal(a, self.reciprocal))
        } else {
            self.reverse_digit_pairs(a)
        };
        (self.inv_base_n * reversed as f32).min(ONE_MINUS_EPSILON)
    }

    /// The permuted digits of `a` as an integer, from digit `i` on, appended to the
    /// `reversed` of the digits before it; `div(x)` is ⌊x / base⌋ for the values `a` takes.
    #[inline(always)]
    fn reverse_digits(
        &self,
        i: usize,
        mut reversed: u64,
        mut a: u64,
        div: impl Fn(u64) -> u64,
    ) -> u64 {
        let base = self.base as u64;
        let n = self.n_digits as usize;
        for i in i..n {
            if a == 0 {
                return reversed * self.pow[n - i] + self.zeros[i];
            }
            let next = div(a);
            let digit = a - next * base;
            reversed = reversed * base + self.perm[i * self.base as usize + digit as usize] as u64;
            a = next;
        }
        reversed
    }

    /// [`Self::reverse_digits`] two digits at a time for a 32-bit `a` (an odd last digit
    /// alone): the same integer, since appending the pair's permuted base² digit is
    /// appending its two digits.
    #[inline(always)]
    fn reverse_digit_pairs(&self, mut a: u64) -> u64 {
        let base2 = self.base as u64 * self.base as u64;
        let n = self.n_digits as usize;
        let mut reversed = 0u64;
        let mut i = 0;
        while i + 1 < n {
            if a == 0 {
                return reversed * self.pow[n - i] + self.zeros[i];
            }
            let next = div_by_reciprocal(a, self.reciprocal2);
            let pair = a - next * base2;
            reversed = reversed * base2 + self.pairs[i / 2 * base2 as usize + pair as usize] as u64;
            a = next;
            i += 2;
        }
        self.reverse_digits(i, reversed, a, |a| div_by_reciprocal(a, self.reciprocal))
    }
}

/// ⌊a / d⌋ for a 32-bit `a`, from `c` = ⌊(2⁶⁴ − 1) / d⌋ + 1 (Lemire, Kaser and Kurz 2019).
#[inline(always)]
fn div_by_reciprocal(a: u64, c: u64) -> u64 {
    ((c as u128 * a as u128) >> 64) as u64
}

/// pbrt-v4's `ScrambledRadicalInverse` (random digit permutations, all `n_digits` digits,
/// including the leading zeros of `a`).
#[inline]
pub fn scrambled_radical_inverse(mut a: u64, perm: &DigitPermutation) -> f32 {
    let base = perm.base as u64;
    let inv_base = 1.0f32 / base as f32;
    let mut inv_base_m = 1.0f32;
    let mut reversed = 0u64;
    let mut digit_index = 0;
    while 1.0 - inv_base_m < 1.0 {
        let next = a / base;
        let digit_value = (a - next * base) as u32;
        reversed = reversed * base + perm.permute(digit_index, digit_value) as u64;
        inv_base_m *= inv_base;
        digit_index += 1;
        a = next;
    }
    (inv_base_m * reversed as f32).min(ONE_MINUS_EPSILON)
}

/// pbrt-v4's `OwenScrambledRadicalInverse`: each digit is permuted by a permutation chosen
/// by a hash of the digits above it (nested uniform scrambling in base b).
#[inline]
pub fn owen_scrambled_radical_inverse(base_index: usize, mut a: u64, hash: u32) -> f32 {
    let base = PRIMES[base_index];
    let inv_base = 1.0f32 / base as f32;
    let mut inv_base_m = 1.0f32;
    let mut reversed = 0u64;
    while 1.0 - inv_base_m < 1.0 {
        let next = a / base as u64;
        let digit_value = (a - next * base as u64) as u32;
        let digit_hash = mix_bits(hash as u64 ^ reversed) as u32;
        let d = permutation_element(digit_value, base, digit_hash);
        reversed = reversed * base as u64 + d as u64;
        inv_base_m *= inv_base;
        a = next;
    }
    (inv_base_m * reversed as f32).min(ONE_MINUS_EPSILON)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn primes_and_hashes_match_pbrt() {
        assert_eq!(&PRIMES[..6], &[2, 3, 5, 7, 11, 13]);
        assert_eq!(PRIMES[999], 7919);
        // pbrt-v4 MixBits(0) = 0; the mixer is a bijection with good avalanche.
        assert_eq!(mix_bits(0), 0);
        assert_ne!(mix_bits(1), mix_bits(2));
        assert_eq!(float_digits(2), 25); // pbrt-v4's nDigits: 1 − 2^-24 < 1 in f32
        assert_eq!(encode_morton2(0b11, 0b01), 0b0111);
        assert_eq!(encode_morton2(0, 1), 2);
    }

    /// With the fast Owen scrambler, working on the reversed digits skips a pair of bit
    /// reversals and must give the same sample as scrambling the digits themselves.
    #[test]
    fn fast_owen_on_reversed_digits_gives_the_same_sample() {
        let mut rng = 0x5eed_u64;
        for i in 0..100_000 {
            rng = mix_bits(rng.wrapping_add(0x9e37_79b9_7f4a_7c15));
            let (a, seed) = (rng >> (rng % 40), (rng >> 13) as u32);
            let d = [0, 1, 2, 9, 300][i % 5];
            let want = bits_to_unit(fast_owen_scramble(sobol_bits(a, d), seed));
            assert_eq!(
                sobol_sample(a, d, Scrambler::FastOwen(seed)),
                want,
                "{a} {d} {seed}"
            );
        }
    }

    /// The bit reversal and the byte tables give what the generator matrices' columns give.
    #[test]
    fn sobol_shortcuts_match_columns() {
        let mut rng = 0x0bad_cafe_u64;
        for i in 0..20_000u64 {
            rng = mix_bits(rng.wrapping_add(0x9e37_79b9_7f4a_7c15));
            for a in [i, rng >> (i % 64), rng, u64::MAX - i] {
                for d in [0, 1, 2, 3, 17, 500, N_SOBOL_DIMENSIONS - 1] {
                    assert_eq!(
                        sobol_bits(a, d),
                        sobol_bits_by_columns(a, d),
                        "a {a} dim {d}"
                    );
                }
            }
        }
    }

    /// The reciprocal division is exact for 32-bit indices: every base of the table, at
    /// the extremes and multiples of the base ± 1, and random values.
    #[test]
    fn reciprocal_division_is_exact() {
        let mut rng = 99u64;
        for &b in PRIMES.iter() {
            let c = u64::MAX / b as u64 + 1;
            let div = |a: u64| div_by_reciprocal(a, c);
            let m = u32::MAX as u64;
            let check = |a: u64| assert_eq!(div(a), a / b as u64, "{a} / {b}");
            for a in [0, 1, b as u64 - 1, b as u64, b as u64 + 1, m - 1, m] {
                check(a);
            }
            for k in [1u64, 2, 1000, m / b as u64] {
                for a in [k * b as u64 - 1, k * b as u64, k * b as u64 + 1] {
                    check(a.min(m));
                }
            }
            for _ in 0..200 {
                rng = mix_bits(rng.wrapping_add(0x9e37_79b9_7f4a_7c15));
                check(rng & m);
            }
        }
    }

    /// The tabulated permutation gives exactly the on-demand one's radical inverses: every
    /// base size class, indices with leading zeros, with more digits than the table holds,
    /// and above 2³² (the 64-bit path).
    #[test]
    fn tabulated_permutation_matches_on_demand() {
        let mut rng = 0x1234_5678_9abc_def0u64;
        for base_index in [0usize, 1, 2, 3, 10, 25, 100, 500, 999] {
            for seed in [0u32, 7, 0xdead_beef] {
                let perm = DigitPermutation::for_base(base_index, seed);
                let table = DigitPermutationTable::new(base_index, seed);
                let check = |a: u64| {
                    assert_eq!(
                        table.radical_inverse(a).to_bits(),
                        scrambled_radical_inverse(a, &perm).to_bits(),
                        "base {} seed {seed} index {a}",
                        perm.base
                    );
                };
                for a in 0..300 {
                    check(a);
                }
                for _ in 0..300 {
                    rng = mix_bits(rng.wrapping_add(0x9e37_79b9_7f4a_7c15));
                    check(rng >> 40);
                    check(rng >> 20);
                    check(rng);
                }
                check(u32::MAX as u64);
                check(u32::MAX as u64 + 1);
                check(u64::MAX);
            }
        }
    }

    #[test]
    fn bit_conversion_truncates_and_stays_below_one() {
        assert_eq!(bits_to_unit(u32::MAX), ONE_MINUS_EPSILON);
        assert_eq!(bits_to_unit(0x8000_0000), 0.5);
        assert!(bits_to_unit(0x0abc_ffff) < 0x0abd_0000 as f32 / 4294967296.0);
        assert_eq!(bits_to_unit(3), 3.0 / 4294967296.0);
    }

    #[test]
    fn radical_inverse_of_small_integers() {
        assert_eq!(radical_inverse(0, 1), 0.5);
        assert_eq!(radical_inverse(0, 3), 0.75);
        assert_eq!(radical_inverse(0, 6), 0.375);
        assert!((radical_inverse(1, 5) - (2.0 / 3.0 + 1.0 / 9.0)).abs() < 1e-6);
        assert_eq!(inverse_radical_inverse(0b011, 2, 3), 0b110);
        assert_eq!(inverse_radical_inverse(5, 3, 2), 7); // 12_3 → 21_3
    }

    #[test]
    fn scramblers_are_bijections_on_leading_bits() {
        // Every scrambler maps the 256 8-bit prefixes one-to-one (it is a permutation of
        // each elementary interval, which is what keeps nets nets).
        for s in [
            Scrambler::None,
            Scrambler::BinaryPermute(0xdead_beef),
            Scrambler::FastOwen(0x1234_5678),
            Scrambler::Owen(0x9abc_def1),
        ] {
            let mut seen = [false; 256];
            for i in 0..256u32 {
                let top = (s.apply(i << 24) >> 24) as usize;
                assert!(!seen[top], "{s:?}");
                seen[top] = true;
            }
        }
    }

    #[test]
    fn digit_permutations_permute() {
        for bi in [0usize, 2, 10, 100] {
            let p = DigitPermutation::for_base(bi, 7);
            for d in 0..p.n_digits {
                let mut seen = vec![false; p.base as usize];
                for v in 0..p.base {
                    let q = p.permute(d, v) as usize;
                    assert!(!seen[q]);
                    seen[q] = true;
                }
            }
        }
    }
}
