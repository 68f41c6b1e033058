//! Light selection for next-event estimation: uniform, proportional to emitted power, or
//! by a BVH over the lights' emission bounds that adapts to the receiving point (pbrt-v4
//! `UniformLightSampler`, `PowerLightSampler`, `BVHLightSampler`).

use super::bvh::LightBvh;
use super::{Light, LightSampleContext};
use crate::scene::Shapes;

#[derive(Clone, Debug)]
pub enum LightSampler {
    Uniform {
        n: u32,
    },
    /// Alias-free CDF over light powers; `pmf[i]` is the probability of light i.
    Power {
        cdf: Vec<f32>,
        pmf: Vec<f32>,
    },
    /// pbrt-v4's default: importance-driven traversal of a light BVH (see `bvh.rs`).
    Bvh(LightBvh),
}

impl LightSampler {
    pub fn uniform(n: usize) -> LightSampler {
        LightSampler::Uniform { n: n as u32 }
    }

    /// Power sampling; falls back to uniform when every power is zero.
    pub fn power(powers: &[f32]) -> LightSampler {
        let total: f64 = powers.iter().map(|&p| p.max(0.0) as f64).sum();
        if total.is_nan() || total <= 0.0 || !total.is_finite() {
            return LightSampler::uniform(powers.len());
        }
        let pmf: Vec<f32> = powers
            .iter()
            .map(|&p| (p.max(0.0) as f64 / total) as f32)
            .collect();
        let mut cdf = Vec::with_capacity(powers.len());
        let mut acc = 0.0f64;
        for &p in powers {
            acc += p.max(0.0) as f64 / total;
            cdf.push(acc as f32);
        }
        if let Some(last) = cdf.last_mut() {
            *last = 1.0;
        }
        LightSampler::Power { cdf, pmf }
    }

    /// The BVH light sampler over `lights` (pbrt-v4 `"bvh"`, the default).
    pub fn bvh(lights: &[Light], shapes: &Shapes) -> LightSampler {
        LightSampler::Bvh(LightBvh::build(lights, shapes))
    }

    /// Picks a light for the receiver `ctx` and `u` ∈ [0, 1): (index, probability).
    /// Uniform and power sampling ignore `ctx`.
    #[inline]
    pub fn sample(&self, ctx: &LightSampleContext, u: f32) -> Option<(u32, f32)> {
        match self {
            LightSampler::Bvh(b) => b.sample(ctx, u),
            LightSampler::Uniform { n } => {
                if *n == 0 {
                    return None;
                }
                let i = ((u * *n as f32) as u32).min(n - 1);
                Some((i, 1.0 / *n as f32))
            }
            LightSampler::Power { cdf, pmf } => {
                let i = cdf.partition_point(|&c| c <= u).min(cdf.len() - 1);
                // Skip zero-probability entries that a u on a CDF plateau could land on.
                let mut j = i;
                while pmf[j] == 0.0 && j + 1 < pmf.len() {
                    j += 1;
                }
                (pmf[j] > 0.0).then_some((j as u32, pmf[j]))
            }
        }
    }

    /// [`LightSampler::sample`] for each `(slot, ctx, u)` of `q`, the result in
    /// `out[slot]` (the BVH sampler weighs eight receivers at a time:
    /// [`LightBvh::sample_many`]).
    pub fn sample_many(
        &self,
        q: &[(usize, LightSampleContext, f32)],
        out: &mut [Option<(u32, f32)>],
    ) {
        match self {
            LightSampler::Bvh(b) => b.sample_many(q, out),
            _ => {
                for &(slot, ref ctx, u) in q {
                    out[slot] = self.sample(ctx, u);
                }
            }
        }
    }

    /// Probability that `sample(ctx, ·)` returns `light`.
    #[inline]
    pub fn pmf(&self, ctx: &LightSampleContext, light: u32) -> f32 {
        match self {
            LightSampler::Bvh(b) => b.pmf(ctx, light),
            LightSampler::Uniform { n } => {
                if *n == 0 {
                    0.0
                } else {
                    1.0 / *n as f32
                }
            }
            LightSampler::Power { pmf, .. } => pmf.get(light as usize).copied().unwrap_or(0.0),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    fn ctx0() -> LightSampleContext {
        LightSampleContext {
            p: Vec3::ZERO,
            p_error: Vec3::ZERO,
            n: Vec3::ZERO,
        }
    }

    #[test]
    fn power_sampler_frequencies_match_pmf() {
        let s = LightSampler::power(&[1.0, 0.0, 3.0, 4.0]);
        let n = 80_000;
        let mut counts = [0u32; 4];
        for i in 0..n {
            let (l, p) = s.sample(&ctx0(), (i as f32 + 0.5) / n as f32).unwrap();
            assert_eq!(p, s.pmf(&ctx0(), l));
            counts[l as usize] += 1;
        }
        assert_eq!(counts[1], 0);
        for (c, want) in counts.iter().zip([0.125, 0.0, 0.375, 0.5]) {
            assert!((*c as f64 / n as f64 - want).abs() < 1e-3);
        }
    }
}
