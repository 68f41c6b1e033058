//! Homogeneous media (pbrt-v4 `HomogeneousMedium`): constant absorption σ_a, scattering
//! σ_s, Henyey–Greenstein phase function and emission, so transmittance is exactly
//! exp(−σ_t d) per channel.
//!
//! Distances are sampled in RGB by spectral MIS over the channels (the one-sample
//! balance heuristic; Miller, Georgiev & Jarosz 2019 §5, as Mitsuba 3's volpath does): a
//! channel c is picked uniformly and t drawn from σ_t[c] exp(−σ_t[c] t); the event is then
//! weighted by the average density of the three channel strategies, which keeps a
//! chromatic medium unbiased and its weights bounded. pbrt-v4 samples one hero
//! wavelength's majorant instead; both estimate the same transport.

use super::MediumEvent;
use crate::material::bsdf::phase::HgPhase;
use crate::math::Rgb;

#[derive(Clone, Debug)]
pub struct HomogeneousMedium {
    pub sigma_a: Rgb,
    pub sigma_s: Rgb,
    pub sigma_t: Rgb,
    pub phase: HgPhase,
    pub le: Rgb,
}

#[inline]
fn exp_neg(sigma: Rgb, d: f32) -> Rgb {
    // σ = 0 over an infinite distance is 1, not NaN.
    sigma.map(|s| if s == 0.0 { 1.0 } else { (-s * d).exp() })
}

impl HomogeneousMedium {
    pub fn new(sigma_a: Rgb, sigma_s: Rgb, g: f32, le: Rgb) -> HomogeneousMedium {
        let sigma_a = sigma_a.map(|v| v.max(0.0));
        let sigma_s = sigma_s.map(|v| v.max(0.0));
        HomogeneousMedium {
            sigma_a,
            sigma_s,
            sigma_t: sigma_a + sigma_s,
            phase: HgPhase { g },
            le: le.map(|v| v.max(0.0)),
        }
    }

    #[inline]
    pub fn transmittance(&self, d: f32) -> Rgb {
        exp_neg(self.sigma_t, d)
    }

    pub fn sample(&self, d: f32, u_channel: f32, u: f32) -> MediumEvent {
        let st = self.sigma_t;
        let c = ((u_channel * 3.0) as usize).min(2);
        let t = if st[c] > 0.0 {
            -(1.0 - u).ln() / st[c]
        } else {
            f32::INFINITY
        };
        if t < d {
            let tr = exp_neg(st, t);
            // Mean over channels of σ_t[k] exp(−σ_t[k] t).
            let pdf = (st * tr).average();
            if pdf > 0.0 {
                return MediumEvent::Scatter {
                    t,
                    weight: self.sigma_s * tr / pdf,
                };
            }
        }
        let tr = exp_neg(st, d);
        let p = tr.average();
        MediumEvent::Pass {
            weight: if p > 0.0 { tr / p } else { Rgb::BLACK },
        }
    }

    /// ∫₀ᵈ exp(−σ_t t) σ_a Le dt = σ_a Le (1 − exp(−σ_t d)) / σ_t per channel.
    pub fn emission(&self, d: f32) -> Rgb {
        if self.le.is_black() {
            return Rgb::BLACK;
        }
        let mut out = Rgb::BLACK;
        for c in 0..3 {
            let (a, t) = (self.sigma_a[c], self.sigma_t[c]);
            out[c] = if t > 0.0 {
                a * self.le[c] * (-(-t * d).exp_m1()) / t
            } else {
                0.0
            };
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// SplitMix64 uniform numbers.
    fn uniforms(seed: u64) -> impl FnMut() -> f32 {
        let mut s = seed;
        move || {
            s = s.wrapping_add(0x9e37_79b9_7f4a_7c15);
            let mut z = s;
            z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
            z ^= z >> 31;
            (z >> 40) as f32 / (1u64 << 24) as f32
        }
    }

    /// E[weight · 1{scatter before s}] = ∫₀ˢ σ_s T(t) dt = σ_s (1 − e^{−σ_t s}) / σ_t, and
    /// E[weight · 1{pass}] = T(d), per channel, for a chromatic medium: the channel MIS
    /// leaves both unbiased.
    #[test]
    fn distance_sampling_is_unbiased_per_channel() {
        let m = HomogeneousMedium::new(
            Rgb::new(0.2, 0.0, 1.5),
            Rgb::new(0.5, 1.0, 0.1),
            0.3,
            Rgb::BLACK,
        );
        let (d, s) = (2.0f32, 0.7f32);
        let n = 400_000;
        let mut next = uniforms(7);
        let (mut scat, mut scat2, mut pass, mut pass2) =
            ([0.0f64; 3], [0.0f64; 3], [0.0f64; 3], [0.0f64; 3]);
        for _ in 0..n {
            let (uc, u) = (next(), next());
            match m.sample(d, uc, u) {
                MediumEvent::Scatter { t, weight } => {
                    if t < s {
                        for c in 0..3 {
                            scat[c] += weight[c] as f64;
                            scat2[c] += (weight[c] as f64).powi(2);
                        }
                    }
                }
                MediumEvent::Pass { weight } => {
                    for c in 0..3 {
                        pass[c] += weight[c] as f64;
                        pass2[c] += (weight[c] as f64).powi(2);
                    }
                }
            }
        }
        for c in 0..3 {
            let st = m.sigma_t[c] as f64;
            let exact_scat = m.sigma_s[c] as f64 * (1.0 - (-st * s as f64).exp()) / st;
            let exact_pass = (-st * d as f64).exp();
            for (name, sum, sum2, exact) in [
                ("scatter", scat[c], scat2[c], exact_scat),
                ("pass", pass[c], pass2[c], exact_pass),
            ] {
                let mean = sum / n as f64;
                let se = ((sum2 / n as f64 - mean * mean).max(0.0) / n as f64).sqrt();
                println!("channel {c} {name}: {mean:.5} ± {se:.5}, exact {exact:.5}");
                assert!(
                    (mean - exact).abs() <= 4.0 * se + 1e-9,
                    "channel {c} {name}: {mean} ± {se} vs {exact}"
                );
            }
        }
    }

    #[test]
    fn transmittance_and_emission_are_exact() {
        let m = HomogeneousMedium::new(
            Rgb::new(0.5, 0.0, 2.0),
            Rgb::new(0.5, 0.0, 0.0),
            0.0,
            Rgb::new(1.0, 2.0, 3.0),
        );
        let t = m.transmittance(1.5);
        assert!((t.r - (-1.5f32).exp()).abs() < 1e-6 && t.g == 1.0);
        assert!((t.b - (-3.0f32).exp()).abs() < 1e-6);
        let e = m.emission(f32::INFINITY);
        // σ_a Le / σ_t for an unbounded segment; nothing where σ_a = 0.
        assert!((e.r - 0.5).abs() < 1e-6 && e.g == 0.0 && (e.b - 3.0).abs() < 1e-6);
    }
}
