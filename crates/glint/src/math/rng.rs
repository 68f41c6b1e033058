//! A small deterministic generator for synthetic inputs: benchmark rays and meshes, test
//! scenes. Rendering never uses it (its samplers are pure hashes of pixel, sample and
//! dimension); this is for "the same million random rays every run".

/// xorshift64* (Vigna 2016, "An experimental exploration of Marsaglia's xorshift
/// generators, scrambled"). The seed must not be zero.
#[derive(Clone, Debug)]
pub struct XorShift64Star(pub u64);

impl XorShift64Star {
    #[inline]
    pub fn next_u64(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }

    /// Uniform in [0, 1), 24 random bits.
    #[inline]
    pub fn next_f32(&mut self) -> f32 {
        (self.next_u64() >> 40) as f32 / (1u64 << 24) as f32
    }

    /// A direction uniform on the unit sphere, from two [`XorShift64Star::next_f32`].
    #[inline]
    pub fn next_unit_vector(&mut self) -> glam::Vec3 {
        let u = glam::Vec2::new(self.next_f32(), self.next_f32());
        super::sampling::sample_uniform_sphere(u)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn known_sequence_and_range() {
        // From state 1 the shifts give 1 ^ (1 << 25) = 0x2000001, then the multiply: a
        // changed shift or constant fails.
        let mut r = XorShift64Star(1);
        assert_eq!(
            r.next_u64(),
            0x0200_0001u64.wrapping_mul(0x2545_F491_4F6C_DD1D)
        );
        let mut r = XorShift64Star(0x5eed);
        for _ in 0..10_000 {
            let u = r.next_f32();
            assert!((0.0..1.0).contains(&u));
        }
    }
}
