//! Image environment maps (pbrt-v4 `ImageInfiniteLight`), importance-sampled through a
//! piecewise-constant distribution over the image.
//!
//! Two layouts, both in light space with +z up (the light's `world_from_light` applies):
//! * **equal-area** (square images): pbrt-v4's octahedral equal-area map
//!   (`EqualAreaSphereToSquare`), nearest-pixel lookup with octahedral wrapping as pbrt-v4's
//!   `LookupNearest`; the map's Jacobian is the constant 4π, so the sampling density over
//!   the square is the pixel value distribution and pdf_ω = pdf_square / 4π.
//! * **equirectangular** (any non-square image, usually 2:1; pbrt-v3's `InfiniteAreaLight`
//!   layout): u = φ/2π with φ = atan2(y, x), v = θ/π with θ measured from +z, row 0 at the
//!   top (+z). Bilinear lookup (repeat in φ, clamp in θ); the sampling distribution carries
//!   the sin θ of each row and pdf_ω = pdf_uv / (2π² sin θ).
//!
//! As in pbrt-v4 the tabulated function is the pixel's channel average, and a second
//! "compensated" distribution (pbrt-v4's `allowIncompletePDF`: values below the average
//! are lowered to almost zero, since BSDF sampling covers them) is used when the caller
//! combines light and BSDF samples with MIS.

use super::{LightLeSample, LightLiSample, SceneSphere};
use crate::desc::EnvImage;
use crate::math::distrib::PiecewiseConstant2D;
use crate::math::{sampling, Rgb, Transform, PI};
use glam::{Vec2, Vec3};
use std::sync::Arc;

/// How the image's pixels map to directions.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum EnvMapping {
    EqualArea,
    Equirect,
}

#[derive(Clone, Debug)]
pub struct ImageInfiniteLight {
    pub image: Arc<EnvImage>,
    pub mapping: EnvMapping,
    /// `scale`, with the "illuminance" normalisation already applied.
    pub scale: f32,
    pub world_from_light: Transform,
    light_from_world: Transform,
    distribution: PiecewiseConstant2D,
    compensated: PiecewiseConstant2D,
}

impl ImageInfiniteLight {
    /// `image` must hold `width * height` RGB triples (checked by the caller; a
    /// mismatched image is treated as black). Square images are equal-area maps, others
    /// equirectangular. `illuminance` sets the illuminance the map gives an upward (+z in
    /// light space) surface, as pbrt-v4 computes it (see [`Self::map_illuminance`]).
    pub fn new(
        world_from_light: Transform,
        image: Arc<EnvImage>,
        scale: f32,
        illuminance: Option<f32>,
    ) -> ImageInfiniteLight {
        let mapping = if image.width == image.height {
            EnvMapping::EqualArea
        } else {
            EnvMapping::Equirect
        };
        let (w, h) = (image.width.max(1) as usize, image.height.max(1) as usize);
        let ok = image.rgb.len() == 3 * w * h && image.width > 0 && image.height > 0;
        let pixel = |x: usize, y: usize| -> Rgb {
            if !ok {
                return Rgb::BLACK;
            }
            let i = 3 * (y * w + x);
            Rgb::new(image.rgb[i], image.rgb[i + 1], image.rgb[i + 2]).map(|c| c.max(0.0))
        };
        // Tabulated sampling function: the channel average (pbrt-v4
        // `Image::GetSamplingDistribution`), times sin θ for equirect rows.
        let row_weight = |y: usize| -> f32 {
            match mapping {
                EnvMapping::EqualArea => 1.0,
                EnvMapping::Equirect => (PI * (y as f32 + 0.5) / h as f32).sin(),
            }
        };
        // Equirect maps are looked up bilinearly, so a pixel's share is the average of the
        // bilinear function over it, the [1 6 1]/8 kernel in each axis (with the lookup's
        // repeat in u and clamp in v): a black pixel next to a bright one is then still
        // sampled where its interpolated radiance is not zero.
        let average_over_pixel = |x: usize, y: usize| -> f32 {
            let k = [1.0f32, 6.0, 1.0];
            let mut acc = 0.0f32;
            for (j, ky) in k.iter().enumerate() {
                let yy = (y as i64 + j as i64 - 1).clamp(0, h as i64 - 1) as usize;
                for (i, kx) in k.iter().enumerate() {
                    let xx = (x as i64 + i as i64 - 1).rem_euclid(w as i64) as usize;
                    acc += kx * ky * pixel(xx, yy).average();
                }
            }
            acc / 64.0
        };
        let mut d = vec![0.0f32; w * h];
        let mut radiance = vec![0.0f32; w * h];
        for y in 0..h {
            for x in 0..w {
                let a = match mapping {
                    EnvMapping::EqualArea => pixel(x, y).average(),
                    EnvMapping::Equirect => average_over_pixel(x, y),
                };
                radiance[y * w + x] = a;
                d[y * w + x] = a * row_weight(y);
            }
        }
        let distribution = PiecewiseConstant2D::new_unit(&d, w, h);
        // Compensation (pbrt-v4): v ← max(v − avg, min(0.001·avg, v)), with the average
        // taken over solid angle (for equirect, the sin θ-weighted mean of the radiance).
        let (mut sum, mut wsum) = (0.0f64, 0.0f64);
        for y in 0..h {
            let rw = row_weight(y) as f64;
            for x in 0..w {
                sum += radiance[y * w + x] as f64 * rw;
                wsum += rw;
            }
        }
        let avg = if wsum > 0.0 { (sum / wsum) as f32 } else { 0.0 };
        let dc: Vec<f32> = (0..w * h)
            .map(|i| {
                let v = radiance[i];
                (v - avg).max((0.001 * avg).min(v)) * row_weight(i / w)
            })
            .collect();
        let compensated = PiecewiseConstant2D::new_unit(&dc, w, h);
        let mut light = ImageInfiniteLight {
            image,
            mapping,
            scale,
            light_from_world: world_from_light.inverse(),
            world_from_light,
            distribution,
            compensated,
        };
        if let Some(e) = illuminance.filter(|&e| e > 0.0) {
            let k_e = light.map_illuminance();
            if k_e > 0.0 {
                light.scale *= e / k_e;
            }
        }
        light
    }

    fn pixel(&self, x: usize, y: usize) -> Rgb {
        let w = self.image.width as usize;
        let i = 3 * (y * w + x);
        match self.image.rgb.get(i..i + 3) {
            Some(p) => Rgb::new(p[0], p[1], p[2]).map(|c| c.max(0.0)),
            None => Rgb::BLACK,
        }
    }

    /// pbrt-v4's "illuminance" reference for image maps: the luminance-weighted sum over
    /// the pixels of the upper (+z) hemisphere, Σ Y·cos θ · 2π/N for an N-pixel equal-area
    /// map — that is half the true illuminance Σ Y·cos θ·(4π/N) the map gives an upward
    /// surface (pbrt-v4 lights.cpp uses 2π/N; kept so pbrt-v4 scenes render alike). The
    /// equirect layout uses the same convention: ½ ∫ Y cos θ dω by pixel quadrature.
    /// Computed on the unscaled image.
    pub fn map_illuminance(&self) -> f32 {
        let (w, h) = (self.image.width as usize, self.image.height as usize);
        if w == 0 || h == 0 {
            return 0.0;
        }
        let mut e = 0.0f64;
        match self.mapping {
            EnvMapping::EqualArea => {
                for y in 0..h {
                    for x in 0..w {
                        let p = Vec2::new((x as f32 + 0.5) / w as f32, (y as f32 + 0.5) / h as f32);
                        let d = sampling::equal_area_square_to_sphere(p);
                        if d.z <= 0.0 {
                            continue;
                        }
                        e += (self.pixel(x, y).luminance() * d.z) as f64;
                    }
                }
                e *= 2.0 * std::f64::consts::PI / (w * h) as f64;
            }
            EnvMapping::Equirect => {
                let dphi = 2.0 * std::f64::consts::PI / w as f64;
                for y in 0..h {
                    let t0 = std::f64::consts::PI * y as f64 / h as f64;
                    let t1 = std::f64::consts::PI * (y + 1) as f64 / h as f64;
                    let tc = 0.5 * (t0 + t1);
                    if tc >= std::f64::consts::FRAC_PI_2 {
                        continue;
                    }
                    let d_omega = dphi * (t0.cos() - t1.cos());
                    for x in 0..w {
                        e += self.pixel(x, y).luminance() as f64 * tc.cos() * d_omega;
                    }
                }
                e *= 0.5;
            }
        }
        e as f32
    }

    /// Light-space direction → image coordinates in [0,1]².
    #[inline]
    fn dir_to_uv(&self, wl: Vec3) -> Option<Vec2> {
        match self.mapping {
            EnvMapping::EqualArea => Some(sampling::equal_area_sphere_to_square(wl)),
            EnvMapping::Equirect => {
                let theta = wl.z.clamp(-1.0, 1.0).acos();
                let mut phi = wl.y.atan2(wl.x);
                if phi < 0.0 {
                    phi += 2.0 * PI;
                }
                Some(Vec2::new(phi / (2.0 * PI), theta / PI))
            }
        }
    }

    /// Image coordinates → light-space direction and the Jacobian dω/duv (0 at the poles
    /// of an equirect map).
    #[inline]
    fn uv_to_dir(&self, uv: Vec2) -> (Vec3, f32) {
        match self.mapping {
            EnvMapping::EqualArea => (sampling::equal_area_square_to_sphere(uv), 4.0 * PI),
            EnvMapping::Equirect => {
                let theta = uv.y * PI;
                let phi = uv.x * 2.0 * PI;
                let (st, ct) = theta.sin_cos();
                let (sp, cp) = phi.sin_cos();
                (Vec3::new(st * cp, st * sp, ct), 2.0 * PI * PI * st)
            }
        }
    }

    /// The image's radiance at `uv` (times `scale`).
    fn lookup(&self, uv: Vec2) -> Rgb {
        let (w, h) = (self.image.width as i64, self.image.height as i64);
        if w == 0 || h == 0 {
            return Rgb::BLACK;
        }
        let l = match self.mapping {
            EnvMapping::EqualArea => {
                // pbrt-v4 `LookupNearest` with the octahedral wrap.
                let (x, y) =
                    wrap_octahedral((uv.x * w as f32) as i64, (uv.y * h as f32) as i64, w, h);
                self.pixel(x, y)
            }
            EnvMapping::Equirect => {
                // Bilinear, pixel centres at (i + ½)/w; repeat in u, clamp in v.
                let x = uv.x * w as f32 - 0.5;
                let y = uv.y * h as f32 - 0.5;
                let (x0, y0) = (x.floor(), y.floor());
                let (dx, dy) = (x - x0, y - y0);
                let (x0, y0) = (x0 as i64, y0 as i64);
                let fetch = |xi: i64, yi: i64| {
                    self.pixel(xi.rem_euclid(w) as usize, yi.clamp(0, h - 1) as usize)
                };
                fetch(x0, y0) * ((1.0 - dx) * (1.0 - dy))
                    + fetch(x0 + 1, y0) * (dx * (1.0 - dy))
                    + fetch(x0, y0 + 1) * ((1.0 - dx) * dy)
                    + fetch(x0 + 1, y0 + 1) * (dx * dy)
            }
        };
        l * self.scale
    }

    #[inline]
    fn to_light(&self, w: Vec3) -> Vec3 {
        self.light_from_world.vector(w).normalize_or_zero()
    }

    /// Radiance arriving along the escaped ray direction `d` (world space).
    #[inline]
    pub fn le(&self, d: Vec3) -> Rgb {
        let wl = self.to_light(d);
        if wl == Vec3::ZERO {
            return Rgb::BLACK;
        }
        match self.dir_to_uv(wl) {
            Some(uv) => self.lookup(uv),
            None => Rgb::BLACK,
        }
    }

    /// Samples a direction ∝ the tabulated image (`mis`: the compensated distribution).
    pub fn sample_li(&self, u: Vec2, mis: bool) -> Option<LightLiSample> {
        let dist = if mis {
            &self.compensated
        } else {
            &self.distribution
        };
        let s = dist.sample(u);
        if s.pdf == 0.0 {
            return None;
        }
        let (wl, jac) = self.uv_to_dir(s.p);
        if jac <= 0.0 {
            return None;
        }
        let wi = self.world_from_light.vector(wl).normalize_or_zero();
        if wi == Vec3::ZERO {
            return None;
        }
        Some(LightLiSample {
            l: self.lookup(s.p),
            wi,
            pdf: s.pdf / jac,
            p_light: Vec3::ZERO,
            p_light_error: Vec3::ZERO,
            n_light: Vec3::ZERO,
            at_infinity: true,
        })
    }

    /// Solid-angle density of [`sample_li`](Self::sample_li) for world direction `wi`.
    pub fn pdf_li(&self, wi: Vec3, mis: bool) -> f32 {
        let wl = self.to_light(wi);
        if wl == Vec3::ZERO {
            return 0.0;
        }
        let Some(uv) = self.dir_to_uv(wl) else {
            return 0.0;
        };
        let jac = match self.mapping {
            EnvMapping::EqualArea => 4.0 * PI,
            EnvMapping::Equirect => {
                let st = (wl.x * wl.x + wl.y * wl.y).sqrt();
                2.0 * PI * PI * st
            }
        };
        if jac <= 0.0 {
            return 0.0;
        }
        let dist = if mis {
            &self.compensated
        } else {
            &self.distribution
        };
        dist.pdf(uv) / jac
    }

    /// pbrt-v4 `ImageInfiniteLight::Phi`: π r² · ∫ L dω (4π² r² times the mean radiance
    /// for the equal-area map).
    /// pbrt-v4 `ImageInfiniteLight::SampleLe`: a direction by the image's distribution
    /// (the uncompensated one), entering through the disk of the scene's radius facing it.
    pub fn sample_le(&self, u1: Vec2, u2: Vec2, scene: &SceneSphere) -> Option<LightLeSample> {
        let s = self.sample_li(u1, false)?;
        let (ray, pdf_pos) = scene.ray_through_disk(-s.wi, u2);
        Some(LightLeSample {
            l: s.l,
            ray,
            n: Vec3::ZERO,
            pdf_pos,
            pdf_dir: s.pdf,
        })
    }

    pub fn phi(&self, scene_radius: f32) -> Rgb {
        let (w, h) = (self.image.width as usize, self.image.height as usize);
        if w == 0 || h == 0 {
            return Rgb::BLACK;
        }
        let mut sum = [0.0f64; 3];
        for y in 0..h {
            let d_omega = match self.mapping {
                EnvMapping::EqualArea => 4.0 * std::f64::consts::PI / (w * h) as f64,
                EnvMapping::Equirect => {
                    let t0 = std::f64::consts::PI * y as f64 / h as f64;
                    let t1 = std::f64::consts::PI * (y + 1) as f64 / h as f64;
                    2.0 * std::f64::consts::PI / w as f64 * (t0.cos() - t1.cos())
                }
            };
            for x in 0..w {
                let p = self.pixel(x, y);
                for c in 0..3 {
                    sum[c] += p[c] as f64 * d_omega;
                }
            }
        }
        let k = (PI * scene_radius * scene_radius * self.scale) as f64;
        Rgb::new(
            (sum[0] * k) as f32,
            (sum[1] * k) as f32,
            (sum[2] * k) as f32,
        )
    }
}

/// pbrt-v4 `RemapPixelCoords` for `WrapMode::OctahedralSphere`.
fn wrap_octahedral(mut x: i64, mut y: i64, w: i64, h: i64) -> (usize, usize) {
    if x < 0 {
        x = -x;
        y = h - 1 - y;
    } else if x >= w {
        x = 2 * w - 1 - x;
        y = h - 1 - y;
    }
    if y < 0 {
        x = w - 1 - x;
        y = -y;
    } else if y >= h {
        x = w - 1 - x;
        y = 2 * h - 1 - y;
    }
    if w == 1 {
        x = 0;
    }
    if h == 1 {
        y = 0;
    }
    (x.clamp(0, w - 1) as usize, y.clamp(0, h - 1) as usize)
}
