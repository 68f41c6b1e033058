//! Samplers: every sample value is a pure function of (seed, pixel, sample index, dimension),
//! so an image is bit-identical for any thread count, tile size, tile order or pass split.

pub mod hash;
pub mod independent;
pub mod stratified;

use crate::desc::{SamplerDesc, SamplerKind};
pub use independent::IndependentSampler;
pub use stratified::StratifiedSampler;

use glam::{IVec2, Vec2};

/// The closed set of samplers; `start_pixel_sample` positions it, then `get_1d`/`get_2d`
/// consume dimensions in order.
#[derive(Clone, Debug)]
pub enum Sampler {
    Independent(IndependentSampler),
    Stratified(StratifiedSampler),
}

impl Sampler {
    /// Builds the sampler a description names. Samplers glint does not have yet fall back to
    /// `independent`; the returned string says so (for a warning).
    pub fn from_desc(d: &SamplerDesc, seed_override: Option<u64>) -> (Sampler, Option<String>) {
        let seed = seed_override.unwrap_or(d.seed);
        match &d.kind {
            SamplerKind::Independent => (
                Sampler::Independent(IndependentSampler::new(d.spp.max(1), seed)),
                None,
            ),
            SamplerKind::Stratified {
                x_samples,
                y_samples,
                jitter,
            } => (
                Sampler::Stratified(StratifiedSampler::new(
                    (*x_samples).max(1),
                    (*y_samples).max(1),
                    *jitter,
                    seed,
                )),
                None,
            ),
            other => (
                Sampler::Independent(IndependentSampler::new(d.spp.max(1), seed)),
                Some(format!(
                    "sampler {other:?} is not implemented yet; using \"independent\""
                )),
            ),
        }
    }

    pub fn samples_per_pixel(&self) -> u32 {
        match self {
            Sampler::Independent(s) => s.spp,
            Sampler::Stratified(s) => s.x_samples * s.y_samples,
        }
    }

    /// Overrides the sample count (the `--spp` flag). Stratified samplers keep their
    /// aspect and become `independent` if the count is not a product they can express.
    pub fn with_spp(self, spp: u32) -> Sampler {
        match self {
            Sampler::Independent(s) => Sampler::Independent(IndependentSampler::new(spp, s.seed)),
            Sampler::Stratified(s) => {
                let side = (spp as f64).sqrt().round() as u32;
                if side * side == spp {
                    Sampler::Stratified(StratifiedSampler::new(side, side, s.jitter, s.seed))
                } else {
                    Sampler::Independent(IndependentSampler::new(spp, s.seed))
                }
            }
        }
    }

    #[inline]
    pub fn start_pixel_sample(&mut self, p: IVec2, index: u32, dim: u32) {
        match self {
            Sampler::Independent(s) => s.start_pixel_sample(p, index, dim),
            Sampler::Stratified(s) => s.start_pixel_sample(p, index, dim),
        }
    }

    #[inline]
    pub fn get_1d(&mut self) -> f32 {
        match self {
            Sampler::Independent(s) => s.get_1d(),
            Sampler::Stratified(s) => s.get_1d(),
        }
    }

    #[inline]
    pub fn get_2d(&mut self) -> Vec2 {
        match self {
            Sampler::Independent(s) => s.get_2d(),
            Sampler::Stratified(s) => s.get_2d(),
        }
    }

    /// The 2-D sample for the film position (stratified samplers stratify it).
    #[inline]
    pub fn get_pixel_2d(&mut self) -> Vec2 {
        self.get_2d()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn samples(s: &mut Sampler, p: IVec2, index: u32) -> Vec<f32> {
        s.start_pixel_sample(p, index, 0);
        (0..16).map(|_| s.get_1d()).collect()
    }

    #[test]
    fn samples_are_pure_functions_of_pixel_index_and_dimension() {
        for mut s in [
            Sampler::Independent(IndependentSampler::new(16, 7)),
            Sampler::Stratified(StratifiedSampler::new(4, 4, true, 7)),
        ] {
            let a = samples(&mut s, IVec2::new(3, 5), 9);
            let _ = samples(&mut s, IVec2::new(4, 5), 2); // unrelated work in between
            let b = samples(&mut s, IVec2::new(3, 5), 9);
            assert_eq!(a, b);
            let c = samples(&mut s, IVec2::new(3, 5), 10);
            assert_ne!(a, c);
            assert!(a.iter().all(|&u| (0.0..1.0).contains(&u)));
        }
    }

    #[test]
    fn stratified_puts_one_sample_in_each_stratum() {
        let mut s = StratifiedSampler::new(4, 4, true, 1);
        let mut seen = [0u32; 16];
        for i in 0..16 {
            s.start_pixel_sample(IVec2::new(0, 0), i, 0);
            let u = s.get_2d();
            let cell = (u.x * 4.0) as usize + 4 * (u.y * 4.0) as usize;
            seen[cell] += 1;
        }
        assert!(seen.iter().all(|&c| c == 1), "{seen:?}");
    }

    #[test]
    fn independent_samples_have_uniform_mean_and_variance() {
        // 1e5 uniform draws: mean 1/2 ± 4σ with σ = sqrt(1/12/n).
        let mut s = IndependentSampler::new(1, 3);
        let n = 100_000u32;
        let mut sum = 0.0f64;
        let mut sum2 = 0.0f64;
        for i in 0..n {
            s.start_pixel_sample(IVec2::new((i % 317) as i32, (i / 317) as i32), i % 8, 0);
            let u = s.get_1d() as f64;
            sum += u;
            sum2 += u * u;
        }
        let mean = sum / n as f64;
        let var = sum2 / n as f64 - mean * mean;
        let sigma = (1.0f64 / 12.0 / n as f64).sqrt();
        assert!((mean - 0.5).abs() < 4.0 * sigma, "mean {mean}");
        assert!((var - 1.0 / 12.0).abs() < 0.002, "var {var}");
    }
}
