//! Layered BSDFs (pbrt-v4 `LayeredBxDF`, two-sided): a dielectric interface on top of a
//! base BxDF with an optional homogeneous medium (albedo, HG asymmetry g, thickness)
//! between them, evaluated stochastically by random walks between the layers. f and pdf
//! draw their random numbers from a PCG32 seeded by hashes of their arguments, so both are
//! pure functions; `sample_f` returns a path throughput and path pdf
//! (`pdf_is_proportional`: use `pdf()` for MIS).

use super::rng::{hash_dir, hash_samples, Pcg32};
use super::{
    same_hemisphere, BsdfSample, BxdfFlags, ConductorBxdf, DielectricBxdf, DiffuseBxdf, HgPhase,
    TransportMode,
};
use crate::math::{lerp, sampling::power_heuristic, Rgb, INV_4PI};
use glam::{Vec2, Vec3};

/// pbrt-v4 `GetOptions().seed` (default 0).
const SEED: u64 = 0;

/// One interface of a layered BxDF.
pub trait Layer: Copy {
    fn flags(&self) -> BxdfFlags;
    fn f(&self, wo: Vec3, wi: Vec3, mode: TransportMode) -> Rgb;
    fn sample_f(
        &self,
        wo: Vec3,
        uc: f32,
        u: Vec2,
        mode: TransportMode,
        sf: BxdfFlags,
    ) -> Option<BsdfSample>;
    fn pdf(&self, wo: Vec3, wi: Vec3, mode: TransportMode, sf: BxdfFlags) -> f32;
    /// pbrt-v4 `Regularize` (only microfacet layers change).
    fn regularize(&mut self) {}
}

impl Layer for DielectricBxdf {
    fn flags(&self) -> BxdfFlags {
        DielectricBxdf::flags(self)
    }
    fn f(&self, wo: Vec3, wi: Vec3, mode: TransportMode) -> Rgb {
        DielectricBxdf::f(self, wo, wi, mode)
    }
    fn sample_f(
        &self,
        wo: Vec3,
        uc: f32,
        u: Vec2,
        m: TransportMode,
        sf: BxdfFlags,
    ) -> Option<BsdfSample> {
        DielectricBxdf::sample_f(self, wo, uc, u, m, sf)
    }
    fn pdf(&self, wo: Vec3, wi: Vec3, _m: TransportMode, sf: BxdfFlags) -> f32 {
        DielectricBxdf::pdf(self, wo, wi, sf)
    }
    fn regularize(&mut self) {
        self.distrib.regularize();
    }
}

impl Layer for DiffuseBxdf {
    fn flags(&self) -> BxdfFlags {
        DiffuseBxdf::flags(self)
    }
    fn f(&self, wo: Vec3, wi: Vec3, _m: TransportMode) -> Rgb {
        DiffuseBxdf::f(self, wo, wi)
    }
    fn sample_f(
        &self,
        wo: Vec3,
        _uc: f32,
        u: Vec2,
        _m: TransportMode,
        sf: BxdfFlags,
    ) -> Option<BsdfSample> {
        DiffuseBxdf::sample_f(self, wo, u, sf)
    }
    fn pdf(&self, wo: Vec3, wi: Vec3, _m: TransportMode, sf: BxdfFlags) -> f32 {
        DiffuseBxdf::pdf(self, wo, wi, sf)
    }
}

impl Layer for ConductorBxdf {
    fn flags(&self) -> BxdfFlags {
        ConductorBxdf::flags(self)
    }
    fn f(&self, wo: Vec3, wi: Vec3, _m: TransportMode) -> Rgb {
        ConductorBxdf::f(self, wo, wi)
    }
    fn sample_f(
        &self,
        wo: Vec3,
        _uc: f32,
        u: Vec2,
        _m: TransportMode,
        sf: BxdfFlags,
    ) -> Option<BsdfSample> {
        ConductorBxdf::sample_f(self, wo, u, sf)
    }
    fn pdf(&self, wo: Vec3, wi: Vec3, _m: TransportMode, sf: BxdfFlags) -> f32 {
        ConductorBxdf::pdf(self, wo, wi, sf)
    }
    fn regularize(&mut self) {
        self.distrib.regularize();
    }
}

/// pbrt-v4 `TopOrBottomBxDF`.
#[derive(Clone, Copy)]
enum Iface<'a, B> {
    Top(&'a DielectricBxdf),
    Bottom(&'a B),
}

impl<B: Layer> Layer for Iface<'_, B> {
    fn flags(&self) -> BxdfFlags {
        match self {
            Iface::Top(t) => Layer::flags(*t),
            Iface::Bottom(b) => b.flags(),
        }
    }
    fn f(&self, wo: Vec3, wi: Vec3, m: TransportMode) -> Rgb {
        match self {
            Iface::Top(t) => Layer::f(*t, wo, wi, m),
            Iface::Bottom(b) => b.f(wo, wi, m),
        }
    }
    fn sample_f(
        &self,
        wo: Vec3,
        uc: f32,
        u: Vec2,
        m: TransportMode,
        sf: BxdfFlags,
    ) -> Option<BsdfSample> {
        match self {
            Iface::Top(t) => Layer::sample_f(*t, wo, uc, u, m, sf),
            Iface::Bottom(b) => b.sample_f(wo, uc, u, m, sf),
        }
    }
    fn pdf(&self, wo: Vec3, wi: Vec3, m: TransportMode, sf: BxdfFlags) -> f32 {
        match self {
            Iface::Top(t) => Layer::pdf(*t, wo, wi, m, sf),
            Iface::Bottom(b) => b.pdf(wo, wi, m, sf),
        }
    }
}

#[inline]
fn valid(s: &Option<BsdfSample>) -> bool {
    matches!(s, Some(b) if !b.f.is_black() && b.pdf > 0.0 && b.wi.z != 0.0)
}

#[derive(Clone, Copy, Debug)]
pub struct LayeredBxdf<B> {
    pub top: DielectricBxdf,
    pub bottom: B,
    pub thickness: f32,
    pub g: f32,
    pub albedo: Rgb,
    pub max_depth: u32,
    pub n_samples: u32,
}

/// pbrt-v4 `CoatedDiffuseBxDF`.
pub type CoatedDiffuseBxdf = LayeredBxdf<DiffuseBxdf>;
/// pbrt-v4 `CoatedConductorBxDF`.
pub type CoatedConductorBxdf = LayeredBxdf<ConductorBxdf>;

impl<B: Layer> LayeredBxdf<B> {
    pub fn new(
        top: DielectricBxdf,
        bottom: B,
        thickness: f32,
        albedo: Rgb,
        g: f32,
        max_depth: u32,
        n_samples: u32,
    ) -> Self {
        LayeredBxdf {
            top,
            bottom,
            thickness: thickness.max(f32::MIN_POSITIVE),
            g,
            albedo,
            max_depth,
            n_samples: n_samples.max(1),
        }
    }

    #[inline]
    fn tr(dz: f32, w: Vec3) -> f32 {
        if dz.abs() <= f32::MIN_POSITIVE {
            return 1.0;
        }
        (-(dz / w.z).abs()).exp()
    }

    pub fn flags(&self) -> BxdfFlags {
        let (tf, bf) = (Layer::flags(&self.top), self.bottom.flags());
        let mut fl = BxdfFlags::REFLECTION;
        if tf.is_specular() {
            fl = fl | BxdfFlags::SPECULAR;
        }
        if tf.is_diffuse() || bf.is_diffuse() || !self.albedo.is_black() {
            fl = fl | BxdfFlags::DIFFUSE;
        } else if tf.is_glossy() || bf.is_glossy() {
            fl = fl | BxdfFlags::GLOSSY;
        }
        if tf.is_transmissive() && bf.is_transmissive() {
            fl = fl | BxdfFlags::TRANSMISSION;
        }
        fl
    }

    pub fn f(&self, mut wo: Vec3, mut wi: Vec3, mode: TransportMode) -> Rgb {
        let mut f = Rgb::BLACK;
        // Two-sided: mirror both directions to the top side.
        if wo.z < 0.0 {
            wo = -wo;
            wi = -wi;
        }
        let entered_top = true;
        let enter: Iface<B> = Iface::Top(&self.top);
        let same = same_hemisphere(wo, wi);
        let (exit, non_exit): (Iface<B>, Iface<B>) = if same ^ entered_top {
            (Iface::Bottom(&self.bottom), Iface::Top(&self.top))
        } else {
            (Iface::Top(&self.top), Iface::Bottom(&self.bottom))
        };
        let exit_z = if same ^ entered_top {
            0.0
        } else {
            self.thickness
        };
        let ns = self.n_samples as f32;
        if same {
            f = enter.f(wo, wi, mode) * ns;
        }
        let mut rng = Pcg32::new(hash_dir(SEED, wo), hash_dir(0, wi));
        let mut r = move || rng.uniform();
        let phase = HgPhase { g: self.g };
        let exit_specular = exit.flags().is_specular();
        let non_exit_specular = non_exit.flags().is_specular();

        for _ in 0..self.n_samples {
            let uc = r();
            let u = Vec2::new(r(), r());
            let wos = enter.sample_f(wo, uc, u, mode, BxdfFlags::TRANSMISSION);
            if !valid(&wos) {
                continue;
            }
            let wos = wos.unwrap();
            let uc = r();
            let u = Vec2::new(r(), r());
            let wis = exit.sample_f(wi, uc, u, mode.flip(), BxdfFlags::TRANSMISSION);
            if !valid(&wis) {
                continue;
            }
            let wis = wis.unwrap();

            let mut beta = wos.f * wos.wi.z.abs() / wos.pdf;
            let mut z = if entered_top { self.thickness } else { 0.0 };
            let mut w = wos.wi;

            for depth in 0..self.max_depth {
                // Russian roulette.
                if depth > 3 && beta.max_component() < 0.25 {
                    let q = (1.0 - beta.max_component()).max(0.0);
                    if r() < q {
                        break;
                    }
                    beta /= 1.0 - q;
                }
                if self.albedo.is_black() {
                    z = if z == self.thickness {
                        0.0
                    } else {
                        self.thickness
                    };
                    beta *= Self::tr(self.thickness, w);
                } else {
                    // Sample a scattering distance in the medium (σt = 1).
                    let sigma_t = 1.0;
                    let dz = -(1.0 - r()).ln() / (sigma_t / w.z.abs());
                    let zp = if w.z > 0.0 { z + dz } else { z - dz };
                    if zp == z {
                        continue;
                    }
                    if 0.0 < zp && zp < self.thickness {
                        // Scattering inside the medium: NEE through the exit interface
                        // along the presampled wis, then sample the phase function.
                        let mut wt = 1.0;
                        if !exit_specular {
                            wt = power_heuristic(1.0, wis.pdf, 1.0, phase.pdf(-w, -wis.wi));
                        }
                        f += beta
                            * self.albedo
                            * wis.f
                            * (phase.p(-w, -wis.wi) * wt * Self::tr(zp - exit_z, wis.wi) / wis.pdf);
                        let (ps_wi, ps_pdf) = phase.sample_p(-w, Vec2::new(r(), r()));
                        if ps_pdf == 0.0 || ps_wi.z == 0.0 {
                            continue;
                        }
                        // p / pdf = 1 for HG sampling.
                        beta *= self.albedo;
                        w = ps_wi;
                        z = zp;
                        if ((z < exit_z && w.z > 0.0) || (z > exit_z && w.z < 0.0))
                            && !exit_specular
                        {
                            let f_exit = exit.f(-w, wi, mode);
                            if !f_exit.is_black() {
                                let exit_pdf =
                                    exit.pdf(wi, -w, mode.flip(), BxdfFlags::TRANSMISSION);
                                let wt = power_heuristic(1.0, ps_pdf, 1.0, exit_pdf);
                                f += beta * f_exit * (Self::tr(zp - exit_z, ps_wi) * wt);
                            }
                        }
                        continue;
                    }
                    z = zp.clamp(0.0, self.thickness);
                }

                if z == exit_z {
                    // Reflection off the inside of the exit interface.
                    let uc = r();
                    let u = Vec2::new(r(), r());
                    let bs = exit.sample_f(-w, uc, u, mode, BxdfFlags::REFLECTION);
                    if !valid(&bs) {
                        break;
                    }
                    let bs = bs.unwrap();
                    beta *= bs.f * (bs.wi.z.abs() / bs.pdf);
                    w = bs.wi;
                } else {
                    // Scattering at the non-exit interface.
                    if !non_exit_specular {
                        let mut wt = 1.0;
                        if !exit_specular {
                            wt = power_heuristic(
                                1.0,
                                wis.pdf,
                                1.0,
                                non_exit.pdf(-w, -wis.wi, mode, BxdfFlags::ALL),
                            );
                        }
                        f += beta
                            * non_exit.f(-w, -wis.wi, mode)
                            * wis.f
                            * (wis.wi.z.abs() * wt * Self::tr(self.thickness, wis.wi) / wis.pdf);
                    }
                    let uc = r();
                    let u = Vec2::new(r(), r());
                    let bs = non_exit.sample_f(-w, uc, u, mode, BxdfFlags::REFLECTION);
                    if !valid(&bs) {
                        break;
                    }
                    let bs = bs.unwrap();
                    beta *= bs.f * (bs.wi.z.abs() / bs.pdf);
                    w = bs.wi;

                    if !exit_specular {
                        let f_exit = exit.f(-w, wi, mode);
                        if !f_exit.is_black() {
                            let mut wt = 1.0;
                            if !non_exit_specular {
                                let exit_pdf =
                                    exit.pdf(wi, -w, mode.flip(), BxdfFlags::TRANSMISSION);
                                wt = power_heuristic(1.0, bs.pdf, 1.0, exit_pdf);
                            }
                            f += beta * f_exit * (Self::tr(self.thickness, bs.wi) * wt);
                        }
                    }
                }
            }
        }
        f / ns
    }

    pub fn sample_f(
        &self,
        mut wo: Vec3,
        uc: f32,
        u: Vec2,
        mode: TransportMode,
    ) -> Option<BsdfSample> {
        let mut flip_wi = false;
        if wo.z < 0.0 {
            wo = -wo;
            flip_wi = true;
        }
        // Sample the entrance interface (always the top: two-sided).
        let bs = Layer::sample_f(&self.top, wo, uc, u, mode, BxdfFlags::ALL);
        if !valid(&bs) {
            return None;
        }
        let mut bs = bs.unwrap();
        if bs.flags.is_reflective() {
            if flip_wi {
                bs.wi = -bs.wi;
            }
            bs.pdf_is_proportional = true;
            return Some(bs);
        }
        let mut w = bs.wi;
        let mut specular_path = bs.flags.is_specular();

        let mut rng = Pcg32::new(hash_dir(SEED, wo), hash_samples(uc, u));
        let mut r = move || rng.uniform();

        let mut f = bs.f * bs.wi.z.abs();
        let mut pdf = bs.pdf;
        let mut z = self.thickness;
        let phase = HgPhase { g: self.g };

        for depth in 0..self.max_depth {
            let rr_beta = f.max_component() / pdf;
            if depth > 3 && rr_beta < 0.25 {
                let q = (1.0 - rr_beta).max(0.0);
                if r() < q {
                    return None;
                }
                pdf *= 1.0 - q;
            }
            if w.z == 0.0 {
                return None;
            }
            if !self.albedo.is_black() {
                let sigma_t = 1.0;
                let dz = -(1.0 - r()).ln() / (sigma_t / w.z.abs());
                let zp = if w.z > 0.0 { z + dz } else { z - dz };
                if zp == z {
                    return None;
                }
                if 0.0 < zp && zp < self.thickness {
                    let (ps_wi, ps_pdf) = phase.sample_p(-w, Vec2::new(r(), r()));
                    if ps_pdf == 0.0 || ps_wi.z == 0.0 {
                        return None;
                    }
                    f *= self.albedo * ps_pdf;
                    pdf *= ps_pdf;
                    specular_path = false;
                    w = ps_wi;
                    z = zp;
                    continue;
                }
                z = zp.clamp(0.0, self.thickness);
            } else {
                z = if z == self.thickness {
                    0.0
                } else {
                    self.thickness
                };
                f *= Self::tr(self.thickness, w);
            }
            let iface: Iface<B> = if z == 0.0 {
                Iface::Bottom(&self.bottom)
            } else {
                Iface::Top(&self.top)
            };
            let uc = r();
            let u = Vec2::new(r(), r());
            let bs = iface.sample_f(-w, uc, u, mode, BxdfFlags::ALL);
            if !valid(&bs) {
                return None;
            }
            let bs = bs.unwrap();
            f *= bs.f;
            pdf *= bs.pdf;
            specular_path &= bs.flags.is_specular();
            w = bs.wi;
            if bs.flags.is_transmissive() {
                let mut fl = if same_hemisphere(wo, w) {
                    BxdfFlags::REFLECTION
                } else {
                    BxdfFlags::TRANSMISSION
                };
                fl = fl
                    | if specular_path {
                        BxdfFlags::SPECULAR
                    } else {
                        BxdfFlags::GLOSSY
                    };
                if flip_wi {
                    w = -w;
                }
                let mut s = BsdfSample::new(f, w, pdf, fl, 1.0);
                s.pdf_is_proportional = true;
                return Some(s);
            }
            f *= bs.wi.z.abs();
        }
        None
    }

    pub fn pdf(&self, mut wo: Vec3, mut wi: Vec3, mode: TransportMode) -> f32 {
        if wo.z < 0.0 {
            wo = -wo;
            wi = -wi;
        }
        let mut rng = Pcg32::new(hash_dir(SEED, wi), hash_dir(0, wo));
        let mut r = move || rng.uniform();
        let entered_top = true;
        let mut pdf_sum = 0.0;
        let same = same_hemisphere(wo, wi);
        let ns = self.n_samples as f32;
        if same {
            pdf_sum += ns * Layer::pdf(&self.top, wo, wi, mode, BxdfFlags::REFLECTION);
        }
        let top: Iface<B> = Iface::Top(&self.top);
        let bottom: Iface<B> = Iface::Bottom(&self.bottom);
        for _ in 0..self.n_samples {
            if same {
                // The TRT term.
                let (r_if, t_if) = if entered_top {
                    (bottom, top)
                } else {
                    (top, bottom)
                };
                let (uc, u) = (r(), Vec2::new(r(), r()));
                let wos = t_if.sample_f(wo, uc, u, mode, BxdfFlags::TRANSMISSION);
                let (uc, u) = (r(), Vec2::new(r(), r()));
                let wis = t_if.sample_f(wi, uc, u, mode.flip(), BxdfFlags::TRANSMISSION);
                let ok =
                    |s: &Option<BsdfSample>| matches!(s, Some(b) if !b.f.is_black() && b.pdf > 0.0);
                if ok(&wos) && ok(&wis) {
                    let (wos, wis) = (wos.unwrap(), wis.unwrap());
                    if !t_if.flags().is_non_specular() {
                        pdf_sum += r_if.pdf(-wos.wi, -wis.wi, mode, BxdfFlags::ALL);
                    } else {
                        let (uc, u) = (r(), Vec2::new(r(), r()));
                        let rs = r_if.sample_f(-wos.wi, uc, u, mode, BxdfFlags::ALL);
                        if ok(&rs) {
                            let rs = rs.unwrap();
                            if !r_if.flags().is_non_specular() {
                                pdf_sum += t_if.pdf(-rs.wi, wi, mode, BxdfFlags::ALL);
                            } else {
                                let r_pdf = r_if.pdf(-wos.wi, -wis.wi, mode, BxdfFlags::ALL);
                                pdf_sum += power_heuristic(1.0, wis.pdf, 1.0, r_pdf) * r_pdf;
                                let t_pdf = t_if.pdf(-rs.wi, wi, mode, BxdfFlags::ALL);
                                pdf_sum += power_heuristic(1.0, rs.pdf, 1.0, t_pdf) * t_pdf;
                            }
                        }
                    }
                }
            } else {
                // The TT term.
                let (to, ti) = if entered_top {
                    (top, bottom)
                } else {
                    (bottom, top)
                };
                let (uc, u) = (r(), Vec2::new(r(), r()));
                let wos = to.sample_f(wo, uc, u, mode, BxdfFlags::ALL);
                if !valid(&wos) || wos.unwrap().flags.is_reflective() {
                    continue;
                }
                let wos = wos.unwrap();
                let (uc, u) = (r(), Vec2::new(r(), r()));
                let wis = ti.sample_f(wi, uc, u, mode.flip(), BxdfFlags::ALL);
                if !valid(&wis) || wis.unwrap().flags.is_reflective() {
                    continue;
                }
                let wis = wis.unwrap();
                if to.flags().is_specular() {
                    pdf_sum += ti.pdf(-wos.wi, wi, mode, BxdfFlags::ALL);
                } else if ti.flags().is_specular() {
                    pdf_sum += to.pdf(wo, -wis.wi, mode, BxdfFlags::ALL);
                } else {
                    pdf_sum += (to.pdf(wo, -wis.wi, mode, BxdfFlags::ALL)
                        + ti.pdf(-wos.wi, wi, mode, BxdfFlags::ALL))
                        / 2.0;
                }
            }
        }
        // A mixture with the uniform density keeps the estimate positive everywhere.
        lerp(0.9, INV_4PI, pdf_sum / ns)
    }

    pub fn regularize(&mut self) {
        self.top.distrib.regularize();
        self.bottom.regularize();
    }
}
