//! Samplers: every sample value is a pure function of (seed, pixel, sample index, dimension),
//! so an image is bit-identical for any thread count, tile size, tile order or pass split.
//!
//! `independent` and `stratified` are glint's own hash-based versions of pbrt-v4's; `halton`,
//! `sobol`, `paddedsobol` and `zsobol` follow pbrt-v4's samplers (pixel-to-index mappings,
//! randomizations, spp rules), on Joe–Kuo Sobol' matrices (`sobolmatrices.rs`) and the
//! scramblers and radical inverses of `lowdiscrepancy.rs`.

pub mod halton;
pub mod hash;
pub mod independent;
pub mod lowdiscrepancy;
pub mod paddedsobol;
pub mod sobol;
pub mod sobolmatrices;
pub mod stratified;
pub mod zsobol;

#[cfg(test)]
mod quality_tests;

use crate::desc::{Randomization, SamplerDesc, SamplerKind};
pub use halton::HaltonSampler;
pub use independent::IndependentSampler;
pub use lowdiscrepancy::RandomizeStrategy;
pub use paddedsobol::PaddedSobolSampler;
pub use sobol::SobolSampler;
pub use stratified::StratifiedSampler;
pub use zsobol::ZSobolSampler;

use glam::{IVec2, Vec2};

/// The film resolution `from_desc` assumes (it has none): large enough that no pixel of a
/// realistic image aliases another in the resolution-dependent samplers.
pub const LEGACY_FULL_RESOLUTION: (u32, u32) = (4096, 4096);

/// The closed set of samplers; `start_pixel_sample` positions it, then `get_1d`/`get_2d`
/// consume dimensions in order.
#[derive(Clone, Debug)]
pub enum Sampler {
    Independent(IndependentSampler),
    Stratified(StratifiedSampler),
    Halton(HaltonSampler),
    Sobol(SobolSampler),
    PaddedSobol(PaddedSobolSampler),
    ZSobol(ZSobolSampler),
}

/// The strategy a sampler uses for a requested randomization, and a warning where the
/// request is not available for it (pbrt-v4's defaults: "permutedigits" for halton,
/// "fastowen" for the Sobol' family).
fn resolve_randomization(
    kind: &SamplerKind,
    r: Randomization,
) -> (RandomizeStrategy, Option<String>) {
    let halton = matches!(kind, SamplerKind::Halton);
    match r {
        Randomization::Default if halton => (RandomizeStrategy::PermuteDigits, None),
        Randomization::Default => (RandomizeStrategy::FastOwen, None),
        Randomization::None => (RandomizeStrategy::None, None),
        Randomization::PermuteDigits => (RandomizeStrategy::PermuteDigits, None),
        Randomization::FastOwen if halton => (
            RandomizeStrategy::Owen,
            Some(
                "sampler \"halton\" does not support \"fastowen\" randomization; using \"owen\""
                    .to_string(),
            ),
        ),
        Randomization::FastOwen => (RandomizeStrategy::FastOwen, None),
        Randomization::Owen => (RandomizeStrategy::Owen, None),
    }
}

impl Sampler {
    /// Builds the sampler a description names for a film of `full_res` pixels (the full
    /// resolution, not the crop: halton, sobol and zsobol map pixels to sample indices
    /// with it), with the `--seed` and `--spp` overrides applied as pbrt-v4 applies its
    /// command-line options (before the sampler is made). Returns warnings to report at
    /// the sampler's source location.
    pub fn new(
        d: &SamplerDesc,
        full_res: (u32, u32),
        seed_override: Option<u64>,
        spp_override: Option<u32>,
    ) -> (Sampler, Vec<String>) {
        let seed = seed_override.unwrap_or(d.seed);
        let full_res = (full_res.0.max(1), full_res.1.max(1));
        let mut warnings = Vec::new();
        let (strategy, w) = resolve_randomization(&d.kind, d.randomization);
        warnings.extend(w);
        if d.randomization != Randomization::Default
            && matches!(
                d.kind,
                SamplerKind::Independent | SamplerKind::Stratified { .. }
            )
        {
            warnings.push(format!(
                "sampler {:?} has no randomization; \"randomization\" ignored",
                d.kind
            ));
        }
        let sampler = match &d.kind {
            SamplerKind::Independent => {
                Sampler::Independent(IndependentSampler::new(d.spp.max(1), seed))
            }
            SamplerKind::Stratified {
                x_samples,
                y_samples,
                jitter,
            } => Sampler::Stratified(StratifiedSampler::new(
                (*x_samples).max(1),
                (*y_samples).max(1),
                *jitter,
                seed,
            )),
            SamplerKind::Halton => {
                Sampler::Halton(HaltonSampler::new(d.spp, full_res, strategy, seed))
            }
            SamplerKind::Sobol => {
                Sampler::Sobol(SobolSampler::new(d.spp, full_res, strategy, seed))
            }
            SamplerKind::PaddedSobol => {
                Sampler::PaddedSobol(PaddedSobolSampler::new(d.spp, strategy, seed))
            }
            SamplerKind::ZSobol => {
                Sampler::ZSobol(ZSobolSampler::new(d.spp, full_res, strategy, seed))
            }
        };
        let sampler = match spp_override {
            Some(spp) => {
                let (s, w) = sampler.with_spp_checked(spp.max(1));
                warnings.extend(w);
                s
            }
            None => {
                warnings.extend(sampler.spp_warning(d.spp.max(1)));
                sampler
            }
        };
        (sampler, warnings)
    }

    /// Builds the sampler a description names, assuming a `LEGACY_FULL_RESOLUTION` film.
    /// Prefer [`Sampler::new`], which takes the film's full resolution (pbrt-v4's halton,
    /// sobol and zsobol depend on it) and the `--spp` override.
    pub fn from_desc(d: &SamplerDesc, seed_override: Option<u64>) -> (Sampler, Option<String>) {
        let (s, w) = Sampler::new(d, LEGACY_FULL_RESOLUTION, seed_override, None);
        let w = if w.is_empty() {
            None
        } else {
            Some(w.join("; "))
        };
        (s, w)
    }

    pub fn samples_per_pixel(&self) -> u32 {
        match self {
            Sampler::Independent(s) => s.spp,
            Sampler::Stratified(s) => s.x_samples * s.y_samples,
            Sampler::Halton(s) => s.spp,
            Sampler::Sobol(s) => s.spp,
            Sampler::PaddedSobol(s) => s.spp,
            Sampler::ZSobol(s) => s.samples_per_pixel(),
        }
    }

    /// The pbrt-v4 warning for a requested sample count this sampler handles poorly or
    /// rounds.
    fn spp_warning(&self, requested: u32) -> Option<String> {
        if requested.is_power_of_two() {
            return None;
        }
        match self {
            Sampler::Sobol(_) => Some(format!(
                "non power-of-two sample count {requested} will perform sub-optimally with \
                 the \"sobol\" sampler"
            )),
            Sampler::PaddedSobol(_) => Some(format!(
                "\"paddedsobol\" sampler with a non power-of-two sample count ({requested}) \
                 is sub-optimal"
            )),
            Sampler::ZSobol(s) => Some(format!(
                "rounding {requested} up to the next power of two ({}) for the \"zsobol\" \
                 sampler's samples per pixel",
                s.samples_per_pixel()
            )),
            _ => None,
        }
    }

    /// Overrides the sample count (the `--spp` flag). Stratified samplers keep their
    /// aspect and become `independent` if the count is not a product they can express;
    /// zsobol rounds it up to a power of two. See [`Sampler::with_spp_checked`] for the
    /// warnings.
    pub fn with_spp(self, spp: u32) -> Sampler {
        self.with_spp_checked(spp).0
    }

    /// [`Sampler::with_spp`], also returning pbrt-v4's warning for a count the sampler
    /// rounds (zsobol) or handles sub-optimally (sobol, paddedsobol).
    pub fn with_spp_checked(self, spp: u32) -> (Sampler, Option<String>) {
        let spp = spp.max(1);
        let s = match self {
            Sampler::Independent(s) => Sampler::Independent(IndependentSampler::new(spp, s.seed)),
            Sampler::Stratified(s) => {
                let side = (spp as f64).sqrt().round() as u32;
                if side * side == spp {
                    Sampler::Stratified(StratifiedSampler::new(side, side, s.jitter, s.seed))
                } else {
                    Sampler::Independent(IndependentSampler::new(spp, s.seed))
                }
            }
            Sampler::Halton(s) => {
                Sampler::Halton(HaltonSampler::new(spp, s.full_res, s.randomize, s.seed))
            }
            Sampler::Sobol(s) => {
                Sampler::Sobol(SobolSampler::new(spp, s.full_res, s.randomize, s.seed))
            }
            Sampler::PaddedSobol(s) => {
                Sampler::PaddedSobol(PaddedSobolSampler::new(spp, s.randomize, s.seed))
            }
            Sampler::ZSobol(s) => {
                Sampler::ZSobol(ZSobolSampler::new(spp, s.full_res, s.randomize, s.seed))
            }
        };
        let w = s.spp_warning(spp);
        (s, w)
    }

    #[inline]
    pub fn start_pixel_sample(&mut self, p: IVec2, index: u32, dim: u32) {
        match self {
            Sampler::Independent(s) => s.start_pixel_sample(p, index, dim),
            Sampler::Stratified(s) => s.start_pixel_sample(p, index, dim),
            Sampler::Halton(s) => s.start_pixel_sample(p, index, dim),
            Sampler::Sobol(s) => s.start_pixel_sample(p, index, dim),
            Sampler::PaddedSobol(s) => s.start_pixel_sample(p, index, dim),
            Sampler::ZSobol(s) => s.start_pixel_sample(p, index, dim),
        }
    }

    /// The next dimension. The independent sampler's is a few integer operations and is
    /// inlined at every call; the others, larger, are one call away.
    #[inline(always)]
    pub fn get_1d(&mut self) -> f32 {
        match self {
            Sampler::Independent(s) => s.get_1d(),
            _ => self.get_1d_other(),
        }
    }

    #[inline]
    fn get_1d_other(&mut self) -> f32 {
        match self {
            Sampler::Independent(s) => s.get_1d(),
            Sampler::Stratified(s) => s.get_1d(),
            Sampler::Halton(s) => s.get_1d(),
            Sampler::Sobol(s) => s.get_1d(),
            Sampler::PaddedSobol(s) => s.get_1d(),
            Sampler::ZSobol(s) => s.get_1d(),
        }
    }

    /// The next two dimensions (inlined for the independent sampler, as `get_1d`).
    #[inline(always)]
    pub fn get_2d(&mut self) -> Vec2 {
        match self {
            Sampler::Independent(s) => s.get_2d(),
            _ => self.get_2d_other(),
        }
    }

    #[inline]
    fn get_2d_other(&mut self) -> Vec2 {
        match self {
            Sampler::Independent(s) => s.get_2d(),
            Sampler::Stratified(s) => s.get_2d(),
            Sampler::Halton(s) => s.get_2d(),
            Sampler::Sobol(s) => s.get_2d(),
            Sampler::PaddedSobol(s) => s.get_2d(),
            Sampler::ZSobol(s) => s.get_2d(),
        }
    }

    /// The 2-D sample for the film position inside the pixel (halton and sobol take it
    /// from their image-scaled first two dimensions; the others draw a 2-D sample).
    #[inline]
    pub fn get_pixel_2d(&mut self) -> Vec2 {
        match self {
            Sampler::Halton(s) => s.get_pixel_2d(),
            Sampler::Sobol(s) => s.get_pixel_2d(),
            _ => self.get_2d(),
        }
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
    fn independent_dimension_pairs_are_uniform_and_uncorrelated() {
        // Consecutive dimensions of one pixel sample, and the same dimension of consecutive
        // sample indices, must look like independent uniform pairs: χ² on a 16×16 grid and
        // a Pearson correlation within 4σ of 0 (σ ≈ 1/√n for independent variables).
        let mut s = IndependentSampler::new(64, 11);
        let n = 65_536usize;
        for (name, first_dim, across_index) in [
            ("dims 0,1", 0u32, false),
            ("dims 6,7", 6, false),
            ("index i,i+1", 3, true),
        ] {
            let grid = 16;
            let mut obs = vec![0.0f64; grid * grid];
            let (mut sx, mut sy, mut sxy, mut sxx, mut syy) = (0.0, 0.0, 0.0, 0.0, 0.0);
            for k in 0..n {
                let p = IVec2::new((k % 97) as i32, (k / 97 % 89) as i32);
                let index = (k / (97 * 89)) as u32 * 2;
                s.start_pixel_sample(p, index, first_dim);
                let (x, y) = if across_index {
                    let x = s.get_1d();
                    s.start_pixel_sample(p, index + 1, first_dim);
                    (x, s.get_1d())
                } else {
                    let u = s.get_2d();
                    (u.x, u.y)
                };
                let (i, j) = ((x * grid as f32) as usize, (y * grid as f32) as usize);
                obs[j * grid + i] += 1.0;
                let (x, y) = (x as f64 - 0.5, y as f64 - 0.5);
                (sx, sy, sxy, sxx, syy) = (sx + x, sy + y, sxy + x * y, sxx + x * x, syy + y * y);
            }
            let exp = vec![n as f64 / (grid * grid) as f64; grid * grid];
            let r = crate::math::chi2::chi2_test(&obs, &exp, 5.0);
            assert!(r.passes(0.01), "{name}: {r:?}");
            let nf = n as f64;
            let cov = sxy / nf - (sx / nf) * (sy / nf);
            let corr =
                cov / ((sxx / nf - (sx / nf).powi(2)) * (syy / nf - (sy / nf).powi(2))).sqrt();
            assert!(corr.abs() < 4.0 / nf.sqrt(), "{name}: correlation {corr}");
        }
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
