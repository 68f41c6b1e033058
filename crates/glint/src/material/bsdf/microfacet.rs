//! The Trowbridge–Reitz (GGX) microfacet distribution exactly as pbrt-v4 writes it
//! (`TrowbridgeReitzDistribution`, util/scattering.h): anisotropic D(ωm), Smith Λ, the
//! height-correlated masking–shadowing G, the distribution of visible normals D_ω(ωm) and
//! its sampling (Heitz 2018, "Sampling the GGX Distribution of Visible Normals").

use crate::math::{lerp, safe_sqrt, PI};
use glam::{Vec2, Vec3};

/// Local-frame trigonometry (z = normal), pbrt-v4 names.
#[inline]
pub fn cos2_theta(w: Vec3) -> f32 {
    w.z * w.z
}
#[inline]
pub fn sin2_theta(w: Vec3) -> f32 {
    (1.0 - cos2_theta(w)).max(0.0)
}
#[inline]
pub fn tan2_theta(w: Vec3) -> f32 {
    sin2_theta(w) / cos2_theta(w)
}
#[inline]
pub fn cos_phi(w: Vec3) -> f32 {
    let s = sin2_theta(w).sqrt();
    if s == 0.0 {
        1.0
    } else {
        (w.x / s).clamp(-1.0, 1.0)
    }
}
#[inline]
pub fn sin_phi(w: Vec3) -> f32 {
    let s = sin2_theta(w).sqrt();
    if s == 0.0 {
        0.0
    } else {
        (w.y / s).clamp(-1.0, 1.0)
    }
}

/// Mirror `wo` about `n` (pbrt-v4 `Reflect`).
#[inline]
pub fn reflect(wo: Vec3, n: Vec3) -> Vec3 {
    -wo + 2.0 * wo.dot(n) * n
}

/// `n` flipped into the hemisphere of `v`.
#[inline]
pub fn face_forward(n: Vec3, v: Vec3) -> Vec3 {
    if n.dot(v) < 0.0 {
        -n
    } else {
        n
    }
}

/// Uniform point on the unit disk by the polar map (pbrt-v4 `SampleUniformDiskPolar`).
#[inline]
fn sample_uniform_disk_polar(u: Vec2) -> Vec2 {
    let r = u.x.sqrt();
    let theta = 2.0 * PI * u.y;
    Vec2::new(r * theta.cos(), r * theta.sin())
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrowbridgeReitz {
    pub alpha_x: f32,
    pub alpha_y: f32,
}

impl TrowbridgeReitz {
    /// A perfectly smooth surface (α = 0): every BxDF using it is a Dirac delta.
    pub const SMOOTH: TrowbridgeReitz = TrowbridgeReitz {
        alpha_x: 0.0,
        alpha_y: 0.0,
    };

    /// α along the tangent (x) and bitangent (y). When the surface is rough at all, a
    /// vanishing α on one axis is raised to 1e-4 so that D stays finite (pbrt-v4 would
    /// divide by zero there).
    pub fn new(alpha_x: f32, alpha_y: f32) -> TrowbridgeReitz {
        let (mut ax, mut ay) = (alpha_x.max(0.0), alpha_y.max(0.0));
        if ax.max(ay) >= 1e-3 {
            ax = ax.max(1e-4);
            ay = ay.max(1e-4);
        }
        TrowbridgeReitz {
            alpha_x: ax,
            alpha_y: ay,
        }
    }

    /// From pbrt-v4's "uroughness"/"vroughness" and "remaproughness".
    pub fn from_roughness(u: f32, v: f32, remap: bool) -> TrowbridgeReitz {
        if remap {
            TrowbridgeReitz::new(Self::roughness_to_alpha(u), Self::roughness_to_alpha(v))
        } else {
            TrowbridgeReitz::new(u, v)
        }
    }

    /// pbrt-v4's perceptual-roughness remap: α = √r.
    #[inline]
    pub fn roughness_to_alpha(r: f32) -> f32 {
        r.max(0.0).sqrt()
    }

    /// Below α = 10⁻³ the lobe is treated as a delta.
    #[inline]
    pub fn effectively_smooth(&self) -> bool {
        self.alpha_x.max(self.alpha_y) < 1e-3
    }

    /// The microfacet normal distribution D(ωm), normalised so ∫ D cos θm dωm = 1.
    #[inline]
    pub fn d(&self, wm: Vec3) -> f32 {
        let tan2 = tan2_theta(wm);
        if tan2.is_infinite() || tan2.is_nan() {
            return 0.0;
        }
        let cos4 = cos2_theta(wm) * cos2_theta(wm);
        if cos4 < 1e-16 {
            return 0.0;
        }
        let (cp, sp) = (cos_phi(wm), sin_phi(wm));
        let e = tan2
            * (cp * cp / (self.alpha_x * self.alpha_x) + sp * sp / (self.alpha_y * self.alpha_y));
        1.0 / (PI * self.alpha_x * self.alpha_y * cos4 * (1.0 + e) * (1.0 + e))
    }

    /// Smith's auxiliary function Λ(ω).
    #[inline]
    pub fn lambda(&self, w: Vec3) -> f32 {
        let tan2 = tan2_theta(w);
        if tan2.is_infinite() || tan2.is_nan() {
            return 0.0;
        }
        let (cp, sp) = (cos_phi(w) * self.alpha_x, sin_phi(w) * self.alpha_y);
        let alpha2 = cp * cp + sp * sp;
        ((1.0 + alpha2 * tan2).sqrt() - 1.0) / 2.0
    }

    #[inline]
    pub fn g1(&self, w: Vec3) -> f32 {
        1.0 / (1.0 + self.lambda(w))
    }

    /// Height-correlated masking–shadowing.
    #[inline]
    pub fn g(&self, wo: Vec3, wi: Vec3) -> f32 {
        1.0 / (1.0 + self.lambda(wo) + self.lambda(wi))
    }

    /// The distribution of normals visible from ω: G1(ω)/|cos θ| · D(ωm) · max(0, ω·ωm),
    /// with ω mirrored to the upper hemisphere as `sample_wm` does. (pbrt-v4 writes
    /// |ω·ωm|; the two differ only for back-facing ωm, which its BxDFs never query.)
    #[inline]
    pub fn d_visible(&self, w: Vec3, wm: Vec3) -> f32 {
        let c = w.dot(wm) * w.z.signum();
        if c <= 0.0 {
            return 0.0;
        }
        self.g1(w) / w.z.abs() * self.d(wm) * c
    }

    /// The density of `sample_wm(w, ·)` with respect to solid angle of ωm.
    #[inline]
    pub fn pdf(&self, w: Vec3, wm: Vec3) -> f32 {
        self.d_visible(w, wm)
    }

    /// Samples a visible normal as seen from `w` (either hemisphere); the result is always
    /// in the upper hemisphere, as in pbrt-v4.
    #[inline]
    pub fn sample_wm(&self, w: Vec3, u: Vec2) -> Vec3 {
        // Stretch to the hemispherical configuration.
        let mut wh = Vec3::new(self.alpha_x * w.x, self.alpha_y * w.y, w.z).normalize();
        if wh.z < 0.0 {
            wh = -wh;
        }
        let t1 = if wh.z < 0.99999 {
            Vec3::Z.cross(wh).normalize()
        } else {
            Vec3::X
        };
        let t2 = wh.cross(t1);
        let mut p = sample_uniform_disk_polar(u);
        // Warp the projected hemisphere for visibility.
        let h = (1.0 - p.x * p.x).sqrt();
        p.y = lerp((1.0 + wh.z) / 2.0, h, p.y);
        let pz = safe_sqrt(1.0 - p.length_squared());
        let nh = p.x * t1 + p.y * t2 + pz * wh;
        // Back to the ellipsoid configuration.
        Vec3::new(self.alpha_x * nh.x, self.alpha_y * nh.y, nh.z.max(1e-6)).normalize()
    }

    /// pbrt-v4 "regularize": α below 0.3 is doubled and clamped to [0.1, 0.3].
    pub fn regularize(&mut self) {
        if self.alpha_x < 0.3 {
            self.alpha_x = (2.0 * self.alpha_x).clamp(0.1, 0.3);
        }
        if self.alpha_y < 0.3 {
            self.alpha_y = (2.0 * self.alpha_y).clamp(0.1, 0.3);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::material::bsdf::rng::Pcg32;

    fn sphere_dir(theta: f32, phi: f32) -> Vec3 {
        Vec3::new(
            theta.sin() * phi.cos(),
            theta.sin() * phi.sin(),
            theta.cos(),
        )
    }

    /// ∫ D(ωm) cos θm dωm = 1 and ∫ D_ω(ωm) dωm = 1 (the projected-area identities),
    /// by midpoint quadrature over the hemisphere in (cos θ, φ); the quadrature error of
    /// the smooth integrand at this resolution is far below the 1e-2 bound.
    #[test]
    fn distribution_and_visible_normals_are_normalised() {
        for &(ax, ay) in &[(0.3f32, 0.3f32), (0.7, 0.7), (0.2, 0.5)] {
            let d = TrowbridgeReitz::new(ax, ay);
            let wo = sphere_dir(0.9, 0.4);
            let (nt, np) = (2000, 200);
            let (mut s1, mut s2) = (0.0f64, 0.0f64);
            for i in 0..nt {
                // Substitution cos θ = 1 − t², dcos θ = 2t dt resolves the peak at θ = 0.
                let t = (i as f64 + 0.5) / nt as f64;
                let c = 1.0 - t * t;
                let theta = c.acos() as f32;
                for j in 0..np {
                    let phi = (2.0 * std::f64::consts::PI * (j as f64 + 0.5) / np as f64) as f32;
                    let wm = sphere_dir(theta, phi);
                    let w = 2.0 * t / nt as f64 * 2.0 * std::f64::consts::PI / np as f64;
                    s1 += d.d(wm) as f64 * c * w;
                    s2 += d.d_visible(wo, wm) as f64 * w;
                }
            }
            assert!(
                (s1 - 1.0).abs() < 1e-2,
                "∫D cos = {s1} for α = ({ax}, {ay})"
            );
            assert!((s2 - 1.0).abs() < 1e-2, "∫D_ω = {s2} for α = ({ax}, {ay})");
        }
    }

    #[test]
    fn sampled_visible_normals_face_the_viewer() {
        let d = TrowbridgeReitz::new(0.5, 0.2);
        let mut rng = Pcg32::new(7, 0);
        for _ in 0..10000 {
            let w = sphere_dir(rng.uniform() * 3.1, rng.uniform() * std::f32::consts::TAU);
            let wm = d.sample_wm(w, Vec2::new(rng.uniform(), rng.uniform()));
            assert!(wm.z > 0.0 && (wm.length() - 1.0).abs() < 1e-4);
            assert!(w.dot(wm) * w.z.signum() >= -1e-4, "w {w} wm {wm}");
        }
    }

    #[test]
    fn smoothness_remap_and_regularize() {
        assert!(TrowbridgeReitz::SMOOTH.effectively_smooth());
        assert!(TrowbridgeReitz::new(0.0, 5e-4).effectively_smooth());
        assert!(!TrowbridgeReitz::new(0.0, 0.5).effectively_smooth());
        assert_eq!(TrowbridgeReitz::roughness_to_alpha(0.25), 0.5);
        let mut d = TrowbridgeReitz::new(0.01, 0.2);
        d.regularize();
        assert_eq!((d.alpha_x, d.alpha_y), (0.1, 0.3));
        let mut d = TrowbridgeReitz::new(0.5, 0.12);
        d.regularize();
        assert_eq!((d.alpha_x, d.alpha_y), (0.5, 0.24));
    }
}
