//! MIP-mapped images for texture lookup (pbrt-v4 `MIPMap`, util/mipmap.cpp; Williams 1983,
//! "Pyramidal Parametrics"): a pyramid of box-filtered levels and the point, bilinear,
//! trilinear and EWA (Heckbert 1989, Greene & Heckbert 1986) filters, with pbrt-v4's level
//! selection from the screen-space footprint. The texels are RGB (`MipMap<Rgb>`, the
//! default) or single floats (`MipMap<f32>`: an image's alpha channel, a third of the
//! memory of the RGB pyramid).

use crate::math::Rgb;
use glam::{IVec2, Vec2};
use std::ops::{Add, AddAssign, Div, Mul};

pub use crate::desc::{FilterFunction, WrapMode};

/// What a pyramid stores per texel: anything that can be averaged.
pub trait Texel:
    Copy
    + Add<Output = Self>
    + AddAssign
    + Mul<f32, Output = Self>
    + Div<f32, Output = Self>
    + std::fmt::Debug
{
    const ZERO: Self;
    /// Negative components set to zero.
    fn clamp_zero(self) -> Self;
}

impl Texel for Rgb {
    const ZERO: Rgb = Rgb::BLACK;
    fn clamp_zero(self) -> Rgb {
        self.map(|c| c.max(0.0))
    }
}

impl Texel for f32 {
    const ZERO: f32 = 0.0;
    fn clamp_zero(self) -> f32 {
        self.max(0.0)
    }
}

/// One pyramid level: texels, row-major, top row first.
#[derive(Clone, Debug)]
pub struct Level<T: Texel = Rgb> {
    pub width: i32,
    pub height: i32,
    pub texels: Vec<T>,
}

impl<T: Texel> Level<T> {
    /// The texel at integer coordinates with the wrap mode applied; `None` outside for
    /// `Black` (pbrt-v4 `RemapPixelCoords`).
    #[inline]
    fn texel(&self, p: IVec2, wrap: WrapMode) -> T {
        let (w, h) = (self.width, self.height);
        let (mut x, mut y) = (p.x, p.y);
        match wrap {
            WrapMode::Repeat => {
                x = x.rem_euclid(w);
                y = y.rem_euclid(h);
            }
            WrapMode::Clamp => {
                x = x.clamp(0, w - 1);
                y = y.clamp(0, h - 1);
            }
            WrapMode::Black => {
                if x < 0 || x >= w || y < 0 || y >= h {
                    return T::ZERO;
                }
            }
            WrapMode::OctahedralSphere => {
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
                x = x.clamp(0, w - 1);
                y = y.clamp(0, h - 1);
            }
        }
        self.texels[(y * w + x) as usize]
    }

    /// Bilinear interpolation at continuous st ∈ [0, 1]² (texel centres at half-integers;
    /// pbrt-v4 `Image::Bilerp`).
    #[inline]
    pub fn bilerp(&self, st: Vec2, wrap: WrapMode) -> T {
        let x = st.x * self.width as f32 - 0.5;
        let y = st.y * self.height as f32 - 0.5;
        if !(x.is_finite() && y.is_finite()) {
            return T::ZERO;
        }
        let (xf, yf) = (x.floor(), y.floor());
        let (dx, dy) = (x - xf, y - yf);
        let (xi, yi) = (clamp_i32(xf), clamp_i32(yf));
        let t = |ox: i32, oy: i32| {
            self.texel(IVec2::new(xi.wrapping_add(ox), yi.wrapping_add(oy)), wrap)
        };
        t(0, 0) * ((1.0 - dx) * (1.0 - dy))
            + t(1, 0) * (dx * (1.0 - dy))
            + t(0, 1) * ((1.0 - dx) * dy)
            + t(1, 1) * (dx * dy)
    }
}

/// Float → i32 without overflow (coordinates far outside the image wrap or clamp anyway).
#[inline]
fn clamp_i32(v: f32) -> i32 {
    v.clamp(-(1 << 28) as f32, (1 << 28) as f32) as i32
}

/// pbrt-v4 `WindowedSinc`: sinc(x) · sinc(x/τ) inside the radius (a Lanczos window for
/// τ = radius), with sinc(x) = sin(πx)/(πx).
fn windowed_sinc(x: f32, radius: f32, tau: f32) -> f32 {
    let sinc = |x: f32| {
        if x.abs() < 1e-5 {
            1.0
        } else {
            let px = std::f32::consts::PI * x;
            px.sin() / px
        }
    };
    if x.abs() > radius {
        0.0
    } else {
        sinc(x) * sinc(x / tau)
    }
}

/// pbrt-v4 `Image::ResampleWeights`: for each of the `new_res` output texels, the first of
/// the four source texels it reads and their normalised windowed-sinc weights (radius 2,
/// τ 2).
fn resample_weights(old_res: i32, new_res: i32) -> Vec<(i32, [f32; 4])> {
    (0..new_res)
        .map(|i| {
            let centre = (i as f32 + 0.5) * old_res as f32 / new_res as f32;
            let first = (centre - 2.0 + 0.5).floor();
            let mut w = [0.0f32; 4];
            for (j, wj) in w.iter_mut().enumerate() {
                *wj = windowed_sinc(first + j as f32 + 0.5 - centre, 2.0, 2.0);
            }
            let sum: f32 = w.iter().sum();
            (first as i32, w.map(|x| x / sum))
        })
        .collect()
}

/// pbrt-v4 `Image::FloatResizeUp`: separable windowed-sinc resampling to `w`×`h` (x, then
/// y), reading past the edges with the texture's wrap mode, with negative lobes clamped to
/// zero so no texel goes below black.
fn resize_up<T: Texel>(src: &Level<T>, w: i32, h: i32, wrap: WrapMode) -> Level<T> {
    let (xw, yw) = (
        resample_weights(src.width, w),
        resample_weights(src.height, h),
    );
    // x pass over every source row.
    let mut rows = Vec::with_capacity((w * src.height) as usize);
    for y in 0..src.height {
        for &(first, wt) in &xw {
            let mut v = T::ZERO;
            for (j, &wj) in wt.iter().enumerate() {
                v += src.texel(IVec2::new(first + j as i32, y), wrap) * wj;
            }
            rows.push(v);
        }
    }
    let rows = Level {
        width: w,
        height: src.height,
        texels: rows,
    };
    let mut texels = Vec::with_capacity((w * h) as usize);
    for &(first, wt) in &yw {
        for x in 0..w {
            let mut v = T::ZERO;
            for (j, &wj) in wt.iter().enumerate() {
                v += rows.texel(IVec2::new(x, first + j as i32), wrap) * wj;
            }
            texels.push(v.clamp_zero());
        }
    }
    Level {
        width: w,
        height: h,
        texels,
    }
}

/// The MIP pyramid with its filter settings.
#[derive(Clone, Debug)]
pub struct MipMap<T: Texel = Rgb> {
    pub levels: Vec<Level<T>>,
    pub wrap: WrapMode,
    pub filter: FilterFunction,
    /// "maxanisotropy" 8 (EWA only).
    pub max_anisotropy: f32,
}

/// pbrt-v4's EWA weight table: exp(−2 r²) − exp(−2) at r² = i / 127.
fn ewa_weight(r2: f32) -> f32 {
    // The table's 128 entries sample this function; evaluating it directly is equivalent
    // up to the table's quantisation.
    let i = ((r2 * 128.0) as usize).min(127);
    let r2q = i as f32 / 127.0;
    (-2.0 * r2q).exp() - (-2.0f32).exp()
}

impl<T: Texel> MipMap<T> {
    /// Builds the pyramid from a `width`×`height` image (top row first). Images whose
    /// sides are not powers of two are first resampled up to the next powers of two
    /// ([`resize_up`]), then each level is the 2×2 box-filtered previous one (pbrt-v4
    /// `Image::GeneratePyramid`).
    pub fn new(
        width: u32,
        height: u32,
        texels: Vec<T>,
        wrap: WrapMode,
        filter: FilterFunction,
        max_anisotropy: f32,
    ) -> MipMap<T> {
        assert_eq!(texels.len(), width as usize * height as usize);
        let mut base = Level {
            width: width.max(1) as i32,
            height: height.max(1) as i32,
            texels: if texels.is_empty() {
                vec![T::ZERO]
            } else {
                texels
            },
        };
        let (pw, ph) = (
            (base.width as u32).next_power_of_two() as i32,
            (base.height as u32).next_power_of_two() as i32,
        );
        if pw != base.width || ph != base.height {
            base = resize_up(&base, pw, ph, wrap);
        }
        let n_levels = 1 + (base.width.max(base.height) as u32).ilog2() as usize;
        let mut levels = Vec::with_capacity(n_levels);
        levels.push(base);
        for _ in 1..n_levels {
            let prev = levels.last().unwrap();
            let (w, h) = ((prev.width / 2).max(1), (prev.height / 2).max(1));
            let mut texels = Vec::with_capacity((w * h) as usize);
            for y in 0..h {
                for x in 0..w {
                    let mut sum = T::ZERO;
                    let mut n = 0.0;
                    for (dx, dy) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
                        let (sx, sy) = (2 * x + dx, 2 * y + dy);
                        if sx < prev.width && sy < prev.height {
                            sum += prev.texels[(sy * prev.width + sx) as usize];
                            n += 1.0;
                        }
                    }
                    texels.push(sum / n);
                }
            }
            levels.push(Level {
                width: w,
                height: h,
                texels,
            });
        }
        MipMap {
            levels,
            wrap,
            filter,
            max_anisotropy,
        }
    }

    pub fn n_levels(&self) -> usize {
        self.levels.len()
    }

    #[inline]
    fn texel(&self, level: usize, p: IVec2) -> T {
        self.levels[level].texel(p, self.wrap)
    }

    #[inline]
    pub fn bilerp(&self, level: usize, st: Vec2) -> T {
        self.levels[level].bilerp(st, self.wrap)
    }

    /// Filtered lookup at st with the footprint given by the screen-space derivative
    /// vectors dst0 = (ds/dx, dt/dx) and dst1 = (ds/dy, dt/dy) (pbrt-v4 `MIPMap::Filter`).
    pub fn filter(&self, st: Vec2, mut dst0: Vec2, mut dst1: Vec2) -> T {
        let n_levels = self.n_levels();
        if self.filter != FilterFunction::Ewa {
            let width = 2.0
                * dst0
                    .x
                    .abs()
                    .max(dst0.y.abs())
                    .max(dst1.x.abs())
                    .max(dst1.y.abs());
            // The level whose texel spacing matches the filter width.
            let level = (n_levels - 1) as f32 + width.max(1e-8).log2();
            if level >= (n_levels - 1) as f32 || level.is_nan() {
                return self.texel(n_levels - 1, IVec2::ZERO);
            }
            let i_level = level.floor().max(0.0) as usize;
            return match self.filter {
                FilterFunction::Point => {
                    let l = &self.levels[i_level];
                    let p = IVec2::new(
                        clamp_i32((st.x * l.width as f32 - 0.5).round()),
                        clamp_i32((st.y * l.height as f32 - 0.5).round()),
                    );
                    self.texel(i_level, p)
                }
                FilterFunction::Bilinear => self.bilerp(i_level, st),
                _ => {
                    if i_level == 0 {
                        self.bilerp(0, st)
                    } else {
                        let t = level - i_level as f32;
                        self.bilerp(i_level, st) * (1.0 - t) + self.bilerp(i_level + 1, st) * t
                    }
                }
            };
        }
        // EWA: the longer axis first; clamp the eccentricity to maxanisotropy.
        if dst0.length_squared() < dst1.length_squared() {
            std::mem::swap(&mut dst0, &mut dst1);
        }
        let longer = dst0.length();
        let mut shorter = dst1.length();
        if shorter * self.max_anisotropy < longer && shorter > 0.0 {
            let scale = longer / (shorter * self.max_anisotropy);
            dst1 *= scale;
            shorter *= scale;
        }
        if shorter == 0.0 || !shorter.is_finite() {
            return self.bilerp(0, st);
        }
        let lod = ((n_levels - 1) as f32 + shorter.log2()).max(0.0);
        let ilod = lod.floor() as usize;
        let t = lod - ilod as f32;
        self.ewa(ilod, st, dst0, dst1) * (1.0 - t) + self.ewa(ilod + 1, st, dst0, dst1) * t
    }

    /// The elliptically weighted average over one level (pbrt-v4 `MIPMap::EWA`).
    fn ewa(&self, level: usize, st: Vec2, mut dst0: Vec2, mut dst1: Vec2) -> T {
        if level >= self.n_levels() {
            return self.texel(self.n_levels() - 1, IVec2::ZERO);
        }
        let l = &self.levels[level];
        let res = Vec2::new(l.width as f32, l.height as f32);
        let st = st * res - Vec2::splat(0.5);
        dst0 *= res;
        dst1 *= res;
        // The implicit ellipse A s² + B s t + C t² = 1 through the two axes, widened by a
        // texel so it covers at least one sample.
        let mut a = dst0.y * dst0.y + dst1.y * dst1.y + 1.0;
        let mut b = -2.0 * (dst0.x * dst0.y + dst1.x * dst1.y);
        let mut c = dst0.x * dst0.x + dst1.x * dst1.x + 1.0;
        let inv_f = 1.0 / (a * c - b * b * 0.25);
        a *= inv_f;
        b *= inv_f;
        c *= inv_f;
        let det = -b * b + 4.0 * a * c;
        let inv_det = 1.0 / det;
        let u_sqrt = (det * c).max(0.0).sqrt();
        let v_sqrt = (a * det).max(0.0).sqrt();
        let s0 = clamp_i32((st.x - 2.0 * inv_det * u_sqrt).ceil());
        let s1 = clamp_i32((st.x + 2.0 * inv_det * u_sqrt).floor());
        let t0 = clamp_i32((st.y - 2.0 * inv_det * v_sqrt).ceil());
        let t1 = clamp_i32((st.y + 2.0 * inv_det * v_sqrt).floor());
        if !(st.is_finite() && inv_det.is_finite()) {
            return self.bilerp(level, (st + Vec2::splat(0.5)) / res);
        }
        let mut sum = T::ZERO;
        let mut sum_w = 0.0f32;
        // maxanisotropy bounds the ellipse, so the loop is bounded too; cap it regardless.
        let cap = 1 << 16;
        let mut visited = 0;
        for it in t0..=t1 {
            let tt = it as f32 - st.y;
            for is in s0..=s1 {
                visited += 1;
                if visited > cap {
                    break;
                }
                let ss = is as f32 - st.x;
                let r2 = a * ss * ss + b * ss * tt + c * tt * tt;
                if r2 < 1.0 {
                    let w = ewa_weight(r2);
                    sum += self.texel(level, IVec2::new(is, it)) * w;
                    sum_w += w;
                }
            }
        }
        if sum_w > 0.0 {
            sum / sum_w
        } else {
            self.bilerp(level, (st + Vec2::splat(0.5)) / res)
        }
    }
}
