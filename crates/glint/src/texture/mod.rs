//! Textures: values that vary over a surface (pbrt-v4 `FloatTexture` / `SpectrumTexture`,
//! textures.h). One generic enum, [`Texture<T>`], serves both: `T = f32` is a float texture,
//! `T = Rgb` a spectrum texture (glint renders in RGB). Each member lives in its own file;
//! textures that feed others hold them by `Arc`, so named textures are shared, and evaluation
//! allocates nothing.

pub mod alpha;
pub mod bilerp;
pub mod build;
pub mod bump;
pub mod checkerboard;
pub mod differentials;
pub mod dots;
pub mod fbm;
pub mod image;
pub mod mapping;
pub mod marble;
pub mod mipmap;
pub mod mix;
pub mod noise;
pub mod scale;
pub mod windy;
pub mod wrinkled;

#[cfg(test)]
mod tests;

pub use alpha::AlphaImageTexture;
pub use bilerp::BilerpTexture;
pub use build::SceneTextures;
pub use checkerboard::CheckerboardTexture;
pub use differentials::CameraDifferentials;
pub use dots::DotsTexture;
pub use image::ImageTexture;
pub use mapping::{TexCoord2D, TexCoord3D, TextureMapping2D, TextureMapping3D};
pub use mipmap::{FilterFunction, MipMap, Texel, WrapMode};
pub use mix::{DirectionMixTexture, MixTexture};
pub use scale::ScaleTexture;

use crate::geometry::SurfaceInteraction;
use crate::math::Rgb;
use glam::{Vec2, Vec3};
use std::ops::{Add, Mul};
use std::sync::Arc;

/// What a texture sees of the hit (pbrt-v4 `TextureEvalContext`): the point, its screen-space
/// derivatives (the filter footprint), the normal, uv and uv's screen-space derivatives.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TextureEvalContext {
    pub p: Vec3,
    pub dpdx: Vec3,
    pub dpdy: Vec3,
    pub n: Vec3,
    pub uv: Vec2,
    pub dudx: f32,
    pub dudy: f32,
    pub dvdx: f32,
    pub dvdy: f32,
    pub face_index: i32,
}

impl TextureEvalContext {
    /// From an intersection whose differentials the scene has filled in.
    #[inline]
    pub fn from_interaction(si: &SurfaceInteraction) -> TextureEvalContext {
        TextureEvalContext {
            p: si.p,
            dpdx: si.dpdx,
            dpdy: si.dpdy,
            n: si.n,
            uv: si.uv,
            dudx: si.dudx,
            dudy: si.dudy,
            dvdx: si.dvdx,
            dvdy: si.dvdy,
            face_index: 0,
        }
    }

    /// A context with no filter footprint (point lookups), as pbrt-v4 builds for alpha tests.
    pub fn at(p: Vec3, n: Vec3, uv: Vec2) -> TextureEvalContext {
        TextureEvalContext {
            p,
            n,
            uv,
            ..Default::default()
        }
    }
}

/// A texture's value type: `f32` or `Rgb`.
pub trait TexValue:
    Copy + Default + PartialEq + Add<Output = Self> + Mul<f32, Output = Self> + std::fmt::Debug
{
    fn splat(v: f32) -> Self;
    /// From an image texel: float textures read the first channel (pbrt-v4
    /// `MIPMap::Texel<Float>`), spectrum textures all three.
    fn from_texel(c: Rgb) -> Self;
    fn clamp_zero(self) -> Self;
    /// From an RGB that a spectrum-only texture produced: float uses take the mean.
    fn from_rgb(c: Rgb) -> Self;
    /// `1 − v`, per channel.
    fn one_minus(self) -> Self;
    /// Mean over channels (for an RGB value used where a float is wanted).
    fn mean(self) -> f32;
}

impl TexValue for f32 {
    #[inline]
    fn splat(v: f32) -> f32 {
        v
    }
    #[inline]
    fn from_texel(c: Rgb) -> f32 {
        c.r
    }
    #[inline]
    fn from_rgb(c: Rgb) -> f32 {
        c.average()
    }
    #[inline]
    fn clamp_zero(self) -> f32 {
        self.max(0.0)
    }
    #[inline]
    fn one_minus(self) -> f32 {
        1.0 - self
    }
    #[inline]
    fn mean(self) -> f32 {
        self
    }
}

impl TexValue for Rgb {
    #[inline]
    fn splat(v: f32) -> Rgb {
        Rgb::splat(v)
    }
    #[inline]
    fn from_texel(c: Rgb) -> Rgb {
        c
    }
    #[inline]
    fn from_rgb(c: Rgb) -> Rgb {
        c
    }
    #[inline]
    fn clamp_zero(self) -> Rgb {
        self.map(|x| x.max(0.0))
    }
    #[inline]
    fn one_minus(self) -> Rgb {
        self.map(|x| 1.0 - x)
    }
    #[inline]
    fn mean(self) -> f32 {
        self.average()
    }
}

/// The closed set of textures (pbrt-v4's list; `ptex` is reported by the importer and
/// replaced by a constant).
#[derive(Clone, Debug)]
pub enum Texture<T: TexValue> {
    Constant(T),
    Scale(ScaleTexture<T>),
    Mix(MixTexture<T>),
    DirectionMix(DirectionMixTexture<T>),
    Checkerboard(Box<CheckerboardTexture<T>>),
    Dots(Box<DotsTexture<T>>),
    Bilerp(Box<BilerpTexture<T>>),
    Image(Box<ImageTexture>),
    /// An image's alpha channel (glTF/MTL cut-outs; a spectrum use is grey).
    ImageAlpha(Box<AlphaImageTexture>),
    /// pbrt-v4 `marble` (a spectrum texture; a float use takes the channel mean).
    Marble(Box<marble::MarbleTexture>),
    Fbm(Box<fbm::FbmTexture>),
    Wrinkled(Box<wrinkled::WrinkledTexture>),
    Windy(Box<windy::WindyTexture>),
}

pub type FloatTexture = Texture<f32>;
pub type SpectrumTexture = Texture<Rgb>;

impl<T: TexValue> Texture<T> {
    #[inline]
    pub fn evaluate(&self, ctx: &TextureEvalContext) -> T {
        match self {
            Texture::Constant(v) => *v,
            Texture::Scale(t) => t.evaluate(ctx),
            Texture::Mix(t) => t.evaluate(ctx),
            Texture::DirectionMix(t) => t.evaluate(ctx),
            Texture::Checkerboard(t) => t.evaluate(ctx),
            Texture::Dots(t) => t.evaluate(ctx),
            Texture::Bilerp(t) => t.evaluate(ctx),
            Texture::Image(t) => T::from_texel(t.evaluate(ctx)),
            Texture::ImageAlpha(t) => T::splat(t.evaluate(ctx)),
            Texture::Marble(t) => T::from_rgb(t.evaluate(ctx)),
            Texture::Fbm(t) => T::splat(t.evaluate(ctx)),
            Texture::Wrinkled(t) => T::splat(t.evaluate(ctx)),
            Texture::Windy(t) => T::splat(t.evaluate(ctx)),
        }
    }

    /// The value if the texture is constant.
    #[inline]
    pub fn constant(&self) -> Option<T> {
        match self {
            Texture::Constant(v) => Some(*v),
            _ => None,
        }
    }

    pub fn is_constant(&self) -> bool {
        matches!(self, Texture::Constant(_))
    }
}

impl<T: TexValue> From<T> for Texture<T> {
    fn from(v: T) -> Self {
        Texture::Constant(v)
    }
}

/// A shared texture handle, as materials and composite textures hold them.
pub type TexRef<T> = Arc<Texture<T>>;

/// pbrt-v4 `Lerp(t, a, b)` on texture values.
#[inline]
pub(crate) fn lerp<T: TexValue>(t: f32, a: T, b: T) -> T {
    a * (1.0 - t) + b * t
}
