//! Fresnel equations and Snell's law (pbrt-v4 §9.3, §9.5).

use crate::math::Rgb;
use glam::Vec3;

/// Unpolarised Fresnel reflectance of a dielectric interface. `cos_i` is measured against
/// the normal on the side of relative index `eta` = η_t/η_i; a negative `cos_i` means the
/// light arrives from inside. Returns 1 under total internal reflection.
#[inline]
pub fn fr_dielectric(cos_i: f32, eta: f32) -> f32 {
    let (mut c, mut e) = (cos_i.clamp(-1.0, 1.0), eta);
    if c < 0.0 {
        e = 1.0 / e;
        c = -c;
    }
    let sin2_t = (1.0 - c * c) / (e * e);
    if sin2_t >= 1.0 {
        return 1.0;
    }
    let cos_t = (1.0 - sin2_t).max(0.0).sqrt();
    let r_parl = (e * c - cos_t) / (e * c + cos_t);
    let r_perp = (c - e * cos_t) / (c + e * cos_t);
    (r_parl * r_parl + r_perp * r_perp) / 2.0
}

/// Fresnel reflectance of a conductor with complex index η + ik (pbrt-v4 `FrComplex`).
#[inline]
pub fn fr_complex(cos_i: f32, eta: f32, k: f32) -> f32 {
    // Complex arithmetic in f64 keeps the grazing-angle terms accurate.
    #[derive(Clone, Copy)]
    struct C(f64, f64);
    impl C {
        fn add(self, o: C) -> C {
            C(self.0 + o.0, self.1 + o.1)
        }
        fn sub(self, o: C) -> C {
            C(self.0 - o.0, self.1 - o.1)
        }
        fn mul(self, o: C) -> C {
            C(self.0 * o.0 - self.1 * o.1, self.0 * o.1 + self.1 * o.0)
        }
        fn norm(self) -> f64 {
            self.0 * self.0 + self.1 * self.1
        }
        fn sqrt(self) -> C {
            // Principal branch.
            let n = self.norm().sqrt();
            if n == 0.0 {
                return C(0.0, 0.0);
            }
            let t1 = (0.5 * (n + self.0.abs())).sqrt();
            let t2 = 0.5 * self.1 / t1;
            if self.0 >= 0.0 {
                C(t1, t2)
            } else {
                C(t2.abs(), t1.copysign(self.1))
            }
        }
    }
    let c = (cos_i as f64).clamp(0.0, 1.0);
    let e = C(eta as f64, k as f64);
    let sin2_i = 1.0 - c * c;
    // sin²θt = sin²θi / η² (a real over a complex: one division).
    let e2 = e.mul(e);
    let s = sin2_i / e2.norm();
    let sin2_t = C(e2.0 * s, -e2.1 * s);
    let cos_t = C(1.0, 0.0).sub(sin2_t).sqrt();
    let ci = C(c, 0.0);
    // Only |r|² is needed and |a/b|² = |a|²/|b|²: the two reflection coefficients'
    // squared norms over one common denominator, instead of two complex divisions.
    let (ec, ect) = (e.mul(ci), e.mul(cos_t));
    let (parl_n, parl_d) = (ec.sub(cos_t).norm(), ec.add(cos_t).norm());
    let (perp_n, perp_d) = (ci.sub(ect).norm(), ci.add(ect).norm());
    ((parl_n * perp_d + perp_n * parl_d) / (2.0 * parl_d * perp_d)) as f32
}

#[inline]
pub fn fr_complex_rgb(cos_i: f32, eta: Rgb, k: Rgb) -> Rgb {
    Rgb::new(
        fr_complex(cos_i, eta.r, k.r),
        fr_complex(cos_i, eta.g, k.g),
        fr_complex(cos_i, eta.b, k.b),
    )
}

/// Refracts `wi` through the surface with normal `n` and relative index `eta` (pbrt-v4
/// `Refract`). Returns the transmitted direction and the relative index actually crossed
/// (η or 1/η), or `None` under total internal reflection.
#[inline]
pub fn refract(wi: Vec3, n: Vec3, eta: f32) -> Option<(Vec3, f32)> {
    let mut cos_i = n.dot(wi);
    let (mut e, mut n) = (eta, n);
    if cos_i < 0.0 {
        e = 1.0 / e;
        cos_i = -cos_i;
        n = -n;
    }
    let sin2_i = (1.0 - cos_i * cos_i).max(0.0);
    let sin2_t = sin2_i / (e * e);
    if sin2_t >= 1.0 {
        return None;
    }
    let cos_t = (1.0 - sin2_t).sqrt();
    Some((-wi / e + (cos_i / e - cos_t) * n, e))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dielectric_fresnel_known_values_and_tir() {
        // Normal incidence: ((η−1)/(η+1))² = 0.04 for η = 1.5, from either side.
        assert!((fr_dielectric(1.0, 1.5) - 0.04).abs() < 1e-6);
        assert!((fr_dielectric(-1.0, 1.5) - 0.04).abs() < 1e-6);
        // Beyond the critical angle asin(1/1.5) = 41.8° inside glass: total reflection.
        let inside_cos = -(50f32.to_radians().cos());
        assert_eq!(fr_dielectric(inside_cos, 1.5), 1.0);
        assert!(refract(
            Vec3::new(50f32.to_radians().sin(), 0.0, inside_cos),
            Vec3::Z,
            1.5
        )
        .is_none());
        // Just inside the critical angle there is transmission.
        let c = -(40f32.to_radians().cos());
        assert!(fr_dielectric(c, 1.5) < 1.0);
    }

    #[test]
    fn snell_law_holds() {
        let theta_i = 30f32.to_radians();
        let wi = Vec3::new(theta_i.sin(), 0.0, theta_i.cos());
        let (wt, etap) = refract(wi, Vec3::Z, 1.5).unwrap();
        assert_eq!(etap, 1.5);
        let sin_t = (wt.x * wt.x + wt.y * wt.y).sqrt();
        assert!((theta_i.sin() - 1.5 * sin_t).abs() < 1e-6);
        assert!(wt.z < 0.0 && (wt.length() - 1.0).abs() < 1e-6);
    }

    #[test]
    fn conductor_fresnel_matches_closed_form_at_normal_incidence() {
        // R(0) = ((η−1)² + k²)/((η+1)² + k²).
        let (eta, k) = (0.15f32, 4.0f32);
        let want = ((eta - 1.0).powi(2) + k * k) / ((eta + 1.0).powi(2) + k * k);
        assert!((fr_complex(1.0, eta, k) - want).abs() < 1e-6);
        assert!((want - 0.9654).abs() < 1e-4); // the value the Whitted reference quotes
        assert!((fr_complex(1e-4, eta, k) - 1.0).abs() < 1e-2);
        // k = 0 reduces to the dielectric formula.
        assert!((fr_complex(0.7, 1.5, 0.0) - fr_dielectric(0.7, 1.5)).abs() < 1e-6);
    }

    /// At every angle, against the real-arithmetic closed form of the conductor Fresnel
    /// equations (Born & Wolf; e.g. Cook & Torrance 1982): with a² + b² =
    /// √((η² − k² − sin²θ)² + 4η²k²) and a² = (a² + b² + η² − k² − sin²θ)/2,
    /// Rs = (a²+b² − 2a cosθ + cos²θ)/(a²+b² + 2a cosθ + cos²θ) and
    /// Rp = Rs · ((a²+b²)cos²θ − 2a cosθ sin²θ + sin⁴θ)/((a²+b²)cos²θ + 2a cosθ sin²θ + sin⁴θ).
    #[test]
    fn conductor_fresnel_matches_the_real_closed_form_at_all_angles() {
        let closed = |c: f64, eta: f64, k: f64| {
            let s2 = 1.0 - c * c;
            let t = eta * eta - k * k - s2;
            let ab2 = (t * t + 4.0 * eta * eta * k * k).sqrt();
            let a = (0.5 * (ab2 + t)).max(0.0).sqrt();
            let rs = (ab2 - 2.0 * a * c + c * c) / (ab2 + 2.0 * a * c + c * c);
            let rp = rs * (ab2 * c * c - 2.0 * a * c * s2 + s2 * s2)
                / (ab2 * c * c + 2.0 * a * c * s2 + s2 * s2);
            (rs + rp) / 2.0
        };
        let mut checked = 0;
        for &(eta, k) in &[
            (0.2, 3.9),
            (1.1, 2.4),
            (0.15, 4.0),
            (2.5, 0.3),
            (1.5, 0.0),
            (0.5, 0.0),
        ] {
            for i in 0..=200 {
                let c = i as f64 / 200.0;
                let (got, want) = (
                    fr_complex(c as f32, eta as f32, k as f32) as f64,
                    closed(c, eta, k),
                );
                assert!(
                    (got - want).abs() < 2e-6,
                    "cos {c} eta {eta} k {k}: {got} vs {want}"
                );
                checked += 1;
            }
        }
        assert_eq!(checked, 6 * 201);
    }
}
