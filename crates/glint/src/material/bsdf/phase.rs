//! The Henyey–Greenstein phase function (pbrt-v4 `HGPhaseFunction`), for the medium
//! between the layers of coated materials. pbrt-v4 convention: `wo` and `wi` both point
//! away from the scattering point, so forward scattering (g > 0) favours wi ≈ −wo.

use crate::math::{safe_sqrt, Frame, INV_4PI, PI};
use glam::{Vec2, Vec3};

#[inline]
pub fn henyey_greenstein(cos_theta: f32, g: f32) -> f32 {
    let g = g.clamp(-0.99, 0.99);
    let denom = 1.0 + g * g + 2.0 * g * cos_theta;
    INV_4PI * (1.0 - g * g) / (denom * safe_sqrt(denom))
}

#[derive(Clone, Copy, Debug)]
pub struct HgPhase {
    pub g: f32,
}

impl HgPhase {
    #[inline]
    pub fn p(&self, wo: Vec3, wi: Vec3) -> f32 {
        henyey_greenstein(wo.dot(wi), self.g)
    }
    #[inline]
    pub fn pdf(&self, wo: Vec3, wi: Vec3) -> f32 {
        self.p(wo, wi)
    }
    /// Returns (wi, p = pdf).
    #[inline]
    pub fn sample_p(&self, wo: Vec3, u: Vec2) -> (Vec3, f32) {
        let g = self.g.clamp(-0.99, 0.99);
        let cos_theta = if g.abs() < 1e-3 {
            1.0 - 2.0 * u.x
        } else {
            let s = (1.0 - g * g) / (1.0 + g - 2.0 * g * u.x);
            -1.0 / (2.0 * g) * (1.0 + g * g - s * s)
        };
        let cos_theta = cos_theta.clamp(-1.0, 1.0);
        let sin_theta = safe_sqrt(1.0 - cos_theta * cos_theta);
        let phi = 2.0 * PI * u.y;
        let f = Frame::from_z(wo);
        let wi = f
            .from_local(Vec3::new(
                sin_theta * phi.cos(),
                sin_theta * phi.sin(),
                cos_theta,
            ))
            .normalize();
        (wi, henyey_greenstein(cos_theta, g))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hg_is_normalised_and_sampling_matches_its_mean_cosine() {
        for g in [-0.7f32, 0.0, 0.3, 0.9] {
            // ∫ p dω = 2π ∫ p(cos) dcos (midpoint rule, smooth integrand).
            let n = 20000;
            let mut s = 0.0f64;
            for i in 0..n {
                let c = -1.0 + 2.0 * (i as f64 + 0.5) / n as f64;
                s += henyey_greenstein(c as f32, g) as f64 * 2.0 / n as f64;
            }
            s *= 2.0 * std::f64::consts::PI;
            assert!((s - 1.0).abs() < 1e-3, "g {g}: ∫p = {s}");
            // E[wo·wi] = −g for this convention; sd of the mean ≤ 1/√m.
            let ph = HgPhase { g };
            let wo = Vec3::new(0.3, -0.2, 0.9).normalize();
            let mut rng = crate::material::bsdf::rng::Pcg32::new(3, 4);
            let m = 200_000;
            let mut mean = 0.0f64;
            for _ in 0..m {
                let (wi, pdf) = ph.sample_p(wo, Vec2::new(rng.uniform(), rng.uniform()));
                assert!((pdf - ph.pdf(wo, wi)).abs() <= 1e-3 * pdf.max(1.0));
                mean += wo.dot(wi) as f64;
            }
            mean /= m as f64;
            assert!(
                (mean + g as f64).abs() < 5.0 / (m as f64).sqrt(),
                "g {g}: mean {mean}"
            );
        }
    }
}
